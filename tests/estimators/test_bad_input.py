"""Bad input: NaN, zero, constant, too short, bad dt: clear errors naming the problem."""
from __future__ import annotations

import numpy as np
import pytest

from wectune.errors import DataError, ParameterError
from wectune.estimators import make_estimator

METHODS = ["ekf", "fll", "hht"]


@pytest.mark.parametrize("method", METHODS)
def test_nan_in_input(method):
    y = np.cos(0.1 * np.arange(2000.0))
    y[123] = np.nan
    with pytest.raises(DataError, match="non-finite samples .*index 123"):
        make_estimator(method).estimate(y, 0.5)


@pytest.mark.parametrize("method", METHODS)
def test_zero_signal(method):
    with pytest.raises(DataError, match="identically zero"):
        make_estimator(method).estimate(np.zeros(2000), 0.5)


@pytest.mark.parametrize("method", METHODS)
def test_constant_signal(method):
    with pytest.raises(DataError, match="constant"):
        make_estimator(method).estimate(np.full(2000, 4.2), 0.5)


@pytest.mark.parametrize("method", METHODS)
def test_too_short(method):
    with pytest.raises(DataError, match="samples; at least"):
        make_estimator(method).estimate(np.cos(np.arange(5.0)), 0.5)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("dt", [0.0, -1.0, float("nan")])
def test_bad_dt(method, dt):
    with pytest.raises(ParameterError, match="dt_s"):
        make_estimator(method).estimate(np.cos(np.arange(200.0)), dt)


def test_hht_too_few_extrema():
    with pytest.raises(DataError, match="extrema"):
        make_estimator("hht").estimate(np.linspace(0.0, 1.0, 500) ** 2, 0.5)


def test_nan_in_online_chunk():
    est = make_estimator("fll")
    est.reset(0.5, 1.0)
    with pytest.raises(DataError, match="non-finite"):
        est.update([1.0, np.inf])


def test_leading_zeros_then_signal_is_handled():
    # running normaliser: zeros before the first wave carry no information and change nothing
    t = np.arange(0.0, 1800.0, 0.5)
    y = np.where(t < 100.0, 0.0, np.cos(1.1 * t))
    w = make_estimator("ekf").estimate(y, 0.5).omega_rad_s.values
    assert np.all(np.isfinite(w)) and abs(w[-1] - 1.1) < 1e-3


def test_two_d_input_rejected():
    with pytest.raises(DataError, match="1-D"):
        make_estimator("ekf").estimate(np.ones((10, 10)), 0.5)
