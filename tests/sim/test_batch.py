"""simulate_many(): many PTO settings on one force in one pass, bit-identical to simulate()."""
from __future__ import annotations

import math

import numpy as np
import pytest

from wectune.control import PTOSchedule, pto_gains
from wectune.errors import ParameterError
from wectune.sim import _kernel, prepare_force, simulate, simulate_many

from .conftest import irregular_force

RECORD_DT_S = 0.78125
TIMINGS = ("elapsed_s", "model_setup_s")


def _same_metrics(a: dict, b: dict, where: str) -> None:
    """Every metric exactly equal (NaN equal to NaN); wall-clock timings excepted."""
    assert set(a) == set(b), where
    for key in a:
        if key in TIMINGS:
            continue
        va, vb = a[key], b[key]
        if isinstance(va, float) and math.isnan(va):
            assert isinstance(vb, float) and math.isnan(vb), (where, key, va, vb)
        else:
            assert va == vb, (where, key, va, vb)


@pytest.fixture(scope="module")
def sea(db):
    fe = irregular_force(db, 900.0, RECORD_DT_S, hs_m=3.0)
    t = fe["time"].values
    w = 0.8 + 0.1 * np.sin(2 * np.pi * t / 97.0)
    w[10] = np.nan   # held from the previous estimate and counted
    w[20] = 5.0      # clamped to the grid
    return prepare_force(fe), w


def _runs(db, w):
    """A mixed batch: both laws, series and constant gains, with and without limits (some
    saturating), custom gains, and a run that blows up (negative damping) in the middle."""
    runs = []
    for controller in ("passive", "reactive"):
        for omega in (w, 0.7):
            gains = pto_gains(controller, omega, db)
            for fmax in (None, 5e5, 1e5):
                runs.append((gains, fmax))
    runs.insert(5, (PTOSchedule.custom(-3e5), None))
    runs.append((PTOSchedule.custom(2e5, -1e5), 3e4))
    return runs


def test_each_run_is_bit_identical_to_simulate(db, rss, sea):
    force, w = sea
    runs = _runs(db, w)
    batch = simulate_many(force, db, runs, rss=rss, x_limit_m=1e3)
    assert len(batch) == len(runs)
    for i, ((gains, fmax), res) in enumerate(zip(runs, batch)):
        one = simulate(force, db, gains, fmax_N=fmax, rss=rss, x_limit_m=1e3)
        _same_metrics(one.metrics, res.metrics, f"run {i}")
        assert res.timeseries is None
    statuses = [r.metrics["status"] for r in batch]
    # The case is meant to exercise every path of the batched kernel:
    assert statuses[5] == "diverged" and statuses.count("diverged") == 1
    assert sum(r.metrics["n_saturated_damping"] > 0 for r in batch) >= 4
    assert sum(r.metrics["n_saturated_spring"] > 0 for r in batch) >= 2
    assert batch[0].metrics["n_clamped"] == 2 and batch[0].metrics["n_nonfinite"] == 1


def test_a_diverged_run_does_not_disturb_the_others(db, rss, sea):
    force, w = sea
    good = (pto_gains("reactive", w, db), 5e5)
    bad = (PTOSchedule.custom(-3e5), None)
    alone = simulate_many(force, db, [good], rss=rss, x_limit_m=1e3)[0]
    mixed = simulate_many(force, db, [bad, good, bad], rss=rss, x_limit_m=1e3)
    _same_metrics(alone.metrics, mixed[1].metrics, "good run beside diverged ones")
    assert mixed[0].metrics["diverged_at_s"] == mixed[2].metrics["diverged_at_s"] > 0


def test_all_runs_diverging_stops_early_and_reports_each(db, rss, sea):
    force, _ = sea
    bad = [(PTOSchedule.custom(-3e5), None), (PTOSchedule.custom(-6e5), None)]
    res = simulate_many(force, db, bad, rss=rss, x_limit_m=1e3)
    t = [r.metrics["diverged_at_s"] for r in res]
    assert all(r.metrics["status"] == "diverged" for r in res)
    assert t[1] < t[0]  # stronger negative damping blows up sooner
    for (gains, fmax), r in zip(bad, res):
        one = simulate(force, db, gains, fmax_N=fmax, rss=rss, x_limit_m=1e3)
        _same_metrics(one.metrics, r.metrics, "diverged")


def test_kernel_batch_matches_single_kernel_state(db, rss, sea):
    """The kernels themselves, final state included (metrics use only part of it)."""
    from wectune.sim.discretise import discrete_system

    force, _ = sea
    sysd = discrete_system(db, rss, force.dt_s)
    n_in = force.t_in_s.size
    rng = np.random.default_rng(7)
    bp_in = rng.uniform(5e4, 4e5, (n_in, 6))
    sp_in = rng.uniform(-4e5, 0.0, (n_in, 6))
    fmax = np.array([math.inf, 2e5, 5e4, 2e5, 5e4, 1e5])
    # saturation modes: the paper's per-term clip, the total clip, the soft limiter, mixed
    modes = np.array([0, 0, 0, 1, 2, 1], dtype=np.int64)
    status, n_done, acc, state = _kernel.run_batch(
        sysd.phi, sysd.g0, sysd.g1, sysd.c_rad, force.fe_sim_N, force.hold_index, bp_in,
        sp_in, force.dt_s, fmax, 1e3, 1.0, modes)
    for r in range(6):
        bp = np.ascontiguousarray(bp_in[force.hold_index, r])
        sp = np.ascontiguousarray(sp_in[force.hold_index, r])
        s1, n1, acc1, state1 = _kernel.run(sysd.phi, sysd.g0, sysd.g1, sysd.c_rad,
                                           force.fe_sim_N, bp, sp, force.dt_s, fmax[r], 1e3,
                                           1.0, np.zeros((6, 0)), int(modes[r]))
        assert (s1, n1) == (status[r], n_done[r])
        assert np.array_equal(acc1, acc[r]) and np.array_equal(state1, state[:, r])


def test_empty_batch(db, rss, sea):
    assert simulate_many(sea[0], db, [], rss=rss) == []


@pytest.mark.parametrize("runs, match", [
    ([("passive", None)], "run 0: expected a PTOSchedule"),
    ([(PTOSchedule.custom(1e5), 0.0)], "run 0: fmax_N must be positive"),
    ([(PTOSchedule.custom(1e5), None), (PTOSchedule.custom(np.ones(7)), None)],
     "run 1: PTO damping: 7 samples"),
])
def test_bad_runs_are_refused_naming_the_run(db, rss, sea, runs, match):
    with pytest.raises(ParameterError, match=match):
        simulate_many(sea[0], db, runs, rss=rss)
