"""Usage errors of every command: one line on stderr, exit 2, no traceback or panel."""
from __future__ import annotations

import pytest

from wectune.cli import main


@pytest.mark.parametrize("args, match", [
    (["simulate", "regular:H=2,T=8", "--estimator", "fll", "--controller", "passive",
      "--dt", "abc"], "wectune simulate: Invalid value for '--dt'"),
    (["simulate"], "wectune simulate: Missing argument 'record'"),
    (["simulate", "regular:H=2,T=8", "--bogus"], "No such option: --bogus"),
    (["nosuch"], "No such command 'nosuch'"),
    (["sweep", "--workers", "two"], "wectune sweep: Invalid value for '--workers'"),
    (["study", "--jobs"], "Option '--jobs' requires an argument"),
    (["bound", "builtin:S1", "--fmax"], "Option '--fmax' requires an argument"),
    (["tune", "builtin:S1", "--train-fraction", "half"],
     "wectune tune: Invalid value for '--train-fraction'"),
])
def test_usage_error_is_one_line_exit_2(capsys, args, match):
    code = main(args)
    captured = capsys.readouterr()
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert code == 2
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("wectune: error: ") and match in lines[0]
    assert "--help" in lines[0]


def test_help_and_version_exit_0(capsys):
    assert main(["--version"]) == 0
    assert main(["simulate", "--help"]) == 0
    assert "Usage" in capsys.readouterr().out
