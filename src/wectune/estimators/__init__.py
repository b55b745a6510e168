"""Frequency estimators of the excitation force behind one interface.

``make_estimator(name, **params).estimate(signal, dt_s)`` returns an :class:`xarray.Dataset` on
the input's time grid with ``omega_rad_s`` (and ``amplitude``, ``phase_rad`` where the method
gives them) and attributes ``method``, ``n_clamped``, ``causal`` and the parameters
(``param_<name>``). Online estimators (ekf, fll, hht-online) also offer
``reset(dt_s, first_sample)`` and ``update(chunk)``.

The estimator classes are imported on first use (each pulls in numba and compiles or loads
its kernels), so naming the estimators (:data:`ESTIMATOR_NAMES`) costs nothing.
"""
from __future__ import annotations

import importlib
from typing import Any

from wectune.errors import ParameterError

#: Name -> (module, class) of every estimator; the only list of estimator names.
_REGISTRY: dict[str, tuple[str, str]] = {
    "ekf": ("wectune.estimators.ekf", "EKFEstimator"),
    "fll": ("wectune.estimators.fll", "FLLEstimator"),
    "hht": ("wectune.estimators.hht", "HHTEstimator"),
    "hht-online": ("wectune.estimators.hht_online", "HHTOnlineEstimator"),
}
#: Names :func:`make_estimator` accepts (lower case).
ESTIMATOR_NAMES: tuple[str, ...] = tuple(_REGISTRY)

_LAZY = {
    "EKFEstimator": "wectune.estimators.ekf", "EKFConfig": "wectune.estimators.ekf",
    "FLLEstimator": "wectune.estimators.fll", "FLLConfig": "wectune.estimators.fll",
    "HHTEstimator": "wectune.estimators.hht", "HHTConfig": "wectune.estimators.hht",
    "hilbert_spectrum": "wectune.estimators.hht",
    "HHTOnlineEstimator": "wectune.estimators.hht_online",
    "HHTOnlineConfig": "wectune.estimators.hht_online",
    "parameters": "wectune.estimators._common", "summarise": "wectune.estimators._common",
}


def estimator_class(name: str) -> type:
    """The class of the estimator called ``name`` (any case).

    Raises
    ------
    ParameterError
        Unknown name.
    """
    key = str(name).strip().lower()
    if key not in _REGISTRY:
        raise ParameterError(f"unknown estimator {name!r}; choose one of "
                             f"{', '.join(ESTIMATOR_NAMES)}")
    module, cls = _REGISTRY[key]
    return getattr(importlib.import_module(module), cls)


def make_estimator(name: str, **params: Any):
    """Build an estimator by name (``"ekf"``, ``"fll"``, ``"hht"``, ``"hht-online"``) from keyword
    parameters.

    Raises
    ------
    ParameterError
        Unknown name, unknown parameter, or an invalid parameter value.
    """
    cls = estimator_class(name)
    try:
        return cls(**params)
    except TypeError as exc:  # unexpected keyword
        import dataclasses
        valid = [f.name for f in dataclasses.fields(cls.config_class)]
        raise ParameterError(f"{str(name).lower()}: invalid parameters {sorted(params)} "
                             f"({exc}); valid parameters are {valid}") from None


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    if name == "ESTIMATORS":
        return {key: estimator_class(key) for key in ESTIMATOR_NAMES}
    raise AttributeError(f"module 'wectune.estimators' has no attribute {name!r}")


__all__ = ["make_estimator", "estimator_class", "ESTIMATOR_NAMES", "EKFEstimator",
           "EKFConfig", "FLLEstimator", "FLLConfig", "HHTEstimator", "HHTConfig",
           "HHTOnlineEstimator", "HHTOnlineConfig", "hilbert_spectrum", "parameters",
           "summarise"]
