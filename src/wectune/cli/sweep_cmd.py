"""CLI commands of the sweep area (registered on the main app).

``wectune sweep CONFIG.toml|RECORDS... --store OUT.zarr`` runs a sweep on dask.distributed;
``wectune sweep --summary OUT.zarr`` prints what a store holds; ``wectune sweep --report DIR
--store OUT.zarr`` writes the study report of a store.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer

from wectune.cli._common import (HYDRO_HELP, absolute_record, fail, print_json,
                                 stop_signals_interrupt)

_HELP = ("Run every record (x estimator parameter grid point) on a Dask cluster into a Zarr "
         "store; resumable: a re-run does only what the store does not hold yet.\n\n"
         "INPUTS is a study configuration (.toml: records and combinations) and/or records "
         "(files, folders, path#block=N, builtin:S1 ...), which replace the configuration's. "
         "Without --scheduler a local cluster of --workers processes is started.")


def _config_and_specs(inputs: list[str]):
    from wectune.study.config import default_config, load_config
    from wectune.study.study import resolve_records

    configs = [i for i in inputs if i.lower().endswith(".toml")]
    records = [i for i in inputs if not i.lower().endswith(".toml")]
    if len(configs) > 1:
        fail(f"give at most one configuration file, got {', '.join(configs)}")
    cfg = load_config(configs[0]) if configs else default_config()
    if records:
        cfg = cfg.with_records([absolute_record(r) for r in records])
    return cfg, resolve_records(cfg)


def _fmt(value, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return f"{value:.{digits}g}"


def _print_summary(summary: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console()
    superseded = summary.get("records_superseded", 0)
    console.print(f"[bold]{summary['store']}[/]: records_done {summary['records_done']}, "
                  f"records_failed {summary['records_failed']}"
                  + (f" (and {superseded} earlier failure(s) of sources stored since)"
                     if superseded else ""))
    for g in summary["groups"]:
        params = g["parameters"] or "configuration as given"
        console.print(f"\n[bold]{g['group']}[/] ({params}): {g['records_done']} records done, "
                      f"{g['records_failed']} failed")
        for f in g["failures"]:
            console.print(f"  failed: {f['source']}: {f['reason']}")
        if not g["combinations"]:
            continue
        table = Table("estimator", "controller", "constraint", "n ok", "mean CWR",
                      "mean energy [J]", "mean p2a")
        for row in g["combinations"]:
            table.add_row(row["estimator"], row["controller"], row["constraint"],
                          str(row["n_ok"]), _fmt(row.get("cwr_mean")),
                          _fmt(row.get("energy_absorbed_J_mean"), 4),
                          _fmt(row.get("p2a_mean")))
        console.print(table)


def register(app: typer.Typer) -> None:
    """Add this area's commands to app."""

    @app.command("sweep", help=_HELP)
    def sweep(
        inputs: Optional[list[str]] = typer.Argument(
            None, help="CONFIG.toml and/or records (files, folders, builtin:S1 ...)."),
        store: Optional[Path] = typer.Option(None, "--store", help="Zarr store to write."),
        scheduler: Optional[str] = typer.Option(
            None, "--scheduler", help="Address of a running dask scheduler, tcp://HOST:PORT."),
        workers: int = typer.Option(2, "--workers", help="Local worker processes (without "
                                                         "--scheduler)."),
        param_grid: Optional[Path] = typer.Option(
            None, "--param-grid", help="TOML grid of estimator parameters to cross with the "
                                       "records (at most 256 points without "
                                       "--allow-large-grid)."),
        allow_large_grid: bool = typer.Option(
            False, "--allow-large-grid", help="Run a --param-grid of more than 256 points "
                                              "(each point runs every record)."),
        window: Optional[int] = typer.Option(
            None, "--window", help="Records in flight at once (default 4 tasks per worker)."),
        records_per_task: int = typer.Option(
            4, "--records-per-task", help="Whole records per dask task (1: a task per "
                                          "record); each record is still stored, failed or "
                                          "skipped on its own."),
        commit_every: float = typer.Option(
            10.0, "--commit-every", help="Commit arrived results at least this often, s (what "
                                         "a crash of the client can cost)."),
        summary: Optional[Path] = typer.Option(
            None, "--summary", help="Print the summary of this store instead of running."),
        report: Optional[Path] = typer.Option(
            None, "--report", help="Write the study report of --store into this folder."),
        max_records: Optional[int] = typer.Option(
            None, "--max-records", help="With --report: only the first N successful records "
                                        "in time order (a year's per-record tables are long)."),
        group: Optional[str] = typer.Option(
            None, "--group", help="Configuration group of the store (for --summary/--report)."),
        ship_records: bool = typer.Option(
            False, "--ship-records", help="Read the records here and send them to the "
                                          "workers (workers without access to the files)."),
        as_json: bool = typer.Option(False, "--json", help="Print JSON."),
        hydro: Optional[Path] = typer.Option(None, "--hydro", help=HYDRO_HELP + " Overrides "
                                             "the configuration's database."),
        progress: bool = typer.Option(True, "--progress/--no-progress",
                                      help="Progress bar on stderr."),
    ) -> None:
        from wectune.study import sweep as sw

        if summary is not None:
            result = sw.summarize_store(summary, group)
            print_json(result) if as_json else _print_summary(result)
            return
        if store is None:
            fail("--store OUT.zarr is required (or --summary OUT.zarr)")
        if report is not None:
            from wectune.study.sweep_report import write_sweep_report

            if max_records is not None and max_records < 1:
                fail(f"--max-records must be at least 1, got {max_records}")
            paths = write_sweep_report(store, report, group=group, max_records=max_records)
            print_json(paths) if as_json else typer.echo(f"report: {paths['report']}")
            return
        if not inputs:
            fail("give a configuration file and/or records to sweep")
        if window is not None and window < 1:
            fail(f"--window must be at least 1, got {window}")
        if records_per_task < 1:
            fail(f"--records-per-task must be at least 1, got {records_per_task}")
        if not (math.isfinite(commit_every) and commit_every > 0):
            fail(f"--commit-every must be a positive number of seconds, got {commit_every}")
        from wectune.pipeline.executors import DaskExecutor

        cfg, specs = _config_and_specs(list(inputs))
        if hydro is not None:
            cfg = cfg.with_database(str(hydro.resolve()))
        grid = sw.load_param_grid(param_grid, cfg) if param_grid is not None else None
        sw.check_grid_size(grid, allow_large_grid)
        executor = DaskExecutor(scheduler=scheduler, n_workers=workers, window=window,
                                records_per_task=records_per_task)
        with stop_signals_interrupt():
            rep = sw.run_sweep(cfg, store, specs, grid=grid, executor=executor,
                               progress=progress, flush_seconds=commit_every,
                               load_on="client" if ship_records else "worker",
                               allow_large_grid=allow_large_grid)
        others = sorted(set(rep.groups_before) - set(rep.groups))
        if rep.new_groups and others:
            typer.echo(f"wectune: note: the configuration differs from the one(s) in {store} "
                       f"({', '.join(others)}); results go to new group(s) "
                       f"{', '.join(rep.new_groups)}, never mixed", err=True)
        result = sw.summarize_store(store)
        if as_json:
            print_json({"run": rep.as_dict(), "summary": result})
        else:
            typer.echo(f"{store}: {rep.n_done} records done, {rep.n_failed} failed, "
                       f"{rep.n_skipped} already in the store, {rep.elapsed_s:.1f} s "
                       f"({_fmt(rep.rate_per_s)} records/s)")
        if rep.n_lost:
            typer.echo(f"wectune: {rep.n_lost} tasks were lost by the cluster ("
                       f"{'; '.join(rep.lost[:3])}); run the same command again to finish them",
                       err=True)
            raise typer.Exit(1)
