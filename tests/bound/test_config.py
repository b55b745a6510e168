"""BoundConfig validation (errors name the field) and the controller-to-bound mapping."""
from __future__ import annotations

import math

import pytest

from wectune.bound import BoundConfig, comparison_fmax_N, config_for_controller
from wectune.errors import ParameterError


def test_defaults_are_valid_and_unconstrained():
    cfg = BoundConfig()
    assert cfg.fmax_N is None and cfg.xmax_m is None
    assert cfg.constraint_set == "none"
    assert BoundConfig(fmax_N=5e5).constraint_set == "force"
    assert BoundConfig(fmax_N=5e5, xmax_m=2.5).constraint_set == "force+stroke"
    assert BoundConfig(xmax_m=2.5).constraint_set == "stroke"


@pytest.mark.parametrize("field,value", [
    ("fmax_N", 0.0), ("fmax_N", -1.0), ("fmax_N", math.inf), ("fmax_N", "big"),
    ("xmax_m", 0.0), ("xmax_m", math.nan), ("window_s", -5.0), ("time_limit_s", 0.0),
    ("omega_min_rad_s", -0.1), ("omega_max_rad_s", 0.0),
    ("collocation_per_sample", 0), ("collocation_per_sample", 2.5),
    ("collocation_per_sample", True), ("check_oversample", 1), ("max_iterations", 0),
    ("gap_tol", 0.0), ("gap_tol", 1.0), ("residual_tol", -1e-3),
])
def test_a_bad_field_is_named(field, value):
    with pytest.raises(ParameterError, match=f"BoundConfig.{field}"):
        BoundConfig(**{field: value})


def test_band_edges_must_be_ordered():
    with pytest.raises(ParameterError, match="omega_min_rad_s"):
        BoundConfig(omega_min_rad_s=2.0, omega_max_rad_s=1.0)


def test_config_is_frozen_and_replace_revalidates():
    cfg = BoundConfig(fmax_N=5e5)
    with pytest.raises(AttributeError):
        cfg.fmax_N = 1.0
    assert cfg.replace(xmax_m=2.0).xmax_m == 2.0
    with pytest.raises(ParameterError, match="xmax_m"):
        cfg.replace(xmax_m=-2.0)
    attrs = cfg.as_attrs()
    assert attrs["config_fmax_N"] == 5e5 and attrs["config_xmax_m"] == "none"


def test_controller_mapping():
    # PC saturates its one force at Fmax; RC saturates each of two terms at Fmax.
    assert comparison_fmax_N("passive", 5e5) == 5e5
    assert comparison_fmax_N("reactive", 5e5) == 1e6
    assert comparison_fmax_N("reactive", None) is None
    with pytest.raises(ParameterError, match="controller"):
        comparison_fmax_N("mpc", 5e5)
    with pytest.raises(ParameterError, match="fmax_N"):
        comparison_fmax_N("passive", -1.0)
    base = BoundConfig(xmax_m=2.5, collocation_per_sample=8)
    cfg = config_for_controller("reactive", 5e5, base)
    assert (cfg.fmax_N, cfg.xmax_m, cfg.collocation_per_sample) == (1e6, 2.5, 8)
