"""The bound against theory: the unconstrained optimum, reactive control, constant-gain sweeps,
and the optimal force replayed in the time domain."""
from __future__ import annotations

import numpy as np
import pytest

from wectune.bound import BoundConfig, constrained_optimum, replay_open_loop
from wectune.control import PTOSchedule, pto_gains
from wectune.sim import simulate

from .conftest import force_array, irregular_force, one_sided, regular_force

FMAX_N = 5e5


def bin_sum(db, fe, lo: float, hi: float) -> float:
    """Σ |Fe_k|²/(8 B_k) over the FFT bins in [lo, hi], computed without wectune.bound."""
    values = fe.values
    dt = float(fe.time[1] - fe.time[0])
    amp = one_sided(values)
    omega = 2 * np.pi * np.arange(amp.size) / (values.size * dt)
    sel = (omega >= lo * (1 - 1e-12)) & (omega <= hi * (1 + 1e-12)) & (omega > 0)
    return float(np.sum(np.abs(amp[sel]) ** 2 / (8 * db.radiation_damping_N_s_per_m(omega[sel]))))


@pytest.mark.parametrize("period_s", [6.0, 8.0, 11.0])
def test_unconstrained_regular_wave_is_the_textbook_optimum(db, period_s):
    fe = regular_force(db, period_s, 1.0, n_periods=20, samples_per_period=32)
    ds = constrained_optimum(fe, db)
    omega = 2 * np.pi / period_s
    theory = abs(db.excitation_N_per_m(omega)) ** 2 / (8 * db.radiation_damping_N_s_per_m(omega))
    assert str(ds.status.values) == "optimal"
    assert float(ds.band_lo_rad_s) <= omega <= float(ds.band_hi_rad_s)
    # 0.5 % (the tolerance).
    assert float(ds.mean_power_W) == pytest.approx(theory, rel=0.005)
    assert float(ds.unconstrained_power_W) == pytest.approx(theory, rel=0.005)


@pytest.mark.parametrize("band", [(None, None), (0.3, 2.5), (0.5, 1.5)])
def test_unconstrained_irregular_sea_is_the_bin_sum_over_the_stated_band(db, band):
    fe = irregular_force(db, n=4096, dt_s=0.5)
    ds = constrained_optimum(fe, db, BoundConfig(omega_min_rad_s=band[0],
                                                 omega_max_rad_s=band[1]))
    lo, hi = float(ds.band_lo_rad_s), float(ds.band_hi_rad_s)
    if band[0] is not None:
        assert lo >= band[0] and hi <= band[1]
    else:
        assert lo >= db.omega_rad_s[0] and hi <= db.omega_rad_s[-1]
    # The bins of the band are counted.
    assert int(ds.n_frequencies) == round((hi - lo) / (2 * np.pi / (4096 * 0.5))) + 1
    assert float(ds.mean_power_W) == pytest.approx(bin_sum(db, fe, lo, hi), rel=0.005)


def test_inactive_force_limit_reaches_the_unconstrained_optimum_iteratively(db):
    fe = irregular_force(db, n=4096, dt_s=0.5)
    free = constrained_optimum(fe, db)
    ds = constrained_optimum(fe, db, BoundConfig(fmax_N=2 * float(free.max_force_N)))
    assert str(ds.status.values) == "optimal" and int(ds.iterations) > 0
    assert float(ds.mean_power_W) == pytest.approx(float(free.mean_power_W), rel=0.005)
    assert float(ds.dual_bound_W) >= float(ds.mean_power_W) * (1 - 1e-12)


def steady_power(res, omega: float, n_periods: int = 40) -> float:
    """Mean absorbed power over the last whole periods (transient from rest excluded)."""
    ts = res.timeseries
    t = ts["time"].values
    e = ts["energy_absorbed_J"].values
    i0 = int(np.searchsorted(t, t[-1] - n_periods * 2 * np.pi / omega))
    return float((e[-1] - e[i0]) / (t[-1] - t[i0]))


def sim_regular(db, omega: float, duration_s: float = 900.0, dt_s: float = 0.1):
    t = dt_s * np.arange(int(round(duration_s / dt_s)) + 1)
    he = complex(db.excitation_N_per_m(omega))
    return force_array(np.real(he * np.exp(1j * omega * t)), dt_s)


@pytest.mark.parametrize("period_s", [6.0, 8.0])
def test_unconstrained_bound_equals_reactive_control_in_a_regular_wave(db, rss, period_s):
    omega = 2 * np.pi / period_s
    res = simulate(sim_regular(db, omega), db, schedule=pto_gains("reactive", omega, db),
                   fmax_N=None, dt_s=0.1, rss=rss, timeseries=True)
    bound = constrained_optimum(regular_force(db, period_s, 1.0, 20, 32), db)
    # 1 % (the tolerance; the simulator's radiation fit is within ~0.4 %).
    assert steady_power(res, omega) == pytest.approx(float(bound.mean_power_W), rel=0.01)


def test_force_limited_bound_bounds_every_constant_gain(db, rss):
    period_s = 8.0
    omega = 2 * np.pi / period_s
    fe_sim = sim_regular(db, omega)
    fe = regular_force(db, period_s, 1.0, 20, 32)
    b1 = float(constrained_optimum(fe, db, BoundConfig(fmax_N=FMAX_N)).mean_power_W)
    b2 = float(constrained_optimum(fe, db, BoundConfig(fmax_N=2 * FMAX_N)).mean_power_W)

    def run(bp, sp, fmax):
        res = simulate(fe_sim, db, schedule=PTOSchedule.custom(bp, sp), fmax_N=fmax,
                       dt_s=0.1, rss=rss, timeseries=True)
        assert res.ok
        return steady_power(res, omega)

    bp_pc = float(pto_gains("passive", omega, db).damping_N_s_per_m)
    rc = pto_gains("reactive", omega, db)
    bp_rc, sp_rc = float(rc.damping_N_s_per_m), float(rc.stiffness_N_per_m)
    pc = [run(f * bp_pc, 0.0, FMAX_N) for f in (0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0)]
    grid = [(fb * bp_rc, fs * sp_rc) for fb in (0.5, 1.0, 2.0, 4.0, 8.0)
            for fs in (0.0, 0.25, 0.5, 0.75, 1.0)]
    rc_full = [run(bp, sp, FMAX_N) for bp, sp in grid]       # total force up to 2 Fmax
    rc_half = [run(bp, sp, FMAX_N / 2) for bp, sp in grid]   # total force up to Fmax
    # The limit binds: the unconstrained optimum is far above.
    assert b2 < 0.9 * float(constrained_optimum(fe, db).mean_power_W)
    # A bound must bound (no allowance): PC at Fmax and RC at Fmax per term (2 Fmax in all).
    assert b1 >= max(pc)
    assert b2 >= max(rc_full)
    assert b1 >= max(rc_half)


def _replay_check(db, rss, fe, cfg):
    ds = constrained_optimum(fe, db, cfg, timeseries=True)
    assert str(ds.status.values) == "optimal"
    rep = replay_open_loop(fe, ds["pto_force_N"], db, rss=rss, dt_s=0.1)
    # 1 % on the mean power (the tolerance) and on the limits.
    assert rep["mean_power_W"] == pytest.approx(float(ds.mean_power_W), rel=0.01)
    if cfg.fmax_N is not None:
        assert rep["max_force_N"] <= 1.01 * cfg.fmax_N
    if cfg.xmax_m is not None:
        assert rep["max_excursion_m"] <= 1.01 * cfg.xmax_m
    return ds, rep


def test_optimal_force_replayed_in_the_time_domain_regular_wave(db, rss):
    fe = regular_force(db, 8.0, 1.0, 20, 32)
    ds, _ = _replay_check(db, rss, fe, BoundConfig(fmax_N=FMAX_N))
    # A stroke limit below the force-limited optimum's excursion binds, and is respected.
    xmax = 0.8 * float(ds.max_excursion_m)
    ds2, _ = _replay_check(db, rss, fe, BoundConfig(fmax_N=FMAX_N, xmax_m=xmax))
    assert float(ds2.mean_power_W) < float(ds.mean_power_W)
    assert float(ds2.max_excursion_m) == pytest.approx(xmax, rel=0.01)


def test_replay_is_the_simulators_own_discretisation(db, rss):
    # The force a simulation applied, replayed open-loop on the simulation grid, must give back
    # the simulation's motion (same discrete system, same input).
    omega = 2 * np.pi / 7.0
    fe = sim_regular(db, omega, duration_s=300.0)
    res = simulate(fe, db, schedule=pto_gains("reactive", omega, db), fmax_N=FMAX_N / 4,
                   dt_s=0.1, rss=rss, timeseries=True)
    fp = force_array(res.timeseries["pto_force_N"].values, 0.1)
    rep = replay_open_loop(fe, fp, db, rss=rss, dt_s=0.1, periodic=False)
    x_sim = res.timeseries["position_m"].values
    assert rep["dt_s"] == pytest.approx(0.1)
    np.testing.assert_allclose(rep["position_m"], x_sim, rtol=0, atol=1e-9 * np.abs(x_sim).max())
