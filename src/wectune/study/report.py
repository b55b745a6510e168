"""The study report: one self-contained ``report.html``.

It holds the paper's claims beside this run's measurements (generated from the numbers by
:mod:`wectune.study.claims`), the tables (sea-state statistics, force-spectrum frequencies and
mean estimates, performance per combination), every figure embedded as base64 PNG, the runs
that have no valid numbers and why, and the provenance (version, hashes, configuration, date,
run time). No external file or network resource is referenced.
"""
from __future__ import annotations

import base64
import html
import json
from pathlib import Path

import numpy as np
import xarray as xr

from wectune.io import write_text_atomic
from wectune.study.claims import (PAPER_SEA_STATES, PAPER_TABLE1, PAPER_TABLE2, VERDICTS, Claim,
                                  sea_origin)
from wectune.study.figures import FIGURE_CAPTIONS
from wectune.study.results import KEY_METRICS, metric_units, table_frequencies, table_sea_states

_CSS = """
body{font-family:system-ui,sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;
color:#222;line-height:1.45}
table{border-collapse:collapse;margin:.6em 0 1.4em;font-size:.9em}
th,td{border:1px solid #bbb;padding:.25em .55em;text-align:right}
th{background:#eee} td.l,th.l{text-align:left}
.agrees{background:#e3f4e3} .direction{background:#fdf3d6} .disagrees{background:#fbe0e0} .not{background:#f1f1f1}
figure{margin:1.2em 0} figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:.9em;color:#444} code{background:#f4f4f4;padding:0 .2em}
.small{font-size:.85em;color:#555}
"""


def _e(text) -> str:
    return html.escape(str(text))


def _table(rows: list[list[str]], left_cols: int = 1) -> str:
    head = "".join(f"<th class='l'>{_e(c)}</th>" if i < left_cols else f"<th>{_e(c)}</th>"
                   for i, c in enumerate(rows[0]))
    body = []
    for row in rows[1:]:
        cells = "".join(f"<td class='l'>{_e(c)}</td>" if i < left_cols else f"<td>{_e(c)}</td>"
                        for i, c in enumerate(row))
        body.append(f"<tr>{cells}</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


def _fmt_figure(value) -> str:
    if value is None:
        return "—"
    return f"{value:.3g}"


def _fmt_tolerance(tol: dict) -> str:
    if tol.get("kind") == "absolute":
        return f"± {tol['value']:.3g}"
    return f"{100 * tol.get('value', 0.95):.0f} % interval"


def _claims_html(claims: list[Claim]) -> str:
    rows = ["<tr><th class='l'>claim</th><th class='l'>figure compared</th><th>paper</th>"
            "<th>this run</th><th>tolerance</th><th class='l'>verdict</th>"
            "<th class='l'>detail</th></tr>"]
    for c in claims:
        cls = {"agrees": "agrees", "disagrees": "disagrees",
               "agrees in direction only": "direction"}.get(c.verdict, "not")
        rows.append(
            f"<tr class='{cls}' id='claim-{_e(c.key)}'><td class='l'>{_e(c.statement)}</td>"
            f"<td class='l'>{_e(c.quantity)}</td><td>{_e(_fmt_figure(c.paper))}</td>"
            f"<td>{_e(_fmt_figure(c.measured))}</td>"
            f"<td title='{_e(c.tolerance.get('why', ''))}'>{_e(_fmt_tolerance(c.tolerance))}"
            f"</td><td class='l'><b>{_e(c.verdict)}</b></td>"
            f"<td class='l small'>paper: {_e(c.paper_text)}<br>this run: {_e(c.measured_text)}"
            f"<br>tolerance: {_e(c.tolerance.get('why', ''))}</td></tr>")
    counts = {v: sum(c.verdict == v for c in claims) for v in VERDICTS}
    lead = (f"<p>Of {len(claims)} claims: {counts['agrees']} agree in direction and size, "
            f"{counts['agrees in direction only']} agree in direction only, "
            f"{counts['disagrees']} disagree"
            + (f", {counts['not evaluated']} could not be evaluated"
               if counts["not evaluated"] else "") + ".")
    if counts["disagrees"] or counts["agrees in direction only"]:
        lead += (" <b>Where this run differs from the paper, the difference is a finding, "
                 "not a failure of the run:</b> the paper's sea states are real Belmullet "
                 "records, and the paper's estimator settings are only partly stated.")
    return lead + "</p><table>" + "".join(rows) + "</table>"


def _paper_comparison(ds: xr.Dataset) -> str:
    labels = [str(s) for s in ds["record"].values]
    common = [s for s in PAPER_SEA_STATES if s in labels]
    if not common:
        return ""
    idx = [PAPER_SEA_STATES.index(s) for s in common]
    rows = [["quantity", "source"] + common]
    for name, paper in PAPER_TABLE1.items():
        rows.append([name, "paper"] + [f"{paper[i]:.2f}" for i in idx])
        rows.append([name, "this run"] + [f"{float(ds[name].sel(record=s)):.2f}"
                                          for s in common])
    for name in ("force_omega_e", "force_omega_1"):
        rows.append([name, "paper"] + [f"{PAPER_TABLE2[name][i]:.2f}" for i in idx])
        rows.append([name, "this run"] + [f"{float(ds[name].sel(record=s)):.2f}"
                                          for s in common])
    methods = (ds["estimator_method"].values if "estimator_method" in ds.coords
               else ds["estimator"].values)
    for est, method in zip(ds["estimator"].values, methods):
        key = str(method).upper()
        if key not in PAPER_TABLE2:
            continue
        rows.append([f"ω̄ {est}", "paper"] + [f"{PAPER_TABLE2[key][i]:.2f}" for i in idx])
        rows.append([f"ω̄ {est}", "this run"] + [
            f"{float(ds['omega_hat_mean'].sel(record=s, estimator=est)):.2f}" for s in common])
    return ("<h3>Beside the paper's Tables I and II</h3><p class='small'>The paper's values "
            "are for the real Belmullet records; this run's S1–S6 are the records named in "
            "the provenance below. Frequencies in rad/s, Hs in m.</p>" + _table(rows, 2))


def _performance_tables(ds: xr.Dataset) -> str:
    parts = []
    metrics = [m for m in ("cwr", "p2a", "max_force_N", "max_excursion_m", "reactive_ratio")
               if m in ds]
    for ctrl in ds["controller"].values:
        for k in ds["constraint"].values:
            for m in metrics:
                rows = [[f"{m} ({metric_units(m)})"] + [str(s) for s in ds["record"].values]]
                for est in ds["estimator"].values:
                    sel = dict(controller=ctrl, constraint=k, estimator=est)
                    vals = ds[m].sel(sel).values
                    status = ds["status"].sel(sel).values
                    rows.append([str(est)] + [
                        (f"{v:.4g}" if st == "ok" and np.isfinite(v) else f"— ({st})")
                        for v, st in zip(vals, status)])
                parts.append(f"<h4>{_e(ctrl)}, {_e(k)}: {_e(m)}</h4>" + _table(rows))
    return "".join(parts)


def _bound_section(ds: xr.Dataset) -> str:
    """Every method as a fraction of the constrained optimum, averaged over the records."""
    if "fraction_of_bound" not in ds:
        return ""
    rows = [["controller", "constraint", "optimum compared with", "optimum CWR (mean)",
             "solves not optimal"] + [str(e) for e in ds["estimator"].values]]
    for c in ds["controller"].values:
        for k in ds["constraint"].values:
            for b in ds["bound_set"].values:
                sel = dict(controller=c, constraint=k, bound_set=b)
                fmax = ds["bound_fmax_N"].sel(sel).values
                xmax = ds["bound_xmax_m"].sel(sel).values
                f = fmax[np.isfinite(fmax)]
                limit = "|fp| unlimited" if f.size == 0 else f"|fp| ≤ {f[0] / 1e3:.0f} kN"
                x = xmax[np.isfinite(xmax)]
                if x.size:
                    limit += f", |x| ≤ {x[0]:.2f} m"
                status = ds["bound_status"].sel(sel).values
                row = [str(c), str(k), limit,
                       f"{np.nanmean(ds['bound_cwr'].sel(sel).values):.3f}",
                       str(int(np.sum(status != "optimal")))]
                for e in ds["estimator"].values:
                    ok = ds["status"].sel(estimator=e, controller=c, constraint=k).values == "ok"
                    v = ds["fraction_of_bound"].sel(estimator=e, **sel).values[ok]
                    v = v[np.isfinite(v)]
                    row.append(f"{v.mean():.3f}" if v.size else "—")
                rows.append(row)
    return ("<h2 id='bound'>How far from the best possible: the constrained optimum</h2>"
            "<p class='small'>The constrained optimum of a record is the largest mean power any "
            "PTO force, knowing the whole record, absorbs within the limits (a convex QP, "
            "solved with a duality-gap certificate; docs/physics.md). Passive control "
            "saturates its force at Fmax and is compared with |fp| ≤ Fmax; reactive control "
            "saturates each of its two terms at Fmax, so its force reaches 2 Fmax, and it is "
            "compared with |fp| ≤ 2 Fmax. The columns per method are the mean over the records "
            "of P̄ / P̄ optimum (1 would be the optimum); an optimum whose solve did not "
            "reach its certificate (status other than optimal) gives no fraction. The "
            "unconstrained optimum, Σ|Fe|²/(8B) over the optimum's band, is a mathematical "
            "limit with excursions no real body survives; an unconstrained run can exceed it "
            "(a fraction above 1): the optimum is band-limited and periodic over the record, "
            "the run starts from rest and is not, and such runs swing far beyond the draught "
            "(see stroke_exceedance_fraction in results.nc).</p>"
            + _table(rows, 5))


def _causal_section(ds: xr.Dataset) -> str:
    """The causal penalty of each method run both with the known and the observed force."""
    from wectune.study.results import causal_pairs, table_causal_penalty

    if not causal_pairs(ds):
        return ""
    return ("<h2 id='causal'>Causal control: the force observed from the motion vs known</h2>"
            "<p class='small'>known: the estimator sees the excitation force computed from the "
            "whole record (the reference study's setting, not available on a device); "
            "observed: a Kalman observer estimates the force from the measured heave motion "
            "and the PTO force, and the estimator and the PTO law run with it in a causal "
            "closed loop. Penalty = 1 − E_observed / E_known (positive: the causal loop "
            "absorbs less); ranks by mean CWR within each information (1 = best).</p>"
            + _table(table_causal_penalty(ds), 3))


def _status_notes(ds: xr.Dataset) -> str:
    bad = ds["status"].where(ds["status"] != "ok", drop=True)
    if bad.size == 0:
        return "<p>Every run finished with status <code>ok</code>.</p>"
    items = []
    stacked = ds["status"].stack(run=ds["status"].dims)
    for run, st in zip(stacked["run"].values, stacked.values):
        if st != "ok":
            items.append(f"<li>{_e(' × '.join(str(r) for r in run))}: {_e(st)}</li>")
    return ("<p>These runs have no valid numbers (their metrics are not shown as values in "
            "the tables and figures):</p><ul>" + "".join(items) + "</ul>")


_ORIGIN = {
    "stand-ins": "Its seas are <b>synthetic stand-ins</b> for the paper's S1–S6 (two-component "
                 "JONSWAP spectra fitted to the paper's Tables I and II), not measured records.",
    "records": "Its seas are <b>the records given to the study</b> (measured data), not the "
               "paper's S1–S6.",
    "mixed": "Its seas mix <b>synthetic stand-ins</b> for the paper's S1–S6 with <b>measured "
             "records</b> given to the study.",
}


def _origin_html(ds: xr.Dataset) -> str:
    return f"<p id='origin'>{_ORIGIN[sea_origin(ds)]}</p>"


def _figure_html(key: str, path: str) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return (f"<figure id='fig-{_e(key)}'><img alt='{_e(key)}' src='data:image/png;base64,{data}'>"
            f"<figcaption>{_e(Path(path).name)}: {_e(FIGURE_CAPTIONS.get(key, ''))}"
            "</figcaption></figure>")


def render_report(ds: xr.Dataset, claims: list[Claim], figures: dict[str, str],
                  provenance: dict, skipped: list[dict] | None = None) -> str:
    """The report as HTML text (self-contained).

    Parameters
    ----------
    ds : xr.Dataset
        The study dataset.
    claims : list of Claim
        From :func:`wectune.study.claims.evaluate_claims`.
    figures : dict of str to str
        Figure key -> PNG path (embedded).
    provenance : dict
        Version, hashes, configuration, date, run time.
    skipped : list of dict, optional
        Records the study could not use (``{"record": ..., "reason": ...}``).
    """
    title = provenance.get("study_name", "wectune study")
    elapsed = provenance.get("elapsed_s")
    elapsed_text = f"{elapsed:.1f} s" if isinstance(elapsed, (int, float)) else "n/a"
    head = (f"<p>wectune {_e(provenance.get('wectune_version', '?'))}, run on "
            f"{_e(provenance.get('date_utc', '?'))}; run time <b id='run-time'>{elapsed_text}"
            f"</b> (wall clock, {_e(provenance.get('jobs', '?'))} processes); "
            f"{ds.sizes['record']} sea states × {ds.sizes['estimator']} estimators × "
            f"{ds.sizes['controller']} controllers × {ds.sizes['constraint']} constraint cases "
            f"= {int(np.prod([ds.sizes[d] for d in ('record', 'estimator', 'controller', 'constraint')]))} "
            "simulations.</p>")
    sections = [
        f"<h1>{_e(title)}</h1>", _origin_html(ds), head,
        "<h2 id='claims'>The paper's claims vs this run</h2>", _claims_html(claims),
        "<h2>Sea states (Table I)</h2>", _table(table_sea_states(ds), 2),
        "<h2>Force-spectrum frequencies and mean estimates (Table II)</h2>",
        _table(table_frequencies(ds), 2), _paper_comparison(ds),
        "<h2>Performance per combination</h2>",
        "<p class='small'>CWR = P̄/(2 r Pζ); p2a = max|p|/P̄ (PTO rating); reactive_ratio = "
        "P̄r/P̄ with the net reactive energy.</p>", _performance_tables(ds),
        _bound_section(ds),
        _causal_section(ds),
        "<h2>Figures</h2>", "".join(_figure_html(k, p) for k, p in figures.items()),
        "<h2>Runs without valid numbers</h2>", _status_notes(ds),
    ]
    if skipped:
        sections.append("<h2>Records not used</h2><ul>" + "".join(
            f"<li>{_e(s['record'])}: {_e(s['reason'])}</li>" for s in skipped) + "</ul>")
    sections.append("<h2>Provenance</h2><pre>" + _e(json.dumps(provenance, indent=2,
                                                               default=str)) + "</pre>")
    body = "\n".join(sections)
    return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{_e(title)}"
            f"</title><style>{_CSS}</style></head><body>{body}</body></html>\n")


def write_report(path, ds: xr.Dataset, claims: list[Claim], figures: dict[str, str],
                 provenance: dict, skipped: list[dict] | None = None) -> str:
    """Render and write ``report.html`` atomically; return its path."""
    write_text_atomic(path, render_report(ds, claims, figures, provenance, skipped))
    return str(path)


__all__ = ["render_report", "write_report", "KEY_METRICS"]
