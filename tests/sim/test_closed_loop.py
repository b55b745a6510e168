"""Closed loop: the oracle reproduces the open-loop simulator bit for bit, the loop is causal
(and the offline HHT is not), energy balance, time series, determinism and validation."""
from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from wectune.control import pto_gains
from wectune.errors import ParameterError
from wectune.estimators import make_estimator
from wectune.observer import ObserverConfig
from wectune.sim import simulate
from wectune.sim.closed_loop import (causal_span_s, simulate_closed_loop, upsample_local)
from wectune.waves import SeaRecord, excitation_force, load_record
from wectune.waves.record import QualityLog

ESTIMATORS = ("ekf", "fll", "hht-online")
#: Simulator metrics that are not compared (wall times; CWR and wave power leave the simulator).
_NOT_COMPARED = {"elapsed_s", "model_setup_s", "cwr", "wave_power_W_per_m"}


@pytest.fixture(scope="module")
def fe_s2(db):
    return excitation_force(load_record("builtin:S2"), db)


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


@pytest.mark.parametrize("method", ESTIMATORS)
@pytest.mark.parametrize("controller,fmax", [("passive", 5e5), ("reactive", 5e5),
                                             ("reactive", None), ("passive-opt", 5e5),
                                             ("reactive-opt", 5e5), ("reactive-opt", 2e5),
                                             ("reactive-total", 5e5), ("reactive-soft", 5e5),
                                             ("reactive-opt:amplitude_scale=0.7", 5e5)])
def test_oracle_reproduces_the_open_loop_simulator_bit_for_bit(db, rss, fe_s2, method,
                                                               controller, fmax):
    est = make_estimator(method).estimate(fe_s2)
    omega = est["omega_rad_s"].values
    # the constraint-aware laws read the estimator's amplitude (same sample) and the limits
    ref = simulate(fe_s2, db, schedule=pto_gains(controller, omega, db,
                                                 amplitude_N=est["amplitude"].values,
                                                 fmax_N=fmax), fmax_N=fmax,
                   rss=rss).metrics
    res = simulate_closed_loop(fe_s2, db, rss, method, controller, fmax, oracle=True,
                               interpolation="band-limited").metrics
    shared = set(ref) - _NOT_COMPARED
    assert shared <= set(res)
    diff = {k: (ref[k], res[k]) for k in shared if not _same(ref[k], res[k])}
    assert not diff


@pytest.mark.parametrize("method", ESTIMATORS)
def test_local_interpolation_oracle_equals_simulate_on_the_same_force(db, rss, fe_s2, method):
    """With the local interpolation the oracle is the simulator on the plant's force (given on
    the simulation grid, gains held from the estimates), bit for bit; and it is within 1e-3 of
    the band-limited simulation in energy."""
    res = simulate_closed_loop(fe_s2, db, rss, method, "reactive", 5e5, oracle=True,
                               timeseries=True)
    ts = res.timeseries
    dt = res.metrics["dt_s"]
    factor = int(round(float(fe_s2.time[1] - fe_s2.time[0]) / dt))
    fe_sim = upsample_local(fe_s2.values, factor)
    t = dt * np.arange(fe_sim.size)
    force = xr.DataArray(fe_sim, coords={"time": t}, dims="time")
    omega = make_estimator(method).estimate(fe_s2)["omega_rad_s"].values
    held = omega[np.minimum(np.arange(fe_sim.size) // factor, omega.size - 1)]
    ref = simulate(force, db, schedule=pto_gains("reactive", held, db), fmax_N=5e5, rss=rss,
                   dt_s=dt, timeseries=True)
    for k in set(ref.metrics) - _NOT_COMPARED - {"n_clamped"}:
        assert _same(ref.metrics[k], res.metrics[k]), k
    assert np.array_equal(ref.timeseries.pto_force_N.values, ts.pto_force_N.values)
    band = simulate_closed_loop(fe_s2, db, rss, method, "reactive", 5e5, oracle=True,
                                interpolation="band-limited").metrics
    assert abs(res.metrics["energy_absorbed_J"] / band["energy_absorbed_J"] - 1) < 1e-3


def _records_parting_at(k1: int):
    rng = np.random.default_rng(21)
    base = load_record("builtin:S2")
    z1 = base.elevation_m.copy()
    z2 = z1.copy()
    z2[k1:] = rng.normal(0.0, z1.std(), z1.size - k1)
    return [SeaRecord(z, base.fs_hz, None, f"test{i}", "", QualityLog())
            for i, z in enumerate((z1, z2))]


@pytest.mark.parametrize("method", ESTIMATORS)
@pytest.mark.parametrize("noise", [0.0, 0.01])
def test_observed_loop_is_causal(db, rss, method, noise):
    """Records equal up to T1 and different after: ω̂, the PTO gains and fp are identical (bit
    for bit) up to T1 − span (the excitation kernel's span plus the local interpolation's
    half-width) and differ after T1."""
    k1 = 1400
    recs = _records_parting_at(k1)
    t1 = k1 * recs[0].dt_s
    cfg = ObserverConfig(x_noise_std_m=noise, v_noise_std_m=noise, seed=3)
    out = [simulate_closed_loop(excitation_force(r, db), db, rss, method, "reactive", 5e5,
                                cfg, timeseries=True).timeseries for r in recs]
    span = causal_span_s(db, recs[0].dt_s)
    assert 20.0 < span < 60.0
    for name, dim in (("omega_hat_controller_rad_s", "time_controller"),
                      ("damping_controller_N_s_per_m", "time_controller"),
                      ("stiffness_controller_N_per_m", "time_controller"),
                      ("pto_force_N", "time"), ("excitation_force_estimate_N", "time_observer")):
        t = out[0][dim].values
        before = t <= t1 - span - 1e-9
        a, b = out[0][name].values, out[1][name].values
        assert np.array_equal(a[before], b[before]), name
        assert np.any(a[t >= t1] != b[t >= t1]), name


def test_offline_hht_fails_the_causality_test(db):
    """The offline HHT decomposes the whole record: its ω̂ (and the gains from it) differ long
    before the records part; it is refused by the closed loop."""
    k1 = 1400
    recs = _records_parting_at(k1)
    fes = [excitation_force(r, db) for r in recs]
    w = [make_estimator("hht").estimate(f)["omega_rad_s"].values for f in fes]
    t = fes[0].time.values
    t1 = k1 * recs[0].dt_s
    before = t <= t1 - causal_span_s(db, recs[0].dt_s)
    assert np.max(np.abs(w[0][before] - w[1][before])) > 1e-3
    gains = [pto_gains("reactive", x, db).damping_N_s_per_m for x in w]
    assert np.any(gains[0][before] != gains[1][before])
    with pytest.raises(ParameterError, match="causal"):
        simulate_closed_loop(fes[0], db, None, "hht", "reactive")


@pytest.mark.parametrize("method", ESTIMATORS)
def test_observed_run_energy_balance_and_observer_fit(db, rss, fe_s2, method):
    res = simulate_closed_loop(fe_s2, db, rss, method, "reactive", 5e5)
    m = res.metrics
    assert m["status"] == "ok" and m["fe_source"] == "observer"
    assert abs(m["energy_balance_rel_error"]) < 5e-3
    assert m["observer_goodness_of_fit"] >= 0.95
    assert m["gain_delay_steps"] == 1 and m["estimator"] == method
    assert np.all(np.isfinite(res.omega_hat_rad_s))
    assert 0.1 < float(np.mean(res.omega_hat_rad_s)) < 3.0
    assert res.omega_hat_rad_s.size == res.time_controller_s.size == fe_s2.size


def test_timeseries_apply_the_gains_after_the_delay(db, rss, fe_s2):
    res = simulate_closed_loop(fe_s2, db, rss, "fll", "passive", 5e5, timeseries=True,
                               gain_delay_steps=3)
    ts = res.timeseries
    f = int(round(float(fe_s2.time[1] - fe_s2.time[0]) / res.metrics["dt_s"]))
    i = np.arange(ts.sizes["time"])
    k = np.maximum(i - 3, 0) // f
    assert np.array_equal(ts.damping_N_s_per_m.values,
                          ts.damping_controller_N_s_per_m.values[k])
    assert ts.sizes["time_controller"] == fe_s2.size
    est, true = ts.excitation_force_estimate_N.values, ts.excitation_force_true_N.values
    assert est.shape == true.shape and np.corrcoef(est[100:], true[100:])[0, 1] > 0.95
    assert res.metrics["gain_delay_s"] == pytest.approx(3 * res.metrics["dt_s"])


def test_deterministic_for_a_seed(db, rss, fe_s2):
    cfg = ObserverConfig(x_noise_std_m=0.02, v_noise_std_m=0.02, seed=9)
    a = simulate_closed_loop(fe_s2, db, rss, "ekf", "reactive", 5e5, cfg).metrics
    b = simulate_closed_loop(fe_s2, db, rss, "ekf", "reactive", 5e5, cfg).metrics
    for k in set(a) - {"elapsed_s", "model_setup_s"}:
        assert _same(a[k], b[k]), k
    c = simulate_closed_loop(fe_s2, db, rss, "ekf", "reactive", 5e5,
                             ObserverConfig(x_noise_std_m=0.02, v_noise_std_m=0.02,
                                            seed=10)).metrics
    assert c["energy_absorbed_J"] != a["energy_absorbed_J"]


def test_estimator_spec_forms(db, rss, fe_s2):
    from wectune.study.config import EstimatorSpec

    ref = simulate_closed_loop(fe_s2, db, rss, ("fll", {"gamma": 0.2}), "passive").metrics
    for spec in ({"method": "fll", "params": {"gamma": 0.2}},
                 EstimatorSpec("FLL", "fll", {"gamma": 0.2})):
        m = simulate_closed_loop(fe_s2, db, rss, spec, "passive").metrics
        assert m["energy_absorbed_J"] == ref["energy_absorbed_J"]


def test_bad_arguments(db, rss, fe_s2):
    with pytest.raises(ParameterError, match="oracle"):
        simulate_closed_loop(fe_s2, db, rss, "ekf", gain_delay_steps=0)
    with pytest.raises(ParameterError, match="gain_delay_steps"):
        simulate_closed_loop(fe_s2, db, rss, "ekf", gain_delay_steps=-1)
    with pytest.raises(ParameterError, match="controller"):
        simulate_closed_loop(fe_s2, db, rss, "ekf", "optimal")
    with pytest.raises(ParameterError, match="interpolation"):
        simulate_closed_loop(fe_s2, db, rss, "ekf", interpolation="cubic")
    with pytest.raises(ParameterError, match="fmax_N"):
        simulate_closed_loop(fe_s2, db, rss, "ekf", fmax_N=-1.0)
    with pytest.raises(ParameterError, match="DataArray"):
        simulate_closed_loop(fe_s2.values, db, rss, "ekf")
    with pytest.raises(ParameterError, match="input_scale"):
        simulate_closed_loop(fe_s2, db, rss, ("fll", {"gain": "normalised"}))
    with pytest.raises(ParameterError, match="observer"):
        simulate_closed_loop(fe_s2, db, rss, "ekf", observer={"model": "harmonic"})
    with pytest.raises(ParameterError, match="valid parameters"):
        simulate_closed_loop(fe_s2, db, rss, ("ekf", {"bogus": 1}))


def test_local_interpolation_is_local_and_passes_through_the_samples():
    rng = np.random.default_rng(2)
    x = rng.normal(size=300)
    y = upsample_local(x, 8)
    assert y.size == (x.size - 1) * 8 + 1
    assert np.array_equal(y[::8], x)
    x2 = x.copy()
    x2[200:] += 1.0
    y2 = upsample_local(x2, 8)
    first = np.flatnonzero(y != y2)[0]
    assert first >= (200 - 16) * 8


@pytest.mark.slow
def test_hebrides_observed_against_known(db, rss, hebrides_dir):
    """Observed (causal) vs known on three Hebrides records, PC and constrained RC at 500 kN:
    every run finishes, balances its energy and has an observer fit ≥ 0.95; the penalties are
    printed (the full table over all records is benchmarks/observed_penalty.py's), not
    asserted."""
    import wectune.waves as waves

    files = sorted(p for p in hebrides_dir.iterdir() if p.suffix == ".raw")
    lines = []
    for path in files[::20][:3]:
        rec = waves.load_record(str(path))
        fe = excitation_force(rec, db)
        for method in ESTIMATORS:
            omega = make_estimator(method).estimate(fe)["omega_rad_s"].values
            for ctrl in ("passive", "reactive"):
                known = simulate(fe, db, schedule=pto_gains(ctrl, omega, db), fmax_N=5e5,
                                 rss=rss).metrics
                obs = simulate_closed_loop(fe, db, rss, method, ctrl, 5e5).metrics
                assert obs["status"] == "ok"
                assert abs(obs["energy_balance_rel_error"]) < 5e-3
                assert obs["observer_goodness_of_fit"] >= 0.95
                penalty = 1 - obs["energy_absorbed_J"] / known["energy_absorbed_J"]
                assert math.isfinite(penalty)
                lines.append(f"{path.name} {method:10s} {ctrl:8s} penalty {penalty:+.4f}")
    print("\n" + "\n".join(lines))


def test_bad_forces(db, rss):
    t = np.arange(100) * 0.78125
    with pytest.raises(ParameterError, match="uniform"):
        simulate_closed_loop(xr.DataArray(np.ones(100), coords={"time": t ** 1.01},
                                          dims="time"), db, rss)
    bad = np.sin(t)
    bad[5] = np.nan
    with pytest.raises(ParameterError, match="non-finite"):
        simulate_closed_loop(xr.DataArray(bad, coords={"time": t}, dims="time"), db, rss)
