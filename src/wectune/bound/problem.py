"""The constrained-optimum problem of one window in the frequency domain.

A window of N samples (step Δt, length T = N Δt) is treated as one period. With the e^{+iωt}
convention and one-sided complex amplitudes, a real signal is s(t) = Re Σ_k S_k e^{iω_k t},
ω_k = 2πk/T, S_k = 2 rfft(s)_k / N for 0 < k < N/2 (S_0 = mean). For the excitation Fe_k and
the PTO force Fp_k (non-zero only on the band's bins) the heave velocity and position are

    V_k = (Fe_k + Fp_k) / Z_k,   X_k = V_k / (iω_k),   Z(ω) = B + i[ω(m + A) − S/ω],

and the mean absorbed power, −⟨fp v⟩ = −½ Σ Re(Fp_k conj V_k), is

    P(Fp) = Σ_k [ Re(Fp_k conj c_k) − ½ H_k |Fp_k|² ],   c_k = −Fe_k / (2 Z_k),
    H_k = B_k / |Z_k|²,

a concave quadratic, maximal at Fp_k = c_k / H_k = −Fe_k conj(Z_k) / (2 B_k) where it is
Σ |Fe_k|² / (8 B_k). The limits are imposed at M uniform collocation instants t_j = jT/M
(M > 2 k_max): fp(t_j) = Re Σ Fp_k e^{iω_k t_j} is an inverse real FFT of length M, and the
excursion x(t_j) = x_free(t_j) + Re Σ D_k Fp_k e^{iω_k t_j}, with D_k = 1/(iω_k Z_k) and x_free
the motion under the excitation alone (every bin, not only the band's), is another. Because the
collocation grid is uniform over the period, these synthesis operators Φ and Ψ = Φ·D satisfy
Φ^T Φ = (M/2) I and Ψ^T Ψ = (M/2) |D|² in the real coordinates (Re Fp_k, Im Fp_k): the
normal matrices are diagonal in k. :mod:`wectune.bound.admm` builds on that.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft
import xarray as xr

from wectune.errors import ParameterError

#: Fewest samples a window may have.
MIN_WINDOW_SAMPLES = 16


@dataclass(frozen=True)
class ForceSeries:
    """A validated excitation force: values (N) on a uniform grid of step ``dt_s`` from ``t0_s``."""

    values_N: np.ndarray
    dt_s: float
    t0_s: float


def force_series(fe) -> ForceSeries:
    """Validate an excitation force given as a DataArray over ``time`` (s), values in N.

    Raises
    ------
    ParameterError
        Not a one-dimensional DataArray on a uniform increasing ``time`` coordinate, too few
        samples, or non-finite values.
    """
    if not isinstance(fe, xr.DataArray):
        raise ParameterError("excitation force: expected an xarray.DataArray over 'time' (s), "
                             f"got {type(fe).__name__}")
    if fe.ndim != 1 or "time" not in fe.coords or fe.dims != ("time",):
        raise ParameterError("excitation force: must be one-dimensional along a 'time' "
                             "coordinate (s)")
    t = np.asarray(fe["time"].values, dtype=float)
    values = np.ascontiguousarray(fe.values, dtype=float)
    if values.size < MIN_WINDOW_SAMPLES:
        raise ParameterError(f"excitation force: {values.size} samples, at least "
                             f"{MIN_WINDOW_SAMPLES} needed")
    steps = np.diff(t)
    dt = float(np.median(steps))
    if not (dt > 0 and np.all(np.abs(steps - dt) <= 1e-6 * dt)):
        raise ParameterError("excitation force: the time coordinate must be uniform and "
                             "increasing")
    bad = int(np.count_nonzero(~np.isfinite(values)))
    if bad:
        raise ParameterError(f"excitation force: {bad} non-finite sample(s)")
    return ForceSeries(values, dt, float(t[0]))


def one_sided(values: np.ndarray) -> np.ndarray:
    """One-sided complex amplitudes S_k (k = 0 … N//2) of a real periodic signal.

    S_0 is the mean; for even N the Nyquist amplitude is halved, as in the band-limited
    interpolation of wectune's resampling, so the interpolant stays real.
    """
    n = values.size
    spec = sfft.rfft(values) * (2.0 / n)
    spec[0] *= 0.5
    if n % 2 == 0:
        spec[-1] *= 0.5
    return spec


def synthesise(amplitudes: np.ndarray, bins: np.ndarray | None, m: int) -> np.ndarray:
    """Samples at t_j = jT/m of Re Σ_k S_k e^{iω_k t}, k the given bins (default 0, 1, …).

    The bin 0 amplitude, if present, is taken as the mean (real part).
    """
    spec = np.zeros(m // 2 + 1, dtype=complex)
    if bins is None:
        spec[: amplitudes.size] = amplitudes * (0.5 * m)
        spec[0] = amplitudes[0].real * m
    else:
        spec[bins] = amplitudes * (0.5 * m)
    return sfft.irfft(spec, m)


@dataclass(frozen=True)
class WindowProblem:
    """The frequency-domain data of one window (see the module docstring).

    Attributes
    ----------
    n_samples : int
        Samples of the window (N).
    dt_s, period_s : float
        Sample step and window length T = N Δt, s.
    t0_s : float
        Time of the window's first sample, s.
    bins : (K,) int ndarray
        FFT bins of the PTO force's band.
    omega_rad_s : (K,) ndarray
        Their frequencies, rad/s.
    excitation_N : (N//2+1,) complex ndarray
        One-sided amplitudes Fe_k of the excitation force on every bin, N.
    impedance_all : (N//2+1,) complex ndarray
        Z_k on every bin (bin 0: S, the static stiffness, for the mean position).
    impedance : (K,) complex ndarray
        Z_k on the band, N s/m.
    curvature : (K,) ndarray
        H_k = B_k / |Z_k|², W/N².
    linear : (K,) complex ndarray
        c_k = −Fe_k / (2 Z_k), W/N.
    position_per_force : (K,) complex ndarray
        D_k = 1 / (iω_k Z_k), m/N.
    """

    n_samples: int
    dt_s: float
    period_s: float
    t0_s: float
    bins: np.ndarray
    omega_rad_s: np.ndarray
    excitation_N: np.ndarray
    impedance_all: np.ndarray
    impedance: np.ndarray
    curvature: np.ndarray
    linear: np.ndarray
    position_per_force: np.ndarray

    @property
    def n_frequencies(self) -> int:
        """Number of bins in the band (K)."""
        return int(self.bins.size)

    def unconstrained_power_W(self) -> float:
        """Σ_band |Fe_k|² / (8 B_k), W: the optimum without limits."""
        return float(np.sum(np.abs(self.linear) ** 2 / (2.0 * self.curvature)))

    def free_motion_amplitudes(self) -> np.ndarray:
        """One-sided amplitudes of x_free (the excitation alone, every bin), m."""
        n_bins = self.excitation_N.size
        omega = 2.0 * np.pi * np.arange(n_bins) / self.period_s
        x = np.empty(n_bins, dtype=complex)
        x[0] = self.excitation_N[0] / self.impedance_all[0]
        x[1:] = self.excitation_N[1:] / (1j * omega[1:] * self.impedance_all[1:])
        return x

    def velocity_amplitudes(self, pto_N: np.ndarray) -> np.ndarray:
        """V_k on every bin for the PTO force amplitudes ``pto_N`` on the band, m/s."""
        total = self.excitation_N.copy()
        total[self.bins] += pto_N
        v = np.zeros_like(total)
        v[1:] = total[1:] / self.impedance_all[1:]
        return v

    def position_amplitudes(self, pto_N: np.ndarray) -> np.ndarray:
        """X_k on every bin (bin 0: the mean position), m."""
        x = self.free_motion_amplitudes()
        x[self.bins] += self.position_per_force * pto_N
        return x


def _impedance(db, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """B(ω) and Z(ω) for ω > 0."""
    m = db.mass_kg
    s = db.hydrostatic_stiffness_N_per_m
    b = np.asarray(db.radiation_damping_N_s_per_m(omega), dtype=float)
    a = np.asarray(db.added_mass_kg(omega), dtype=float)
    return b, b + 1j * (omega * (m + a) - s / omega)


def window_problem(values_N: np.ndarray, dt_s: float, t0_s: float, db,
                   omega_min_rad_s: float | None, omega_max_rad_s: float | None
                   ) -> WindowProblem:
    """Frequency-domain data of one window of the excitation force.

    Parameters
    ----------
    values_N : (N,) ndarray
        Excitation force of the window, N.
    dt_s, t0_s : float
        Step and start time, s.
    db : HydroDatabase
    omega_min_rad_s, omega_max_rad_s : float or None
        Requested band of the PTO force, rad/s (``None``: the database grid's edge).

    Raises
    ------
    ParameterError
        No bin of the window lies in the band (naming the band and the window's resolution).
    """
    from wectune.hydro import OutOfGridWarning

    n = values_N.size
    period = n * dt_s
    n_bins = n // 2 + 1
    omega_all = 2.0 * np.pi * np.arange(n_bins) / period
    fe = one_sided(values_N)
    grid = np.asarray(db.omega_rad_s, dtype=float)
    lo = float(grid[0]) if omega_min_rad_s is None else max(omega_min_rad_s, float(grid[0]))
    hi = float(grid[-1]) if omega_max_rad_s is None else min(omega_max_rad_s, float(grid[-1]))
    k = np.arange(n_bins)
    # Strictly below Nyquist: a bin at Nyquist is one real cosine, not a free amplitude.
    in_band = (omega_all >= lo * (1 - 1e-12)) & (omega_all <= hi * (1 + 1e-12)) & (k > 0) \
        & (2 * k < n)
    z_all = np.empty(n_bins, dtype=complex)
    z_all[0] = db.hydrostatic_stiffness_N_per_m
    with warnings.catch_warnings():
        # The free motion needs Z on every FFT bin, beyond the database grid by construction;
        # its documented rule (clamped below, B = 0 and A = A∞ above) is what is wanted there.
        warnings.simplefilter("ignore", OutOfGridWarning)
        b_all, z_all[1:] = _impedance(db, omega_all[1:])
    in_band[1:] &= b_all > 0
    bins = k[in_band]
    if bins.size == 0:
        raise ParameterError(
            f"band {lo:g}-{hi:g} rad/s: no frequency of the window "
            f"(resolution {2 * np.pi / period:.4g} rad/s, Nyquist {np.pi / dt_s:.4g} rad/s) "
            f"lies in it, inside the database grid {grid[0]:g}-{grid[-1]:g} rad/s, with B > 0")
    omega = omega_all[bins]
    z = z_all[bins]
    b = z.real
    return WindowProblem(
        n_samples=n, dt_s=dt_s, period_s=period, t0_s=t0_s, bins=bins, omega_rad_s=omega,
        excitation_N=fe, impedance_all=z_all, impedance=z, curvature=b / np.abs(z) ** 2,
        linear=-fe[bins] / (2.0 * z), position_per_force=1.0 / (1j * omega * z))
