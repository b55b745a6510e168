"""The sea record: surface elevation on a uniform time grid, with its quality log.

Every reader and every synthetic generator returns a :class:`SeaRecord`; every downstream stage
(excitation force, estimators, simulator, study) takes one. The quality log travels with the
data so that nothing a reader found or changed is ever hidden from the user.
"""
from __future__ import annotations

import dataclasses
import hashlib
from typing import Iterator

import numpy as np

from wectune.errors import DataError


@dataclasses.dataclass(frozen=True)
class QualityEntry:
    """One finding of quality control.

    Attributes
    ----------
    kind : str
        What was found: ``flagged``, ``non_finite``, ``fill_value``, ``spike``, ``flat``,
        ``gap``, ``irregular_time``, ``missing_samples``, ``assumption``, ``units`` ...
    start_s, end_s : float
        Time span concerned, s from the record start (NaN when not localised).
    n : int
        Number of samples concerned.
    action : str
        What was done: ``filled (linear)``, ``kept``, ``snapped to grid``, ``removed`` ...
    detail : str
        Free text: values, thresholds, method.
    """

    kind: str
    start_s: float
    end_s: float
    n: int
    action: str
    detail: str = ""

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


class QualityLog:
    """Ordered list of :class:`QualityEntry` (what was flagged, filled, removed, assumed)."""

    def __init__(self, entries: list[QualityEntry] | None = None) -> None:
        self._entries: list[QualityEntry] = list(entries or [])

    def add(self, kind: str, start_s: float, end_s: float, n: int, action: str,
            detail: str = "") -> None:
        """Append one finding."""
        self._entries.append(QualityEntry(kind, float(start_s), float(end_s), int(n), action,
                                          detail))

    def extend(self, other: "QualityLog") -> None:
        self._entries.extend(other.entries)

    @property
    def entries(self) -> tuple[QualityEntry, ...]:
        return tuple(self._entries)

    def of_kind(self, kind: str) -> list[QualityEntry]:
        """Entries whose kind is ``kind``."""
        return [e for e in self._entries if e.kind == kind]

    def n_of_kind(self, kind: str) -> int:
        """Total number of samples in entries of ``kind``."""
        return sum(e.n for e in self.of_kind(kind))

    def as_list(self) -> list[dict]:
        return [e.as_dict() for e in self._entries]

    def __iter__(self) -> Iterator[QualityEntry]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        return f"QualityLog({len(self._entries)} entries)"


@dataclasses.dataclass
class SeaRecord:
    """Surface elevation on a uniform time grid.

    Attributes
    ----------
    elevation_m : numpy.ndarray
        (n,) float64 surface elevation (heave displacement for a buoy), m. The mean is removed
        only if the quality log says so.
    fs_hz : float
        Sampling rate, Hz.
    start_time : numpy.datetime64 or None
        UTC time of the first sample, when the source gives one.
    source : str
        File path or builtin name the record came from (with its block, if any).
    station : str
        Station / buoy name when known, else ``""``.
    quality : QualityLog
        Everything quality control found and did.
    """

    elevation_m: np.ndarray
    fs_hz: float
    start_time: np.datetime64 | None = None
    source: str = ""
    station: str = ""
    quality: QualityLog = dataclasses.field(default_factory=QualityLog)

    def __post_init__(self) -> None:
        z = np.ascontiguousarray(self.elevation_m, dtype=np.float64)
        if z.ndim != 1:
            raise DataError(f"{self.source or 'record'}: elevation must be 1-D, got shape {z.shape}")
        if z.size < 2:
            raise DataError(f"{self.source or 'record'}: needs at least 2 samples, got {z.size}")
        if not np.all(np.isfinite(z)):
            raise DataError(f"{self.source or 'record'}: elevation holds "
                            f"{int(np.sum(~np.isfinite(z)))} non-finite samples after quality "
                            "control")
        fs = float(self.fs_hz)
        if not np.isfinite(fs) or fs <= 0:
            raise DataError(f"{self.source or 'record'}: sampling rate must be > 0 Hz, got {fs}")
        z.setflags(write=False)
        self.elevation_m = z
        self.fs_hz = fs

    @property
    def dt_s(self) -> float:
        """Sampling interval, s."""
        return 1.0 / self.fs_hz

    @property
    def n_samples(self) -> int:
        return int(self.elevation_m.size)

    @property
    def duration_s(self) -> float:
        """Record length n·dt, s (the span covered by the samples' intervals)."""
        return self.n_samples / self.fs_hz

    @property
    def time_s(self) -> np.ndarray:
        """Sample times from the record start, s."""
        return np.arange(self.n_samples) / self.fs_hz

    def content_hash(self) -> str:
        """sha256 of the elevation bytes and the sampling rate (for caching and provenance)."""
        h = hashlib.sha256()
        h.update(np.float64(self.fs_hz).tobytes())
        h.update(self.elevation_m.astype("<f8").tobytes())
        return h.hexdigest()

    def summary(self) -> dict:
        """Plain-data description (for the CLI and results' attributes)."""
        return {
            "source": self.source,
            "station": self.station,
            "start_time": None if self.start_time is None else str(self.start_time),
            "fs_hz": self.fs_hz,
            "duration_s": self.duration_s,
            "n_samples": self.n_samples,
            "quality": self.quality.as_list(),
        }
