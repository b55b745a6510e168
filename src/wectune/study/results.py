"""Study results: ``results.nc`` and the CSV tables of the paper.

``results.nc`` holds the per-record datasets of :mod:`wectune.pipeline.schema` stacked along
``record`` (coordinate: the records' labels), the same variables with the same units as a
sweep store's groups, and the study's provenance in the attributes (wectune version, database
hash, configuration, date). Dimensions ``record`` × ``estimator`` × ``controller`` ×
``constraint`` (metrics and run status), ``record`` × ``estimator`` (statistics of the
estimated frequency), ``record`` (the record's statistics and identity), ``record`` × ``omega``
(spectra); ``fmax_N`` of each constraint (NaN: unconstrained) is a coordinate.

A metric that is not finite always comes with a status other than ``"ok"``.
"""
from __future__ import annotations

import csv
import io
import math

import numpy as np
import xarray as xr

from wectune.io import write_netcdf_atomic, write_text_atomic
from wectune.pipeline.schema import (KEY_METRICS, NAN_WHEN_OK, SEA_STATE_STATS, TIMING_METRICS,
                                     stack_records, variable_units)

__all__ = ["KEY_METRICS", "NAN_WHEN_OK", "SEA_STATE_STATS", "TIMING_METRICS", "stack_records",
           "metric_units", "check_results", "write_results", "write_tables", "summary",
           "table_sea_states", "table_frequencies", "table_metrics"]


def metric_units(name: str) -> str:
    """Units of a variable of the per-record schema (``"1"``: dimensionless)."""
    return variable_units().get(name, "1")


def check_results(ds: xr.Dataset) -> list[str]:
    """Problems with a study dataset: metrics that are not finite although status is "ok".

    Returns
    -------
    list of str
        One message per offending variable and combination; empty when consistent.
    """
    problems = []
    ok = ds["status"] == "ok"
    for name, var in ds.data_vars.items():
        if (set(var.dims) != set(ds["status"].dims) or var.dtype.kind not in "fi"
                or name in NAN_WHEN_OK):
            continue
        bad = ok & ~np.isfinite(var)
        if bool(bad.any()):
            where = bad.where(bad, drop=True)
            problems.append(f"{name}: {int(bad.sum())} non-finite values with status 'ok' "
                            f"(e.g. {dict((d, str(where[d].values[0])) for d in where.dims)})")
    return problems


def _netcdf_ready(ds: xr.Dataset) -> xr.Dataset:
    """Strings as fixed object arrays, attributes as netCDF types (dicts -> JSON)."""
    import json

    out = ds.copy()
    for name in list(out.data_vars) + list(out.coords):
        if out[name].dtype.kind in "OU":
            out[name] = out[name].astype(str)
    clean = {}
    for key, value in out.attrs.items():
        if isinstance(value, (dict, list, tuple)):
            value = json.dumps(value, sort_keys=True, default=str)
        elif isinstance(value, bool):
            value = int(value)
        elif value is None:
            continue
        clean[key] = value
    out.attrs = clean
    return out


def write_results(ds: xr.Dataset, path) -> None:
    """Write the study dataset to netCDF atomically (no half-written file on a crash)."""
    write_netcdf_atomic(_netcdf_ready(ds), path)


# ---------------------------------------------------------------------------------------------
# tables


def _fmt(value: float, digits: int = 3) -> str:
    return "" if not math.isfinite(float(value)) else f"{float(value):.{digits}f}"


def _csv(rows: list[list[str]]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    return buf.getvalue()


def table_sea_states(ds: xr.Dataset) -> list[list[str]]:
    """Table I of the paper: Hs, ωp, ωe, ω1 (and Pζ) of each sea state, sea states as columns."""
    labels = [str(s) for s in ds["record"].values]
    rows = [["quantity", "units"] + labels]
    for name in ("Hs_m", "omega_p", "omega_e", "omega_1", "wave_power_W_per_m"):
        units = SEA_STATE_STATS[name][0]
        digits = 0 if name == "wave_power_W_per_m" else 3
        rows.append([name, units] + [_fmt(v, digits) for v in ds[name].values])
    return rows


def table_frequencies(ds: xr.Dataset) -> list[list[str]]:
    """Table II of the paper: ωe,fe and ω1,fe of the force spectrum and the mean estimates."""
    labels = [str(s) for s in ds["record"].values]
    rows = [["quantity", "units"] + labels]
    for name in ("force_omega_e", "force_omega_1"):
        rows.append([name, "rad/s"] + [_fmt(v) for v in ds[name].values])
    for est in ds["estimator"].values:
        values = ds["omega_hat_mean"].sel(estimator=est).values
        rows.append([f"omega_hat_mean[{est}]", "rad/s"] + [_fmt(v) for v in values])
    return rows


def table_metrics(ds: xr.Dataset) -> list[list[str]]:
    """Every combination in long format: one row per sea state × estimator × controller ×
    constraint, with the key metrics and the status."""
    metrics = [m for m in KEY_METRICS if m in ds]
    header = ["record", "estimator", "controller", "constraint"]
    header += [f"{m} [{metric_units(m)}]" for m in metrics] + ["omega_hat_mean [rad/s]",
                                                               "status"]
    rows = [header]
    for s in ds["record"].values:
        for e in ds["estimator"].values:
            w = float(ds["omega_hat_mean"].sel(record=s, estimator=e))
            for c in ds["controller"].values:
                for k in ds["constraint"].values:
                    sel = dict(record=s, estimator=e, controller=c, constraint=k)
                    row = [str(s), str(e), str(c), str(k)]
                    row += [_fmt(ds[m].sel(sel), 6) for m in metrics]
                    row += [_fmt(w, 4), str(ds["status"].sel(sel).values)]
                    rows.append(row)
    return rows


def causal_pairs(ds: xr.Dataset) -> list[tuple[str, str]]:
    """(known, observed) estimator labels of the same method and parameters."""
    if "estimator_information" not in ds.coords:
        return []
    info = [str(v) for v in ds["estimator_information"].values]
    method = [str(v) for v in ds["estimator_method"].values]
    names = [str(v) for v in ds["estimator"].values]
    pairs = []
    for j, name in enumerate(names):
        if info[j] != "observed":
            continue
        known = [names[i] for i in range(len(names))
                 if info[i] == "known" and method[i] == method[j]]
        if known:
            pairs.append((known[0], name))
    return pairs


def table_causal_penalty(ds: xr.Dataset) -> list[list[str]]:
    """The causal penalty: each method with the force observed from the motion against the
    same method given the force of the whole record, per controller and constraint.

    Penalty = 1 − E_observed / E_known of the absorbed energy (positive: the causal loop
    absorbs less), over the records where both runs are ok: mean, min, max; with the mean
    CWR of each and the ranking of the methods under each information.
    """
    header = ["controller", "constraint", "method", "known", "observed", "n_records",
              "cwr_known_mean", "cwr_observed_mean", "penalty_mean", "penalty_min",
              "penalty_max", "rank_known", "rank_observed"]
    rows = [header]
    pairs = causal_pairs(ds)
    for c in ds["controller"].values:
        for k in ds["constraint"].values:
            block = []
            for known, observed in pairs:
                sel = dict(controller=c, constraint=k)
                ek = ds["energy_absorbed_J"].sel(estimator=known, **sel).values
                eo = ds["energy_absorbed_J"].sel(estimator=observed, **sel).values
                ok = ((ds["status"].sel(estimator=known, **sel).values == "ok")
                      & (ds["status"].sel(estimator=observed, **sel).values == "ok")
                      & np.isfinite(ek) & np.isfinite(eo) & (ek > 0))
                pen = 1.0 - eo[ok] / ek[ok]
                cwr_k = ds["cwr"].sel(estimator=known, **sel).values[ok]
                cwr_o = ds["cwr"].sel(estimator=observed, **sel).values[ok]
                method = str(ds["estimator_method"].sel(estimator=known).values)
                block.append([str(c), str(k), method, known, observed, int(ok.sum()),
                              _mean(cwr_k), _mean(cwr_o), _mean(pen),
                              float(pen.min()) if pen.size else math.nan,
                              float(pen.max()) if pen.size else math.nan])
            for col in (6, 7):  # rank by mean CWR, 1 = best
                order = sorted(range(len(block)), key=lambda i: -np.nan_to_num(
                    block[i][col], nan=-np.inf))
                for rank, i in enumerate(order, 1):
                    block[i].append(rank)
            rows.extend([r[:6] + [_fmt(v, 4) for v in r[6:11]] + [str(r[11]), str(r[12])]
                         for r in block])
    return rows


def _mean(values: np.ndarray) -> float:
    values = np.asarray(values, dtype=float)
    return float(values.mean()) if values.size else math.nan


def table_bound(ds: xr.Dataset) -> list[list[str]]:
    """The constrained optimum of each record and case, and every method's fraction of it.

    One row per record × controller × constraint × bound set: the limits of the optimum it is
    compared with (passive control: Fmax; reactive control: 2 Fmax), its mean power and CWR,
    the solver's status, duality gap and worst violation between collocation points, then the
    fraction of the optimum each estimator's run reached (empty where the run is not ok).
    """
    ests = [str(e) for e in ds["estimator"].values]
    header = ["record", "controller", "constraint", "bound_set", "bound_fmax_N",
              "bound_xmax_m", "bound_mean_power_W", "bound_cwr", "bound_status",
              "bound_duality_gap_rel", "bound_max_violation_rel"]
    rows = [header + [f"fraction_of_bound[{e}]" for e in ests]]
    for s in ds["record"].values:
        for c in ds["controller"].values:
            for k in ds["constraint"].values:
                for b in ds["bound_set"].values:
                    sel = dict(record=s, controller=c, constraint=k, bound_set=b)
                    row = [str(s), str(c), str(k), str(b)]
                    row += [_fmt(ds["bound_fmax_N"].sel(sel), 0),
                            _fmt(ds["bound_xmax_m"].sel(sel), 3),
                            _fmt(ds["bound_mean_power_W"].sel(sel), 1),
                            _fmt(ds["bound_cwr"].sel(sel), 4),
                            str(ds["bound_status"].sel(sel).values),
                            _fmt(ds["bound_duality_gap_rel"].sel(sel), 6),
                            _fmt(ds["bound_max_violation_rel"].sel(sel), 4)]
                    for e in ests:
                        ok = ds["status"].sel(record=s, controller=c, constraint=k,
                                              estimator=e).values == "ok"
                        v = ds["fraction_of_bound"].sel(estimator=e, **sel)
                        row.append(_fmt(v, 4) if ok else "")
                    rows.append(row)
    return rows


TABLES = {
    "table1_sea_states.csv": table_sea_states,
    "table2_frequencies.csv": table_frequencies,
    "metrics.csv": table_metrics,
    "causal_penalty.csv": table_causal_penalty,
    "bound.csv": table_bound,
}


def write_tables(ds: xr.Dataset, folder) -> dict[str, str]:
    """Write the CSV tables into ``folder`` atomically; return {name: path}."""
    from pathlib import Path

    folder = Path(folder)
    paths = {}
    for name, build in TABLES.items():
        if name == "causal_penalty.csv" and not causal_pairs(ds):
            continue  # no method both known and observed in this run
        if name == "bound.csv" and "fraction_of_bound" not in ds:
            continue  # no constrained optimum in this run
        path = folder / name
        write_text_atomic(path, _csv(build(ds)))
        paths[name] = str(path)
    return paths


def summary(ds: xr.Dataset) -> dict:
    """Per sea state and combination: cwr, energy, p2a, mean frequency, status (for --json)."""
    out: dict = {}
    for s in ds["record"].values:
        entry = {name: float(ds[name].sel(record=s)) for name in SEA_STATE_STATS
                 if name in ds}
        combos = []
        for e in ds["estimator"].values:
            w = float(ds["omega_hat_mean"].sel(record=s, estimator=e))
            for c in ds["controller"].values:
                for k in ds["constraint"].values:
                    sel = dict(record=s, estimator=e, controller=c, constraint=k)
                    combos.append({
                        "estimator": str(e), "controller": str(c), "constraint": str(k),
                        "cwr": float(ds["cwr"].sel(sel)),
                        "energy_absorbed_J": float(ds["energy_absorbed_J"].sel(sel)),
                        "p2a": float(ds["p2a"].sel(sel)),
                        "omega_hat_mean": w,
                        "status": str(ds["status"].sel(sel).values),
                    })
        entry["combinations"] = combos
        out[str(s)] = entry
    return out
