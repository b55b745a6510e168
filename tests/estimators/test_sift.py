"""The compiled sift against emd 0.8.1, whose algorithm it reproduces.

Both run the same arithmetic except the envelope spline (B-splines by FITPACK against moments by
the Thomas algorithm here), so IMFs agree to rounding: measured ≤ 3e-13 relative (L2) on the
cases below. The tolerance, 1e-9, leaves room for rounding to grow over the sifting iterations
while any difference of algorithm (an extremum missed or moved, one iteration more or less, a
different end padding) shows up at 1e-4 or more.
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest

from wectune.errors import DataError, ParameterError
from wectune.estimators import _sift, make_estimator
from wectune.estimators.hht import imf_cap, sift
from tests.estimators.conftest import DT_BUOY_S, tone

IMF_RTOL = 1e-9


def emd_sift(x, cap, parabolic=True):
    import emd

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        opts = {"parabolic_extrema": parabolic, "method": "numpypad"}
        out = emd.sift.sift(x, max_imfs=cap, extrema_opts=opts)
    return out[:, :-1].T, out[:, -1]


def assert_same_decomposition(x, parabolic=True, cap=None):
    cap = imf_cap(x.size) if cap is None else cap
    imf_e, res_e = emd_sift(x, cap, parabolic)
    imf_c, res_c, status, _ = _sift.sift(x, cap, parabolic)
    assert status == _sift.OK
    assert imf_c.shape == imf_e.shape
    for i in range(imf_e.shape[0]):
        rel = np.linalg.norm(imf_c[i] - imf_e[i]) / np.linalg.norm(imf_e[i])
        assert rel < IMF_RTOL, f"IMF {i + 1}: relative difference {rel:.2e}"
    scale = np.linalg.norm(x)
    assert np.linalg.norm(res_c - res_e) / scale < IMF_RTOL
    np.testing.assert_allclose(imf_c.sum(axis=0) + res_c, x, rtol=0, atol=1e-12 * scale)
    return imf_c


def test_two_wave_force(two_wave):
    _, fe, _, _ = two_wave
    assert_same_decomposition(fe)
    # the kernel's sample-located extrema match emd's numpypad configuration too (the HHT
    # estimator sends parabolic_extrema=False to emd itself, which then pads by Rilling's rule)
    assert_same_decomposition(fe, parabolic=False)


def test_two_wave_force_at_10hz():
    from tests.estimators.conftest import two_wave_force

    assert_same_decomposition(two_wave_force(dt_s=0.1)[1])


@pytest.mark.parametrize("omega", [0.6, 1.0])
def test_pure_tone(omega):
    imfs = assert_same_decomposition(tone(omega, DT_BUOY_S)[1])
    assert imfs.shape[0] >= 1


def test_white_noise_many_imfs_and_iterations():
    # eight IMFs and 16 sifting iterations: exercises every stopping rule of the outer loop
    x = np.random.default_rng(1).standard_normal(4096)
    imfs = assert_same_decomposition(x)
    assert 3 < imfs.shape[0] < imf_cap(x.size)  # stopped by a residue test, not the cap
    assert_same_decomposition(x, cap=3)


def test_every_hebrides_record_matches_emd(hebrides_dir):
    import wectune.waves as waves
    from wectune.hydro import load_database

    db = load_database()
    files = sorted(p for p in hebrides_dir.iterdir() if p.suffix == ".raw")
    assert len(files) >= 40
    compiled, ref = make_estimator("hht"), make_estimator("hht", library="emd")
    for path in files:
        fe = waves.excitation_force(waves.load_record(str(path)), db)
        assert_same_decomposition(np.asarray(fe.values, dtype=np.float64))
        a, b = compiled.estimate(fe), ref.estimate(fe)
        # same IMFs, same dominant IMF, same instantaneous frequency (rad/s) to rounding
        assert a.attrs["dominant_imf"] == b.attrs["dominant_imf"]
        assert a.attrs["n_clamped"] == b.attrs["n_clamped"]
        np.testing.assert_allclose(a.omega_rad_s.values, b.omega_rad_s.values, rtol=0,
                                   atol=1e-6, err_msg=path.name)


def test_padded_extrema_match_emd_with_two_extrema():
    # 2.2 periods: two maxima and two minima, where np.pad reflects about the new edge
    from emd._sift_core import get_padded_extrema

    x = np.sin(np.linspace(0.3, 0.3 + 2.2 * 2 * np.pi, 60))
    lmin, mmin, lmax, mmax = get_padded_extrema(x, mode="both", parabolic_extrema=True,
                                                method="numpypad")
    cl, cm = _sift._padded_extrema(x, 1.0, True)
    tl, tm = _sift._padded_extrema(x, -1.0, True)
    np.testing.assert_allclose(cl, lmax, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cm, mmax, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tl, lmin, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tm, mmin, rtol=0, atol=1e-12)


def test_envelope_is_fitpacks_interpolating_spline_on_emds_grid():
    from scipy.interpolate import splev, splrep

    rng = np.random.default_rng(3)
    locs = np.cumsum(rng.uniform(3.0, 9.0, 40)) - 20.3
    mags = rng.standard_normal(40)
    n = int(locs[-1]) - 5
    out = np.empty(n)
    _sift._envelope(locs, mags, n, out)
    t = np.arange(locs[0], locs[-1])
    ref = splev(t[(t >= 0) & (t < n)], splrep(locs, mags))
    np.testing.assert_allclose(out, ref, rtol=0, atol=1e-12)


def test_ar_lstsq_matches_numpy():
    rng = np.random.default_rng(0)
    X = rng.standard_normal((2300, 8))
    y = rng.standard_normal(2300)
    np.testing.assert_allclose(_sift.ar_lstsq(X, y), np.linalg.lstsq(X, y, rcond=None)[0],
                               rtol=1e-12, atol=0)
    # rank-deficient (a lagged sinusoid has rank 2): the minimum-norm solution, as NumPy's
    c = tone(1.0, DT_BUOY_S)[1]
    X = np.column_stack([c[7 - i:c.size - 1 - i] for i in range(8)])
    a = _sift.ar_lstsq(X, c[8:])
    b = np.linalg.lstsq(X, c[8:], rcond=None)[0]
    assert np.linalg.norm(a - b) / np.linalg.norm(b) < 1e-9


def test_non_convergence_is_reported():
    x = np.random.default_rng(1).standard_normal(4096)
    _, _, status, iters = _sift.sift(x, 4, max_iters=0)
    assert status == _sift.NOT_CONVERGED and iters == 1


def test_flat_peaks_only_is_a_clear_error():
    # every peak and trough is two samples wide: no strict extrema, as emd sees them
    x = np.tile([0.0, 1.0, 1.0, 0.0, -1.0, -1.0], 40)
    with pytest.raises(DataError, match="strict maxima"):
        sift(x, 5)


def test_backend_selection():
    assert make_estimator("hht").config.library == "compiled"
    assert make_estimator("hht", parabolic_extrema=False).config.library == "emd"
    with pytest.raises(ParameterError, match="library='emd'"):
        make_estimator("hht", library="compiled", parabolic_extrema=False)
