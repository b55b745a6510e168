"""The Zarr store of a sweep: per-record results along a ``record`` dimension, written safely.

Layout of ``OUT.zarr`` (store format 3, Zarr format 3)::

    OUT.zarr/
      zarr.json                     root: attrs["wectune_sweep_store"] = 3,
                                    attrs["wectune_groups"] = {group: grid-point parameters},
                                    and the consolidated metadata of every group and array
      cfg-<hash16>/                 one group per configuration (config + database + version)
        attrs["wectune_sweep"]      configuration, its hash, provenance, ``n_committed``
        record      (record)        the records' labels, made unique in slot order
        start_time  (record)        UTC start of the record (datetime64 in xarray; NaT unknown)
        record_key  (record)        content hash of the record (the key of a slot)
        record_status, record_reason, record_source, record_quality, ...   (record)
        estimator, controller, constraint, fmax_N, omega ...   coordinates, stored once
        <metric>    (record, estimator, controller, constraint)
        <statistic> (record)

Reading: every array holds exactly the committed records, so plain xarray works::

    xr.open_zarr("OUT.zarr", group="cfg-...")        # committed records, datetime64 start_time

and :func:`wectune.study.sweep.open_sweep` combines the groups of a parameter grid along a
``param`` dimension.

Commit protocol (one writer, the holder of the store's lock). The root ``zarr.json`` and its
consolidated metadata are the store's committed state: readers go through it (xarray's
``open_zarr`` and ``zarr.open_group`` read the consolidated metadata by default), so they see
each array with its committed length. A flush (1) creates what it needs (a group's folder and
arrays on its first record, new arrays) and grows the arrays of each group it writes to their
new length, (2) writes the new records' chunks, (3) rewrites the root ``zarr.json`` once with
the new shapes and counts — the commit point of every group of the flush at once — and then
(4) each group's own ``zarr.json`` (with its consolidated metadata: ``open_group(path=G)``).
Every file is replaced through a temporary file and an atomic rename (zarr's local store does
this for its own files, :mod:`wectune.io` for the metadata written here), so a kill at any
point leaves the committed state old or new, never mixed: before (3), the new chunks are
beyond the committed lengths and the new folders are not in the metadata (invisible, and the
next writer removes or overwrites them); after (3), the records are committed whole.
Committed slots are never rewritten: a chunk shared by committed and new slots is written
whole with the committed values unchanged.

Creating a store is atomic too: the empty store is written under a temporary name beside the
target and renamed onto it. Groups are created lazily, by the first commit of one of their
records, so a sweep that computes nothing adds nothing.

Recovery: the writer that holds the store's lock (:mod:`wectune.locking`), on opening, removes
what an interrupted writer left outside the committed state (zarr's ``*.partial`` scratch
files, uncommitted group folders and arrays, the temporary folder of an interrupted creation)
and writes every array's and group's own ``zarr.json`` back to its committed state.
"""
from __future__ import annotations

import json
import logging
import os
import re
import shutil
import tempfile
import warnings
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np
import xarray as xr

from wectune._optional import require

zarr = require("zarr", "sweep", "the sweep store")

from wectune.errors import ConfigError, DataError
from wectune.io import write_bytes_atomic
from wectune.pipeline.outcome import RecordOutcome
from wectune.pipeline.schema import RECORD_VARS, make_unique

log = logging.getLogger(__name__)

# While the client writes, zarr's own scratch files (``<name>.<uuid>.partial``, renamed into
# place when complete) are visible to anyone listing the store, and zarr warns about each.
# They are never part of the store; the warning says nothing the user can act on. Only that
# message is silenced (zarr lists in its own thread, so a local catch_warnings would not
# reach it).
warnings.filterwarnings("ignore", message=r"Object at .*\.partial is not recognized as a "
                        r"component of a Zarr hierarchy", category=UserWarning)

#: Version of the store layout written here (1 and 2: stores of earlier wectune versions,
#: refused).
STORE_FORMAT = 3
#: Records per chunk along ``record`` (about 32 kB per float metric of 16 combinations).
RECORD_CHUNK = 256
#: Per-record identity variables (strings) present in every group: the schema's
#: (:data:`wectune.pipeline.schema.RECORD_VARS`) and the source stamp a re-run skips by.
RECORD_TEXT_VARS = tuple(n for n, (u, _) in RECORD_VARS.items() if not u) + ("record_stamp",)
#: Per-record identity variables (numbers) present in every group.
RECORD_NUMBER_VARS = {n: u for n, (u, _) in RECORD_VARS.items() if u}
#: The coordinates along ``record`` written by the store itself.
RECORD_COORDS = ("record", "start_time")
RESERVED_VARS = frozenset(RECORD_TEXT_VARS) | frozenset(RECORD_NUMBER_VARS) | \
    frozenset(RECORD_COORDS)
#: Attribute marking an array as a coordinate stored once (not along ``record``).
STATIC_ATTR = "wectune_static_coordinate"
#: Integer stored for an unknown start time (numpy's NaT).
_NAT = int(np.iinfo(np.int64).min)
_START_TIME_ATTRS = {"units": "microseconds since 1970-01-01T00:00:00",
                     "calendar": "proleptic_gregorian", "_FillValue": _NAT,
                     "long_name": "UTC start of the record (NaT when unknown)"}

#: Name of zarr's scratch file of an interrupted write (``<name>.<uuid4 hex>.partial``).
_ZARR_SCRATCH = re.compile(r".*\.[0-9a-f]{32}\.partial")
#: Name of a configuration group.
_GROUP_NAME = re.compile(r"cfg-[0-9a-f]{16}")

#: Test hook: called with the name of each write step of this module (store creation, group
#: creation, commit) before the step. Tests of crash consistency make it raise at step k.
_fault_hook = None


def _step(name: str) -> None:
    if _fault_hook is not None:
        _fault_hook(name)


def _store_kind(dtype: np.dtype) -> tuple[Any, Any]:
    """Zarr dtype and fill value for an array of numpy ``dtype``."""
    if dtype.kind == "f":
        return "f8", np.nan
    if dtype.kind in "iu":
        # Failed records have no value: -1 marks "none" for the counts the simulator returns.
        return "i8", -1
    if dtype.kind == "b":
        return "bool", False
    if dtype.kind in "USO":
        return str, ""
    raise DataError(f"cannot store values of dtype {dtype} in a sweep store")


def _group_entry(attrs: dict) -> dict:
    return {"zarr_format": 3, "node_type": "group", "attributes": attrs}


def _consolidated(attrs: dict, metadata: dict) -> dict:
    """A group's ``zarr.json`` with consolidated ``metadata`` (flat, relative paths)."""
    return {**_group_entry(attrs),
            "consolidated_metadata": {"kind": "inline", "must_understand": False,
                                      "metadata": {k: metadata[k] for k in sorted(metadata)}}}


def _json_bytes(doc: dict) -> bytes:
    return json.dumps(doc, allow_nan=False).encode()


def _read_json(path: Path) -> dict:
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


def parse_start_time(text: str) -> np.datetime64:
    """An ISO 8601 UTC start time as ``datetime64[us]`` (``NaT`` when empty or unreadable)."""
    text = (text or "").strip()
    if text.endswith("Z"):
        text = text[:-1]
    if text.endswith("+00:00"):
        text = text[:-6]
    if not text:
        return np.datetime64("NaT", "us")
    try:
        return np.datetime64(text, "us")
    except ValueError:
        return np.datetime64("NaT", "us")


class SweepGroup:
    """One configuration's results in a sweep store (see the module docstring).

    Obtained from :meth:`SweepStore.group` (to write) or :meth:`SweepStore.groups` /
    :meth:`SweepStore.find` (to read). A group returned by :meth:`SweepStore.group` for a new
    configuration exists only in memory until its first record is committed.
    """

    def __init__(self, store: "SweepStore", name: str, meta: dict) -> None:
        if not meta:
            raise DataError(f"{store.path}: group {name!r} is not a wectune sweep group")
        self.store = store
        self._name = name
        self.meta = dict(meta)
        # labels and static coordinates already checked (read once, not per record)
        self._known: dict[str, np.ndarray] = {}
        self._keys_cache: set[str] | None = None
        self._labels_cache: list[str] | None = None
        self._zgroup = None

    # -- reading ---------------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self._name

    @property
    def n_committed(self) -> int:
        return int(self.meta["n_committed"])

    @property
    def config_hash(self) -> str:
        return str(self.meta["config_hash"])

    @property
    def exists(self) -> bool:
        """Whether the group is in the store's committed state (False until its first
        record is committed)."""
        return self.name in self.store._flat

    @property
    def parameters(self) -> dict:
        """The parameter-grid point of the group (``{}``: the configuration as given)."""
        return json.loads(self.meta.get("parameters") or "{}")

    def _read(self, var: str) -> list[str]:
        n = self.n_committed
        if n == 0 or not self.exists:
            return []
        arr = zarr.open_array(self.store.path / self.name / var, mode="r", zarr_format=3)
        return [str(v) for v in arr[:n]]

    def committed_keys(self) -> list[str]:
        """Record keys of the committed slots, in slot order."""
        return self._read("record_key")

    def committed_stamps(self) -> list[str]:
        """Source stamps of the committed slots (see :class:`RecordOutcome`)."""
        return self._read("record_stamp")

    def committed_status(self) -> list[str]:
        return self._read("record_status")

    def to_dataset(self, store_path: str | os.PathLike | None = None, *,
                   only_ok: bool = False) -> xr.Dataset:
        """The committed records in the layout of ``results.nc`` (:mod:`wectune.pipeline.schema`):
        dimension ``record`` whose coordinate is the records' labels (made unique in slot
        order), a ``start_time`` coordinate (datetime64, NaT where unknown), plus
        ``record_stamp``. Loaded into memory."""
        if not self.exists:
            raise DataError(f"{self.store.path}: group {self.name} holds no record yet")
        path = self.store.path if store_path is None else store_path
        ds = xr.open_zarr(path, group=self.name, consolidated=True, chunks=None,
                          zarr_format=3)
        for name in list(ds.variables):
            if _is_text(ds[name].dtype):
                ds[name] = ds[name].astype(object)
        static = [name for name, var in ds.variables.items() if var.attrs.get(STATIC_ATTR)]
        for name in static:
            ds[name].attrs.pop(STATIC_ATTR, None)
        ds = ds.set_coords([n for n in static if n not in ds.dims and n in ds.data_vars])
        ds.attrs = {k: v for k, v in ds.attrs.items() if k != "wectune_sweep"}
        ds.attrs.update({k: (json.dumps(v) if isinstance(v, (dict, list)) else v)
                         for k, v in self.meta.items()})
        if only_ok:
            ds = ds.isel(record=np.flatnonzero(ds["record_status"].values == "ok"))
        return ds.load()

    # -- writing ---------------------------------------------------------------------------
    def append(self, outcomes: list[RecordOutcome]) -> int:
        """Write ``outcomes`` after the committed slots and commit them; returns how many.

        Outcomes whose key is already committed are dropped (a record is stored once). The
        same as ``store.append({group: outcomes})``.
        """
        return self.store.append({self: outcomes})[self.name]

    def _fresh(self, outcomes: list[RecordOutcome]) -> list[RecordOutcome]:
        if self._keys_cache is None:
            self._keys_cache = set(self.committed_keys())
        done = set(self._keys_cache)
        fresh = []
        for o in outcomes:
            if o.key not in done:
                done.add(o.key)
                fresh.append(o)
        return fresh

    def _writable(self):
        """The group's folder as a zarr group (created on the first record)."""
        if self._zgroup is not None:
            return self._zgroup
        folder = self.store.path / self.name
        if not self.exists:
            if folder.exists():
                # an uncommitted folder of an interrupted writer: never part of the store
                self.store._require_lock(f"uncommitted group folder {folder.name}")
                _step("group:remove-uncommitted")
                shutil.rmtree(folder)
            _step("group:mkdir")
            folder.mkdir()
            _step("group:meta")
            write_bytes_atomic(folder / "zarr.json", _json_bytes(_group_entry({})))
        g = zarr.open_group(str(folder), mode="r+", zarr_format=3, use_consolidated=False)
        if not self.exists:
            for var in RECORD_TEXT_VARS + ("record",):
                g.create_array(var, shape=(0,), chunks=(RECORD_CHUNK,), dtype=str,
                               fill_value="", dimension_names=["record"])
            for var, units in RECORD_NUMBER_VARS.items():
                g.create_array(var, shape=(0,), chunks=(RECORD_CHUNK,), dtype="f8",
                               fill_value=np.nan, dimension_names=["record"],
                               attributes={"units": units})
            g.create_array("start_time", shape=(0,), chunks=(RECORD_CHUNK,), dtype="i8",
                           fill_value=_NAT, dimension_names=["record"],
                           attributes=dict(_START_TIME_ATTRS))
        self._zgroup = g
        return g

    def _stored(self, g, name: str) -> np.ndarray:
        """Values of a coordinate array (read once, then from memory)."""
        if name not in self._known:
            values = np.asarray(g[name][:])
            if _is_text(values.dtype):
                values = np.array([str(v) for v in values.ravel()],
                                  dtype=object).reshape(values.shape)
            self._known[name] = values
        return self._known[name]

    def _ensure_schema(self, g, names: set[str], outcome: RecordOutcome) -> None:
        """Create the arrays from a successful record; check its coordinates."""
        committed = self.store._children(self.name)
        for name, (dims, values, attrs) in outcome.static.items():
            if name in names and name not in committed and name not in self._known:
                # created by a flush that did not commit (interrupted in this process):
                # written again, not compared with what it may hold
                g[name][...] = values.astype(object) if _is_text(g[name].dtype) else values
            if name in names:
                stored = self._stored(g, name)
                if stored.shape != values.shape or not _same(stored, values):
                    raise DataError(f"record {outcome.key[:12]}: coordinate {name!r} = "
                                    f"{values.tolist()} differs from the store's "
                                    f"{stored.tolist()}")
                continue
            dtype, fill = _store_kind(values.dtype)
            arr = g.create_array(name, shape=values.shape,
                                 chunks=tuple(max(n, 1) for n in values.shape),
                                 dtype=dtype, fill_value=fill, dimension_names=list(dims),
                                 attributes={**attrs, STATIC_ATTR: True})
            arr[...] = values.astype(object) if dtype is str else values
            names.add(name)
        for name, (dims, values, attrs) in outcome.variables.items():
            if name in names:
                continue
            if name in RESERVED_VARS:
                raise DataError(f"record {outcome.key[:12]}: variable {name!r} is reserved "
                                "for the store")
            dtype, fill = _store_kind(np.asarray(values).dtype)
            shape = (self.n_committed,) + tuple(np.shape(values))
            g.create_array(name, shape=shape, chunks=(RECORD_CHUNK,) + shape[1:],
                           dtype=dtype, fill_value=fill,
                           dimension_names=["record", *dims], attributes=dict(attrs))
            names.add(name)

    def _write(self, fresh: list[RecordOutcome]) -> list[str]:
        """Steps (1) and (2) of a flush; returns the names of the group's arrays."""
        g = self._writable()
        names = {name for name, _ in g.arrays()}
        for o in fresh:
            if o.status == "ok":
                self._ensure_schema(g, names, o)
        arrays = {name: arr for name, arr in g.arrays() if not arr.attrs.get(STATIC_ATTR)}
        start = self.n_committed
        stop = start + len(fresh)
        for arr in arrays.values():
            if arr.shape[0] != stop:
                arr.resize((stop,) + arr.shape[1:])
        if self._labels_cache is None:
            self._labels_cache = self._read("record_label")
        for name, arr in arrays.items():
            arr[start:stop] = self._column(name, arr, fresh)
        return sorted(names)

    def _column(self, name: str, arr, outcomes: list[RecordOutcome]) -> np.ndarray:
        """Values of array ``name`` for ``outcomes`` (fill value where a record has none)."""
        if name == "record":
            labels = self._labels_cache + [_text_field("record_label", o) for o in outcomes]
            return np.array(make_unique(labels)[-len(outcomes):], dtype=object)
        if name == "start_time":
            return np.array([parse_start_time(_text_field("record_start_time", o))
                             for o in outcomes], dtype="datetime64[us]").astype(np.int64)
        if name in RECORD_TEXT_VARS:
            return np.array([_text_field(name, o) for o in outcomes], dtype=object)
        if name in RECORD_NUMBER_VARS:
            return np.array([float(o.info.get(name, np.nan)) for o in outcomes])
        fill = arr.fill_value
        block = np.empty((len(outcomes),) + arr.shape[1:],
                         dtype=object if _is_text(arr.dtype) else arr.dtype)
        for i, o in enumerate(outcomes):
            if name in o.variables:
                values = np.asarray(o.variables[name][1])
                if values.shape != block.shape[1:]:
                    raise DataError(f"record {o.key[:12]}: variable {name!r} has shape "
                                    f"{values.shape}, the store holds {block.shape[1:]}")
                block[i] = values
            elif o.status == "ok":
                raise DataError(f"record {o.key[:12]}: variable {name!r} is missing")
            else:
                block[i] = fill.item() if hasattr(fill, "item") else fill
        return block

    def _committed(self, fresh: list[RecordOutcome]) -> None:
        """In-memory state after the commit of ``fresh``."""
        self._keys_cache = (self._keys_cache or set()) | {o.key for o in fresh}
        self._labels_cache = (self._labels_cache or []) + \
            [_text_field("record_label", o) for o in fresh]


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal arrays, NaN equal to NaN."""
    if a.dtype.kind == "f" or b.dtype.kind == "f":
        return bool(np.array_equal(a.astype(float), b.astype(float), equal_nan=True))
    return [str(v) for v in a.ravel()] == [str(v) for v in b.ravel()]


def _is_text(dtype: Any) -> bool:
    return getattr(dtype, "kind", "") in "OUST" or "String" in type(dtype).__name__


def _text_field(name: str, o: RecordOutcome) -> str:
    if name == "record_key":
        return o.key
    if name == "record_stamp":
        return o.stamp
    if name == "record_status":
        return o.status
    if name == "record_reason":
        return o.reason
    value = o.info.get(name)
    return "" if value is None else str(value)


class SweepStore:
    """A Zarr directory store holding one group per sweep configuration.

    Parameters
    ----------
    path : path
        The store's folder (``OUT.zarr``).
    create : bool
        Create an empty store when ``path`` does not exist (atomically: written under a
        temporary name beside it and renamed).
    read_only : bool
        Open for reading only.
    lock : wectune.locking.RunLock, optional
        The store's lock, held by the caller (:func:`wectune.locking.held`). Only a writer
        holding it removes what interrupted writers left (see the module docstring).

    Notes
    -----
    Writing: :meth:`group` gives the group of a configuration, :meth:`append` commits records
    to one or several groups at once.
    """

    def __init__(self, path: str | os.PathLike, *, create: bool = True,
                 read_only: bool = False, lock=None) -> None:
        self.path = Path(path)
        self.lock = lock
        self.read_only = read_only
        if not self.path.exists():
            if not create or read_only:
                raise DataError(f"{self.path}: no such sweep store")
            self._create()
        if not is_sweep_store(self.path):
            # Nothing in a folder that is not a wectune store is touched, not even read by
            # zarr (which would list and warn about every file in it).
            if (self.path / "zarr.json").is_file():
                raise DataError(f"{self.path}: a Zarr store but not a wectune sweep store")
            raise DataError(f"{self.path}: not a wectune sweep store (no zarr.json with "
                            "'wectune_sweep_store' in it)")
        doc = _read_json(self.path / "zarr.json")
        fmt = doc["attributes"]["wectune_sweep_store"]
        if fmt != STORE_FORMAT:
            raise DataError(f"{self.path}: sweep store format {fmt} (an earlier wectune's); "
                            f"this wectune reads format {STORE_FORMAT} only: run the sweep "
                            "again into a new store")
        cm = doc.get("consolidated_metadata")
        if not isinstance(cm, dict) or not isinstance(cm.get("metadata"), dict):
            raise DataError(f"{self.path}: the root zarr.json has no consolidated metadata "
                            "(damaged store)")
        self._attrs = dict(doc["attributes"])
        self._flat: dict[str, dict] = dict(cm["metadata"])
        self._groups: dict[str, SweepGroup] = {}
        for name, entry in self._flat.items():
            if "/" not in name and entry.get("node_type") == "group":
                self._groups[name] = SweepGroup(self, name,
                                                entry.get("attributes", {}).get("wectune_sweep"))
        if not read_only and self._lock_held():
            self._recover()

    # -- creation and recovery -------------------------------------------------------------
    def _lock_held(self) -> bool:
        return self.lock is not None and self.lock.covers(self.path)

    def _require_lock(self, what: str) -> None:
        if not self._lock_held():
            raise DataError(f"{self.path}: {what} of an interrupted writer: open the store "
                            "with its lock held (wectune sweep does) to recover it")

    def _staging_pattern(self) -> re.Pattern:
        return re.compile(re.escape(f".{self.path.name}.wectune-new-") + r".*")

    def _create(self) -> None:
        """Write an empty store under a temporary name beside ``path`` and rename it."""
        parent = self.path.parent
        parent.mkdir(parents=True, exist_ok=True)
        if self._lock_held():
            self._remove_staging()
        _step("store:mkdtemp")
        tmp = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.wectune-new-", dir=parent))
        _step("store:chmod")
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o777 & ~mask)
        _step("store:meta")
        root = _consolidated({"wectune_sweep_store": STORE_FORMAT, "wectune_groups": {}}, {})
        write_bytes_atomic(tmp / "zarr.json", _json_bytes(root))
        _step("store:rename")
        try:
            os.rename(tmp, self.path)
        except OSError:
            if not self.path.exists():
                raise
            shutil.rmtree(tmp)  # created meanwhile by someone else: opened below

    def _remove_staging(self) -> None:
        """Remove temporary folders of interrupted creations of this store (lock held)."""
        pattern = self._staging_pattern()
        for p in self.path.parent.iterdir():
            if not (pattern.fullmatch(p.name) and p.is_dir() and not p.is_symlink()):
                continue
            contents = [c.name for c in p.iterdir()]
            if contents and not is_sweep_store(p):
                continue  # not what _create writes: left alone
            if set(contents) - {"zarr.json"}:
                continue
            shutil.rmtree(p)
            log.info("%s: removed %s of an interrupted store creation", self.path, p.name)

    def _recover(self) -> None:
        """Bring the folder back to the committed state (lock held; see the module doc)."""
        self._remove_staging()
        self._remove_interrupted_writes()
        for entry in sorted(self.path.iterdir()):
            if entry.is_dir() and _GROUP_NAME.fullmatch(entry.name) and \
                    entry.name not in self._groups:
                shutil.rmtree(entry)
                log.info("%s: removed the uncommitted group %s", self.path, entry.name)
        for name in self._groups:
            folder = self.path / name
            if not folder.is_dir():
                raise DataError(f"{self.path}: the folder of committed group {name} is "
                                "missing (damaged store)")
            children = {k.split("/", 1)[1]: v for k, v in self._flat.items()
                        if k.startswith(name + "/")}
            for sub in sorted(folder.iterdir()):
                if sub.is_dir() and sub.name not in children:
                    shutil.rmtree(sub)   # an array created by an uncommitted flush
            for child, meta in children.items():
                _rewrite_if_changed(folder / child / "zarr.json", meta)
            _rewrite_if_changed(folder / "zarr.json",
                                _consolidated(self._flat[name]["attributes"], children))

    def _remove_interrupted_writes(self) -> None:
        """Delete the temporary files of writes that a kill interrupted.

        Zarr writes every chunk and metadata file to ``<name>.<uuid hex>.partial`` and renames
        it into place, so a killed writer can leave such files behind. They were never part
        of the store; left in place, zarr warns about them on every listing. Only the holder
        of the store's lock (:mod:`wectune.locking`) calls this, after the folder is proven a
        wectune store, so no other writer's file is in progress and no file of anything else
        is touched; only names of zarr's pattern are removed.
        """
        leftovers = [Path(folder, f) for folder, _, files in os.walk(self.path)
                     for f in files if _ZARR_SCRATCH.fullmatch(f)]
        for p in leftovers:
            p.unlink(missing_ok=True)
        if leftovers:
            log.info("%s: removed %d temporary file(s) of an interrupted write", self.path,
                     len(leftovers))

    # -- groups ----------------------------------------------------------------------------
    def groups(self) -> list[SweepGroup]:
        """All committed configuration groups, by name."""
        return [self._groups[n] for n in sorted(self._groups)]

    def group(self, config_hash: str, meta: dict) -> SweepGroup:
        """The group of ``config_hash``; a new one (in memory until its first commit) with
        ``meta`` if the store has none.

        An existing group whose stored configuration differs from ``meta["config"]`` means a
        hash collision or a tampered store: refused rather than mixed.
        """
        name = group_name(config_hash)
        grp = self._groups.get(name)
        if grp is not None:
            if grp.config_hash != config_hash or grp.meta.get("config") != meta.get("config"):
                raise ConfigError(f"{self.path}: group {name} holds another configuration; "
                                  "refusing to mix results")
            return grp
        return SweepGroup(self, name, {**meta, "config_hash": config_hash, "n_committed": 0})

    def find(self, name_or_hash: str | None) -> SweepGroup:
        """The group named (or whose configuration hash starts with) ``name_or_hash``.

        ``None`` selects the only group; a store with several groups needs a choice.
        """
        groups = self.groups()
        if not groups:
            raise DataError(f"{self.path}: the sweep store holds no results yet")
        if name_or_hash is None:
            if len(groups) > 1:
                names = ", ".join(g.name for g in groups)
                raise ConfigError(f"{self.path}: several configurations ({names}); choose one "
                                  "with --group")
            return groups[0]
        for g in groups:
            if g.name == name_or_hash or g.config_hash.startswith(name_or_hash.removeprefix("cfg-")):
                return g
        raise ConfigError(f"{self.path}: no group {name_or_hash!r} "
                          f"(have {', '.join(g.name for g in groups)})")

    def _children(self, group: str) -> set[str]:
        """Names of the committed arrays of ``group``."""
        prefix = group + "/"
        return {k[len(prefix):] for k in self._flat if k.startswith(prefix)}

    # -- writing ---------------------------------------------------------------------------
    def append(self, batches: Mapping[SweepGroup, list[RecordOutcome]] |
               Iterable[tuple[SweepGroup, list[RecordOutcome]]]) -> dict[str, int]:
        """Write each group's outcomes after its committed slots and commit them all at once.

        Parameters
        ----------
        batches : mapping or iterable of (SweepGroup, list of RecordOutcome)
            Groups of this store (from :meth:`group`) and their new outcomes. Outcomes whose
            key the group already holds are dropped (a record is stored once per group).

        Returns
        -------
        dict
            Group name -> records committed.
        """
        if self.read_only:
            raise DataError(f"{self.path}: opened read-only")
        items = list(batches.items()) if isinstance(batches, Mapping) else list(batches)
        counts: dict[str, int] = {g.name: 0 for g, _ in items}
        written: list[tuple[SweepGroup, list[RecordOutcome], list[str]]] = []
        for grp, outcomes in items:
            if grp.store is not self:
                raise DataError(f"{self.path}: group {grp.name} belongs to another store")
            fresh = grp._fresh(outcomes)
            if fresh:
                written.append((grp, fresh, grp._write(fresh)))
        if not written:
            return counts
        self._commit(written)
        for grp, fresh, _ in written:
            grp._committed(fresh)
            counts[grp.name] += len(fresh)
        return counts

    def _commit(self, written) -> None:
        """Steps (3) and (4) of a flush (see the module docstring)."""
        flat = dict(self._flat)
        attrs = {**self._attrs, "wectune_groups": dict(self._attrs.get("wectune_groups", {}))}
        group_docs = {}
        for grp, fresh, names in written:
            folder = self.path / grp.name
            children = {}
            for name in names:
                children[name] = _read_json(folder / name / "zarr.json")
                flat[f"{grp.name}/{name}"] = children[name]
            meta = {**grp.meta, "n_committed": grp.n_committed + len(fresh)}
            static = sorted(n for n, m in children.items()
                            if m.get("attributes", {}).get(STATIC_ATTR))
            coords = ["start_time"] + [n for n in static
                                       if n not in {d for m in children.values()
                                                    for d in (m.get("dimension_names") or [])}]
            gattrs = {"wectune_sweep": meta, "coordinates": " ".join(coords)}
            flat[grp.name] = {**_group_entry(gattrs),
                              "consolidated_metadata": {"kind": "inline",
                                                        "must_understand": False,
                                                        "metadata": {}}}
            attrs["wectune_groups"][grp.name] = grp.parameters
            group_docs[grp.name] = (meta, _consolidated(gattrs, children))
        _step("commit:root")
        write_bytes_atomic(self.path / "zarr.json", _json_bytes(_consolidated(attrs, flat)))
        self._flat, self._attrs = flat, attrs
        for grp, _, _ in written:
            meta, doc = group_docs[grp.name]
            grp.meta = meta
            self._groups[grp.name] = grp
            _step("commit:group")
            write_bytes_atomic(self.path / grp.name / "zarr.json", _json_bytes(doc))


def _rewrite_if_changed(path: Path, doc: dict) -> None:
    try:
        if _read_json(path) == doc:
            return
    except (OSError, ValueError):
        pass
    write_bytes_atomic(path, _json_bytes(doc))


def is_sweep_store(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a folder whose root ``zarr.json`` marks a wectune sweep store
    (read as plain JSON)."""
    try:
        with open(Path(path) / "zarr.json", encoding="utf-8") as fh:
            meta = json.load(fh)
    except (OSError, ValueError, UnicodeDecodeError):
        return False
    return isinstance(meta, dict) and isinstance(meta.get("attributes"), dict) and \
        "wectune_sweep_store" in meta["attributes"]


def group_name(config_hash: str) -> str:
    """Name of the group holding configuration ``config_hash``."""
    return f"cfg-{config_hash[:16]}"
