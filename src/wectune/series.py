"""A signal on a uniform time grid: the one check of what the stages accept, and its
band-limited resampling.

Every stage that takes a sampled signal (the estimators, the simulator's excitation force)
accepts the same two forms: a 1-D :class:`xarray.DataArray` with a uniform, increasing
``time`` coordinate in s, or a 1-D array with its sampling interval. :func:`uniform_series`
validates either and returns plain values with their grid.

Resampling is band-limited (Fourier interpolation of the record taken as one period):
up-sampling adds no content above the original Nyquist frequency; down-sampling discards the
content above the new one. Both are exact for a trigonometric polynomial below the lower
Nyquist limit. :func:`resample` puts a record on any step; :func:`upsample_band_limited` is
its integer-factor case without the interval that wraps past the last sample (what the
simulator uses).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from wectune.errors import DataError, ParameterError

#: Relative tolerance on the steps of a time coordinate to call it uniform.
UNIFORM_RTOL = 1e-6


@dataclass(frozen=True)
class Series:
    """A validated signal: ``values`` at ``t0_s + k dt_s``."""

    values: np.ndarray
    dt_s: float
    t0_s: float

    @property
    def time_s(self) -> np.ndarray:
        return self.t0_s + self.dt_s * np.arange(self.values.size)


def uniform_series(signal: Any, dt_s: float | None = None, *, what: str,
                   min_samples: int = 2, data_error: type = DataError) -> Series:
    """Validate a signal on a uniform time grid.

    Parameters
    ----------
    signal : xarray.DataArray or array_like
        A 1-D DataArray with a ``time`` coordinate (s), or a 1-D array.
    dt_s : float, optional
        Sampling interval, s: required for an array; for a DataArray, it must agree with the
        coordinate when given.
    what : str
        How errors name the signal (``"ekf"``, ``"excitation force"``).
    min_samples : int
        Fewest samples accepted.
    data_error : type
        Error raised for a bad signal (the simulator reports its inputs as ParameterError).

    Raises
    ------
    data_error
        Not 1-D, too few samples, a time coordinate that is not uniform and increasing,
        non-finite samples (their count and the first one's index and time are named).
    ParameterError
        ``dt_s`` missing, not positive, or inconsistent with the time coordinate.
    """
    import xarray as xr

    t0 = 0.0
    step = None
    if isinstance(signal, xr.DataArray):
        if signal.ndim != 1:
            raise data_error(f"{what}: signal must be 1-D, got dims {signal.dims}")
        values = np.asarray(signal.values, dtype=np.float64)
        if "time" in signal.coords:
            t = np.asarray(signal["time"].values, dtype=np.float64)
            if t.size >= 2:
                steps = np.diff(t)
                step = float(np.median(steps))
                if not (step > 0 and np.all(np.abs(steps - step) <= UNIFORM_RTOL * step)):
                    raise data_error(f"{what}: the time coordinate must be uniform and "
                                     "increasing")
            if t.size:
                t0 = float(t[0])
    else:
        values = np.asarray(signal, dtype=np.float64)
        if values.ndim != 1:
            raise data_error(f"{what}: signal must be 1-D, got shape {values.shape}")
    if values.size < min_samples:
        raise data_error(f"{what}: signal has {values.size} samples; at least {min_samples} "
                         "are needed")
    if dt_s is None:
        if step is None:
            raise ParameterError(f"{what}: dt_s is required when the signal has no time "
                                 "coordinate")
        dt_s = step
    try:
        dt = float(dt_s)
    except (TypeError, ValueError):
        raise ParameterError(f"{what}: dt_s must be a number, got {dt_s!r}") from None
    if not (np.isfinite(dt) and dt > 0):
        raise ParameterError(f"{what}: dt_s must be a finite positive number, got {dt_s!r}")
    if step is not None and abs(dt - step) > UNIFORM_RTOL * step:
        raise ParameterError(f"{what}: dt_s = {dt:g} s but the time coordinate steps by "
                             f"{step:g} s")
    bad = ~np.isfinite(values)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise data_error(f"{what}: signal has {int(bad.sum())} non-finite samples (first at "
                         f"index {first}, t = {t0 + first * dt:.6g} s); fill or cut gaps first")
    return Series(np.ascontiguousarray(values), dt, t0)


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
    m = int(np.floor(m_float - 1e-9)) + 1
    return _fourier_sum(spec, n, period_s, np.arange(m) * dt_s, 0.5 / dt_s)


def _fourier_sum(spec: np.ndarray, n: int, period_s: float, t_s: np.ndarray,
                 nyq_hz: float) -> np.ndarray:
    """The band-limited Fourier series of ``spec`` (rfft of n samples over period_s) at t_s,
    keeping the components below ``nyq_hz``."""
    k = np.arange(spec.size)
    f_k = k / period_s
    keep = f_k < nyq_hz
    coef = spec[keep] / n
    coef[1:] *= 2.0
    out = np.empty(t_s.size)
    chunk = 4096
    omega = 2.0 * np.pi * f_k[keep]
    for start in range(0, t_s.size, chunk):
        tt = t_s[start:start + chunk]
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



def upsample_band_limited(values: np.ndarray, factor: int) -> np.ndarray:
    """Trigonometric interpolation by an integer factor: :func:`resample` onto ``dt / factor``
    without the points past the last sample (which would wrap to the first), so the output
    has ``(n − 1) factor + 1`` samples and passes through every input sample."""
    x = np.asarray(values, dtype=float)
    if factor == 1:
        return x.copy()
    n = x.size
    return _resample_periodic(x, 1.0, 1.0 / factor)[: (n - 1) * factor + 1]
