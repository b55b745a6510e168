"""`wectune tune` on the command line: JSON contract and user errors (exit 2, one line)."""
from __future__ import annotations

import json

import pytest

from wectune.cli import main


def test_tune_json_has_the_promised_keys(tmp_path, capsys):
    grid = tmp_path / "g.toml"
    grid.write_text("[constant]\nvalue_rad_s = [0.55, 0.75]\n")
    out = tmp_path / "tune.json"
    code = main(["tune", "builtin:S1", "builtin:S2", "--test", "builtin:S3", "--grid",
                 str(grid), "--controller", "passive", "--workers", "1", "--no-progress",
                 "--json", "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    payload = json.loads(captured.out)
    assert payload["split"]["train"] == ["builtin:S1", "builtin:S2"]
    assert payload["split"]["test"] == ["builtin:S3"]
    best = payload["best_causal"]
    assert set(best) >= {"estimator", "controller", "params"}
    assert best["estimator"] in ("const:0.55", "const:0.75")
    assert isinstance(payload["ratio_best_causal_to_offline_hht"], float)
    names = {(r["name"], r["controller"]) for r in payload["held_out"]}
    assert {("HHT", "reactive"), ("HHT", "passive"), ("EKF", "passive"),
            ("FLL", "passive")} <= names
    assert all("cwr_mean" in r and "fraction_of_bound_force_mean" in r
               for r in payload["held_out"])
    assert json.loads(out.read_text())["best_causal"] == best
    assert payload["store"] is None   # a temporary store, removed


@pytest.mark.parametrize("args, match", [
    (["builtin:S1", "builtin:S2", "--objective", "power"], "--objective must be one of"),
    (["builtin:S1", "builtin:S2", "--train-fraction", "1.5", "--split", "file"],
     "--train-fraction"),
    (["builtin:S1", "builtin:S2", "--split", "time"], "has no start time"),
    (["builtin:S1", "--test", "builtin:S1"], "no training records"),
    (["builtin:S1", "builtin:S2", "--controller", "bang"], "--controller must be one of"),
    (["builtin:S1", "builtin:S2", "--grid", "missing.toml"], "no such tuning grid"),
    (["builtin:S1", "builtin:S2", "--fmax", "-3"], "--fmax must be a positive"),
    ([], "give the records"),
])
def test_user_errors_are_one_line_exit_2(capsys, args, match):
    code = main(["tune", *args, "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and match in lines[0], err
