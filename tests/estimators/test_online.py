"""EKF and SOGI-FLL: pure tones, frequency steps, two-wave force, chunking, parameters."""
from __future__ import annotations

import math

import numpy as np
import pytest

from wectune.errors import ParameterError
from wectune.estimators import EKFEstimator, FLLEstimator, make_estimator
from tests.estimators.conftest import DT_BUOY_S, OMEGA_A, OMEGA_B, tone

RATES = [DT_BUOY_S, 0.1]


@pytest.mark.parametrize("dt_s", RATES)
@pytest.mark.parametrize("method", ["ekf", "fll"])
@pytest.mark.parametrize("omega", [0.6, 1.0, 1.5])
def test_pure_tone_converges_within_0p1_percent(method, dt_s, omega):
    t, y = tone(omega, dt_s)
    w = make_estimator(method).estimate(y, dt_s).omega_rad_s.values
    tail = t > 900.0  # second half of the record: well past the transient
    assert np.max(np.abs(w[tail] / omega - 1.0)) < 1e-3


@pytest.mark.parametrize("gain", ["lowpass", "normalised", "instantaneous"])
def test_fll_gain_forms_exact_on_tone_at_buoy_rate(gain):
    # prewarped Tustin: a tone is a fixed point at its own frequency (Euler would be -11 %)
    t, y = tone(1.0, DT_BUOY_S)
    ds = make_estimator("fll", gain=gain).estimate(y, DT_BUOY_S)
    assert abs(ds.omega_rad_s.values[-1] - 1.0) < 1e-9
    assert abs(ds.amplitude.values[-1] / 3.0e5 - 1.0) < 1e-6


@pytest.mark.parametrize("method", ["ekf", "fll"])
def test_amplitude_and_phase_of_a_tone(method):
    t, y = tone(1.0, 0.1)
    ds = make_estimator(method).estimate(y, 0.1)
    assert abs(ds.amplitude.values[-1] / 3.0e5 - 1.0) < 1e-2
    dphi = np.angle(np.exp(1j * (ds.phase_rad.values[-1] - (t[-1] + 0.3))))
    assert abs(dphi) < 1e-2


def settling_time(t, w, t_step, target, tol=0.02):
    """Time after the step until |w/target - 1| stays below tol."""
    bad = (t >= t_step) & (np.abs(w / target - 1.0) >= tol)
    return (t[bad][-1] - t_step) if bad.any() else 0.0


# Documented settling times (2 % band) for a step 0.8 -> 1.0 rad/s of a tone, default
# parameters, measured at 1.28 Hz and 10 Hz: EKF 163-164 s (set by q_omega = 1e-4: the EKF
# trusts its frequency model), FLL (lowpass gain) 11-14 s. The bound asserted is 1.25x.
SETTLING_BOUND_S = {"ekf": 205.0, "fll": 18.0}


@pytest.mark.parametrize("method", ["ekf", "fll"])
def test_frequency_step_settles(method):
    dt = DT_BUOY_S
    t = np.arange(0.0, 1200.0, dt)
    w_true = np.where(t < 600.0, 0.8, 1.0)
    phase = np.cumsum(w_true) * dt
    w = make_estimator(method).estimate(np.cos(phase), dt).omega_rad_s.values
    ts = settling_time(t, w, 600.0, 1.0)
    assert ts < SETTLING_BOUND_S[method], f"{method} settling {ts:.1f} s"
    assert np.max(np.abs(w[t > 600.0 + ts] - 1.0)) < 0.02


def test_two_wave_ekf_mean(two_wave):
    t, fe, a, b = two_wave
    w = make_estimator("ekf").estimate(fe, DT_BUOY_S).omega_rad_s.values
    mean = w[t > 300.0].mean()
    assert abs(mean - 0.96) <= 0.02  # paper §V-C
    # amplitude²-weighted frequency (ω1 of the force spectrum)
    omega1 = (a * a * OMEGA_A + b * b * OMEGA_B) / (a * a + b * b)
    assert abs(mean - omega1) < 0.01


@pytest.mark.parametrize("gain", ["lowpass", "normalised"])
def test_two_wave_fll_mean(two_wave, gain):
    t, fe, _, _ = two_wave
    w = make_estimator("fll", gain=gain).estimate(fe, DT_BUOY_S).omega_rad_s.values
    assert abs(w[t > 300.0].mean() - 0.93) <= 0.02  # paper §V-C


def test_two_wave_fll_instantaneous_locks_to_dominant_tone(two_wave):
    t, fe, _, _ = two_wave
    w = make_estimator("fll", gain="instantaneous").estimate(fe, DT_BUOY_S).omega_rad_s.values
    assert abs(np.mean(w[t > 300.0]) - OMEGA_A) < 0.02  # measured 1.054 (median 0.996)


@pytest.mark.parametrize("cls,params", [(EKFEstimator, {}), (FLLEstimator, {}),
                                        (FLLEstimator, {"gain": "instantaneous"}),
                                        (FLLEstimator, {"gain": "normalised",
                                                        "input_scale": 8.1e5}),
                                        (EKFEstimator, {"input_scale": 8.1e5})])
def test_chunked_equals_whole_record(two_wave, cls, params):
    t, fe, _, _ = two_wave
    whole = cls(**params).estimate(fe, DT_BUOY_S)
    est = cls(**params)
    est.reset(DT_BUOY_S, fe[0])
    cuts = [1, 2, 17, 500, 501, 1999]
    parts = [est.update_full(c) for c in np.split(fe, cuts)]
    for i, name in enumerate(["omega_rad_s", "amplitude", "phase_rad"]):
        chunked = np.concatenate([p[i] for p in parts])
        assert np.array_equal(chunked, whole[name].values), name  # bit for bit
    assert est.n_clamped == whole.attrs["n_clamped"]


def test_sample_by_sample_equals_whole_record():
    t, y = tone(0.9, DT_BUOY_S, duration_s=200.0)
    whole = make_estimator("ekf").estimate(y, DT_BUOY_S).omega_rad_s.values
    est = make_estimator("ekf")
    est.reset(DT_BUOY_S, y[0])
    single = np.array([est.update([v])[0] for v in y])
    assert np.array_equal(single, whole)


def test_output_dataset_contract(two_wave):
    t, fe, _, _ = two_wave
    for method in ("ekf", "fll"):
        ds = make_estimator(method).estimate(fe, DT_BUOY_S)
        assert ds.omega_rad_s.attrs["units"] == "rad/s"
        assert ds.sizes["time"] == fe.size
        np.testing.assert_allclose(ds.time.values, t)
        assert ds.attrs["method"] == method and ds.attrs["n_clamped"] == 0
        assert ds.attrs["causal"] == 1


def test_clamping_is_counted():
    # a tone far above the configured band drives ω to the upper clamp
    t, y = tone(3.0, 0.1, duration_s=300.0)
    for method in ("ekf", "fll"):
        ds = make_estimator(method, omega_max_rad_s=1.5).estimate(y, 0.1)
        assert ds.attrs["n_clamped"] > 0
        assert ds.omega_rad_s.values.max() <= 1.5


@pytest.mark.parametrize("method,params,word", [
    ("ekf", {"r": 0.0}, "r"), ("ekf", {"q_psi": -1.0}, "q_psi"),
    ("ekf", {"q_matrix": np.diag([1.0, 1.0, -1e-3])}, "q_matrix"),
    ("ekf", {"p0_matrix": [[1, 2, 0], [2, 1, 0], [0, 0, 1]]}, "p0_matrix"),
    ("ekf", {"q_matrix": [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]}, "symmetric"),
    ("fll", {"gamma": 0.0}, "gamma"), ("fll", {"gamma": -0.16}, "gamma"),
    ("fll", {"kappa": float("nan")}, "kappa"), ("fll", {"gain": "fast"}, "gain"),
    ("ekf", {"omega_max_rad_s": 0.05}, "omega_max"), ("ekf", {"nonsense": 1}, "valid"),
    ("kalman", {}, "unknown estimator"),
])
def test_bad_parameters_raise_parameter_error(method, params, word):
    with pytest.raises(ParameterError, match=word):
        make_estimator(method, **params)


def test_fll_omega_max_must_be_below_nyquist():
    with pytest.raises(ParameterError, match="Nyquist"):
        make_estimator("fll", omega_max_rad_s=5.0).estimate(np.cos(np.arange(100.0)), 1.0)


def test_fll_normalised_online_needs_scale():
    est = make_estimator("fll", gain="normalised")
    with pytest.raises(ParameterError, match="input_scale"):
        est.reset(0.1, 1.0)
    ds = est.estimate(np.cos(0.1 * np.arange(2000)), 0.1)
    assert ds.attrs["causal"] == 0  # whole-record normalisation flagged


def test_update_before_reset_is_an_error():
    with pytest.raises(ParameterError, match="reset"):
        make_estimator("ekf").update([1.0, 2.0])


def test_ekf_covariance_stays_positive_definite(two_wave):
    t, fe, _, _ = two_wave
    est = make_estimator("ekf")
    est.reset(DT_BUOY_S, fe[0])
    est.update(fe)
    assert np.all(np.linalg.eigvalsh(est._P) > 0.0)
    assert math.isfinite(est._x[2])


def test_divergence_is_an_error_not_nan(two_wave):
    t, fe, _, _ = two_wave
    with pytest.raises(ParameterError, match="diverged"):
        make_estimator("fll", gain="normalised", input_scale=1.0).estimate(fe, DT_BUOY_S)
