"""``wectune tune``: choose estimator parameters on training records, judge them on the rest."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer

from wectune.cli._common import (HYDRO_HELP, absolute_record, check_output_file,
                                 check_output_folder, fail, json_text, print_json,
                                 stop_signals_interrupt)

_HELP = (
    "Tuning campaign: estimator settings chosen on training records, judged with the paper's "
    "methods on held-out records against the constrained optimum.\n\n"
    "Every candidate estimator setting (--grid, or a default grid of 20) runs "
    "under every controller at the force limit --fmax on the training records; the best "
    "feasible one per estimator x controller (objective --objective; feasible: the run "
    "succeeded on every training record, the excursion stays within --xmax, default the "
    "body's draught, and the mean p2a within --max-p2a if given) and the paper's methods with "
    "their published parameters then run on the held-out records, with the constrained "
    "optimum (force, and force+stroke) as the yardstick. Prints every method's held-out mean "
    "CWR and energy, its fraction of the optimum, the best causal method (chosen on the "
    "training records alone) and its held-out energy over that of the paper's offline HHT "
    "under reactive control (ratio_best_causal_to_offline_hht).\n\n"
    "Split: --split time (default: the first --train-fraction of the records by start time "
    "train), --split file (each file wholly on one side, by a hash of its name) or --test "
    "RECORD (repeatable: these are held out, the others train). Runs as sweeps on a Dask "
    "cluster into --store (resumable; default a temporary store).")


def _records(inputs: list[str], config: Optional[Path], hydro: Optional[Path]):
    from wectune.study.config import default_config, load_config
    from wectune.study.study import resolve_records

    cfg = load_config(config) if config is not None else default_config()
    if hydro is not None:
        cfg = cfg.with_database(str(hydro.resolve()))
    if not inputs:
        return cfg, []
    return cfg, resolve_records(cfg.with_records([absolute_record(r) for r in inputs]))


def _fmt(value, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return f"{value:.{digits}g}"


def _print_result(result: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console()
    split = result["split"]
    console.print(f"[bold]tuning[/]: {split['n_train']} training, {split['n_test']} held-out "
                  f"records (split: {split['how']}); objective {result['objective']}; "
                  f"Fmax {result['fmax_N']:.4g} N, xmax {result['xmax_m']:.3g} m")
    table = Table("method", "control", "CWR", "E [MJ]", "of opt F", "of opt F+x", "|x| [m]",
                  "p2a", title="held-out records (means; |x|: largest)")
    tuned = []
    for row in result["held_out"]:
        table.add_row(row["name"], row["controller"], _fmt(row["cwr_mean"]),
                      _fmt(row["energy_absorbed_J_mean"] / 1e6),
                      _fmt(row.get("fraction_of_bound_force_mean")),
                      _fmt(row.get("fraction_of_bound_force_stroke_mean")),
                      _fmt(row["max_excursion_m_max"]), _fmt(row["p2a_mean"]))
        if row["tuned"] and row["name"] not in tuned:
            tuned.append(row["name"])
            params = ", ".join(f"{k}={v}" for k, v in row["params"].items())
            tuned.append(f"{row['name']}: {params}")
    console.print(table)
    for line in tuned[1::2]:
        console.print(f"  {line}")
    best = result.get("best_causal")
    if best is None:
        console.print("no causal candidate was feasible on the training records")
        return
    params = " ".join(f"--param {k}={v}" for k, v in best["params"].items())
    console.print(f"best causal (chosen on the training records): --estimator "
                  f"{best['estimator']} --controller {best['controller']} {params}".rstrip())
    console.print(f"held-out energy / offline HHT reactive: "
                  f"{_fmt(result['ratio_best_causal_to_offline_hht'], 4)} (goal "
                  f"{result['target_ratio']:g}: "
                  f"{'reached' if result['target_reached'] else 'not reached'}); over the "
                  f"offline HHT's best controller: "
                  f"{_fmt(result['ratio_best_causal_to_best_offline_hht'], 4)}")


def register(app: typer.Typer) -> None:
    """Add this area's commands to app."""

    @app.command("tune", help=_HELP)
    def tune(
        inputs: Optional[list[str]] = typer.Argument(
            None, help="Records (files, folders, path#block=N, builtin:S1 ...)."),
        config: Optional[Path] = typer.Option(
            None, "--config", help="Study configuration (.toml): body, time step, "
                                   "mean_after_s, water depth (its estimators, controllers "
                                   "and constraints are the campaign's)."),
        grid: Optional[Path] = typer.Option(
            None, "--grid", help="Tuning grid (.toml): a table per method (ekf, fll, "
                                 "hht-online, hht, constant) of parameter = [values]."),
        train_fraction: float = typer.Option(
            0.5, "--train-fraction", help="Share of the records that train (time or file "
                                          "split)."),
        split: str = typer.Option("time", "--split", help="time or file (see above)."),
        test: Optional[list[str]] = typer.Option(
            None, "--test", help="A held-out record or file (repeatable); the others train."),
        objective: str = typer.Option("cwr", "--objective", help="cwr (mean capture width "
                                                                  "ratio) or energy (mean "
                                                                  "absorbed energy)."),
        fmax: float = typer.Option(5e5, "--fmax", help="Force limit of every run, N."),
        xmax: Optional[float] = typer.Option(
            None, "--xmax", help="Excursion limit of a feasible candidate, m (default: the "
                                 "body's draught)."),
        max_p2a: Optional[float] = typer.Option(
            None, "--max-p2a", help="Largest mean peak-to-average power ratio (PTO rating) "
                                    "of a feasible candidate."),
        controllers: Optional[list[str]] = typer.Option(
            None, "--controller", help="PTO law to tune for (repeatable; default: passive, "
                                       "reactive, passive-opt, reactive-opt, reactive-opt with "
                                       "amplitude_scale 0.85 and 0.7, reactive-total, "
                                       "reactive-soft)."),
        workers: int = typer.Option(2, "--workers", help="Local worker processes (without "
                                                         "--scheduler)."),
        scheduler: Optional[str] = typer.Option(
            None, "--scheduler", help="Address of a running dask scheduler, tcp://HOST:PORT."),
        store: Optional[Path] = typer.Option(
            None, "--store", help="Zarr store of the campaign (resumable; default: a "
                                  "temporary one, removed at the end)."),
        out: Optional[Path] = typer.Option(None, "--out", help="Also write the result JSON "
                                                               "to this file."),
        hydro: Optional[Path] = typer.Option(None, "--hydro", help=HYDRO_HELP),
        as_json: bool = typer.Option(False, "--json", help="Print JSON."),
        progress: bool = typer.Option(True, "--progress/--no-progress",
                                      help="Progress bars on stderr."),
    ) -> None:
        import tempfile

        from wectune.io import write_text_atomic
        from wectune.pipeline.cases import parse_controller
        from wectune.pipeline.executors import DaskExecutor
        from wectune.tuning import (TuneSpec, default_candidates, load_grid, run_tuning,
                                    split_records)
        from wectune.tuning.campaign import DEFAULT_CONTROLLERS

        if workers < 1:
            fail(f"--workers must be at least 1, got {workers}")
        if not inputs and not test:
            fail("give the records of the campaign")
        check_output_file("--out", out)
        check_output_folder("--store", store)
        names = tuple(dict.fromkeys(parse_controller(c) for c in controllers)) \
            if controllers else DEFAULT_CONTROLLERS
        spec = TuneSpec(fmax_N=fmax, xmax_m=xmax, objective=objective.strip().lower(),
                        controllers=names, max_p2a=max_p2a)
        candidates = load_grid(grid) if grid is not None else default_candidates()
        cfg, specs = _records(list(inputs or []), config, hydro)
        held = None
        if test:
            _, held = _records(list(test), config, hydro)
            specs = list(dict.fromkeys(specs + held))
        rsplit = split_records(specs, how=split.strip().lower(), train_fraction=train_fraction,
                               test=held)
        executor = DaskExecutor(scheduler=scheduler, n_workers=workers)
        with stop_signals_interrupt(), tempfile.TemporaryDirectory(prefix="wectune-tune-") as tmp:
            store_path = store if store is not None else Path(tmp) / "tune.zarr"
            result = run_tuning(cfg, rsplit, candidates, spec, store_path, executor=executor,
                                progress=progress)
        if store is None:
            result["store"] = None
        if out is not None:
            write_text_atomic(out, json_text(result))
        print_json(result) if as_json else _print_result(result)
