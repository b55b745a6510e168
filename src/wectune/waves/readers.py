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
import zlib
import re
from pathlib import Path

import numpy as np

from wectune.errors import ConfigError, DataError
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
    """

    z_m: np.ndarray
    fs_hz: float
    start_time: np.datetime64 | None
    source: str
    station: str
    bad: dict[str, np.ndarray]
    log: QualityLog

    @property
    def n(self) -> int:
        return int(self.z_m.size)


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
def _grid_from_times(t_s: np.ndarray, z: np.ndarray, fs_hz: float, path: Path, log: QualityLog
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Place time-stamped samples on the nominal grid; return (z on grid, missing mask)."""
    if not np.all(np.isfinite(t_s)):
        bad = int(np.flatnonzero(~np.isfinite(t_s))[0])
        raise DataError(f"{path}: time stamp of sample {bad} is not finite")
    dt = 1.0 / fs_hz
    rel = (t_s - t_s[0]) / dt
    idx = np.round(rel).astype(np.int64)
    steps = np.diff(idx)
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        raise DataError(f"{path}: time stamps not increasing on the {dt:g}-s grid at sample "
                        f"{k + 1} (t = {t_s[k]:.3f} s then {t_s[k + 1]:.3f} s): duplicated "
                        "or out-of-order samples")
    jitter = (rel - idx) * dt
    irregular = np.abs(jitter) > 0.01 * dt
    if np.any(irregular):
        log.add("irregular_time", float(idx[irregular][0] * dt), float(idx[irregular][-1] * dt),
                int(irregular.sum()), "snapped to the nominal grid",
                f"time stamps off the {dt:g}-s grid by up to {np.max(np.abs(jitter)):.3g} s "
                f"(> 1 % of a step)")
    if idx[-1] + 1 > 50 * z.size + 1000:
        raise DataError(f"{path}: time stamps span {idx[-1] * dt:.0f} s for {z.size} samples: "
                        "wrong time column or sampling rate?")
    out = np.full(int(idx[-1]) + 1, np.nan)
    out[idx] = z
    missing = np.ones(out.size, dtype=bool)
    missing[idx] = False  # logged run by run by quality control, as kind "missing_samples"
    return out, missing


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


def _nc_value(var) -> float:
    return float(np.asarray(var[...]).reshape(-1)[0])


def read_cdip_netcdf(path: Path) -> RawSeries:
    """CDIP xyz netCDF (grouped extract or CDIP's flat layout)."""
    import netCDF4

    try:
        ds = netCDF4.Dataset(str(path))
    except (OSError, ValueError) as exc:
        raise DataError(f"{path}: not a readable netCDF file ({exc})") from None
    try:
        log = QualityLog()
        if "XYZ" in ds.groups:
            g = ds.groups["XYZ"]
            need = ("z", "FlagPrimary", "SampleRate", "FilterDelay", "t")
            missing = [v for v in need if v not in g.variables]
            if missing:
                raise DataError(f"{path}: group XYZ lacks variable(s) {', '.join(missing)}")
            z = np.ma.filled(g["z"][:].astype(np.float64), np.nan)
            flags = np.ma.filled(g["FlagPrimary"][:], 9).astype(np.int64)
            fs = _nc_value(g["SampleRate"])
            delay = _nc_value(g["FilterDelay"])
            tv = g["t"]
            unit, _, origin = tv.units.partition(" since ")
            scale = {"nanoseconds": 1e-9, "microseconds": 1e-6, "milliseconds": 1e-3,
                     "seconds": 1.0}.get(unit.strip())
            if scale is None or not origin:
                raise DataError(f"{path}: XYZ/t units {tv.units!r} not understood")
            t_raw = np.asarray(tv[:], dtype=np.float64)
            try:
                origin_dt = np.datetime64(origin.strip().replace(" ", "T"), "ns")
            except ValueError:
                raise DataError(f"{path}: XYZ/t origin {origin!r} is not a date") from None
            start = (origin_dt + np.timedelta64(int(round(t_raw[0] * scale * 1e9)), "ns")
                     ).astype("datetime64[us]")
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
        else:
            need = ("xyzZDisplacement", "xyzFlagPrimary", "xyzStartTime", "xyzSampleRate",
                    "xyzFilterDelay")
            missing = [v for v in need if v not in ds.variables]
            if missing:
                raise DataError(f"{path}: not a CDIP xyz file: lacks {', '.join(missing)} "
                                "(and has no XYZ group)")
            z = np.ma.filled(ds["xyzZDisplacement"][:].astype(np.float64), np.nan)
            flags = np.ma.filled(ds["xyzFlagPrimary"][:], 9).astype(np.int64)
            fs = _nc_value(ds["xyzSampleRate"])
            delay = _nc_value(ds["xyzFilterDelay"])
            st = ds["xyzStartTime"]
            t_first = netCDF4.num2date(st[...], st.units, getattr(st, "calendar", "standard"),
                                       only_use_cftime_datetimes=False)
            start = np.datetime64(t_first.isoformat(), "us")
            station = str(getattr(ds, "platform_id", getattr(ds, "id", "")))
    finally:
        ds.close()
    if not (np.isfinite(fs) and fs > 0):
        raise DataError(f"{path}: sample rate {fs} Hz is not valid")
    fs = float(f"{fs:.7g}")  # stored as float32: 1.28 reads back as 1.2799999713...
    start = start - np.timedelta64(int(round(delay * 1e6)), "us")
    n = z.size
    log.add("time_reference", 0.0, n / fs, n, "applied",
            f"start time corrected by the filter delay of {delay:g} s (CDIP: t = start + i/fs "
            "− delay)")
    with np.errstate(invalid="ignore"):
        fill = np.isclose(z, CDIP_FILL, atol=0.005)
    flagged = ~np.isin(flags, (1, 2)) & ~fill
    fill_flagged = fill | ~np.isin(flags, (1, 2))
    bad = {"fill_value": fill, "flagged": flagged & ~fill}
    values = ", ".join(f"{v}: {int(np.sum(flags == v))}" for v in np.unique(flags))
    log.add("flags", 0.0, n / fs, int(fill_flagged.sum()), "read",
            f"FlagPrimary counts {{{values}}}; kept 1 (good) and 2 (not evaluated)")
    return RawSeries(z, fs, start, str(path), station, bad, log)


def read_spotter_csv(path: Path, text: str) -> RawSeries:
    """Sofar Spotter displacement CSV (outz in mm, GPS epoch time)."""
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
    n_cols = len(_split(data[0][1], ","))
    values = np.empty((len(data), 2))
    flags: list[str] = []
    for r, (lineno, line) in enumerate(data):
        cells = _split(line, ",")
        if len(cells) not in (n_num, n_num + 1) or len(cells) < max(iz, it) + 1:
            raise DataError(f"{path}: line {lineno} has {len(cells)} column(s), expected "
                            f"{n_cols} (truncated or malformed line)")
        values[r, 0] = _to_float(cells[it], path, lineno, it)
        values[r, 1] = _to_float(cells[iz], path, lineno, iz)
        flags.append(cells[n_num] if len(cells) > n_num else "")
    log = QualityLog()
    t = values[:, 0]
    steps = np.diff(t)
    pos = steps[steps > 0]
    if pos.size == 0:
        raise DataError(f"{path}: time stamps do not advance")
    fs = 1.0 / float(np.median(pos))
    fs = round(fs * 100.0) / 100.0  # Spotter rates are 2.5 Hz; drop clock noise
    unit = header[iz].lower()
    factor = 0.001 if "mm" in unit else _unit_factor_from_text(unit, path) or 0.001
    log.add("units", 0.0, float("nan"), len(data), "converted", f"{header[iz]} to m, fs {fs} Hz "
            "from the median time step")
    z, missing = _grid_from_times(t, values[:, 1] * factor, fs, path, log)
    flag_arr = np.array(flags)
    idx = np.round((t - t[0]) * fs).astype(np.int64)
    init = np.zeros(z.size, dtype=bool)
    init[idx[flag_arr == "I"]] = True
    for other in sorted(set(flags) - {"", "I"}):
        k = int(np.sum(flag_arr == other))
        log.add("flag", float("nan"), float("nan"), k, "kept",
                f"flag {other!r} on {k} sample(s) (meaning undocumented)")
    start = np.datetime64(int(round(t[0] * 1e6)), "us")
    return RawSeries(z, fs, start, str(path), "", {"missing_samples": missing, "flagged": init},
                     log)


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
        fs_est = float(f"{1.0 / float(np.median(pos)):.9g}")  # drop round-off of the stamps
        if not np.isfinite(fs_est) or fs_est <= 0:
            raise DataError(f"{path}: cannot derive a sampling rate from the time column")
        z, missing = _grid_from_times(t, z, fs_est, path, log)
        fs_used = fs_est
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
        if not (np.isfinite(fs_used) and fs_used > 0):
            raise ConfigError(f"{path}: fs={fs} must be > 0 Hz")
        bad = {}
        log.add("time_reference", 0.0, z.size / fs_used, z.size, "assumed",
                f"no time column used: uniform sampling at {fs_used:g} Hz as given")
    return RawSeries(z, fs_used, None, str(path), "", bad, log)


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
    """Read a file into a :class:`RawSeries` (no quality control yet)."""
    path = Path(path)
    if not path.exists():
        raise DataError(f"{path}: file not found")
    if path.is_dir():
        raise DataError(f"{path}: is a folder; give a file (or use `wectune records`)")
    if path.suffix.lower() in (".nc", ".nc4", ".netcdf"):
        if fs is not None or units is not None:
            raise ConfigError(f"{path}: fs/units options do not apply to netCDF files")
        return read_cdip_netcdf(path)
    with open(path, "rb") as fh:
        magic = fh.read(4)
    if magic[:3] == b"CDF" or magic == b"\x89HDF":
        return read_cdip_netcdf(path)
    text = _read_text(path)
    fmt = detect_format(path, text)
    if fmt == "spotter-csv":
        return read_spotter_csv(path, text)
    if fmt == "datawell-raw":
        return read_datawell_raw(path)
    return read_text_table(path, text, fs=fs, units=units, column=column)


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


def block_bounds(n: int, fs_hz: float, block_s: float) -> list[tuple[int, int]]:
    """[start, stop) indices of the consecutive whole blocks of ``block_s`` seconds."""
    if not (np.isfinite(block_s) and block_s > 0):
        raise ConfigError(f"block_s={block_s}: must be > 0 s")
    size = int(round(block_s * fs_hz))
    if size < 2:
        raise ConfigError(f"block_s={block_s} s is shorter than 2 samples at {fs_hz} Hz")
    return [(k * size, (k + 1) * size) for k in range(n // size)]


def file_blocks(n: int, fs_hz: float, block_s: float) -> list[tuple[int, int]]:
    """The blocks a file is cut into: its whole blocks of ``block_s`` seconds, or, when it is
    shorter than one block (a 30-minute buoy file a sample or two short of 1800 s, say), the
    whole file as its one block. The one rule of ``path#block=N``, :func:`split_blocks` and
    :func:`list_records`."""
    return block_bounds(n, fs_hz, block_s) or [(0, n)]


def split_blocks(path, block_s: float = DEFAULT_BLOCK_S, fs=None, units=None, column=None,
                 qc: QCSettings = DEFAULT_QC) -> list[SeaRecord | DataError]:
    """All consecutive blocks of a file, each a record or the DataError that refused it.

    Blocks are aligned to the file start; a trailing partial block is not returned (listed by
    :func:`list_records`). A file shorter than one block gives one record of the whole file.
    """
    raw = read_series(path, fs=fs, units=units, column=column)
    bounds = file_blocks(raw.n, raw.fs_hz, block_s)
    out: list[SeaRecord | DataError] = []
    for i, (a, b) in enumerate(bounds):
        try:
            out.append(_record_from(raw, a, b, f"{path}#block={i}", qc))
        except DataError as exc:
            out.append(exc)
    return out


def load_file(path, block=None, block_s=None, fs=None, units=None, column=None,
              qc: QCSettings = DEFAULT_QC) -> SeaRecord:
    """Load a file (whole, or one block of it) as a quality-controlled record."""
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
    bounds = file_blocks(raw.n, raw.fs_hz, length)
    if not 0 <= index < len(bounds):
        raise ConfigError(f"{path}: block={index} out of range: the file holds {len(bounds)} "
                          f"whole block(s) of {length:g} s")
    a, b = bounds[index]
    return _record_from(raw, a, b, f"{path}#block={index}", qc)


def _opt_float(value, key: str, path) -> float | None:
    if value is None:
        return None
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{path}: {key}={value!r} is not a number") from None


_DATA_SUFFIXES = (".raw", ".nc", ".csv", ".csv.gz", ".dat", ".txt", ".txt.gz", ".dat.gz")


def data_files(path) -> list[Path]:
    """The record files of a folder (by extension, sorted), or the file itself."""
    p = Path(path)
    if p.is_dir():
        files = [f for f in sorted(p.iterdir()) if f.is_file()
                 and f.name.lower().endswith(_DATA_SUFFIXES)
                 and not f.name.lower().endswith(("_loc.csv",))]
        return files
    if not p.exists():
        raise DataError(f"{p}: no such file or folder")
    return [p]


def list_records(path, block_s: float = DEFAULT_BLOCK_S, qc: QCSettings = DEFAULT_QC
                 ) -> list[dict]:
    """Describe what a file or folder holds: one row per block (usable or refused).

    Returns
    -------
    list of dict
        ``spec`` (to pass to :func:`~wectune.waves.load_record`), ``file``, ``block``,
        ``start_time``, ``duration_s``, ``n_samples``, ``fs_hz``, ``usable``, ``Hs_m``
        (4√m0, NaN if refused), ``n_filled``, ``n_flagged``, ``longest_gap_s``, ``reason``.
    """
    from wectune.waves.spectra import sea_state_statistics

    rows = []
    for f in data_files(path):
        try:
            raw = read_series(f)
        except (DataError, ConfigError) as exc:
            rows.append({"spec": str(f), "file": str(f), "block": None, "usable": False,
                         "reason": str(exc)})
            continue
        bounds = file_blocks(raw.n, raw.fs_hz, block_s)
        single = len(bounds) == 1 and bounds[0] == (0, raw.n)
        invalid_all = np.zeros(raw.n, dtype=bool)
        for m in raw.bad.values():
            invalid_all |= m
        invalid_all |= ~np.isfinite(raw.z_m)
        for i, (a, b) in enumerate(bounds):
            label = str(f) if single else f"{f}#block={i}"
            gaps = [(y - x) for x, y in runs(invalid_all[a:b])]
            row = {"spec": label, "file": str(f), "block": None if single else i,
                   "start_time": None if raw.start_time is None else str(
                       raw.start_time + np.timedelta64(int(round(a / raw.fs_hz * 1e6)), "us")),
                   "duration_s": (b - a) / raw.fs_hz, "n_samples": b - a, "fs_hz": raw.fs_hz,
                   "longest_gap_s": (max(gaps) / raw.fs_hz) if gaps else 0.0}
            try:
                rec = _record_from(raw, a, b, label, qc)
                row.update(usable=True, Hs_m=sea_state_statistics(rec)["Hs_m"],
                           n_filled=rec.quality.n_of_kind("gap"),
                           n_spikes=rec.quality.n_of_kind("spike"), reason="")
            except DataError as exc:
                row.update(usable=False, Hs_m=float("nan"), n_filled=0, n_spikes=0,
                           reason=str(exc))
            rows.append(row)
        rest = raw.n - (bounds[-1][1] if bounds else 0)
        if rest > 0 and not single:
            rows.append({"spec": "", "file": str(f), "block": None, "start_time": None,
                         "duration_s": rest / raw.fs_hz, "n_samples": rest, "fs_hz": raw.fs_hz,
                         "usable": False, "Hs_m": float("nan"), "longest_gap_s": 0.0,
                         "n_filled": 0, "n_spikes": 0,
                         "reason": f"trailing {rest / raw.fs_hz:.0f} s shorter than a block"})
    return rows
