"""Spectral statistics against theory, the paper's two-wave numbers and the S1–S6 table."""

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import gamma as gamma_fn

from wectune.hydro import load_database
from wectune.waves import (jonswap_density, load_record, pierson_moskowitz_density,
                           realise, sea_state_statistics, spectrum, statistics_from_density)


@pytest.fixture(scope="module")
def db():
    return load_database()


def test_two_wave_force_spectrum_matches_paper(db):
    stats = sea_state_statistics(load_record("builtin:two-wave"), db)
    assert stats["force_omega_e"] == pytest.approx(0.94, abs=0.01)
    assert stats["force_omega_1"] == pytest.approx(0.96, abs=0.01)


def test_regular_wave_hs_and_period():
    stats = sea_state_statistics(load_record("regular:H=2,T=8"))
    # a sine of amplitude a has m0 = a^2/2, so Hs = 4 sqrt(m0) = sqrt(2) H
    assert stats["Hs_m"] == pytest.approx(np.sqrt(2) * 2.0, rel=1e-3)
    assert stats["omega_p"] == pytest.approx(2 * np.pi / 8, rel=0.005)
    assert stats["omega_e"] == pytest.approx(2 * np.pi / 8, rel=0.01)


def test_pm_density_moments_match_closed_form():
    hs, wp = 2.0, 0.6
    w = np.linspace(1e-3, 30.0, 600001)
    s = pierson_moskowitz_density(w, hs, wp)
    st = statistics_from_density(w, s)
    m0 = hs ** 2 / 16
    m_1 = m0 * wp ** -1 * (5 / 4) ** (-1 / 4) * gamma_fn(5 / 4)
    m1 = m0 * wp * (5 / 4) ** (1 / 4) * gamma_fn(3 / 4)
    assert st["Hs_m"] == pytest.approx(hs, rel=1e-3)
    assert st["omega_e"] == pytest.approx(m0 / m_1, rel=1e-3)
    assert st["omega_1"] == pytest.approx(m1 / m0, rel=1e-3)
    assert st["omega_p"] == pytest.approx(wp, rel=1e-3)


@pytest.mark.parametrize("gamma", [1.0, 3.3, 7.0])
def test_jonswap_realisation_moments_within_1_percent_of_quadrature(gamma):
    hs, wp = 1.5, 0.7
    rec = realise(lambda w: jonswap_density(w, hs, wp, gamma), seed=11, duration_s=3 * 3600)
    st = sea_state_statistics(rec)
    nyq = np.pi * rec.fs_hz

    def m(n):
        return quad(lambda w: w ** n * jonswap_density(np.array([w]), hs, wp, gamma)[0],
                    1e-4, nyq, limit=400, points=[wp])[0]

    m0, m_1, m1 = m(0), m(-1), m(1)
    assert st["Hs_m"] == pytest.approx(4 * np.sqrt(m0), rel=0.01)
    assert st["omega_e"] == pytest.approx(m0 / m_1, rel=0.01)
    assert st["omega_1"] == pytest.approx(m1 / m0, rel=0.01)
    assert st["omega_p"] == pytest.approx(wp, rel=0.03)


def test_spectrum_dataset_units_and_parseval():
    rec = load_record("builtin:S3")
    ds = spectrum(rec)
    assert ds["omega"].attrs["units"] == "rad/s"
    assert ds["wave_density"].attrs["units"] == "m^2 s/rad"
    w = ds["omega"].values
    m0 = float(np.sum(ds["wave_density"].values[1:]) * (w[1] - w[0]))
    assert m0 == pytest.approx(np.var(rec.elevation_m), rel=1e-9)


@pytest.mark.parametrize("n, nperseg, noverlap", [(2304, 512, 256), (2305, 512, 256),
                                                  (1000, 257, 128), (512, 512, 256),
                                                  (4500, 1024, 0)])
def test_hann_welch_is_scipys(n, nperseg, noverlap):
    """The numpy Welch estimate equals scipy.signal.welch (Hann, constant detrend, density)
    to round-off: 1e-12 of the peak density, the same frequencies."""
    import scipy.signal

    from wectune.waves.spectra import welch_hann

    x = 3.0 * np.random.default_rng(n).standard_normal(n) + 1.0
    f, p = welch_hann(x, 1.28, nperseg, noverlap)
    f_ref, p_ref = scipy.signal.welch(x, fs=1.28, window="hann", nperseg=nperseg,
                                      noverlap=noverlap, detrend="constant",
                                      scaling="density")
    np.testing.assert_array_equal(f, f_ref)
    np.testing.assert_allclose(p, p_ref, rtol=0, atol=1e-12 * p_ref.max())
