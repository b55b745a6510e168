"""The constrained optimum in the per-record work: every case against the optimum it is
compared with (passive control: |fp| <= Fmax; reactive: |fp| <= 2 Fmax)."""
from __future__ import annotations

import numpy as np
import pytest

from wectune.errors import ConfigError
from wectune.pipeline import CaseSet, load_context, parse_estimator, run_record
from wectune.pipeline.cases import BoundSpec, CaseError, ConstraintSpec
from wectune.study.config import loads_config
from wectune.waves import load_record

#: the solver stops at a relative residual of 1e-3 of the limits: a bound may sit that much
#: below the true optimum, so a case may reach 1 + 1e-3 of it, not more
BOUND_TOL = 1e-3


@pytest.fixture(scope="module")
def result():
    cases = CaseSet((parse_estimator("ekf"), parse_estimator("const:we")),
                    ("passive", "reactive"),
                    (ConstraintSpec("unconstrained", None), ConstraintSpec("300kN", 3e5)),
                    bound=BoundSpec(sets=("force", "force+stroke"), xmax_m=2.0))
    return run_record(load_record("builtin:S1"), cases, load_context()).dataset


def test_each_case_is_compared_with_its_own_limit(result):
    f = result["bound_fmax_N"].sel(bound_set="force")
    assert np.isnan(f.sel(constraint="unconstrained")).all()
    assert float(f.sel(controller="passive", constraint="300kN")) == 3e5
    assert float(f.sel(controller="reactive", constraint="300kN")) == 6e5
    x = result["bound_xmax_m"]
    assert np.isnan(x.sel(bound_set="force")).all()
    assert (x.sel(bound_set="force+stroke") == 2.0).all()
    assert (result["bound_status"] == "optimal").all()


def test_a_bound_bounds(result):
    ok = (result["status"] == "ok")
    frac = result["fraction_of_bound"].where(ok)
    assert np.isfinite(frac.values).all()
    # every run keeps the force limit it is compared with (saturation): the force optimum
    # bounds them all
    assert float(frac.sel(bound_set="force").max()) <= 1 + BOUND_TOL
    # the force+stroke optimum bounds the runs that keep the stroke too; a run that swings
    # beyond it may absorb more (here unconstrained reactive control)
    within = result["max_excursion_m"] <= 2.0
    stroke = frac.sel(bound_set="force+stroke")
    assert float(stroke.where(within).max()) <= 1 + BOUND_TOL
    assert float(stroke.where(~within).max()) > 1
    # more limits, less power: force and stroke never above force alone
    p = result["bound_mean_power_W"]
    assert (p.sel(bound_set="force+stroke") <= p.sel(bound_set="force") * (1 + BOUND_TOL)).all()
    # the fraction is the runs' mean power over the optimum's
    np.testing.assert_array_equal(
        result["fraction_of_bound"].values,
        (result["mean_power_W"] / result["bound_mean_power_W"]).transpose(
            "estimator", "controller", "constraint", "bound_set").values)
    np.testing.assert_allclose(result["bound_cwr"].values,
                               (p / (10.0 * result["wave_power_W_per_m"])).values, rtol=1e-15)


def test_shared_limits_are_solved_once(result):
    # passive at 600 kN would be the same problem as reactive at 300 kN; here: the
    # unconstrained passive and reactive cases share their (limitless) optimum exactly
    p = result["bound_mean_power_W"].sel(constraint="unconstrained", bound_set="force")
    assert float(p.sel(controller="passive")) == float(p.sel(controller="reactive"))


def test_bound_block_of_a_configuration():
    base = ('[records]\nspecs = ["builtin:S1"]\n[[estimators]]\nname = "E"\nmethod = "ekf"\n'
            '[[constraints]]\nname = "u"\nfmax_N = "none"\n')
    cfg = loads_config(base + '[bound]\nsets = ["force", "force+stroke"]\nxmax_m = 2.5\n')
    assert cfg.cases.bound == BoundSpec(sets=("force", "force+stroke"), xmax_m=2.5)
    assert loads_config(base + "[bound]\nenabled = false\n").cases.bound is None
    assert loads_config(base + '[bound]\nxmax_m = "draught"\n').cases.bound.xmax_m is None
    for text, key in (('[bound]\nsets = ["stroke"]\n', "bound.sets"),
                      ("[bound]\nxmax_m = -1.0\n", "bound.xmax_m"),
                      ("[bound]\ncollocation_per_sample = 0\n", "bound.collocation_per_sample"),
                      ("[bound]\nwindow = 3\n", "bound.window")):
        with pytest.raises(ConfigError) as info:
            loads_config(base + text, origin="my.toml")
        assert f"'{key}'" in str(info.value) and "\n" not in str(info.value)
    with pytest.raises(CaseError, match="sets"):
        BoundSpec(sets=())
