"""``wectune estimate``: run a frequency estimator on a record's excitation force."""
from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from wectune.cli._common import (ESTIMATOR_HELP, HYDRO_HELP, MEAN_AFTER_HELP, PARAM_HELP,
                                 RECORD_HELP, check_output_file, fail, print_json)

__all__ = ["register", "parse_param"]


def parse_param(text: str):
    """``--param k=v`` (:func:`wectune.pipeline.cases.parse_param`)."""
    from wectune.pipeline.cases import parse_param as parse

    return parse(text)


def register(app: typer.Typer) -> None:
    """Add this area's commands to app."""

    @app.command("estimate")
    def estimate(
        record: str = typer.Argument(..., help=RECORD_HELP),
        estimator: str = typer.Option("ekf", "--estimator", "--method", help=ESTIMATOR_HELP),
        param: Optional[List[str]] = typer.Option(None, "--param", help=PARAM_HELP),
        mean_after_s: float = typer.Option(60.0, "--mean-after-s", "--transient-s",
                                           help=MEAN_AFTER_HELP),
        hydro: Optional[Path] = typer.Option(None, "--hydro", help=HYDRO_HELP),
        as_json: bool = typer.Option(False, "--json", help="Print the statistics as JSON."),
        out: Optional[Path] = typer.Option(None, "--out", help="Write the estimate (.nc)."),
    ) -> None:
        """Estimate the frequency of a record's excitation force.

        The estimator sees the force the study's estimators see (the record's own grid), and
        its statistics leave out the first --mean-after-s seconds, as the study's do.
        """
        from wectune.pipeline import load_context, parse_estimator, parse_param
        from wectune.pipeline.record import estimator_statistics, record_force

        params = dict(parse_param(p) for p in (param or []))
        spec = parse_estimator(estimator, params)  # bad parameters fail before any file is read
        if spec.is_constant:
            fail(f"--estimator {estimator}: a constant tuning has nothing to estimate "
                 "(wectune simulate runs it)")
        if out is not None and out.suffix != ".nc":
            fail(f"--out {out}: expected a .nc file")
        check_output_file("--out", out)
        from wectune.waves import load_record

        rec = load_record(record)
        ctx = load_context(hydro)
        fe = record_force(rec, ctx)
        est, summary = estimator_statistics(spec, fe, rec, mean_after_s)
        if est.error is not None:
            fail(f"{record}: {est.error}")
        ds = est.omega
        ds.attrs["record"] = str(record)
        payload = {"record": str(record), "method": ds.attrs["method"],
                   "estimator": spec.label, "causal": bool(ds.attrs["causal"]),
                   "n_clamped": ds.attrs["n_clamped"], "n_samples_total": int(ds.sizes["time"]),
                   "omega_hat_mean_rad_s": est.stats["omega_hat_mean"],
                   "omega_hat_p05_rad_s": est.stats["omega_hat_p05"],
                   "omega_hat_p95_rad_s": est.stats["omega_hat_p95"],
                   **summary, "units": "rad/s"}
        for key in ("n_negative", "n_imfs", "dominant_imf", "dominant_energy_fraction"):
            if key in ds.attrs:
                payload[key] = ds.attrs[key]
        if out is not None:
            from wectune.io import write_netcdf_atomic

            write_netcdf_atomic(ds, out)
        if as_json:
            print_json(payload)
            return
        typer.echo(f"{payload['method']} on {record}: mean {summary['mean']:.4f} rad/s, median "
                   f"{summary['median']:.4f}, p05-p95 {summary['p05']:.4f}-{summary['p95']:.4f},"
                   f" min-max {summary['min']:.4f}-{summary['max']:.4f} (after "
                   f"{summary['transient_s']:g} s); clamped samples: {payload['n_clamped']}")
