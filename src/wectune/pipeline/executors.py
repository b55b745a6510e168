"""Executors: where the per-record tasks run.

Two backends of one interface. :class:`LocalExecutor` runs tasks in this process or in a pool
of forked worker processes (the study); :class:`DaskExecutor` runs them on a dask.distributed
cluster, local or remote (the sweep). Both take :class:`Job` items and hand each
:class:`~wectune.pipeline.outcome.RecordOutcome` to a callback as it lands; both run the same
:func:`~wectune.pipeline.tasks.execute`, so a record fails on its own in the same way
everywhere. :class:`Progress` is the one progress bar of both.
"""
from __future__ import annotations

import contextlib
import hashlib
import itertools
import logging
import os
import signal
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Iterator

from wectune.errors import ConfigError
from wectune.pipeline.cases import CaseSet
from wectune.pipeline.outcome import RecordOutcome
from wectune.pipeline.tasks import ContextSpec, RecordTask, ResultCache, execute

log = logging.getLogger(__name__)

#: The only interface the local cluster of a sweep listens on.
LOOPBACK = "127.0.0.1"
#: Whole records per dask task (see :class:`DaskExecutor`).
DEFAULT_RECORDS_PER_TASK = 4


@dataclass(frozen=True, eq=False)
class Job:
    """One record under one configuration.

    Attributes
    ----------
    task : RecordTask
    cases : CaseSet
    context : ContextSpec
        The body, built on the worker.
    configuration_key : str
        :func:`~wectune.pipeline.identity.configuration_key` of (cases, body, code).
    tag : Any
        The driver's own reference (e.g. its store group), handed back with the outcome.
    """

    task: RecordTask
    cases: CaseSet
    context: ContextSpec
    configuration_key: str
    tag: Any = None


#: ``on_outcome(job, outcome)``: called in the driver for every finished job.
OnOutcome = Callable[[Job, RecordOutcome], None]
#: ``on_lost(job, exc)``: a job the cluster lost (not run; the next run does it).
OnLost = Callable[[Job, BaseException], None]


class Progress:
    """Rich progress bar on stderr with ok / failed counts and the rate (quiet if disabled).

    Parameters
    ----------
    enabled : bool
    total : int
        Records expected.
    what : str
        Label in front of the bar (``"study"``, ``"sweep"``).
    """

    def __init__(self, enabled: bool, total: int, what: str = "records") -> None:
        self._progress = None
        self._t0 = time.perf_counter()
        self.ok = 0
        self.failed = 0
        self.total = total
        if not enabled:
            return
        from rich.console import Console
        from rich.progress import (BarColumn, MofNCompleteColumn, Progress as RichProgress,
                                   TextColumn, TimeElapsedColumn, TimeRemainingColumn)

        self._progress = RichProgress(
            TextColumn(f"[bold]{what}[/]"), BarColumn(), MofNCompleteColumn(),
            TextColumn("ok [green]{task.fields[ok]}[/] failed [red]{task.fields[failed]}[/]"),
            TextColumn("{task.fields[rate]:.2f} rec/s"), TimeElapsedColumn(),
            TextColumn("eta"), TimeRemainingColumn(),
            console=Console(stderr=True), transient=False)
        self._task = self._progress.add_task(what, total=total, ok=0, failed=0, rate=0.0)
        self._progress.start()

    def advance(self, failed: bool) -> None:
        """One record finished."""
        if failed:
            self.failed += 1
        else:
            self.ok += 1
        if self._progress is not None:
            elapsed = time.perf_counter() - self._t0
            rate = (self.ok + self.failed) / elapsed if elapsed > 0 else 0.0
            self._progress.update(self._task, advance=1, ok=self.ok, failed=self.failed,
                                  rate=rate)

    def skip(self, n: int = 1) -> None:
        """``n`` records fewer to run (already done)."""
        self.total -= n
        if self._progress is not None:
            self._progress.update(self._task, total=self.total)

    def close(self) -> None:
        if self._progress is not None:
            self._progress.stop()
            self._progress = None

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# ---------------------------------------------------------------------------------------------
# local: this process or a pool of forked processes

_WORKER: dict = {}


def die_with_parent(parent_pid: int) -> None:
    """End this process when ``parent_pid``, its parent, dies, however it dies.

    A pool worker blocks on its task queue; if its driver is SIGKILLed nothing tells it to
    stop, and it would live on holding its memory. On Linux the kernel sends the worker
    SIGKILL when its parent dies (``prctl(PR_SET_PDEATHSIG)``); elsewhere a daemon thread
    checks the parent every second. A parent already gone (it died before this ran) ends the
    worker at once.
    """
    if _set_pdeathsig(signal.SIGKILL):
        if os.getppid() != parent_pid:
            os._exit(1)
        return
    import threading

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(1.0)
        os._exit(1)

    if os.getppid() != parent_pid:
        os._exit(1)
    threading.Thread(target=watch, name="wectune-parent-watch", daemon=True).start()


def _set_pdeathsig(sig: int) -> bool:
    if not sys.platform.startswith("linux"):
        return False
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        return libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _worker_init(cache_folder, task_fn, parent_pid: int) -> None:
    # A worker ends with its driver, even a SIGKILLed one.
    die_with_parent(parent_pid)
    # The driver handles Ctrl-C and stops the pool; a worker must not die half-way on its own.
    # SIGTERM (a batch system ending the job, often sent to the whole process group) keeps
    # its default in a worker: the worker just ends, and the driver's handler stops the pool.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _WORKER["cache"] = None if cache_folder is None else ResultCache(cache_folder)
    _WORKER["task_fn"] = task_fn


def _run_job(task: RecordTask, cases: CaseSet, context: ContextSpec,
             configuration_key: str) -> RecordOutcome:
    return _WORKER["task_fn"](task, cases, context, configuration_key=configuration_key,
                              cache=_WORKER.get("cache"))


def _noop() -> None:
    return None


class LocalExecutor:
    """Tasks in this process (``jobs == 1``) or in ``jobs`` forked worker processes.

    Workers are forked (POSIX) so they inherit the imported modules, the compiled kernels and
    the contexts already loaded, instead of importing and loading them again (which costs more
    than a default study's records); all are started by :meth:`start`, before any other
    thread of this process runs. Use as a context manager, or call :meth:`start` and
    :meth:`stop`.

    Parameters
    ----------
    jobs : int
        Worker processes (1: this process).
    cache : ResultCache, optional
        Per-record results reused across runs.
    task_fn : callable
        The per-record task (default :func:`~wectune.pipeline.tasks.execute`).
    """

    def __init__(self, jobs: int = 1, *, cache: ResultCache | None = None,
                 task_fn: Callable = execute) -> None:
        if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
            raise ConfigError(f"jobs must be a whole number >= 1, got {jobs!r}")
        self.jobs = jobs
        self.cache = cache
        self.task_fn = task_fn
        self.pool: ProcessPoolExecutor | None = None

    def start(self) -> "LocalExecutor":
        """Start the worker processes now (no-op for one job)."""
        if self.jobs > 1 and self.pool is None:
            import multiprocessing

            method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
            folder = None if self.cache is None else self.cache.folder
            self.pool = ProcessPoolExecutor(max_workers=self.jobs,
                                            mp_context=multiprocessing.get_context(method),
                                            initializer=_worker_init,
                                            initargs=(folder, self.task_fn, os.getpid()))
            # launch the workers now, from this thread: PR_SET_PDEATHSIG fires when the
            # thread that forked a worker ends, so it must be one that lives as long as the
            # pool (the driver's main thread)
            self.pool.submit(_noop).result()
        return self

    def stop(self, *, abort: bool = False) -> None:
        """Shut the pool down; ``abort`` also terminates workers still running."""
        pool, self.pool = self.pool, None
        if pool is None:
            return
        if abort:
            pool.shutdown(wait=False, cancel_futures=True)
            for proc in list((getattr(pool, "_processes", None) or {}).values()):
                proc.terminate()
        else:
            pool.shutdown(wait=True)

    def __enter__(self) -> "LocalExecutor":
        return self.start()

    def __exit__(self, exc_type, *exc) -> None:
        self.stop(abort=exc_type is not None)

    def run(self, jobs: Iterable[Job], on_outcome: OnOutcome,
            on_lost: OnLost | None = None) -> None:
        """Run ``jobs``; ``on_outcome`` gets each outcome as it finishes (any order).

        A pool worker that dies takes its job with it: reported to ``on_lost`` (or raised
        when there is none).
        """
        if self.pool is None:
            for job in jobs:
                on_outcome(job, self.task_fn(job.task, job.cases, job.context,
                                             configuration_key=job.configuration_key,
                                             cache=self.cache))
            return
        futures = {self.pool.submit(_run_job, j.task, j.cases, j.context,
                                    j.configuration_key): j for j in jobs}
        pending = set(futures)
        try:
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in finished:
                    job = futures[f]
                    exc = f.exception()
                    if exc is None:
                        on_outcome(job, f.result())
                    elif on_lost is not None:
                        on_lost(job, exc)
                    else:
                        raise exc
        except BaseException:
            self.stop(abort=True)
            raise

    def submit(self, fn: Callable, *args):
        """A future of ``fn(*args)`` (``concurrent.futures`` interface, for the figures)."""
        if self.pool is None:
            from concurrent.futures import Future

            fut: Future = Future()
            try:
                fut.set_result(fn(*args))
            except BaseException as exc:  # noqa: BLE001 - handed to the caller via result()
                fut.set_exception(exc)
            return fut
        return self.pool.submit(fn, *args)


# ---------------------------------------------------------------------------------------------
# dask.distributed


@contextlib.contextmanager
def dask_client(scheduler: str | None, n_workers: int) -> Iterator[Any]:
    """A dask Client: on ``scheduler`` (``tcp://HOST:PORT``), or on a new LocalCluster.

    The LocalCluster has ``n_workers`` worker processes with one thread each (the per-record
    work holds the GIL in numba and numpy loops, so threads would not run in parallel).
    """
    from wectune._optional import require

    require("distributed", "sweep", "a sweep on Dask")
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
    # dask's nanny also exports MALLOC_TRIM_THRESHOLD_=65536 to its workers. That switches
    # off glibc's adaptive mmap threshold, so every array above 128 KiB (a simulation's
    # series) is mmapped and page-faulted afresh (benchmarks/README.md). None unsets it
    # (dask's documented override); the workers keep the nanny's one-thread BLAS settings.
    with dask.config.set({"distributed.worker.profile.enabled": False,
                          "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
        # Without a dashboard the scheduler still serves its small HTTP API (no
        # authentication), on port 8787 of every interface unless told otherwise: it listens
        # on the loopback interface only, on a random port (no "port already in use" warning
        # when another Dask, a notebook's say, holds 8787). The scheduler, nannies and
        # workers listen on the loopback interface too. A cluster meant to be reached from
        # other machines is started separately and given with --scheduler (docs/sweeps.md).
        cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                               host=LOOPBACK, dashboard_address=None,
                               silence_logs=logging.ERROR,
                               scheduler_kwargs={"dashboard_address": f"{LOOPBACK}:0"})
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


def run_bundle(tasks: list[RecordTask], cases: CaseSet, context: ContextSpec,
               configuration_key: str, task_fn: Callable = execute) -> list[RecordOutcome]:
    """One dask task: a few whole records of one configuration, each run on its own.

    Each record keeps its own outcome (a failing record does not fail the others);
    bundling only spreads dask's fixed cost per task over several records.
    """
    return [task_fn(task, cases, context, configuration_key=configuration_key)
            for task in tasks]


class DaskExecutor:
    """Tasks on a dask.distributed cluster.

    The driver keeps at most ``window`` records in flight (bounding its memory) and hands each
    outcome to the callback as it lands. Records go to dask in tasks of ``records_per_task``
    whole records of one configuration, submitted in batches (one ``client.map`` per batch)
    and fetched in batches (one ``client.gather`` per batch of completions): a dask task costs
    the client, scheduler and worker a fixed amount of CPU comparable to a record's compute
    (benchmarks/README.md). A worker that dies has its tasks rerun elsewhere by the scheduler
    (``retries`` more for tasks that fail outright); a task lost despite that goes to
    ``on_lost``.

    Parameters
    ----------
    client : distributed.Client, optional
        Use this client; otherwise one is made on ``scheduler`` or on a LocalCluster of
        ``n_workers`` processes when :meth:`run` has work.
    scheduler : str, optional
        Address of a running scheduler.
    n_workers : int
        Local worker processes (without ``client`` or ``scheduler``).
    window : int, optional
        Records in flight at once (default 4 tasks per worker).
    retries : int
        Extra attempts of a task that fails outright on the cluster.
    records_per_task : int
        Whole records per dask task (default 4; 1 gives one task per record).
    task_fn : callable
        The per-record task (default :func:`~wectune.pipeline.tasks.execute`).
    """

    def __init__(self, *, client=None, scheduler: str | None = None, n_workers: int = 2,
                 window: int | None = None, retries: int = 2,
                 records_per_task: int = DEFAULT_RECORDS_PER_TASK,
                 task_fn: Callable = execute) -> None:
        if isinstance(records_per_task, bool) or not isinstance(records_per_task, int) \
                or records_per_task < 1:
            raise ConfigError(f"records_per_task must be a whole number ≥ 1, got "
                              f"{records_per_task!r}")
        if window is not None and (isinstance(window, bool) or not isinstance(window, int)
                                   or window < 1):
            raise ConfigError(f"window must be a whole number ≥ 1, got {window!r}")
        self.client = client
        self.scheduler = scheduler
        self.n_workers = n_workers
        self.window = window
        self.retries = retries
        self.records_per_task = records_per_task
        self.task_fn = task_fn

    def run(self, jobs: Iterable[Job], on_outcome: OnOutcome,
            on_lost: OnLost | None = None) -> None:
        """Run ``jobs``; no cluster is started when there is nothing to run."""
        jobs = iter(jobs)
        first = next(jobs, None)
        if first is None:
            return
        jobs = itertools.chain([first], jobs)
        with contextlib.ExitStack() as stack:
            client = self.client
            if client is None:
                client = stack.enter_context(dask_client(self.scheduler, self.n_workers))
            self._drive(client, jobs, on_outcome, on_lost or _raise_lost)

    def _drive(self, client, jobs: Iterator[Job], on_outcome: OnOutcome,
               on_lost: OnLost) -> None:
        from distributed import as_completed

        per_task = self.records_per_task
        window = self.window
        if window is None:
            n_workers = max(1, len(client.scheduler_info(n_workers=-1).get("workers", {})))
            window = 4 * per_task * n_workers
        window = max(window, per_task)
        # Refill when a quarter of the window is free: the workers keep ≥ 3/4 of it queued.
        refill = max(per_task, window // 4)
        inflight: dict[str, tuple[Any, list[Job]]] = {}
        n_records = 0         # records in flight
        exhausted = False     # every job has been submitted
        rewaits: dict[str, int] = {}   # times a future whose result was lost was waited for again
        ac = as_completed()

        def top_up(force: bool = False) -> None:
            nonlocal n_records, exhausted
            room = window - n_records
            if exhausted or room <= 0 or (room < refill and not force):
                return
            items = list(itertools.islice(jobs, room))
            if len(items) < room:
                exhausted = True
            # bundles never mix configurations (a grid sweep has several)
            by_config: dict[int, list[Job]] = {}
            for job in items:
                by_config.setdefault(id(job.cases), []).append(job)
            for members in by_config.values():
                head = members[0]
                bundles = [members[i:i + per_task] for i in range(0, len(members), per_task)]
                keys = [f"wectune-record-{head.configuration_key[:12]}-" + hashlib.sha256(
                    "\0".join(j.task.stamp or j.task.spec for j in b).encode()
                ).hexdigest()[:24] for b in bundles]
                futs = client.map(run_bundle, [[j.task for j in b] for b in bundles],
                                  cases=head.cases, context=head.context,
                                  configuration_key=head.configuration_key,
                                  task_fn=self.task_fn, key=keys, retries=self.retries,
                                  pure=False)
                for fut, b in zip(futs, bundles):
                    inflight[fut.key] = (fut, b)
                    n_records += len(b)
                ac.update(futs)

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
                    if fut.key not in by_key and fut.status in ("lost", "pending") \
                            and rewaits.get(fut.key, 0) <= self.retries:
                        # Its result lived on a worker that died after the task finished:
                        # the scheduler computes it again for this future, so wait again.
                        rewaits[fut.key] = rewaits.get(fut.key, 0) + 1
                        ac.add(fut)
                        continue
                    _, members = inflight.pop(fut.key)
                    n_records -= len(members)
                    outcomes = by_key.get(fut.key)
                    if isinstance(outcomes, list) and len(outcomes) == len(members) and all(
                            isinstance(o, RecordOutcome) for o in outcomes):
                        for job, outcome in zip(members, outcomes):
                            on_outcome(job, outcome)
                    else:
                        try:
                            exc = fut.exception() if fut.status == "error" else None
                        except Exception as e:  # noqa: BLE001 - cancelled: its reason
                            exc = e
                        if exc is None:
                            exc = RuntimeError(f"task {fut.status}")
                        for job in members:
                            on_lost(job, exc)
                    fut.release()
                top_up(force=not inflight)
        finally:
            for fut, _ in list(inflight.values()):
                fut.cancel()


def _raise_lost(job: Job, exc: BaseException) -> None:
    raise exc
