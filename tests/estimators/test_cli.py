"""``wectune estimate``: parameter parsing, JSON output and error exit codes."""
from __future__ import annotations

import json


from wectune.cli import main
from wectune.cli.estimate_cmd import parse_param


def test_parse_param_types():
    assert parse_param("gamma=0.2") == ("gamma", 0.2)
    assert parse_param("max_imfs=3") == ("max_imfs", 3)
    assert parse_param("gain=lowpass") == ("gain", "lowpass")
    assert parse_param("parabolic_extrema=false") == ("parabolic_extrema", False)


def test_bad_param_exits_2(capsys):
    assert main(["estimate", "builtin:two-wave", "--param", "gamma=-1"]) == 2
    err = capsys.readouterr().err
    assert "gamma" in err and "Traceback" not in err
    assert main(["estimate", "builtin:two-wave", "--param", "nokey"]) == 2


def test_estimate_json_on_builtin_two_wave(capsys, tmp_path):
    out = tmp_path / "ekf.nc"
    code = main(["estimate", "builtin:two-wave", "--method", "ekf", "--json", "--out", str(out)])
    assert code == 0
    payload = json.loads(capsys.readouterr().out)
    for key in ("mean", "median", "p05", "p95", "min", "max", "n_clamped", "transient_s"):
        assert key in payload
    assert abs(payload["mean"] - 0.96) < 0.02
    import xarray as xr
    with xr.open_dataset(out) as ds:
        assert ds.omega_rad_s.attrs["units"] == "rad/s"
