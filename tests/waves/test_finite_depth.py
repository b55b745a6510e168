"""Wave power in finite depth: dispersion relation, group velocity, deep and shallow limits."""
from __future__ import annotations

import numpy as np
import pytest

from wectune.constants import GRAVITY_M_S2 as G
from wectune.constants import RHO_SEAWATER_KG_M3 as RHO
from wectune.errors import ParameterError
from wectune.waves import load_record, sea_state_statistics
from wectune.waves.spectra import (group_velocity_m_s, wave_power_from_density,
                                   wavenumber_rad_m)


@pytest.mark.parametrize("depth_m", [0.1, 2.0, 30.0, 262.0, 5000.0])
def test_dispersion_relation_is_solved_to_round_off(depth_m):
    omega = np.linspace(0.005, 6.0, 2000)
    k = wavenumber_rad_m(omega, depth_m)
    residual = np.abs(G * k * np.tanh(k * depth_m) - omega ** 2) / omega ** 2
    assert residual.max() < 1e-12


def test_limits_of_the_group_velocity():
    omega = np.array([0.3, 0.6, 1.2, 2.5])
    # deep water: kh > 30 for these frequencies at 2 km -> cg = g/(2ω) to 1e-12
    np.testing.assert_allclose(group_velocity_m_s(omega, 2000.0), G / (2 * omega), rtol=1e-12)
    # shallow water: kh ≈ 0.01 -> cg = √(gh) within 0.01 % (the error is O((kh)²))
    h = 1.0
    w = 0.01 * np.sqrt(G / h)
    assert group_velocity_m_s(np.array([w]), h)[0] == pytest.approx(np.sqrt(G * h), rel=1e-4)


def test_deep_limit_of_the_wave_power_is_the_closed_form():
    omega = np.linspace(0.2, 3.0, 300)
    density = np.exp(-((omega - 0.8) / 0.15) ** 2)
    d_omega = omega[1] - omega[0]
    m_minus1 = float(np.sum(density / omega) * d_omega)
    closed = 0.5 * RHO * G ** 2 * m_minus1
    assert wave_power_from_density(omega, density) == pytest.approx(closed, rel=1e-14)
    assert wave_power_from_density(omega, density, 3000.0) == pytest.approx(closed, rel=1e-9)


def test_finite_depth_changes_the_power_of_a_long_swell_only_at_shallow_sites():
    rec = load_record("builtin:S1")  # swell, ωp ≈ 0.52 rad/s (T ≈ 12 s)
    deep = sea_state_statistics(rec)["wave_power_W_per_m"]
    at_262 = sea_state_statistics(rec, water_depth_m=262.0)["wave_power_W_per_m"]
    at_20 = sea_state_statistics(rec, water_depth_m=20.0)["wave_power_W_per_m"]
    assert at_262 == pytest.approx(deep, rel=0.01)
    # at 20 m the 12 s peak has kh ≈ 0.8, where cg/cg_deep ≈ 1.15 (and → 1 for the shorter
    # components): the same spectrum carries more power per metre of crest
    peak = np.array([0.52])
    ratio = group_velocity_m_s(peak, 20.0)[0] / (G / (2 * peak[0]))
    assert 1.10 < ratio < 1.20
    # the power ratio is the m-1-weighted mean of cg/cg_deep over the spectrum (cg_deep =
    # g/2w): above 1, and the mean of the per-bin ratios of the record's own spectrum
    from wectune.waves import spectrum

    sp = spectrum(rec)
    w = sp["omega"].values[1:]
    weight = sp["wave_density"].values[1:] / w
    per_bin = group_velocity_m_s(w, 20.0) / (G / (2 * w))
    assert 1.0 * deep < at_20
    assert at_20 / deep == pytest.approx(np.sum(per_bin * weight) / np.sum(weight), rel=1e-9)
    # Hs and the frequencies do not depend on depth
    s20 = sea_state_statistics(rec, water_depth_m=20.0)
    s_deep = sea_state_statistics(rec)
    for key in ("Hs_m", "omega_p", "omega_e", "omega_1"):
        assert s20[key] == s_deep[key]


@pytest.mark.parametrize("bad", [0.0, -5.0, float("nan")])
def test_bad_depth_is_refused(bad):
    with pytest.raises(ParameterError, match="water_depth_m"):
        sea_state_statistics(load_record("builtin:S1"), water_depth_m=bad)
