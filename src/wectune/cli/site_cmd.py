"""``wectune site STORE``: the site assessment of a sweep store (registered on the main app).

Occurrence, power and capture-length matrices over Hm0 × Te, mean power, annual energy and
PTO rating percentiles for every estimator × controller × constraint
(:mod:`wectune.site.assessment`); ``--out DIR`` writes ``site.html`` with heat maps.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Optional

import typer

from wectune.cli._common import fail, print_json

_HELP = ("Site assessment of a sweep store: for every estimator x controller x constraint, "
         "the occurrence, power and capture-length matrices binned by Hm0 x Te (IEC TS "
         "62600-100 style; a bin's value is the mean of the records in it), the mean power, "
         "the annual energy (mean power x 8766 h: the records taken as a representative "
         "sample of the year, their coverage of the year stated) and PTO rating percentiles "
         "(P50/P90/P99 of the per-record peak |force| and peak |power|). Hm0 and Te are the "
         "records' own statistics as stored.")


def _edges(text: Optional[str], option: str):
    if text is None:
        return None
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        fail(f"{option} must be comma-separated numbers, got {text!r}")


def register(app: typer.Typer) -> None:
    """Add the ``site`` command to app."""

    @app.command("site", help=_HELP)
    def site(
        store: Path = typer.Argument(..., help="The sweep's Zarr store."),
        group: Optional[str] = typer.Option(
            None, "--group", help="Configuration group (needed when the store holds several)."),
        as_json: bool = typer.Option(False, "--json", help="Print the assessment as JSON."),
        out: Optional[Path] = typer.Option(
            None, "--out", help="Write site.html (heat maps), site.json and the figures here."),
        hm0_bin: float = typer.Option(0.5, "--hm0-bin", help="Hm0 bin width, m (bins from 0)."),
        te_bin: float = typer.Option(1.0, "--te-bin", help="Te bin width, s (bins from 0)."),
        hm0_edges: Optional[str] = typer.Option(
            None, "--hm0-edges", help="Hm0 bin edges, m, comma-separated (instead of --hm0-bin)."),
        te_edges: Optional[str] = typer.Option(
            None, "--te-edges", help="Te bin edges, s, comma-separated (instead of --te-bin)."),
    ) -> None:
        from wectune.site.assessment import site_assessment

        if out is not None:
            # checked before any work: a folder that can be created and written
            try:
                out.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                fail(f"--out {out}: cannot create the folder ({exc.strerror or exc})")
            if not os.access(out, os.W_OK | os.X_OK):
                fail(f"--out {out}: the folder is not writable")
        result = site_assessment(store, group, hm0_bin_m=hm0_bin, te_bin_s=te_bin,
                                 hm0_edges_m=_edges(hm0_edges, "--hm0-edges"),
                                 te_edges_s=_edges(te_edges, "--te-edges"))
        paths = None
        if out is not None:
            from wectune.site.report import write_site_report

            paths = write_site_report(result, out)
        if as_json:
            print_json(result if paths is None else {**result, "outputs": paths})
            return
        cov = result["coverage"]
        typer.echo(f"{store} ({result['group']}): {result['n_records']} records, "
                   f"{cov['record_hours']:.1f} h ({100 * cov['fraction_of_year']:.2g} % of a "
                   f"year, {cov['n_months_covered']} of 12 months)")
        for c in result["combinations"]:
            typer.echo(f"  {c['estimator']:>10} {c['controller']:>9} {c['constraint']:>14}: "
                       f"mean power {c['mean_power_W'] / 1e3:9.2f} kW, "
                       f"AEP {c['annual_energy_MWh']:9.1f} MWh, "
                       f"peak force P90 {c['rating']['max_force_N']['P90'] / 1e3:8.1f} kN")
        for note in result["notes"]:
            typer.echo(f"  note: {note}")
        if paths is not None:
            typer.echo(f"report: {paths['report']}")
