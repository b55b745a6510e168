"""The study report: one self-contained ``report.html`` to share.

The report is a list of sections (:data:`SECTIONS`), each a function of a
:class:`ReportContext` that returns a :class:`Section` or None (nothing to show); the table of
contents is built from them, so a new section is one more function in that list. In order:

- a summary: the answer in three sentences and one figure, and whether the seas are the
  synthetic stand-ins or measured records;
- the paper's claims beside this run's figures, with tolerances and verdicts;
- one compact table per question (the seas; the frequency estimates; the energy absorbed; what
  the PTO must deliver; the constrained optimum; the causal loop), records as rows so that 50
  records stay readable;
- interactive plots where exploring beats looking (per-record scatters, and the time series
  of ω̂, fe and x), drawn by plotly.js embedded in the file;
- the paper's figures as PNG; the runs without valid numbers; the provenance, folded away.

Nothing outside the file is referenced: the figures are base64 PNG, plotly.js is inlined from
the ``plotly`` package (:func:`plotly.offline.get_plotlyjs`), so the report opens without a
network.
"""
from __future__ import annotations

import base64
import html
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import xarray as xr

from wectune.io import write_text_atomic
from wectune.study.claims import (PAPER_SEA_STATES, PAPER_TABLE1, PAPER_TABLE2, VERDICTS, Claim,
                                  _View, sea_origin)
from wectune.study.figures import FIGURE_CAPTIONS
from wectune.study.results import KEY_METRICS

#: Distributions whose versions the provenance lists (those installed).
SCIENTIFIC_PACKAGES = ("numpy", "scipy", "xarray", "pandas", "numba", "llvmlite", "netCDF4",
                       "matplotlib", "plotly", "emd", "EMD-signal", "capytaine", "dask",
                       "distributed", "zarr", "clarabel", "osqp", "scs", "filterpy")

#: Most points of one line of an interactive time series (longer series are strided).
MAX_TRACE_POINTS = 2500

_CSS = """
body{font-family:system-ui,sans-serif;max-width:1150px;margin:1.5em auto;padding:0 1em;
color:#222;line-height:1.45}
h1{font-size:1.6em;margin-bottom:.2em} h2{margin-top:1.8em;border-bottom:1px solid #ddd}
.tw{overflow-x:auto;max-width:100%}
table{border-collapse:collapse;margin:.6em 0 1.2em;font-size:.88em}
th,td{border:1px solid #bbb;padding:.2em .5em;text-align:right;vertical-align:top}
th{background:#eee;position:sticky;top:0} td.l,th.l{text-align:left}
tr.agrees td.v{background:#dff2df} tr.direction td.v{background:#fcefc7}
tr.disagrees td.v{background:#f9d9d9} tr.not td.v{background:#eee}
figure{margin:1em 0} figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:.9em;color:#444} code{background:#f4f4f4;padding:0 .2em}
.small{font-size:.85em;color:#555} .answer{font-size:1.05em;background:#f6f8fb;
padding:.6em 1em;border-left:4px solid #4a78b5} .plot{width:100%;height:430px}
.plot.tall{height:640px} nav ol{columns:2;font-size:.95em} details{margin:.5em 0}
summary{cursor:pointer}
"""


def _e(text) -> str:
    return html.escape(str(text))


def _num(value, digits: int = 3) -> str:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return "—"
    return f"{v:.{digits}g}" if math.isfinite(v) else "—"


def _table(rows: list[list[str]], left_cols: int = 1, raw: bool = False) -> str:
    """An HTML table in a horizontally scrolling box (cells escaped unless ``raw``)."""
    esc = (lambda s: str(s)) if raw else _e
    head = "".join(f"<th class='l'>{esc(c)}</th>" if i < left_cols else f"<th>{esc(c)}</th>"
                   for i, c in enumerate(rows[0]))
    body = []
    for row in rows[1:]:
        cells = "".join(f"<td class='l'>{esc(c)}</td>" if i < left_cols else f"<td>{esc(c)}</td>"
                        for i, c in enumerate(row))
        body.append(f"<tr>{cells}</tr>")
    return f"<div class='tw'><table><tr>{head}</tr>{''.join(body)}</table></div>"


# ---------------------------------------------------------------------------------------------
# the context and the sections


@dataclass
class ReportContext:
    """Everything a section may show."""

    ds: xr.Dataset
    claims: list[Claim]
    figures: dict[str, str]
    provenance: dict
    skipped: list[dict] = field(default_factory=list)
    details: dict[str, xr.Dataset] = field(default_factory=dict)
    two_wave: str = "two-wave"
    #: start and length (s) of the time window the time series open on
    window_s: tuple[float, float] = (600.0, 120.0)
    _ok_cache: dict = field(default_factory=dict, repr=False)
    _index: dict = field(default_factory=dict, repr=False)

    @property
    def origin(self) -> str:
        return sea_origin(self.ds, self.two_wave)

    @property
    def view(self) -> _View:
        return _View(self.ds, self.two_wave)

    def claim(self, key: str) -> Claim | None:
        return next((c for c in self.claims if c.key == key), None)

    def ok_values(self, name: str, seas: list[str], **sel) -> np.ndarray:
        """``name`` over ``seas`` at one estimator × controller × constraint, NaN where the
        run's status is not ok (numpy arrays built once: indexing them, not xarray, keeps the
        report's tables to milliseconds)."""
        dims = ("record", "estimator", "controller", "constraint")
        if name not in self._ok_cache:
            ok = self.ds["status"].transpose(*dims).values == "ok"
            values = self.ds[name].transpose(*dims).values.astype(float)
            self._ok_cache[name] = np.where(ok, values, np.nan)
        if not self._index:
            self._index.update({d: {str(v): i for i, v in enumerate(self.ds[d].values)}
                                for d in dims})
        ix = self._index
        return self._ok_cache[name][[ix["record"][s] for s in seas],
                                    ix["estimator"][str(sel["estimator"])],
                                    ix["controller"][str(sel["controller"])],
                                    ix["constraint"][str(sel["constraint"])]]


@dataclass
class Section:
    """One section of the report: its anchor, its title (in the table of contents) and body."""

    id: str
    title: str
    body: str


SectionBuilder = Callable[[ReportContext], "Section | None"]


def report_title(ctx: ReportContext) -> str:
    """The study's name; a reference-study name is not put on the user's own records."""
    name = str(ctx.provenance.get("study_name") or "wectune study")
    if ctx.origin != "stand-ins" and "reference study" in name.lower():
        n = len(ctx.view.seas)
        return f"Frequency estimation for wave energy control: {n} measured record" + \
            ("s" if n != 1 else "")
    return name


_ORIGIN = {
    "stand-ins": "Its seas are <b>synthetic stand-ins</b> for the paper's S1–S6 (two-component "
                 "JONSWAP spectra fitted to the paper's Tables I and II), not measured records.",
    "records": "Its seas are <b>the records given to the study</b> (measured data), not the "
               "paper's S1–S6.",
    "mixed": "Its seas mix <b>synthetic stand-ins</b> for the paper's S1–S6 with <b>measured "
             "records</b> given to the study.",
}


def _gain_phrase(c: Claim | None, what: str) -> str | None:
    if c is None or c.measured is None:
        return None
    return f"{what} ×{c.measured:.2f} (paper ×{c.paper:.2f}: {c.verdict})"


def _summary_section(ctx: ReportContext) -> Section:
    n = len(ctx.view.seas)
    sentences = []
    gains = [p for p in (_gain_phrase(ctx.claim("hht_gain_pc"), "passive control"),
                         _gain_phrase(ctx.claim("hht_gain_rc_constrained"),
                                      "constrained reactive control")) if p]
    if gains:
        sentences.append("Tuning the PTO with the HHT's instantaneous frequency absorbs, on "
                         f"average over these {n} seas, " + " and ".join(gains)
                         + " the energy of tuning with the EKF or FLL.")
    else:
        sentences.append(_best_tuning_sentence(ctx))
    ekf, fll, hht = (ctx.claim(k) for k in ("ekf_tracks_omega_1", "fll_tracks_omega_e",
                                             "hht_off_spectral"))
    parts = []
    if ekf is not None and ekf.measured is not None:
        parts.append(f"the mean EKF estimate lies {100 * ekf.measured:.1f} % from ω1,fe "
                     f"(paper {100 * ekf.paper:.1f} %)")
    if fll is not None and fll.measured is not None:
        parts.append(f"the FLL's {100 * fll.measured:.1f} % from ωe,fe "
                     f"(paper {100 * fll.paper:.1f} %)")
    if hht is not None and hht.measured is not None:
        parts.append(f"the HHT's {100 * hht.measured:+.0f} % from ω1,fe "
                     f"(paper {100 * hht.paper:+.0f} %)")
    if parts:
        text = "; ".join(parts)
        sentences.append(text[0].upper() + text[1:] + ".")
    counts = {v: sum(c.verdict == v for c in ctx.claims) for v in VERDICTS}
    off = [c.key for c in ctx.claims if c.verdict in ("agrees in direction only", "disagrees")]
    sentences.append(
        f"Of the paper's {len(ctx.claims)} claims, {counts['agrees']} agree in direction and "
        f"size, {counts['agrees in direction only']} in direction only and "
        f"{counts['disagrees']} disagree"
        + (f" ({counts['not evaluated']} not evaluated)" if counts["not evaluated"] else "")
        + (": see " + ", ".join(f"<a href='#claim-{_e(k)}'>{_e(k)}</a>" for k in off)
           if off else "") + ".")
    body = f"<p class='answer'>{' '.join(sentences)}</p>"
    if "summary" in ctx.figures:
        body += _figure_html("summary", ctx.figures["summary"])
    return Section("summary", "Summary", body)


def _best_tuning_sentence(ctx: ReportContext) -> str:
    ds, view = ctx.ds, ctx.view
    constraint = view.constrained or view.unconstrained or str(ds["constraint"].values[0])
    parts = []
    for c in ds["controller"].values:
        sel = dict(controller=c, constraint=constraint)
        cwr = ds["cwr"].sel(sel).where(ds["status"].sel(sel) == "ok").sel(record=view.seas or
                                                                       ds["record"].values)
        mean = cwr.mean("record", skipna=True)
        if bool(np.isfinite(mean).any()):
            best = str(mean["estimator"].values[int(np.nanargmax(mean.values))])
            parts.append(f"{c} control: {best} (mean CWR {float(mean.max()):.3f})")
    return ("The tuning with the highest mean CWR is, " + "; ".join(parts) + ".") if parts \
        else "No run gave valid numbers."


def _fmt_tolerance(tol: dict) -> str:
    if tol.get("kind") == "absolute":
        return f"± {tol['value']:.3g}"
    return f"{100 * tol.get('value', 0.95):.0f} % interval"


def _claims_section(ctx: ReportContext) -> Section:
    rows = ["<tr><th class='l'>claim</th><th>paper</th><th>this run</th><th>tolerance</th>"
            "<th class='l'>verdict</th></tr>"]
    for c in ctx.claims:
        cls = {"agrees": "agrees", "disagrees": "disagrees",
               "agrees in direction only": "direction"}.get(c.verdict, "not")
        rows.append(
            f"<tr class='{cls}' id='claim-{_e(c.key)}'><td class='l'>{_e(c.statement)}"
            f"<details class='small'><summary>how it is measured</summary>"
            f"<p><b>figure:</b> {_e(c.quantity)}</p><p><b>paper:</b> {_e(c.paper_text)}</p>"
            f"<p><b>this run:</b> {_e(c.measured_text)}</p>"
            f"<p><b>tolerance:</b> {_e(c.tolerance.get('why', ''))}</p></details></td>"
            f"<td>{_num(c.paper)}</td><td>{_num(c.measured)}</td>"
            f"<td>{_e(_fmt_tolerance(c.tolerance))}</td>"
            f"<td class='l v'><b>{_e(c.verdict)}</b></td></tr>")
    lead = ("<p class='small'>agrees: the paper's direction and, within the tolerance, its "
            "size; agrees in direction only: the direction but not the size; disagrees: not "
            "the direction. Tolerances were fixed, with their reasons, before any run. Where "
            "this run differs from the paper, that is a finding: the paper's sea states are "
            "real Belmullet records, and its estimator settings are only partly stated.</p>")
    return Section("claims", "The paper's claims vs this run",
                   lead + "<div class='tw'><table>" + "".join(rows) + "</table></div>")


def _sea_rows(ctx: ReportContext) -> list[str]:
    return [str(s) for s in ctx.ds["record"].values]


def _seas_section(ctx: ReportContext) -> Section:
    ds = ctx.ds
    rows = [["sea state", "Hs (m)", "ωp (rad/s)", "ωe (rad/s)", "ω1 (rad/s)", "Pζ (kW/m)",
             "ωe,fe (rad/s)", "ω1,fe (rad/s)", "β = ω1,fe/ωe,fe − 1"]]
    for s in _sea_rows(ctx):
        v = {k: float(ds[k].sel(record=s)) for k in ("Hs_m", "omega_p", "omega_e", "omega_1",
                                                     "wave_power_W_per_m", "force_omega_e",
                                                     "force_omega_1") if k in ds}
        rows.append([s, _num(v.get("Hs_m")), _num(v.get("omega_p")), _num(v.get("omega_e")),
                     _num(v.get("omega_1")), _num(v.get("wave_power_W_per_m", np.nan) / 1e3),
                     _num(v.get("force_omega_e")), _num(v.get("force_omega_1")),
                     _num(v.get("force_omega_1", np.nan) / v.get("force_omega_e", np.nan) - 1,
                          2)])
    note = ("<p class='small'>Spectral statistics of each record (Welch): Hs = 4√m0, "
            "ωe = m0/m₋₁, ω1 = m1/m0, Pζ the wave power per metre of crest; ωe,fe and ω1,fe "
            "the same frequencies of the excitation force spectrum |He|²S of the body; β its "
            "bandwidth (0 for a single tone). In tables/table1_sea_states.csv and "
            "table2_frequencies.csv.</p>")
    return Section("seas", "The sea states", note + _table(rows))


def _paper_section(ctx: ReportContext) -> Section | None:
    ds = ctx.ds
    labels = _sea_rows(ctx)
    common = [s for s in PAPER_SEA_STATES if s in labels]
    if not common:
        return None
    idx = [PAPER_SEA_STATES.index(s) for s in common]
    rows = [["quantity"] + common]

    def add(name: str, paper: list[float], values: list[float]):
        cells = []
        for i, v in zip(idx, values):
            p = paper[i]
            cells.append(f"{v:.2f} <span class='small'>({p:.2f}, {100 * (v / p - 1):+.1f} %)"
                         "</span>" if math.isfinite(v) else "—")
        rows.append([name] + cells)

    for name, paper in PAPER_TABLE1.items():
        add(name, paper, [float(ds[name].sel(record=s)) for s in common])
    for name in ("force_omega_e", "force_omega_1"):
        add(name, PAPER_TABLE2[name], [float(ds[name].sel(record=s)) for s in common])
    methods = (ds["estimator_method"].values if "estimator_method" in ds.coords
               else ds["estimator"].values)
    for est, method in zip(ds["estimator"].values, methods):
        key = str(method).upper()
        if key in PAPER_TABLE2:
            add(f"ω̄ {est}", PAPER_TABLE2[key],
                [float(ds["omega_hat_mean"].sel(record=s, estimator=est)) for s in common])
    note = ("<p class='small'>This run's value, then (the paper's, and the difference). "
            "Frequencies in rad/s, Hs in m. The paper's values are for its real Belmullet "
            f"records; {'this run has the synthetic stand-ins fitted to them' if ctx.origin == 'stand-ins' else 'the records of this run are named in the provenance'}"
            ".</p>")
    rows = [[_e(c) for c in rows[0]]] + [[_e(r[0])] + r[1:] for r in rows[1:]]
    return Section("paper", "Beside the paper's Tables I and II", note + _table(rows, raw=True))


def _methods(ds: xr.Dataset) -> dict[str, str]:
    methods = (ds["estimator_method"].values if "estimator_method" in ds.coords
               else [str(e).lower() for e in ds["estimator"].values])
    return {str(e): str(m) for e, m in zip(ds["estimator"].values, methods)}


_COLORS = {"ekf": "#1f77b4", "fll": "#d62728", "hht": "#222222", "constant": "#2ca02c"}
_REFERENCE = {"ekf": "force_omega_1", "fll": "force_omega_e", "hht": "force_omega_1"}


def _estimates_section(ctx: ReportContext) -> Section:
    ds = ctx.ds
    ests = [str(e) for e in ds["estimator"].values]
    rows = [["sea state", "ωe,fe", "ω1,fe"] + [f"ω̄ {e}" for e in ests]]
    for s in _sea_rows(ctx):
        rows.append([s, _num(ds["force_omega_e"].sel(record=s)),
                     _num(ds["force_omega_1"].sel(record=s))]
                    + [_num(ds["omega_hat_mean"].sel(record=s, estimator=e)) for e in ests])
    seas = ctx.view.seas
    traces = []
    for e, m in _methods(ds).items():
        ref = _REFERENCE.get(m, "force_omega_1")
        x = ds[ref].sel(record=seas).values
        y = ds["omega_hat_mean"].sel(record=seas, estimator=e).values
        traces.append({"type": "scatter", "mode": "markers", "name": f"{e} vs {_REF_NAME[ref]}",
                       "x": _list(x), "y": _list(y), "text": seas,
                       "marker": {"color": _COLORS.get(m), "size": 8},
                       "hovertemplate": "%{text}<br>spectral %{x:.3f}, mean estimate %{y:.3f}"
                                        " rad/s<extra>" + _e(e) + "</extra>"})
    plot = ""
    if seas:
        both = np.concatenate([ds[r].sel(record=seas).values for r in _REFERENCE.values()]
                              + [ds["omega_hat_mean"].sel(record=seas).values.ravel()])
        both = both[np.isfinite(both)]
        lo, hi = (float(both.min()), float(both.max())) if both.size else (0.3, 1.2)
        traces.append({"type": "scatter", "mode": "lines", "name": "estimate = spectral",
                       "x": [lo, hi], "y": [lo, hi], "line": {"color": "#999", "dash": "dot"},
                       "hoverinfo": "skip"})
        plot = _plot("plot-estimates", traces, {
            "xaxis": {"title": {"text": "spectral frequency of the force, rad/s "
                                        "(ω1,fe for EKF and HHT, ωe,fe for FLL)"}},
            "yaxis": {"title": {"text": "mean estimated frequency ω̄ (rad/s)"}}})
    note = ("<p class='small'>The mean of each estimator's frequency over the record (rad/s). "
            "In the scatter, each point is a record (hover for its name); on the dotted line "
            "an estimator's mean equals the spectral frequency the paper says it converges "
            "to.</p>")
    return Section("estimates", "The frequency estimates", note + _table(rows) + plot)


_REF_NAME = {"force_omega_1": "ω1,fe", "force_omega_e": "ωe,fe"}


def _constraint_label(ds: xr.Dataset, k: str) -> str:
    fmax = float(ds["fmax_N"].sel(constraint=k)) if "fmax_N" in ds.coords else np.nan
    if not np.isfinite(fmax):
        return k if "unconstrained" in k.lower() else f"{k} (unconstrained)"
    limit = f"|f| ≤ {fmax / 1e3:.0f} kN"
    return k if k.replace(" ", "").lower() == f"{fmax / 1e3:.0f}kn" else f"{k} ({limit})"


def _energy_section(ctx: ReportContext) -> Section:
    ds, view = ctx.ds, ctx.view
    seas = view.seas or _sea_rows(ctx)
    ests = [str(e) for e in ds["estimator"].values]
    rows = [["controller", "constraint"] + [f"{e}" for e in ests] + ["best"]]
    for c in ds["controller"].values:
        for k in ds["constraint"].values:
            means, cells = [], []
            for e in ests:
                v = ctx.ok_values("cwr", seas, estimator=e, controller=c, constraint=k)
                ok = np.isfinite(v)
                means.append(float(v[ok].mean()) if ok.any() else np.nan)
                failed = int(np.sum(~ok))
                cells.append(_num(means[-1]) + (f" <span class='small'>({failed} failed)</span>"
                                                 if failed else ""))
            best = ests[int(np.nanargmax(means))] if np.isfinite(means).any() else "—"
            rows.append([_e(c), _e(_constraint_label(ds, str(k)))] + cells + [_e(best)])
    body = ("<p class='small'>Mean capture width ratio over the "
            f"{len(seas)} sea states (CWR = P̄ / (w Pζ), w the body's characteristic width); "
            "failed runs are left out of the mean and counted. Every record's numbers are in "
            "tables/metrics.csv and results.nc.</p>"
            + _table([[_e(c) for c in rows[0]]] + rows[1:], left_cols=2, raw=True))
    body += _gain_scatter(ctx)
    return Section("energy", "Energy absorbed: which tuning wins", body)


def _gain_scatter(ctx: ReportContext) -> str:
    ds, view = ctx.ds, ctx.view
    if None in [view.est(m) for m in ("hht", "ekf", "fll")] or not view.seas:
        return ""
    beta = (ds["force_omega_1"] / ds["force_omega_e"] - 1.0)
    traces = []
    for c in ds["controller"].values:
        k = view.constrained or view.unconstrained
        if k is None:
            continue
        for over, symbol in (("ekf", "circle"), ("fll", "diamond")):
            g, _ = view.gains(str(c), k, over)
            labels = list(g)
            traces.append({"type": "scatter", "mode": "markers",
                           "name": f"{c}, HHT / {over.upper()}",
                           "x": _list(beta.sel(record=labels).values), "y": _list(g.values()),
                           "text": labels,
                           "marker": {"symbol": symbol, "size": 8,
                                      "color": "#4a78b5" if c == "passive" else "#e08a1e"},
                           "hovertemplate": "%{text}<br>β %{x:.3f}, gain ×%{y:.2f}<extra>"
                                            f"{_e(c)} {_e(k)}</extra>"})
    if not traces:
        return ""
    return ("<p class='small'>Each record's energy gain of HHT tuning over EKF and FLL tuning "
            f"(constraint {_e(view.constrained or view.unconstrained)}) against the bandwidth β "
            "of its force spectrum; above 1 the HHT absorbs more.</p>"
            + _plot("plot-gains", traces, {
                "xaxis": {"title": {"text": "bandwidth β = ω1,fe/ωe,fe − 1"}},
                "yaxis": {"title": {"text": "energy gain E_HHT / E_other"}},
                "shapes": [{"type": "line", "xref": "paper", "x0": 0, "x1": 1, "y0": 1,
                            "y1": 1, "line": {"color": "#999", "dash": "dot"}}]}))


def _pto_section(ctx: ReportContext) -> Section:
    ds, view = ctx.ds, ctx.view
    seas = view.seas or _sea_rows(ctx)
    rows = [["controller", "constraint", "estimator", "median P̄ (kW)", "median p2a",
             "max |fp| (kN)", "max |x| (m)", "mean reactive ratio (%)", "failed runs"]]
    for c in ds["controller"].values:
        for k in ds["constraint"].values:
            for e in ds["estimator"].values:
                sel = dict(estimator=e, controller=c, constraint=k)

                def stat(name, fn, scale=1.0):
                    if name not in ds:
                        return "—"
                    v = ctx.ok_values(name, seas, **sel)
                    v = v[np.isfinite(v)]
                    return _num(fn(v) / scale) if v.size else "—"

                failed = int(np.sum(ds["status"].sel(**sel).sel(record=seas).values != "ok"))
                rows.append([str(c), _constraint_label(ds, str(k)), str(e),
                             stat("mean_power_W", np.median, 1e3), stat("p2a", np.median),
                             stat("max_force_N", np.max, 1e3), stat("max_excursion_m", np.max),
                             stat("reactive_ratio", np.mean, 0.01) if c == "reactive" else "—",
                             str(failed)])
    note = ("<p class='small'>What the PTO must deliver, over the sea states: p2a = max|p|/P̄ "
            "(the PTO rating), the largest PTO force and excursion, and the net reactive "
            "energy as a share of the absorbed (reactive control only).</p>")
    return Section("pto", "What the PTO must deliver", note + _table(rows, left_cols=3))


def _bound_section(ctx: ReportContext) -> Section | None:
    """Every method as a fraction of the constrained optimum, averaged over the records."""
    ds = ctx.ds
    if "fraction_of_bound" not in ds:
        return None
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
    text = ("<p class='small'>The constrained optimum of a record is the largest mean power "
            "any PTO force, knowing the whole record, absorbs within the limits (a convex QP, "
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
            "(see stroke_exceedance_fraction in results.nc).</p>")
    return Section("bound", "How far from the best possible: the constrained optimum",
                   text + _table(rows, 5))


def _deploy_rows(ctx: ReportContext, k: str, seas: list[str]) -> list[dict]:
    """Per estimator × controller at constraint ``k``: the figures of the deployment table."""
    ds = ctx.ds
    uses = ({str(e): str(u) for e, u in zip(ds["estimator"].values,
                                            ds["estimator_uses"].values)}
            if "estimator_uses" in ds.coords else {})
    has_bound = "fraction_of_bound" in ds and "force" in [str(b) for b in
                                                          ds["bound_set"].values]
    limit = (ds["stroke_limit_m"].sel(constraint=k).values if "stroke_limit_m" in ds
             else None)
    rows = []
    for e in (str(v) for v in ds["estimator"].values):
        for c in (str(v) for v in ds["controller"].values):
            sel = dict(estimator=e, controller=c, constraint=k)
            cwr = ctx.ok_values("cwr", seas, **sel)
            energy = ctx.ok_values("energy_absorbed_J", seas, **sel)
            excursion = ctx.ok_values("max_excursion_m", seas, **sel)
            beyond = ctx.ok_values("stroke_exceedance_fraction", seas, **sel)
            ok = np.isfinite(cwr)
            row = {"estimator": e, "controller": c, "uses": uses.get(e, "?"),
                   "n_ok": int(ok.sum()), "cwr": float(np.mean(cwr[ok])) if ok.any()
                   else math.nan, "energy": energy,
                   "max_x": float(np.nanmax(excursion)) if ok.any() else math.nan,
                   "n_beyond": int(np.sum(beyond[ok] > 0)),
                   "stroke_m": float(np.nanmax(limit)) if limit is not None else math.nan,
                   "fraction": math.nan}
            if has_bound:
                frac = ds["fraction_of_bound"].sel(record=seas, bound_set="force",
                                                   **sel).values.astype(float)[ok]
                frac = frac[np.isfinite(frac)]
                row["fraction"] = float(frac.mean()) if frac.size else math.nan
            rows.append(row)
    return rows


def _spec_path(spec: str) -> str:
    import os

    path, sep, options = str(spec).partition("#")
    return os.path.realpath(path) + sep + options if os.path.exists(path) else str(spec)


def _tuning_note(ctx: ReportContext, seas: list[str]) -> str:
    """Which of the study's records the tuned methods were chosen on (``study --tuned``)."""
    tuned = (ctx.provenance.get("configuration") or {}).get("tuned_from")
    if not tuned:
        return ""
    train = {_spec_path(s) for s in tuned.get("train", [])}
    sources = {str(s): _spec_path(str(src)) for s, src in
               zip(ctx.ds["record"].values, ctx.ds["record_source"].values)}
    seen = [s for s in seas if sources.get(s) in train]
    text = (f"<p class='small'>The methods named '-tuned' (and 'fixed-…') were chosen by "
            f"<code>wectune tune</code> ({_e(tuned.get('source', ''))}) on "
            f"{len(train)} training records. ")
    if seen:
        text += (f"<b>{len(seen)} of this study's {len(seas)} records were among them</b>: on "
                 "those, their figures are not a held-out score (the tune result holds the "
                 "held-out ones).</p>")
    else:
        text += f"None of this study's {len(seas)} records was among them.</p>"
    return text


def _deploy_section(ctx: ReportContext) -> Section | None:
    """Which controller to deploy under the force and stroke limits: every method side by
    side, causal or not, against the paper's offline HHT and the constrained optimum."""
    ds = ctx.ds
    seas = ctx.view.seas or _sea_rows(ctx)
    limited = [str(k) for k in ds["constraint"].values
               if np.isfinite(float(ds["fmax_N"].sel(constraint=k)))] \
        if "fmax_N" in ds.coords else []
    if not limited or not seas:
        return None
    methods = _methods(ds)
    offline_hht = next((e for e, m in methods.items() if m == "hht"), None)
    body = ("<p class='small'>Every estimator × controller at each force limit, best mean CWR "
            "first. <b>uses</b>: what the tuning at time t depends on — 'past' for a causal "
            "method a device can run (EKF, FLL, online HHT, a fixed frequency), 'whole record' "
            "for the paper's offline HHT and for constant tunings at a statistic of the whole "
            "record. <b>× offline HHT RC</b>: absorbed energy over that of the paper's offline "
            "HHT under its reactive law at the same limit, over the same records. <b>of "
            "optimum</b>: mean P̄ / P̄ of the constrained optimum at the law's own force limit "
            "(the paper's reactive law at 2 Fmax, every other law at Fmax); a strongly clipped "
            "force can exceed the optimum over forces band-limited to the database grid, so "
            "values near or above 1 mean 'at the optimum', not better. <b>beyond stroke</b>: "
            "records on which |x| exceeded the stroke limit (default the draught) at some "
            "time; linear hydrodynamics does not hold there, so such a method is not one to "
            "deploy. The constraint-aware laws (passive-opt, reactive-opt, reactive-total, "
            "reactive-soft) limit the total force at Fmax; docs/physics.md derives them.</p>")
    body += _tuning_note(ctx, seas)
    for k in limited:
        rows = _deploy_rows(ctx, k, seas)
        reference = next((r for r in rows if r["estimator"] == offline_hht
                          and r["controller"] == "reactive"), None)
        table = [["method", "controller", "uses", "mean CWR", "× offline HHT RC",
                  "of optimum", "largest |x| (m)", "beyond stroke"]]
        rows.sort(key=lambda r: -np.nan_to_num(r["cwr"], nan=-np.inf))
        for r in rows:
            ratio = math.nan
            if reference is not None:
                both = np.isfinite(r["energy"]) & np.isfinite(reference["energy"])
                if both.any():
                    ratio = float(r["energy"][both].sum() / reference["energy"][both].sum())
            r["ratio"] = ratio
            table.append([r["estimator"], r["controller"], r["uses"], _num(r["cwr"]),
                          _num(ratio), _num(r["fraction"]), _num(r["max_x"]),
                          f"{r['n_beyond']} of {r['n_ok']}"])
        deployable = [r for r in rows if r["uses"] == "past" and r["n_beyond"] == 0
                      and r["n_ok"] == len(seas) and np.isfinite(r["cwr"])]
        if deployable:
            best = deployable[0]
            verdict = (f"<p>At {_e(_constraint_label(ds, k))}: the best causal method that "
                       f"keeps the stroke on every record is <b>{_e(best['estimator'])} with "
                       f"{_e(best['controller'])}</b>, mean CWR {_num(best['cwr'])}, "
                       f"{_num(best['ratio'])} × the energy of the paper's offline HHT under "
                       f"reactive control, {_num(best['fraction'])} of the optimum.</p>")
        else:
            verdict = (f"<p>At {_e(_constraint_label(ds, k))}: no causal method keeps the "
                       "stroke on every record.</p>")
        body += verdict + _table(table, 3)
    return Section("deploy", "Which controller to deploy: causal methods under the limits",
                   body)


def _causal_section(ctx: ReportContext) -> Section | None:
    """The causal penalty of each method run both with the known and the observed force."""
    from wectune.study.results import causal_pairs, table_causal_penalty

    if not causal_pairs(ctx.ds):
        return None
    text = ("<p class='small'>known: the estimator sees the excitation force computed from the "
            "whole record (the reference study's setting, not available on a device); "
            "observed: a Kalman observer estimates the force from the measured heave motion "
            "and the PTO force, and the estimator and the PTO law run with it in a causal "
            "closed loop. Penalty = 1 − E_observed / E_known (positive: the causal loop "
            "absorbs less); ranks by mean CWR within each information (1 = best).</p>")
    return Section("causal", "Causal control: the force observed from the motion vs known",
                   text + _table(table_causal_penalty(ctx.ds), 3))


def _stride(n: int) -> int:
    return max(1, int(math.ceil(n / MAX_TRACE_POINTS)))


def _timeseries_section(ctx: ReportContext) -> Section:
    ds = ctx.ds
    methods = _methods(ds)
    plots = []
    for label, d in ctx.details.items():
        if "omega_hat" not in d:
            continue
        traces = []
        t = d["time"].values
        s = _stride(t.size)
        for e in d["estimator"].values:
            m = methods.get(str(e), "")
            traces.append({"type": "scatter", "mode": "lines", "name": f"ω̂ {e}",
                           "legendgroup": str(e), "x": _list(t[::s]),
                           "y": _list(d["omega_hat"].sel(estimator=e).values[::s]),
                           "line": {"color": _COLORS.get(m), "width": 1}, "yaxis": "y"})
        has_sim = "position_m" in d and "time_sim" in d.coords
        if has_sim:
            ts = d["time_sim"].values
            s = _stride(ts.size)
            first = d["estimator"].values[0]
            traces.append({"type": "scatter", "mode": "lines", "name": "fe",
                           "x": _list(ts[::s]),
                           "y": _list(d["excitation_force_N"].sel(estimator=first)
                                      .values[::s] / 1e3),
                           "line": {"color": "#7f7f7f", "width": 1}, "yaxis": "y2"})
            for e in d["estimator"].values:
                m = methods.get(str(e), "")
                traces.append({"type": "scatter", "mode": "lines", "name": f"x {e}",
                               "legendgroup": str(e), "showlegend": False,
                               "x": _list(ts[::s]),
                               "y": _list(d["position_m"].sel(estimator=e).values[::s]),
                               "line": {"color": _COLORS.get(m), "width": 1}, "yaxis": "y3"})
        t0, length = ctx.window_s
        if not (t.size and t0 < float(t[-1])):
            t0 = float(t[0]) if t.size else 0.0
        layout = {"xaxis": {"title": {"text": "time (s)"}, "anchor": "y3" if has_sim else "y",
                            "range": [t0, t0 + length]},
                  "yaxis": {"title": {"text": "ω̂ (rad/s)"},
                            "domain": [0.68, 1.0] if has_sim else [0, 1]}}
        if has_sim:
            layout["yaxis2"] = {"title": {"text": "fe (kN)"}, "domain": [0.36, 0.64]}
            layout["yaxis3"] = {"title": {"text": "x (m)"}, "domain": [0.0, 0.32]}
        combo = d.attrs.get("combination", "")
        plots.append(f"<h3 id='ts-{_anchor(label)}'>{_e(label)}</h3>"
                     + (f"<p class='small'>fe and x: {_e(combo)}.</p>" if combo else "")
                     + _plot(f"plot-ts-{_anchor(label)}", traces, layout, tall=has_sim))
    chosen = ", ".join(ctx.details) or "none"
    note = (f"<p class='small'>Time series are kept for these records: {_e(chosen)}. Choose "
            "others with <code>figure_sea_states = [\"label\", ...]</code> in the "
            "<code>[outputs]</code> table of the study's TOML (by default the first two sea "
            f"states and the two-wave case). The plots open on {ctx.window_s[1]:g} s from "
            f"t = {ctx.window_s[0]:g} s (<code>timeseries_window_s</code>): drag to zoom, "
            "double-click for the whole record, click a legend entry to hide a line.</p>")
    return Section("timeseries", "Time series: ω̂, fe and x", note + "".join(plots))


def _anchor(label: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_" else "-" for ch in str(label))


def _figure_html(key: str, path: str) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return (f"<figure id='fig-{_e(key)}'><img alt='{_e(FIGURE_CAPTIONS.get(key, key))}' "
            f"src='data:image/png;base64,{data}'><figcaption>{_e(Path(path).name)}: "
            f"{_e(FIGURE_CAPTIONS.get(key, ''))}</figcaption></figure>")


def _figures_section(ctx: ReportContext) -> Section | None:
    figs = {k: p for k, p in ctx.figures.items() if k != "summary"}
    if not figs:
        return None
    return Section("figures", "The paper's figures, for this run",
                   "".join(_figure_html(k, p) for k, p in figs.items()))


def _runs_section(ctx: ReportContext) -> Section:
    ds = ctx.ds
    stacked = ds["status"].stack(run=ds["status"].dims)
    items = [f"<li>{_e(' × '.join(str(r) for r in run))}: {_e(st)}</li>"
             for run, st in zip(stacked["run"].values, stacked.values) if st != "ok"]
    if not items:
        body = "<p>Every run finished with status <code>ok</code>.</p>"
    else:
        body = (f"<details><summary>{len(items)} of {stacked.size} runs have no valid numbers "
                "(their metrics are left out of every table and figure)</summary><ul>"
                + "".join(items) + "</ul></details>")
    if ctx.skipped:
        body += (f"<details><summary>{len(ctx.skipped)} records not used</summary><ul>"
                 + "".join(f"<li>{_e(s['record'])}: {_e(s['reason'])}</li>"
                           for s in ctx.skipped) + "</ul></details>")
    return Section("runs", "Runs without valid numbers", body)


def package_versions() -> dict[str, str]:
    """Versions of the installed :data:`SCIENTIFIC_PACKAGES`."""
    import importlib.metadata as md

    out = {}
    for name in SCIENTIFIC_PACKAGES:
        try:
            out[name] = md.version(name)
        except md.PackageNotFoundError:
            pass
    return out


def _provenance_section(ctx: ReportContext) -> Section:
    p = ctx.provenance
    elapsed = p.get("elapsed_s")
    rows = [["item", "value"],
            ["wectune", p.get("wectune_version", "?")],
            ["git commit", p.get("git_commit") or "not a git checkout"],
            ["code sha256", p.get("code_sha256", "?")],
            ["date (UTC)", p.get("date_utc", "?")],
            ["run time", f"{elapsed:.1f} s on {p.get('jobs', '?')} processes"
             if isinstance(elapsed, (int, float)) else "n/a"],
            ["configuration", f"{p.get('configuration_source', '?')} "
                              f"(sha256 {p.get('configuration_sha256', '?')})"],
            ["database", f"{p.get('database', '?')} (sha256 {p.get('database_sha256', '?')})"]]
    rss = p.get("radiation_state_space")
    if isinstance(rss, dict):
        rows.append(["radiation state space", f"order {rss.get('order')}, fit error "
                                              f"{_num(rss.get('fit_error'))}"])
    versions = p.get("python_packages") or package_versions()
    rows.append(["packages", ", ".join(f"{k} {v}" for k, v in sorted(versions.items()))])
    records = p.get("records") or []
    rec_rows = [["label", "spec", "sha256"]] + [
        [r.get("label"), r.get("spec"), str(r.get("sha256", ""))[:16]] for r in records]
    body = (f"<details><summary>wectune {_e(p.get('wectune_version', '?'))}, commit "
            f"{_e((p.get('git_commit') or 'n/a')[:12])}, database sha256 "
            f"{_e(str(p.get('database_sha256', '?'))[:12])}…, {len(records)} records "
            "(click to unfold)</summary>" + _table(rows)
            + (f"<details><summary>the {len(records)} records and their hashes</summary>"
               + _table(rec_rows, 2) + "</details>" if records else "")
            + "<details><summary>the configuration as run</summary><pre>"
            + _e(json.dumps(p.get("configuration", {}), indent=1, default=str))
            + "</pre></details></details>")
    return Section("provenance", "Provenance", body)


#: The report's sections, in order. Each takes the :class:`ReportContext` and returns a
#: :class:`Section` (or None when it has nothing to show); the table of contents follows.
SECTIONS: list[SectionBuilder] = [
    _summary_section,
    _claims_section,
    _seas_section,
    _paper_section,
    _estimates_section,
    _energy_section,
    _pto_section,
    _bound_section,
    _deploy_section,
    _causal_section,
    _timeseries_section,
    _figures_section,
    _runs_section,
    _provenance_section,
]


# ---------------------------------------------------------------------------------------------
# interactive plots


def _list(values) -> dict:
    """A plotly.js typed array (float32, base64): compact and written without a per-number
    loop; NaN is a gap in a line."""
    arr = np.asarray(list(values) if not isinstance(values, np.ndarray) else values,
                     dtype="<f4").ravel()
    return {"dtype": "f4", "bdata": base64.b64encode(arr.tobytes()).decode("ascii")}


def _plot(div_id: str, traces: list[dict], layout: dict, tall: bool = False) -> str:
    layout = {"margin": {"l": 60, "r": 20, "t": 20, "b": 50}, "hovermode": "closest",
              "legend": {"orientation": "h", "y": -0.15}, **layout}
    spec = json.dumps({"id": div_id, "data": traces, "layout": layout}, allow_nan=False)
    spec = spec.replace("</", "<\\/")
    return (f"<div id='{div_id}' class='plot{' tall' if tall else ''}'></div>"
            f"<script type='application/json' class='plot-spec'>{spec}</script>")


def _plotly_js() -> str:
    from plotly.offline import get_plotlyjs

    return get_plotlyjs()


#: plotly.js (4.8 MB) is compiled only after the page has loaded, so that the text, tables
#: and images show at once: it sits in a non-executed script element and runs from there
#: after the load event. Plots are then drawn when they come near the screen (and all before
#: printing); ``wectuneDrawAll()`` loads the library if need be, draws every plot not drawn
#: yet and resolves when all are.
_DRAW = """
(function () {
  var specs = {}, drawn = {}, ready = null;
  document.querySelectorAll('script.plot-spec').forEach(function (el) {
    var spec = JSON.parse(el.textContent);
    specs[spec.id] = spec;
  });
  function library() {
    if (!ready) {
      ready = new Promise(function (resolve) {
        var src = document.getElementById('plotly-js');
        var el = document.createElement('script');
        el.text = src.textContent;
        document.head.appendChild(el);
        resolve(window.Plotly);
      });
    }
    return ready;
  }
  function draw(id) {
    if (!drawn[id]) {
      drawn[id] = library().then(function (Plotly) {
        var s = specs[id];
        return Plotly.newPlot(id, s.data, s.layout, {responsive: true, displaylogo: false});
      });
    }
    return drawn[id];
  }
  window.wectuneDrawAll = function () { return Promise.all(Object.keys(specs).map(draw)); };
  window.addEventListener('beforeprint', window.wectuneDrawAll);
  function start() {
    if (!('IntersectionObserver' in window)) { window.wectuneDrawAll(); return; }
    var io = new IntersectionObserver(function (entries) {
      entries.forEach(function (en) {
        if (en.isIntersecting) { io.unobserve(en.target); draw(en.target.id); }
      });
    }, {rootMargin: '600px'});
    Object.keys(specs).forEach(function (id) { io.observe(document.getElementById(id)); });
  }
  if (document.readyState === 'complete') { start(); }
  else { window.addEventListener('load', function () { setTimeout(start, 0); }); }
})();
"""


# ---------------------------------------------------------------------------------------------
# the document


def render_report(ds: xr.Dataset, claims: list[Claim], figures: dict[str, str],
                  provenance: dict, skipped: list[dict] | None = None,
                  details: dict[str, xr.Dataset] | None = None, two_wave: str = "two-wave",
                  sections: list[SectionBuilder] | None = None,
                  window_s: tuple[float, float] = (600.0, 120.0)) -> str:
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
    details : dict of str to xr.Dataset, optional
        Per record, the time series of its estimates and one simulation (interactive plots).
    two_wave : str
        Label of the two-wave case.
    sections : list of callables, optional
        The sections (default :data:`SECTIONS`).
    window_s : (float, float)
        Start and length (s) of the window the time series open on.
    """
    ctx = ReportContext(ds=ds, claims=claims, figures=figures, provenance=provenance,
                        skipped=list(skipped or []), details=dict(details or {}),
                        two_wave=two_wave, window_s=tuple(window_s))
    built = [s for s in (fn(ctx) for fn in (sections if sections is not None else SECTIONS))
             if s is not None]
    title = report_title(ctx)
    elapsed = provenance.get("elapsed_s")
    elapsed_text = f"{elapsed:.1f} s" if isinstance(elapsed, (int, float)) else "n/a"
    n_sims = int(np.prod([ds.sizes[d] for d in ("record", "estimator", "controller",
                                                 "constraint")]))
    head = (f"<p class='small'>wectune {_e(provenance.get('wectune_version', '?'))}, run on "
            f"{_e(provenance.get('date_utc', '?'))} in <b id='run-time'>{elapsed_text}</b>; "
            f"{ds.sizes['record']} sea states × {ds.sizes['estimator']} estimators × "
            f"{ds.sizes['controller']} controllers × {ds.sizes['constraint']} constraint cases "
            f"= {n_sims} simulations.</p>")
    toc = "<nav><b>Contents</b><ol>" + "".join(
        f"<li><a href='#{_e(s.id)}'>{_e(s.title)}</a></li>" for s in built) + "</ol></nav>"
    body = "\n".join(f"<section><h2 id='{_e(s.id)}'>{_e(s.title)}</h2>{s.body}</section>"
                     for s in built)
    scripts = ""
    if "class='plot-spec'" in body:
        scripts = (f"<script type='text/plain' id='plotly-js'>{_plotly_js()}</script>"
                   f"<script>{_DRAW}</script>")
    return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
            f"<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>{_e(title)}</title><style>{_CSS}</style></head><body>"
            f"<h1>{_e(title)}</h1><p id='origin'>{_ORIGIN[ctx.origin]}</p>{head}{toc}{body}"
            f"{scripts}</body></html>\n")


def write_report(path, ds: xr.Dataset, claims: list[Claim], figures: dict[str, str],
                 provenance: dict, skipped: list[dict] | None = None,
                 details: dict[str, xr.Dataset] | None = None,
                 two_wave: str = "two-wave",
                 window_s: tuple[float, float] = (600.0, 120.0)) -> str:
    """Render and write ``report.html`` atomically; return its path."""
    write_text_atomic(path, render_report(ds, claims, figures, provenance, skipped, details,
                                          two_wave, window_s=window_s))
    return str(path)


__all__ = ["SECTIONS", "ReportContext", "Section", "render_report", "write_report",
           "package_versions", "KEY_METRICS"]
