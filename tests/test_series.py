"""uniform_series: the one check of a signal on a uniform time grid."""
from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from wectune.errors import DataError, ParameterError
from wectune.series import uniform_series


def _da(values, t):
    return xr.DataArray(np.asarray(values, float), dims="time", coords={"time": t})


def test_both_forms_give_the_same_series():
    t = 5.0 + 0.25 * np.arange(8)
    a = uniform_series(_da(np.arange(8), t), what="x")
    b = uniform_series(np.arange(8), 0.25, what="x")
    assert (a.dt_s, a.t0_s, b.dt_s, b.t0_s) == (0.25, 5.0, 0.25, 0.0)
    np.testing.assert_array_equal(a.values, b.values)
    np.testing.assert_allclose(a.time_s, t)


@pytest.mark.parametrize("signal, dt, error, words", [
    (_da(np.ones(5), [0, 1, 2, 4, 5]), None, DataError, "uniform and increasing"),
    (_da(np.ones(5), [4, 3, 2, 1, 0]), None, DataError, "uniform and increasing"),
    (_da(np.ones(5), np.arange(5.0)), 0.5, ParameterError, "steps by 1 s"),
    (np.ones(5), None, ParameterError, "dt_s is required"),
    (np.ones(5), -1.0, ParameterError, "positive"),
    (np.ones((2, 3)), 1.0, DataError, "1-D"),
    (np.ones(1), 1.0, DataError, "at least 2"),
    (np.array([1.0, np.nan, 2.0, np.inf]), 0.5, DataError,
     "2 non-finite samples (first at index 1, t = 0.5 s)"),
])
def test_bad_signals_are_named(signal, dt, error, words):
    with pytest.raises(error) as info:
        uniform_series(signal, dt, what="the signal")
    assert words in str(info.value) and str(info.value).startswith("the signal")


def test_the_simulator_reports_its_inputs_as_parameter_errors():
    with pytest.raises(ParameterError, match="non-finite"):
        uniform_series(np.array([1.0, np.nan]), 1.0, what="f", data_error=ParameterError)
