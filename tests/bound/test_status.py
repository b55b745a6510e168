"""Solver outcomes other than success give a status, never a crash or a silent number; the
result is deterministic, has units, and bad input is refused with a message."""
from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from wectune.bound import BoundConfig, constrained_optimum
from wectune.errors import ParameterError
from wectune.io import write_netcdf_atomic

from .conftest import force_array, irregular_force

FMAX_N = 5e5

POWER_FIGURES = ("mean_power_W", "energy_absorbed_J", "max_force_N", "max_excursion_m",
                 "reactive_energy_J", "duality_gap_rel", "max_violation_rel")


@pytest.fixture(scope="module")
def fe(db):
    return irregular_force(db, n=2048, dt_s=0.5, hs_m=3.0)


def test_infeasible_stroke_is_a_status(db, fe):
    # A 5 cm stroke with a 10 kN force cannot hold the body in a 3 m sea.
    ds = constrained_optimum(fe, db, BoundConfig(fmax_N=1e4, xmax_m=0.05), timeseries=True)
    assert str(ds.status.values) == "infeasible"
    for key in POWER_FIGURES + ("dual_bound_W",):
        assert math.isnan(float(ds[key])), key
    assert np.isnan(ds["pto_force_N"].values).all()


def test_iteration_limit_is_a_status_and_the_dual_bound_still_bounds(db, fe):
    cfg = BoundConfig(fmax_N=FMAX_N, xmax_m=1.5)
    done = constrained_optimum(fe, db, cfg)
    assert str(done.status.values) == "optimal"
    early = constrained_optimum(fe, db, cfg.replace(max_iterations=30))
    assert str(early.status.values) == "max_iterations"
    for key in POWER_FIGURES:
        assert math.isnan(float(early[key])), key
    # D(y) is an upper bound for any multipliers: also for unconverged ones.
    assert float(early.dual_bound_W) >= float(done.mean_power_W)


def test_time_limit_is_a_status(db, fe):
    ds = constrained_optimum(fe, db, BoundConfig(fmax_N=FMAX_N, time_limit_s=1e-9))
    assert str(ds.status.values) == "time_limit"
    assert math.isnan(float(ds.mean_power_W))


def test_certificate_brackets_the_optimum(db, fe):
    cfg = BoundConfig(fmax_N=FMAX_N, xmax_m=2.0)
    ds = constrained_optimum(fe, db, cfg)
    p, d = float(ds.mean_power_W), float(ds.dual_bound_W)
    assert abs(d - p) <= cfg.gap_tol * d
    assert float(ds.residual_rel) <= cfg.residual_tol
    assert float(ds.duality_gap_W) == pytest.approx(d - p)


def test_deterministic_and_with_units(db, fe, tmp_path):
    cfg = BoundConfig(fmax_N=FMAX_N, xmax_m=2.0)
    a = constrained_optimum(fe, db, cfg, timeseries=True)
    b = constrained_optimum(fe, db, cfg, timeseries=True)
    xr.testing.assert_identical(a.drop_vars("solve_s"), b.drop_vars("solve_s"))
    for name, var in a.data_vars.items():
        assert "units" in var.attrs, name
    assert a.attrs["constraint_set"] == "force+stroke"
    assert a.attrs["config_fmax_N"] == FMAX_N
    path = tmp_path / "bound.nc"
    write_netcdf_atomic(a, path)
    with xr.open_dataset(path) as back:
        assert str(back.status.values) == "optimal"
        np.testing.assert_array_equal(back["pto_force_N"].values, a["pto_force_N"].values)


def test_bad_input_is_refused_with_a_message(db, fe):
    with pytest.raises(ParameterError, match="DataArray"):
        constrained_optimum(fe.values, db)
    bad = fe.copy()
    bad.values[5] = np.nan
    with pytest.raises(ParameterError, match="non-finite"):
        constrained_optimum(bad, db)
    skewed = fe.assign_coords(time=fe.time.values ** 1.01)
    with pytest.raises(ParameterError, match="uniform"):
        constrained_optimum(skewed, db)
    with pytest.raises(ParameterError, match="window_s"):
        constrained_optimum(fe, db, BoundConfig(window_s=1e5))
    with pytest.raises(ParameterError, match="band"):
        constrained_optimum(fe, db, BoundConfig(omega_min_rad_s=5.0, omega_max_rad_s=6.0))
    with pytest.raises(ParameterError, match="BoundConfig"):
        constrained_optimum(fe, db, config={"fmax_N": 1.0})


def test_zero_force_gives_zero_power(db):
    ds = constrained_optimum(force_array(np.zeros(512), 0.5), db, BoundConfig(fmax_N=FMAX_N))
    assert str(ds.status.values) == "optimal"
    assert float(ds.mean_power_W) == 0.0
