"""The Zarr store of a sweep: per-record results along a ``record`` dimension, written safely.

Layout of ``OUT.zarr``::

    OUT.zarr/                       root group, attrs["wectune_sweep_store"] = format version
      cfg-<hash16>/                 one group per configuration (config + database + version)
        attrs["wectune_sweep"]      configuration, its hash, provenance, ``n_committed``
        record_key  (record)        content hash of the record (the key of a slot)
        status      (record)        "ok" or "failed"
        reason      (record)        why a record failed ("" when ok)
        source, quality, ...        provenance of each record (quality log as JSON)
        estimator, controller, constraint      coordinates of the combinations
        <metric>    (record, estimator, controller, constraint)
        <statistic> (record)

Commit protocol (one writer, the sweep's client process). Slots ``[0, n_committed)`` are the
committed records; anything beyond is scratch. A flush (1) grows the arrays if needed, (2)
writes the new records' data into slots ``n_committed ...``, and only then (3) rewrites the
group attributes with the new ``n_committed``. Zarr's local store writes every object through a
temporary file and an atomic rename, so each step leaves every object either old or new: a kill
before (3) leaves scratch data that the next flush overwrites, a kill during (3) leaves the old
count. Readers never see a partly written record, and a record is committed at most once.
"""
from __future__ import annotations

import json
import logging
import os
import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from wectune._optional import require

zarr = require("zarr", "sweep", "the sweep store")

from wectune.errors import ConfigError, DataError
from wectune.pipeline.outcome import RecordOutcome
from wectune.pipeline.schema import RECORD_VARS, make_unique

log = logging.getLogger(__name__)

# While the client writes, zarr's own scratch files (``<name>.<uuid>.partial``, renamed into
# place when complete) are visible to anyone listing the store — ``--summary`` on a running
# sweep, say — and zarr warns about each. They are never part of the store; the warning says
# nothing the user can act on. Only that message is silenced (zarr lists in its own thread,
# so a local catch_warnings would not reach it).
warnings.filterwarnings("ignore", message=r"Object at .*\.partial is not recognized as a "
                        r"component of a Zarr hierarchy", category=UserWarning)

#: Version of the store layout written here.
STORE_FORMAT = 2
#: Records per chunk along ``record`` (about 32 kB per float metric of 16 combinations).
RECORD_CHUNK = 256
#: Per-record identity variables (strings) present in every group: the schema's
#: (:data:`wectune.pipeline.schema.RECORD_VARS`) and the source stamp a re-run skips by.
RECORD_TEXT_VARS = tuple(n for n, (u, _) in RECORD_VARS.items() if not u) + ("record_stamp",)
#: Per-record identity variables (numbers) present in every group.
RECORD_NUMBER_VARS = {n: u for n, (u, _) in RECORD_VARS.items() if u}
RESERVED_VARS = frozenset(RECORD_TEXT_VARS) | frozenset(RECORD_NUMBER_VARS)
#: Attribute marking an array as a coordinate stored once (not along ``record``).
STATIC_ATTR = "wectune_static_coordinate"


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


class SweepGroup:
    """One configuration's results in a sweep store (see the module docstring)."""

    def __init__(self, group: zarr.Group) -> None:
        self._g = group
        meta = dict(group.attrs.get("wectune_sweep", {}))
        if not meta:
            raise DataError(f"{group.store}: group {group.path!r} is not a wectune sweep group")
        self.meta = meta
        # labels and static coordinates already checked (read once, not per record)
        self._known: dict[str, np.ndarray] = {}
        self._array_names: set[str] | None = None
        self._capacity_cache: int | None = None
        self._arrays_cache: dict[str, zarr.Array] | None = None
        self._keys_cache: set[str] | None = None
        self._keys_n = -1

    # -- reading ---------------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self._g.path.rsplit("/", 1)[-1]

    @property
    def n_committed(self) -> int:
        return int(self.meta["n_committed"])

    @property
    def config_hash(self) -> str:
        return str(self.meta["config_hash"])

    def committed_keys(self) -> list[str]:
        """Record keys of the committed slots, in slot order."""
        n = self.n_committed
        if n == 0:
            return []
        return [str(k) for k in self._g["record_key"][:n]]

    def committed_stamps(self) -> list[str]:
        """Source stamps of the committed slots (see :class:`RecordOutcome`)."""
        n = self.n_committed
        return [] if n == 0 else [str(s) for s in self._g["record_stamp"][:n]]

    def committed_status(self) -> list[str]:
        n = self.n_committed
        return [] if n == 0 else [str(s) for s in self._g["record_status"][:n]]

    # -- writing ---------------------------------------------------------------------------
    def _capacity(self) -> int:
        if self._capacity_cache is None:
            self._capacity_cache = int(self._g["record_key"].shape[0])
        return self._capacity_cache

    def _arrays(self) -> dict[str, zarr.Array]:
        """The arrays along ``record`` (coordinates stored once excluded)."""
        if self._arrays_cache is None:
            self._arrays_cache = {name: arr for name, arr in self._g.arrays()
                                  if not arr.attrs.get(STATIC_ATTR)}
        return self._arrays_cache

    def _stored(self, name: str) -> np.ndarray:
        """Values of a coordinate array (read once, then from memory)."""
        if name not in self._known:
            values = np.asarray(self._g[name][:])
            if _is_text(values.dtype):
                values = np.array([str(v) for v in values.ravel()],
                                  dtype=object).reshape(values.shape)
            self._known[name] = values
        return self._known[name]

    def _names(self) -> set[str]:
        if self._array_names is None:
            self._array_names = {name for name, _ in self._g.arrays()}
        return self._array_names

    def _check_coordinate(self, name: str, values: np.ndarray, key: str) -> None:
        stored = self._stored(name)
        if stored.shape != values.shape or not _same(stored, values):
            raise DataError(f"record {key[:12]}: coordinate {name!r} = {values.tolist()} "
                            f"differs from the store's {stored.tolist()}")

    def _ensure_schema(self, outcome: RecordOutcome) -> None:
        """Create the arrays from the first successful record; check its coordinates."""
        names = self._names()
        for name, (dims, values, attrs) in outcome.static.items():
            if name in names:
                self._check_coordinate(name, values, outcome.key)
                continue
            dtype, fill = _store_kind(values.dtype)
            arr = self._g.create_array(name, shape=values.shape,
                                       chunks=tuple(max(n, 1) for n in values.shape),
                                       dtype=dtype, fill_value=fill,
                                       dimension_names=list(dims),
                                       attributes={**attrs, STATIC_ATTR: True})
            arr[...] = values.astype(object) if dtype is str else values
            names.add(name)
            self._arrays_cache = None
        capacity = self._capacity()
        for name, (dims, values, attrs) in outcome.variables.items():
            if name in names:
                continue
            dtype, fill = _store_kind(np.asarray(values).dtype)
            shape = (capacity,) + tuple(np.shape(values))
            self._g.create_array(name, shape=shape, chunks=(RECORD_CHUNK,) + shape[1:],
                                 dtype=dtype, fill_value=fill,
                                 dimension_names=["record", *dims], attributes=dict(attrs))
            names.add(name)
            self._arrays_cache = None

    def append(self, outcomes: list[RecordOutcome]) -> int:
        """Write ``outcomes`` after the committed slots and commit them; returns how many.

        Outcomes whose key is already committed are dropped (a record is stored once).
        """
        # The keys are cached with the count they belong to: an append interrupted between
        # its commit and the cache update (Ctrl-C) is noticed and the keys read again, so a
        # retry of the same outcomes never stores them twice.
        if self._keys_cache is None or self._keys_n != self.n_committed:
            self._keys_cache = set(self.committed_keys())
            self._keys_n = self.n_committed
        done = set(self._keys_cache)
        fresh: list[RecordOutcome] = []
        for o in outcomes:
            if o.key not in done:
                done.add(o.key)
                fresh.append(o)
        if not fresh:
            return 0
        for o in fresh:
            if o.status == "ok":
                self._ensure_schema(o)
        start = self.n_committed
        stop = start + len(fresh)
        arrays = self._arrays()
        if self._capacity() < stop:
            # grow by whole chunks and at least doubling: few metadata rewrites per sweep
            capacity = max(stop, 2 * self._capacity())
            capacity = -(-capacity // RECORD_CHUNK) * RECORD_CHUNK
            for arr in arrays.values():
                arr.resize((capacity,) + arr.shape[1:])
            self._capacity_cache = capacity
        for name, arr in arrays.items():
            arr[start:stop] = self._column(name, arr, fresh)
        self._commit(stop)
        self._keys_cache = done
        self._keys_n = stop
        return len(fresh)

    def _column(self, name: str, arr: zarr.Array, outcomes: list[RecordOutcome]) -> np.ndarray:
        """Values of array ``name`` for ``outcomes`` (fill value where a record has none)."""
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

    def _commit(self, n: int) -> None:
        meta = dict(self.meta)
        meta["n_committed"] = int(n)
        # One atomic write of the group's zarr.json: the commit point of the flush.
        self._g.attrs["wectune_sweep"] = meta
        self.meta = meta
        # The caches of array names, capacity and coordinates stay valid: this object is the
        # store's only writer and made every change to them itself.

    # -- reading as xarray -----------------------------------------------------------------
    def to_dataset(self, store_path: str | os.PathLike, *, only_ok: bool = False) -> xr.Dataset:
        """The committed records in the layout of ``results.nc`` (:mod:`wectune.pipeline.schema`):
        dimension ``record`` whose coordinate is the records' labels (made unique in slot
        order), plus ``record_stamp``."""
        ds = xr.open_zarr(store_path, group=self._g.path, consolidated=False, chunks=None,
                          zarr_format=3)
        ds = ds.isel(record=slice(0, self.n_committed))
        for name in list(ds.variables):
            if _is_text(ds[name].dtype):
                ds[name] = ds[name].astype(object)
        static = [name for name, arr in self._g.arrays() if arr.attrs.get(STATIC_ATTR)]
        ds = ds.set_coords([n for n in static if n not in ds.dims])
        for name in static:
            ds[name].attrs.pop(STATIC_ATTR, None)
        ds = ds.assign_coords(record=make_unique([str(v) for v in ds["record_label"].values]))
        ds.attrs = {k: v for k, v in ds.attrs.items() if k != "wectune_sweep"}
        ds.attrs.update({k: (json.dumps(v) if isinstance(v, (dict, list)) else v)
                         for k, v in self.meta.items()})
        if only_ok:
            ds = ds.isel(record=np.flatnonzero(ds["record_status"].values == "ok"))
        return ds.load()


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
    """A Zarr directory store holding one group per sweep configuration."""

    def __init__(self, path: str | os.PathLike, *, create: bool = True,
                 read_only: bool = False, lock=None) -> None:
        self.path = Path(path)
        self.lock = lock
        if not self.path.exists():
            if not create:
                raise DataError(f"{self.path}: no such sweep store")
            self._root = zarr.open_group(str(self.path), mode="w", zarr_format=3)
            self._root.attrs["wectune_sweep_store"] = STORE_FORMAT
            return
        if not is_sweep_store(self.path):
            # Nothing in a folder that is not a wectune store is touched, not even read by
            # zarr (which would list and warn about every file in it).
            if (self.path / "zarr.json").is_file():
                raise DataError(f"{self.path}: a Zarr store but not a wectune sweep store")
            raise DataError(f"{self.path}: not a wectune sweep store (no zarr.json with "
                            "'wectune_sweep_store' in it)")
        if not read_only and lock is not None and lock.covers(self.path):
            self._remove_interrupted_writes()
        try:
            self._root = zarr.open_group(str(self.path), mode="r" if read_only else "r+",
                                         zarr_format=3)
        except Exception as exc:  # zarr raises several types for a folder that is not a store
            raise DataError(f"{self.path}: not a Zarr store ({type(exc).__name__}: {exc})") from exc
        fmt = self._root.attrs.get("wectune_sweep_store")
        if fmt is None:
            raise DataError(f"{self.path}: a Zarr store but not a wectune sweep store")
        if int(fmt) != STORE_FORMAT:
            raise DataError(f"{self.path}: sweep store format {fmt}, this wectune reads "
                            f"{STORE_FORMAT}")

    def _remove_interrupted_writes(self) -> None:
        """Delete the temporary files of writes that a kill interrupted.

        Zarr writes every chunk and metadata file to ``<name>.<uuid hex>.partial`` and renames
        it into place, so a killed writer can leave such files behind. They were never part
        of the store (the commit protocol above ignores unfinished data anyway); left in
        place, zarr warns about them on every listing. Only the holder of the store's lock
        (:mod:`wectune.locking`) calls this, after the folder is proven a wectune store, so
        no other writer's file is in progress and no file of anything else is touched; only
        names of zarr's pattern are removed.
        """
        leftovers = [Path(folder, f) for folder, _, files in os.walk(self.path)
                     for f in files if _ZARR_SCRATCH.fullmatch(f)]
        for p in leftovers:
            p.unlink(missing_ok=True)
        if leftovers:
            log.info("%s: removed %d temporary file(s) of an interrupted write", self.path,
                     len(leftovers))

    def groups(self) -> list[SweepGroup]:
        """All configuration groups, by name."""
        return [SweepGroup(g) for _, g in sorted(self._root.groups(), key=lambda kv: kv[0])]

    def group(self, config_hash: str, meta: dict) -> SweepGroup:
        """The group of ``config_hash``, created with ``meta`` if it does not exist.

        An existing group whose stored configuration differs from ``meta["config"]`` means a
        hash collision or a tampered store: refused rather than mixed.
        """
        name = group_name(config_hash)
        if name in self._root:
            grp = SweepGroup(self._root[name])
            if grp.config_hash != config_hash or grp.meta.get("config") != meta.get("config"):
                raise ConfigError(f"{self.path}: group {name} holds another configuration; "
                                  "refusing to mix results")
            return grp
        g = self._root.create_group(name)
        for var in RECORD_TEXT_VARS:
            g.create_array(var, shape=(0,), chunks=(RECORD_CHUNK,), dtype=str, fill_value="",
                           dimension_names=["record"])
        for var, units in RECORD_NUMBER_VARS.items():
            g.create_array(var, shape=(0,), chunks=(RECORD_CHUNK,), dtype="f8",
                           fill_value=np.nan, dimension_names=["record"],
                           attributes={"units": units})
        g.attrs["wectune_sweep"] = {**meta, "config_hash": config_hash, "n_committed": 0}
        return SweepGroup(g)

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


#: Name of zarr's scratch file of an interrupted write (``<name>.<uuid4 hex>.partial``).
_ZARR_SCRATCH = re.compile(r".*\.[0-9a-f]{32}\.partial")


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
