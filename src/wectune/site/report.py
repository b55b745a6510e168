"""The site assessment as heat maps and one self-contained HTML page (``site.html``).

The page holds the summary per estimator × controller × constraint (mean power, annual energy,
mean capture length, PTO rating percentiles), the occurrence matrix, the coverage of the year,
the conventions, and the heat maps (occurrence; power and capture-length matrices, one figure
per controller × constraint with a panel per estimator) embedded as base64 PNG, like the study
report. Every file is written atomically (:mod:`wectune.io`).
"""
from __future__ import annotations

import base64
import html
import json
import math
from pathlib import Path

import numpy as np

from wectune.io import atomic_path, write_text_atomic

_CSS = """
body{font-family:system-ui,sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;
color:#222;line-height:1.45}
table{border-collapse:collapse;margin:.6em 0 1.4em;font-size:.9em}
th,td{border:1px solid #bbb;padding:.25em .55em;text-align:right}
th{background:#eee} td.l,th.l{text-align:left}
figure{margin:1em 0} img{max-width:100%} figcaption{font-size:.9em;color:#444}
"""


def _e(text) -> str:
    return html.escape(str(text))


def _fmt(value, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    return f"{value:.{digits}g}"


def _occupied(occurrence, he, te) -> tuple[tuple, tuple]:
    """Axis limits around the bins that hold records (the edges start at 0)."""
    occ = np.asarray(occurrence)
    rows, cols = np.flatnonzero(occ.sum(axis=1)), np.flatnonzero(occ.sum(axis=0))
    if rows.size == 0:
        return (he[0], he[-1]), (te[0], te[-1])
    return (he[rows[0]], he[rows[-1] + 1]), (te[cols[0]], te[cols[-1] + 1])


def _heatmap(ax, matrix, he, te, label: str | None, limits, annotate: str | None = None,
             vrange: tuple | None = None):
    """A matrix over the Hm0 × Te bins; its own colour bar when ``label`` is given."""
    import matplotlib as mpl

    m = np.array(matrix, dtype=float)
    cmap = mpl.colormaps["viridis"].with_extremes(bad="#f4f4f4")
    vmin, vmax = vrange if vrange is not None else (None, None)
    mesh = ax.pcolormesh(te, he, np.ma.masked_invalid(m), cmap=cmap, shading="flat",
                         vmin=vmin, vmax=vmax)
    if annotate and m.size <= 400:
        # the values as text (the occurrence counts only: text is what costs time to draw)
        for i, j in zip(*np.nonzero(np.isfinite(m))):
            ax.text(0.5 * (te[j] + te[j + 1]), 0.5 * (he[i] + he[i + 1]),
                    format(m[i, j], annotate), ha="center", va="center", fontsize=6,
                    color="white", in_layout=False, clip_on=True)
    ax.set_ylim(*limits[0])
    ax.set_xlim(*limits[1])
    ax.set_xlabel("Te (s)")
    ax.set_ylabel("Hm0 (m)")
    if label is not None:
        ax.figure.colorbar(mesh, ax=ax, label=label)
    return mesh


def _save(fig, path: Path) -> str:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    return str(path)


def make_figures(result: dict, folder: Path) -> dict[str, str]:
    """The heat maps of an assessment (:func:`wectune.site.assessment.assess`) into
    ``folder``; returns key -> path."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    folder = Path(folder)
    he, te = np.array(result["hm0_edges_m"]), np.array(result["te_edges_s"])
    out = {}
    # fixed margins, not a layout engine: the engine draws each figure twice, which costs
    # more than the rest of the command on a year's store
    fig = Figure(figsize=(7.0, 4.8))
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.1, right=0.97, bottom=0.11, top=0.92)
    ax = fig.subplots()
    occ = np.array(result["occurrence"], dtype=float)
    limits = _occupied(occ, he, te)
    _heatmap(ax, np.where(occ > 0, occ, np.nan), he, te, "records", limits, annotate=".0f")
    ax.set_title(f"Occurrence: {result['n_records']} records")
    out["occurrence"] = _save(fig, folder / "occurrence.png")
    pairs = []
    for c in result["combinations"]:
        if (c["controller"], c["constraint"]) not in pairs:
            pairs.append((c["controller"], c["constraint"]))
    for ctrl, con in pairs:
        combos = [c for c in result["combinations"]
                  if c["controller"] == ctrl and c["constraint"] == con]
        for kind, key, label, scale in (
                ("power", "power_matrix_W", "mean power (kW)", 1e-3),
                ("capture_length", "capture_length_matrix_m", "capture length (m)", 1.0)):
            ncols = min(2, len(combos))
            nrows = -(-len(combos) // ncols)
            fig = Figure(figsize=(5.5 * ncols + 1.0, 4.0 * nrows))
            FigureCanvasAgg(fig)
            fig.subplots_adjust(left=0.07, right=0.88, bottom=0.12 / nrows,
                                top=1 - 0.2 / nrows, wspace=0.2, hspace=0.35)
            axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()
            # one colour scale for the estimators of a figure: the panels compare directly
            mats = [np.array(c[key], dtype=float) * scale for c in combos]
            finite = np.concatenate([m[np.isfinite(m)] for m in mats])
            vrange = (float(finite.min()), float(finite.max())) if finite.size else None
            for ax, c, m in zip(axes, combos, mats):
                mesh = _heatmap(ax, m, he, te, None, limits, vrange=vrange)
                ax.set_title(f"{c['estimator']}: {label.split(' (')[0]}")
            fig.colorbar(mesh, ax=list(axes[:len(combos)]), label=label, shrink=0.9)
            for ax in axes[len(combos):]:
                ax.set_visible(False)
            fig.suptitle(f"{ctrl}, {con}")
            name = f"{kind}_{ctrl}_{con}".replace("/", "_").replace(" ", "_")
            out[name] = _save(fig, folder / f"{name}.png")
    return out


def _table(header: list[str], rows: list[list[str]], left: int = 1) -> str:
    head = "".join(f"<th class='l'>{_e(h)}</th>" if i < left else f"<th>{_e(h)}</th>"
                   for i, h in enumerate(header))
    body = "".join("<tr>" + "".join(f"<td class='l'>{_e(v)}</td>" if i < left
                                    else f"<td>{_e(v)}</td>" for i, v in enumerate(r))
                   + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def render(result: dict, figures: dict[str, str]) -> str:
    """The HTML page of an assessment and its figures."""
    cov = result["coverage"]
    rows = []
    for c in result["combinations"]:
        r = c["rating"]
        rows.append([c["estimator"], c["controller"], c["constraint"], str(c["n_runs_ok"]),
                     _fmt(c["mean_power_W"] / 1e3), _fmt(c["annual_energy_MWh"]),
                     _fmt(c["mean_capture_length_m"]),
                     *(_fmt(r["max_force_N"][p] / 1e3) for p in ("P50", "P90", "P99")),
                     *(_fmt(r["max_power_W"][p] / 1e3) for p in ("P50", "P90", "P99"))])
    summary = _table(["estimator", "controller", "constraint", "runs ok", "mean power (kW)",
                      "AEP (MWh)", "capture length (m)", "peak force P50 (kN)", "P90", "P99",
                      "peak |P| P50 (kW)", "P90", "P99"], rows, left=3)
    he, te = result["hm0_edges_m"], result["te_edges_s"]
    occ_rows = [[f"{he[i]:g}–{he[i + 1]:g}", *(str(v) if v else "" for v in row)]
                for i, row in enumerate(result["occurrence"])]
    occurrence = _table(["Hm0 (m) \\ Te (s)", *(f"{te[j]:g}–{te[j + 1]:g}"
                                                 for j in range(len(te) - 1))], occ_rows)
    months = ", ".join(f"{m}: {n}" for m, n in cov["months"].items())
    conv = "".join(f"<li><b>{_e(k)}</b>: {_e(v)}</li>" for k, v in result["conventions"].items())
    notes = "".join(f"<li>{_e(n)}</li>" for n in result["notes"]) or "<li>none</li>"
    figs = "".join(
        f"<figure><img alt='{_e(k)}' src='data:image/png;base64,"
        f"{base64.b64encode(Path(p).read_bytes()).decode('ascii')}'>"
        f"<figcaption>{_e(k.replace('_', ' '))}</figcaption></figure>"
        for k, p in figures.items())
    params = json.dumps(result.get("parameters") or {}, sort_keys=True)
    body = (f"<h1>Site assessment</h1><p>Store <code>{_e(result.get('store', ''))}</code>, "
            f"group <code>{_e(result.get('group', ''))}</code> (parameters {_e(params)}): "
            f"{result['n_records']} records assessed, {result['n_failed']} failed, "
            f"{result['n_no_statistics']} without statistics, {result['n_outside_bins']} "
            "outside the bins.</p>"
            f"<h2>Energy and rating per combination</h2>{summary}"
            f"<h2>Coverage of the year</h2><p>{_fmt(cov['record_hours'])} h of records "
            f"({_fmt(100 * cov['fraction_of_year'], 3)} % of 8766 h), "
            f"{cov['n_months_covered']} of 12 months, from {_e(cov['first_start'])} to "
            f"{_e(cov['last_end'])}; records per month {_e(months)}; "
            f"{cov['n_unknown_start']} without a start time.</p>"
            f"<h2>Notes</h2><ul>{notes}</ul>"
            f"<h2>Occurrence (records per bin)</h2>{occurrence}"
            f"<h2>Conventions</h2><ul>{conv}</ul>"
            f"<h2>Figures</h2>{figs}")
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>wectune site "
            f"assessment</title><style>{_CSS}</style></head><body>{body}</body></html>\n")


def write_site_report(result: dict, out: str | Path) -> dict:
    """``site.html``, ``site.json`` and the figures of an assessment into ``out``.

    Returns
    -------
    dict
        Paths: ``report``, ``json``, ``figures`` (key -> path).
    """
    from wectune.site.assessment import to_json

    out = Path(out)
    figures = make_figures(result, out / "figures")
    write_text_atomic(out / "site.json", to_json(result) + "\n")
    write_text_atomic(out / "site.html", render(result, figures))
    return {"report": str(out / "site.html"), "json": str(out / "site.json"),
            "figures": figures}
