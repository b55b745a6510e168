"""Helpers shared by the CLI commands: error reporting, JSON output."""
from __future__ import annotations

import contextlib
import json
import math
import signal
import sys
from typing import Any

import numpy as np
import typer

from wectune.errors import WectuneError

#: Exit code for user mistakes (bad file, bad option value, bad configuration).
EXIT_USER_ERROR = 2


def fail(message: str) -> None:
    """Report a user mistake and exit with code 2 (no traceback)."""
    typer.echo(f"wectune: error: {message}", err=True)
    raise typer.Exit(EXIT_USER_ERROR)


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [_jsonable(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None  # JSON has no NaN/inf; null means "not available"
    return value


def print_json(payload: dict) -> None:
    """Print ``payload`` as JSON on stdout (numpy scalars converted, NaN/inf as null)."""
    sys.stdout.write(json.dumps(_jsonable(payload), indent=2) + "\n")


def run_app(app: typer.Typer, argv: list[str]) -> int:
    """Run the Typer app, mapping user errors to exit code 2 without a traceback.

    Click's standalone mode already reports usage errors (exit 2) and Ctrl-C; wectune's own
    :class:`WectuneError` is caught here.
    """
    try:
        app(args=argv, prog_name="wectune")
    except SystemExit as exc:
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    except WectuneError as exc:
        typer.echo(f"wectune: error: {exc}", err=True)
        return EXIT_USER_ERROR
    except KeyboardInterrupt:
        typer.echo("wectune: interrupted", err=True)
        return 130
    return 0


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
