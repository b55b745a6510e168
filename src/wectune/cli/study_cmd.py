"""CLI of the study area: ``wectune study``, the main job (``make study`` runs it)."""
from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from wectune.cli._common import (HYDRO_HELP, check_output_folder, fail, print_json,
                                 stop_signals_interrupt)


def _study(
    inputs: Optional[List[str]] = typer.Argument(
        None, metavar="[CONFIG.toml] [RECORD...]",
        help="Study configuration (TOML; default: the shipped reference study). Further "
             "arguments are records, as with --records (so `--records data/*.raw` works)."),
    out: Path = typer.Option(Path("study-output"), "--out", "-o",
                             help="Output folder. If it already holds results, the run goes "
                                  "to a new folder beside it (see --overwrite)."),
    records: Optional[List[str]] = typer.Option(
        None, "--records", help="Run on these records instead of the configuration's: "
                                "files, folders, quoted globs or builtin specs (several may "
                                "follow the option)."),
    jobs: Optional[int] = typer.Option(None, "--jobs", "-j",
                                       help="Worker processes (default: all cores)."),
    json_out: bool = typer.Option(False, "--json",
                                  help="Print a JSON summary and the output paths."),
    init: bool = typer.Option(False, "--init",
                              help="Write the default configuration to CONFIG (default "
                                   "study.toml) for editing, and stop."),
    overwrite: bool = typer.Option(False, "--overwrite",
                                   help="Replace a previous run in --out (once this run is "
                                        "complete)."),
    cache: bool = typer.Option(True, "--cache/--no-cache",
                               help="Reuse per-record results of earlier identical runs."),
    progress: bool = typer.Option(True, "--progress/--no-progress",
                                  help="Show a progress bar on stderr."),
    hydro: Optional[Path] = typer.Option(None, "--hydro", help=HYDRO_HELP + " Overrides the "
                                         "configuration's database."),
    tuned: Optional[Path] = typer.Option(
        None, "--tuned", help="A `wectune tune --out` result: its chosen estimators and "
                              "controllers run beside the configuration's, and the report "
                              "says which records they were tuned on."),
) -> None:
    """Run the study: every sea state × estimator × controller × constraint, with results.nc,
    CSV tables, figures and a self-contained report.html."""
    from wectune.study.config import default_config, default_config_text, load_config

    config, extra = _split_inputs(inputs or [])
    if init:
        names = ([str(config)] if config else []) + extra
        if len(names) > 1:
            fail(f"--init takes one file name, got {names}")
        _init(Path(names[0]) if names else Path("study.toml"))
        return
    if extra:
        if not records:
            fail(f"unexpected argument {extra[0]!r}: give records with --records, and the "
                 "configuration as a .toml file")
        records = list(records) + extra
    if jobs is not None and jobs < 1:
        fail(f"--jobs must be >= 1, got {jobs}")
    check_output_folder("--out", out)
    if config is None:
        cfg, text = default_config(), default_config_text()
    else:
        cfg, text = load_config(config), _read(config)
    if records:
        cfg = cfg.with_records(list(records))
    if hydro is not None:
        cfg = cfg.with_database(str(hydro.resolve()))
    if tuned is not None:
        cfg = cfg.with_tuned(_read_json(tuned), str(tuned))
    from wectune.study.study import run_study

    with stop_signals_interrupt():
        result = run_study(cfg, out, jobs=jobs, use_cache=cache, overwrite=overwrite,
                           progress=progress and not json_out, config_text=text)
    if result.note:
        typer.echo(f"wectune: note: {result.note}", err=True)
    for s in result.skipped:
        typer.echo(f"wectune: record not used: {s['record']}: {s['reason']}", err=True)
    width_m, width_source = _width(cfg)
    if json_out:
        print_json({"folder": str(result.folder), "paths": result.paths,
                    "characteristic_width_m": width_m,
                    "characteristic_width_source": width_source,
                    "elapsed_s": result.elapsed_s, "sea_states": result.summary,
                    "claims": [{k: c[k] for k in ("key", "verdict", "measured")}
                               for c in result.claims],
                    "skipped_records": result.skipped})
        return
    verdicts = ", ".join(f"{c['key']}: {c['verdict']}" for c in result.claims)
    typer.echo(f"study written to {result.folder} in {result.elapsed_s:.1f} s")
    typer.echo(f"report: {result.paths.get('report', '(not written)')}")
    typer.echo(f"CWR width: {width_m:.4g} m ({width_source})")
    typer.echo(f"claims: {verdicts}")


def _width(cfg) -> tuple[float, str]:
    """The characteristic width the study's CWR refer to, m, and where it comes from."""
    from wectune.pipeline.context import characteristic_width, load_database_only

    db = load_database_only(None if cfg.database == "shipped" else cfg.database).db
    return characteristic_width(db, cfg.characteristic_width_m)


def _split_inputs(inputs: list[str]) -> tuple[Path | None, list[str]]:
    """The configuration (the first argument, if it is a .toml file) and the other arguments."""
    if inputs and inputs[0].lower().endswith(".toml"):
        return Path(inputs[0]), list(inputs[1:])
    return None, list(inputs)


def _read_json(path: Path) -> dict:
    import json

    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        fail(f"--tuned {path}: no such file")
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        fail(f"--tuned {path}: not a readable JSON tuning result ({exc})")


def _read(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:  # load_config already reported a missing file
        fail(f"{path}: cannot read: {exc}")


def _init(path: Path) -> None:
    from wectune.io import write_text_atomic
    from wectune.study.config import default_config_text

    if path.exists():
        fail(f"{path}: already exists; not overwriting it (give another file name)")
    write_text_atomic(path, default_config_text())
    typer.echo(f"wrote the default study configuration to {path}")


def register(app: typer.Typer) -> None:
    """Add this area's commands to app."""
    app.command("study")(_study)
