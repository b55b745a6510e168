"""The study's report, tables and figures from a sweep store.

A sweep group read with :meth:`SweepGroup.to_dataset` has the layout of a study's
``results.nc`` (:mod:`wectune.pipeline.schema`), so :func:`write_sweep_report` calls the
study's own claims, tables, figures and report code on it.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import xarray as xr

from wectune.errors import DataError
from wectune.study.sweep import current_failures
from wectune.study.sweep_store import SweepStore


def records_in_time_order(ds: xr.Dataset, max_records: int | None = None) -> xr.Dataset:
    """The successful records of a sweep group, by start time then source (the tables then
    read in time order whatever order the cluster finished them in)."""
    ok = np.flatnonzero(ds["record_status"].values == "ok")
    if ok.size == 0:
        raise DataError("the sweep group holds no successful record: nothing to report")
    ds = ds.isel(record=ok)
    order = np.lexsort((ds["record_source"].values.astype(str),
                        ds["record_start_time"].values.astype(str)))
    if max_records is not None:
        order = order[:max_records]
    return ds.isel(record=order)


def write_sweep_report(store_path: str | os.PathLike, out: str | os.PathLike, *,
                       group: str | None = None, max_records: int | None = None) -> dict:
    """Write report.html, the CSV tables and the figures of a sweep group into ``out``.

    Parameters
    ----------
    store_path : path
        The sweep's Zarr store.
    out : path
        Output folder (created).
    group : str, optional
        Group name or configuration-hash prefix (needed when the store holds several).
    max_records : int, optional
        Report only the first records in time order (per-record tables and bar charts of a
        year of records are long).

    Returns
    -------
    dict
        Paths: ``report``, ``tables`` (dict), ``figures`` (dict).
    """
    from wectune.study.claims import evaluate_claims
    from wectune.study.figures import make_figures
    from wectune.study.report import write_report
    from wectune.study.results import write_tables

    store = SweepStore(store_path, create=False, read_only=True)
    grp = store.find(group)
    raw = grp.to_dataset(store.path)
    failed, _ = current_failures(raw)
    skipped = [{"record": str(raw["record_source"].values[i]),
                "reason": str(raw["record_reason"].values[i])} for i in failed]
    ds = records_in_time_order(raw, max_records)
    config = json.loads(grp.meta["config"])
    two_wave = config.get("outputs", {}).get("two_wave", "two-wave")
    window = tuple(config.get("outputs", {}).get("timeseries_window_s", (600.0, 120.0)))
    out = Path(out)
    figures = make_figures(ds, {}, {}, out / "figures", two_wave=two_wave, window_s=window)
    tables = write_tables(ds, out / "tables")
    claims = evaluate_claims(ds, two_wave=two_wave)
    provenance = {
        "study_name": config.get("name", "wectune sweep"),
        "wectune_version": grp.meta.get("wectune_version"),
        "date_utc": grp.meta.get("created"),
        "sweep_store": str(store.path),
        "sweep_group": grp.name,
        "configuration_sha256": grp.config_hash,
        "database_sha256": grp.meta.get("database_hash"),
        "parameters": json.loads(grp.meta.get("parameters", "{}")),
        "configuration": config,
        "records_done": int(ds.sizes["record"]),
        "records_failed": len(skipped),
    }
    report = write_report(out / "report.html", ds, claims, figures, provenance, skipped)
    return {"report": report, "tables": tables, "figures": figures}
