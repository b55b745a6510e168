"""Excitation force from the wave record, and band-limited resampling.

fe = he ∗ ζ is computed in the frequency domain, as in the reference study: the record is
treated as one period of a periodic signal (circular convolution, non-causal), its real FFT is
multiplied by He(ω) at the FFT frequencies (He → 0 above the database's grid) and transformed
back. Phase convention: a component ζ = Re(a e^{iωt}) gives fe = Re(He(ω) a e^{iωt}) — numpy's
inverse FFT synthesises e^{+iωt}, so He multiplies the FFT coefficients directly.

Resampling is band-limited (Fourier interpolation of the periodic record): up-sampling adds no
content above the original Nyquist frequency; down-sampling discards the content above the new
Nyquist frequency. Both are exact for a trigonometric polynomial below the lower Nyquist limit.
"""
from __future__ import annotations

import numpy as np
import xarray as xr

from wectune.errors import ParameterError
from wectune.waves.record import SeaRecord


def _resample_periodic(x: np.ndarray, fs_hz: float, dt_s: float) -> np.ndarray:
    """Evaluate the trigonometric interpolant of periodic samples ``x`` on a grid of step dt_s.

    The new grid starts at t = 0 and covers [0, n/fs). When n/fs is a multiple of dt_s the
    spectrum is zero-padded or truncated (FFT); otherwise the interpolant is evaluated directly.
    """
    n = x.size
    period_s = n / fs_hz
    m_float = period_s / dt_s
    m = int(round(m_float))
    spec = np.fft.rfft(x)
    if n % 2 == 0:
        spec[-1] *= 0.5  # the Nyquist bin is shared between +/- frequencies
    if abs(m_float - m) < 1e-9 * max(m_float, 1.0):
        if m >= n:
            out_spec = np.zeros(m // 2 + 1, dtype=complex)
            out_spec[:spec.size] = spec
        else:
            out_spec = spec[:m // 2 + 1].copy()
            if m % 2 == 0:
                out_spec[-1] = 0.0  # content at the new Nyquist frequency cannot be kept
        return np.fft.irfft(out_spec, m) * (m / n)
    # non-commensurate grid: direct sum of the (band-limited) Fourier series
    m = int(np.floor(m_float - 1e-9)) + 1
    t = np.arange(m) * dt_s
    nyq_new = 0.5 / dt_s
    k = np.arange(spec.size)
    f_k = k / period_s
    keep = f_k < nyq_new
    coef = spec[keep] / n
    coef[1:] *= 2.0
    out = np.empty(m)
    chunk = 4096
    omega = 2.0 * np.pi * f_k[keep]
    for start in range(0, m, chunk):
        tt = t[start:start + chunk]
        out[start:start + chunk] = np.real(np.exp(1j * np.outer(tt, omega)) @ coef)
    return out


def resample(x: np.ndarray, fs_hz: float, dt_s: float) -> np.ndarray:
    """Band-limited resampling of a uniformly sampled record onto a step ``dt_s``.

    Parameters
    ----------
    x : numpy.ndarray
        Samples at ``fs_hz``.
    fs_hz : float
        Original sampling rate, Hz.
    dt_s : float
        New time step, s.

    Returns
    -------
    numpy.ndarray
        Samples at t = k·dt_s, 0 <= t < n/fs_hz.
    """
    if not (np.isfinite(dt_s) and dt_s > 0):
        raise ParameterError(f"dt_s must be a finite number > 0, got {dt_s}")
    x = np.asarray(x, dtype=np.float64)
    if abs(dt_s * fs_hz - 1.0) < 1e-12:
        return x.copy()
    return _resample_periodic(x, fs_hz, dt_s)


def excitation_on_fft_grid(db, omega_rad_s: np.ndarray) -> np.ndarray:
    """He(ω) on a full FFT grid, N/m.

    An FFT grid runs from 0 to the Nyquist frequency, beyond any BEM grid at both ends by
    construction; the database's documented behaviour there (He held at its lowest-frequency
    value below, 0 above) is what the excitation force needs, so its out-of-grid warning is
    not repeated for every record.
    """
    import warnings

    with warnings.catch_warnings():
        try:
            from wectune.hydro import OutOfGridWarning
        except ImportError:  # a database object from elsewhere: nothing to silence
            OutOfGridWarning = None
        if OutOfGridWarning is not None:
            warnings.simplefilter("ignore", OutOfGridWarning)
        return np.asarray(db.excitation_N_per_m(omega_rad_s), dtype=complex)


def excitation_force_array(elevation_m: np.ndarray, fs_hz: float, db) -> np.ndarray:
    """fe(t) in N from ζ(t) in m through the FFT (circular, non-causal)."""
    n = elevation_m.size
    omega = 2.0 * np.pi * np.fft.rfftfreq(n, d=1.0 / fs_hz)
    he = np.asarray(excitation_on_fft_grid(db, omega), dtype=complex)
    return np.fft.irfft(np.fft.rfft(elevation_m) * he, n)


def excitation_force(rec: SeaRecord, db, dt_s: float | None = None) -> xr.DataArray:
    """Excitation force of a record on the database's body.

    Parameters
    ----------
    rec : SeaRecord
    db : HydroDatabase
        Provides ``excitation_N_per_m(omega)`` (complex, N/m; 0 above its grid).
    dt_s : float, optional
        Time step of the output, s. ``None`` keeps the record's grid; otherwise the force is
        resampled band-limited (see the module docstring).

    Returns
    -------
    xarray.DataArray
        ``excitation_force`` (time,) in N, coordinate ``time`` in s from the record start.
    """
    fe = excitation_force_array(rec.elevation_m, rec.fs_hz, db)
    step = rec.dt_s
    if dt_s is not None:
        fe = resample(fe, rec.fs_hz, float(dt_s))
        step = float(dt_s)
    time = np.arange(fe.size) * step
    return xr.DataArray(
        fe, dims=("time",), name="excitation_force",
        coords={"time": ("time", time, {"units": "s"})},
        attrs={"units": "N", "source": rec.source, "record_hash": rec.content_hash(),
               "method": "FFT of elevation times He(omega), circular (non-causal)",
               "resampled": int(dt_s is not None)},
    )
