"""CLI command of the constrained optimum: ``wectune bound``."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer

from wectune.cli._common import HYDRO_HELP, RECORD_HELP, check_output_file, fail, print_json

#: Keys printed first in the JSON output (then every other scalar of the result).
_JSON_KEYS = ("mean_power_W", "cwr", "energy_absorbed_J", "max_force_N", "max_excursion_m",
              "status", "solve_s", "n_frequencies", "band_lo_rad_s", "band_hi_rad_s",
              "dual_bound_W", "duality_gap_rel", "max_violation_rel")


def _bound(
    record: str = typer.Argument(..., help=RECORD_HELP),
    fmax: str = typer.Option("5e5", "--fmax", help="PTO force limit |fp| <= FMAX, N, or "
                             "'none'."),
    xmax: str = typer.Option("none", "--xmax", help="Stroke limit |x| <= XMAX, m, or 'none'."),
    window_s: Optional[float] = typer.Option(None, "--window-s",
                                             help="Cut the record into windows of this "
                                                  "length, s, each one period (default: the "
                                                  "whole record is one period)."),
    hydro: Optional[Path] = typer.Option(None, "--hydro", help=HYDRO_HELP),
    json_out: bool = typer.Option(False, "--json", help="Print the result as JSON."),
    out: Optional[Path] = typer.Option(None, "--out",
                                       help="Write the result with fp(t), x(t), v(t) to "
                                            "this netCDF."),
) -> None:
    """The constrained optimum: the most power any PTO force within the limits absorbs."""
    from wectune.pipeline.cases import parse_limit

    fmax_N = parse_limit(fmax, where="--fmax", what="a force in N")
    xmax_m = parse_limit(xmax, where="--xmax", what="a stroke in m")
    if window_s is not None and not (math.isfinite(window_s) and window_s > 0):
        fail(f"--window-s must be positive, got {window_s!r}")
    if out is not None and out.suffix != ".nc":
        fail(f"--out {out}: expected a .nc file")
    check_output_file("--out", out)
    from wectune.bound import BoundConfig, constrained_optimum
    from wectune.io import write_netcdf_atomic
    from wectune.pipeline.context import characteristic_width_m, load_database_only
    from wectune.pipeline.record import (capture_width_ratio, fft_grid_leaves_the_database,
                                         record_force, record_statistics)
    from wectune.waves import load_record

    cfg = BoundConfig(fmax_N=fmax_N, xmax_m=xmax_m, window_s=window_s)
    body = load_database_only(hydro)
    db = body.db
    rec = load_record(record)
    _, stats = record_statistics(rec, body)
    fe = record_force(rec, body)
    with fft_grid_leaves_the_database():
        ds = constrained_optimum(fe, db, cfg, timeseries=out is not None)
    scalars = {k: ds[k].item() for k in ds.data_vars if ds[k].ndim == 0}
    wave_power = float(stats["wave_power_W_per_m"])
    width_m = characteristic_width_m(db)
    scalars["cwr"] = capture_width_ratio(scalars["mean_power_W"], wave_power, width_m)
    payload = {k: scalars[k] for k in _JSON_KEYS}
    payload.update({"record": record, "source": rec.source, "wave_power_W_per_m": wave_power,
                    "width_m": width_m, "constraint_set": cfg.constraint_set})
    payload.update({k: v for k, v in scalars.items() if k not in payload})
    if out is not None:
        ds.attrs.update({"record": record, "wave_power_W_per_m": wave_power,
                         "cwr": scalars["cwr"] if math.isfinite(scalars["cwr"]) else "nan"})
        write_netcdf_atomic(ds, out)
    if json_out:
        print_json(payload)
        return
    lim = lambda v, u: "none" if v is None else f"{v:g} {u}"  # noqa: E731
    lines = [
        f"record      {record}  ({rec.duration_s:.0f} s)",
        f"limits      fmax {lim(fmax_N, 'N')}   xmax {lim(xmax_m, 'm')}",
        f"status      {scalars['status']}   ({scalars['iterations']} iterations, "
        f"{scalars['solve_s']:.2f} s)",
        f"band        {scalars['band_lo_rad_s']:.3f}-{scalars['band_hi_rad_s']:.3f} rad/s, "
        f"{scalars['n_frequencies']} frequencies",
        f"mean power  {scalars['mean_power_W'] / 1e3:.2f} kW   (certified upper bound "
        f"{scalars['dual_bound_W'] / 1e3:.2f} kW)",
        f"CWR         {scalars['cwr']:.4f}   (wave power {wave_power / 1e3:.2f} kW/m)",
        f"max force   {scalars['max_force_N'] / 1e3:.1f} kN   max excursion "
        f"{scalars['max_excursion_m']:.2f} m   worst violation between collocation points "
        f"{100 * scalars['max_violation_rel']:.2f} %",
    ]
    typer.echo("\n".join(lines))


def register(app: typer.Typer) -> None:
    """Add ``wectune bound`` to the app."""
    app.command("bound")(_bound)
