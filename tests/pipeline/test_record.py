"""run_record: the one composition of the per-record work, its units and its CWR."""
from __future__ import annotations

import dataclasses
import math
import pickle

import numpy as np
import pytest

from wectune.pipeline import CaseSet, context_of, load_context, parse_estimator, run_record
from wectune.pipeline.schema import TIMING_METRICS
from wectune.study.config import default_config
from wectune.waves import load_record

#: The units every numeric variable of a per-record dataset must carry, written out here
#: independently of the package's own tables.
EXPECTED_UNITS = {
    "cwr": "1", "energy_absorbed_J": "J", "mean_power_W": "W", "p2a": "1",
    "max_force_N": "N", "max_power_W": "W", "max_excursion_m": "m",
    "max_velocity_m_s": "m/s", "reactive_energy_net_J": "J", "reactive_energy_gross_J": "J",
    "reactive_ratio": "1", "energy_excitation_J": "J", "energy_radiated_J": "J",
    "energy_stored_change_J": "J", "energy_balance_rel_error": "1", "n_clamped": "1",
    "n_nonfinite": "1", "n_saturated_damping": "1", "n_saturated_spring": "1",
    "diverged_at_s": "s", "duration_s": "s", "dt_s": "s", "n_steps": "1", "elapsed_s": "s",
    "model_setup_s": "s", "omega_hat_mean": "rad/s", "omega_hat_p05": "rad/s",
    "omega_hat_p95": "rad/s", "n_clamped_estimate": "1", "Hs_m": "m", "Hm0_m": "m", "Te_s": "s", "Tp_s": "s",
    "Tm01_s": "s", "spectral_width": "1", "omega_p": "rad/s",
    "omega_e": "rad/s", "omega_1": "rad/s", "force_omega_e": "rad/s",
    "force_omega_1": "rad/s", "wave_power_W_per_m": "W/m", "wave_spectrum": "m^2 s/rad",
    "force_spectrum": "N^2 s/rad", "record_fs_hz": "Hz", "record_n_samples": "1",
    "record_duration_s": "s", "record_mean_after_s": "s",
    "observer_goodness_of_fit": "1", "observer_rms_error_N": "N",
    "stroke_limit_m": "m", "stroke_exceedance_fraction": "1",
    "bound_mean_power_W": "W", "bound_fmax_N": "N", "bound_xmax_m": "m",
    "bound_max_force_N": "N", "bound_max_excursion_m": "m", "bound_duality_gap_rel": "1",
    "bound_max_violation_rel": "1", "bound_unconstrained_power_W": "W",
    "bound_band_lo_rad_s": "rad/s", "bound_band_hi_rad_s": "rad/s", "bound_n_frequencies": "1",
    "bound_solve_s": "s", "bound_cwr": "1", "fraction_of_bound": "1",
    # coordinates
    "fmax_N": "N", "omega": "rad/s",
}
#: Text variables: no units.
TEXT_VARS = {"status", "record_key", "record_status", "record_reason", "record_source",
             "record_label", "record_station", "record_start_time", "record_quality",
             "record_stamp", "estimator", "estimator_method", "estimator_information", "estimator_uses",
             "controller", "constraint", "bound_status", "bound_set",
             "record"}


def check_units(ds) -> None:
    """Every variable and coordinate of ``ds`` has the expected units (or is text)."""
    names = set(ds.data_vars) | set(ds.coords)
    unknown = names - set(EXPECTED_UNITS) - TEXT_VARS
    assert not unknown, f"variables without an expected unit: {sorted(unknown)}"
    for name in names - TEXT_VARS:
        assert ds[name].attrs.get("units") == EXPECTED_UNITS[name], \
            (name, ds[name].attrs.get("units"))
        assert ds[name].dtype.kind in "fiu", name


@pytest.fixture(scope="module")
def context():
    return load_context()


def _cases(**kw):
    cfg = default_config()
    return dataclasses.replace(cfg.cases, **kw)


def test_every_variable_carries_its_units(context):
    ds = run_record(load_record("builtin:S2"), _cases(), context).dataset
    check_units(ds)
    assert ds["max_velocity_m_s"].attrs["units"] == "m/s"


def test_run_record_is_deterministic_and_picklable(context):
    cases = _cases(estimators=default_config().estimators[:2])  # EKF, FLL: quick
    rec = load_record("builtin:S3")
    a = run_record(rec, cases, context)
    b = pickle.loads(pickle.dumps(run_record(*pickle.loads(pickle.dumps((rec, cases))),
                                             context)))
    timings = [v for v in TIMING_METRICS if v in a.dataset]
    assert timings, "the simulator's timings should be carried with the metrics"
    assert a.dataset.drop_vars(timings).identical(b.dataset.drop_vars(timings))
    assert a.dataset["record_key"].item() == rec.content_hash()


def test_cwr_is_mean_power_over_width_times_wave_power(context):
    ds = run_record(load_record("builtin:S1"), _cases(), context).dataset
    width = 2.0 * context.db.radius_m
    expected = ds["mean_power_W"] / (width * float(ds["wave_power_W_per_m"]))
    ok = ds["status"] == "ok"
    np.testing.assert_array_equal(ds["cwr"].where(ok).values, expected.where(ok).values)
    assert context.characteristic_width_m == 10.0


def test_body_without_a_radius_has_the_width_of_its_waterplane(context):
    """A database that gives no width nor radius (a plain Capytaine dataset): its CWR refers
    to the diameter of the circle of its waterplane area S/(rho g); the energies are the
    same."""
    from wectune.hydro import HydroDatabase

    db = context.db
    ds = db.dataset.copy()
    ds.attrs = {k: v for k, v in ds.attrs.items()
                if k not in ("radius_m", "characteristic_width_m")}
    bare = context_of(HydroDatabase(ds, "plain"), rss=context.rss)
    width = 2 * math.sqrt(db.hydrostatic_stiffness_N_per_m
                          / (db.rho_kg_m3 * db.g_m_s2 * math.pi))
    assert bare.characteristic_width_m == pytest.approx(width, rel=1e-15)
    assert "waterplane" in bare.characteristic_width_source
    cases = CaseSet.single(parse_estimator("const:we"), "passive", 5e5)
    rec = load_record("builtin:S1")
    a = run_record(rec, cases, context).dataset
    b = run_record(rec, cases, bare).dataset
    np.testing.assert_array_equal(a["energy_absorbed_J"].values, b["energy_absorbed_J"].values)
    np.testing.assert_allclose(b["cwr"].values, a["cwr"].values * 10.0 / width, rtol=1e-12)


def test_a_record_fails_on_its_own_with_its_reason(context):
    """execute() turns a record's error into a failed outcome naming it; nothing raises."""
    from wectune.pipeline.tasks import ContextSpec, RecordTask, execute
    from wectune.waves.record import SeaRecord

    flat = SeaRecord(np.zeros(2304), 1.28, source="flat")
    out = execute(RecordTask(spec="flat", record=flat), _cases(), ContextSpec())
    assert out.status == "failed" and out.reason.startswith("DataError: ")
    assert "no energy" in out.reason and out.info["record_key"] == flat.content_hash()
    missing = execute(RecordTask(spec="/no/such/file.raw"), _cases(), ContextSpec())
    assert missing.status == "failed" and "/no/such/file.raw" in missing.reason
    assert missing.label == "file"
