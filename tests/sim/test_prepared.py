"""prepare_force() and reused gains: the same numbers as the one-call path, bit for bit."""
from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from wectune.control import pto_gains
from wectune.errors import ParameterError
from wectune.sim import PreparedForce, prepare_force, simulate

from .conftest import force_array, irregular_force

RECORD_DT_S = 0.78125
#: Keys that are wall-clock times, not results.
TIMINGS = ("elapsed_s", "model_setup_s")


def _same_metrics(a: dict, b: dict) -> None:
    """Every metric equal exactly (NaN equal to NaN); timings excepted."""
    assert set(a) == set(b)
    for key in a:
        if key in TIMINGS:
            continue
        va, vb = a[key], b[key]
        if isinstance(va, float) and math.isnan(va):
            assert isinstance(vb, float) and math.isnan(vb), key
        else:
            assert va == vb, key


@pytest.fixture(scope="module")
def sea(db):
    fe = irregular_force(db, 600.0, RECORD_DT_S, hs_m=3.0)
    t = fe["time"].values
    w = 0.8 + 0.1 * np.sin(2 * np.pi * t / 97.0)
    w[10] = np.nan  # a dropout, held from the previous estimate and counted
    est = xr.Dataset({"omega_rad_s": ("time", w, {"units": "rad/s"})},
                     coords={"time": ("time", t, {"units": "s"})})
    return fe, w, est


@pytest.mark.parametrize("controller", ["passive", "reactive"])
@pytest.mark.parametrize("fmax_N", [None, 2e5])
@pytest.mark.parametrize("kind", ["dataset", "array", "constant"])
def test_prepared_force_gives_identical_metrics(db, rss, sea, controller, fmax_N, kind):
    fe, w, est = sea
    omega = {"dataset": est["omega_rad_s"].values, "array": w, "constant": 0.75}[kind]
    prepared = prepare_force(fe)
    raw = simulate(fe, db, pto_gains(controller, omega, db), fmax_N=fmax_N, rss=rss)
    for _ in range(2):  # reused: the prepared force is not consumed or changed by a run
        again = simulate(prepared, db, pto_gains(controller, omega, db), fmax_N=fmax_N,
                         rss=rss)
        _same_metrics(raw.metrics, again.metrics)
    if fmax_N is not None and controller == "passive" and kind == "dataset":
        assert raw.metrics["n_saturated_damping"] > 0  # the limit is active in this case
    # The dropout at sample 10 is in the series only (not in the constant).
    assert raw.metrics["n_clamped"] == (1 if kind in ("dataset", "array") else 0)


def test_prepared_force_gives_identical_time_series(db, rss, sea):
    fe, _, est = sea
    omega = est["omega_rad_s"].values
    a = simulate(fe, db, pto_gains("reactive", omega, db), fmax_N=3e5, rss=rss,
                 timeseries=True)
    b = simulate(prepare_force(fe), db, pto_gains("reactive", omega, db), fmax_N=3e5,
                 rss=rss, timeseries=True)
    xr.testing.assert_identical(a.timeseries, b.timeseries)
    b.timeseries["excitation_force_N"].values[0] = 1.0  # a user's copy, not the cache


def test_prepared_force_is_read_only_and_on_the_simulation_grid(sea):
    fe, _, _ = sea
    p = prepare_force(fe, dt_s=0.1)
    assert isinstance(p, PreparedForce)
    assert p.factor == 8 and p.dt_s == pytest.approx(RECORD_DT_S / 8, rel=1e-15)
    assert p.n_sim == (fe.size - 1) * 8 + 1
    # Band-limited interpolation passes through the samples (to FFT rounding, 1e-9 of peak).
    np.testing.assert_allclose(p.fe_sim_N[:: p.factor], fe.values, rtol=0,
                               atol=1e-9 * np.max(np.abs(fe.values)))
    for arr in (p.fe_sim_N, p.values_N, p.t_sim_s, p.hold_index):
        with pytest.raises(ValueError):
            arr[0] = 0.0


def test_prepared_force_with_another_step_is_prepared_again(db, rss, sea):
    fe, w, _ = sea
    p = prepare_force(fe, dt_s=0.1)
    schedule = pto_gains("passive", w, db)
    a = simulate(fe, db, schedule, dt_s=0.05, rss=rss)
    b = simulate(p, db, schedule, dt_s=0.05, rss=rss)
    assert b.metrics["dt_s"] == pytest.approx(RECORD_DT_S / 16, rel=1e-15)
    _same_metrics(a.metrics, b.metrics)
    # Without dt_s, a prepared force keeps the step it was prepared for.
    c = simulate(prepare_force(fe, dt_s=0.05), db, schedule, rss=rss)
    _same_metrics(a.metrics, c.metrics)


@pytest.mark.parametrize("controller", ["passive", "reactive"])
def test_gains_computed_once_give_the_same_run(db, rss, sea, controller):
    fe, w, _ = sea
    p = prepare_force(fe)
    schedule = pto_gains(controller, w, db)
    for fmax_N in (None, 2e5):
        a = simulate(fe, db, pto_gains(controller, w, db), fmax_N=fmax_N, rss=rss)
        b = simulate(p, db, schedule, fmax_N=fmax_N, rss=rss)
        _same_metrics(a.metrics, b.metrics)
        assert math.isfinite(b.metrics["energy_absorbed_J"])
        assert b.metrics["n_clamped"] == 1


def test_prepare_force_refuses_bad_forces():
    values = np.ones(50)
    values[3] = np.inf
    with pytest.raises(ParameterError, match="non-finite"):
        prepare_force(force_array(values, 0.1))
    with pytest.raises(ParameterError, match="at least 2 are needed"):
        prepare_force(np.ones(1))
    with pytest.raises(ParameterError, match="dt_s"):
        prepare_force(force_array(np.ones(50), 0.5), dt_s=0.0)


def test_discretisation_from_the_disk_cache_is_bit_identical(db, rss, tmp_path, monkeypatch):
    """A new process reads the discretised system from the cache: the same matrices."""
    import numpy as np

    from wectune.sim.discretise import discretise, discretise_cached

    monkeypatch.setenv("WECTUNE_CACHE_DIR", str(tmp_path))
    args = (db.mass_kg + db.added_mass_inf_kg, db.hydrostatic_stiffness_N_per_m, rss, 0.0977)
    fresh = discretise(*args)
    first = discretise_cached(*args)
    assert len(list((tmp_path / "discrete").glob("*.npz"))) == 1
    again = discretise_cached(*args)
    for a, b in ((fresh, first), (fresh, again)):
        for name in ("phi", "g0", "g1", "c_rad"):
            assert np.array_equal(getattr(a, name), getattr(b, name))
        assert (a.dt_s, a.inertia_kg, a.stiffness_N_per_m) == \
            (b.dt_s, b.inertia_kg, b.stiffness_N_per_m)
    discretise_cached(*args[:3], 0.05)  # another step: another entry
    assert len(list((tmp_path / "discrete").glob("*.npz"))) == 2


def test_a_simulation_larger_than_the_available_memory_is_refused(monkeypatch):
    """Checked before anything is allocated: a ParameterError naming the step and the need."""
    from wectune import resources
    from wectune.errors import ParameterError
    from wectune.sim import prepare_force

    fe = np.sin(np.linspace(0, 100, 2304)) * 1e5
    monkeypatch.setattr(resources, "available_memory_bytes", lambda: 10_000)
    with pytest.raises(ParameterError, match=r"needs about .* GiB; .* are available"):
        prepare_force(fe, dt_s=0.1)
    monkeypatch.setattr(resources, "available_memory_bytes", lambda: None)
    assert prepare_force(fe, dt_s=0.1).n_sim == 2304
