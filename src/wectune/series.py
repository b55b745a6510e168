"""A signal on a uniform time grid: the one check of what the stages accept.

Every stage that takes a sampled signal (the estimators, the simulator's excitation force)
accepts the same two forms: a 1-D :class:`xarray.DataArray` with a uniform, increasing
``time`` coordinate in s, or a 1-D array with its sampling interval. :func:`uniform_series`
validates either and returns plain values with their grid.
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
