"""Helpers of the bound tests: periodic test forces (the database and its radiation model are
the session fixtures of tests/conftest.py).

The bound treats its window as one period, so the test forces here hold a whole number of
periods: a regular wave is then exactly one FFT bin.
"""
from __future__ import annotations

import numpy as np
import xarray as xr

from tests.sim.conftest import force_array


def regular_force(db, period_s: float, amplitude_m: float, n_periods: int,
                  samples_per_period: int) -> xr.DataArray:
    """fe(t) = Re(He(ω) a e^{iωt}) over exactly ``n_periods`` periods (the end not repeated)."""
    omega = 2 * np.pi / period_s
    dt = period_s / samples_per_period
    t = dt * np.arange(n_periods * samples_per_period)
    he = complex(db.excitation_N_per_m(omega))
    return force_array(np.real(he * amplitude_m * np.exp(1j * omega * t)), dt)


def irregular_force(db, n: int, dt_s: float, hs_m: float = 2.0, omega_p: float = 0.7,
                    seed: int = 11) -> xr.DataArray:
    """Periodic excitation force of a JONSWAP sea (random phases, fixed bin amplitudes)."""
    rng = np.random.default_rng(seed)
    omega = 2 * np.pi * np.fft.rfftfreq(n, dt_s)
    band = (omega > 0.25) & (omega < 3.0)
    w = omega[band]
    gamma = 3.3
    sigma = np.where(w <= omega_p, 0.07, 0.09)
    shape = (omega_p / w) ** 5 * np.exp(-1.25 * (omega_p / w) ** 4) \
        * gamma ** np.exp(-((w - omega_p) ** 2) / (2 * sigma**2 * omega_p**2))
    dens = shape * (hs_m / 4) ** 2 / np.trapezoid(shape, w)
    amp = np.zeros(omega.size)
    amp[band] = np.sqrt(2 * dens * omega[1])
    he = np.zeros(omega.size, dtype=complex)
    he[band] = db.excitation_N_per_m(w)
    spec = amp * he * np.exp(1j * rng.uniform(0, 2 * np.pi, omega.size)) * n / 2
    return force_array(np.fft.irfft(spec, n), dt_s)


def one_sided(values: np.ndarray) -> np.ndarray:
    """Independent one-sided amplitudes (k ≥ 1) of a real periodic signal, for the tests."""
    return 2 * np.fft.rfft(values) / values.size
