"""The drivers are thin: simulate, estimate, study and sweep give the same numbers.

For one record and one case, ``wectune simulate --json``, ``wectune estimate --json`` (the
estimate only), the study's results.nc and the sweep store must agree bit for bit: they all
run :func:`wectune.pipeline.run_record`. The study and the sweep run the default case set
(16 cases, batched); ``simulate`` runs the one case alone.
"""
from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from tests.pipeline.test_record import check_units
from wectune.cli import main

RECORD = "builtin:S1"
#: the case compared: the study's EKF, passive control, 500 kN
CASE = dict(estimator="EKF", controller="passive", constraint="500kN")
FAST_TOML = """
[records]
specs = ["builtin:S1"]
[[estimators]]
name = "EKF"
method = "ekf"
[[estimators]]
name = "FLL"
method = "fll"
[[estimators]]
name = "const-we"
method = "constant"
at = "omega_e"
[control]
controllers = ["passive", "reactive"]
[[constraints]]
name = "unconstrained"
fmax_N = "none"
[[constraints]]
name = "500kN"
fmax_N = 500000.0
[bound]
sets = ["force"]
[outputs]
figures = false
report = false
"""


def _json(capsys, argv):
    code = main(argv)
    captured = capsys.readouterr()
    assert code == 0, captured.err
    return json.loads(captured.out)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The study and the sweep of the same configuration (run once for the module)."""
    tmp = tmp_path_factory.mktemp("drivers")
    toml = tmp / "fast.toml"
    toml.write_text(FAST_TOML)
    assert main(["study", str(toml), "--out", str(tmp / "study"), "--no-progress",
                 "--no-cache", "--jobs", "1"]) == 0
    assert main(["sweep", str(toml), RECORD, "--store", str(tmp / "s.zarr"), "--workers", "1",
                 "--no-progress"]) == 0
    from wectune.study.sweep import open_sweep

    return xr.load_dataset(tmp / "study" / "results.nc"), open_sweep(tmp / "s.zarr")


def test_four_drivers_give_identical_numbers(runs, capsys):
    study, store = runs
    sim = _json(capsys, ["simulate", RECORD, "--estimator", "ekf", "--controller", "passive",
                         "--fmax", "5e5", "--json"])
    est = _json(capsys, ["estimate", RECORD, "--estimator", "ekf", "--json"])
    s = study.sel(record="S1", **CASE)
    w = store.sel(record="S1", **CASE)
    for name, value in (("cwr", sim["cwr"]), ("energy_absorbed_J", sim["energy_absorbed_J"]),
                        ("omega_hat_mean", sim["omega_hat_mean_rad_s"])):
        # bit for bit: the same composition, not merely close numbers
        assert float(s[name]) == value, name
        assert float(w[name]) == value, name
    assert est["omega_hat_mean_rad_s"] == sim["omega_hat_mean_rad_s"]
    assert est["mean"] == sim["omega_hat_mean_rad_s"]
    assert sim["mean_after_s"] == float(s["record_mean_after_s"]) == 60.0
    assert sim["record"]["key"] == str(s["record_key"].values) == str(w["record_key"].values)


def test_results_and_store_share_one_schema(runs):
    study, store = runs
    check_units(study)
    # the store adds the records' start as a datetime64 coordinate (decoded: no units)
    assert store["start_time"].dtype.kind == "M" and "start_time" in store.coords
    check_units(store.drop_vars("start_time"))
    shared = set(study.data_vars) & set(store.data_vars)
    assert set(study.data_vars) - shared == set()           # nothing only the study has
    assert set(store.data_vars) - shared == {"record_stamp"}  # the store's resume stamp
    for name in shared:
        assert study[name].dims == store[name].dims, name
        assert study[name].attrs.get("units") == store[name].attrs.get("units"), name
    assert list(study["record"].values) == list(store["record"].values) == ["S1"]
    for name in ("cwr", "energy_absorbed_J", "max_excursion_m", "omega_hat_mean", "Hs_m"):
        np.testing.assert_array_equal(study[name].values, store[name].values, err_msg=name)
