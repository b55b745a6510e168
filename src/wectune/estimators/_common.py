"""Shared plumbing of the estimators: input checks, parameter checks, output datasets.

Every estimator returns an :class:`xarray.Dataset` on the input's time grid with the variable
``omega_rad_s`` (and ``amplitude`` / ``phase_rad`` where the method gives them), and attributes
``method``, ``n_clamped`` (samples whose estimate was clamped to the physical band),
``causal`` (1 if every output sample depends only on present and past input) and the
configuration parameters.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import xarray as xr

from wectune.errors import DataError, ParameterError


def check_positive(name: str, value: float) -> float:
    """Return ``value`` as float; ParameterError unless it is finite and > 0."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0.0:
        raise ParameterError(f"{name} must be a finite positive number, got {value!r}")
    return v


def check_optional_positive(name: str, value: float | None) -> float | None:
    """Like :func:`check_positive` but ``None`` passes through."""
    return None if value is None else check_positive(name, value)


def check_covariance(name: str, matrix: Any, size: int) -> np.ndarray:
    """Return ``matrix`` as a symmetric positive-definite (size, size) float array.

    Raises
    ------
    ParameterError
        If the shape is wrong, an entry is not finite, the matrix is not symmetric or it is not
        positive definite (Cholesky fails).
    """
    try:
        m = np.array(matrix, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a {size}x{size} numeric matrix") from None
    if m.shape != (size, size):
        raise ParameterError(f"{name} must be {size}x{size}, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ParameterError(f"{name} has non-finite entries")
    if not np.allclose(m, m.T, rtol=1e-12, atol=0.0):
        raise ParameterError(f"{name} must be symmetric")
    try:
        np.linalg.cholesky(m)
    except np.linalg.LinAlgError:
        raise ParameterError(f"{name} must be positive definite (eigenvalues "
                             f"{np.linalg.eigvalsh(m).tolist()})") from None
    return m


def check_dt(dt_s: Any) -> float:
    """Sampling interval in s: finite and > 0, else ParameterError."""
    return check_positive("dt_s", dt_s)


def as_signal(signal: Any, dt_s: float | None, *, method: str,
              min_samples: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Validate an input record; return (values, time_s, dt_s).

    ``signal`` is a 1-D array or an :class:`xarray.DataArray` with a uniform ``time``
    coordinate (s) (:func:`wectune.series.uniform_series`); with a DataArray and
    ``dt_s=None`` the interval is taken from the coordinate.

    Raises
    ------
    DataError
        Not 1-D, too short, a non-uniform time coordinate, non-finite samples (their count and
        first index are named), all zero, or constant: none of these has a frequency to
        estimate, and silently returning one would be wrong.
    ParameterError
        ``dt_s`` not positive, or inconsistent with the time coordinate.
    """
    from wectune.series import uniform_series

    series = uniform_series(signal, dt_s, what=method, min_samples=min_samples)
    values, time_s, dt = series.values, series.time_s, series.dt_s
    if not np.any(values):
        raise DataError(f"{method}: signal is identically zero; no frequency to estimate")
    if np.ptp(values) == 0.0:
        raise DataError(f"{method}: signal is constant ({values[0]:.6g}); no oscillation to "
                        "estimate a frequency from")
    return np.ascontiguousarray(values), time_s, dt


def as_chunk(chunk: Any, method: str) -> np.ndarray:
    """A chunk for an online update: 1-D, finite (DataError otherwise)."""
    values = np.ascontiguousarray(np.asarray(chunk, dtype=np.float64).reshape(-1))
    bad = ~np.isfinite(values)
    if bad.any():
        raise DataError(f"{method}: chunk has {int(bad.sum())} non-finite samples (first at "
                        f"chunk index {int(np.flatnonzero(bad)[0])})")
    return values


def config_attrs(config: Any) -> dict[str, Any]:
    """Configuration as netCDF-friendly attributes (None -> omitted, bool -> int, arrays flat)."""
    out: dict[str, Any] = {}
    for field in dataclasses.fields(config):
        v = getattr(config, field.name)
        if v is None:
            continue
        if isinstance(v, bool):
            v = int(v)
        elif isinstance(v, np.ndarray):
            v = v.reshape(-1).astype(np.float64)
        out[f"param_{field.name}"] = v
    return out


def make_dataset(time_s: np.ndarray, omega: np.ndarray, *, method: str, config: Any,
                 n_clamped: int, causal: bool, amplitude: np.ndarray | None = None,
                 amplitude_units: str = "N", phase: np.ndarray | None = None,
                 extra_attrs: dict[str, Any] | None = None) -> xr.Dataset:
    """Assemble the common output dataset of an estimator."""
    data_vars: dict[str, Any] = {
        "omega_rad_s": ("time", omega, {"units": "rad/s",
                                        "long_name": f"estimated frequency ({method})"}),
    }
    if amplitude is not None:
        data_vars["amplitude"] = ("time", amplitude, {"units": amplitude_units,
                                                      "long_name": "estimated amplitude"})
    if phase is not None:
        data_vars["phase_rad"] = ("time", phase, {"units": "rad",
                                                  "long_name": "estimated phase"})
    attrs: dict[str, Any] = {"method": method, "n_clamped": int(n_clamped),
                             "causal": int(causal)}
    attrs.update(config_attrs(config))
    if extra_attrs:
        attrs.update(extra_attrs)
    ds = xr.Dataset(data_vars, coords={"time": ("time", time_s, {"units": "s"})}, attrs=attrs)
    # make_estimator(ds.attrs["method"], **parameters(ds)) rebuilds the estimator
    return ds


def parameters(dataset: xr.Dataset) -> dict[str, Any]:
    """Configuration parameters recorded in an estimator's output attributes."""
    return {k[len("param_"):]: v for k, v in dataset.attrs.items() if k.startswith("param_")}


def summarise(omega_rad_s: np.ndarray, time_s: np.ndarray, transient_s: float) -> dict[str, Any]:
    """Statistics of ω̂ after a transient: mean, median, p05, p95, min, max (rad/s).

    Raises
    ------
    ParameterError
        If the transient is negative or leaves no samples.
    """
    if not math.isfinite(transient_s) or transient_s < 0:
        raise ParameterError(f"transient_s must be >= 0, got {transient_s!r}")
    keep = time_s - time_s[0] >= transient_s
    w = omega_rad_s[keep]
    if w.size == 0:
        raise ParameterError(f"transient_s = {transient_s} s leaves no samples of a "
                             f"{time_s[-1] - time_s[0]:.6g} s record")
    return {
        "transient_s": float(transient_s),
        "n_samples": int(w.size),
        "mean": float(np.mean(w)),
        "median": float(np.median(w)),
        "p05": float(np.percentile(w, 5)),
        "p95": float(np.percentile(w, 95)),
        "min": float(np.min(w)),
        "max": float(np.max(w)),
    }


class OnlineEstimator:
    """Shared frame of the online estimators (EKF, FLL): configuration, chunked updates and the
    whole-record call.

    A subclass sets ``method`` and ``config_class`` and provides ``reset(dt_s, first_sample)``
    (which sets ``_dt``, the band ``_lo``/``_hi`` and its kernel state), ``_run_kernel(chunk,
    w, a, p)`` (returns the index of a diverged sample or −1), ``_state_arrays()`` (the arrays
    the kernel updates in place, restored if it diverges), ``_divergence_hint()`` and
    ``_batch_reset(y, dt_s)`` and ``_extra_attrs()`` for :meth:`estimate`.
    """

    method = ""
    config_class: type = object
    causal = True
    min_samples = 16

    def __init__(self, config: Any = None, **params: Any) -> None:
        if config is not None and params:
            raise ParameterError(f"give either a {self.config_class.__name__} or keyword "
                                 "parameters, not both")
        self.config = config if config is not None else self.config_class(**params)
        self._dt: float | None = None

    def update_full(self, chunk: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Process a chunk; return (omega_rad_s, amplitude, phase_rad) for its samples.

        If the loop diverges, the state is left as it was before the chunk and a
        :class:`ParameterError` says so: no NaN ever leaves the estimator.
        """
        if self._dt is None:
            raise ParameterError(f"{self.method}: call reset(dt_s, first_sample) before "
                                 "update()")
        y = as_chunk(chunk, self.method)
        w = np.empty_like(y)
        a = np.empty_like(y)
        p = np.empty_like(y)
        saved = [arr.copy() for arr in self._state_arrays()]
        bad = self._run_kernel(y, w, a, p)
        if bad >= 0:
            for arr, old in zip(self._state_arrays(), saved):
                arr[...] = old
            raise ParameterError(f"{self.method} diverged at chunk sample {bad} (non-finite "
                                 f"state): {self._divergence_hint()}")
        return w, a, p

    def update(self, chunk: Any) -> np.ndarray:
        """Process a chunk of samples; return ω̂ (rad/s) for each."""
        return self.update_full(chunk)[0]

    def estimate(self, signal: Any, dt_s: float | None = None) -> xr.Dataset:
        """Estimate ω̂(t), amplitude and phase of a whole record."""
        y, time_s, dt = as_signal(signal, dt_s, method=self.method,
                                  min_samples=self.min_samples)
        self._batch_reset(y, dt)
        w, a, p = self.update_full(y)
        units = signal.attrs.get("units", "") if isinstance(signal, xr.DataArray) else ""
        return make_dataset(time_s, w, method=self.method, config=self.config,
                            n_clamped=self.n_clamped, causal=self.causal, amplitude=a,
                            amplitude_units=units, phase=p,
                            extra_attrs={"omega_min_rad_s": self._lo,
                                         "omega_max_rad_s": self._hi, **self._extra_attrs()})

    def _batch_reset(self, y: np.ndarray, dt_s: float) -> None:
        self.reset(dt_s, y[0])

    def _extra_attrs(self) -> dict[str, Any]:
        return {}
