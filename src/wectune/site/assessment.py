"""Site assessment from a sweep store: how much energy each controller would produce at the
site, in which sea states, at what PTO rating.

For every estimator × controller × constraint of a sweep group, in the manner of IEC TS
62600-100 (power performance assessment of a WEC in a given sea):

- the **occurrence matrix**: records per bin of significant wave height Hm0 × energy period
  Te (bin edges configurable; default 0.5 m × 1 s from 0 up to the largest record);
- the **power matrix**: mean absorbed power in each bin, and the **capture-length matrix**:
  mean of the records' capture length P / J in each bin (J: the record's wave power per metre
  of crest). Convention: a bin's value is the arithmetic mean over the records in it
  (NaN/``null`` where a bin holds none); IEC 62600-100 also allows fitted or median values,
  not used here;
- the **mean power**: the mean of the per-record mean powers (each record weighs one sample of
  the site's sea states; it equals the occurrence-weighted sum of the power matrix);
- the **mean annual energy production**: AEP = mean power × 8766 h (a year of 365.25 days),
  valid when the records are a representative sample of the year's sea states. How well they
  cover the year is reported beside it (:func:`coverage`): the hours of record, the fraction
  of a year they make, the calendar months they fall in (from the records' start times) and
  the span from the first start to the last end. A sample that misses months (seasons) is
  said so in ``notes``: its AEP is then the AEP of a year of the sampled seasons;
- **PTO rating percentiles**: P50, P90, P99 over the records of the per-record largest
  |PTO force| (``max_force_N``) and largest |instantaneous PTO power| (``max_power_W``);
  numpy's default (linear) percentile interpolation.

Records: those whose reading succeeded (``record_status == "ok"``) with finite Hm0, Te and
J. A combination's matrices and means use the records whose run has status ``ok`` (a
diverged run has no valid power: counted in ``n_runs_not_ok``, left out).

The statistics are read by name from the store (the per-record dataset's own values, never
recomputed): Hm0 from ``Hm0_m`` (or ``Hs_m``), Te from ``Te_s`` (or ``2π / omega_e``: the
energy frequency m0/m-1 is the same statistic in rad/s), J from ``wave_power_W_per_m``.
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from wectune.errors import ConfigError, DataError

#: Hours in a year of 365.25 days.
HOURS_PER_YEAR = 8766.0
#: Default bin widths: Hm0 in m, Te in s (IEC TS 62600-100's usual 0.5 m × 1 s).
DEFAULT_HM0_BIN_M = 0.5
DEFAULT_TE_BIN_S = 1.0
#: Percentiles of the PTO rating.
RATING_PERCENTILES = (50, 90, 99)
#: Names of the statistics in the per-record dataset, in order of preference.
HM0_NAMES = ("Hm0_m", "Hs_m")
TE_NAMES = ("Te_s",)
OMEGA_E_NAMES = ("omega_e",)
J_NAMES = ("wave_power_W_per_m",)
#: Variables read from the store.
RUN_VARS = ("mean_power_W", "max_force_N", "max_power_W", "status")
RECORD_VARS_READ = ("record_status", "record_duration_s", "record_source")


@dataclass
class SiteRecords:
    """The per-record values a site assessment needs (records along axis 0).

    Attributes
    ----------
    hm0_m, te_s, j_W_per_m, duration_s : ndarray (n,)
        Significant wave height, energy period, wave power per metre of crest, duration.
    start_time : ndarray (n,) of datetime64
        UTC starts (NaT where unknown).
    estimators, controllers, constraints : list of str
    mean_power_W, max_force_N, max_power_W : ndarray (n, e, c, k)
    run_ok : ndarray (n, e, c, k) of bool
        Whether each run's status is ``ok``.
    n_failed : int
        Records whose reading or computation failed (not assessed).
    n_no_statistics : int
        Records left out because Hm0, Te or J is not finite.
    hm0_name, te_name : str
        Where Hm0 and Te were read from.
    """

    hm0_m: np.ndarray
    te_s: np.ndarray
    j_W_per_m: np.ndarray
    duration_s: np.ndarray
    start_time: np.ndarray
    estimators: list
    controllers: list
    constraints: list
    mean_power_W: np.ndarray
    max_force_N: np.ndarray
    max_power_W: np.ndarray
    run_ok: np.ndarray
    n_failed: int
    n_no_statistics: int
    hm0_name: str
    te_name: str


def _text(values) -> np.ndarray:
    """Strings of any numpy string dtype (zarr gives StringDType) as an object array."""
    values = np.asarray(values)
    return np.array(values.astype(object), dtype=object)


def _first(ds, names: Sequence[str], what: str):
    for name in names:
        if name in ds.variables:
            return name
    raise DataError(f"the sweep group has no {what} ({' or '.join(names)})")


def read_site_records(store: str | os.PathLike, group: str | None = None) -> tuple[SiteRecords, dict]:
    """The records of a sweep group, read by name (only the variables the assessment uses).

    Returns
    -------
    SiteRecords, dict
        The records and the group's description (``group``, ``config_hash``,
        ``parameters``).
    """
    import xarray as xr

    from wectune.study.sweep_store import SweepStore

    st = SweepStore(store, create=False, read_only=True)
    grp = st.find(group)
    full = xr.open_zarr(st.path, group=grp.name, consolidated=True, chunks=None,
                        zarr_format=3)
    hm0_name = _first(full, HM0_NAMES, "significant wave height")
    te_name = next((n for n in TE_NAMES if n in full.variables), None) or \
        _first(full, OMEGA_E_NAMES, "energy period")
    j_name = _first(full, J_NAMES, "wave power")
    missing = [v for v in RUN_VARS if v not in full.variables]
    names = [hm0_name, te_name, j_name, *RECORD_VARS_READ, *RUN_VARS, "start_time"]
    info = {"group": grp.name, "config_hash": grp.config_hash,
            "parameters": grp.parameters}
    if missing or full.sizes.get("record", 0) == 0:
        n = full.sizes.get("record", 0)
        if missing and n and (np.asarray(full["record_status"].values) == "ok").any():
            raise DataError(f"{store}: group {grp.name} has no {', '.join(missing)}")
        raise DataError(f"{store}: group {grp.name} holds no successful record: nothing to "
                        "assess")
    ds = full[[n for n in names if n in full.variables]].load()
    ok = _text(ds["record_status"].values) == "ok"
    hm0 = ds[hm0_name].values.astype(float)
    te = ds[te_name].values.astype(float)
    if te_name in OMEGA_E_NAMES:
        with np.errstate(divide="ignore", invalid="ignore"):
            te = 2.0 * math.pi / te
    j = ds[j_name].values.astype(float)
    stats_ok = np.isfinite(hm0) & np.isfinite(te) & np.isfinite(j) & (j > 0)
    keep = ok & stats_ok
    dims = ("record", "estimator", "controller", "constraint")
    run = {v: ds[v].transpose(*dims).values[keep] for v in RUN_VARS}
    recs = SiteRecords(
        hm0_m=hm0[keep], te_s=te[keep], j_W_per_m=j[keep],
        duration_s=ds["record_duration_s"].values.astype(float)[keep],
        start_time=ds["start_time"].values[keep] if "start_time" in ds.variables
        else np.full(int(keep.sum()), np.datetime64("NaT"), "datetime64[ns]"),
        estimators=[str(v) for v in ds["estimator"].values],
        controllers=[str(v) for v in ds["controller"].values],
        constraints=[str(v) for v in ds["constraint"].values],
        mean_power_W=run["mean_power_W"].astype(float),
        max_force_N=run["max_force_N"].astype(float),
        max_power_W=run["max_power_W"].astype(float),
        run_ok=_text(run["status"]) == "ok",
        n_failed=int((~ok).sum()), n_no_statistics=int((ok & ~stats_ok).sum()),
        hm0_name=hm0_name,
        te_name=te_name if te_name in TE_NAMES else f"2π/{te_name}")
    return recs, info


def bin_edges(values: np.ndarray, width: float, what: str) -> np.ndarray:
    """Edges from 0 in steps of ``width`` up to the first edge above every value."""
    if not (math.isfinite(width) and width > 0):
        raise ConfigError(f"{what} bin width must be positive and finite, got {width!r}")
    top = float(np.max(values)) if values.size else width
    n = max(1, int(math.floor(top / width)) + 1)
    if n > 10_000:
        raise ConfigError(f"{what} bins of {width} up to {top:.3g}: {n} bins, too many")
    return np.round(np.arange(n + 1) * width, 12)


def check_edges(edges: Sequence[float], what: str) -> np.ndarray:
    """User bin edges: at least two, finite, strictly increasing."""
    e = np.asarray(edges, dtype=float)
    if e.ndim != 1 or e.size < 2 or not np.all(np.isfinite(e)) or np.any(np.diff(e) <= 0):
        raise ConfigError(f"{what} bin edges must be at least two finite, increasing numbers, "
                          f"got {list(edges)!r}")
    return e


def bin_index(values: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Bin of each value (``[lo, hi)``, the last bin closed), -1 outside the edges."""
    i = np.searchsorted(edges, values, side="right") - 1
    i[values == edges[-1]] = edges.size - 2
    i[(values < edges[0]) | (values > edges[-1]) | ~np.isfinite(values)] = -1
    return i


def _binned_mean(ih: np.ndarray, it: np.ndarray, values: np.ndarray, shape) -> tuple:
    """Mean of ``values`` per bin (NaN where empty) and the counts."""
    flat = ih * shape[1] + it
    n = np.bincount(flat, minlength=shape[0] * shape[1]).reshape(shape)
    s = np.bincount(flat, weights=values, minlength=shape[0] * shape[1]).reshape(shape)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(n > 0, s / np.maximum(n, 1), np.nan)
    return mean, n


def coverage(start_time: np.ndarray, duration_s: np.ndarray) -> dict:
    """How the records cover the year.

    ``record_hours``: the sum of the records' durations, h (overlaps of records with known
    start times counted once); ``fraction_of_year``: that over 8766 h; ``months``: records
    per calendar month (1–12) by start time; ``n_unknown_start``: records without a start
    time; ``first_start``, ``last_end``: the span (ISO 8601, UTC).
    """
    st = np.asarray(start_time).astype("datetime64[ns]")
    known = ~np.isnat(st)
    d = np.asarray(duration_s, dtype=float)
    d = np.where(np.isfinite(d) & (d > 0), d, 0.0)
    hours = float(d[~known].sum()) / 3600.0
    months = {m: 0 for m in range(1, 13)}
    first = last = None
    if known.any():
        s = st[known].astype("int64") / 1e9
        e = s + d[known]
        order = np.argsort(s, kind="stable")
        s, e = s[order], e[order]
        # the union of the intervals [s, e): a new run starts where no earlier one reaches
        reach = np.maximum.accumulate(e)
        new = np.concatenate(([True], s[1:] > reach[:-1]))
        runs = np.flatnonzero(new)
        hours += float(np.sum(np.maximum.reduceat(e, runs) - s[runs])) / 3600.0
        month_numbers = st[known].astype("datetime64[M]").astype(np.int64) % 12 + 1
        for m, c in zip(*np.unique(month_numbers, return_counts=True)):
            months[int(m)] = int(c)
        first = str(np.datetime_as_string(st[known].min(), unit="s")) + "Z"
        last = str(np.datetime_as_string(np.datetime64(int(round(float(e.max()))), "s"),
                                         unit="s")) + "Z"
    return {"record_hours": hours, "fraction_of_year": hours / HOURS_PER_YEAR,
            "months": months, "n_months_covered": sum(1 for c in months.values() if c),
            "n_unknown_start": int((~known).sum()), "first_start": first, "last_end": last}


def _percentiles(values: np.ndarray) -> dict:
    v = values[np.isfinite(values)]
    return {f"P{p}": (float(np.percentile(v, p)) if v.size else math.nan)
            for p in RATING_PERCENTILES}


def assess(recs: SiteRecords, *, hm0_edges_m: Sequence[float] | None = None,
           te_edges_s: Sequence[float] | None = None,
           hm0_bin_m: float = DEFAULT_HM0_BIN_M, te_bin_s: float = DEFAULT_TE_BIN_S) -> dict:
    """The site assessment of ``recs`` (see the module docstring).

    Parameters
    ----------
    recs : SiteRecords
    hm0_edges_m, te_edges_s : sequence of float, optional
        Bin edges, m and s (default: from 0 in steps of ``hm0_bin_m`` / ``te_bin_s`` up to
        the largest record). Records outside the edges are counted in ``n_outside_bins``
        and left out of the matrices but not of the means.
    hm0_bin_m, te_bin_s : float
        Bin widths when the edges are not given, m and s.

    Returns
    -------
    dict
        ``n_records`` (records assessed), ``n_failed``, ``n_no_statistics``,
        ``n_outside_bins``, ``hm0_edges_m``, ``te_edges_s``, ``occurrence`` (counts, Hm0 rows
        × Te columns), ``coverage``, ``conventions`` and ``combinations``: one dict per
        estimator × controller × constraint with ``estimator``, ``controller``,
        ``constraint``, ``n_runs_ok``, ``n_runs_not_ok``, ``mean_power_W``,
        ``annual_energy_MWh``, ``mean_capture_length_m``, ``occurrence`` (its valid runs per
        bin), ``power_matrix_W``, ``capture_length_matrix_m``, ``hm0_edges_m``,
        ``te_edges_s``, ``rating`` (``max_force_N`` and ``max_power_W`` percentiles).
    """
    he = check_edges(hm0_edges_m, "Hm0") if hm0_edges_m is not None else \
        bin_edges(recs.hm0_m, hm0_bin_m, "Hm0")
    te = check_edges(te_edges_s, "Te") if te_edges_s is not None else \
        bin_edges(recs.te_s, te_bin_s, "Te")
    n = recs.hm0_m.size
    if n == 0:
        raise DataError("no record with finite Hm0, Te and wave power to assess")
    ih, it = bin_index(recs.hm0_m, he), bin_index(recs.te_s, te)
    inside = (ih >= 0) & (it >= 0)
    shape = (he.size - 1, te.size - 1)
    _, occurrence = _binned_mean(ih[inside], it[inside], np.zeros(int(inside.sum())), shape)
    cov = coverage(recs.start_time, recs.duration_s)
    combos = []
    for a, est in enumerate(recs.estimators):
        for b, ctrl in enumerate(recs.controllers):
            for c, con in enumerate(recs.constraints):
                p = recs.mean_power_W[:, a, b, c]
                valid = recs.run_ok[:, a, b, c] & np.isfinite(p)
                sel = valid & inside
                cl = p / recs.j_W_per_m
                pm, counts = _binned_mean(ih[sel], it[sel], p[sel], shape)
                clm, _ = _binned_mean(ih[sel], it[sel], cl[sel], shape)
                mean_p = float(p[valid].mean()) if valid.any() else math.nan
                combos.append({
                    "estimator": est, "controller": ctrl, "constraint": con,
                    "n_runs_ok": int(valid.sum()), "n_runs_not_ok": int((~valid).sum()),
                    "mean_power_W": mean_p,
                    "annual_energy_MWh": mean_p * HOURS_PER_YEAR / 1e6,
                    "mean_capture_length_m": float(cl[valid].mean()) if valid.any()
                    else math.nan,
                    "occurrence": counts.tolist(),
                    "power_matrix_W": pm.tolist(),
                    "capture_length_matrix_m": clm.tolist(),
                    "hm0_edges_m": he.tolist(), "te_edges_s": te.tolist(),
                    "rating": {"max_force_N": _percentiles(recs.max_force_N[:, a, b, c][valid]),
                               "max_power_W": _percentiles(recs.max_power_W[:, a, b, c][valid])},
                })
    notes = []
    if cov["n_months_covered"] < 12 and cov["n_unknown_start"] < n:
        notes.append(f"the records fall in {cov['n_months_covered']} of 12 calendar months: "
                     "the annual energy assumes they represent the whole year")
    if cov["n_unknown_start"]:
        notes.append(f"{cov['n_unknown_start']} record(s) have no start time: their months "
                     "are unknown")
    if (~inside).any():
        notes.append(f"{int((~inside).sum())} record(s) lie outside the bin edges: left out "
                     "of the matrices, kept in the means")
    return {
        "n_records": int(n), "n_failed": recs.n_failed, "n_no_statistics": recs.n_no_statistics,
        "n_outside_bins": int((~inside).sum()),
        "hm0_edges_m": he.tolist(), "te_edges_s": te.tolist(),
        "occurrence": occurrence.tolist(),
        "coverage": cov,
        "conventions": {
            "bins": "Hm0 rows x Te columns, [lo, hi) with the last bin closed",
            "matrix_value": "arithmetic mean over the records in the bin (null: no record)",
            "capture_length": "per-record mean power / wave power per metre of crest (m)",
            "mean_power": "mean of the per-record mean powers (records weigh equally)",
            "annual_energy": "mean power x 8766 h (365.25 days): the records taken as a "
                             "representative sample of the year's sea states",
            "coverage": "record hours = sum of durations (overlapping records once) over "
                        "8766 h; months from the start times",
            "rating": "percentiles (numpy linear) over the records of the per-record largest "
                      "|PTO force| and largest |instantaneous PTO power|",
            "hm0": recs.hm0_name, "te": recs.te_name,
        },
        "notes": notes,
        "combinations": combos,
    }


def site_assessment(store: str | os.PathLike, group: str | None = None, **kw) -> dict:
    """:func:`assess` of a sweep group (``kw``: bin options); adds ``store`` and ``group``."""
    recs, info = read_site_records(store, group)
    out = assess(recs, **kw)
    return {"store": str(store), **info, **out}


def to_json(result: dict) -> str:
    """The assessment as JSON text (NaN as null)."""
    from wectune.cli._common import _jsonable

    return json.dumps(_jsonable(result), indent=2)
