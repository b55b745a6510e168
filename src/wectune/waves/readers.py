"""Readers of buoy files, chosen by content and extension, and splitting into blocks.

Formats:

* Datawell raw displacement (``.raw``; RFBuoy / CDIP style): ``status, heave, north, west`` in
  cm, 1.28 Hz, no time stamps. Non-zero status marks a sample invalid.
* CDIP netCDF xyz: either the grouped layout of CDIP extracts (group ``XYZ`` with ``z``,
  ``FlagPrimary``, ``t``, ``SampleRate``, ``FilterDelay``) or CDIP's own flat layout
  (``xyzZDisplacement``, ``xyzFlagPrimary``, ``xyzStartTime``, ``xyzSampleRate``,
  ``xyzFilterDelay``). Only flag 1 (good) and 2 (not evaluated: real-time) are kept; the fill
  value −999.99 is invalid; sample times are ``start + i/fs − FilterDelay`` (CDIP's definition).
* Sofar Spotter displacement CSV (``*_FLT.csv``, optionally gzip): ``outz(mm)`` with GPS epoch
  time; the ``I`` (filter initialisation) flag marks samples invalid; other flags are logged.
* Plain text / CSV with a time column and an elevation column, or an elevation column only
  (then the sampling rate must be given). Units from a header token such as ``z(m)``, ``(cm)``,
  ``[mm]`` or from the ``units`` option; if neither, metres are assumed and the assumption
  is logged. Covers the WAFO ``.dat`` files.

Time stamps, where a file has them, are put on the nominal grid (``round((t − t0)·fs)``):
missing slots become invalid samples (then filled or refused by quality control); jitter is
logged with its largest value; duplicated or decreasing stamps are refused.
"""
from __future__ import annotations

import dataclasses
import gzip
import os
import zlib
import re
import warnings
from pathlib import Path

import numpy as np

from wectune.errors import ConfigError, DataError, ParameterError
from wectune.waves.qc import DEFAULT_QC, QCSettings, apply_qc, runs
from wectune.waves.record import QualityLog, SeaRecord

DATAWELL_FS_HZ = 1.28
CDIP_FILL = -999.99
DEFAULT_BLOCK_S = 1800.0
_UNIT_FACTORS = {"m": 1.0, "cm": 0.01, "mm": 0.001}


@dataclasses.dataclass
class RawSeries:
    """A series as read, on its nominal grid, before quality control.

    ``bad`` maps a kind (``flagged``, ``fill_value``, ``missing_samples`` ...) to a boolean mask.
    ``n_read`` is the number of samples the file holds, ``n_refused`` those refused while
    reading (logged), so that ``n_read − n_refused`` slots of the grid hold a file sample.
    """

    z_m: np.ndarray
    fs_hz: float
    start_time: np.datetime64 | None
    source: str
    station: str
    bad: dict[str, np.ndarray]
    log: QualityLog
    n_read: int = -1
    n_refused: int = 0

    def __post_init__(self) -> None:
        if self.n_read < 0:
            self.n_read = self.n

    @property
    def n(self) -> int:
        return int(self.z_m.size)

    @property
    def from_file(self) -> np.ndarray:
        """Mask of the grid slots that hold a sample of the file (not an empty slot)."""
        missing = self.bad.get("missing_samples")
        return np.ones(self.n, dtype=bool) if missing is None else ~missing


# ----------------------------------------------------------------------------- text parsing
def _read_text(path: Path) -> str:
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise DataError(f"{path}: file not found") from None
    except IsADirectoryError:
        raise DataError(f"{path}: is a folder; give a file (or use `wectune records`)") from None
    except OSError as exc:
        raise DataError(f"{path}: cannot read ({exc.strerror})") from None
    if raw[:2] == b"\x1f\x8b":
        try:
            raw = gzip.decompress(raw)
        except (OSError, EOFError, zlib.error) as exc:
            raise DataError(f"{path}: damaged gzip data ({exc})") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        try:
            return raw.decode("latin-1")
        except UnicodeDecodeError:  # pragma: no cover - latin-1 decodes any byte
            raise DataError(f"{path}: not a text file") from None


def _lines(text: str, path: Path) -> list[tuple[int, str]]:
    out = [(i + 1, ln.strip()) for i, ln in enumerate(text.splitlines())]
    out = [(i, ln) for i, ln in out if ln and not ln.startswith(("#", "%"))]
    if not out:
        raise DataError(f"{path}: empty file (no data lines)")
    return out


def _split(line: str, delimiter: str | None) -> list[str]:
    if delimiter is None:
        return line.split()
    return [c.strip() for c in line.split(delimiter)]


def _to_float(cell: str, path: Path, lineno: int, col: int) -> float:
    try:
        value = float(cell)
    except ValueError:
        raise DataError(f"{path}: line {lineno}, column {col + 1}: {cell[:40]!r} is not a "
                        "number") from None
    return value


def _parse_all_numeric(rows: list[tuple[int, str]], delimiter: str, n_cols: int
                       ) -> np.ndarray | None:
    """One-pass parse of rows that are all numeric with ``n_cols`` delimited cells.

    Gives the same floats as the cell-by-cell parse (numpy's string-to-float conversion
    accepts what :func:`float` accepts), about 10× faster on a 30-minute Datawell file.
    Returns None if any row has another cell count or a non-numeric cell: the caller then
    parses cell by cell to name the line and column at fault.
    """
    if any(line.count(delimiter) != n_cols - 1 for _, line in rows):
        return None
    cells = delimiter.join(line for _, line in rows).split(delimiter)
    try:
        return np.array(cells, dtype=float).reshape(len(rows), n_cols)
    except ValueError:
        return None


def _parse_numeric(rows: list[tuple[int, str]], path: Path, delimiter: str | None,
                   n_cols: int | None = None, numeric_cols: int | None = None
                   ) -> tuple[np.ndarray, list[list[str]]]:
    """Parse rows into floats; every row must have the same number of columns.

    Returns the float array of the first ``numeric_cols`` columns (all if None) and the
    remaining cells as text.
    """
    first = _split(rows[0][1], delimiter)
    n_cols = len(first) if n_cols is None else n_cols
    k = n_cols if numeric_cols is None else numeric_cols
    if k == n_cols and delimiter is not None:
        fast = _parse_all_numeric(rows, delimiter, n_cols)
        if fast is not None:
            return fast, []
    values = np.empty((len(rows), k))
    rest: list[list[str]] = []
    for r, (lineno, line) in enumerate(rows):
        cells = _split(line, delimiter)
        if len(cells) != n_cols:
            raise DataError(f"{path}: line {lineno} has {len(cells)} column(s), expected "
                            f"{n_cols} (truncated or malformed line)")
        for c in range(k):
            values[r, c] = _to_float(cells[c], path, lineno, c)
        if k < n_cols:
            rest.append(cells[k:])
    return values, rest


def _delimiter_of(line: str) -> str | None:
    if "," in line:
        return ","
    if ";" in line:
        return ";"
    if "\t" in line:
        return "\t"
    return None


def _is_numeric(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


# ----------------------------------------------------------------------------- time grid
def grid_slots(t_s: np.ndarray, fs_hz: float, path: Path, log: QualityLog
               ) -> tuple[np.ndarray, np.ndarray]:
    """Slots of time-stamped samples on the nominal grid ``t0 + i/fs``, without collisions.

    Rule: each sample goes to its nearest slot, ties (a stamp exactly half-way) to the later
    one; a sample whose nearest slot an earlier sample already holds goes to the next free
    slot (``slot_k = max(nearest_k, slot_{k−1} + 1)``). A clock that sits half a step off the
    grid after a gap thus keeps every sample, each at most one step from its stamp. A sample
    pushed more than one step past its stamp (stamps running faster than the rate) is refused
    and logged (kind ``time_collision``); the largest distance between a stamp and its slot
    is logged as jitter (kind ``irregular_time``) when over 1 % of a step.

    Returns
    -------
    slots : numpy.ndarray
        int64 slot of each kept sample, strictly increasing, ``slots[0] == 0``.
    kept : numpy.ndarray
        bool mask over the input samples (False: refused).

    Raises
    ------
    DataError
        Non-finite stamps, stamps not strictly increasing, or a span far longer than the
        samples could fill.
    """
    t_s = np.asarray(t_s, dtype=np.float64)
    if t_s.size == 0:
        raise DataError(f"{path}: no time stamps")
    if not np.all(np.isfinite(t_s)):
        bad = int(np.flatnonzero(~np.isfinite(t_s))[0])
        raise DataError(f"{path}: time stamp of sample {bad} is not finite")
    dt = 1.0 / fs_hz
    steps = np.diff(t_s)
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        raise DataError(f"{path}: time stamps not increasing at sample {k + 1} "
                        f"(t = {t_s[k]:.3f} s then {t_s[k + 1]:.3f} s): duplicated or "
                        "out-of-order samples")
    rel = (t_s - t_s[0]) / dt
    if rel[-1] + 1 > 50 * t_s.size + 1000:
        raise DataError(f"{path}: time stamps span {rel[-1] * dt:.0f} s for {t_s.size} "
                        "samples: wrong time column or sampling rate?")
    # ties (within round-off of half a step) go to the later slot
    nearest = np.floor(rel + (0.5 + 1e-9)).astype(np.int64)

    def place(near: np.ndarray) -> np.ndarray:
        k = np.arange(near.size, dtype=np.int64)
        return k + np.maximum.accumulate(near - k)

    slots = place(nearest)
    kept = (slots - rel) <= 1.0 + 1e-9
    if not kept.all():
        n_refused = int((~kept).sum())
        first = int(np.flatnonzero(~kept)[0])
        log.add("time_collision", float(rel[first] * dt), float(rel[~kept][-1] * dt),
                n_refused, "refused",
                f"{n_refused} sample(s) whose stamps run faster than {fs_hz:g} Hz: no free "
                f"grid slot within one step of the stamp (first at t = {t_s[first]:.3f} s)")
        # slot_k = max over j <= k of (nearest_j + k - j): leaving samples out lowers k - j,
        # so no kept sample moves later and one pass suffices
        slots = place(nearest[kept])
    offset = (slots - rel[kept]) * dt
    moved = int(np.sum(slots != nearest[kept]))
    irregular = np.abs(offset) > 0.01 * dt
    if np.any(irregular):
        where = slots[irregular]
        log.add("irregular_time", float(where[0] * dt), float(where[-1] * dt),
                int(irregular.sum()), "placed on the nominal grid",
                f"time stamps off the {dt:g}-s grid by up to {np.max(np.abs(offset)):.3g} s "
                f"(> 1 % of a step); {moved} sample(s) whose nearest slot was taken moved to "
                "the next one")
    return slots, kept


def _grid_from_times(t_s: np.ndarray, z: np.ndarray, fs_hz: float, path: Path, log: QualityLog
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Place time-stamped samples on the nominal grid (:func:`grid_slots`).

    Returns
    -------
    z_grid, missing : numpy.ndarray
        Elevation on the grid (NaN in empty slots) and the mask of empty slots.
    slots, kept : numpy.ndarray
        As :func:`grid_slots`.
    """
    slots, kept = grid_slots(t_s, fs_hz, path, log)
    out = np.full(int(slots[-1]) + 1, np.nan)
    out[slots] = z[kept]
    missing = np.ones(out.size, dtype=bool)
    missing[slots] = False  # logged run by run by quality control, as kind "missing_samples"
    return out, missing, slots, kept


# ----------------------------------------------------------------------------- readers
_DATAWELL_NAME = re.compile(r"(\d{4}-\d{2}-\d{2})T(\d{2})h(\d{2})Z")


def read_datawell_raw(path: Path) -> RawSeries:
    """Datawell raw displacement file: status, heave, north, west (cm), 1.28 Hz."""
    rows = _lines(_read_text(path), path)
    values, _ = _parse_numeric(rows, path, ",", n_cols=4)
    log = QualityLog()
    n = values.shape[0]
    log.add("units", 0.0, n / DATAWELL_FS_HZ, n, "converted",
            "heave column in cm (Datawell raw format), sampling rate 1.28 Hz (format standard)")
    start = None
    station = ""
    m = _DATAWELL_NAME.search(path.name)
    if m:
        stamp = f"{m.group(1)}T{m.group(2)}:{m.group(3)}:00"
        try:
            start = np.datetime64(stamp, "us")
        except ValueError:
            # The data do not depend on it: keep the record, say why it has no start time.
            log.add("start_time", 0.0, n / DATAWELL_FS_HZ, n, "unknown",
                    f"the file name's time {m.group(0)!r} is not a valid UTC time "
                    f"({stamp}); the record has no start time")
        station = path.name[:m.start()].rstrip("}_-{ ")
        nominal = int(round(DEFAULT_BLOCK_S * DATAWELL_FS_HZ))
        if n < nominal:
            log.add("missing_samples", float("nan"), float("nan"), nominal - n,
                    "not localised",
                    f"{n} samples where a 30-min record has {nominal}; the file has no time "
                    "stamps, so the samples are taken as contiguous (positions of the lost "
                    "samples unknown)")
    status = values[:, 0]
    flagged = status != 0
    return RawSeries(values[:, 1] / 100.0, DATAWELL_FS_HZ, start, str(path), station,
                     {"flagged": flagged}, log)


#: What the netCDF/HDF5 libraries and numpy raise on a damaged or odd file (turned into a
#: DataError naming the file; never a traceback).
_FILE_ERRORS = (OSError, ValueError, TypeError, KeyError, IndexError, AttributeError,
                OverflowError, RuntimeError, UnicodeError, MemoryError, ZeroDivisionError)

#: Largest series a reader takes (about 2.5 years at 1.28 Hz): a damaged header that claims
#: more is refused before anything is allocated.
MAX_SAMPLES = 100_000_000

#: Largest filter delay accepted, s (Datawell's is 133.3 s at 1.28 Hz).
MAX_FILTER_DELAY_S = 3600.0

#: Sampling rates a wave record may have, Hz: a step longer than 100 s cannot resolve a sea,
#: and no buoy samples above 1 kHz.
MIN_RATE_HZ, MAX_RATE_HZ = 0.01, 1000.0


def check_rate(fs_hz: float, path, what: str = "sampling rate") -> float:
    """The rate as a float if it is finite and within [MIN_RATE_HZ, MAX_RATE_HZ], else a
    DataError naming the file."""
    fs = float(fs_hz)
    if not (np.isfinite(fs) and MIN_RATE_HZ <= fs <= MAX_RATE_HZ):
        raise DataError(f"{path}: {what} {fs:g} Hz is not a wave record's (must be "
                        f"{MIN_RATE_HZ:g}–{MAX_RATE_HZ:g} Hz)")
    return fs


_EARLIEST = np.datetime64("1900-01-01T00:00:00", "us")
_LATEST = np.datetime64("2200-01-01T00:00:00", "us")


def _nc_series(var, name: str, path: Path) -> np.ndarray:
    """A 1-D numeric variable as float64 with masked (fill) values as NaN."""
    if var.ndim != 1:
        raise DataError(f"{path}: variable {name} has shape {tuple(var.shape)}; expected one "
                        "dimension")
    if var.size > MAX_SAMPLES:
        raise DataError(f"{path}: variable {name} claims {var.size} samples (more than "
                        f"{MAX_SAMPLES}): a damaged file?")
    if np.dtype(var.dtype).kind not in "iufb":
        raise DataError(f"{path}: variable {name} is of type {var.dtype}, not numeric")
    return np.ma.filled(np.ma.asarray(var[:], dtype=np.float64), np.nan)


def _nc_value(var, name: str, path: Path) -> float:
    """A numeric scalar (or the first value of a 1-D variable), finite and not the fill."""
    if np.dtype(var.dtype).kind not in "iuf":
        raise DataError(f"{path}: variable {name} is of type {var.dtype}, not numeric")
    if var.size < 1:
        raise DataError(f"{path}: variable {name} is empty")
    value = np.ma.asarray(var[...]).reshape(-1)[0]
    if value is np.ma.masked:
        raise DataError(f"{path}: variable {name} holds its fill value (no value)")
    value = float(value)
    if not np.isfinite(value):
        raise DataError(f"{path}: variable {name} = {value} is not finite")
    return value


def _check_time(t: np.datetime64, what: str, path: Path) -> np.datetime64:
    if not (_EARLIEST <= t < _LATEST):
        raise DataError(f"{path}: {what} {t} is outside 1900–2200: a damaged time axis?")
    return t


def _cdip_grouped(ds, path: Path, log: QualityLog):
    g = ds.groups["XYZ"]
    need = ("z", "FlagPrimary", "SampleRate", "FilterDelay", "t")
    missing = [v for v in need if v not in g.variables]
    if missing:
        raise DataError(f"{path}: group XYZ lacks variable(s) {', '.join(missing)}")
    z = _nc_series(g["z"], "XYZ/z", path)
    flags = _nc_series(g["FlagPrimary"], "XYZ/FlagPrimary", path)
    fs = _nc_value(g["SampleRate"], "XYZ/SampleRate", path)
    delay = _nc_value(g["FilterDelay"], "XYZ/FilterDelay", path)
    tv = g["t"]
    units = getattr(tv, "units", None)
    if not isinstance(units, str):
        raise DataError(f"{path}: XYZ/t has no units (expected e.g. 'nanoseconds since "
                        "2022-01-02 00:00:00')")
    unit, _, origin = units.partition(" since ")
    scale = {"nanoseconds": 1e-9, "microseconds": 1e-6, "milliseconds": 1e-3,
             "seconds": 1.0}.get(unit.strip())
    if scale is None or not origin:
        raise DataError(f"{path}: XYZ/t units {units!r} not understood")
    t_raw = _nc_series(tv, "XYZ/t", path)
    if t_raw.size != z.size:
        raise DataError(f"{path}: XYZ/t has {t_raw.size} values for {z.size} samples of z")
    if t_raw.size == 0 or not np.all(np.isfinite(t_raw)):
        raise DataError(f"{path}: XYZ/t is empty or holds non-finite times")
    if np.any(np.diff(t_raw) <= 0):
        k = int(np.flatnonzero(np.diff(t_raw) <= 0)[0]) + 1
        raise DataError(f"{path}: XYZ/t does not increase at index {k}")
    try:
        origin_dt = np.datetime64(origin.strip().replace(" ", "T"), "ns")
    except ValueError:
        raise DataError(f"{path}: XYZ/t origin {origin!r} is not a date") from None
    offset_s = t_raw[0] * scale
    if not abs(offset_s) < 1e10:
        raise DataError(f"{path}: XYZ/t starts {offset_s:.3g} s from its origin: a damaged "
                        "time axis?")
    start = _check_time((origin_dt + np.timedelta64(int(round(offset_s * 1e9)), "ns")
                         ).astype("datetime64[us]"), "XYZ start time", path)
    station = ""
    if "Meta" in ds.groups and "name" in ds.groups["Meta"].variables:
        station = str(ds.groups["Meta"]["name"][...])
    if t_raw.size > 1:
        t_s = (t_raw - t_raw[0]) * scale
        jitter = t_s - np.arange(t_s.size) / fs
        if np.max(np.abs(jitter)) > 0.01 / fs:
            log.add("irregular_time", 0.0, t_s[-1], t_s.size, "kept on the nominal grid",
                    f"file time axis departs from start + i/fs by up to "
                    f"{np.max(np.abs(jitter)):.3g} s")
    return z, flags, fs, delay, start, station


def _cdip_flat(ds, path: Path):
    import netCDF4

    need = ("xyzZDisplacement", "xyzFlagPrimary", "xyzStartTime", "xyzSampleRate",
            "xyzFilterDelay")
    missing = [v for v in need if v not in ds.variables]
    if missing:
        raise DataError(f"{path}: not a CDIP xyz file: lacks {', '.join(missing)} "
                        "(and has no XYZ group)")
    z = _nc_series(ds["xyzZDisplacement"], "xyzZDisplacement", path)
    flags = _nc_series(ds["xyzFlagPrimary"], "xyzFlagPrimary", path)
    fs = _nc_value(ds["xyzSampleRate"], "xyzSampleRate", path)
    delay = _nc_value(ds["xyzFilterDelay"], "xyzFilterDelay", path)
    st = ds["xyzStartTime"]
    first = _nc_value(st, "xyzStartTime", path)
    units = getattr(st, "units", None)
    if not isinstance(units, str):
        raise DataError(f"{path}: xyzStartTime has no units")
    try:
        t_first = netCDF4.num2date(first, units, getattr(st, "calendar", "standard"),
                                   only_use_cftime_datetimes=False)
        start = np.datetime64(t_first.isoformat(), "us")
    except _FILE_ERRORS as exc:
        raise DataError(f"{path}: xyzStartTime {first!r} in {units!r} is not a time "
                        f"({exc})") from None
    station = str(getattr(ds, "platform_id", getattr(ds, "id", "")))
    return z, flags, fs, delay, _check_time(start, "xyzStartTime", path), station


def read_cdip_netcdf(path: Path) -> RawSeries:
    """CDIP xyz netCDF (grouped extract or CDIP's flat layout).

    Metadata are validated: z and the flags one-dimensional, numeric and of one length, the
    time axis with units, finite, increasing and as long as z, the sample rate finite and
    > 0, the filter delay finite, not the fill value and at most an hour, the start between
    1900 and 2200. Whatever the netCDF/HDF5 libraries raise on a damaged file is a DataError
    naming the file.
    """
    import netCDF4

    path = Path(path)
    try:
        ds = netCDF4.Dataset(str(path))
    except _FILE_ERRORS as exc:
        raise DataError(f"{path}: not a readable netCDF file ({exc})") from None
    log = QualityLog()
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            if "XYZ" in ds.groups:
                z, flags, fs, delay, start, station = _cdip_grouped(ds, path, log)
            else:
                z, flags, fs, delay, start, station = _cdip_flat(ds, path)
    except DataError:
        raise
    except _FILE_ERRORS as exc:
        raise DataError(f"{path}: damaged netCDF file ({type(exc).__name__}: {exc})") from None
    finally:
        try:
            ds.close()
        except _FILE_ERRORS:
            pass
    if flags.size != z.size:
        raise DataError(f"{path}: {flags.size} primary flags for {z.size} samples of z")
    if z.size < 2:
        raise DataError(f"{path}: {z.size} sample(s) of z; nothing to analyse")
    fs = check_rate(fs, path, "sample rate")
    if abs(delay) > MAX_FILTER_DELAY_S:
        raise DataError(f"{path}: filter delay {delay:g} s is not a filter delay (more than "
                        f"{MAX_FILTER_DELAY_S:g} s)")
    fs = float(f"{fs:.7g}")  # stored as float32: 1.28 reads back as 1.2799999713...
    start = start - np.timedelta64(int(round(delay * 1e6)), "us")
    n = z.size
    log.add("time_reference", 0.0, n / fs, n, "applied",
            f"start time corrected by the filter delay of {delay:g} s (CDIP: t = start + i/fs "
            "− delay)")
    flag_int = np.where(np.isfinite(flags), flags, 9.0)
    with np.errstate(invalid="ignore"):
        fill = np.isclose(z, CDIP_FILL, atol=0.005)
    good_flag = np.isin(flag_int, (1.0, 2.0))
    bad = {"fill_value": fill, "flagged": ~good_flag & ~fill}
    values = ", ".join(f"{v:g}: {int(np.sum(flag_int == v))}" for v in np.unique(flag_int))
    log.add("flags", 0.0, n / fs, int((fill | ~good_flag).sum()), "read",
            f"FlagPrimary counts {{{values}}}; kept 1 (good) and 2 (not evaluated)")
    return RawSeries(z, fs, start, str(path), station, bad, log)


def read_spotter_csv(path: Path, text: str) -> RawSeries:
    """Sofar Spotter displacement CSV (outz in mm, GPS epoch time, an optional flag column)."""
    rows = _lines(text, path)
    header = [c.strip() for c in rows[0][1].split(",")]
    try:
        iz = next(i for i, h in enumerate(header) if h.lower().startswith("outz"))
        it = next(i for i, h in enumerate(header) if h.lower().startswith("gps_epoch_time"))
    except StopIteration:
        raise DataError(f"{path}: Spotter header lacks outz(mm) or GPS_Epoch_Time(s)") from None
    n_num = len(header)
    data = rows[1:]
    if not data:
        raise DataError(f"{path}: header only, no data lines")
    values, flags = _spotter_cells(data, path, n_num, it, iz)
    log = QualityLog()
    t = values[:, 0]
    steps = np.diff(t)
    pos = steps[steps > 0]
    if pos.size == 0:
        raise DataError(f"{path}: time stamps do not advance")
    step = float(np.median(pos))
    if not (np.isfinite(step) and 1.0 / MAX_RATE_HZ <= step <= 1.0 / MIN_RATE_HZ):
        raise DataError(f"{path}: median time step {step:.6g} s gives no wave-record "
                        "sampling rate (Spotter logs are at 2.5 Hz)")
    fs = check_rate(round(100.0 / step) / 100.0, path)  # Spotter rates are 2.5 Hz: drop clock noise
    unit = header[iz].lower()
    factor = 0.001 if "mm" in unit else _unit_factor_from_text(unit, path) or 0.001
    log.add("units", 0.0, float("nan"), len(data), "converted", f"{header[iz]} to m, fs {fs} Hz "
            "from the median time step")
    z, missing, slots, kept = _grid_from_times(t, values[:, 1] * factor, fs, path, log)
    init = np.zeros(z.size, dtype=bool)
    init[slots[flags[kept] == "I"]] = True
    for other in sorted(set(np.unique(flags).tolist()) - {"", "I"}):
        k = int(np.sum(flags == other))
        log.add("flag", float("nan"), float("nan"), k, "kept",
                f"flag {other!r} on {k} sample(s) (meaning undocumented)")
    start = _epoch_start(t[0], path)
    return RawSeries(z, fs, start, str(path), "", {"missing_samples": missing, "flagged": init},
                     log, n_read=len(data), n_refused=int((~kept).sum()))


def _epoch_start(t0_s: float, path: Path) -> np.datetime64:
    """UTC time of a GPS/Unix epoch stamp, s; a stamp outside 1970–2200 is a DataError."""
    if not (0.0 <= t0_s < 7.3e9):
        raise DataError(f"{path}: first time stamp {t0_s:.6g} s is not an epoch time between "
                        "1970 and 2200")
    return np.datetime64(int(round(t0_s * 1e6)), "us")


def _spotter_cells(data: list[tuple[int, str]], path: Path, n_num: int, it: int, iz: int
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Time and outz columns (floats) and the flag column (text, '' when absent).

    One pass with numpy when every line has the same number of cells (the Spotter's own
    files); otherwise line by line, naming the first line at fault.
    """
    counts = {line.count(",") + 1 for _, line in data}
    if len(counts) == 1 and counts <= {n_num, n_num + 1}:
        width = counts.pop()
        cells = np.array(",".join(line for _, line in data).split(","), dtype=object)
        cells = cells.reshape(len(data), width)
        try:
            values = np.stack([cells[:, it].astype(float), cells[:, iz].astype(float)], axis=1)
        except ValueError:
            values = None
        if values is not None:
            flags = (np.char.strip(cells[:, n_num].astype(str)) if width > n_num
                     else np.full(len(data), "", dtype="<U1"))
            return values, flags
    values = np.empty((len(data), 2))
    flags: list[str] = []
    for r, (lineno, line) in enumerate(data):
        cells = _split(line, ",")
        if len(cells) not in (n_num, n_num + 1):
            raise DataError(f"{path}: line {lineno} has {len(cells)} column(s), expected "
                            f"{n_num} or {n_num + 1} (truncated or malformed line)")
        values[r, 0] = _to_float(cells[it], path, lineno, it)
        values[r, 1] = _to_float(cells[iz], path, lineno, iz)
        flags.append(cells[n_num] if len(cells) > n_num else "")
    return values, np.array(flags, dtype=str)


def _unit_factor_from_text(text: str, path: Path) -> float | None:
    m = re.search(r"[\(\[]\s*(mm|cm|m)\s*[\)\]]", text.lower())
    return _UNIT_FACTORS[m.group(1)] if m else None


def read_text_table(path: Path, text: str, fs: float | None = None, units: str | None = None,
                    column: str | None = None) -> RawSeries:
    """Plain text/CSV: time + elevation columns, or an elevation column with ``fs`` given."""
    rows = _lines(text, path)
    delimiter = _delimiter_of(rows[0][1])
    head = _split(rows[0][1], delimiter)
    header = None
    if not all(_is_numeric(c) for c in head):
        header, rows = head, rows[1:]
        if not rows:
            raise DataError(f"{path}: header only, no data lines")
    values, _ = _parse_numeric(rows, path, delimiter)
    n_cols = values.shape[1]
    if header is not None and len(header) != n_cols:
        raise DataError(f"{path}: header line has {len(header)} column(s) but the data rows "
                        f"have {n_cols}")
    log = QualityLog()
    # which column is time, which is elevation
    names = [h.lower() for h in header] if header else None
    t_col = None
    if names:
        t_col = next((i for i, h in enumerate(names) if h.split("(")[0].strip() in
                      ("t", "time", "time_s", "seconds", "sec")), None)
    elif n_cols >= 2 and fs is None:
        t_col = 0
    if column is not None:
        if column.isdigit():
            z_col = int(column)
        elif names and column.lower() in [h.split("(")[0].strip() for h in names]:
            z_col = [h.split("(")[0].strip() for h in names].index(column.lower())
        else:
            raise ConfigError(f"{path}: column {column!r} not found (columns: "
                              f"{', '.join(header) if header else n_cols})")
        if z_col >= n_cols:
            raise ConfigError(f"{path}: column index {z_col} out of range ({n_cols} columns)")
    else:
        candidates = [i for i in range(n_cols) if i != t_col]
        if names:
            zn = [i for i in candidates if names[i].split("(")[0].strip() in
                  ("z", "eta", "elevation", "heave", "surface_elevation")]
            candidates = zn or candidates
        if not candidates:
            raise DataError(f"{path}: only a time column; no elevation column found")
        z_col = candidates[0]
    # units
    factor = _UNIT_FACTORS.get(units.lower()) if units else None
    if units and factor is None:
        raise ConfigError(f"{path}: units={units!r}; expected m, cm or mm")
    if factor is None and header:
        factor = _unit_factor_from_text(header[z_col], path)
    if factor is None:
        factor = 1.0
        log.add("assumption", float("nan"), float("nan"), values.shape[0], "assumed",
                "elevation units not stated (header or units=...): metres assumed")
    z = values[:, z_col] * factor
    if t_col is not None and fs is None:
        t = values[:, t_col]
        if t.size < 2:
            raise DataError(f"{path}: fewer than 2 samples")
        steps = np.diff(t)
        pos = steps[steps > 0]
        if pos.size == 0:
            raise DataError(f"{path}: time column does not advance")
        step = float(np.median(pos))
        if not (np.isfinite(step) and step > 0):
            raise DataError(f"{path}: cannot derive a sampling rate from the time column")
        fs_est = check_rate(float(f"{1.0 / step:.9g}"), path,  # drop round-off of the stamps
                            "sampling rate from the median time step:")
        z, missing, _, kept = _grid_from_times(t, z, fs_est, path, log)
        fs_used = fs_est
        n_refused = int((~kept).sum())
        bad = {"missing_samples": missing}
        t_offset = float(t[0])
        if t_offset != 0.0:
            log.add("time_reference", 0.0, float("nan"), 0, "noted",
                    f"first time stamp {t_offset:g} s (record time counted from it)")
    else:
        if fs is None:
            raise DataError(f"{path}: no time column; give the sampling rate, e.g. "
                            f"'{path}#fs=1.28'")
        fs_used = float(fs)
        if not (np.isfinite(fs_used) and MIN_RATE_HZ <= fs_used <= MAX_RATE_HZ):
            raise ConfigError(f"{path}: fs={fs} must be {MIN_RATE_HZ:g}–{MAX_RATE_HZ:g} Hz")
        bad = {}
        n_refused = 0
        log.add("time_reference", 0.0, z.size / fs_used, z.size, "assumed",
                f"no time column used: uniform sampling at {fs_used:g} Hz as given")
    return RawSeries(z, fs_used, None, str(path), "", bad, log, n_read=values.shape[0],
                     n_refused=n_refused)


def detect_format(path: Path, text: str | None) -> str:
    """'cdip-netcdf', 'datawell-raw', 'spotter-csv' or 'text'."""
    name = path.name.lower()
    if name.endswith((".nc", ".nc4", ".netcdf")):
        return "cdip-netcdf"
    if text is None:
        return "text"
    first = next((ln for ln in text.splitlines() if ln.strip()), "")
    if "outz" in first.lower() and "gps_epoch_time" in first.lower():
        return "spotter-csv"
    cells = [c.strip() for c in first.split(",")]
    if name.endswith(".raw") or (len(cells) == 4 and all(re.fullmatch(r"-?\d+", c) for c in cells)):
        return "datawell-raw"
    return "text"


def read_series(path, fs=None, units=None, column=None) -> RawSeries:
    """Read a file into a :class:`RawSeries` (no quality control yet).

    Raises
    ------
    DataError
        Naming the file and the problem, for anything a missing, damaged or malformed file
        can cause (decompression, decoding, netCDF/HDF5, types, shapes, overflow).
    ConfigError
        Options that do not apply to the file (``fs``/``units`` for netCDF, a missing
        ``column``).
    """
    path = Path(path)
    if not path.exists():
        raise DataError(f"{path}: file not found")
    if path.is_dir():
        raise DataError(f"{path}: is a folder; give a file (or use `wectune records`)")
    if path.suffix.lower() in (".nc", ".nc4", ".netcdf"):
        if fs is not None or units is not None:
            raise ConfigError(f"{path}: fs/units options do not apply to netCDF files")
        return read_cdip_netcdf(path)
    try:
        with open(path, "rb") as fh:
            magic = fh.read(4)
    except OSError as exc:
        raise DataError(f"{path}: cannot read ({exc.strerror})") from None
    if magic[:3] == b"CDF" or magic == b"\x89HDF":
        return read_cdip_netcdf(path)
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)
            text = _read_text(path)
            fmt = detect_format(path, text)
            if fmt == "spotter-csv":
                return read_spotter_csv(path, text)
            if fmt == "datawell-raw":
                return read_datawell_raw(path)
            return read_text_table(path, text, fs=fs, units=units, column=column)
    except (DataError, ConfigError):
        raise
    except _FILE_ERRORS as exc:
        raise DataError(f"{path}: cannot read ({type(exc).__name__}: {exc})") from None


# ----------------------------------------------------------------------------- blocks
def _record_from(raw: RawSeries, a: int, b: int, label: str, qc: QCSettings) -> SeaRecord:
    log = QualityLog()
    log.extend(raw.log) if a == 0 and b == raw.n else None
    if not (a == 0 and b == raw.n):
        for e in raw.log:  # keep file-level notes and findings inside this block
            if not np.isfinite(e.start_s) or e.end_s > a / raw.fs_hz and e.start_s < b / raw.fs_hz:
                log.add(e.kind, e.start_s - a / raw.fs_hz if np.isfinite(e.start_s) else e.start_s,
                        e.end_s - a / raw.fs_hz if np.isfinite(e.end_s) else e.end_s, e.n,
                        e.action, e.detail + " (file-level finding)")
    start = None
    if raw.start_time is not None:
        start = raw.start_time + np.timedelta64(int(round(a / raw.fs_hz * 1e6)), "us")
    bad = {k: m[a:b] for k, m in raw.bad.items() if k != "missing_samples"}
    if "missing_samples" in raw.bad:
        bad["missing_samples"] = raw.bad["missing_samples"][a:b]
    z = apply_qc(raw.z_m[a:b], bad, raw.fs_hz, label, log, start, qc)
    return SeaRecord(z, raw.fs_hz, start, label, raw.station, log)


def block_size(block_s: float, fs_hz: float) -> int:
    """Nominal block length in samples, ``round(block_s·fs)``."""
    if not (np.isfinite(block_s) and block_s > 0):
        raise ConfigError(f"block_s={block_s}: must be > 0 s")
    size = int(round(block_s * fs_hz))
    if size < 2:
        raise ConfigError(f"block_s={block_s} s is shorter than 2 samples at {fs_hz} Hz")
    return size


#: A block may be this many samples short of its nominal length: a 30-minute Waverider file
#: holds 2302–2304 of the 2304 samples of 1800 s at 1.28 Hz.
BLOCK_SHORT_SAMPLES = 2


def invalid_mask(raw: RawSeries, qc: QCSettings = DEFAULT_QC) -> np.ndarray:
    """Samples the source marks invalid (flags, fill values, empty slots) or that are not
    finite or beyond ±``qc.max_abs_m``: what quality control cannot keep as they are."""
    invalid = ~np.isfinite(raw.z_m)
    for m in raw.bad.values():
        invalid |= m
    with np.errstate(invalid="ignore"):
        invalid |= np.abs(raw.z_m) > qc.max_abs_m
    return invalid


def good_spans(invalid: np.ndarray, max_fill_samples: int) -> list[tuple[int, int]]:
    """[start, stop) spans between the invalid runs longer than ``max_fill_samples`` (those
    quality control would refuse); shorter runs stay inside a span (they are filled)."""
    n = invalid.size
    cuts = [(a, b) for a, b in runs(invalid) if b - a > max_fill_samples]
    spans, at = [], 0
    for a, b in cuts:
        if a > at:
            spans.append((at, a))
        at = b
    if at < n:
        spans.append((at, n))
    return spans


def file_blocks(raw: RawSeries, block_s: float = DEFAULT_BLOCK_S,
                qc: QCSettings = DEFAULT_QC) -> list[tuple[int, int]]:
    """[start, stop) grid indices of the blocks of a file: the one rule of ``path#block=N``,
    :func:`split_blocks` and :func:`list_records`.

    * A file shorter than one block is its one block (whatever its gaps).
    * Otherwise blocks are laid on the contiguous data: the file is cut at every run of
      invalid samples longer than the ``qc.max_fill_samples`` that may be filled
      (:func:`good_spans`), and each span holds consecutive blocks of ``block_s`` from its
      first sample; the last block of a span may be up to :data:`BLOCK_SHORT_SAMPLES` short.
      A span shorter than that holds no block (``list_records`` lists it, and why).
    """
    size = block_size(block_s, raw.fs_hz)
    if raw.n < size:
        return [(0, raw.n)]
    out = []
    for a, b in good_spans(invalid_mask(raw, qc), qc.max_fill_samples):
        k = (b - a + BLOCK_SHORT_SAMPLES) // size
        out.extend((a + i * size, min(a + (i + 1) * size, b)) for i in range(k))
    return out


def split_blocks(path, block_s: float = DEFAULT_BLOCK_S, fs=None, units=None, column=None,
                 qc: QCSettings = DEFAULT_QC) -> list[SeaRecord | DataError]:
    """All blocks of a file (:func:`file_blocks`), each a record or the DataError that
    refused it."""
    raw = read_series(path, fs=fs, units=units, column=column)
    out: list[SeaRecord | DataError] = []
    for i, (a, b) in enumerate(file_blocks(raw, block_s, qc)):
        try:
            out.append(_record_from(raw, a, b, f"{path}#block={i}", qc))
        except DataError as exc:
            out.append(exc)
    return out


def load_file(path, block=None, block_s=None, fs=None, units=None, column=None,
              qc: QCSettings = DEFAULT_QC) -> SeaRecord:
    """Load a file (whole, or one block of :func:`file_blocks`) as a quality-controlled
    record."""
    fs_v = _opt_float(fs, "fs", path)
    raw = read_series(path, fs=fs_v, units=units, column=column)
    if block is None:
        if block_s is not None:
            raise ConfigError(f"{path}: block_s given without block=N")
        try:
            return _record_from(raw, 0, raw.n, str(path), qc)
        except DataError as exc:
            if raw.n > DEFAULT_BLOCK_S * raw.fs_hz:
                raise DataError(f"{exc}; list the usable blocks with `wectune records {path}` "
                                f"and pick one with '{path}#block=N'") from None
            raise
    try:
        index = int(block)
    except ValueError:
        raise ConfigError(f"{path}: block={block!r} is not an integer") from None
    length = _opt_float(block_s, "block_s", path) or DEFAULT_BLOCK_S
    bounds = file_blocks(raw, length, qc)
    if not 0 <= index < len(bounds):
        raise ConfigError(f"{path}: block={index} out of range: the file holds {len(bounds)} "
                          f"block(s) of {length:g} s on its contiguous data (see `wectune "
                          f"records {path}`)")
    a, b = bounds[index]
    return _record_from(raw, a, b, f"{path}#block={index}", qc)


def _opt_float(value, key: str, path) -> float | None:
    if value is None:
        return None
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{path}: {key}={value!r} is not a number") from None


#: The one rule of which files are records: these endings (any case) ...
RECORD_SUFFIXES = (".raw", ".nc", ".nc4", ".csv", ".csv.gz", ".dat", ".dat.gz", ".txt",
                   ".txt.gz")
#: ... except these (the position logs beside Spotter displacement files).
NOT_RECORD_SUFFIXES = ("_loc.csv", "_loc.csv.gz")


def is_record_file(path) -> bool:
    """True for a file whose name says it is a record (:data:`RECORD_SUFFIXES`, not
    :data:`NOT_RECORD_SUFFIXES`, not hidden). The one rule of ``wectune records`` and of
    study folders."""
    name = Path(path).name.lower()
    return (not name.startswith(".") and name.endswith(RECORD_SUFFIXES)
            and not name.endswith(NOT_RECORD_SUFFIXES))


def data_files(path) -> list[Path]:
    """The record files of a folder and of its sub-folders (:func:`is_record_file`, sorted
    by path; hidden folders skipped), or the file itself."""
    p = Path(path)
    if p.is_dir():
        found = []
        for root, dirs, files in os.walk(p):
            dirs[:] = sorted(d for d in dirs if not d.startswith("."))
            found.extend(Path(root) / f for f in files if is_record_file(f))
        return sorted(found)
    if not p.exists():
        raise DataError(f"{p}: no such file or folder")
    return [p]


def _block_labels(f: Path, raw: RawSeries, bounds: list[tuple[int, int]]) -> list[str]:
    """The record spec of each block of a file: the file itself when it is one block."""
    if len(bounds) == 1 and bounds[0] == (0, raw.n):
        return [str(f)]
    return [f"{f}#block={i}" for i in range(len(bounds))]


def block_specs(path, block_s: float = DEFAULT_BLOCK_S, qc: QCSettings = DEFAULT_QC
                ) -> list[tuple[str, str | None]]:
    """``(spec, start_time)`` of every block of a file or folder, as :func:`list_records`
    names them, each file read once and no block's statistics computed (the records a study
    or a sweep runs; ISO start time or None). An unreadable file is its own path, whose
    loading then says why."""
    out: list[tuple[str, str | None]] = []
    for f in data_files(path):
        try:
            raw = read_series(f)
            bounds = file_blocks(raw, block_s, qc)
        except (DataError, ConfigError):
            out.append((str(f), None))
            continue
        out.extend((label, _start_of(raw, a))
                   for label, (a, _) in zip(_block_labels(f, raw, bounds), bounds))
    return out


def list_records(path, block_s: float = DEFAULT_BLOCK_S, qc: QCSettings = DEFAULT_QC
                 ) -> list[dict]:
    """Describe what a file or folder (with its sub-folders) holds: one row per block
    (usable or refused) and one per stretch of a file in no block, saying why.

    Every sample of a readable file is counted in exactly one row (``n_file_samples``):
    those in usable blocks are kept, the others are refused with the row's reason, so the
    rows of a file sum to the samples the file holds.

    Returns
    -------
    list of dict
        ``spec`` (to pass to :func:`~wectune.waves.load_record`; ``""`` for a row that is no
        block), ``file``, ``block``, ``start_time``, ``duration_s``, ``n_samples`` (grid
        slots), ``n_file_samples``, ``fs_hz``, ``usable``, ``Hs_m`` (Hm0, NaN if refused),
        ``n_filled``, ``n_spikes``, ``longest_gap_s``, ``reason``.
    """
    from wectune.waves.spectra import sea_state_statistics

    rows = []
    for f in data_files(path):
        try:
            raw = read_series(f)
            bounds = file_blocks(raw, block_s, qc)
        except (DataError, ConfigError) as exc:
            rows.append({"spec": str(f), "file": str(f), "block": None, "usable": False,
                         "n_file_samples": 0, "reason": str(exc)})
            continue
        labels = _block_labels(f, raw, bounds)
        invalid_all = invalid_mask(raw, qc)
        from_file = raw.from_file
        covered = np.zeros(raw.n, dtype=bool)
        single = len(bounds) == 1 and bounds[0] == (0, raw.n)
        for i, ((a, b), label) in enumerate(zip(bounds, labels)):
            covered[a:b] = True
            gaps = [(y - x) for x, y in runs(invalid_all[a:b])]
            row = {"spec": label, "file": str(f), "block": None if single else i,
                   "start_time": _start_of(raw, a), "duration_s": (b - a) / raw.fs_hz,
                   "n_samples": b - a, "n_file_samples": int(from_file[a:b].sum()),
                   "fs_hz": raw.fs_hz,
                   "longest_gap_s": (max(gaps) / raw.fs_hz) if gaps else 0.0}
            try:
                rec = _record_from(raw, a, b, label, qc)
                try:
                    hs = sea_state_statistics(rec)["Hs_m"]
                except ParameterError as exc:  # too short for a spectrum
                    raise DataError(f"{label}: refused — {exc}") from None
                row.update(usable=True, Hs_m=hs, n_filled=rec.quality.n_of_kind("gap"),
                           n_spikes=rec.quality.n_of_kind("spike"), reason="")
            except DataError as exc:
                row.update(usable=False, Hs_m=float("nan"), n_filled=0, n_spikes=0,
                           reason=str(exc))
            rows.append(row)
        for a, b in runs(~covered):
            n_bad = int(invalid_all[a:b].sum())
            parts = []
            if n_bad:
                kinds = sorted(k for k, m in raw.bad.items() if np.any(m[a:b]))
                known = np.zeros(b - a, dtype=bool)
                for m in raw.bad.values():
                    known |= m[a:b]
                if np.any(~np.isfinite(raw.z_m[a:b]) & ~known):
                    kinds.append("non_finite")
                longest = max(y - x for x, y in runs(invalid_all[a:b]))
                parts.append(f"{n_bad} invalid sample(s) ({', '.join(kinds) or 'implausible'}; "
                             f"longest run {longest / raw.fs_hz:.1f} s, more than the "
                             f"{qc.max_fill_samples} that may be filled)")
            if b - a - n_bad:
                parts.append(f"{b - a - n_bad} valid sample(s) in stretches shorter than a "
                             f"{block_s:g}-s block")
            rows.append({"spec": "", "file": str(f), "block": None,
                         "start_time": _start_of(raw, a), "duration_s": (b - a) / raw.fs_hz,
                         "n_samples": b - a, "n_file_samples": int(from_file[a:b].sum()),
                         "fs_hz": raw.fs_hz, "usable": False, "Hs_m": float("nan"),
                         "longest_gap_s": 0.0, "n_filled": 0, "n_spikes": 0,
                         "reason": "not in a block: " + "; ".join(parts)})
        if raw.n_refused:
            entries = [e for e in raw.log if e.action == "refused"]
            rows.append({"spec": "", "file": str(f), "block": None, "start_time": None,
                         "duration_s": 0.0, "n_samples": 0, "n_file_samples": raw.n_refused,
                         "fs_hz": raw.fs_hz, "usable": False, "Hs_m": float("nan"),
                         "longest_gap_s": 0.0, "n_filled": 0, "n_spikes": 0,
                         "reason": "refused while reading: " + "; ".join(
                             e.detail for e in entries)})
    return rows


def _start_of(raw: RawSeries, a: int) -> str | None:
    if raw.start_time is None:
        return None
    return str(raw.start_time + np.timedelta64(int(round(a / raw.fs_hz * 1e6)), "us"))
