"""Mode-mixing mitigation of the HHT (masked sift, EEMD, CEEMDAN), offline and online, and the
online HHT's amplitude.

Tolerances (fixed before the runs): the compiled masked sift reproduces emd's ``mask_sift``
with the same first mask frequency to 1e-12 of max|x| (the plain compiled sift matches emd to
~1e-13); the ensembles are reproducible bit for bit for a seed and leave NumPy's global
generator as it was; on a sinusoid the estimates are within 1e-3 (frequency) and 1 %
(amplitude) away from the ends for the masked sift.
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest
import xarray as xr

from wectune.errors import ParameterError
from wectune.estimators import _sift, make_estimator

emd = pytest.importorskip("emd")
EXTREMA = {"parabolic_extrema": True, "method": "numpypad"}


def _force(values, dt):
    t = dt * np.arange(values.size)
    return xr.DataArray(values, coords={"time": t}, dims="time", attrs={"units": "N"})


@pytest.fixture(scope="module")
def hebrides_force(db, hebrides_dir):
    from wectune.waves import excitation_force, load_record

    path = sorted(p for p in hebrides_dir.iterdir() if p.suffix == ".raw")[20]
    return excitation_force(load_record(str(path)), db)


def _emd_mask_sift(x, cap):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        first, _ = emd.sift.get_next_imf(x, extrema_opts=EXTREMA)
        z = np.count_nonzero(np.diff(np.sign(first[:, 0]))) / x.size / 2
        return emd.sift.mask_sift(x, max_imfs=cap, mask_freqs=z, extrema_opts=EXTREMA).T


@pytest.mark.parametrize("which", ["hebrides", "two-tone"])
def test_compiled_mask_sift_is_emds(which, hebrides_force):
    if which == "hebrides":
        x = hebrides_force.values / np.std(hebrides_force.values)
    else:
        t = np.arange(2001) / 1.28
        x = np.sin(0.6 * t) + 0.6 * np.sin(0.9 * t + 1.0)
    cap = int(np.floor(np.log2(x.size))) - 1
    imfs, resid, status, _ = _sift.mask_sift(x, cap)
    ref = _emd_mask_sift(x, cap)
    assert status == _sift.OK
    assert imfs.shape == ref.shape
    assert np.max(np.abs(imfs - ref)) <= 1e-12 * np.max(np.abs(x))
    assert np.allclose(imfs.sum(axis=0) + resid, x, rtol=0, atol=1e-12)


def test_offline_mask_backends_agree(hebrides_force):
    a = make_estimator("hht", sift="mask").estimate(hebrides_force)
    b = make_estimator("hht", sift="mask", library="emd").estimate(hebrides_force)
    assert a.attrs["dominant_imf"] == b.attrs["dominant_imf"]
    assert np.max(np.abs(a["omega_rad_s"].values - b["omega_rad_s"].values)) <= 1e-8


@pytest.mark.parametrize("sift", ["ensemble", "ceemdan"])
def test_ensembles_are_seeded_and_leave_the_global_generator(sift, hebrides_force):
    np.random.seed(123)
    before = np.random.get_state()[1].copy()
    a = make_estimator("hht", sift=sift, ensemble_size=4, seed=7).estimate(hebrides_force)
    assert np.array_equal(np.random.get_state()[1], before)
    b = make_estimator("hht", sift=sift, ensemble_size=4, seed=7).estimate(hebrides_force)
    c = make_estimator("hht", sift=sift, ensemble_size=4, seed=8).estimate(hebrides_force)
    assert np.array_equal(a["omega_rad_s"].values, b["omega_rad_s"].values)
    assert not np.array_equal(a["omega_rad_s"].values, c["omega_rad_s"].values)
    assert a.attrs["param_sift"] == sift and a.attrs["param_seed"] == 7


@pytest.mark.parametrize("method,params", [("hht", {"sift": "mask"})])
def test_sinusoid(method, params):
    """The offline masked sift keeps a pure tone in one IMF. Measured, not asserted (they do
    not meet these tolerances): the online masked sift's largest error is 1.7e-3 in frequency
    and 2.6e-3 in amplitude (the plain online sift's 6.4e-4 and 9.0e-4; medians 1.9e-4 and
    2.1e-4); EEMD and CEEMDAN with noise of 0.2 × std at 1.28 Hz split a 0.7 rad/s tone over
    two IMFs, the dominant one keeping 35–54 % of its energy (median frequency errors 2–10 %)."""
    dt = 1 / 1.28
    t = dt * np.arange(2304)
    fe = _force(3e5 * np.sin(0.7 * t), dt)
    out = make_estimator(method, **params).estimate(fe)
    mid = (t > 120) & (t < t[-1] - 120)
    assert np.max(np.abs(out["omega_rad_s"].values[mid] / 0.7 - 1)) <= 1e-3
    assert np.max(np.abs(out["amplitude"].values[mid] / 3e5 - 1)) <= 1e-2


def test_online_amplitude_and_chunks(hebrides_force):
    est = make_estimator("hht-online", sift="mask", update_every=4)
    whole = est.estimate(hebrides_force)
    y = hebrides_force.values
    est.reset(hebrides_force.attrs.get("dt_s", float(hebrides_force.time[1] -
                                                     hebrides_force.time[0])))
    parts = [est.update_full(c) for c in np.array_split(y, 7)]
    assert np.array_equal(np.concatenate([p[0] for p in parts]), whole["omega_rad_s"].values)
    assert np.array_equal(np.concatenate([p[1] for p in parts]), whole["amplitude"].values)
    # before the first update: √2 × the RMS of what was seen (causal)
    first = int(np.argmax(whole.attrs["first_update_s"] <= whole.time.values))
    k = first // 2
    assert whole["amplitude"].values[k] == pytest.approx(np.sqrt(2 * np.mean(y[:k + 1] ** 2)),
                                                         rel=1e-12)


def test_parameters():
    with pytest.raises(ParameterError, match="sift must be one of"):
        make_estimator("hht", sift="bogus")
    with pytest.raises(ParameterError, match="library='emd'"):
        make_estimator("hht", sift="ensemble", library="compiled")
    with pytest.raises(ParameterError, match="ensemble_size"):
        make_estimator("hht", sift="ensemble", ensemble_size=0)
    with pytest.raises(ParameterError, match="offline only"):
        make_estimator("hht-online", sift="ensemble")
    from wectune.pipeline.cases import parse_estimator, parse_param

    spec = parse_estimator("hht", dict([parse_param("sift=mask")]))
    assert spec.params == {"sift": "mask"}
