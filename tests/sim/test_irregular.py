"""The simulator on irregular seas: energy balance, direct convolution, saturation, dt."""
from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from wectune.control import pto_gains
from wectune.sim import simulate
from wectune.sim.reference import direct_convolution_run

from .conftest import irregular_force

RECORD_DT_S = 0.78125  # a 1.28 Hz buoy record


def varying_estimate(fe: xr.DataArray, mean: float = 0.8) -> np.ndarray:
    """A frequency estimate that wanders like a tracker's, on the force's grid."""
    t = fe["time"].values
    return mean + 0.08 * np.sin(2 * np.pi * t / 173.0) + 0.03 * np.sin(2 * np.pi * t / 37.0)


@pytest.mark.parametrize("controller,fmax", [("passive", 5e5), ("passive", 1.5e5),
                                             ("reactive", None), ("reactive", 3e5)])
def test_energy_balance(db, rss, controller, fmax):
    fe = irregular_force(db, 1800.0, RECORD_DT_S, hs_m=2.0)
    res = simulate(fe, db, pto_gains(controller, varying_estimate(fe), db), fmax_N=fmax,
                   rss=rss, timeseries=True)
    m = res.metrics
    assert m["status"] == "ok"
    # ∫fe ẋ dt = E_pto + E_radiated + ΔE_stored, recomputed here from the time series.
    ts = res.timeseries
    t, v, x = ts["time"].values, ts["velocity_m_s"].values, ts["position_m"].values
    e_exc = np.trapezoid(ts["excitation_force_N"].values * v, t)
    e_pto = np.trapezoid(-ts["pto_force_N"].values * v, t)
    stored = (0.5 * (db.mass_kg + db.added_mass_inf_kg) * v[-1] ** 2
              + 0.5 * db.hydrostatic_stiffness_N_per_m * x[-1] ** 2)
    assert e_exc == pytest.approx(m["energy_excitation_J"], rel=1e-9)
    assert e_pto == pytest.approx(m["energy_absorbed_J"] + m["reactive_energy_net_J"], rel=1e-9)
    balance = e_pto + m["energy_radiated_J"] + stored
    assert balance == pytest.approx(e_exc, rel=0.005)  # 0.5 %
    assert abs(m["energy_balance_rel_error"]) < 0.005
    assert m["energy_radiated_J"] > 0


@pytest.mark.parametrize("controller,fmax", [("passive", 2e5), ("reactive", None)])
def test_state_space_matches_direct_convolution(db, rss, controller, fmax):
    dt = 0.1
    fe = irregular_force(db, 600.0, dt, hs_m=2.0, seed=11)
    what = varying_estimate(fe)
    res = simulate(fe, db, pto_gains(controller, what, db), fmax_N=fmax, dt_s=dt, rss=rss,
                   timeseries=True)
    ts = res.timeseries
    ref = direct_convolution_run(fe.values, dt, db, ts["damping_N_s_per_m"].values,
                                 ts["stiffness_N_per_m"].values, fmax)
    assert ref["success"]
    # Energies within 0.5 %.
    assert res.metrics["energy_absorbed_J"] == pytest.approx(ref["energy_absorbed_J"],
                                                             rel=0.005)
    # The response itself: RMS position error below 0.5 % of the RMS position.
    x, x_ref = ts["position_m"].values, ref["position_m"]
    assert np.sqrt(np.mean((x - x_ref) ** 2)) < 0.005 * np.sqrt(np.mean(x_ref**2))


@pytest.mark.parametrize("controller", ["passive", "reactive"])
def test_saturation_bounds_the_force(db, rss, controller):
    fmax = 1e5
    fe = irregular_force(db, 900.0, RECORD_DT_S, hs_m=2.5)
    schedule = pto_gains(controller, 0.8, db)
    res = simulate(fe, db, schedule, fmax_N=fmax, rss=rss, timeseries=True)
    ts = res.timeseries
    fd, fs = ts["pto_damping_force_N"].values, ts["pto_spring_force_N"].values
    tol = 1e-9 * fmax
    if controller == "passive":
        assert np.all(np.abs(ts["pto_force_N"].values) <= fmax + tol)
        assert np.all(fs == 0.0)
    else:
        assert np.all(np.abs(fd) <= fmax + tol) and np.all(np.abs(fs) <= fmax + tol)
        assert res.metrics["n_saturated_spring"] > 0
    assert res.metrics["n_saturated_damping"] > 0  # the constraint is active
    unconstrained = simulate(fe, db, schedule, fmax_N=None, rss=rss)
    assert unconstrained.metrics["max_force_N"] > 1.5 * fmax


@pytest.mark.parametrize("controller,fmax", [("passive", 5e5), ("passive", None),
                                             ("reactive", 5e5), ("reactive", None)])
def test_halving_dt_changes_energy_by_less_than_0p2_percent(db, rss, controller, fmax):
    fe = irregular_force(db, 1800.0, RECORD_DT_S, hs_m=2.0, omega_p=0.9, seed=5)
    schedule = pto_gains(controller, varying_estimate(fe, 0.9), db)
    coarse = simulate(fe, db, schedule, fmax_N=fmax, dt_s=0.1, rss=rss)
    fine = simulate(fe, db, schedule, fmax_N=fmax, dt_s=0.05, rss=rss)
    assert coarse.metrics["dt_s"] == pytest.approx(2 * fine.metrics["dt_s"])
    assert coarse.metrics["dt_s"] <= 0.1
    e0, e1 = coarse.metrics["energy_absorbed_J"], fine.metrics["energy_absorbed_J"]
    assert abs(e0 / e1 - 1) < 0.002
