"""The ``wectune`` command line: a thin layer over the library.

Each pipeline area registers its commands from its own module here. User mistakes
(:class:`wectune.errors.WectuneError`) are printed as one line on stderr with exit code 2 and no
traceback; anything else is a bug and keeps its traceback.
"""
from __future__ import annotations

import sys

import typer

from wectune.cli import (bound_cmd, estimate_cmd, hydro_cmd, simulate_cmd, site_cmd, study_cmd,
                         sweep_cmd, tune_cmd, waves_cmd)
from wectune.cli._common import run_app

app = typer.Typer(
    name="wectune",
    help="Tune a wave energy converter's PTO to the estimated wave frequency.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

def _print_version(value: bool) -> None:
    if value:
        from wectune import __version__

        typer.echo(__version__)
        raise typer.Exit(0)


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_print_version, is_eager=True,
                                 help="Print the wectune version and exit."),
) -> None:
    """Tune a wave energy converter's PTO to the estimated wave frequency.

    Every command that computes numbers has --json. A user mistake (a bad file, key or value)
    gives one line on stderr and exit code 2; Ctrl-C or SIGTERM, exit code 130. Commands
    import only what they use, so that a quick one starts quickly.
    """


@app.command("version")
def version() -> None:
    """Print the wectune version."""
    from wectune import __version__

    typer.echo(__version__)


for _module in (hydro_cmd, waves_cmd, simulate_cmd, estimate_cmd, study_cmd, sweep_cmd, bound_cmd,
                tune_cmd, site_cmd):
    _module.register(app)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``wectune`` script."""
    return run_app(app, sys.argv[1:] if argv is None else argv)
