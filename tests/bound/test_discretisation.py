"""The discretisation: agreement with a general QP solver, collocation density, windows, band."""
from __future__ import annotations

import pytest

from wectune.bound import BoundConfig, constrained_optimum, replay_open_loop

FMAX_N = 5e5


@pytest.fixture(scope="module")
def hebrides_fe(hebrides_dir, db):
    from wectune.waves import excitation_force, load_record

    path = sorted(hebrides_dir.glob("*.raw"))[0]
    return excitation_force(load_record(str(path)), db)


def test_admm_agrees_with_an_interior_point_solver(db, hebrides_fe):
    pytest.importorskip("clarabel")
    from wectune.bound.dense import dense_qp, solve_dense

    fe = hebrides_fe.isel(time=slice(0, 192))          # 2.5 minutes: small enough to be dense
    cfg = BoundConfig(fmax_N=FMAX_N, xmax_m=2.0)
    ds = constrained_optimum(fe, db, cfg)
    ref = solve_dense(dense_qp(fe, db, cfg), "clarabel")
    assert ref["status"] == "Solved"
    # The ADMM stops at a 1e-4 relative gap: the same optimum within 2e-4.
    assert float(ds.mean_power_W) == pytest.approx(ref["mean_power_W"], rel=2e-4)
    assert float(ds.dual_bound_W) >= ref["mean_power_W"] * (1 - 1e-6)


def test_collocation_density_converges_and_the_violation_is_reported_truthfully(db, rss,
                                                                                hebrides_fe):
    base = BoundConfig(fmax_N=FMAX_N)
    runs = {n: constrained_optimum(hebrides_fe, db, base.replace(collocation_per_sample=n),
                                   timeseries=True) for n in (4, 16)}
    p4, p16 = (float(runs[n].mean_power_W) for n in (4, 16))
    # 1 % (the convergence tolerance).
    assert p4 == pytest.approx(p16, rel=0.01)
    v4, v16 = (float(runs[n].force_violation_rel) for n in (4, 16))
    assert v16 < v4
    # What the time domain shows between the samples is what the result reports (0.5 %).
    rep = replay_open_loop(hebrides_fe, runs[4]["pto_force_N"], db, rss=rss, dt_s=0.05)
    assert rep["max_force_N"] == pytest.approx(float(runs[4].max_force_N), rel=0.005)
    assert rep["mean_power_W"] == pytest.approx(p4, rel=0.01)


def test_windows_converge_to_the_whole_record(db, hebrides_fe):
    n = 2048                                            # 1600 s, divisible into 2 and 4
    fe = hebrides_fe.isel(time=slice(0, n))
    dt = float(fe.time[1] - fe.time[0])
    whole = float(constrained_optimum(fe, db, BoundConfig(fmax_N=FMAX_N)).mean_power_W)
    for parts in (2, 4):
        ds = constrained_optimum(fe, db, BoundConfig(fmax_N=FMAX_N, window_s=n // parts * dt))
        assert int(ds.n_windows) == parts
        assert float(ds.duration_s) == pytest.approx(n * dt)
        powers = ds.window_mean_power_W.values
        assert float(ds.mean_power_W) == pytest.approx(powers.mean(), rel=1e-12)
        # Windows of 400 s and more: each period assumption costs below 1 %.
        assert float(ds.mean_power_W) == pytest.approx(whole, rel=0.01)


def test_force_limited_bound_hardly_depends_on_the_lower_band_edge(db, hebrides_fe):
    cfg = BoundConfig(fmax_N=FMAX_N)
    wide = constrained_optimum(hebrides_fe, db, cfg)
    narrow = constrained_optimum(hebrides_fe, db, cfg.replace(omega_min_rad_s=0.05))
    assert float(wide.band_lo_rad_s) < 0.03 < 0.05 <= float(narrow.band_lo_rad_s)
    # 1 %, while the unconstrained optimum changes by far more (its low bins dominate).
    assert float(narrow.mean_power_W) == pytest.approx(float(wide.mean_power_W), rel=0.01)
    free_wide = float(constrained_optimum(hebrides_fe, db).mean_power_W)
    free_narrow = float(constrained_optimum(
        hebrides_fe, db, BoundConfig(omega_min_rad_s=0.05)).mean_power_W)
    assert free_wide > 1.05 * free_narrow
