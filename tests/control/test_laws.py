"""Constraint-aware PTO laws and smooth saturations (wectune.control, docs/physics.md,
"Constraint-aware tuning").

What is asserted (tolerances fixed before the runs):

* per update, the closed forms are the optimum of the monochromatic problem: they meet their
  limits (relative 1e-9) and absorb at least the best of a dense grid of feasible PTO
  settings (relative 1e-9 slack for rounding), never more than |F|²/(8B);
* without limits they are the paper's RC / PC, bit for bit (gains and simulations);
* on irregular seas (a JONSWAP force and a Hebrides record) |fp| ≤ Fmax at every step for
  every new law (relative 1e-9), and the energy balance holds (0.5 %, the simulator's test);
* regular wave, binding force limit: reactive-opt at the peak force the paper's saturated RC
  reaches absorbs at least as much as that RC, and at most the constrained optimum (the
  bound's certified dual value) at the same limit; under a binding stroke limit its
  steady-state excursion is within Xmax (2 %: the transient from rest is left out).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from wectune.control import ALL_CONTROLLERS, CONSTRAINED_CONTROLLERS, pto_gains
from wectune.control import _laws
from wectune.errors import ParameterError
from wectune.sim import simulate
from tests.sim.conftest import irregular_force, regular_force

CONSTRAINED = CONSTRAINED_CONTROLLERS


def _impedance(db, w):
    a = float(db.added_mass_kg(w))
    b = float(db.radiation_damping_N_s_per_m(w))
    x = w * (db.mass_kg + a) - db.hydrostatic_stiffness_N_per_m / w
    return a, b, x


def _monochromatic(b, x, w, amp, bp, sp):
    """(P, |Fp|, |X|) of a PTO Bp, Sp in a wave of excitation amplitude amp at w."""
    zi = complex(b, x)
    zp = complex(bp, -sp / w)
    v = amp / (zi + zp)
    return 0.5 * bp * abs(v) ** 2, abs(zp * v), abs(v) / w


# (omega, amplitude N, Fmax N, Xmax m): no limit binding, force, stroke, both, neither
# feasible, below and above the natural frequency
CASES = [(0.8, 2e5, 5e6, 50.0), (0.8, 5e5, 2e5, 50.0), (0.7, 5e5, 5e6, 1.0),
         (0.6, 6e5, 3e5, 1.5), (0.5, 2e6, 2e5, 0.2), (1.4, 4e5, 1e5, 0.5),
         (1.1, 1e6, 4e5, 3.0)]


@pytest.mark.parametrize("w,amp,fmax,xmax", CASES)
def test_reactive_closed_form_is_the_constrained_optimum(db, w, amp, fmax, xmax):
    a, b, x = _impedance(db, w)
    sp_rc = w * w * (db.mass_kg + a) - db.hydrostatic_stiffness_N_per_m
    bp, sp, bind = _laws.reactive_optimum(w, b, x, sp_rc, amp, fmax, w * xmax)
    assert bp >= 0.0
    p, f, xa = _monochromatic(b, x, w, amp, bp, sp)
    assert p <= amp * amp / (8 * b) * (1 + 1e-12)
    if bind != 4:
        assert f <= fmax * (1 + 1e-9) and xa <= xmax * (1 + 1e-9)
    # every velocity phasor V is reached by some Bp >= 0, Sp: search V on a dense grid
    zi = complex(b, x)
    # the grid spans the bounding box of the feasible set (disc 1 ∩ disc 2; disc 1 alone
    # when they do not meet)
    c1, r1 = amp / zi, fmax / abs(zi)
    lo_re, hi_re = c1.real - r1, c1.real + r1
    lo_im, hi_im = c1.imag - r1, c1.imag + r1
    if bind != 4:
        r2 = w * xmax
        lo_re, hi_re = max(lo_re, -r2), min(hi_re, r2)
        lo_im, hi_im = max(lo_im, -r2), min(hi_im, r2)
    if not math.isfinite(r1):
        lo_re, hi_re, lo_im, hi_im = -2 * amp / b, 2 * amp / b, -2 * amp / b, 2 * amp / b
    re, im = np.meshgrid(np.linspace(lo_re, hi_re, 1601), np.linspace(lo_im, hi_im, 1601))
    v = re + 1j * im
    power = 0.5 * np.real(amp * np.conj(v)) - 0.5 * b * np.abs(v) ** 2
    if bind == 4:
        # the limits cannot both hold: the force limit is kept, the motion made smallest
        ok = np.abs(amp - zi * v) <= fmax
        assert f <= fmax * (1 + 1e-9)
        assert abs(amp / (zi + complex(bp, -sp / w))) <= np.abs(v[ok]).min() * (1 + 1e-9)
        return
    ok = (np.abs(amp - zi * v) <= fmax) & (np.abs(v) <= w * xmax)
    assert ok.any()
    best = power[ok].max()
    assert p >= best * (1 - 1e-9)
    assert p <= best * 1.01   # the grid is fine enough to come within 1 %


@pytest.mark.parametrize("w,amp,fmax,xmax", CASES)
def test_passive_closed_form_is_the_constrained_optimum(db, w, amp, fmax, xmax):
    a, b, x = _impedance(db, w)
    bp_pc = math.hypot(b, x)
    bp, bind = _laws.passive_optimum(b, x, bp_pc, amp, fmax, w * xmax)
    p, f, xa = _monochromatic(b, x, w, amp, bp, 0.0)
    grid = np.geomspace(1e2, 1e9, 400001)
    v = amp / np.abs(complex(b, x) + grid)
    power = 0.5 * grid * v ** 2
    if bind == 4:
        assert f <= fmax * (1 + 1e-9)
        assert grid[grid * v <= fmax].max() <= bp * (1 + 1e-5)
        return
    assert f <= fmax * (1 + 1e-9) and xa <= xmax * (1 + 1e-9)
    ok = (grid * v <= fmax) & (v / w <= xmax)
    assert p >= power[ok].max() * (1 - 1e-9)


def test_without_limits_the_laws_are_the_papers(db):
    rng = np.random.default_rng(5)
    w = rng.uniform(0.3, 2.0, 500)
    amp = rng.uniform(0.0, 2e6, 500)
    for law, paper in (("reactive-opt", "reactive"), ("passive-opt", "passive")):
        g = pto_gains(law, w, db, amplitude_N=amp, fmax_N=None, xmax_m=math.inf)
        ref = pto_gains(paper, w, db)
        assert np.array_equal(g.damping_N_s_per_m, ref.damping_N_s_per_m)
        assert np.array_equal(g.stiffness_N_per_m, ref.stiffness_N_per_m)
        assert g.n_binding == 0


def test_without_limits_the_simulations_are_the_papers(db, rss):
    fe = irregular_force(db, 600.0, 0.5, hs_m=2.0)
    w = 0.75
    for law, paper in (("reactive-opt", "reactive"), ("passive-opt", "passive"),
                       ("reactive-total", "reactive"), ("reactive-soft", "reactive")):
        g = pto_gains(law, w, db, amplitude_N=3e5, fmax_N=None, xmax_m=math.inf)
        m = simulate(fe, db, g, fmax_N=None, rss=rss).metrics
        ref = simulate(fe, db, pto_gains(paper, w, db), fmax_N=None, rss=rss).metrics
        assert m["energy_absorbed_J"] == ref["energy_absorbed_J"]
        assert m["max_force_N"] == ref["max_force_N"]


@pytest.fixture(scope="module")
def seas(db, hebrides_dir):
    from wectune.waves import excitation_force, load_record

    rec = load_record(str(sorted(p for p in hebrides_dir.iterdir()
                                 if p.suffix == ".raw")[10]))
    return {"jonswap": irregular_force(db, 1800.0, 0.5, hs_m=3.0, omega_p=0.7, seed=11),
            "hebrides": excitation_force(rec, db)}


@pytest.mark.parametrize("sea", ["jonswap", "hebrides"])
@pytest.mark.parametrize("controller", CONSTRAINED)
@pytest.mark.parametrize("method", ["ekf", "hht"])
def test_force_limit_on_irregular_seas(db, rss, seas, sea, controller, method):
    from wectune.estimators import make_estimator

    fe = seas[sea]
    est = make_estimator(method).estimate(fe)
    fmax = 3e5
    g = pto_gains(controller, est["omega_rad_s"].values, db,
                  amplitude_N=est["amplitude"].values, fmax_N=fmax)
    res = simulate(fe, db, g, fmax_N=fmax, rss=rss, timeseries=True)
    m = res.metrics
    assert m["status"] == "ok"
    fp = res.timeseries["pto_force_N"].values
    assert np.max(np.abs(fp)) <= fmax * (1 + 1e-9)
    assert m["max_force_N"] <= fmax * (1 + 1e-9)
    assert abs(m["energy_balance_rel_error"]) <= 5e-3
    if controller == "reactive-soft":
        assert np.max(np.abs(fp)) < fmax


def test_regular_wave_binding_force_limit_against_rc_and_the_bound(db, rss):
    from wectune.bound import BoundConfig, constrained_optimum

    w = 2 * np.pi / 8
    fe = regular_force(db, w, 1.0, 400.0, 0.5)
    amp = abs(complex(db.excitation_N_per_m(w)))
    fmax_term = 2e5   # binding: the unconstrained RC force is about 2.3 MN
    rc = simulate(fe, db, pto_gains("reactive", w, db), fmax_N=fmax_term, rss=rss).metrics
    assert rc["n_saturated_damping"] + rc["n_saturated_spring"] > 0
    f_same = rc["max_force_N"]   # the total force the paper's RC actually reaches
    opt = simulate(fe, db, pto_gains("reactive-opt", w, db, amplitude_N=amp, fmax_N=f_same,
                                     xmax_m=math.inf), fmax_N=f_same, rss=rss).metrics
    assert opt["max_force_N"] <= f_same * (1 + 1e-9)
    assert opt["mean_power_W"] >= rc["mean_power_W"]
    bound = constrained_optimum(fe, db, BoundConfig(fmax_N=f_same))
    assert str(bound["status"].item()) == "optimal"
    assert opt["mean_power_W"] <= float(bound["dual_bound_W"])


def test_regular_wave_binding_stroke_limit(db, rss):
    w = 0.9
    fe = regular_force(db, w, 1.5, 600.0, 0.5)
    amp = 1.5 * abs(complex(db.excitation_N_per_m(w)))
    xmax = 1.0
    g = pto_gains("reactive-opt", w, db, amplitude_N=amp, fmax_N=None, xmax_m=xmax)
    assert g.n_binding == 1
    res = simulate(fe, db, g, fmax_N=None, rss=rss, timeseries=True)
    ts = res.timeseries
    late = ts["time"].values > 300.0
    assert np.max(np.abs(ts["position_m"].values[late])) <= xmax * 1.02
    # and the stroke is used: the law does not give away more than it must
    assert np.max(np.abs(ts["position_m"].values[late])) >= xmax * 0.98


def test_amplitude_scale_parameter(db):
    from wectune.pipeline.cases import parse_controller

    assert parse_controller("Reactive-Opt:amplitude_scale=0.70") == \
        "reactive-opt:amplitude_scale=0.7"
    assert parse_controller("passive-opt:amplitude_scale=1") == "passive-opt"
    for bad in ("passive:amplitude_scale=0.7", "reactive-opt:amplitude_scale=0",
                "reactive-opt:scale=0.7", "reactive-opt:amplitude_scale"):
        with pytest.raises(ParameterError):
            parse_controller(bad)
    rng = np.random.default_rng(9)
    w = rng.uniform(0.4, 1.6, 300)
    amp = rng.uniform(1e4, 1.5e6, 300)
    for law in ("reactive-opt", "passive-opt"):
        a = pto_gains(f"{law}:amplitude_scale=0.7", w, db, amplitude_N=amp, fmax_N=4e5)
        b = pto_gains(law, w, db, amplitude_N=0.7 * amp, fmax_N=4e5)
        assert np.array_equal(a.damping_N_s_per_m, b.damping_N_s_per_m)
        assert np.array_equal(a.stiffness_N_per_m, b.stiffness_N_per_m)
        assert a.saturation == b.saturation == "total"


def test_names_and_errors(db):
    from wectune.pipeline.cases import parse_controller

    for name in ALL_CONTROLLERS:
        assert parse_controller(name.upper()) == name
    with pytest.raises(ParameterError, match="amplitude"):
        pto_gains("reactive-opt", 0.8, db)
    with pytest.raises(ParameterError, match="xmax_m"):
        pto_gains("reactive-opt", 0.8, db, amplitude_N=1e5, xmax_m=-1.0)
    with pytest.raises(ParameterError, match="expected 1 or 3"):
        pto_gains("passive-opt", [0.8, 0.9, 1.0], db, amplitude_N=[1e5, 2e5])
    with pytest.raises(ParameterError, match="not one of"):
        pto_gains("reactive-best", 0.8, db)


def test_pipeline_runs_every_law_with_its_bound(db):
    """run_record: every law, a tracking and a constant tuning, the bound at each law's
    comparison limit (Fmax for the new laws, whose total force is limited to it)."""
    from wectune.pipeline import CaseSet, ConstraintSpec, load_context, run_record
    from wectune.pipeline.cases import BoundSpec, estimator_spec, parse_estimator
    from wectune.waves import load_record

    cases = CaseSet((estimator_spec("ekf"), parse_estimator("const:we")),
                    ("reactive", "reactive-opt", "passive-opt:amplitude_scale=0.8",
                     "reactive-total", "reactive-soft"),
                    (ConstraintSpec("500kN", 5e5),), bound=BoundSpec())
    ds = run_record(load_record("builtin:S2"), cases, load_context()).dataset
    for c in cases.controllers:
        for e in ("EKF", "const-omega_e"):
            one = ds.sel(estimator=e, controller=c, constraint="500kN")
            assert str(one["status"].item()) == "ok"
            if c != "reactive":
                assert float(one["max_force_N"]) <= 5e5 * (1 + 1e-9)
    assert float(ds["bound_fmax_N"].sel(controller="reactive-opt").max()) == 5e5
    assert float(ds["bound_fmax_N"].sel(controller="reactive").max()) == 1e6
    frac = ds["fraction_of_bound"].sel(controller="reactive-opt", estimator="EKF")
    assert 0.0 < float(frac.max()) <= 1.0
