"""The study's figures, mirroring the reference study's (PNG, every axis labelled with units).

Figures are drawn with matplotlib's object API on the Agg canvas (no pyplot global state, no
display needed) and written atomically. Each function takes plain data — the study dataset,
the per-record spectra and the per-record detail (estimate and simulation time series) — and
returns the path it wrote, or None when the study holds nothing to draw.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from wectune.io import atomic_path

LAYOUT = "tight"
#: Above this many records, bars become markers (a bar a few pixels wide says nothing) and
#: legends of records become colour bars.
MANY_RECORDS = 12
_STYLES = {"ekf": dict(color="tab:blue", ls="--"), "fll": dict(color="tab:red", ls="-"),
           "hht": dict(color="black", ls="-."), "constant": dict(color="tab:green", ls=":")}


def _figure(nrows=1, ncols=1, size=(8.0, 4.5), **kw):
    fig = Figure(figsize=size, layout=LAYOUT)
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, axes


def _save(fig: Figure, path: Path) -> str:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    return str(path)


def _method(ds: xr.Dataset, est: str) -> str:
    if "estimator_method" in ds.coords:
        return str(ds["estimator_method"].sel(estimator=est).values)
    return str(est).lower()


def _style(ds: xr.Dataset, est: str) -> dict:
    return dict(_STYLES.get(_method(ds, est), {}))


# ---------------------------------------------------------------------------------------------
# spectra


def spectra_figure(spectra: dict[str, xr.Dataset], variable: str, path: Path,
                   exclude: tuple[str, ...] = ()) -> str | None:
    """Wave (``wave_spectrum``) or force (``force_spectrum``) spectra of the sea states."""
    items = [(k, v) for k, v in spectra.items() if k not in exclude and variable in v]
    if not items:
        return None
    many = len(items) > MANY_RECORDS
    fig, ax = _figure()
    ax = ax[0, 0]
    # many records: colours in record order and a colour bar instead of a legend that would
    # cover the plot (the records' names are in the tables)
    cmap = matplotlib.colormaps["viridis"]
    for i, (label, sp) in enumerate(items):
        ax.plot(sp["omega"].values, sp[variable].values, label=label, lw=0.8 if many else 1.5,
                **({"color": cmap(i / max(len(items) - 1, 1))} if many else {}))
    units = items[0][1][variable].attrs.get("units", "")
    what = "wave elevation" if variable == "wave_spectrum" else "excitation force"
    ax.set_xlabel("ω (rad/s)")
    ax.set_ylabel(f"S(ω) ({units})")
    ax.set_title(f"Spectral density of the {what}")
    ax.set_xlim(0.0, 2.5)
    if many:
        sm = matplotlib.cm.ScalarMappable(cmap=cmap, norm=matplotlib.colors.Normalize(
            1, len(items)))
        fig.colorbar(sm, ax=ax, label=f"record, in order ({items[0][0]} … {items[-1][0]})")
    else:
        ax.legend(ncol=2, fontsize="small")
    ax.grid(alpha=0.3)
    return _save(fig, path)


# ---------------------------------------------------------------------------------------------
# estimates and Hilbert spectrum


def _plot_estimates(ax, ds: xr.Dataset, detail: xr.Dataset, methods: tuple[str, ...]) -> None:
    t = detail["time"].values
    for est in detail["estimator"].values:
        if _method(ds, str(est)) not in methods:
            continue
        ax.plot(t, detail["omega_hat"].sel(estimator=est).values, lw=0.9, label=str(est),
                **_style(ds, str(est)))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("estimated ω (rad/s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")


def _plot_hilbert(fig, ax, detail: xr.Dataset) -> bool:
    if "hht_omega" not in detail or "hht_amplitude" not in detail:
        ax.set_visible(False)
        return False
    t = detail["time"].values
    w = detail["hht_omega"].values
    a = detail["hht_amplitude"].values
    order = np.argsort(a)  # strongest points drawn last, on top
    sc = ax.scatter(t[order], w[order], c=a[order], s=2, cmap="viridis", rasterized=True)
    fig.colorbar(sc, ax=ax, label=f"IMF amplitude ({detail['hht_amplitude'].attrs.get('units', 'N')})")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("instantaneous ω (rad/s)")
    ax.set_title("Hilbert spectrum of the dominant IMF")
    ax.grid(alpha=0.3)
    return True


def two_wave_figure(ds: xr.Dataset, detail: xr.Dataset | None, path: Path) -> str | None:
    """Two-wave case: EKF and FLL estimates (left) and the Hilbert spectrum (right)."""
    if detail is None:
        return None
    fig, axes = _figure(1, 2, size=(11.0, 4.2))
    _plot_estimates(axes[0, 0], ds, detail, ("ekf", "fll"))
    axes[0, 0].set_title("EKF and FLL estimates, ζ = 2cos(2πt/6) + cos(2πt/8)")
    _plot_hilbert(fig, axes[0, 1], detail)
    return _save(fig, path)


def estimates_figure(ds: xr.Dataset, details: dict[str, xr.Dataset], path: Path) -> str | None:
    """Chosen sea states: EKF, FLL, HHT estimates (top), Hilbert spectrum of the dominant IMF
    (bottom), one column per sea state."""
    labels = [s for s in details]
    if not labels:
        return None
    fig, axes = _figure(2, len(labels), size=(5.5 * len(labels), 7.0))
    for j, label in enumerate(labels):
        _plot_estimates(axes[0, j], ds, details[label], ("ekf", "fll", "hht"))
        axes[0, j].set_title(f"{label}: estimated frequency")
        _plot_hilbert(fig, axes[1, j], details[label])
    return _save(fig, path)


# ---------------------------------------------------------------------------------------------
# performance bar charts


def _ok(ds: xr.Dataset, name: str, **sel) -> xr.DataArray:
    """A metric with non-ok runs masked (NaN), so a failed run never plots as a number."""
    return ds[name].sel(**sel).where(ds["status"].sel(**sel) == "ok")


def _width_in(n_records: int, base_in: float = 8.0) -> float:
    """Figure width (inches) that leaves each record label about 0.22 in (16 pt)."""
    return float(min(max(base_in, 0.22 * n_records + 1.5), 16.0))


def _record_ticks(ax, seas: list[str]) -> None:
    """Record labels on the x axis, turned and shrunk as their number grows, so that 50
    labels stay apart (long labels are cut at 28 characters; the full names are in the
    tables)."""
    x = np.arange(len(seas))
    labels = [s if len(s) <= 28 else s[:27] + "…" for s in seas]
    n = len(seas)
    if n <= 6:
        ax.set_xticks(x, labels)
    elif n <= MANY_RECORDS:
        ax.set_xticks(x, labels, rotation=30, ha="right", fontsize="small")
    else:
        ax.set_xticks(x, labels, rotation=90, fontsize=6.5)
    ax.set_xlim(-0.6, n - 0.4)


def _bars(ax, ds: xr.Dataset, name: str, seas: list[str], ylabel: str, **sel) -> None:
    ests = [str(e) for e in ds["estimator"].values]
    width = 0.8 / max(len(ests), 1)
    x = np.arange(len(seas))
    many = len(seas) > MANY_RECORDS
    for i, est in enumerate(ests):
        vals = _ok(ds, name, estimator=est, **sel).sel(record=seas).values
        style = _style(ds, est)
        if many:
            ax.plot(x, vals, marker="o", ms=3.5, lw=0.6, alpha=0.85, label=est,
                    color=style.get("color"), ls=style.get("ls", "-"))
        else:
            ax.bar(x + (i - (len(ests) - 1) / 2) * width, vals, width, label=est,
                   color=style.get("color"))
    _record_ticks(ax, seas)
    ax.set_xlabel("sea state")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize="small")


def _constraint_title(ds: xr.Dataset, constraint: str) -> str:
    fmax = float(ds["fmax_N"].sel(constraint=constraint)) if "fmax_N" in ds.coords else np.nan
    return "unconstrained" if not np.isfinite(fmax) else f"|f| ≤ {fmax / 1e3:.0f} kN"


def cwr_pc_figure(ds: xr.Dataset, seas: list[str], constraint: str, path: Path) -> str | None:
    """CWR under passive control per estimator and sea state."""
    if "passive" not in ds["controller"].values or not seas:
        return None
    fig, ax = _figure(size=(_width_in(len(seas)), 4.5))
    _bars(ax[0, 0], ds, "cwr", seas, "CWR (–)", controller="passive", constraint=constraint)
    ax[0, 0].set_title(f"Capture width ratio, passive control ({_constraint_title(ds, constraint)})")
    return _save(fig, path)


def pc_rating_figure(ds: xr.Dataset, seas: list[str], constraint: str,
                     path: Path) -> str | None:
    """Passive control: PTO rating (peak-to-average power) and maximum PTO force."""
    if "passive" not in ds["controller"].values or not seas:
        return None
    fig, axes = _figure(2, 1, size=(_width_in(len(seas)), 7.5))
    sel = dict(controller="passive", constraint=constraint)
    _bars(axes[0, 0], ds, "p2a", seas, "peak-to-average power (–)", **sel)
    axes[0, 0].set_title(f"(a) PTO rating, passive control ({_constraint_title(ds, constraint)})")
    scaled = ds.copy()
    scaled["max_force_kN"] = ds["max_force_N"] / 1e3
    _bars(axes[1, 0], scaled, "max_force_kN", seas, "maximum PTO force (kN)", **sel)
    axes[1, 0].set_title("(b) Maximum PTO force")
    return _save(fig, path)


def cwr_rc_figure(ds: xr.Dataset, seas: list[str], constraints: list[str],
                  path: Path) -> str | None:
    """CWR under reactive control, one panel per constraint case."""
    if "reactive" not in ds["controller"].values or not seas or not constraints:
        return None
    fig, axes = _figure(len(constraints), 1, size=(_width_in(len(seas)),
                                                    (3.6 if len(seas) <= 6 else 4.2)
                                                    * len(constraints)))
    for i, k in enumerate(constraints):
        _bars(axes[i, 0], ds, "cwr", seas, "CWR (–)", controller="reactive", constraint=k)
        axes[i, 0].set_title(f"({chr(97 + i)}) CWR, reactive control, {_constraint_title(ds, k)}")
    return _save(fig, path)


def rc_rating_figure(ds: xr.Dataset, seas: list[str], constraints: list[str],
                     path: Path) -> str | None:
    """Reactive control: PTO rating (top) and reactive-to-absorbed power ratio against CWR
    (bottom), one column per constraint case."""
    if "reactive" not in ds["controller"].values or not seas or not constraints:
        return None
    wide = len(seas) > MANY_RECORDS
    fig, axes = _figure(2 * len(constraints) if wide else 2, 1 if wide else len(constraints),
                        size=((_width_in(len(seas)), 3.8 * 2 * len(constraints)) if wide
                              else (6.0 * len(constraints), 7.0)))
    if wide:  # one column: the rating panels need the page's width for their labels
        axes = axes.reshape(len(constraints), 2).T
    for j, k in enumerate(constraints):
        sel = dict(controller="reactive", constraint=k)
        _bars(axes[0, j], ds, "p2a", seas, "peak-to-average power (–)", **sel)
        axes[0, j].set_title(f"({chr(97 + j)}) PTO rating, {_constraint_title(ds, k)}")
        ax = axes[1, j]
        for est in ds["estimator"].values:
            cwr = _ok(ds, "cwr", estimator=est, **sel).sel(record=seas).values
            ratio = _ok(ds, "reactive_ratio", estimator=est, **sel).sel(record=seas).values
            style = _style(ds, str(est))
            ax.plot(cwr, 100 * ratio, marker="o", ls="none", color=style.get("color"),
                    label=str(est))
        ax.set_xlabel("CWR (–)")
        ax.set_ylabel("reactive / absorbed power (%)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize="small")
    return _save(fig, path)


# ---------------------------------------------------------------------------------------------
# time series


def timeseries_figure(ds: xr.Dataset, details: dict[str, xr.Dataset],
                      window_s: tuple[float, float], path: Path) -> str | None:
    """fe, x and fp over a window for the constrained reactive runs of the chosen sea states."""
    labels = [s for s, d in details.items() if "position_m" in d]
    if not labels:
        return None
    fig, axes = _figure(3, len(labels), size=(5.5 * len(labels), 8.0), sharex="col")
    rows = (("excitation_force_N", 1e3, "fe (kN)"), ("position_m", 1.0, "x (m)"),
            ("pto_force_N", 1e3, "fp (kN)"))
    t0, length = window_s
    for j, label in enumerate(labels):
        d = details[label]
        t = d["time_sim"].values
        keep = (t >= t0) & (t <= t0 + length)
        if not keep.any():
            keep = t <= t[0] + length
        _estimator_column(axes[:, j], ds, d, label, rows, keep, lw=0.9)
    return _save(fig, path)


def energy_figure(ds: xr.Dataset, details: dict[str, xr.Dataset], path: Path) -> str | None:
    """Cumulative absorbed (top) and reactive (bottom) energy over the record."""
    labels = [s for s, d in details.items() if "energy_absorbed_cum_J" in d]
    if not labels:
        return None
    fig, axes = _figure(2, len(labels), size=(5.5 * len(labels), 6.5), sharex="col")
    rows = (("energy_absorbed_cum_J", 1e6, "absorbed energy (MJ)"),
            ("energy_reactive_cum_J", 1e6, "reactive energy (MJ)"))
    for j, label in enumerate(labels):
        d = details[label]
        _estimator_column(axes[:, j], ds, d, label, rows, slice(None), lw=1.0)
    return _save(fig, path)


def bound_figure(ds: xr.Dataset, seas: list[str], path: Path) -> str | None:
    """Each method's mean power as a fraction of the constrained optimum, per sea state: one
    panel per controller × constraint, for the first bound set."""
    if "fraction_of_bound" not in ds or not seas:
        return None
    bset = str(ds["bound_set"].values[0])
    panels = [(str(c), str(k)) for c in ds["controller"].values for k in ds["constraint"].values]
    fig, axes = _figure(len(panels), 1, size=(_width_in(len(seas)),
                                              (3.2 if len(seas) <= 6 else 4.0) * len(panels)))
    for ax, (c, k) in zip(axes[:, 0], panels):
        ests = [str(e) for e in ds["estimator"].values]
        width = 0.8 / max(len(ests), 1)
        x = np.arange(len(seas))
        for i, est in enumerate(ests):
            sel = dict(estimator=est, controller=c, constraint=k)
            vals = (ds["fraction_of_bound"].sel(bound_set=bset, **sel)
                    .where(ds["status"].sel(**sel) == "ok").sel(record=seas).values)
            if len(seas) > MANY_RECORDS:
                ax.plot(x, vals, marker="o", ms=3.5, lw=0.6, label=est,
                        color=_style(ds, est).get("color"))
            else:
                ax.bar(x + (i - (len(ests) - 1) / 2) * width, vals, width, label=est,
                       color=_style(ds, est).get("color"))
        ax.axhline(1.0, color="k", lw=0.8)
        _record_ticks(ax, seas)
        ax.set_ylabel("P̄ / P̄ optimum (–)")
        limit = "2 Fmax" if c == "reactive" else "Fmax"
        ax.set_title(f"{c} control, {_constraint_title(ds, k)}: optimum with |fp| ≤ {limit}"
                     + (" and the stroke limit" if bset == "force+stroke" else ""),
                     fontsize="medium")
        ax.grid(alpha=0.3, axis="y")
    axes[0, 0].legend(fontsize="small", ncol=2)
    return _save(fig, path)


def _estimator_column(axes, ds: xr.Dataset, d: xr.Dataset, label: str, rows, keep,
                      lw: float) -> None:
    """One sea state's column of time-series panels: one line per estimator in each row
    (variable, divisor to the plotted unit, y label), samples ``keep`` of the record."""
    t = d["time_sim"].values
    for ax, (name, scale, ylabel) in zip(axes, rows):
        for est in d["estimator"].values:
            ax.plot(t[keep], d[name].sel(estimator=est).values[keep] / scale, lw=lw,
                    label=str(est), **_style(ds, str(est)))
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    axes[0].set_title(f"{label}: {d.attrs.get('combination', '')}")
    axes[0].legend(fontsize="small")
    axes[-1].set_xlabel("time (s)")


def summary_figure(ds: xr.Dataset, two_wave: str, path: Path) -> str | None:
    """The answer in one figure: the energy gain of HHT tuning over EKF and FLL tuning, per
    controller (constrained case), each sea state a dot and the mean a bar, beside the
    paper's average gains."""
    from wectune.study.claims import _View

    view = _View(ds, two_wave)
    if None in [view.est(m) for m in ("hht", "ekf", "fll")] or not view.seas:
        return None
    k = view.constrained or view.unconstrained
    controllers = [str(c) for c in ds["controller"].values]
    paper = {("passive", "ekf"): 1.16, ("passive", "fll"): 1.16,
             ("reactive", "ekf"): 1.13, ("reactive", "fll"): 1.23}
    fig, ax = _figure(size=(8.0, 3.6))
    ax = ax[0, 0]
    ticks, names = [], []
    for i, c in enumerate(controllers):
        for j, over in enumerate(("ekf", "fll")):
            g, _ = view.gains(c, k, over)
            xpos = 3 * i + j
            vals = np.array(list(g.values()))
            color = _STYLES[over]["color"]
            if vals.size:
                ax.bar(xpos, vals.mean(), 0.7, color=color, alpha=0.35,
                       label=f"over {over.upper()}: mean of this run" if i == 0 else None)
                ax.plot(np.full(vals.size, xpos), vals, "o", ms=3, color=color)
            if (c, over) in paper:
                ax.plot([xpos - 0.35, xpos + 0.35], [paper[(c, over)]] * 2, color="k",
                        lw=2, label="paper's average" if i == 0 and j == 0 else None)
            ticks.append(xpos)
            names.append(f"{c}\nHHT / {over.upper()}")
    ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
    lo, hi = ax.get_ylim()
    ax.set_ylim(min(0.9, lo if lo > 0 else 0.9), max(hi, 1.3))  # the gains, not the zero
    ax.set_xticks(ticks, names, fontsize="small")
    ax.set_ylabel("energy gain E_HHT / E_other (–)")
    ax.set_title(f"Energy of HHT tuning over EKF / FLL tuning, {_constraint_title(ds, k)}; "
                 "dots: sea states", fontsize="medium")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize="small", loc="upper left")
    return _save(fig, path)


FIGURE_FILES = {
    "summary": "fig00_summary_gain.png",
    "wave_spectra": "fig01_wave_spectra.png",
    "force_spectra": "fig02_force_spectra.png",
    "two_wave": "fig03_two_wave_estimates.png",
    "estimates": "fig04_estimates_hilbert.png",
    "cwr_pc": "fig05_cwr_pc.png",
    "pc_rating": "fig06_pc_rating_max_force.png",
    "cwr_rc": "fig07_cwr_rc.png",
    "rc_rating": "fig08_rc_rating_reactive_ratio.png",
    "timeseries": "fig09_timeseries_fe_x_fp.png",
    "energy": "fig10_cumulative_energy.png",
    "bound": "fig11_fraction_of_bound.png",
}

FIGURE_CAPTIONS = {
    "summary": "Energy absorbed with HHT tuning over that with EKF or FLL tuning: bars the "
               "mean over the sea states, dots each sea state, black lines the paper's "
               "averages (×1.16 for passive control; ×1.13 and ×1.23 for constrained reactive "
               "control).",
    "wave_spectra": "Wave spectra of the sea states (Welch; the two-wave case, two lines, is "
                    "left out).",
    "force_spectra": "Excitation force spectra |He(ω)|² S(ω) of the sea states.",
    "two_wave": "Two-wave case: frequency estimated by the EKF and FLL (left) and the Hilbert "
                "spectrum of the dominant IMF (right).",
    "estimates": "Frequency estimated by the EKF, FLL and HHT (top) and the Hilbert spectrum "
                 "of the dominant IMF (bottom).",
    "cwr_pc": "CWR under passive control tuned at the estimated frequencies.",
    "pc_rating": "Passive control: (a) peak-to-average power ratio, (b) maximum PTO force.",
    "cwr_rc": "CWR under reactive control, unconstrained and constrained.",
    "rc_rating": "Reactive control: peak-to-average power ratio (top) and ratio of reactive "
                 "to absorbed power against CWR (bottom).",
    "timeseries": "Time series of the excitation force, position and PTO force, constrained "
                  "reactive control.",
    "energy": "Cumulative absorbed energy (top) and reactive energy (bottom) over the record, "
              "constrained reactive control.",
    "bound": "Mean absorbed power of each method as a fraction of the constrained optimum "
             "(the most any PTO force within the limits absorbs on the record), per sea state; "
             "passive control is compared with |fp| ≤ Fmax, reactive control with "
             "|fp| ≤ 2 Fmax (each of its two terms is saturated at Fmax). Above 1 (unconstrained "
             "runs only): the band-limited, periodic optimum does not bound a run from rest "
             "that swings far beyond the draught.",
}


def make_figures(ds: xr.Dataset, spectra: dict[str, xr.Dataset],
                 details: dict[str, xr.Dataset], folder: Path, *, two_wave: str,
                 window_s: tuple[float, float], executor=None) -> dict[str, str]:
    """Draw every figure the study's data allow; return {figure key: path}.

    Parameters
    ----------
    ds : xr.Dataset
        The study dataset.
    spectra : dict of str to xr.Dataset
        Per sea state: ``wave_spectrum`` and ``force_spectrum`` over ``omega``.
    details : dict of str to xr.Dataset
        Per chosen sea state (and the two-wave case): estimate and simulation time series.
    folder : Path
        Where the PNG files go.
    two_wave : str
        Label of the two-wave case.
    window_s : (float, float)
        Start and length of the time-series window, s.
    executor : concurrent.futures.Executor, optional
        Draw the figures in parallel on it (each figure is independent).
    """
    from wectune.study.claims import _View

    folder = Path(folder)
    if not spectra and "wave_spectrum" in ds:
        spectra = {str(s): ds[["wave_spectrum", "force_spectrum"]].sel(record=s)
                   for s in ds["record"].values}
    view = _View(ds, two_wave)
    seas = view.seas or [str(s) for s in ds["record"].values]
    constrained = view.constrained or view.unconstrained or str(ds["constraint"].values[0])
    rc_cases = [k for k in (view.unconstrained, view.constrained) if k is not None]
    chosen = {k: v for k, v in details.items() if k != two_wave}
    f = {k: folder / v for k, v in FIGURE_FILES.items()}
    # The two-wave case is two spectral lines whose Welch peaks dwarf every sea state's
    # density: the spectra figures show the sea states (as the paper's do) when there are any.
    lines = (two_wave,) if any(k != two_wave for k in spectra) else ()
    jobs = {
        "summary": (summary_figure, ds, two_wave, f["summary"]),
        "wave_spectra": (spectra_figure, spectra, "wave_spectrum", f["wave_spectra"], lines),
        "force_spectra": (spectra_figure, spectra, "force_spectrum", f["force_spectra"], lines),
        "two_wave": (two_wave_figure, ds, details.get(two_wave), f["two_wave"]),
        "estimates": (estimates_figure, ds, chosen, f["estimates"]),
        "cwr_pc": (cwr_pc_figure, ds, seas, constrained, f["cwr_pc"]),
        "pc_rating": (pc_rating_figure, ds, seas, constrained, f["pc_rating"]),
        "cwr_rc": (cwr_rc_figure, ds, seas, rc_cases, f["cwr_rc"]),
        "rc_rating": (rc_rating_figure, ds, seas, rc_cases, f["rc_rating"]),
        "timeseries": (timeseries_figure, ds, chosen, window_s, f["timeseries"]),
        "energy": (energy_figure, ds, chosen, f["energy"]),
        "bound": (bound_figure, ds, seas, f["bound"]),
    }
    if executor is None:
        out = {k: fn(*args) for k, (fn, *args) in jobs.items()}
    else:
        futures = {k: executor.submit(fn, *args) for k, (fn, *args) in jobs.items()}
        out = {k: fut.result() for k, fut in futures.items()}
    return {k: v for k, v in out.items() if v is not None}
