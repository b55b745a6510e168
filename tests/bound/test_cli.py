"""``wectune bound``: JSON keys, the netCDF output, errors as one line with exit code 2."""
from __future__ import annotations

import json
import math

import pytest
import xarray as xr

from wectune.cli import main

REQUIRED_KEYS = ("mean_power_W", "cwr", "energy_absorbed_J", "max_force_N", "max_excursion_m",
                 "status", "solve_s", "n_frequencies")


def test_json_and_netcdf(tmp_path, capsys):
    out = tmp_path / "bound.nc"
    code = main(["bound", "regular:H=2,T=8", "--fmax", "3e5", "--xmax", "2.0", "--json",
                 "--out", str(out)])
    assert code == 0
    payload = json.loads(capsys.readouterr().out)
    for key in REQUIRED_KEYS:
        assert key in payload, key
    assert payload["status"] == "optimal"
    assert payload["constraint_set"] == "force+stroke"
    assert payload["cwr"] == pytest.approx(
        payload["mean_power_W"] / (payload["width_m"] * payload["wave_power_W_per_m"]))
    assert payload["max_force_N"] <= 3e5 * (1 + payload["max_violation_rel"]) * (1 + 1e-9)
    with xr.open_dataset(out) as ds:
        assert float(ds.mean_power_W) == pytest.approx(payload["mean_power_W"])
        for key in ("pto_force_N", "position_m", "velocity_m_s"):
            assert ds[key].attrs["units"]
            assert ds[key].sizes["time"] > 0


def test_unconstrained_and_windows(capsys):
    assert main(["bound", "regular:H=2,T=8", "--fmax", "none", "--json"]) == 0
    free = json.loads(capsys.readouterr().out)
    assert free["constraint_set"] == "none" and free["iterations"] == 0
    assert main(["bound", "regular:H=2,T=8", "--window-s", "600", "--json"]) == 0
    win = json.loads(capsys.readouterr().out)
    assert win["n_windows"] >= 2
    assert math.isfinite(win["mean_power_W"]) and win["mean_power_W"] < free["mean_power_W"]


def test_text_output(capsys):
    assert main(["bound", "regular:H=2,T=8"]) == 0
    out = capsys.readouterr().out
    assert "mean power" in out and "CWR" in out and "band" in out


@pytest.mark.parametrize("args,match", [
    (["--fmax", "lots"], "--fmax"), (["--fmax", "-5"], "--fmax"), (["--xmax", "0"], "--xmax"),
    (["--window-s", "-1"], "--window-s"), (["--out", "x.txt"], "--out"),
])
def test_bad_options_exit_2_with_one_line(capsys, args, match):
    code = main(["bound", "regular:H=2,T=8", *args])
    err = capsys.readouterr().err
    assert code == 2
    assert match in err and err.count("\n") == 1 and "Traceback" not in err


def test_missing_record_exits_2(capsys, tmp_path):
    assert main(["bound", str(tmp_path / "nope.raw")]) == 2
    assert "Traceback" not in capsys.readouterr().err
