"""Study results: the dataset layout, ``results.nc`` and the CSV tables of the paper.

Layout of the study dataset (``results.nc``):

- dimensions ``sea_state`` × ``estimator`` × ``controller`` × ``constraint``;
- every numeric metric of the simulator (``cwr``, ``energy_absorbed_J``, ``p2a``, ...) and its
  ``status`` (``"ok"`` or the reason a run has no valid numbers) over all four dimensions;
- ``omega_hat_mean`` (and ``omega_hat_p05``, ``omega_hat_p95``, ``n_clamped``) over
  ``sea_state`` × ``estimator``: statistics of the estimated frequency after
  ``mean_after_s``;
- per-sea-state statistics over ``sea_state``: ``Hs_m``, ``omega_p``, ``omega_e``,
  ``omega_1``, ``force_omega_e``, ``force_omega_1``, ``wave_power_W_per_m``, the record's
  ``record_hash`` and ``source``;
- the ``fmax_N`` of each constraint (NaN: unconstrained) as a coordinate;
- provenance in the attributes (wectune version, database hash, configuration, date).

A metric that is not finite always comes with a status other than ``"ok"``.
"""
from __future__ import annotations

import csv
import io
import math

import numpy as np
import xarray as xr

from wectune.io import write_netcdf_atomic, write_text_atomic

#: Per-sea-state statistics carried by every record's dataset (name -> units, description).
SEA_STATE_STATS = {
    "Hs_m": ("m", "significant wave height Hs = 4 sqrt(m0)"),
    "omega_p": ("rad/s", "peak frequency of the wave spectrum"),
    "omega_e": ("rad/s", "energy frequency m0/m-1 of the wave spectrum"),
    "omega_1": ("rad/s", "mean centroid frequency m1/m0 of the wave spectrum"),
    "force_omega_e": ("rad/s", "energy frequency of the excitation force spectrum"),
    "force_omega_1": ("rad/s", "mean centroid frequency of the excitation force spectrum"),
    "wave_power_W_per_m": ("W/m", "wave power per metre of crest (deep water)"),
}

#: Statistics of the estimated frequency (sea_state x estimator).
ESTIMATE_STATS = ("omega_hat_mean", "omega_hat_p05", "omega_hat_p95")

#: Metrics the summary and the tables show (the simulator may give more; all are kept).
KEY_METRICS = ("cwr", "energy_absorbed_J", "mean_power_W", "p2a", "max_force_N",
               "max_excursion_m", "reactive_ratio")

#: Wall-clock timings the simulator reports with its metrics: they vary from run to run, so
#: comparisons of results (determinism, resumed sweeps) leave them out.
TIMING_METRICS = ("elapsed_s", "model_setup_s")

# Longest suffix first: "_rad_s" must win over "_s", "_W_per_m" over "_m".
_SUFFIX_UNITS = (("_W_per_m", "W/m"), ("_N_s_per_m", "N s/m"), ("_N_per_m", "N/m"),
                 ("_rad_s", "rad/s"), ("_J", "J"), ("_W", "W"), ("_N", "N"), ("_m", "m"),
                 ("_s", "s"), ("_Hz", "Hz"))


def metric_units(name: str) -> str:
    """Units of a metric from its name (suffix convention); "1" for ratios and counts."""
    for suffix, units in _SUFFIX_UNITS:
        if name.endswith(suffix):
            return units
    if name.startswith("omega"):
        return "rad/s"
    return "1"


def combine_records(datasets: list[xr.Dataset], labels: list[str],
                    attrs: dict | None = None) -> xr.Dataset:
    """Concatenate per-record datasets (estimator × controller × constraint) along sea_state.

    Parameters
    ----------
    datasets : list of xr.Dataset
        One per record, as :func:`wectune.study.runner.run_record` returns them.
    labels : list of str
        The ``sea_state`` coordinate (unique).
    attrs : dict, optional
        Provenance attributes of the study.
    """
    if len(set(labels)) != len(labels):
        raise ValueError(f"sea state labels are not unique: {labels}")
    per_record = []
    for ds, label in zip(datasets, labels):
        ds = ds.copy()
        for key in ("record_hash", "source"):
            ds[key] = xr.DataArray(str(ds.attrs.get(key, "")))
        ds.attrs = {}
        per_record.append(ds.expand_dims(sea_state=[label]))
    out = xr.concat(per_record, dim="sea_state", join="outer", combine_attrs="drop_conflicts",
                    data_vars="all", coords="minimal", compat="override")
    out["sea_state"].attrs["long_name"] = "sea state (record label)"
    if attrs:
        out.attrs.update(attrs)
    return out


#: Variables that are NaN by definition in a run that went well.
NAN_WHEN_OK = {"diverged_at_s"}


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
    labels = [str(s) for s in ds["sea_state"].values]
    rows = [["quantity", "units"] + labels]
    for name in ("Hs_m", "omega_p", "omega_e", "omega_1", "wave_power_W_per_m"):
        units = SEA_STATE_STATS[name][0]
        digits = 0 if name == "wave_power_W_per_m" else 3
        rows.append([name, units] + [_fmt(v, digits) for v in ds[name].values])
    return rows


def table_frequencies(ds: xr.Dataset) -> list[list[str]]:
    """Table II of the paper: ωe,fe and ω1,fe of the force spectrum and the mean estimates."""
    labels = [str(s) for s in ds["sea_state"].values]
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
    header = ["sea_state", "estimator", "controller", "constraint"]
    header += [f"{m} [{metric_units(m)}]" for m in metrics] + ["omega_hat_mean [rad/s]",
                                                               "status"]
    rows = [header]
    for s in ds["sea_state"].values:
        for e in ds["estimator"].values:
            w = float(ds["omega_hat_mean"].sel(sea_state=s, estimator=e))
            for c in ds["controller"].values:
                for k in ds["constraint"].values:
                    sel = dict(sea_state=s, estimator=e, controller=c, constraint=k)
                    row = [str(s), str(e), str(c), str(k)]
                    row += [_fmt(ds[m].sel(sel), 6) for m in metrics]
                    row += [_fmt(w, 4), str(ds["status"].sel(sel).values)]
                    rows.append(row)
    return rows


TABLES = {
    "table1_sea_states.csv": table_sea_states,
    "table2_frequencies.csv": table_frequencies,
    "metrics.csv": table_metrics,
}


def write_tables(ds: xr.Dataset, folder) -> dict[str, str]:
    """Write the CSV tables into ``folder`` atomically; return {name: path}."""
    from pathlib import Path

    folder = Path(folder)
    paths = {}
    for name, build in TABLES.items():
        path = folder / name
        write_text_atomic(path, _csv(build(ds)))
        paths[name] = str(path)
    return paths


def summary(ds: xr.Dataset) -> dict:
    """Per sea state and combination: cwr, energy, p2a, mean frequency, status (for --json)."""
    out: dict = {}
    for s in ds["sea_state"].values:
        entry = {name: float(ds[name].sel(sea_state=s)) for name in SEA_STATE_STATS
                 if name in ds}
        combos = []
        for e in ds["estimator"].values:
            w = float(ds["omega_hat_mean"].sel(sea_state=s, estimator=e))
            for c in ds["controller"].values:
                for k in ds["constraint"].values:
                    sel = dict(sea_state=s, estimator=e, controller=c, constraint=k)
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
