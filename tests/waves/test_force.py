"""Excitation force through the FFT, and band-limited resampling."""
import numpy as np
import pytest

from wectune.errors import ConfigError, ParameterError
from wectune.waves import excitation_force, load_record, resample


class FakeDB:
    """He(ω) = 1e5·(1 + 0.5j)·exp(−ω), N/m; 0 above 3 rad/s."""

    def excitation_N_per_m(self, omega):
        w = np.asarray(omega, dtype=float)
        return np.where(w <= 3.0, 1e5 * (1 + 0.5j) * np.exp(-w), 0.0)


def test_regular_wave_force_amplitude_and_phase():
    rec = load_record("regular:H=2,T=8")  # 1800 s holds 225 whole periods: on an FFT bin
    fe = excitation_force(rec, FakeDB())
    w = 2 * np.pi / 8
    he = FakeDB().excitation_N_per_m(w)
    expected = np.real(he * 1.0 * np.exp(1j * w * rec.time_s))
    assert fe.attrs["units"] == "N"
    np.testing.assert_allclose(fe.values, expected, atol=1e-6 * abs(he))


def test_resample_band_limited_is_exact_for_band_limited_signal():
    fs = 1.28
    t = np.arange(2304) / fs
    w1, w2 = 2 * np.pi * 20 / 1800, 2 * np.pi * 300 / 1800
    x = np.cos(w1 * t) + 0.3 * np.sin(w2 * t + 0.2)
    for dt in (0.1, 0.25, 0.3):  # 0.3 s does not divide 1800 s: direct Fourier sum
        y = resample(x, fs, dt)
        tt = np.arange(y.size) * dt
        np.testing.assert_allclose(y, np.cos(w1 * tt) + 0.3 * np.sin(w2 * tt + 0.2), atol=1e-9)


def test_force_resampled_grid():
    rec = load_record("builtin:S2")
    fe = excitation_force(rec, FakeDB(), dt_s=0.1)
    assert fe.sizes["time"] == 18000
    assert fe["time"].values[1] == pytest.approx(0.1)
    fe0 = excitation_force(rec, FakeDB())
    # band-limited interpolation passes through the original samples (t = 0 and t = 25 s)
    np.testing.assert_allclose(fe.values[[0, 250]], fe0.values[[0, 32]], rtol=1e-9, atol=1e-6)


def test_bad_specs():
    with pytest.raises(ConfigError, match="T"):
        load_record("regular:H=2")
    with pytest.raises(ConfigError, match="builtin:S7"):
        load_record("builtin:S7")
    with pytest.raises(ConfigError):
        load_record("regular:H=-1,T=8")
    with pytest.raises(ParameterError):
        resample(np.zeros(10), 1.0, -1.0)
