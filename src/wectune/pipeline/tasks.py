"""One record's task: load it, run every case, give back a :class:`RecordOutcome`.

:func:`execute` is what every executor runs for a record, in this process, in a pool worker
or on a Dask worker. A record fails on its own: anything raised while reading or running it
becomes a failed outcome with the exception's type and message, and the other records go on.
"""
from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wectune.pipeline.cases import CaseSet
from wectune.pipeline.context import DEFAULT_RADIATION_REL_TOL, load_context
from wectune.pipeline.identity import result_key
from wectune.pipeline.outcome import RecordOutcome


@dataclass(frozen=True)
class ContextSpec:
    """How a worker builds its :class:`~wectune.pipeline.context.Context` (picklable)."""

    database: str | None = None
    radiation_rel_tol: float = DEFAULT_RADIATION_REL_TOL
    #: characteristic width of the CWR, m, over the database's own (None: the database's)
    width_m: float | None = None

    def load(self):
        return load_context(self.database, radiation_rel_tol=self.radiation_rel_tol,
                            width_m=self.width_m)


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

    The cache folder may be writable by others than the user (a shared or planted folder),
    so nothing read from it can execute code: an entry is plain data, two files:

    - ``<key>.json``: ``{"format", "key", "blob"}``, the result key and the sha256 of the blob;
    - ``<sha256>.npz``: the outcome's arrays (read with ``allow_pickle=False``) and its
      manifest (identity, status, dimensions, units: JSON in a ``uint8`` member).

    An entry is used only when its index names its own key, the blob's bytes hash to the
    name the index gives, and the manifest names the key again; anything else (a damaged,
    foreign or planted file, a pickle of an older wectune) is a miss and the record is
    computed again. Only successful outcomes are stored.

    Parameters
    ----------
    folder : path, optional
        Default: ``$WECTUNE_CACHE_DIR/study`` or the user cache folder
        (``$XDG_CACHE_HOME/wectune/study``).
    """

    #: Version of the entry layout; entries of another version are misses.
    FORMAT = 1

    def __init__(self, folder: str | os.PathLike | None = None) -> None:
        self.folder = Path(folder) if folder is not None else default_cache_dir()

    def load(self, key: str) -> RecordOutcome | None:
        """The outcome cached under ``key``, or None (missing, damaged or not ours)."""
        if not _is_hex_digest(key):
            return None
        try:
            index = json.loads((self.folder / f"{key}.json").read_text(encoding="utf-8"))
            if not (isinstance(index, dict) and index.get("format") == self.FORMAT
                    and index.get("key") == key and _is_hex_digest(index.get("blob"))):
                return None
            blob = (self.folder / f"{index['blob']}.npz").read_bytes()
            if hashlib.sha256(blob).hexdigest() != index["blob"]:
                return None
            outcome = _decode_outcome(blob, key)
        except (OSError, ValueError, KeyError, TypeError, IndexError, AttributeError,
                UnicodeDecodeError, zipfile.BadZipFile, EOFError):
            return None
        return outcome if outcome.ok else None

    def store(self, key: str, outcome: RecordOutcome) -> None:
        """Cache a successful ``outcome`` under ``key`` (an outcome holding values that plain
        arrays cannot represent is not cached)."""
        from wectune.io import write_bytes_atomic, write_text_atomic

        if not outcome.ok or not _is_hex_digest(key):
            return
        try:
            blob = _encode_outcome(outcome, key)
        except _NotPlainData:
            return
        digest = hashlib.sha256(blob).hexdigest()
        index = {"format": self.FORMAT, "key": key, "blob": digest}
        try:
            # blob first: an index never names a blob that is not complete
            write_bytes_atomic(self.folder / f"{digest}.npz", blob)
            write_text_atomic(self.folder / f"{key}.json", json.dumps(index))
        except OSError:
            pass  # a cache that cannot be written only costs time on the next run


class _NotPlainData(Exception):
    """A value the cache's plain-data format does not hold."""


def _is_hex_digest(text) -> bool:
    return isinstance(text, str) and len(text) == 64 and \
        all(c in "0123456789abcdef" for c in text)


def _plain(value):
    """A JSON value of a scalar attribute or identity field (else :class:`_NotPlainData`)."""
    if isinstance(value, np.generic):
        value = value.item()
    if value is None or isinstance(value, (str, bool, int, float)):
        return value
    raise _NotPlainData(type(value).__name__)


def _encode_outcome(outcome: RecordOutcome, key: str) -> bytes:
    arrays: dict[str, np.ndarray] = {}

    def put(values) -> dict:
        values = np.asarray(values)
        entry = {"array": f"a{len(arrays)}", "object": values.dtype.kind == "O"}
        if entry["object"]:
            items = values.ravel().tolist()
            if not all(isinstance(v, str) for v in items):
                raise _NotPlainData("object array of non-strings")
            values = np.array(items, dtype=str).reshape(values.shape)
        if values.dtype.hasobject or values.dtype.kind == "V":
            raise _NotPlainData(str(values.dtype))
        arrays[entry["array"]] = values
        return entry

    def variables(items: dict) -> dict:
        return {str(name): {"dims": list(dims), "attrs": {str(k): _plain(v)
                                                          for k, v in attrs.items()},
                            **put(values)}
                for name, (dims, values, attrs) in items.items()}

    manifest = {
        "key": key, "record_key": outcome.key, "status": outcome.status,
        "reason": outcome.reason, "stamp": outcome.stamp, "elapsed_s": outcome.elapsed_s,
        "info": {str(k): _plain(v) for k, v in outcome.info.items()},
        "variables": variables(outcome.variables),
        "static": variables(outcome.static),
        "detail": None,
    }
    if outcome.detail is not None:
        d = outcome.detail
        manifest["detail"] = {
            "attrs": {str(k): _plain(v) for k, v in d.attrs.items()},
            "data": variables({n: (v.dims, v.values, v.attrs) for n, v in d.data_vars.items()}),
            "coords": variables({n: (v.dims, v.values, v.attrs) for n, v in d.coords.items()}),
        }
    text = json.dumps(manifest, allow_nan=True)
    arrays["manifest"] = np.frombuffer(text.encode("utf-8"), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _decode_outcome(blob: bytes, key: str) -> RecordOutcome:
    import xarray as xr

    with np.load(io.BytesIO(blob), allow_pickle=False) as npz:
        manifest = json.loads(npz["manifest"].tobytes().decode("utf-8"))
        if manifest["key"] != key:
            raise ValueError("cache entry of another key")

        def variables(items: dict) -> dict:
            out = {}
            for name, entry in items.items():
                values = npz[entry["array"]]
                if entry["object"]:
                    values = np.array(values.ravel().tolist(), dtype=object).reshape(
                        values.shape)
                out[name] = (tuple(entry["dims"]), values, dict(entry["attrs"]))
            return out

        detail = None
        if manifest["detail"] is not None:
            d = manifest["detail"]
            detail = xr.Dataset(
                {n: xr.Variable(*v) for n, v in variables(d["data"]).items()},
                coords={n: xr.Variable(*v) for n, v in variables(d["coords"]).items()},
                attrs=dict(d["attrs"]))
        return RecordOutcome(key=str(manifest["record_key"]), status=str(manifest["status"]),
                             reason=str(manifest["reason"]), stamp=str(manifest["stamp"]),
                             info=dict(manifest["info"]),
                             variables=variables(manifest["variables"]),
                             static=variables(manifest["static"]), detail=detail,
                             elapsed_s=float(manifest["elapsed_s"]))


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
