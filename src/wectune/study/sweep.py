"""Sweeps over many records (and estimator parameters) into a Zarr store.

The sweep is a driver of the per-record pipeline (:mod:`wectune.pipeline`): it turns records
and configurations into :class:`~wectune.pipeline.executors.Job` items, runs them on an
executor (by default a :class:`~wectune.pipeline.executors.DaskExecutor` on a local cluster
or a running scheduler) and appends each outcome to the store. The driver is the store's
only writer: results are buffered and committed in blocks (:mod:`wectune.study.sweep_store`
describes the commit protocol). By default the workers read the records (the driver only
stats the files); with ``load_on="client"`` the driver reads each record just before
submitting it, for workers without access to the files.

Resuming: each configuration (cases, body, code: :func:`wectune.pipeline.configuration_key`)
has a group of its own, and its records are keyed by their content hash. A re-run skips the
records its configuration's group already holds; a changed configuration, database or code
goes to a new group, so results of different configurations are never mixed. A group is
created by the commit of its first record (a grid point whose records all fail to run on the
cluster leaves nothing behind), and a grid of more than :data:`MAX_GRID_POINTS` points is
refused unless asked for (``allow_large_grid``): each point is a configuration run on every
record.

Failures: a record whose reading or computation raises is stored with status ``failed`` and
the reason (:func:`wectune.pipeline.tasks.execute`), and the sweep goes on. A task lost by
the cluster despite its retries is not stored, and the next run does it.
"""
from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import logging
import math
import os
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Iterator

import numpy as np

from wectune import locking
from wectune.errors import ConfigError, DataError
from wectune.pipeline.executors import (DEFAULT_RECORDS_PER_TASK, DaskExecutor, Job,
                                        Progress)
from wectune.pipeline.identity import code_hash, configuration_key
from wectune.pipeline.outcome import RecordOutcome
from wectune.pipeline.tasks import (ContextSpec, RecordTask, source_stamp, unreadable_key)
from wectune.study.config import apply_grid_point, load_param_grid
from wectune.study.sweep_store import SweepGroup, SweepStore

log = logging.getLogger(__name__)

__all__ = ["run_sweep", "SweepReport", "load_param_grid", "apply_grid_point", "open_sweep",
           "summarize_store", "summarize_group", "current_failures", "DEFAULT_RECORDS_PER_TASK",
           "MAX_GRID_POINTS", "check_grid_size"]

#: Largest parameter grid a sweep runs without ``allow_large_grid`` (``--allow-large-grid``):
#: every point is a configuration group run on every record, so a grid beyond this is far
#: more likely a mistake in the grid file than a plan.
MAX_GRID_POINTS = 256


def check_grid_size(grid: list | None, allow_large_grid: bool = False) -> None:
    """Refuse a grid of more than :data:`MAX_GRID_POINTS` points unless allowed."""
    if grid and len(grid) > MAX_GRID_POINTS and not allow_large_grid:
        raise ConfigError(f"the parameter grid has {len(grid)} points, more than the limit of "
                          f"{MAX_GRID_POINTS}: check the grid, or pass --allow-large-grid "
                          "(allow_large_grid=True) to run it")


@dataclass
class GroupPlan:
    """One configuration of the sweep and its group in the store."""

    cfg: Any
    configuration_key: str
    parameters: dict
    group: SweepGroup
    done: set[str] = field(default_factory=set)        # keys committed or accepted
    stamps: set[str] = field(default_factory=set)      # sources committed or submitted
    submitted: set[str] = field(default_factory=set)   # keys in flight (client loading)
    buffer: list[RecordOutcome] = field(default_factory=list)
    cases: Any = None
    context_spec: ContextSpec | None = None


@dataclass
class SweepReport:
    """What a sweep did.

    Attributes
    ----------
    store : str
        Path of the Zarr store.
    groups : list of str
        Group names written (one per configuration / grid point).
    new_groups : list of str
        Groups this run created (by committing their first record).
    groups_before : list of str
        Groups the store held before this run.
    n_tasks : int
        Record × configuration pairs this run considered.
    n_skipped : int
        Pairs already in the store.
    n_done, n_failed : int
        Pairs this run committed as ok / failed.
    n_lost : int
        Tasks lost to the cluster (workers died too often); the next run does them.
    elapsed_s : float
        Wall-clock time of the run, s.
    """

    store: str
    groups: list[str]
    new_groups: list[str]
    groups_before: list[str] = field(default_factory=list)
    n_tasks: int = 0
    n_skipped: int = 0
    n_done: int = 0
    n_failed: int = 0
    n_lost: int = 0
    lost: list[str] = field(default_factory=list)
    elapsed_s: float = 0.0

    @property
    def rate_per_s(self) -> float:
        """Records computed per second of wall clock (skipped ones excluded)."""
        n = self.n_done + self.n_failed
        return n / self.elapsed_s if self.elapsed_s > 0 else math.nan

    def as_dict(self) -> dict:
        out = dataclasses.asdict(self)
        out["rate_per_s"] = self.rate_per_s
        return out


def _group_meta(cfg, parameters: dict, context, code: str) -> dict:
    from wectune import __version__
    from wectune.study.config import config_to_json

    return {
        "config": config_to_json(cfg),
        "cases": json.dumps(cfg.cases.to_dict(), sort_keys=True, default=str),
        "database_hash": context.database_hash,
        "body": json.dumps(context.identity(), sort_keys=True),
        "code_sha256": code,
        "wectune_version": __version__,
        "parameters": json.dumps(parameters, sort_keys=True),
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    }


def plan_groups(store: SweepStore, cfgs: list[tuple[Any, dict]], context,
                code: str) -> tuple[list[GroupPlan], list[str]]:
    """The group of each configuration (new ones are created by their first commit);
    returns plans and the names of the groups the store does not hold yet."""
    existing = {g.name for g in store.groups()}
    plans, new = [], []
    for cfg, params in cfgs:
        key = configuration_key(cfg.cases, context, code)
        group = store.group(key, _group_meta(cfg, params, context, code))
        if group.name not in existing:
            new.append(group.name)
        plans.append(GroupPlan(cfg=cfg, configuration_key=key, parameters=params, group=group,
                               done=set(group.committed_keys()),
                               stamps=set(group.committed_stamps()),
                               cases=cfg.cases, context_spec=cfg.context_spec))
    return plans, new


def _client_jobs(specs: Iterable[str], plans: list[GroupPlan], load_fn: Callable,
                 on_unreadable: Callable, skip: Callable) -> Iterator[Job]:
    """Jobs whose record is read here and shipped to the worker (no shared files needed)."""
    for spec in specs:
        stamp = source_stamp(spec)
        todo = [p for p in plans if stamp not in p.stamps]
        skip(len(plans) - len(todo))
        if not todo:
            continue
        try:
            record = load_fn(spec)
        except Exception as exc:  # noqa: BLE001 - stored as failed, as on the workers
            key = unreadable_key(spec)
            for plan in todo:
                on_unreadable(plan, RecordOutcome.failure(key, exc, {"record_source": spec},
                                                          stamp=stamp))
            continue
        key = record.content_hash()
        for plan in todo:
            if key in plan.done or key in plan.submitted:
                skip(1)  # the same content under another name
                continue
            plan.submitted.add(key)
            plan.stamps.add(stamp)
            yield Job(RecordTask(spec=spec, stamp=stamp, record=record), plan.cases,
                      plan.context_spec, plan.configuration_key, plan)


def _worker_jobs(specs: Iterable[str], plans: list[GroupPlan],
                 skip: Callable) -> Iterator[Job]:
    """Jobs whose record the worker reads itself (the driver only stats the file)."""
    for spec in specs:
        stamp = source_stamp(spec)
        for plan in plans:
            if stamp in plan.stamps:
                skip(1)
                continue
            plan.stamps.add(stamp)
            yield Job(RecordTask(spec=spec, stamp=stamp), plan.cases, plan.context_spec,
                      plan.configuration_key, plan)


def run_sweep(cfg, store_path: str | os.PathLike, specs: list[str], *,
              grid: list[dict] | None = None, configurations: list | None = None,
              executor=None, progress: bool = False,
              flush_records: int = 2048, flush_seconds: float = 10.0,
              load_on: str = "worker", load_fn: Callable | None = None,
              allow_large_grid: bool = False) -> SweepReport:
    """Run every record of ``specs`` under ``cfg`` (and each grid point) into a Zarr store.

    Parameters
    ----------
    cfg : StudyConfig
        The configuration (its records are ignored: ``specs`` are the records).
    store_path : path
        Zarr store (created if missing). Results already in it are kept and skipped.
    specs : list of str
        Record arguments (files, ``path#block=N``, builtins), in order.
    grid : list of dict, optional
        Parameter grid points (:func:`load_param_grid`); each is its own configuration group.
    configurations : list of (StudyConfig, dict), optional
        Instead of ``grid``: the configurations to run, each with the parameters that name it
        in the store (its group's ``parameters``); they share ``cfg``'s database.
    executor : DaskExecutor or LocalExecutor, optional
        Where the records run (default: a :class:`DaskExecutor` on a local cluster of two
        workers).
    progress : bool
        Show a progress bar on stderr.
    flush_records, flush_seconds : int, float
        Commit buffered results every so many records or seconds, whichever comes first
        (a commit costs the driver a fraction of a second almost whatever its size; a kill
        loses at most the uncommitted results, which the next run recomputes).
    load_on : {"worker", "client"}
        Where records are read. ``"worker"`` (default): each worker reads its record, the
        driver only stats the files (the workers must see the files: same machine or a
        shared file system). ``"client"``: the driver reads each record and ships it.
    load_fn : callable, optional
        Record reader of the driver for ``load_on="client"`` (default
        :func:`wectune.waves.load_record`).
    allow_large_grid : bool
        Run a grid of more than :data:`MAX_GRID_POINTS` points.

    Returns
    -------
    SweepReport
    """
    t0 = time.perf_counter()
    if load_on not in ("worker", "client"):
        raise ConfigError(f"load_on must be 'worker' or 'client', got {load_on!r}")
    check_grid_size(grid, allow_large_grid)
    if executor is None:
        executor = DaskExecutor()
    if load_fn is None:
        from wectune.waves import load_record as load_fn
    context = cfg.context_spec.load()
    if configurations is not None:
        if grid:
            raise ConfigError("give a parameter grid or a list of configurations, not both")
        cfgs = list(configurations)
    else:
        cfgs = [(cfg, {})] if not grid else [(apply_grid_point(cfg, p), p) for p in grid]
    # One writer per store, for the whole run (a second sweep on it refuses, naming this one).
    with locking.held(store_path, "wectune sweep", what=f"store {store_path}") as lock:
        return _run_locked(store_path, specs, cfgs, context, lock, executor=executor,
                           progress=progress, flush_records=flush_records,
                           flush_seconds=flush_seconds, load_on=load_on, load_fn=load_fn,
                           t0=t0)


def _run_locked(store_path, specs, cfgs, context, lock, *, executor, progress, flush_records,
                flush_seconds, load_on, load_fn, t0) -> SweepReport:
    store = SweepStore(store_path, lock=lock)
    before = [g.name for g in store.groups()]
    plans, new_groups = plan_groups(store, cfgs, context, code_hash())
    report = SweepReport(store=str(store_path), groups=[p.group.name for p in plans],
                         new_groups=new_groups, groups_before=before,
                         n_tasks=len(specs) * len(plans))
    bar = Progress(progress, total=len(specs) * len(plans), what="sweep")
    last_flush = time.perf_counter()

    def flush(force: bool = False) -> None:
        nonlocal last_flush
        pending = sum(len(p.buffer) for p in plans)
        if not pending:
            return
        if not force and pending < flush_records and \
                time.perf_counter() - last_flush < flush_seconds:
            return
        # every group's new records in one commit (one rewrite of the store's metadata)
        store.append([(plan.group, plan.buffer) for plan in plans if plan.buffer])
        for plan in plans:
            plan.buffer = []
        last_flush = time.perf_counter()

    def skip(n: int) -> None:
        report.n_skipped += n
        bar.skip(n)

    def accept(plan: GroupPlan, outcome: RecordOutcome) -> None:
        plan.submitted.discard(outcome.key)
        if outcome.key in plan.done:
            # the same content under another name, found by the worker: stored once
            skip(1)
            return
        plan.done.add(outcome.key)
        plan.buffer.append(outcome)
        if outcome.ok:
            report.n_done += 1
        else:
            report.n_failed += 1
        bar.advance(not outcome.ok)
        flush()

    def lost(job: Job, exc: BaseException) -> None:
        # The cluster lost the task (a worker died too often, or it was cancelled): not
        # stored, so the next run does it.
        plan: GroupPlan = job.tag
        if job.task.record is not None:
            plan.submitted.discard(job.task.record.content_hash())
        plan.stamps.discard(job.task.stamp)
        report.n_lost += 1
        report.lost.append(f"{job.task.stamp}: {type(exc).__name__}: {exc}")
        log.warning("task for %s lost: %s", job.task.stamp, exc)

    try:
        if load_on == "client":
            jobs = _client_jobs(specs, plans, load_fn, accept, skip)
        else:
            jobs = _worker_jobs(specs, plans, skip)
        executor.run(jobs, lambda job, outcome: accept(job.tag, outcome), lost)
    finally:
        # Results that arrived are valid whatever stopped the sweep: commit them.
        try:
            flush(force=True)
        finally:
            bar.close()
            report.elapsed_s = time.perf_counter() - t0
            report.new_groups = [p.group.name for p in plans
                                 if p.group.exists and p.group.name not in before]
    return report


# ---------------------------------------------------------------------------------------------
# reading a store

#: Metrics the summary averages over records (per combination).
SUMMARY_METRICS = ("cwr", "energy_absorbed_J", "p2a")


def _combination_means(ds) -> list[dict]:
    """Mean of each summary metric over the records whose run status is "ok"."""
    rows = []
    if ds.sizes.get("record", 0) == 0 or "estimator" not in ds.dims:
        return rows
    ok = (ds["status"] == "ok") if "status" in ds else None
    for e in ds["estimator"].values:
        for c in ds["controller"].values:
            for k in ds["constraint"].values:
                sel = dict(estimator=e, controller=c, constraint=k)
                mask = ok.sel(sel).values if ok is not None else np.ones(ds.sizes["record"], bool)
                row = {"estimator": str(e), "controller": str(c), "constraint": str(k),
                       "n_ok": int(mask.sum())}
                for m in SUMMARY_METRICS:
                    if m not in ds:
                        continue
                    values = ds[m].sel(sel).values[mask]
                    values = values[np.isfinite(values)]
                    row[f"{m}_mean"] = float(values.mean()) if values.size else math.nan
                rows.append(row)
    return rows


def current_failures(ds) -> tuple[np.ndarray, np.ndarray]:
    """Slots of the failed records that still stand, and of those a later success replaced.

    A failed file that the user fixes has new content, so it is stored again under a new key
    and its old failure stays in the store (slots are never rewritten). A failure whose
    source was committed successfully afterwards (a later slot, same source) is superseded:
    it no longer counts as failed.
    """
    if ds.sizes.get("record", 0) == 0:
        return np.array([], dtype=int), np.array([], dtype=int)
    status = ds["record_status"].values
    sources = [str(v) for v in ds["record_source"].values]
    last_ok: dict[str, int] = {}
    for i in np.flatnonzero(status == "ok"):
        last_ok[sources[i]] = int(i)
    failed = np.flatnonzero(status == "failed")
    later_ok = np.array([last_ok.get(sources[i], -1) > i for i in failed], dtype=bool)
    return failed[~later_ok], failed[later_ok]


def summarize_group(store: SweepStore, group: SweepGroup, max_failures: int = 20) -> dict:
    """Per-combination means across a group's records, with done / failed counts."""
    ds = group.to_dataset(store.path)
    status = ds["record_status"].values if ds.sizes["record"] else np.array([])
    failed, superseded = current_failures(ds)
    ok_ds = ds.isel(record=np.flatnonzero(status == "ok"))
    return {
        "group": group.name,
        "config_hash": group.config_hash,
        "parameters": json.loads(group.meta.get("parameters", "{}")),
        "wectune_version": group.meta.get("wectune_version"),
        "records_done": int(ok_ds.sizes["record"]),
        "records_failed": int(failed.size),
        "records_superseded": int(superseded.size),
        "failures": [{"source": str(ds["record_source"].values[i]),
                      "record_key": str(ds["record_key"].values[i]),
                      "reason": str(ds["record_reason"].values[i])}
                     for i in failed[:max_failures]],
        "combinations": _combination_means(ok_ds),
    }


def summarize_store(path: str | os.PathLike, group: str | None = None) -> dict:
    """Summary of a sweep store: every group (or the one named), and the totals.

    Returns
    -------
    dict
        ``store``, ``records_done``, ``records_failed`` (totals over the groups shown;
        failures that a later success of the same source replaced count as
        ``records_superseded`` instead, see :func:`current_failures`) and ``groups``: one
        entry per configuration with ``parameters``, the counts, the first failures with
        their reasons and ``combinations`` (mean cwr, energy_absorbed_J, p2a
        over the records of each estimator × controller × constraint, runs with status "ok").
        A store that holds no group yet has zero counts and no groups.
    """
    store = SweepStore(path, create=False, read_only=True)
    groups = [store.find(group)] if group is not None else store.groups()
    parts = [summarize_group(store, g) for g in groups]
    return {"store": str(path),
            "records_done": sum(p["records_done"] for p in parts),
            "records_failed": sum(p["records_failed"] for p in parts),
            "records_superseded": sum(p["records_superseded"] for p in parts),
            "groups": parts}


#: Per-record identity variables of a combined store: along ``record`` only.
_IDENTITY_VARS = ("record_key", "record_source", "record_label", "record_station",
                  "record_start_time", "record_fs_hz", "record_n_samples", "record_duration_s")


def open_sweep(path: str | os.PathLike, group: str | None = None, *, only_ok: bool = False,
               combine: bool | None = None):
    """A sweep store as one xarray Dataset of its committed records (loaded in memory).

    Parameters
    ----------
    path : path
        The sweep store.
    group : str, optional
        A group's name or configuration-hash prefix: that group alone, along ``record``.
    only_ok : bool
        Only the records whose reading succeeded (``record_status == "ok"``).
    combine : bool, optional
        Without ``group``: ``None`` (default) gives the only group along ``record`` when the
        store holds one, and every group stacked along ``param`` when it holds several;
        ``True`` always stacks along ``param`` (length 1 for one group); ``False`` refuses a
        store of several groups (choose one with ``group``).

    Returns
    -------
    xr.Dataset
        One group: dimension ``record`` (coordinate: the records' labels, made unique in
        slot order), ``start_time`` (datetime64, NaT where unknown), the variables of
        :mod:`wectune.pipeline.schema`; its configuration in the attributes. Stacked: a
        ``param`` dimension whose coordinate is the group names, with the coordinates
        ``parameters`` (the grid point as JSON) and one per grid parameter
        (``"<estimator>.<parameter>"``, NaN where a point does not set it); the records are
        the union over the groups, matched by content (``record_key``), a record a group
        does not hold being NaN (fill) there; the identity variables (``record_key``,
        ``record_source``, ``start_time`` ...) are along ``record`` only. The configurations
        of the groups are in ``ds.attrs["groups"]`` (JSON).
    """
    store = SweepStore(path, create=False, read_only=True)
    if group is not None:
        return store.find(group).to_dataset(store.path, only_ok=only_ok)
    groups = store.groups()
    if not groups:
        raise DataError(f"{path}: the sweep store holds no results yet")
    if len(groups) == 1 and not combine:
        return groups[0].to_dataset(store.path, only_ok=only_ok)
    if combine is False:
        store.find(None)  # raises: several groups need a choice
    return _stack_groups([g.to_dataset(store.path, only_ok=only_ok) for g in groups], groups)


def _stack_groups(parts, groups):
    """Group datasets stacked along ``param`` (see :func:`open_sweep`)."""
    import xarray as xr

    from wectune.pipeline.schema import make_unique

    order: list[str] = []
    identity: dict[str, dict] = {}
    for ds in parts:
        for i, key in enumerate(ds["record_key"].values):
            key = str(key)
            if key not in identity:
                order.append(key)
                identity[key] = {v: ds[v].values[i] for v in (*_IDENTITY_VARS, "start_time")
                                 if v in ds.variables}
    keyed = []
    for ds in parts:
        ds = ds.drop_vars([v for v in (*_IDENTITY_VARS, "start_time") if v in ds.variables])
        ds = ds.assign_coords(record=[str(k) for k in parts[len(keyed)]["record_key"].values])
        keyed.append(ds.drop_attrs(deep=False))
    names = [g.name for g in groups]
    out = xr.concat(keyed, dim=xr.DataArray(names, dims="param", name="param"), join="outer",
                    data_vars="all", coords="minimal", compat="override",
                    combine_attrs="drop")
    out = out.reindex(record=order)
    labels = make_unique([str(identity[k].get("record_label", k)) for k in order])
    for v in (*_IDENTITY_VARS, "start_time"):
        if all(v in identity[k] for k in order):
            out[v] = ("record", np.array([identity[k][v] for k in order]))
    out = out.set_coords("start_time") if "start_time" in out else out
    out = out.assign_coords(record=labels)
    params = [g.parameters for g in groups]
    out = out.assign_coords(parameters=("param", [json.dumps(p, sort_keys=True)
                                                  for p in params]))
    keys = sorted({f"{est}.{name}" for p in params for est, kv in p.items() for name in kv})
    for key in keys:
        est, name = key.split(".", 1)
        values = [p.get(est, {}).get(name, math.nan) for p in params]
        try:
            out = out.assign_coords({key: ("param", np.asarray(values, dtype=float))})
        except (TypeError, ValueError):
            out = out.assign_coords({key: ("param", np.asarray([str(v) for v in values],
                                                               dtype=object))})
    out.attrs["groups"] = json.dumps({g.name: g.meta for g in groups}, sort_keys=True,
                                     default=str)
    return out
