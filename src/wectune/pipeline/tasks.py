"""One record's task: load it, run every case, give back a :class:`RecordOutcome`.

:func:`execute` is what every executor runs for a record, in this process, in a pool worker
or on a Dask worker. A record fails on its own: anything raised while reading or running it
becomes a failed outcome with the exception's type and message, and the other records go on.
"""
from __future__ import annotations

import contextlib
import hashlib
import os
import pickle
import time
from dataclasses import dataclass
from pathlib import Path

from wectune.pipeline.cases import CaseSet
from wectune.pipeline.context import DEFAULT_RADIATION_REL_TOL, load_context
from wectune.pipeline.identity import result_key
from wectune.pipeline.outcome import RecordOutcome


@dataclass(frozen=True)
class ContextSpec:
    """How a worker builds its :class:`~wectune.pipeline.context.Context` (picklable)."""

    database: str | None = None
    radiation_rel_tol: float = DEFAULT_RADIATION_REL_TOL

    def load(self):
        return load_context(self.database, radiation_rel_tol=self.radiation_rel_tol)


@dataclass(frozen=True)
class RecordTask:
    """One record to run.

    Attributes
    ----------
    spec : str
        Its record spec (``wectune.waves.load_record``), or its source when ``record`` is
        given.
    label : str or None
        Its label (default from the source).
    detail : bool
        Also keep the time series the figures need.
    stamp : str
        The source's stamp (:func:`source_stamp`), stored with the result.
    record : SeaRecord or None
        The record itself, when the driver has read it (workers without the files).
    """

    spec: str
    label: str | None = None
    detail: bool = False
    stamp: str = ""
    record: object = None


def source_stamp(spec: str) -> str:
    """Identity of a record's source without reading it: the spec, and for a file its size
    and modification time (a changed file gets a new stamp and is read again)."""
    path = Path(spec.partition("#")[0])
    try:
        st = path.stat()
    except OSError:
        return spec
    return f"{spec}|{st.st_size}|{st.st_mtime_ns}"


def unreadable_key(spec: str) -> str:
    """Key of a record that could not be read: the spec and the bytes of its file."""
    h = hashlib.sha256(b"unreadable\0" + spec.encode())
    path = Path(spec.partition("#")[0])
    with contextlib.suppress(OSError):
        if path.is_file():
            h.update(path.read_bytes())
    return h.hexdigest()


class ResultCache:
    """Per-record results on disk, keyed by :func:`~wectune.pipeline.identity.result_key`.

    Parameters
    ----------
    folder : path, optional
        Default: ``$WECTUNE_CACHE_DIR/study`` or the user cache folder
        (``$XDG_CACHE_HOME/wectune/study``).
    """

    def __init__(self, folder: str | os.PathLike | None = None) -> None:
        self.folder = Path(folder) if folder is not None else default_cache_dir()

    def load(self, key: str) -> RecordOutcome | None:
        try:
            with open(self.folder / f"{key}.pkl", "rb") as fh:
                outcome = pickle.load(fh)
        except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError,
                TypeError, ValueError):
            return None
        return outcome if isinstance(outcome, RecordOutcome) and outcome.ok else None

    def store(self, key: str, outcome: RecordOutcome) -> None:
        from wectune.io import write_bytes_atomic

        try:
            write_bytes_atomic(self.folder / f"{key}.pkl", pickle.dumps(outcome, protocol=5))
        except OSError:
            pass  # a cache that cannot be written only costs time on the next run


def default_cache_dir() -> Path:
    """Folder of the per-record cache: ``study/`` in :func:`wectune.io.user_cache_dir`."""
    from wectune.io import user_cache_dir

    return user_cache_dir() / "study"


def execute(task: RecordTask, cases: CaseSet, context, *, configuration_key: str = "",
            cache: ResultCache | None = None, load=None, run=None) -> RecordOutcome:
    """Read a record, run every case on it, and give back its outcome (never raises for the
    record's own failures).

    Parameters
    ----------
    task : RecordTask
    cases : CaseSet
    context : Context or ContextSpec
        The body (a spec is loaded here; a process loads each database once).
    configuration_key : str
        :func:`~wectune.pipeline.identity.configuration_key` of (cases, body, code), for the
        cache.
    cache : ResultCache, optional
        Read and write per-record results.
    load, run : callable, optional
        The record reader (default :func:`wectune.waves.load_record`) and the per-record work
        (default :func:`wectune.pipeline.run_record`); tests of the machinery replace them.
    """
    from wectune.pipeline.record import mean_after, record_info, run_record
    from wectune.waves import load_record

    load = load_record if load is None else load
    run = run_record if run is None else run
    start = time.perf_counter()
    if isinstance(context, ContextSpec):
        context = context.load()  # not guarded: without a body no record can run
    try:
        record = task.record if task.record is not None else load(task.spec)
    except Exception as exc:  # noqa: BLE001 - any reader failure fails this record only
        return RecordOutcome.failure(unreadable_key(task.spec), exc,
                                     {"record_source": task.spec,
                                      "record_label": task.label or ""},
                                     stamp=task.stamp)
    key = record.content_hash()
    ckey = None
    if cache is not None:
        ckey = result_key(key, configuration_key, label=task.label or "", detail=task.detail)
        hit = cache.load(ckey)
        if hit is not None:
            hit.stamp, hit.cached = task.stamp, True
            hit.elapsed_s = time.perf_counter() - start
            return hit
    try:
        result = run(record, cases, context, label=task.label, detail=task.detail)
        outcome = RecordOutcome.from_dataset(result.dataset, stamp=task.stamp,
                                             detail=result.detail)
    except Exception as exc:  # noqa: BLE001 - any failure of one record is stored, with its type
        info = record_info(record, label=task.label,
                           mean_after_s=mean_after(cases.mean_after_s, record))
        return RecordOutcome.failure(key, exc, info, stamp=task.stamp)
    outcome.elapsed_s = time.perf_counter() - start
    if cache is not None and ckey is not None:
        cache.store(ckey, outcome)
    return outcome
