"""Spectral statistics against theory, the paper's two-wave numbers and the S1–S6 table."""

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import gamma as gamma_fn

from wectune.hydro import load_database
from wectune.waves import (WelchSettings, jonswap_density, load_record,
                           pierson_moskowitz_density, realise, sea_state_statistics, spectrum,
                           statistics_from_density, welch_spectrum)


@pytest.fixture(scope="module")
def db():
    return load_database()


def test_two_wave_force_spectrum_matches_paper(db):
    stats = sea_state_statistics(load_record("builtin:two-wave"), db)
    assert stats["force_omega_e"] == pytest.approx(0.94, abs=0.01)
    assert stats["force_omega_1"] == pytest.approx(0.96, abs=0.01)


def test_regular_wave_hs_and_period():
    """ωp is the grid's peak bin by default (within half a bin, Δω/2 = 0.0079 rad/s, of the
    wave's 0.785 rad/s); the parabolic refinement, an option, brings it within 0.5 %."""
    rec = load_record("regular:H=2,T=8")
    stats = sea_state_statistics(rec)
    # a sine of amplitude a has m0 = a^2/2, so Hs = 4 sqrt(m0) = sqrt(2) H
    assert stats["Hs_m"] == pytest.approx(np.sqrt(2) * 2.0, rel=1e-3)
    d_omega = 2 * np.pi * rec.fs_hz / 512
    assert abs(stats["omega_p"] - 2 * np.pi / 8) <= 0.5 * d_omega
    assert stats["Tp_s"] == pytest.approx(2 * np.pi / stats["omega_p"], rel=1e-12)
    refined = sea_state_statistics(rec, settings=WelchSettings(refine_peak=True))
    assert refined["omega_p"] == pytest.approx(2 * np.pi / 8, rel=0.005)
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


def test_spectrum_dataset_units_and_variance_option():
    """The default spectrum is the plain Welch level; ``preserve_variance`` (an option)
    scales it so that m0 is the record's variance to round-off."""
    rec = load_record("builtin:S3")
    ds = spectrum(rec)
    assert ds["omega"].attrs["units"] == "rad/s"
    assert ds["wave_density"].attrs["units"] == "m^2 s/rad"
    assert ds.attrs["layout"] == "cover" and ds.attrs["preserve_variance"] == 0
    w = ds["omega"].values
    scaled = spectrum(rec, settings=WelchSettings(preserve_variance=True))
    m0 = float(np.sum(scaled["wave_density"].values[1:]) * (w[1] - w[0]))
    assert m0 == pytest.approx(np.var(rec.elevation_m), rel=1e-9)
    ratio = scaled["wave_density"].values[1:] / ds["wave_density"].values[1:]
    np.testing.assert_allclose(ratio, ratio[0], rtol=1e-12)  # the shape is kept
    assert abs(ratio[0] - 1) > 1e-6  # and the plain level is not the variance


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


# --------------------------------------------------------------------------- IEC / MHKiT
def _dispersion_k(f_hz, h_m, g):
    """Wavenumber of ω² = g k tanh(kh) by bracketing root finding (independent of wectune)."""
    from scipy.optimize import brentq

    w = 2 * np.pi * f_hz
    return np.array([brentq(lambda k: g * k * np.tanh(k * h_m) - wi * wi, 1e-12, 10 * wi * wi / g
                            + 10 * wi / np.sqrt(g * h_m)) for wi in w])


@pytest.fixture(scope="module")
def hz_spectrum():
    """A fixed one-sided Hz spectrum (u²/Hz) on a uniform grid from 0, as Welch gives: a
    JONSWAP-like swell plus a wind sea, written out here so that the test owns the numbers."""
    df = 1.28 / 512
    f = np.arange(257) * df
    s = np.zeros_like(f)
    pos = f > 0
    fp1, fp2 = 0.083, 0.17
    s[pos] = (0.6 * f[pos] ** -5 * np.exp(-1.25 * (fp1 / f[pos]) ** 4)
              * 3.3 ** np.exp(-(f[pos] - fp1) ** 2 / (2 * 0.08 ** 2 * fp1 ** 2))
              + 0.02 * f[pos] ** -5 * np.exp(-1.25 * (fp2 / f[pos]) ** 4)) * 1e-4
    return f, s


def test_statistics_are_the_iec_mhkit_definitions(hz_spectrum):
    """Hm0, Te, Tp, Tm01, ε0 and J (deep and 30 m) as IEC TS 62600-101 and MHKiT's
    ``wave.resource`` compute them from a Hz spectrum (moments: Σ fⁿ S Δf over f > 0; Tp =
    1/f of the largest S; deep J = ρg²Hm0²Te/(64π); finite-depth J = ρg Σ cg S Δf with
    cg = (πf/k)(1 + 2kh/sinh 2kh)), against wectune's statistics of the same spectrum on ω
    (S(ω) = S(f)/2π): equal to 1e-9 relative."""
    f, s_f = hz_spectrum
    rho, g = 1025.0, 9.80665
    df = f[1] - f[0]
    pos = f > 0

    def m(n):
        return float(np.sum(f[pos] ** n * s_f[pos]) * df)

    hm0 = 4 * np.sqrt(m(0))
    te = m(-1) / m(0)
    tp = 1 / f[np.argmax(s_f)]
    tm01 = m(0) / m(1)
    width = np.sqrt(m(0) * m(-2) / m(-1) ** 2 - 1)
    j_deep = rho * g ** 2 / (64 * np.pi) * hm0 ** 2 * te
    h = 30.0
    k = _dispersion_k(f[pos], h, g)
    cg = np.pi * f[pos] / k * (1 + 2 * h * k / np.sinh(2 * h * k))
    j_30 = rho * g * float(np.sum(cg * s_f[pos]) * df)

    omega, s_w = 2 * np.pi * f, s_f / (2 * np.pi)
    deep = statistics_from_density(omega, s_w, rho_kg_m3=rho, g_m_s2=g)
    shallow = statistics_from_density(omega, s_w, rho_kg_m3=rho, g_m_s2=g, water_depth_m=h)
    for key, want in (("Hm0_m", hm0), ("Hs_m", hm0), ("Te_s", te), ("Tp_s", tp),
                      ("Tm01_s", tm01), ("spectral_width", width), ("J_W_per_m", j_deep),
                      ("wave_power_W_per_m", j_deep)):
        assert deep[key] == pytest.approx(want, rel=1e-9, abs=0), key
    assert shallow["J_W_per_m"] == pytest.approx(j_30, rel=1e-9, abs=0)
    assert shallow["Hm0_m"] == deep["Hm0_m"] and shallow["J_W_per_m"] > j_deep
    assert deep["omega_e"] == pytest.approx(2 * np.pi / te, rel=1e-12)
    assert deep["omega_1"] == pytest.approx(2 * np.pi / tm01, rel=1e-12)
    assert (deep["rho_kg_m3"], deep["g_m_s2"]) == (rho, g)


def test_default_g_and_rho_are_the_projects():
    from wectune.constants import GRAVITY_M_S2, RHO_SEAWATER_KG_M3

    st = sea_state_statistics(load_record("builtin:S1"))
    assert "J_W_per_m" in st and st["J_W_per_m"] == st["wave_power_W_per_m"]
    w = np.linspace(0.01, 3, 300)
    s = pierson_moskowitz_density(w, 2.0, 0.6)
    full = statistics_from_density(w, s)
    assert (full["g_m_s2"], full["rho_kg_m3"]) == (GRAVITY_M_S2, RHO_SEAWATER_KG_M3) == (9.81,
                                                                                       1025.0)


@pytest.mark.parametrize("n", [2304, 2303, 2302, 4500, 2000, 777])
def test_cover_layout_uses_every_sample(n):
    """The default layout's segments start at 0 and end at the last sample, step at most the
    nominal one (so overlap at least 50 %), and are scipy's own segments when n − nperseg is
    a multiple of the step."""
    from wectune.waves.spectra import segment_starts

    starts = segment_starts(n, 512, 256, "cover")
    assert starts[0] == 0 and starts[-1] + 512 == n
    assert np.all(np.diff(starts) <= 256) and np.all(np.diff(starts) > 0)
    covered = np.zeros(n, bool)
    for a in starts:
        covered[a:a + 512] = True
    assert covered.all()
    scipy_starts = segment_starts(n, 512, 256, "scipy")
    if (n - 512) % 256 == 0:
        np.testing.assert_array_equal(starts, scipy_starts)
    else:
        assert scipy_starts[-1] + 512 < n  # scipy's layout drops a tail


def test_a_changed_tail_changes_the_default_spectrum_only():
    """A record whose last 100 samples change: the cover layout's spectrum sees it, scipy's
    layout (which leaves them out at n = 2303) does not."""
    x = np.random.default_rng(3).standard_normal(2303)
    y = x.copy()
    y[-100:] *= 3
    settings_scipy = WelchSettings(layout="scipy")
    _, a = welch_spectrum(x, 1.28, settings_scipy)
    _, b = welch_spectrum(y, 1.28, settings_scipy)
    np.testing.assert_array_equal(a, b)
    _, c = welch_spectrum(x, 1.28)
    _, d = welch_spectrum(y, 1.28)
    assert np.sum(d) > 1.01 * np.sum(c)


def test_other_window_through_the_same_layout():
    import scipy.signal

    x = np.random.default_rng(5).standard_normal(2304 + 256)
    w, s = welch_spectrum(x, 1.28, WelchSettings(window="hamming"))
    f_ref, p_ref = scipy.signal.welch(x, fs=1.28, window="hamming", nperseg=512, noverlap=256,
                                      detrend="constant", scaling="density")
    np.testing.assert_allclose(s * 2 * np.pi, p_ref, rtol=0, atol=1e-12 * p_ref.max())
