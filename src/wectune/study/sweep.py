"""Sweeps over many records (and estimator parameters) on dask.distributed, into a Zarr store.

The unit of work is one record under one configuration: all combinations (estimator ×
controller × constraint) of the record run together, so its excitation force and estimates are
computed once, and the record gets its own outcome (stored, failed or skipped on its own).
A dask task carries a few such records (``records_per_task``, default 4; 1 gives a task per
record): on a small machine a dask task costs about 10 ms of CPU between client, scheduler
and worker, half a record's compute. Tasks run on a dask ``LocalCluster`` (worker processes,
one thread each) or on a running cluster reached by its scheduler address. The client keeps a
bounded number of records in flight and is the only writer of the store: results are buffered
and committed in blocks (:mod:`wectune.study.sweep_store` describes the commit protocol).
By default the workers read the records (the client only stats the files); with
``load_on="client"`` the client reads each record just before submitting it, for workers
without access to the files.

Resuming: every record is keyed by its content hash and every configuration by a hash of the
configuration, the hydrodynamic database and the wectune version. A re-run skips the records its
configuration's group already holds; a changed configuration goes to a group of its own, so
results of different configurations are never mixed.

Failures: a record whose computation raises (bad data: :class:`~wectune.errors.DataError`, or
any other exception) is stored with status ``failed`` and the reason, and the sweep goes on. A
record whose file cannot be read is stored the same way, keyed by a hash of its bytes. A
worker that dies has its tasks rerun elsewhere by the scheduler (``retries`` more for tasks
that fail outright); a task lost despite that is not stored and is run by the next re-run.
"""
from __future__ import annotations

import contextlib
import dataclasses
import datetime as _dt
import hashlib
import itertools
import json
import logging
import math
import os
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

import numpy as np

from wectune.errors import ConfigError, DataError, WectuneError
from wectune.study.sweep_store import RecordOutcome, SweepGroup, SweepStore

log = logging.getLogger(__name__)

#: Signature of the per-record unit of work: ``run_fn(record, cfg, db, rss) -> RecordResult``.
RunFn = Callable[[Any, Any, Any, Any], Any]
#: Whole records per dask task (see :func:`run_sweep`).
DEFAULT_RECORDS_PER_TASK = 4
#: Signature of the per-worker context: ``context_fn(cfg) -> (db, rss)`` (cached per worker).
ContextFn = Callable[[Any], tuple]

# ---------------------------------------------------------------------------------------------
# configuration identity and parameter grids


def sweep_config_hash(cfg, database_hash: str, version: str) -> str:
    """Key of a configuration's group: configuration, database content and wectune version.

    Parameters
    ----------
    cfg : StudyConfig
        The configuration (its ``content_hash`` leaves out records, outputs and name).
    database_hash : str
        ``HydroDatabase.content_hash()`` of the database the configuration names.
    version : str
        wectune version (a new version may change numbers: its results are kept apart).
    """
    text = json.dumps({"config": cfg.content_hash(), "database": database_hash,
                       "wectune": version}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def load_param_grid(path: str | os.PathLike, cfg) -> list[dict[str, dict[str, Any]]]:
    """Read a parameter grid (TOML) and return its points, crossed in full.

    The file has one table per estimator of the configuration (by its ``name``), each key a
    parameter of that estimator with an array of values::

        [FLL]
        gamma = [0.08, 0.16, 0.32]
        kappa = [1.0, 1.4142]

        [EKF]
        q_omega = [1e-5, 1e-4]

    gives 3 × 2 × 2 = 12 points. Each point is ``{estimator name: {param: value}}``.

    Raises
    ------
    ConfigError
        Naming the file and the key: unknown estimator, empty or non-array values, a value
        the estimator refuses.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{path}: parameter grid file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read parameter grid: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    by_name = {e.name: e for e in cfg.estimators}
    axes: list[tuple[str, str, list]] = []
    for est_name, table in data.items():
        if est_name not in by_name:
            raise ConfigError(f"{path}: key '{est_name}': no estimator of that name in the "
                              f"configuration (have {', '.join(by_name)})")
        if by_name[est_name].method == "constant":
            raise ConfigError(f"{path}: key '{est_name}': a constant-tuned baseline has no "
                              "parameters to sweep")
        if not isinstance(table, dict) or not table:
            raise ConfigError(f"{path}: key '{est_name}': must be a table of parameter = "
                              "[values]")
        for param, values in table.items():
            key = f"{est_name}.{param}"
            if not isinstance(values, list) or not values:
                raise ConfigError(f"{path}: key '{key}': must be a non-empty array of values")
            if len({json.dumps(v, sort_keys=True) for v in values}) != len(values):
                raise ConfigError(f"{path}: key '{key}': values repeat ({values!r})")
            axes.append((est_name, param, values))
    if not axes:
        raise ConfigError(f"{path}: the parameter grid is empty")
    points = []
    for combo in itertools.product(*(values for _, _, values in axes)):
        point: dict[str, dict[str, Any]] = {}
        for (est_name, param, _), value in zip(axes, combo):
            point.setdefault(est_name, {})[param] = value
        points.append(point)
    for point in points:
        _check_point(point, cfg, path)
    return points


def _check_point(point: dict, cfg, path: Path) -> None:
    """Build each estimator of ``point`` once, so a bad value fails before the sweep starts."""
    from wectune.estimators import make_estimator

    by_name = {e.name: e for e in cfg.estimators}
    for est_name, params in point.items():
        spec = by_name[est_name]
        merged = {**spec.params, **params}
        try:
            make_estimator(spec.method, **merged)
        except (WectuneError, TypeError, ValueError) as exc:
            raise ConfigError(f"{path}: key '{est_name}' with {params}: {exc}") from None


def apply_grid_point(cfg, point: dict[str, dict[str, Any]]):
    """Copy of ``cfg`` whose estimators take the parameters of ``point`` (over their own)."""
    estimators = tuple(
        dataclasses.replace(e, params={**e.params, **point[e.name]}) if e.name in point else e
        for e in cfg.estimators)
    return dataclasses.replace(cfg, estimators=estimators)


# ---------------------------------------------------------------------------------------------
# records on the client


def record_info(record) -> dict:
    """Provenance of a record stored beside its results (source, station, times, quality)."""
    from wectune.study.runner import default_label

    info = record.summary()
    info["label"] = default_label(record.source)
    return info


def unreadable_key(spec: str) -> str:
    """Key of a record that could not be read: the spec and the bytes of its file."""
    h = hashlib.sha256(b"unreadable\0" + spec.encode())
    path = Path(spec.partition("#")[0])
    with contextlib.suppress(OSError):
        if path.is_file():
            h.update(path.read_bytes())
    return h.hexdigest()


def default_load(spec: str):
    """Load one record (``wectune.waves.load_record``)."""
    from wectune.waves import load_record

    return load_record(spec)


# ---------------------------------------------------------------------------------------------
# the worker side

_CONTEXT_CACHE: dict = {}


def default_context(cfg) -> tuple:
    """Database and radiation state-space of ``cfg``, built once per worker process."""
    key = (cfg.database, cfg.radiation_rel_tol)
    if key not in _CONTEXT_CACHE:
        from wectune.hydro import load_database, radiation_state_space

        db = load_database(None if cfg.database == "shipped" else cfg.database)
        _CONTEXT_CACHE[key] = (db, radiation_state_space(db, rel_tol=cfg.radiation_rel_tol))
    return _CONTEXT_CACHE[key]


def default_run(record, cfg, db, rss):
    """The study's per-record unit of work (``wectune.study.runner.run_record``)."""
    from wectune.study.runner import run_record

    return run_record(record, cfg, db, rss)


def run_task(record, stamp: str, key: str, cfg, run_fn: RunFn,
             context_fn: ContextFn) -> RecordOutcome:
    """One task: all combinations of one record; a failing record becomes a failed outcome.

    The context (database) is not guarded: if it cannot be built, no record can run, and the
    error belongs to the sweep, not to this record.
    """
    info = record_info(record)
    db, rss = context_fn(cfg)
    try:
        result = run_fn(record, cfg, db, rss)
        attrs = result.dataset.attrs
        info["label"] = str(attrs.get("label", info["label"]))
        info["mean_after_s"] = float(attrs.get("mean_after_s", math.nan))
        outcome = RecordOutcome.from_dataset(key, result.dataset, info)
    except Exception as exc:  # noqa: BLE001 - any failure of one record is stored, with its type
        outcome = RecordOutcome.failure(key, exc, info)
    outcome.stamp = stamp
    return outcome


def run_spec_task(spec: str, stamp: str, load_fn: Callable, cfg, run_fn: RunFn,
                  context_fn: ContextFn) -> RecordOutcome:
    """One task that reads its record on the worker, then runs like :func:`run_task`."""
    try:
        record = load_fn(spec)
    except Exception as exc:  # noqa: BLE001 - an unreadable record is stored, with its type
        # (not only DataError: a reader's unexpected error must not take the other records
        # of this task down with it)
        return RecordOutcome.failure(unreadable_key(spec), exc, {"source": spec}, stamp=stamp)
    return run_task(record, stamp, record.content_hash(), cfg, run_fn, context_fn)


# ---------------------------------------------------------------------------------------------
# the client side


@dataclass
class GroupPlan:
    """One configuration of the sweep and its group in the store."""

    cfg: Any
    config_hash: str
    parameters: dict
    group: SweepGroup
    done: set[str] = field(default_factory=set)        # keys committed or accepted
    stamps: set[str] = field(default_factory=set)      # sources committed or submitted
    submitted: set[str] = field(default_factory=set)   # keys in flight (client loading)
    buffer: list[RecordOutcome] = field(default_factory=list)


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
        Groups this run created.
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


def _group_meta(cfg, parameters: dict, database_hash: str, version: str) -> dict:
    from wectune.study.config import config_to_json

    return {
        "config": config_to_json(cfg),
        "database_hash": database_hash,
        "wectune_version": version,
        "parameters": json.dumps(parameters, sort_keys=True),
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    }


def plan_groups(store: SweepStore, cfgs: list[tuple[Any, dict]], database_hash: str,
                version: str) -> tuple[list[GroupPlan], list[str]]:
    """Open (or create) the group of each configuration; returns plans and new group names."""
    existing = {g.name for g in store.groups()}
    plans, new = [], []
    for cfg, params in cfgs:
        chash = sweep_config_hash(cfg, database_hash, version)
        meta = _group_meta(cfg, params, database_hash, version)
        group = store.group(chash, meta)
        if group.name not in existing:
            new.append(group.name)
        plans.append(GroupPlan(cfg=cfg, config_hash=chash, parameters=params, group=group,
                               done=set(group.committed_keys()),
                               stamps=set(group.committed_stamps())))
    return plans, new


class _Progress:
    """Rich progress bar with done / failed / rate (quiet when disabled)."""

    def __init__(self, enabled: bool, total: int) -> None:
        self._progress = None
        self._t0 = time.perf_counter()
        self.done = 0
        self.failed = 0
        self.total = total
        if not enabled:
            return
        from rich.console import Console
        from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                                   TimeElapsedColumn, TimeRemainingColumn)

        self._progress = Progress(
            TextColumn("sweep"), BarColumn(), MofNCompleteColumn(),
            TextColumn("ok [green]{task.fields[ok]}[/] failed [red]{task.fields[failed]}[/]"),
            TextColumn("{task.fields[rate]:.2f} rec/s"), TimeElapsedColumn(),
            TextColumn("eta"), TimeRemainingColumn(),
            console=Console(stderr=True), transient=False)
        self._task = self._progress.add_task("sweep", total=total, ok=0, failed=0, rate=0.0)
        self._progress.start()

    def advance(self, failed: bool) -> None:
        if failed:
            self.failed += 1
        else:
            self.done += 1
        if self._progress is not None:
            elapsed = time.perf_counter() - self._t0
            rate = (self.done + self.failed) / elapsed if elapsed > 0 else 0.0
            self._progress.update(self._task, advance=1, ok=self.done, failed=self.failed,
                                  rate=rate)

    def skip(self) -> None:
        """One task fewer to run (already in the store)."""
        self.total -= 1
        if self._progress is not None:
            self._progress.update(self._task, total=self.total)

    def close(self) -> None:
        if self._progress is not None:
            self._progress.stop()


@contextlib.contextmanager
def dask_client(scheduler: str | None, n_workers: int) -> Iterator[Any]:
    """A dask Client: on ``scheduler`` (``tcp://HOST:PORT``), or on a new LocalCluster.

    The LocalCluster has ``n_workers`` worker processes with one thread each (the per-record
    work holds the GIL in numba and numpy loops, so threads would not run in parallel).
    """
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as exc:
            raise ConfigError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        try:
            yield client
        finally:
            client.close()
        return
    if n_workers < 1:
        raise ConfigError(f"--workers must be at least 1, got {n_workers}")
    import dask

    # No dashboard, so no use for the workers' statistical profiler, which stops the task
    # thread every 10 ms to walk its stack.
    # dask's nanny also exports MALLOC_TRIM_THRESHOLD_=65536 to its workers. Setting that
    # switches off glibc's adaptive mmap threshold, so every array above 128 KiB (a
    # simulation's 18,000-step series) is mmapped and page-faulted afresh: measured +12 % per
    # record (29.5 vs 26.2 ms). None unsets it (dask's documented override); the workers keep
    # the nanny's one-thread BLAS settings.
    with dask.config.set({"distributed.worker.profile.enabled": False,
                          "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
        # Without a dashboard the scheduler still serves its small HTTP API, on port 8787
        # unless told otherwise; a random port avoids the "port already in use" warning when
        # another Dask (a notebook's, say) holds 8787.
        cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR,
                               scheduler_kwargs={"dashboard_address": ":0"})
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


def source_stamp(spec: str) -> str:
    """Identity of a record's source without reading it: the spec, and for a file its size
    and modification time (a changed file gets a new stamp and is read again)."""
    path = Path(spec.partition("#")[0])
    try:
        st = path.stat()
    except OSError:
        return spec
    return f"{spec}|{st.st_size}|{st.st_mtime_ns}"


def _client_tasks(specs: Iterable[str], plans: list[GroupPlan], load_fn: Callable,
                  report: SweepReport, on_unreadable: Callable,
                  bar: "_Progress") -> Iterator[tuple[tuple, GroupPlan, str]]:
    """Tasks whose record is read here and shipped to the worker (no shared files needed)."""
    for spec in specs:
        stamp = source_stamp(spec)
        todo = [p for p in plans if stamp not in p.stamps]
        _skip(report, bar, len(plans) - len(todo))
        if not todo:
            continue
        try:
            record = load_fn(spec)
        except Exception as exc:  # noqa: BLE001 - stored as failed, as on the workers
            key = unreadable_key(spec)
            for plan in todo:
                on_unreadable(plan, RecordOutcome.failure(key, exc, {"source": spec},
                                                          stamp=stamp))
            continue
        key = record.content_hash()
        for plan in todo:
            if key in plan.done or key in plan.submitted:
                _skip(report, bar, 1)  # the same content under another name
                continue
            plan.submitted.add(key)
            plan.stamps.add(stamp)
            yield (run_task, record, stamp, key), plan, key


def _worker_tasks(specs: Iterable[str], plans: list[GroupPlan], load_fn: Callable,
                  report: SweepReport, bar: "_Progress") -> Iterator[tuple[tuple, GroupPlan, str]]:
    """Tasks whose record the worker reads itself (the client only stats the file)."""
    for spec in specs:
        stamp = source_stamp(spec)
        for plan in plans:
            if stamp in plan.stamps:
                _skip(report, bar, 1)
                continue
            plan.stamps.add(stamp)
            yield (run_spec_task, spec, stamp, load_fn), plan, stamp


def _skip(report: SweepReport, bar: "_Progress", n: int) -> None:
    report.n_skipped += n
    for _ in range(n):
        bar.skip()


def run_sweep(cfg, store_path: str | os.PathLike, specs: list[str], *,
              grid: list[dict] | None = None, scheduler: str | None = None,
              n_workers: int = 2, window: int | None = None, retries: int = 2,
              flush_records: int = 2048, flush_seconds: float = 10.0, progress: bool = False,
              run_fn: RunFn = default_run, context_fn: ContextFn = default_context,
              load_fn: Callable = default_load, database_hash: str | None = None,
              load_on: str = "worker", client=None,
              records_per_task: int = DEFAULT_RECORDS_PER_TASK) -> SweepReport:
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
    scheduler : str, optional
        Address of a running dask scheduler; None starts a LocalCluster of ``n_workers``.
    window : int, optional
        Records in flight at once (default 4 tasks per worker): bounds the client's memory.
    retries : int
        Extra attempts of a task that fails outright on the cluster.
    flush_records, flush_seconds : int, float
        Commit buffered results every so many records or seconds, whichever comes first
        (a commit costs the client about 0.15–0.4 s almost whatever its size; a kill loses at
        most the uncommitted results, which the next run recomputes).
    progress : bool
        Show a progress bar on stderr.
    run_fn, context_fn, load_fn : callable
        The unit of work, the per-worker context and the record loader (defaults: the
        study's ``run_record``, the configuration's database, ``load_record``).
    database_hash : str, optional
        Content hash of the database (default: load it here and hash it).
    load_on : {"worker", "client"}
        Where records are read. ``"worker"`` (default): each worker reads its record, the
        client only stats the files (fast, but the workers must see the files: same machine
        or a shared file system). ``"client"``: the client reads each record and ships it
        (for workers without access to the data).
    client : distributed.Client, optional
        Use this client instead of creating one (``scheduler`` and ``n_workers`` ignored).
    records_per_task : int
        Whole records per dask task (default 4). Each record is still run, stored, failed
        and skipped on its own; more than one per task spreads dask's per-task cost (≈ 10 ms
        of CPU across client, scheduler and worker here, half a record's compute) over
        several records. 1 gives one task per record.

    Returns
    -------
    SweepReport
    """
    from wectune import __version__

    t0 = time.perf_counter()
    if isinstance(records_per_task, bool) or not isinstance(records_per_task, int) \
            or records_per_task < 1:
        raise ConfigError(f"records_per_task must be a whole number ≥ 1, got "
                          f"{records_per_task!r}")
    if database_hash is None:
        database_hash = _database_hash(cfg)
    cfgs = [(cfg, {})] if not grid else [(apply_grid_point(cfg, p), p) for p in grid]
    store = SweepStore(store_path)
    before = [g.name for g in store.groups()]
    plans, new_groups = plan_groups(store, cfgs, database_hash, __version__)
    report = SweepReport(store=str(store_path), groups=[p.group.name for p in plans],
                         new_groups=new_groups, groups_before=before,
                         n_tasks=len(specs) * len(plans))
    bar = _Progress(progress, total=len(specs) * len(plans))
    last_flush = [time.perf_counter()]

    def flush(force: bool = False) -> None:
        pending = sum(len(p.buffer) for p in plans)
        if not pending:
            return
        if not force and pending < flush_records and \
                time.perf_counter() - last_flush[0] < flush_seconds:
            return
        for plan in plans:
            if plan.buffer:
                plan.group.append(plan.buffer)
                plan.buffer = []
        last_flush[0] = time.perf_counter()

    def accept(plan: GroupPlan, outcome: RecordOutcome) -> None:
        plan.submitted.discard(outcome.key)
        if outcome.key in plan.done:
            # the same content under another name, found by the worker: stored once
            report.n_skipped += 1
            bar.skip()
            return
        plan.done.add(outcome.key)
        plan.buffer.append(outcome)
        if outcome.status == "ok":
            report.n_done += 1
        else:
            report.n_failed += 1
        bar.advance(outcome.status != "ok")
        flush()

    try:
        if load_on == "client":
            tasks = _client_tasks(specs, plans, load_fn, report, accept, bar)
        elif load_on == "worker":
            tasks = _worker_tasks(specs, plans, load_fn, report, bar)
        else:
            raise ConfigError(f"load_on must be 'worker' or 'client', got {load_on!r}")
        first = next(tasks, None)
        if first is not None:  # nothing to run: no cluster to start
            with contextlib.ExitStack() as stack:
                if client is None:
                    client = stack.enter_context(dask_client(scheduler, n_workers))
                _drive(client, itertools.chain([first], tasks), accept, report, window,
                       retries, run_fn, context_fn, records_per_task=records_per_task)
    finally:
        # Results that arrived are valid whatever stopped the sweep: commit them.
        try:
            flush(force=True)
        finally:
            bar.close()
            report.elapsed_s = time.perf_counter() - t0
    return report


def run_bundle(fn: Callable, arg_tuples: list[tuple], cfg, run_fn: RunFn,
               context_fn: ContextFn) -> list[RecordOutcome]:
    """One dask task: a few whole records, each run by ``fn`` on its own.

    Each record keeps its own outcome (a failing record does not fail the others, see
    :func:`run_task`); bundling only spreads dask's fixed cost per task over several records.
    """
    return [fn(*args, cfg, run_fn, context_fn) for args in arg_tuples]


def _drive(client, tasks: Iterator, accept: Callable, report: SweepReport, window: int | None,
           retries: int, run_fn: RunFn, context_fn: ContextFn,
           records_per_task: int = 1) -> None:
    """Keep at most ``window`` records in flight; hand each outcome to ``accept`` as it lands.

    Records go to dask in tasks of ``records_per_task`` whole records, submitted in batches
    (one ``client.map`` per batch) and fetched in batches (one ``client.gather`` per batch of
    completions): on this kind of machine a dask task costs the client, scheduler and worker
    about 10 ms of CPU in all, half the compute of a record (benchmarks/README.md).
    """
    from distributed import as_completed

    if window is None:
        n_workers = max(1, len(client.scheduler_info(n_workers=-1).get("workers", {})))
        window = 4 * records_per_task * n_workers
    window = max(window, records_per_task)
    # Refill when a quarter of the window is free: the workers keep ≥ 3/4 of it queued.
    refill = max(records_per_task, window // 4)
    inflight: dict[str, tuple[Any, GroupPlan, list[tuple[str, str]]]] = {}
    n_inflight = [0]   # records
    ac = as_completed()
    exhausted = [False]

    def top_up(force: bool = False) -> None:
        room = window - n_inflight[0]
        if exhausted[0] or room <= 0 or (room < refill and not force):
            return
        items = list(itertools.islice(tasks, room))
        if len(items) < room:
            exhausted[0] = True
        # bundles never mix functions or configurations (a grid sweep has several)
        groups: dict[tuple, list] = {}
        for (fn, *args), plan, ident in items:
            groups.setdefault((fn, id(plan)), []).append((tuple(args), plan, ident))
        for (fn, _), members in groups.items():
            plan = members[0][1]
            bundles = [members[i:i + records_per_task]
                       for i in range(0, len(members), records_per_task)]
            keys = [f"wectune-record-{plan.config_hash[:12]}-" + hashlib.sha256(
                "\0".join(ident for _, _, ident in b).encode()).hexdigest()[:24]
                for b in bundles]
            futs = client.map(run_bundle, [fn] * len(bundles),
                              [[args for args, _, _ in b] for b in bundles],
                              cfg=plan.cfg, run_fn=run_fn, context_fn=context_fn, key=keys,
                              retries=retries, pure=False)
            for fut, b in zip(futs, bundles):
                # args[1] is the source stamp of the record (see _client/_worker_tasks)
                inflight[fut.key] = (fut, plan, [(ident, args[1]) for args, _, ident in b])
                n_inflight[0] += len(b)
            ac.update(futs)

    def lost(plan: GroupPlan, ident: str, stamp: str, exc: BaseException) -> None:
        # The cluster lost the task (a worker died too often, or it was cancelled): not
        # stored, so the next run does it.
        plan.submitted.discard(ident)
        plan.stamps.discard(stamp)
        report.n_lost += 1
        report.lost.append(f"{stamp}: {type(exc).__name__}: {exc}")
        log.warning("task for %s lost: %s", stamp, exc)

    try:
        top_up(force=True)
        for done in ac.batches():
            finished = [f for f in done if f.status == "finished"]
            results = client.gather(finished, errors="skip") if finished else []
            if len(results) == len(finished):
                by_key = dict(zip((f.key for f in finished), results))
            else:
                # a result vanished between completion and gather: fetch one by one
                by_key = {}
                for f in finished:
                    with contextlib.suppress(Exception):
                        by_key[f.key] = f.result()
            for fut in done:
                _, plan, members = inflight.pop(fut.key)
                n_inflight[0] -= len(members)
                outcomes = by_key.get(fut.key)
                if isinstance(outcomes, list) and len(outcomes) == len(members) and all(
                        isinstance(o, RecordOutcome) for o in outcomes):
                    for outcome in outcomes:
                        accept(plan, outcome)
                else:
                    try:
                        exc = fut.exception() if fut.status == "error" else None
                    except Exception as e:  # noqa: BLE001 - cancelled: its reason
                        exc = e
                    if exc is None:
                        exc = RuntimeError(f"task {fut.status}")
                    for ident, stamp in members:
                        lost(plan, ident, stamp, exc)
                fut.release()
            top_up(force=not inflight)
    finally:
        for fut, *_ in list(inflight.values()):
            fut.cancel()


def _database_hash(cfg) -> str:
    from wectune.hydro import load_database

    db = load_database(None if cfg.database == "shipped" else cfg.database)
    return db.content_hash()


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
    """
    store = SweepStore(path, create=False, read_only=True)
    groups = [store.find(group)] if group is not None else store.groups()
    if not groups:
        raise DataError(f"{path}: the sweep store holds no results yet")
    parts = [summarize_group(store, g) for g in groups]
    return {"store": str(path),
            "records_done": sum(p["records_done"] for p in parts),
            "records_failed": sum(p["records_failed"] for p in parts),
            "records_superseded": sum(p["records_superseded"] for p in parts),
            "groups": parts}


def open_sweep(path: str | os.PathLike, group: str | None = None, *, only_ok: bool = False):
    """A group of a sweep store as an xarray Dataset along ``record`` (committed records)."""
    store = SweepStore(path, create=False, read_only=True)
    return store.find(group).to_dataset(store.path, only_ok=only_ok)
