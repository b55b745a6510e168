"""Synthetic seas: regular waves, the two-wave test case, JONSWAP / Pierson–Moskowitz and
bimodal realisations.

Irregular realisations use **deterministic bin amplitudes** aₖ = √(2 S(ωₖ) Δω) on the record's
own Fourier grid ωₖ = 2πk/T (T = n·dt) and random phases from ``numpy.random.default_rng(seed)``,
so the sample spectrum does not wander from the target (no Rayleigh-distributed amplitudes).
The series is the inverse real FFT of those components, i.e. exactly periodic over T.
"""
from __future__ import annotations

import functools

import numpy as np

from wectune.errors import ParameterError
from wectune.waves.record import QualityLog, SeaRecord

#: Default sampling rate and duration of synthetic records (the paper's buoy: 30 min, 1.28 Hz).
DEFAULT_FS_HZ = 1.28
DEFAULT_DURATION_S = 1800.0


def _check_positive(name: str, value: float) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0:
        raise ParameterError(f"{name} must be a finite number > 0, got {value}")
    return value


def _n_samples(duration_s: float, fs_hz: float) -> int:
    n = int(round(_check_positive("duration_s", duration_s) * _check_positive("fs_hz", fs_hz)))
    if n < 16:
        raise ParameterError(f"duration_s·fs_hz = {n} samples: need at least 16")
    return n


def pierson_moskowitz_density(omega_rad_s, hs_m: float, omega_p_rad_s: float) -> np.ndarray:
    """Pierson–Moskowitz spectrum S(ω) = (5/16) Hs² ωp⁴ ω⁻⁵ exp(−5/4 (ωp/ω)⁴), m²·s/rad.

    Its moments over (0, ∞) are mₙ = (Hs²/16) ωpⁿ (5/4)^(n/4) Γ(1 − n/4).
    """
    w = np.asarray(omega_rad_s, dtype=np.float64)
    out = np.zeros_like(w)
    pos = w > 0
    wp = omega_p_rad_s
    out[pos] = (5.0 / 16.0) * hs_m ** 2 * wp ** 4 * w[pos] ** -5 * np.exp(-1.25 * (wp / w[pos]) ** 4)
    return out


def jonswap_shape(omega_rad_s, omega_p_rad_s: float, gamma: float) -> np.ndarray:
    """Un-normalised JONSWAP shape ω⁻⁵ exp(−5/4 (ωp/ω)⁴) γ^r, σ = 0.07 / 0.09 below / above ωp."""
    w = np.asarray(omega_rad_s, dtype=np.float64)
    out = np.zeros_like(w)
    pos = w > 0
    wp = omega_p_rad_s
    sigma = np.where(w[pos] <= wp, 0.07, 0.09)
    r = np.exp(-((w[pos] - wp) ** 2) / (2.0 * sigma ** 2 * wp ** 2))
    out[pos] = w[pos] ** -5 * np.exp(-1.25 * (wp / w[pos]) ** 4) * gamma ** r
    return out


@functools.lru_cache(maxsize=256)
def _jonswap_norm(omega_p_rad_s: float, gamma: float) -> float:
    """∫₀^∞ of the JONSWAP shape (fine trapezoid; the integrand vanishes at both ends)."""
    w = np.linspace(0.05 * omega_p_rad_s, 40.0 * omega_p_rad_s, 400001)
    return float(np.trapezoid(jonswap_shape(w, omega_p_rad_s, gamma), w))


def jonswap_density(omega_rad_s, hs_m: float, omega_p_rad_s: float, gamma: float = 3.3
                    ) -> np.ndarray:
    """JONSWAP spectrum normalised so that ∫₀^∞ S dω = Hs²/16, m²·s/rad."""
    _check_positive("Hs", hs_m)
    _check_positive("omega_p", omega_p_rad_s)
    if not gamma >= 1.0:
        raise ParameterError(f"JONSWAP gamma must be >= 1, got {gamma}")
    return hs_m ** 2 / 16.0 * jonswap_shape(omega_rad_s, omega_p_rad_s, gamma) / _jonswap_norm(
        omega_p_rad_s, gamma)


def bimodal_density(omega_rad_s, components) -> np.ndarray:
    """Sum of JONSWAP components given as (Hs_m, omega_p_rad_s, gamma) tuples, m²·s/rad."""
    w = np.asarray(omega_rad_s, dtype=np.float64)
    total = np.zeros_like(w)
    for hs, wp, gamma in components:
        total += jonswap_density(w, hs, wp, gamma)
    return total


def realise(density_fn, *, seed: int, duration_s: float = DEFAULT_DURATION_S,
            fs_hz: float = DEFAULT_FS_HZ, band_rad_s: tuple[float, float] | None = None,
            source: str = "synthetic", quantum_m: float | None = None) -> SeaRecord:
    """Realise a sea from a one-sided spectrum with deterministic amplitudes and seeded phases.

    Parameters
    ----------
    density_fn : callable
        ω (rad/s, array) → S(ω) (m²·s/rad).
    seed : int
        Seed of ``numpy.random.default_rng`` for the phases.
    duration_s, fs_hz : float
        Record length (s) and sampling rate (Hz).
    band_rad_s : (float, float), optional
        Only Fourier components with ω in this band are kept (default: all but DC and Nyquist).
    source : str
    quantum_m : float, optional
        Round the elevation to a multiple of this (m), as a buoy does; it also makes the output
        insensitive to last-bit differences of transcendental functions between machines.

    Returns
    -------
    SeaRecord
    """
    n = _n_samples(duration_s, fs_hz)
    d_omega = 2.0 * np.pi * fs_hz / n
    k = np.arange(n // 2 + 1)
    omega = k * d_omega
    keep = (k > 0) & (k < n / 2)  # DC and Nyquist bins cannot carry a free phase
    if band_rad_s is not None:
        keep &= (omega >= band_rad_s[0]) & (omega <= band_rad_s[1])
    amp = np.zeros(k.size)
    amp[keep] = np.sqrt(2.0 * np.asarray(density_fn(omega[keep]), dtype=np.float64) * d_omega)
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0.0, 2.0 * np.pi, size=k.size)
    # rfft convention: x_j = (1/n) Σ X_k e^{+2πi jk/n}; a cos(ωt + φ) has X_k = (n/2) a e^{iφ}
    spec = np.where(keep, 0.5 * n * amp * np.exp(1j * phase), 0.0)
    z = np.fft.irfft(spec, n)
    log = QualityLog()
    log.add("synthetic", 0.0, n / fs_hz, n, "generated",
            f"deterministic amplitudes on Δω = {d_omega:.6g} rad/s, phases from "
            f"default_rng({seed})")
    if quantum_m is not None:
        z = np.round(z / quantum_m) * quantum_m
        log.add("quantised", 0.0, n / fs_hz, n, "rounded", f"to multiples of {quantum_m} m")
    return SeaRecord(z, fs_hz, None, source, "", log)


def regular_wave(height_m: float, period_s: float, *, duration_s: float = DEFAULT_DURATION_S,
                 fs_hz: float = DEFAULT_FS_HZ, phase_rad: float = 0.0) -> SeaRecord:
    """Regular wave ζ = (H/2) cos(2πt/T + φ), m."""
    h = _check_positive("H", height_m)
    t_p = _check_positive("T", period_s)
    n = _n_samples(duration_s, fs_hz)
    t = np.arange(n) / fs_hz
    z = 0.5 * h * np.cos(2.0 * np.pi * t / t_p + phase_rad)
    log = QualityLog()
    log.add("synthetic", 0.0, n / fs_hz, n, "generated", f"regular wave H={h} m, T={t_p} s")
    return SeaRecord(z, fs_hz, None, f"regular:H={h:g},T={t_p:g}", "", log)


def two_wave(*, duration_s: float = DEFAULT_DURATION_S, fs_hz: float = DEFAULT_FS_HZ
             ) -> SeaRecord:
    """The paper's two-wave test case ζ = 2 cos(2πt/6) + cos(2πt/8), m."""
    n = _n_samples(duration_s, fs_hz)
    t = np.arange(n) / fs_hz
    z = 2.0 * np.cos(2.0 * np.pi * t / 6.0) + np.cos(2.0 * np.pi * t / 8.0)
    log = QualityLog()
    log.add("synthetic", 0.0, n / fs_hz, n, "generated", "2 cos(2πt/6) + cos(2πt/8)")
    return SeaRecord(z, fs_hz, None, "builtin:two-wave", "", log)
