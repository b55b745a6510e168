"""The simulator against frequency-domain theory in regular waves (steady state)."""
from __future__ import annotations

import numpy as np
import pytest

from wectune.control import PTOSchedule, pto_gains
from wectune.sim import simulate

from .conftest import regular_force

DT_S = 0.1
DURATION_S = 900.0
A_M = 1.0  # wave amplitude


def steady_power(res, omega: float, n_periods: int = 40) -> float:
    """Mean absorbed power over the last whole periods (transient from rest excluded)."""
    ts = res.timeseries
    t = ts["time"].values
    e = ts["energy_absorbed_J"].values
    span = n_periods * 2 * np.pi / omega
    i0 = int(np.searchsorted(t, t[-1] - span))
    return float((e[-1] - e[i0]) / (t[-1] - t[i0]))


def steady_amplitude(res, omega: float, n_periods: int = 20) -> float:
    """Least-squares amplitude of the ω component of x(t) over the last periods."""
    ts = res.timeseries
    t = ts["time"].values
    x = ts["position_m"].values
    sel = t >= t[-1] - n_periods * 2 * np.pi / omega
    basis = np.column_stack([np.cos(omega * t[sel]), np.sin(omega * t[sel])])
    coef, *_ = np.linalg.lstsq(basis, x[sel], rcond=None)
    return float(np.hypot(*coef))


def impedance(db, omega: float, bp: float, sp: float) -> complex:
    m, S = db.mass_kg, db.hydrostatic_stiffness_N_per_m
    return (bp + db.radiation_damping_N_s_per_m(omega)
            + 1j * (omega * (m + db.added_mass_kg(omega)) - (S + sp) / omega))


@pytest.mark.parametrize("omega", [0.8, 1.05, 1.4])
def test_reactive_control_absorbs_the_theoretical_maximum(db, rss, omega):
    fe = regular_force(db, omega, A_M, DURATION_S, DT_S)
    res = simulate(fe, db, pto_gains("reactive", omega, db), fmax_N=None, dt_s=DT_S,
                   rss=rss, timeseries=True)
    assert res.ok
    he = abs(db.excitation_N_per_m(omega))
    theory = he**2 * A_M**2 / (8 * db.radiation_damping_N_s_per_m(omega))
    # Tolerance 1 %: covers the radiation state-space fit error (~0.3 % in the kernel).
    assert steady_power(res, omega) == pytest.approx(theory, rel=0.01)


@pytest.mark.parametrize("omega", [0.7, 1.3])
def test_passive_formula_is_the_maximum_over_a_damping_sweep(db, rss, omega):
    fe = regular_force(db, omega, A_M, DURATION_S, DT_S)
    bp_opt = float(pto_gains("passive", omega, db).damping_N_s_per_m)
    factors = np.array([0.4, 0.6, 0.8, 0.9, 1.0, 1.1, 1.25, 1.5, 2.0, 3.0])
    powers = np.array([
        steady_power(simulate(fe, db, PTOSchedule.custom(f * bp_opt), fmax_N=None,
                              dt_s=DT_S, rss=rss, timeseries=True), omega)
        for f in factors])
    best = powers.max()
    p_formula = powers[factors == 1.0][0]
    # The sweep has an interior maximum (it can fail: a wrong formula shifts it to an end).
    assert powers[0] < best and powers[-1] < best
    # Within 1 %: the formula's P̄ is the sweep's maximum.
    assert p_formula >= (1 - 0.01) * best
    # And the optimum itself matches theory, P̄ = |F|² Bp / (2 |Z|²), within 1 %.
    f_amp = abs(db.excitation_N_per_m(omega)) * A_M
    theory = f_amp**2 * bp_opt / (2 * abs(impedance(db, omega, bp_opt, 0.0)) ** 2)
    assert p_formula == pytest.approx(theory, rel=0.01)


@pytest.mark.parametrize("controller,omega", [("passive", 0.7), ("passive", 1.2),
                                              ("reactive", 0.9)])
def test_steady_amplitude_matches_frequency_domain(db, rss, controller, omega):
    fe = regular_force(db, omega, A_M, DURATION_S, DT_S)
    sched = pto_gains(controller, omega, db)
    res = simulate(fe, db, sched, fmax_N=None, dt_s=DT_S, rss=rss, timeseries=True)
    z = impedance(db, omega, float(sched.damping_N_s_per_m), float(sched.stiffness_N_per_m))
    # Velocity amplitude |F|/|Z|, position amplitude |F|/(ω|Z|); tolerance 0.5 %.
    expected = abs(db.excitation_N_per_m(omega)) * A_M / (omega * abs(z))
    assert steady_amplitude(res, omega) == pytest.approx(expected, rel=0.005)
