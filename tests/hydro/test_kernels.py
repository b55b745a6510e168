"""Radiation and excitation kernels against their defining transforms."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import trapezoid

from wectune.hydro import excitation_kernel, radiation_kernel


def test_kernel_at_zero_is_the_damping_integral(shipped_db):
    w = np.concatenate([[0.0], shipped_db.omega_rad_s])
    b = np.concatenate([[0.0], shipped_db.radiation_damping_N_s_per_m(shipped_db.omega_rad_s)])
    assert radiation_kernel(shipped_db, 0.0) == pytest.approx(2 / np.pi * trapezoid(b, w),
                                                             rel=1e-10)


def test_kernel_decays(shipped_db):
    t = np.arange(0.0, 80.0, 0.05)
    k = radiation_kernel(shipped_db, t)
    # the memory of a heaving cylinder dies out in ~20 s: below 0.1 % of K(0) after 30 s
    assert np.max(np.abs(k[t >= 30.0])) < 1e-3 * k[0]


def test_cosine_transform_of_kernel_returns_damping(shipped_db):
    t = np.arange(0.0, 80.0, 0.02)
    k = radiation_kernel(shipped_db, t)
    for w in (0.5, 1.0, 1.5, 2.5):
        b = trapezoid(k * np.cos(w * t), t)
        # inverse transform within 1 % of max B
        assert b == pytest.approx(shipped_db.radiation_damping_N_s_per_m(w),
                                  abs=0.01 * 6.4e4)


def test_kramers_kronig_links_added_mass_and_a_inf(shipped_db):
    # A(w) - A_inf = -(1/w) ∫ K(t) sin(wt) dt : checks A_inf (w = inf solve) against A(w)
    t = np.arange(0.0, 80.0, 0.02)
    k = radiation_kernel(shipped_db, t)
    for w in (0.5, 1.0, 2.0, 3.0):
        predicted = shipped_db.added_mass_inf_kg - trapezoid(k * np.sin(w * t), t) / w
        assert predicted == pytest.approx(shipped_db.added_mass_kg(w), rel=0.01)


def test_excitation_kernel_reproduces_regular_wave_force(shipped_db):
    # fe = he * zeta with zeta = cos(wt): amplitude |He(w)|, phase arg He(w)
    tau = np.arange(-60.0, 60.0, 0.02)
    h = excitation_kernel(shipped_db, tau)
    for w in (0.6, 1.0, 1.6):
        response = trapezoid(h * np.exp(-1j * w * tau), tau)   # ∫ he(τ) e^{-iwτ} dτ
        he = shipped_db.excitation_N_per_m(w)
        assert abs(response - he) < 0.01 * abs(he)


def test_excitation_kernel_is_non_causal(shipped_db):
    tau = np.arange(-20.0, 20.0, 0.05)
    h = excitation_kernel(shipped_db, tau)
    assert np.max(np.abs(h[tau < -0.5])) > 0.05 * np.max(np.abs(h))
