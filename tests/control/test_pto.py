"""PTO laws: the gain formulas, clamping of ω̂ and constant tuning."""
from __future__ import annotations

import numpy as np
import pytest

from wectune.control import constant_tuning_frequency, pto_gains
from wectune.errors import ParameterError
from wectune.hydro import load_database


@pytest.fixture(scope="module")
def db():
    return load_database()


def test_passive_gain_is_the_intrinsic_impedance_magnitude(db):
    w = np.array([0.5, 0.8, 1.1, 1.6])
    sched = pto_gains("passive", w, db)
    m, S = db.mass_kg, db.hydrostatic_stiffness_N_per_m
    z = db.radiation_damping_N_s_per_m(w) + 1j * (w * (m + db.added_mass_kg(w)) - S / w)
    np.testing.assert_allclose(sched.damping_N_s_per_m, np.abs(z), rtol=1e-12)
    np.testing.assert_array_equal(sched.stiffness_N_per_m, 0.0)
    assert sched.n_clamped == 0


def test_passive_gain_at_resonance_is_the_radiation_damping(db):
    wn = db.natural_frequency_rad_s()
    sched = pto_gains("passive", wn, db)
    # At resonance the reactance vanishes, so Bp = B(ωn) (rel. 1e-6: root-finding tolerance).
    assert sched.damping_N_s_per_m == pytest.approx(db.radiation_damping_N_s_per_m(wn),
                                                    rel=1e-6)


def test_reactive_gains_cancel_the_reactance(db):
    w = np.linspace(0.4, 2.0, 9)
    sched = pto_gains("reactive", w, db)
    m, S = db.mass_kg, db.hydrostatic_stiffness_N_per_m
    A = db.added_mass_kg(w)
    np.testing.assert_allclose(sched.damping_N_s_per_m, db.radiation_damping_N_s_per_m(w),
                               rtol=1e-12)
    # Total reactance ω(m + A) − (S + Sp)/ω must be zero (to rounding).
    reactance = w * (m + A) - (S + sched.stiffness_N_per_m) / w
    np.testing.assert_allclose(reactance, 0.0, atol=1e-9 * S)
    assert sched.stiffness_N_per_m[0] < 0 < sched.stiffness_N_per_m[-1]


def test_out_of_grid_and_nonfinite_are_clamped_and_counted(db):
    lo, hi = db.omega_min, db.omega_max
    w = np.array([np.nan, 0.8, 1e-4, np.nan, 50.0, np.inf, -np.inf, 0.9])
    sched = pto_gains("passive", w, db)
    used = sched.omega_used_rad_s
    assert np.all(np.isfinite(sched.damping_N_s_per_m))
    assert sched.n_clamped == 6 and sched.n_nonfinite == 4
    # Leading NaN -> natural frequency; later NaN -> last finite (clamped) estimate.
    assert used[0] == pytest.approx(db.natural_frequency_rad_s())
    assert used[2] == lo and used[3] == lo
    assert used[4] == hi and used[5] == hi and used[6] == lo
    assert used[1] == 0.8 and used[7] == 0.9


def test_scalar_in_scalar_out(db):
    sched = pto_gains("reactive", 1.0, db)
    assert np.ndim(sched.damping_N_s_per_m) == 0
    assert np.ndim(sched.stiffness_N_per_m) == 0


def test_unknown_controller_is_a_clear_error(db):
    with pytest.raises(ParameterError, match="controller 'latching'"):
        pto_gains("latching", 1.0, db)


def test_constant_tuning_frequency():
    stats = {"omega_p": 0.52, "omega_e": 0.59, "omega_1": 0.70}
    assert constant_tuning_frequency("wp", stats) == 0.52
    assert constant_tuning_frequency("we", stats) == 0.59
    assert constant_tuning_frequency("w1", stats) == 0.70
    assert constant_tuning_frequency("0.8", {}) == 0.8
    for bad in ("w2", "-1", "nan", "abc"):
        with pytest.raises(ParameterError):
            constant_tuning_frequency(bad, stats)
