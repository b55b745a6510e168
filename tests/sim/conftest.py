"""Helpers of the simulator tests: test forces (the database and its radiation model are the
session fixtures of tests/conftest.py).

The irregular-sea force is synthesised here (deterministic bin amplitudes of a JONSWAP-like
spectrum, random phases, times He(ω)), so that these tests depend only on the hydrodynamic
database and not on the sea-record readers.
"""
from __future__ import annotations

import numpy as np
import xarray as xr



def force_array(values: np.ndarray, dt_s: float) -> xr.DataArray:
    t = dt_s * np.arange(values.size)
    return xr.DataArray(values, coords={"time": ("time", t, {"units": "s"})}, dims="time",
                        name="excitation_force", attrs={"units": "N"})


def regular_force(db, omega_rad_s: float, amplitude_m: float, duration_s: float,
                  dt_s: float) -> xr.DataArray:
    """fe(t) = Re(He(ω) a e^{iωt}) for a regular wave of amplitude a."""
    t = dt_s * np.arange(int(round(duration_s / dt_s)) + 1)
    he = complex(db.excitation_N_per_m(omega_rad_s))
    return force_array(np.real(he * amplitude_m * np.exp(1j * omega_rad_s * t)), dt_s)


def jonswap(omega: np.ndarray, hs_m: float, omega_p: float, gamma: float = 3.3) -> np.ndarray:
    sigma = np.where(omega <= omega_p, 0.07, 0.09)
    shape = (omega_p / omega) ** 5 * np.exp(-1.25 * (omega_p / omega) ** 4)
    shape = shape * gamma ** np.exp(-((omega - omega_p) ** 2) / (2 * sigma**2 * omega_p**2))
    m0 = np.trapezoid(shape, omega)
    return shape * (hs_m / 4) ** 2 / m0


def irregular_force(db, duration_s: float, dt_s: float, hs_m: float = 1.5,
                    omega_p: float = 0.8, seed: int = 3) -> xr.DataArray:
    """Excitation force of a JONSWAP sea realised by FFT synthesis on the grid dt_s."""
    n = int(round(duration_s / dt_s))
    rng = np.random.default_rng(seed)
    omega = 2 * np.pi * np.fft.rfftfreq(n, dt_s)
    d_omega = omega[1]
    dens = np.zeros_like(omega)
    band = (omega > 0.2) & (omega < 3.5)
    dens[band] = jonswap(omega[band], hs_m, omega_p)
    amp = np.sqrt(2 * dens * d_omega)
    he = np.zeros(omega.size, dtype=complex)
    he[band] = db.excitation_N_per_m(omega[band])
    phase = np.exp(1j * rng.uniform(0, 2 * np.pi, omega.size))
    spec = amp * he * phase * n / 2
    values = np.fft.irfft(spec, n)
    return force_array(values, dt_s)
