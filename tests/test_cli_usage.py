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


@pytest.mark.parametrize("args, match", [
    (["simulate", "regular:H=2,T=8", "--estimator", "fll", "--controller", "passive",
      "--timeseries", "{missing}/ts.nc"], "--timeseries {missing}/ts.nc: folder"),
    (["simulate", "regular:H=2,T=8", "--estimator", "fll", "--controller", "passive",
      "--timeseries", "{dir}"], "is a folder; give a file name"),
    (["estimate", "regular:H=2,T=8", "--estimator", "fll", "--out", "{missing}/e.nc"],
     "does not exist"),
    (["bound", "regular:H=2,T=8", "--out", "{file}/b.nc"], "is a file, not a folder"),
    (["study", "--out", "{file}/out"], "is a file, not a folder"),
    (["tune", "builtin:S1", "--test", "builtin:S2", "--out", "{dir}"], "is a folder"),
    (["tune", "builtin:S1", "--test", "builtin:S2", "--store", "{file}/s.zarr"],
     "is a file, not a folder"),
])
def test_bad_output_path_refused_before_any_work(tmp_path, capsys, args, match):
    (tmp_path / "plain").write_text("x")
    fill = {"missing": str(tmp_path / "missing"), "dir": str(tmp_path),
            "file": str(tmp_path / "plain")}
    args = [a.format(**fill) for a in args]
    code = main(args)
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1, err
    assert match.format(**fill) in lines[0]
    assert not (tmp_path / "missing").exists()


@pytest.mark.parametrize("args, match", [
    (["simulate", "regular:H=2,T=8", "--estimator", "fll", "--controller", "passive",
      "--dt", "1e-7"], "dt_s must be at least 0.001 s"),
    (["spectrum", "regular:H=2,T=8,duration=1e12"], "must be 16 … 1000000"),
    (["spectrum", "regular:H=2,T=8,fs=1e9"], "must be 16 … 1000000"),
    (["spectrum", "jonswap:Hs=2,Tp=8,duration=1e11"], "must be 16 … 1000000"),
    (["simulate", "regular:H=2,T=8", "--estimator", "fll", "--controller", "passive",
      "--water-depth", "0.001"], "not deeper than the body's draught 4 m"),
    (["spectrum", "regular:H=2,H=3,T=8"], "H"),
])
def test_absurd_sizes_and_values_are_refused_before_allocating(capsys, args, match):
    code = main(args)
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1 and match in lines[0], err


def test_a_python_warning_is_one_line_on_stderr(capsys):
    import warnings

    import typer

    from wectune.cli._common import run_app

    app = typer.Typer()

    @app.command()
    def noisy() -> None:
        warnings.warn("first line\n  second line", RuntimeWarning, stacklevel=1)

    @app.command()
    def other() -> None:
        pass

    assert run_app(app, ["noisy"]) == 0
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert err == ["wectune: warning: RuntimeWarning: first line second line"]
    assert warnings.showwarning.__name__ != "_one_line_warning"   # restored afterwards
