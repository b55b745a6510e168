"""Helpers shared by the CLI commands: error reporting, JSON output."""
from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import sys
import warnings
from pathlib import Path
from typing import Any

import typer

from wectune.errors import ParameterError, WectuneError

#: Exit code for user mistakes (bad file, bad option value, bad configuration).
EXIT_USER_ERROR = 2

#: Help texts shared by the commands, so that one option means one thing everywhere.
RECORD_HELP = ("Record: a file (Datawell .raw, CDIP .nc, Spotter _FLT.csv[.gz], text/CSV), "
               "optionally path#block=N[,block_s=S][,fs=HZ][,units=m|cm|mm][,column=C]; or "
               "builtin:two-wave, builtin:S1..S6, regular:H=2,T=8; a sea from a spectrum: "
               "jonswap:Hs=2,Tp=8[,gamma=3.3,seed=1,duration=1800,fs=1.28], "
               "pm:Hs=2,Tp=8[,...], spectrum:FILE,units=hz|rad_s[,seed=..].")
ESTIMATOR_HELP = ("ekf, fll, hht (any case), or a constant tuning: const:wp, const:we, "
                  "const:w1, const:<statistic> (omega_p, omega_e, omega_1, force_omega_e, "
                  "force_omega_1) or const:<rad/s>.")
PARAM_HELP = "Estimator parameter key=value (repeatable), e.g. --param gamma=0.2."
MEAN_AFTER_HELP = ("Estimates before this time are left out of the estimate's statistics, s "
                   "(at most half the record; the study's mean_after_s).")
HYDRO_HELP = "Hydrodynamic database netCDF (default: the shipped one, the paper's cylinder)."


def check_positive(option: str, value: float | None) -> None:
    """A user error naming ``option`` unless ``value`` is None or positive and finite."""
    if value is not None and not (math.isfinite(value) and value > 0):
        raise ParameterError(f"{option} must be positive and finite, got {value!r}")


def absolute_record(record: str) -> str:
    """A record argument with its file made absolute (workers may run elsewhere)."""
    path, sep, options = record.rpartition("#") if "#" in record else (record, "", "")
    if Path(path).exists():
        return str(Path(path).resolve()) + sep + options
    return record


def _nearest_existing(path: Path) -> Path:
    path = path.absolute()
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def check_output_file(option: str, path: Path | None) -> None:
    """Before any work: ``path`` can be written as a file (its folder exists and is writable,
    it is not a folder). A user error naming ``option`` otherwise."""
    if path is None:
        return
    path = Path(path)
    if path.is_dir():
        raise ParameterError(f"{option} {path}: is a folder; give a file name")
    parent = path.absolute().parent
    if parent.exists() and not parent.is_dir():
        raise ParameterError(f"{option} {path}: {parent} is a file, not a folder")
    if not parent.is_dir():
        raise ParameterError(f"{option} {path}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK) or (path.exists()
                                                      and not os.access(path, os.W_OK)):
        raise ParameterError(f"{option} {path}: not writable")


def check_output_folder(option: str, path: Path | None) -> None:
    """Before any work: ``path`` is, or can be created as, a writable folder. A user error
    naming ``option`` otherwise."""
    if path is None:
        return
    path = Path(path)
    base = _nearest_existing(path)
    if not base.is_dir():
        raise ParameterError(f"{option} {path}: {base} is a file, not a folder")
    if not os.access(base, os.W_OK | os.X_OK):
        raise ParameterError(f"{option} {path}: {base} is not writable")


def fail(message: str) -> None:
    """Report a user mistake and exit with code 2 (no traceback)."""
    typer.echo(f"wectune: error: {message}", err=True)
    raise typer.Exit(EXIT_USER_ERROR)


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if hasattr(value, "tolist") and hasattr(value, "dtype"):  # numpy arrays and scalars
        value = value.tolist()
        if isinstance(value, list):
            return [_jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None  # JSON has no NaN/inf; null means "not available"
    return value


def json_text(payload: dict) -> str:
    """``payload`` as JSON text (numpy scalars converted, NaN/inf as null), newline-ended."""
    return json.dumps(_jsonable(payload), indent=2) + "\n"


def print_json(payload: dict) -> None:
    """Print ``payload`` as JSON on stdout (:func:`json_text`)."""
    sys.stdout.write(json_text(payload))


def _click_exception() -> type:
    """The ClickException class of the click that typer runs on (vendored or not)."""
    return next(c for c in typer.BadParameter.__mro__ if c.__name__ == "ClickException")


def _usage_line(exc) -> str:
    """A usage error as one line: the command, the problem and where the help is."""
    ctx = getattr(exc, "ctx", None)
    where = ctx.command_path if ctx is not None else "wectune"
    message = " ".join(str(exc.format_message()).split())
    return f"wectune: error: {where}: {message} (see '{where} --help')"


def _one_line_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A Python warning as one line on stderr (not the two-line source excerpt)."""
    text = " ".join(str(message).split())
    (file or sys.stderr).write(f"wectune: warning: {category.__name__}: {text}\n")


def run_app(app: typer.Typer, argv: list[str]) -> int:
    """Run the Typer app, mapping user errors to exit code 2 without a traceback.

    Usage errors (an unknown option, a value of the wrong type, a missing argument) and
    wectune's own :class:`WectuneError` are one line on stderr with exit code 2; a command
    given without arguments prints its help (exit 2); Ctrl-C and SIGTERM exit with 130.
    """
    click_exception = _click_exception()
    previous_showwarning = warnings.showwarning
    warnings.showwarning = _one_line_warning
    try:
        code = app(args=argv, prog_name="wectune", standalone_mode=False)
    except SystemExit as exc:
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    except WectuneError as exc:
        typer.echo(f"wectune: error: {exc}", err=True)
        return EXIT_USER_ERROR
    except KeyboardInterrupt:
        typer.echo("wectune: interrupted", err=True)
        return 130
    except click_exception as exc:
        if type(exc).__name__ == "NoArgsIsHelpError":
            exc.show()
        else:
            typer.echo(_usage_line(exc), err=True)
        return exc.exit_code
    except typer.Abort:
        typer.echo("wectune: aborted", err=True)
        return 1
    finally:
        warnings.showwarning = previous_showwarning
    if code == 130:
        typer.echo("wectune: interrupted", err=True)
    return code if isinstance(code, int) else 0


@contextlib.contextmanager
def stop_signals_interrupt():
    """Ctrl-C (SIGINT) and SIGTERM (a batch system stopping the job) both end the command as
    an interrupt, so its clean-up runs (a sweep commits what arrived, a study removes its
    staging folder) and it exits with code 130. SIGINT is set explicitly because a shell
    starts background jobs with it ignored."""
    def handler(signum, frame):
        raise KeyboardInterrupt

    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
