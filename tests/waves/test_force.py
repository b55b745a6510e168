"""Excitation force as a linear convolution with the truncated kernel, and band-limited
resampling."""
import numpy as np
import pytest

from wectune.errors import ConfigError, ParameterError
from wectune.waves import SeaRecord, excitation_force, load_record, resample
from wectune.waves.force import excitation_kernel_for, excitation_on_fft_grid, kernel_span_s
from wectune.waves.record import QualityLog


class FakeDB:
    """He(ω) = 1e5·exp(−(ω/1.2)²)·exp(−0.5iω)·(1 − (ω/3)²)², N/m, 0 above 3 rad/s.

    Smooth (value and slope vanish at the cut-off, Gaussian about ω = 0), so its kernel is a
    narrow bump and the span is short; the delay of 0.5 s makes He complex.
    """

    def excitation_N_per_m(self, omega):
        w = np.asarray(omega, dtype=float)
        taper = np.clip(1.0 - (w / 3.0) ** 2, 0.0, None) ** 2
        return np.where(w <= 3.0, 1e5 * np.exp(-(w / 1.2) ** 2 - 0.5j * w) * taper, 0.0)


def _record(elevation, fs_hz=1.28, source="test"):
    return SeaRecord(np.asarray(elevation, dtype=float), fs_hz, None, source, "", QualityLog())


def _circular(rec, db):
    """The reference study's force: the FFT product over the whole record (circular)."""
    n = rec.n_samples
    omega = 2 * np.pi * np.fft.rfftfreq(n, rec.dt_s)
    return np.fft.irfft(np.fft.rfft(rec.elevation_m) * excitation_on_fft_grid(db, omega), n)


def test_regular_wave_force_amplitude_and_phase_away_from_the_ends():
    rec = load_record("regular:H=2,T=8")
    fe = excitation_force(rec, FakeDB())
    w = 2 * np.pi / 8
    he = FakeDB().excitation_N_per_m(w)
    expected = np.real(he * 1.0 * np.exp(1j * w * rec.time_s))
    span = fe.attrs["kernel_span_s"]
    assert 0 < span < 60
    mid = (rec.time_s > span) & (rec.time_s < rec.duration_s - span)
    assert fe.attrs["units"] == "N"
    # the kernel's tail beyond the span holds ≤ 1e-4 of its ℓ2 norm
    np.testing.assert_allclose(fe.values[mid], expected[mid], atol=1e-3 * abs(he))
    # at the ends the wave is switched on and off: the zero padding shows
    assert abs(fe.values[0] - expected[0]) > 0.05 * abs(he)


def test_linear_force_differs_from_circular_only_near_the_ends(db_shipped):
    for spec in ("builtin:S1", "builtin:S2", "builtin:two-wave"):
        rec = load_record(spec)
        fe = excitation_force(rec, db_shipped).values
        old = _circular(rec, db_shipped)
        p = excitation_kernel_for(db_shipped, rec.dt_s).span_n
        # Bound on the middle: the two differ only by kernel lags beyond the span, so
        # |Δfe| ≤ ‖h_circ(|d| > p)‖₂ ‖ζ‖₂ (Cauchy–Schwarz), h_circ the record-length kernel.
        n = rec.n_samples
        h_circ = np.fft.irfft(excitation_on_fft_grid(
            db_shipped, 2 * np.pi * np.fft.rfftfreq(n, rec.dt_s)), n)
        lags = np.minimum(np.arange(n), n - np.arange(n))
        bound = np.linalg.norm(h_circ[lags > p]) * np.linalg.norm(rec.elevation_m)
        # kernel taps of the long grid vs the record-length grid differ by round-off only
        mid = slice(2 * p, n - 2 * p)
        diff = np.abs(fe - old)
        assert diff[mid].max() <= bound + 1e-9 * np.abs(old).max()
        assert diff[mid].max() <= 1e-3 * old.std(), spec
        # near the ends the circular product wraps the record's other end in
        assert diff[:p].max() > 0.05 * old.std(), spec
        assert diff[-p:].max() > 0.05 * old.std(), spec


def test_force_depends_on_the_elevation_within_the_span_only(db_shipped):
    """Two records equal up to T1 and different after: fe identical (bit for bit) up to
    T1 − span, different after T1."""
    rng = np.random.default_rng(11)
    base = load_record("builtin:S2")
    z1 = base.elevation_m.copy()
    z2 = z1.copy()
    k1 = 1200
    z2[k1:] = rng.normal(0.0, z1.std(), z1.size - k1)
    r1, r2 = _record(z1), _record(z2)
    for dt_s in (None, r1.dt_s / 8):
        f1 = excitation_force(r1, db_shipped, dt_s=dt_s)
        f2 = excitation_force(r2, db_shipped, dt_s=dt_s)
        t = f1.time.values
        t1 = k1 * r1.dt_s
        span = f1.attrs["kernel_span_s"]
        before = t <= t1 - span - 1e-9
        assert np.array_equal(f1.values[before], f2.values[before])
        after = t >= t1
        assert np.abs(f1.values[after] - f2.values[after]).max() > 0.1 * f1.values.std()
        # and the dependence reaches back to no more than one span before T1
        first_diff = t[np.flatnonzero(f1.values != f2.values)[0]]
        assert t1 - span - 1e-9 <= first_diff <= t1


def test_span_of_the_shipped_database(db_shipped):
    span = kernel_span_s(db_shipped, 1 / 1.28)
    # He's cut-off at 4 rad/s rings as 1/t: the 1e-4 tail level is reached in tens of seconds
    assert 5.0 < span < 60.0
    k = excitation_kernel_for(db_shipped, 1 / 1.28)
    assert k.taps.shape == (1, 2 * k.span_n + 1)


def test_resample_band_limited_is_exact_for_band_limited_signal():
    fs = 1.28
    t = np.arange(2304) / fs
    w1, w2 = 2 * np.pi * 20 / 1800, 2 * np.pi * 300 / 1800
    x = np.cos(w1 * t) + 0.3 * np.sin(w2 * t + 0.2)
    for dt in (0.1, 0.25, 0.3):  # 0.3 s does not divide 1800 s: direct Fourier sum
        y = resample(x, fs, dt)
        tt = np.arange(y.size) * dt
        np.testing.assert_allclose(y, np.cos(w1 * tt) + 0.3 * np.sin(w2 * tt + 0.2), atol=1e-9)


@pytest.mark.parametrize("dt_s", [0.1, 0.78125 / 8])
def test_force_resampled_grid(dt_s):
    rec = load_record("builtin:S2")
    fe = excitation_force(rec, FakeDB(), dt_s=dt_s)
    n_expected = int(np.floor(1800.0 / dt_s - 1e-9)) + 1
    assert fe.sizes["time"] == n_expected
    assert fe["time"].values[1] == pytest.approx(dt_s)
    fe0 = excitation_force(rec, FakeDB())
    # both the fine-grid convolution and the band-limited interpolation pass through the
    # record-grid samples (t = 0, t = 25 s and t = 1000 s)
    idx = np.round(np.array([0.0, 25.0, 1000.0]) / dt_s).astype(int)
    np.testing.assert_allclose(fe.values[idx], fe0.values[[0, 32, 1280]], rtol=1e-9,
                               atol=1e-9 * np.abs(fe0.values).max())


def test_fine_grid_force_of_a_regular_wave_is_exact(db_shipped):
    """On a fine grid the convolution with the kernel sampled there is exact for a
    band-limited record."""
    rec = load_record("regular:H=2,T=8")
    fe = excitation_force(rec, db_shipped, dt_s=rec.dt_s / 8)
    t = fe.time.values
    w = 2 * np.pi / 8
    he = complex(db_shipped.excitation_N_per_m(w))
    span = fe.attrs["kernel_span_s"]
    mid = (t > span) & (t < rec.duration_s - span)
    np.testing.assert_allclose(fe.values[mid], np.real(he * np.exp(1j * w * t[mid])),
                               atol=1e-3 * abs(he))


def test_bad_specs():
    with pytest.raises(ConfigError, match="T"):
        load_record("regular:H=2")
    with pytest.raises(ConfigError, match="builtin:S7"):
        load_record("builtin:S7")
    with pytest.raises(ConfigError):
        load_record("regular:H=-1,T=8")
    with pytest.raises(ParameterError):
        resample(np.zeros(10), 1.0, -1.0)
    with pytest.raises(ParameterError):
        excitation_force(load_record("builtin:S1"), FakeDB(), dt_s=-0.1)


@pytest.fixture(scope="module")
def db_shipped():
    from wectune.hydro import load_database

    return load_database()
