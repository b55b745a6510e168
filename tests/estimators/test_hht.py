"""HHT: pure tones, the two-wave force, EMD cross-check, Hilbert spectrum."""
from __future__ import annotations

import numpy as np
import pytest

from wectune.estimators import HHTEstimator, hilbert_spectrum, make_estimator
from wectune.estimators.hht import imf_cap, sift
from tests.estimators.conftest import DT_BUOY_S, tone


# At 1.28 Hz a 1.5 rad/s tone has 4.2 samples per period and the sift leaves 1.2 % IF ripple:
# the 0.5 % claim is made for >= 6 samples per period there (all three at 10 Hz).
@pytest.mark.parametrize("dt_s,omega", [(DT_BUOY_S, 0.6), (DT_BUOY_S, 1.0), (0.1, 0.6),
                                        (0.1, 1.0), (0.1, 1.5)])
def test_pure_tone_if_within_0p5_percent_away_from_ends(dt_s, omega):
    t, y = tone(omega, dt_s)
    ds = make_estimator("hht").estimate(y, dt_s)
    edge = ds.attrs["end_effect_s"]  # documented end-effect length, 60 s
    inner = (t > t[0] + edge) & (t < t[-1] - edge)
    assert np.max(np.abs(ds.omega_rad_s.values[inner] / omega - 1.0)) < 5e-3
    assert ds.attrs["n_clamped"] == 0


def test_two_wave_dominant_imf_span(two_wave):
    t, fe, _, _ = two_wave
    ds = make_estimator("hht").estimate(fe, DT_BUOY_S)
    assert ds.attrs["dominant_imf"] == 1
    assert ds.attrs["dominant_energy_fraction"] > 0.98  # tones at ratio 0.75 are not separated
    w = ds.omega_rad_s.values[(t > 60.0) & (t < t[-1] - 60.0)]
    # paper: "from about 0.92 to 1.4 rad/s"; measured here 0.915-1.47 at 1.28 Hz
    assert abs(w.min() - 0.92) <= 0.02
    assert 1.35 <= w.max() <= 1.50


def test_two_wave_span_at_10hz_matches_design():
    from tests.estimators.conftest import two_wave_force

    t, fe, _, _ = two_wave_force(dt_s=0.1)
    w = make_estimator("hht").estimate(fe, 0.1).omega_rad_s.values
    w = w[(t > 60.0) & (t < t[-1] - 60.0)]
    assert abs(w.min() - 0.93) < 0.02 and abs(w.max() - 1.43) < 0.03


def test_emd_and_pyemd_agree_on_dominant_imf(two_wave):
    t, fe, _, _ = two_wave
    cap = imf_cap(fe.size)
    # like for like: sample-located extrema in both (PyEMD has no parabolic refinement)
    imf_a, _ = sift(fe, cap, "emd", parabolic_extrema=False)
    imf_b, _ = sift(fe, cap, "pyemd")
    assert imf_a.shape[0] <= cap and imf_b.shape[0] <= cap
    da = imf_a[np.argmax(np.sum(imf_a ** 2, axis=1))]
    db = imf_b[np.argmax(np.sum(imf_b ** 2, axis=1))]
    inner = (t > 60.0) & (t < t[-1] - 60.0)
    rel = np.linalg.norm(da[inner] - db[inner]) / np.linalg.norm(da[inner])
    assert rel < 0.02
    wa = make_estimator("hht", library="emd").estimate(fe, DT_BUOY_S).omega_rad_s.values
    wb = make_estimator("hht", library="pyemd").estimate(fe, DT_BUOY_S).omega_rad_s.values
    assert abs(np.mean(wa[inner]) - np.mean(wb[inner])) < 0.005


def test_imf_cap_is_log2_minus_one():
    assert imf_cap(2304) == 10
    assert imf_cap(18000) == 13
    x = np.random.default_rng(1).standard_normal(4096)
    imfs, res = sift(x, 3, "emd")
    assert imfs.shape[0] <= 3
    np.testing.assert_allclose(imfs.sum(axis=0) + res, x, atol=1e-9)


def test_negative_if_is_clipped_and_counted():
    # two tones of nearly equal amplitude in one IMF: the IF spikes (above the 2.83 rad/s
    # band top at 10 Hz) and dips negative at the beats
    t = np.arange(0.0, 1800.0, 0.1)
    y = np.cos(1.0 * t) + 0.95 * np.cos(1.25 * t)
    ds = HHTEstimator(max_imfs=1, omega_max_rad_s=2.5).estimate(y, 0.1)
    assert ds.attrs["n_negative"] > 0
    assert ds.attrs["n_clamped"] > ds.attrs["n_negative"]
    lo, hi = ds.attrs["omega_min_rad_s"], ds.attrs["omega_max_rad_s"]
    w = ds.omega_rad_s.values
    assert w.min() >= lo and w.max() <= hi


def test_hilbert_spectrum_of_a_tone():
    t, y = tone(1.0, 0.1)
    hs = hilbert_spectrum(y, 0.1, time_bin_s=10.0)
    assert hs.dims == ("time", "omega") and hs.attrs["imfs"].tolist() == [1]
    inner = hs.sel(time=slice(100.0, 1700.0))
    peak = inner.omega.values[int(np.argmax(inner.mean("time").values))]
    assert abs(peak - 1.0) < 0.5 * (hs.omega.values[1] - hs.omega.values[0]) + 1e-12
    np.testing.assert_allclose(inner.sum("omega").values, 3.0e5, rtol=0.01)
