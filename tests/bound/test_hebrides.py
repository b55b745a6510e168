"""Every real Hebrides record: the bound bounds every controller of the study, and converges.

The study of these records runs the estimators EKF, FLL and HHT on the excitation force at
the buoy's rate, with passive and reactive control at Fmax = 500 kN (each term for reactive).
Passive control is compared with the bound at Fmax, reactive control with the bound at
2 Fmax (its total force reaches the sum of its two saturated terms).
"""
from __future__ import annotations

import warnings

import pytest

from wectune.bound import BoundConfig, config_for_controller, constrained_optimum

FMAX_N = 5e5
ESTIMATORS = ("ekf", "fll", "hht")

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def forces(hebrides_dir, db):
    from wectune.hydro import OutOfGridWarning
    from wectune.waves import excitation_force, load_record

    files = sorted(hebrides_dir.glob("*.raw"))
    assert len(files) == 48
    out = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OutOfGridWarning)
        for path in files:
            rec = load_record(str(path))
            out.append((path.name, rec, excitation_force(rec, db)))
    return out


def test_bound_exceeds_every_controller_on_every_record(forces, db, rss):
    from wectune.control import pto_gains
    from wectune.estimators import make_estimator
    from wectune.sim import prepare_force, simulate_many

    for name, rec, fe in forces:
        force = prepare_force(fe, 0.1)
        runs, labels = [], []
        for est in ESTIMATORS:
            omega = make_estimator(est).estimate(fe, rec.dt_s)["omega_rad_s"].values
            for controller in ("passive", "reactive"):
                runs.append((pto_gains(controller, omega, db), FMAX_N))
                labels.append((est, controller))
        results = simulate_many(force, db, runs, rss=rss)
        bounds = {}
        for controller in ("passive", "reactive"):
            ds = constrained_optimum(fe, db, config_for_controller(controller, FMAX_N))
            assert str(ds.status.values) == "optimal", (name, controller)
            bounds[controller] = float(ds.mean_power_W)
        for (est, controller), res in zip(labels, results):
            assert res.ok, (name, est, controller)
            # A bound must bound: no allowance.
            assert bounds[controller] >= res.metrics["mean_power_W"], (name, est, controller)


def test_bound_converges_in_lower_band_edge_and_collocation_on_every_record(forces, db):
    base = BoundConfig(fmax_N=FMAX_N)
    for name, _, fe in forces:
        ref = constrained_optimum(fe, db, base)
        p = float(ref.mean_power_W)
        assert float(ref.band_lo_rad_s) == pytest.approx(0.02, abs=0.002)
        variants = {"lower edge 0.05 rad/s": base.replace(omega_min_rad_s=0.05),
                    "8 collocation points per sample": base.replace(collocation_per_sample=8)}
        for what, cfg in variants.items():
            ds = constrained_optimum(fe, db, cfg)
            assert str(ds.status.values) == "optimal", (name, what)
            # 1 % (the convergence tolerance).
            assert float(ds.mean_power_W) == pytest.approx(p, rel=0.01), (name, what)


@pytest.mark.xfail(strict=True, reason=(
    "finding: under a force limit the bound keeps growing with the PTO force's bandwidth "
    "(the optimal force tends to bang-bang, and above 3 rad/s the force's harmonics cost "
    "almost nothing since B/|Z|^2 -> 0); moving the upper edge from 4.0 (the database grid's "
    "end) to 3.6 rad/s lowers it by 0.7-1.1 %, above 1 % on 11 of the 48 records"))
def test_bound_converges_in_upper_band_edge_on_every_record(forces, db):
    base = BoundConfig(fmax_N=FMAX_N)
    for name, _, fe in forces:
        ref = constrained_optimum(fe, db, base)
        assert float(ref.band_hi_rad_s) == pytest.approx(4.0, abs=0.01)
        ds = constrained_optimum(fe, db, base.replace(omega_max_rad_s=3.6))
        # 1 % (the convergence tolerance) for a 10 % narrower band.
        assert float(ds.mean_power_W) == pytest.approx(float(ref.mean_power_W), rel=0.01), name
