"""The causal setting as a case: estimators given the force observed from the motion."""
from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from wectune.cli import main
from wectune.pipeline import CaseSet, load_context, parse_estimator, run_record
from wectune.pipeline.cases import ConstraintSpec
from wectune.study.results import table_causal_penalty
from wectune.waves import load_record

TOML = """
[records]
specs = ["builtin:S2"]
[[estimators]]
name = "EKF"
method = "ekf"
[[estimators]]
name = "EKF-observed"
method = "ekf"
information = "observed"
[control]
controllers = ["passive"]
[[constraints]]
name = "500kN"
fmax_N = 5e5
[observer]
seed = 1
[outputs]
figures = false
"""


def test_observed_cases_run_the_closed_loop():
    cases = CaseSet((parse_estimator("fll"), parse_estimator("fll", information="observed")),
                    ("passive", "reactive"), (ConstraintSpec("500kN", 5e5),))
    ds = run_record(load_record("builtin:S2"), cases, load_context()).dataset
    assert list(ds["estimator_information"].values) == ["known", "observed"]
    assert (ds["status"].values == "ok").all()
    gof = ds["observer_goodness_of_fit"]
    assert np.isnan(gof.sel(estimator="FLL").values).all()
    # a perfect model without noise recovers the force (the observer's own test: >= 0.95)
    assert (gof.sel(estimator="FLL-observed").values >= 0.95).all()
    assert ds["observer_rms_error_N"].attrs["units"] == "N"
    # the closed loop is another run: its energy differs, its CWR is formed the same way
    e = ds["energy_absorbed_J"].sel(constraint="500kN")
    assert (e.sel(estimator="FLL").values != e.sel(estimator="FLL-observed").values).all()
    np.testing.assert_array_equal(
        ds["cwr"].values, (ds["mean_power_W"] / (10.0 * ds["wave_power_W_per_m"])).values)


def test_study_reports_the_causal_penalty(tmp_path, capsys):
    toml = tmp_path / "c.toml"
    toml.write_text(TOML)
    assert main(["study", str(toml), "--out", str(tmp_path / "out"), "--no-progress",
                 "--no-cache", "--jobs", "1"]) == 0
    ds = xr.load_dataset(tmp_path / "out" / "results.nc")
    rows = table_causal_penalty(ds)
    assert rows[0][:5] == ["controller", "constraint", "method", "known", "observed"]
    assert rows[1][:6] == ["passive", "500kN", "ekf", "EKF", "EKF-observed", 1]
    sel = dict(record="S2", controller="passive", constraint="500kN")
    expected = 1 - float(ds["energy_absorbed_J"].sel(estimator="EKF-observed", **sel)) / \
        float(ds["energy_absorbed_J"].sel(estimator="EKF", **sel))
    assert float(rows[1][8]) == pytest.approx(expected, abs=5e-5)  # the table's 4 digits
    html = (tmp_path / "out" / "report.html").read_text()
    assert "id='causal'" in html and "EKF-observed" in html
    assert (tmp_path / "out" / "tables" / "causal_penalty.csv").is_file()
    # the same case through simulate: the same numbers
    capsys.readouterr()
    assert main(["simulate", "builtin:S2", "--estimator", "ekf", "--controller", "passive",
                 "--force-source", "observed", "--seed", "1", "--json"]) == 0
    sim = json.loads(capsys.readouterr().out)
    assert sim["energy_absorbed_J"] == float(ds["energy_absorbed_J"].sel(
        estimator="EKF-observed", **sel))
    assert sim["force_source"] == "observed" and sim["estimator"] == "ekf@observed"


@pytest.mark.parametrize("argv, words", [
    (["--estimator", "hht", "--force-source", "observed"], "not causal"),
    (["--estimator", "ekf", "--force-source", "guessed"], "must be one of known, observed"),
    (["--estimator", "ekf", "--sensor-noise", "0.01,0.01"], "--force-source observed"),
    (["--estimator", "ekf", "--force-source", "observed", "--sensor-noise", "0.01"],
     "two numbers"),
    (["--estimator", "ekf", "--force-source", "observed", "--sensor-noise", "-1,0"],
     "--sensor-noise"),
])
def test_bad_causal_options_exit_2(argv, words, capsys):
    assert main(["simulate", "builtin:S2", "--controller", "passive", *argv]) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1
