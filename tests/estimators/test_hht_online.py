"""Online HHT: registration, pure tones, the two-wave case, causality, the compiled step
against a plain reference, chunking, holds and the response to a frequency step."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import hilbert

from wectune.errors import DataError, ParameterError
from wectune.estimators import ESTIMATORS, HHTOnlineEstimator, make_estimator
from wectune.estimators import _sift
from tests.estimators.conftest import DT_BUOY_S, tone


def test_registered_and_causal(two_wave):
    t, fe, _, _ = two_wave
    assert ESTIMATORS["hht-online"] is HHTOnlineEstimator
    ds = make_estimator("hht-online", window_s=120.0).estimate(fe[:600], DT_BUOY_S)
    assert ds.attrs["method"] == "hht-online" and ds.attrs["causal"] == 1
    assert ds.attrs["param_window_s"] == 120.0
    assert ds.omega_rad_s.size == 600 and np.all(np.isfinite(ds.omega_rad_s.values))
    assert ds.attrs["update_cost_s"] > 0 and ds.attrs["algorithmic_delay_s"] == 0.0
    # before the first update the estimate is omega0
    first = ds.attrs["first_update_s"]
    assert np.all(ds.omega_rad_s.values[ds.time.values < first - 1e-9] == 0.7)


# At 1.28 Hz a 1.5 rad/s tone has 4.2 samples per period and the sift leaves ~1.2 % IF ripple
# (as for the offline HHT): the 0.5 % claim is made for >= 6 samples per period there.
@pytest.mark.parametrize("dt_s,omega,every", [(DT_BUOY_S, 0.6, 1), (DT_BUOY_S, 1.0, 1),
                                              (0.1, 0.6, 10), (0.1, 1.0, 10),
                                              (0.1, 1.5, 10)])
def test_pure_tone_within_0p5_percent(dt_s, omega, every):
    duration = 1800.0 if dt_s == DT_BUOY_S else 900.0
    t, y = tone(omega, dt_s, duration_s=duration)
    ds = make_estimator("hht-online", update_every=every).estimate(y, dt_s)
    full = t >= 300.0  # once the 5-minute window is full
    w = ds.omega_rad_s.values[full]
    assert np.max(np.abs(w / omega - 1.0)) < 5e-3
    assert ds.attrs["n_clamped"] == 0 and ds.attrs["n_failed"] == 0


def test_two_wave_mean_within_the_papers_ht_range(two_wave):
    t, fe, _, _ = two_wave
    ds = make_estimator("hht-online").estimate(fe, DT_BUOY_S)
    w = ds.omega_rad_s.values[t >= 300.0]
    # the paper's HT instantaneous frequency spans about 0.92 - 1.4 rad/s on this case
    assert 0.92 <= w.mean() <= 1.4
    print(f"\nhht-online two-wave: mean {w.mean():.4f}, range {w.min():.3f}-{w.max():.3f} rad/s")


def test_chunked_equals_whole(two_wave):
    t, fe, _, _ = two_wave
    y = fe[:900]
    whole = make_estimator("hht-online", window_s=200.0).estimate(y, DT_BUOY_S)
    est = make_estimator("hht-online", window_s=200.0)
    est.reset(DT_BUOY_S, y[0])
    parts = np.concatenate([est.update(y[a:b]) for a, b in ((0, 1), (1, 250), (250, 251),
                                                             (251, 900))])
    assert np.array_equal(parts, whole.omega_rad_s.values)


def test_causal_while_the_offline_hht_is_not(two_wave):
    """Two signals equal up to T1: the online estimate is identical up to T1 (bit for bit); the
    offline HHT's differs long before."""
    t, fe, _, _ = two_wave
    rng = np.random.default_rng(5)
    k1 = 1500
    other = fe.copy()
    other[k1:] = rng.normal(0.0, fe.std(), fe.size - k1) * 0.5
    on_a = make_estimator("hht-online").estimate(fe, DT_BUOY_S).omega_rad_s.values
    on_b = make_estimator("hht-online").estimate(other, DT_BUOY_S).omega_rad_s.values
    assert np.array_equal(on_a[:k1], on_b[:k1])
    assert np.any(on_a[k1:] != on_b[k1:])
    off_a = make_estimator("hht").estimate(fe, DT_BUOY_S).omega_rad_s.values
    off_b = make_estimator("hht").estimate(other, DT_BUOY_S).omega_rad_s.values
    early = t < t[k1] - 300.0  # five minutes before the signals part
    assert np.max(np.abs(off_a[early] - off_b[early])) > 1e-3


def _burg(x, order):
    f = x.astype(float).copy()
    b = f.copy()
    a = np.zeros(order + 1)
    a[0] = 1.0
    for p in range(order):
        num = np.dot(f[p + 1:], b[p:-1])
        den = np.dot(f[p + 1:], f[p + 1:]) + np.dot(b[p:-1], b[p:-1])
        k = -2.0 * num / den
        a[:p + 2] = a[:p + 2] + k * a[:p + 2][::-1]
        f[p + 1:], b[p + 1:] = f[p + 1:] + k * b[p:-1], b[p:-1] + k * f[p + 1:]
    return -a[1:]


def _predict(x, coef, n):
    out = list(x[-coef.size:])
    for _ in range(n):
        out.append(float(np.dot(coef, out[::-1][:coef.size])))
    return np.array(out[coef.size:])


def _reference_end_frequency(w, dt, ext_n, pad_n, fit_n, order=8):
    """One update written plainly: numpy Burg, the compiled sift, scipy's FFT Hilbert."""
    nw = w.size
    xe = np.concatenate([w, _predict(w, _burg(w[-fit_n:], order), ext_n)])
    cap = max(1, int(math.floor(math.log2(xe.size))) - 1)
    imfs, _, status, _ = _sift.sift(xe, cap, True)
    assert status == _sift.OK
    c = imfs[int(np.argmax(np.sum(imfs[:, :nw] ** 2, axis=1))), :nw]
    taper = 0.5 * (1.0 + np.cos(np.linspace(0.0, np.pi, pad_n)))
    right = _predict(c, _burg(c[-fit_n:], order), pad_n) * taper
    left = _predict(c[::-1], _burg(c[::-1][-fit_n:], order), pad_n) * taper
    z = hilbert(np.concatenate([left[::-1], c, right]))
    ph = np.unwrap(np.angle(z[pad_n + nw - 2:pad_n + nw + 1]))
    return (ph[2] - ph[0]) / (2.0 * dt)


def test_compiled_update_matches_a_plain_reference(hebrides_force):
    fe, dt = hebrides_force
    cfg = dict(window_s=300.0, extension_s=10.0, pad_s=60.0, ar_fit_s=100.0)
    ds = make_estimator("hht-online", **cfg).estimate(fe, dt)
    est = make_estimator("hht-online", **cfg)
    est.reset(dt)
    ip = est.kernel_state()[1]
    nw = int(ip[0])
    for k in (500, 1000, 1700, 2200):
        ref = _reference_end_frequency(fe[k - nw + 1:k + 1], dt, int(ip[3]), int(ip[4]),
                                       int(ip[7]))
        ref = min(max(ref, ds.attrs["omega_min_rad_s"]), ds.attrs["omega_max_rad_s"])
        assert ds.omega_rad_s.values[k] == pytest.approx(ref, abs=1e-8)


def test_update_every_holds_the_estimate(two_wave):
    t, fe, _, _ = two_wave
    ds = make_estimator("hht-online", update_every=5, window_s=120.0).estimate(fe[:800],
                                                                                DT_BUOY_S)
    w = ds.omega_rad_s.values
    first = int(round(ds.attrs["first_update_s"] / DT_BUOY_S))
    for k in range(first, 800):
        if (k - first) % 5:
            assert w[k] == w[k - 1]
    assert ds.attrs["n_updates"] == len(range(first, 800, 5))


def test_response_to_a_frequency_step():
    """A tone that jumps from 0.6 to 1.0 rad/s (continuous phase): 60 s after the jump (a fifth
    of the window) the estimate is within 2 % of the new frequency."""
    dt = DT_BUOY_S
    t = np.arange(0.0, 1200.0, dt)
    t_step = 700.0
    phase = np.where(t < t_step, 0.6 * t, 0.6 * t_step + 1.0 * (t - t_step))
    ds = make_estimator("hht-online").estimate(np.cos(phase), dt)
    w = ds.omega_rad_s.values
    after = t >= t_step + 60.0
    assert np.max(np.abs(w[after] / 1.0 - 1.0)) < 0.02
    crossed = t[(t >= t_step) & (w > 0.8)]
    print(f"\nhht-online step 0.6 -> 1.0 rad/s: midpoint crossed {crossed[0] - t_step:.1f} s "
          "after the step")


def test_bad_parameters():
    with pytest.raises(ParameterError, match="min_window_s"):
        make_estimator("hht-online", window_s=50.0, min_window_s=60.0)
    with pytest.raises(ParameterError, match="update_every"):
        make_estimator("hht-online", update_every=0)
    with pytest.raises(ParameterError, match="extension_s"):
        make_estimator("hht-online", extension_s=-1.0)
    with pytest.raises(ParameterError, match="min_window_s"):
        make_estimator("hht-online", min_window_s=10.0).estimate(np.sin(np.arange(500.0)), 1.0)
    with pytest.raises(ParameterError, match="valid parameters"):
        make_estimator("hht-online", window=3)
    with pytest.raises(ParameterError, match="reset"):
        HHTOnlineEstimator().update([1.0, 2.0])
    with pytest.raises(DataError):
        make_estimator("hht-online").estimate(np.zeros(200), DT_BUOY_S)


@pytest.fixture(scope="module")
def hebrides_force(hebrides_dir):
    import wectune.waves as waves
    from wectune.hydro import load_database

    files = sorted(p for p in hebrides_dir.iterdir() if p.suffix == ".raw")
    rec = waves.load_record(str(files[5]))
    return waves.excitation_force(rec, load_database()).values, rec.dt_s
