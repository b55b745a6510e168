"""CLI commands of the waves area: ``wectune spectrum`` and ``wectune records``."""
from __future__ import annotations

from typing import List, Optional

import typer

from wectune.cli._common import HYDRO_HELP, RECORD_HELP, check_positive, print_json
from wectune.errors import WectuneError


SPECTRUM_HELP = (
    "Spectral statistics of a record and of its excitation force.\n\n"
    "Conventions: one-sided Welch spectrum (Hann window, segments of the power of two of "
    "samples nearest 400 s, at least 50 % overlap, spread over the whole record, constant "
    "detrend per segment) on angular frequency: S(ω) in m²·s/rad = S(f)/2π.\n\n"
    "Statistics as IEC TS 62600-101 and MHKiT define them: Hm0 = Hs = 4√m0 of that spectrum "
    "(no rescaling); Te = m₋₁/m0 and Tm01 = m0/m1 as periods (s, the same numbers as on a Hz "
    "spectrum); Tp = 1/fp of the peak bin; ωe = 2π/Te, ω1 = 2π/Tm01, ωp = 2π/Tp (rad/s); "
    "spectral width ε0 = √(m0·m₋₂/m₋₁² − 1); wave power J = ρ g Σ cg S Δω (W/m, deep water "
    "unless --water-depth) with ρ = 1025 kg/m³ and g = 9.81 m/s² (MHKiT's default g is "
    "9.80665 m/s²).\n\n"
    "--preserve-variance and --refine-peak select the non-standard variants.")


def _spectrum(record: str, hydro: Optional[str], as_json: bool,
              water_depth_m: Optional[float], preserve_variance: bool = False,
              refine_peak: bool = False, segment_s: Optional[float] = None) -> None:
    import math

    from wectune.pipeline.context import load_database_only
    from wectune.pipeline.record import fft_grid_leaves_the_database
    from wectune.waves import load_record
    from wectune.waves.spectra import WelchSettings, spectrum, spectrum_statistics

    check_positive("--water-depth", water_depth_m)
    check_positive("--segment-s", segment_s)
    settings = WelchSettings(preserve_variance=preserve_variance, refine_peak=refine_peak,
                             **({} if segment_s is None else {"segment_s": segment_s}))
    rec = load_record(record)
    db = load_database_only(hydro).db
    with fft_grid_leaves_the_database():
        sp = spectrum(rec, db, settings)
        stats = spectrum_statistics(sp, settings,
                                    math.inf if water_depth_m is None else water_depth_m)
    payload = {"record": rec.source, "fs_hz": rec.fs_hz, "duration_s": rec.duration_s,
               "n_samples": rec.n_samples,
               "start_time": None if rec.start_time is None else str(rec.start_time)}
    payload.update({k: float(v) for k, v in stats.items()})
    payload["water_depth_m"] = water_depth_m  # null: deep water
    payload["welch"] = {"nperseg": int(sp.attrs["nperseg"]), "noverlap": int(sp.attrs["noverlap"]),
                        "window": settings.window, "layout": settings.layout,
                        "preserve_variance": preserve_variance, "refine_peak": refine_peak}
    payload["quality"] = rec.quality.as_list()
    if as_json:
        print_json(payload)
        return
    for key in ("record", "fs_hz", "duration_s", "n_samples", "start_time", "Hm0_m", "Te_s",
                "Tp_s", "Tm01_s", "omega_p", "omega_e", "omega_1", "spectral_width",
                "J_W_per_m", "force_omega_e", "force_omega_1"):
        value = payload[key]
        text = f"{value:.4g}" if isinstance(value, float) else str(value)
        typer.echo(f"{key:20s} {text}")
    typer.echo(f"{'(rho, g)':20s} {payload['rho_kg_m3']:g} kg/m³, {payload['g_m_s2']:g} m/s²")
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

    @app.command("spectrum", help=SPECTRUM_HELP)
    def spectrum_cmd(
        record: str = typer.Argument(..., help=RECORD_HELP),
        hydro: Optional[str] = typer.Option(None, "--hydro", help=HYDRO_HELP),
        as_json: bool = typer.Option(False, "--json", help="print JSON"),
        water_depth: Optional[float] = typer.Option(
            None, "--water-depth", help="water depth for the wave power, m (default: deep "
            "water)"),
        preserve_variance: bool = typer.Option(
            False, "--preserve-variance", help="scale the spectrum so that m0 is the record's "
            "variance (Hs = 4σ; not the IEC Hm0)"),
        refine_peak: bool = typer.Option(
            False, "--refine-peak", help="refine ωp by a parabola through the top three bins "
            "(not the IEC Tp)"),
        segment_s: Optional[float] = typer.Option(
            None, "--segment-s", help="Welch segment length, s (the power of two of samples "
            "nearest it; default 400)"),
    ) -> None:
        _spectrum(record, hydro, as_json, water_depth, preserve_variance, refine_peak,
                  segment_s)

    @app.command("records")
    def records_cmd(
        paths: List[str] = typer.Argument(..., help="files or folders of buoy records"),
        block_s: float = typer.Option(1800.0, "--block-s", help="block length, s"),
        as_json: bool = typer.Option(False, "--json", help="print JSON"),
    ) -> None:
        """List the blocks a file or folder holds: duration, gaps, Hs, refusals."""
        _records(paths, block_s, as_json)


__all__ = ["register", "WectuneError"]
