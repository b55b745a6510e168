"""CLI commands of the waves area: ``wectune spectrum`` and ``wectune records``."""
from __future__ import annotations

from typing import List, Optional

import typer

from wectune.cli._common import HYDRO_HELP, RECORD_HELP, check_positive, print_json
from wectune.errors import WectuneError


def _spectrum(record: str, hydro: Optional[str], as_json: bool,
              water_depth_m: Optional[float]) -> None:
    from wectune.pipeline.context import load_database_only
    from wectune.pipeline.record import record_statistics
    from wectune.waves import load_record

    check_positive("--water-depth", water_depth_m)
    rec = load_record(record)
    _, stats = record_statistics(rec, load_database_only(hydro), water_depth_m=water_depth_m)
    payload = {"record": rec.source, "fs_hz": rec.fs_hz, "duration_s": rec.duration_s,
               "n_samples": rec.n_samples,
               "start_time": None if rec.start_time is None else str(rec.start_time)}
    payload.update({k: float(v) for k, v in stats.items()})
    payload["water_depth_m"] = water_depth_m  # null: deep water
    payload["quality"] = rec.quality.as_list()
    if as_json:
        print_json(payload)
        return
    for key in ("record", "fs_hz", "duration_s", "n_samples", "start_time", "Hs_m", "omega_p",
                "omega_e", "omega_1", "wave_power_W_per_m", "force_omega_e", "force_omega_1"):
        value = payload[key]
        text = f"{value:.4g}" if isinstance(value, float) else str(value)
        typer.echo(f"{key:20s} {text}")
    typer.echo(f"quality ({len(rec.quality)} entries):")
    for e in rec.quality:
        typer.echo(f"  {e.kind:16s} {e.start_s:9.2f}–{e.end_s:9.2f} s  n={e.n:<6d} {e.action}: "
                   f"{e.detail}")


def _records(paths: List[str], block_s: float, as_json: bool) -> None:
    from wectune.waves.readers import list_records

    rows = []
    for p in paths:
        rows.extend(list_records(p, block_s=block_s))
    if as_json:
        print_json({"records": rows})
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(show_lines=False)
    for col in ("spec", "start", "duration_s", "Hs_m", "filled", "longest gap s", "status"):
        table.add_column(col)
    for r in rows:
        table.add_row(r.get("spec") or r["file"], str(r.get("start_time") or ""),
                      f"{r.get('duration_s', float('nan')):.0f}",
                      "" if not r["usable"] else f"{r['Hs_m']:.2f}",
                      str(r.get("n_filled", "")), f"{r.get('longest_gap_s', 0.0):.1f}",
                      "ok" if r["usable"] else r["reason"])
    Console(width=200).print(table)


def register(app: typer.Typer) -> None:
    """Add this area's commands to app."""

    @app.command("spectrum")
    def spectrum_cmd(
        record: str = typer.Argument(..., help=RECORD_HELP),
        hydro: Optional[str] = typer.Option(None, "--hydro", help=HYDRO_HELP),
        as_json: bool = typer.Option(False, "--json", help="print JSON"),
        water_depth: Optional[float] = typer.Option(
            None, "--water-depth", help="water depth for the wave power, m (default: deep "
            "water)"),
    ) -> None:
        """Spectral statistics of a record and of its excitation force."""
        _spectrum(record, hydro, as_json, water_depth)

    @app.command("records")
    def records_cmd(
        paths: List[str] = typer.Argument(..., help="files or folders of buoy records"),
        block_s: float = typer.Option(1800.0, "--block-s", help="block length, s"),
        as_json: bool = typer.Option(False, "--json", help="print JSON"),
    ) -> None:
        """List the blocks a file or folder holds: duration, gaps, Hs, refusals."""
        _records(paths, block_s, as_json)


__all__ = ["register", "WectuneError"]
