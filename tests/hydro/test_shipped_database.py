"""The shipped database of the paper's body against theory and the paper's figures."""
from __future__ import annotations

import numpy as np
import pytest

from wectune.constants import GRAVITY_M_S2, RHO_SEAWATER_KG_M3


def test_natural_frequency_matches_paper(shipped_db):
    # paper §V-A: about 1.2 rad/s; tolerance ±0.03 rad/s
    assert shipped_db.natural_frequency_rad_s() == pytest.approx(1.20, abs=0.03)


def test_hydrostatic_stiffness_is_rho_g_pi_r2(shipped_db):
    theory = RHO_SEAWATER_KG_M3 * GRAVITY_M_S2 * np.pi * 5.0 ** 2
    assert shipped_db.hydrostatic_stiffness_N_per_m == pytest.approx(theory, rel=0.03)


def test_excitation_ratio_gives_two_wave_force_spectrum(shipped_db):
    ratio = abs(shipped_db.excitation_N_per_m(2 * np.pi / 6)) / abs(
        shipped_db.excitation_N_per_m(2 * np.pi / 8))
    assert ratio == pytest.approx(0.69, abs=0.03)


def test_excitation_tends_to_hydrostatic_force_at_low_frequency(shipped_db):
    # long waves: He -> S (Froude-Krylov of a slowly rising free surface), within 1 %
    assert abs(shipped_db.excitation_N_per_m(shipped_db.omega_min)) == pytest.approx(
        shipped_db.hydrostatic_stiffness_N_per_m, rel=0.01)


def test_grid_covers_buoy_band(shipped_db):
    assert shipped_db.omega_min <= 0.02 and shipped_db.omega_max >= 4.0


def test_damping_is_non_negative_and_free_of_irregular_spikes(shipped_db):
    raw = shipped_db.dataset["radiation_damping"].values.ravel()
    assert np.all(raw >= 0.0)
    # beyond its peak, B of a heaving cylinder decays monotonically; an irregular frequency
    # (first one near 2.2 rad/s for this body) would show up as a local bump
    w = shipped_db.omega_rad_s
    tail = raw[w >= 1.5]
    assert np.all(np.diff(tail) <= 1e-3 * raw.max())


def test_deep_water_and_mass(shipped_db):
    assert np.isinf(shipped_db.water_depth_m)
    assert shipped_db.mass_kg == 3.2e5
    assert shipped_db.radius_m == 5.0 and shipped_db.draught_m == 4.0


def test_metadata_names_solver_and_version(shipped_db):
    attrs = shipped_db.dataset.attrs
    for key in ("capytaine_version", "panel_size_m", "lid_z_m", "green_function",
                "n_hull_panels", "n_lid_panels"):
        assert key in attrs


def test_two_wave_force_spectrum_frequencies(shipped_db):
    # paper §V-C: zeta = 2 cos(2πt/6) + cos(2πt/8) gives ωe,fe = 0.94 and ω1,fe = 0.96 rad/s
    # (±0.01, the paper §V-C); for two lines, m_n = Σ F_k² ω_k^n.
    w = np.array([2 * np.pi / 6, 2 * np.pi / 8])
    power = (np.array([2.0, 1.0]) * np.abs(shipped_db.excitation_N_per_m(w))) ** 2
    omega_e = power.sum() / (power / w).sum()
    omega_1 = (power * w).sum() / power.sum()
    assert omega_e == pytest.approx(0.94, abs=0.01)
    assert omega_1 == pytest.approx(0.96, abs=0.01)
