"""Frequency estimators of the excitation force behind one interface.

``make_estimator(name, **params).estimate(signal, dt_s)`` returns an :class:`xarray.Dataset` on
the input's time grid with ``omega_rad_s`` (and ``amplitude``, ``phase_rad`` where the method
gives them) and attributes ``method``, ``n_clamped``, ``causal`` and the parameters
(``param_<name>``). Online estimators (ekf, fll, hht-online) also offer
``reset(dt_s, first_sample)`` and ``update(chunk)``.
"""
from __future__ import annotations

from typing import Any

from wectune.errors import ParameterError
from wectune.estimators._common import parameters, summarise
from wectune.estimators.ekf import EKFConfig, EKFEstimator
from wectune.estimators.fll import FLLConfig, FLLEstimator
from wectune.estimators.hht import HHTConfig, HHTEstimator, hilbert_spectrum
from wectune.estimators.hht_online import HHTOnlineConfig, HHTOnlineEstimator

ESTIMATORS: dict[str, type] = {"ekf": EKFEstimator, "fll": FLLEstimator, "hht": HHTEstimator,
                               "hht-online": HHTOnlineEstimator}


def make_estimator(name: str, **params: Any):
    """Build an estimator by name (``"ekf"``, ``"fll"``, ``"hht"``, ``"hht-online"``) from keyword
    parameters.

    Raises
    ------
    ParameterError
        Unknown name, unknown parameter, or an invalid parameter value.
    """
    key = str(name).lower()
    if key not in ESTIMATORS:
        raise ParameterError(f"unknown estimator {name!r}; choose one of {sorted(ESTIMATORS)}")
    cls = ESTIMATORS[key]
    try:
        return cls(**params)
    except TypeError as exc:  # unexpected keyword
        import dataclasses
        valid = [f.name for f in dataclasses.fields(cls.config_class)]
        raise ParameterError(f"{key}: invalid parameters {sorted(params)} ({exc}); valid "
                             f"parameters are {valid}") from None


__all__ = ["make_estimator", "EKFEstimator", "EKFConfig", "FLLEstimator", "FLLConfig",
           "HHTEstimator", "HHTConfig", "HHTOnlineEstimator", "HHTOnlineConfig",
           "hilbert_spectrum", "ESTIMATORS", "parameters",
           "summarise"]
