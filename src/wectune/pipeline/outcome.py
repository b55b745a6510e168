"""What one record's work gives back, whichever executor ran it.

A :class:`RecordOutcome` is plain data: the record's identity (the
:data:`~wectune.pipeline.schema.RECORD_VARS`), its status, and the variables of its
per-record dataset. The study turns outcomes into ``results.nc``, the sweep appends them to its
store; both see the same variables with the same units.
"""
from __future__ import annotations

import pickle
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from wectune.errors import DataError
from wectune.pipeline.schema import RECORD_VARS


@dataclass
class RecordOutcome:
    """Plain-data result of one record.

    Attributes
    ----------
    key : str
        Record content hash (or, for a file that could not be read, a hash of its spec and
        bytes).
    status : str
        ``"ok"`` or ``"failed"``.
    reason : str
        ``"<ExceptionType>: message"`` for a failed record, else ``""``.
    stamp : str
        Identity of the source as the driver saw it (spec, file size and modification time):
        lets a re-run skip a record without reading it.
    info : dict
        The record's identity and provenance: values of
        :data:`~wectune.pipeline.schema.RECORD_VARS` (as many as are known).
    variables : dict
        name -> (dims, values, attrs) of the record's data variables (empty when failed).
    static : dict
        name -> (dims, values, attrs) of its coordinates (``estimator`` labels, ``fmax_N`` of
        each constraint, the spectra's ``omega`` grid ...): the same for every record of a
        configuration.
    detail : xr.Dataset or None
        Time series for the figures, when they were asked for.
    cached : bool
        True when the result came from the local cache.
    elapsed_s : float
        Wall-clock time of the record's work, s.
    """

    key: str
    status: str
    reason: str = ""
    stamp: str = ""
    info: dict = field(default_factory=dict)
    variables: dict = field(default_factory=dict)
    static: dict = field(default_factory=dict)
    detail: xr.Dataset | None = None
    cached: bool = False
    elapsed_s: float = 0.0

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def label(self) -> str:
        return str(self.info.get("record_label", ""))

    @property
    def source(self) -> str:
        return str(self.info.get("record_source", ""))

    @classmethod
    def from_dataset(cls, dataset: xr.Dataset, *, stamp: str = "",
                     detail: xr.Dataset | None = None) -> "RecordOutcome":
        """Take a per-record dataset (:func:`wectune.pipeline.run_record`) apart."""
        if "record" in dataset.dims:
            raise DataError("a per-record result must not have a 'record' dimension")
        # Variables, not DataArrays: building a DataArray per name (with its coordinates)
        # costs more than the copy of its values.
        all_vars = dataset.variables
        info = {name: all_vars[name].values.item() for name in RECORD_VARS if name in all_vars}
        variables = {}
        for name in dataset.data_vars:
            if name in RECORD_VARS:
                continue
            var = all_vars[name]
            variables[str(name)] = (tuple(var.dims), np.asarray(var.values), _units(var))
        static = {str(name): (tuple(all_vars[name].dims), np.asarray(all_vars[name].values),
                              _units(all_vars[name]))
                  for name in dataset.coords}
        return cls(key=str(info["record_key"]), status="ok", stamp=stamp, info=info,
                   variables=variables, static=static, detail=detail)

    @classmethod
    def failure(cls, key: str, exc: BaseException, info: dict,
                stamp: str = "") -> "RecordOutcome":
        """A record that could not be read or run (``info``: what is known of it)."""
        from wectune.pipeline.record import default_label

        reason = f"{type(exc).__name__}: {exc}"
        info = {**info, "record_key": key, "record_status": "failed", "record_reason": reason}
        if not info.get("record_label"):
            info["record_label"] = default_label(str(info.get("record_source", "")))
        return cls(key=key, status="failed", reason=reason, info=info, stamp=stamp)

    def to_dataset(self) -> xr.Dataset:
        """The per-record dataset again (identity variables as scalars)."""
        if not self.ok:
            raise DataError(f"record {self.source or self.key[:12]} failed: {self.reason}")
        data = {name: xr.Variable(dims, values, attrs)
                for name, (dims, values, attrs) in self.variables.items()}
        for name, (units, long_name) in RECORD_VARS.items():
            if name in self.info:
                attrs = {"long_name": long_name, **({"units": units} if units else {})}
                data[name] = xr.Variable((), self.info[name], attrs)
        coords = {name: xr.Variable(dims, values, attrs)
                  for name, (dims, values, attrs) in self.static.items()}
        return xr.Dataset(data, coords=coords)

    def __reduce__(self):
        # An outcome travels from worker to driver as one in-band pickle. dask would send
        # each of its ~40 small arrays as a frame of its own (pickle protocol 5 out-of-band
        # buffers), which costs more than copying them (benchmarks/README.md).
        return (_outcome_from_bytes, (pickle.dumps(self.__dict__, protocol=4),))


def _outcome_from_bytes(blob: bytes) -> RecordOutcome:
    outcome = RecordOutcome.__new__(RecordOutcome)
    outcome.__dict__.update(pickle.loads(blob))
    return outcome


def _units(var) -> dict:
    return {k: v for k, v in var.attrs.items() if k in ("units", "long_name")}
