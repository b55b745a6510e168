"""``wectune estimate``: run a frequency estimator on a record's excitation force."""
from __future__ import annotations

from pathlib import Path
from typing import Any, List, Optional

import typer

from wectune.cli._common import fail, print_json


def parse_param(text: str) -> tuple[str, Any]:
    """``k=v`` -> (k, v) with v as bool, int, float or str (in that order of trial)."""
    from wectune.errors import ParameterError

    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ParameterError(f"--param {text!r}: expected key=value")
    raw = raw.strip()
    if raw.lower() in ("true", "false"):
        return key, raw.lower() == "true"
    if raw.lower() in ("none", "null"):
        return key, None
    for conv in (int, float):
        try:
            return key, conv(raw)
        except ValueError:
            pass
    return key, raw


def register(app: typer.Typer) -> None:
    """Add this area's commands to app."""

    @app.command("estimate")
    def estimate(
        record: str = typer.Argument(..., help="record: file path, builtin:S1, regular:H=1,T=8"),
        method: str = typer.Option("ekf", "--method", help="ekf, fll or hht"),
        param: Optional[List[str]] = typer.Option(None, "--param",
                                                  help="estimator parameter k=v (repeatable)"),
        transient_s: float = typer.Option(300.0, "--transient-s",
                                          help="initial time left out of the statistics (s)"),
        as_json: bool = typer.Option(False, "--json", help="print statistics as JSON"),
        out: Optional[Path] = typer.Option(None, "--out", help="write the estimate (.nc)"),
    ) -> None:
        """Estimate the frequency of a record's excitation force (shipped body database)."""
        from wectune.estimators import make_estimator, summarise
        from wectune.hydro import load_database
        from wectune.io import write_netcdf_atomic

        params = dict(parse_param(p) for p in (param or []))
        est = make_estimator(method, **params)  # bad parameters fail before any file is read
        from wectune.waves import excitation_force, load_record

        rec = load_record(record)
        db = load_database()
        fe = excitation_force(rec, db)
        ds = est.estimate(fe, rec.dt_s)
        ds.attrs["record"] = str(record)
        stats = summarise(ds["omega_rad_s"].values, ds["time"].values, transient_s)
        payload = {"record": str(record), "method": ds.attrs["method"],
                   "causal": bool(ds.attrs["causal"]), "n_clamped": ds.attrs["n_clamped"],
                   "n_samples_total": int(ds.sizes["time"]), **stats, "units": "rad/s"}
        for key in ("n_negative", "n_imfs", "dominant_imf", "dominant_energy_fraction"):
            if key in ds.attrs:
                payload[key] = ds.attrs[key]
        if out is not None:
            if out.suffix != ".nc":
                fail(f"--out {out}: expected a .nc file")
            write_netcdf_atomic(ds, out)
        if as_json:
            print_json(payload)
        else:
            typer.echo(f"{payload['method']} on {record}: mean {stats['mean']:.4f} rad/s, median "
                       f"{stats['median']:.4f}, p05-p95 {stats['p05']:.4f}-{stats['p95']:.4f}, "
                       f"min-max {stats['min']:.4f}-{stats['max']:.4f} (after {transient_s:g} s"
                       f" transient); clamped samples: {payload['n_clamped']}")
