"""simulate(): inputs, hold, clamping, divergence, metrics, caching, errors."""
from __future__ import annotations

import math

import numpy as np
import xarray as xr
import pytest

from wectune.control import PTOSchedule, pto_gains
from wectune.errors import ParameterError
from wectune.sim import METRICS, simulate
from wectune.sim.discretise import discrete_system
from wectune.sim.resample import simulation_step, upsample_band_limited

from .conftest import force_array, irregular_force, regular_force

RECORD_DT_S = 0.78125


def test_gains_on_the_force_grid_are_held_causally(db, rss):
    fe = irregular_force(db, 120.0, RECORD_DT_S)
    t_in = fe["time"].values
    w = 0.6 + 0.002 * np.arange(t_in.size)
    schedule = pto_gains("reactive", w, db)
    res = simulate(fe, db, schedule, rss=rss, timeseries=True)
    factor = round(RECORD_DT_S / res.metrics["dt_s"])
    assert factor == 8
    ts = res.timeseries
    t = ts["time"].values
    assert t.size == (t_in.size - 1) * factor + 1
    # At each simulation time the gains of the latest input sample at or before it (never a
    # future one): each input sample's gains are held for `factor` simulation steps.
    k = np.searchsorted(t_in, t + 1e-9, side="right") - 1
    np.testing.assert_array_equal(k, np.minimum(np.arange(t.size) // factor, t_in.size - 1))
    for name, gains in (("damping_N_s_per_m", schedule.damping_N_s_per_m),
                        ("stiffness_N_per_m", schedule.stiffness_N_per_m),
                        ("omega_hat_rad_s", schedule.omega_used_rad_s)):
        held = ts[name].values
        np.testing.assert_array_equal(held, gains[k], err_msg=name)
        np.testing.assert_array_equal(held[:-1].reshape(-1, factor),
                                      np.repeat(gains[:-1, None], factor, axis=1),
                                      err_msg=name)


def test_estimates_on_the_force_grid_are_held_over_whole_steps(db, rss):
    fe = irregular_force(db, 60.0, RECORD_DT_S)
    w = np.linspace(0.7, 0.9, fe.size)
    res = simulate(fe, db, pto_gains("reactive", w, db), rss=rss, timeseries=True)
    factor = round(RECORD_DT_S / res.metrics["dt_s"])
    assert factor == 8
    held = res.timeseries["omega_hat_rad_s"].values
    np.testing.assert_array_equal(held[::factor], w)
    np.testing.assert_array_equal(held[3::factor], w[:-1])


def test_bad_estimates_are_clamped_counted_and_metrics_stay_finite(db, rss):
    fe = irregular_force(db, 300.0, RECORD_DT_S)
    w = np.full(fe.size, 0.8)
    w[10:20] = np.nan
    w[50] = 1e3
    w[60] = -1.0
    res = simulate(fe, db, pto_gains("passive", w, db), rss=rss)
    m = res.metrics
    assert m["n_clamped"] == 12 and m["n_nonfinite"] == 10
    assert m["status"] == "ok"
    assert all(math.isfinite(m[k]) for k in ("energy_absorbed_J", "mean_power_W", "p2a",
                                             "max_force_N", "max_excursion_m"))


def test_blow_up_is_reported_not_raised(db, rss):
    fe = irregular_force(db, 900.0, RECORD_DT_S)
    # Negative damping pumps energy in: the motion grows without bound.
    res = simulate(fe, db, PTOSchedule.custom(-3e5), fmax_N=None, rss=rss,
                   x_limit_m=1e3, timeseries=True)
    m = res.metrics
    assert m["status"] == "diverged" and not res.ok
    assert 0 < m["diverged_at_s"] < 900.0
    assert math.isnan(m["energy_absorbed_J"]) and math.isnan(m["mean_power_W"])
    assert np.all(np.isfinite(res.timeseries["position_m"].values))


def test_metrics_definitions(db, rss):
    fe = irregular_force(db, 1200.0, RECORD_DT_S, hs_m=2.0)
    res = simulate(fe, db, pto_gains("reactive", 0.8, db), fmax_N=5e5, rss=rss,
                   timeseries=True)
    m, ts = res.metrics, res.timeseries
    t = ts["time"].values
    v = ts["velocity_m_s"].values
    fd, fs = ts["pto_damping_force_N"].values, ts["pto_spring_force_N"].values
    e = np.trapezoid(-fd * v, t)
    assert m["energy_absorbed_J"] == pytest.approx(e, rel=1e-9)
    assert m["energy_absorbed_J"] == pytest.approx(ts["energy_absorbed_J"].values[-1])
    assert m["mean_power_W"] == pytest.approx(e / (t[-1] - t[0]), rel=1e-9)
    p = np.abs((fd + fs) * v)
    assert m["p2a"] == pytest.approx(p.max() / m["mean_power_W"], rel=1e-9)
    assert m["max_force_N"] == pytest.approx(np.abs(fd + fs).max(), rel=1e-12)
    assert m["max_excursion_m"] == pytest.approx(np.abs(ts["position_m"].values).max())
    er = np.trapezoid(-fs * v, t)
    assert m["reactive_energy_net_J"] == pytest.approx(er, rel=1e-6, abs=1e-6 * e)
    gross = np.trapezoid(np.abs(fs * v), t)
    assert m["reactive_energy_gross_J"] == pytest.approx(gross, rel=1e-9)
    assert m["reactive_energy_gross_J"] >= abs(m["reactive_energy_net_J"])
    assert m["reactive_ratio"] == pytest.approx(er / e, rel=1e-6, abs=1e-9)
    for name, var in ts.data_vars.items():
        assert "units" in var.attrs, name


def test_passive_control_has_no_reactive_energy(db, rss):
    fe = irregular_force(db, 300.0, RECORD_DT_S)
    m = simulate(fe, db, pto_gains("passive", 0.9, db), rss=rss).metrics
    assert m["reactive_energy_net_J"] == 0.0 and m["reactive_energy_gross_J"] == 0.0
    assert m["energy_absorbed_J"] > 0


def test_discretisation_is_cached(db, rss):
    a = discrete_system(db, rss, 0.1)
    assert discrete_system(db, rss, 0.1) is a
    assert discrete_system(db, rss, 0.05) is not a


def test_simulation_step_divides_the_input_interval():
    assert simulation_step(0.78125, 0.1) == (0.78125 / 8, 8)
    assert simulation_step(0.05, 0.1) == (0.05, 1)
    with pytest.raises(ParameterError):
        simulation_step(0.5, 0.0)


def test_upsampling_is_band_limited_interpolation():
    dt = 0.5
    t = dt * np.arange(400)
    w = 2 * np.pi * 7 / (400 * dt)  # periodic on the record: exact trigonometric interp.
    fine = upsample_band_limited(np.cos(w * t), 5)
    tf = dt / 5 * np.arange(fine.size)
    np.testing.assert_allclose(fine, np.cos(w * tf), atol=1e-12)


def test_plain_array_force_is_on_the_dt_grid(db, rss):
    fe = regular_force(db, 1.0, 1.0, 200.0, 0.1)
    schedule = pto_gains("passive", 1.0, db)
    a = simulate(fe, db, schedule, dt_s=0.1, rss=rss).metrics
    b = simulate(fe.values, db, schedule, dt_s=0.1, rss=rss).metrics
    assert a["energy_absorbed_J"] == pytest.approx(b["energy_absorbed_J"], rel=1e-9)


@pytest.mark.parametrize("schedule,kwargs,match", [
    (lambda db: pto_gains("passive", 0.8, db), {"fmax_N": 0.0}, "fmax_N"),
    (lambda db: pto_gains("passive", 0.8, db), {"fmax_N": -1.0}, "fmax_N"),
    (lambda db: pto_gains("latching", 0.8, db), {}, "controller"),
    (lambda db: pto_gains("passive", np.ones(7), db), {}, "PTO damping: 7 samples"),
    (lambda db: PTOSchedule.custom(np.ones(7)), {}, "PTO damping: 7 samples"),
    (lambda db: "passive", {}, "PTOSchedule"),
    (lambda db: None, {}, "PTOSchedule"),
    (lambda db: 0.8, {}, "PTOSchedule"),
    (lambda db: pto_gains("passive", 0.8, db), {"dt_s": -0.1}, "dt_s"),
])
def test_bad_arguments_are_clear_errors(db, rss, schedule, kwargs, match):
    fe = irregular_force(db, 60.0, RECORD_DT_S)
    with pytest.raises(ParameterError, match=match):
        simulate(fe, db, schedule(db), rss=rss, **kwargs)


def test_nonfinite_force_is_refused(db, rss):
    values = np.ones(100)
    values[5] = np.nan
    with pytest.raises(ParameterError, match="non-finite"):
        simulate(force_array(values, 0.1), db, pto_gains("passive", 0.8, db), rss=rss)


def test_every_numeric_metric_is_described_in_METRICS(db, rss):
    fe = irregular_force(db, 300.0, RECORD_DT_S)
    for schedule, fmax_N in ((pto_gains("passive", 0.8, db), 5e5),
                             (pto_gains("reactive", 0.8, db), None),
                             (PTOSchedule.custom(-3e5), None)):  # the last one diverges
        m = simulate(fe, db, schedule, fmax_N=fmax_N, rss=rss, x_limit_m=1e3).metrics
        numeric = {k for k, v in m.items()
                   if isinstance(v, (int, float)) and not isinstance(v, bool)}
        assert numeric - set(METRICS) == set(), (schedule.controller, fmax_N)
        if m["status"] == "ok":
            assert set(METRICS) - set(m) == set(), (schedule.controller, fmax_N)
    assert m["status"] == "diverged"
    for name, (units, description) in METRICS.items():
        assert isinstance(units, str) and units, name
        assert isinstance(description, str) and description, name
    assert METRICS["max_velocity_m_s"][0] == "m/s"


def test_stroke_exceedance_is_the_share_of_samples_beyond_the_limit(db, rss):
    """The kernel's count against the time series: the fraction of steps with |x| above the
    limit (default: the body's draught), the same in the batched kernel."""
    from wectune.sim import simulate_many

    t = np.arange(0, 600, 1 / 1.28)
    fe = xr.DataArray(6e5 * np.cos(0.8 * t), dims="time", coords={"time": t})
    gains = pto_gains("reactive", 0.8, db)
    res = simulate(fe, db, gains, fmax_N=None, rss=rss, timeseries=True)
    m = res.metrics
    assert m["stroke_limit_m"] == db.draught_m == 4.0
    x = res.timeseries["position_m"].values
    expected = np.count_nonzero(np.abs(x[1:]) > 4.0) / (x.size - 1)
    assert 0 < expected < 1  # the case exercises the count
    assert m["stroke_exceedance_fraction"] == expected
    two = simulate(fe, db, gains, fmax_N=None, rss=rss, stroke_limit_m=2.0).metrics
    assert two["stroke_limit_m"] == 2.0
    assert two["stroke_exceedance_fraction"] == np.count_nonzero(np.abs(x[1:]) > 2.0) / (
        x.size - 1)
    batch = simulate_many(fe, db, [(gains, None)], rss=rss, stroke_limit_m=2.0)[0].metrics
    assert batch["stroke_exceedance_fraction"] == two["stroke_exceedance_fraction"]
    with pytest.raises(ParameterError, match="stroke_limit_m"):
        simulate(fe, db, gains, rss=rss, stroke_limit_m=-1.0)
