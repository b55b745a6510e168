"""The waves commands of the CLI."""
import json

from wectune.cli import main


def test_spectrum_json(capsys):
    assert main(["spectrum", "builtin:two-wave", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("Hs_m", "omega_p", "omega_e", "omega_1", "wave_power_W_per_m", "force_omega_e",
                "force_omega_1", "fs_hz", "duration_s", "n_samples", "quality"):
        assert key in out
    assert abs(out["force_omega_e"] - 0.94) <= 0.01


def test_records_json_and_errors(capsys, hebrides_dir):
    assert main(["records", str(hebrides_dir), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["records"]
    assert len(rows) == 48 and all(r["usable"] for r in rows)
    assert main(["spectrum", "/no/such/file.raw"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("wectune: error: /no/such/file.raw") and "Traceback" not in err


def test_spectrum_water_depth_option(capsys):
    assert main(["spectrum", "builtin:S1", "--json"]) == 0
    deep = json.loads(capsys.readouterr().out)
    assert main(["spectrum", "builtin:S1", "--json", "--water-depth", "20"]) == 0
    shallow = json.loads(capsys.readouterr().out)
    assert deep["water_depth_m"] is None and shallow["water_depth_m"] == 20.0
    assert shallow["wave_power_W_per_m"] > deep["wave_power_W_per_m"]
    assert shallow["Hs_m"] == deep["Hs_m"]
    assert main(["spectrum", "builtin:S1", "--water-depth", "0"]) == 2
    err = capsys.readouterr().err
    assert "--water-depth" in err and "Traceback" not in err and err.count("\n") == 1
