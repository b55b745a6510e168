"""Quality control of raw buoy series: find, log, repair (a little) or refuse.

What is detected (each finding becomes a :class:`~wectune.waves.record.QualityEntry`):

* samples marked bad by the source (status / flag columns, fill values, non-finite values,
  samples missing from the time stamps) — one entry per contiguous run;
* implausible magnitudes (|ζ| > ``max_abs_m``);
* spikes: a sample farther than ``spike_sigma`` robust standard deviations from both the
  median of its ±2 neighbours and the record median (robust σ = 1.4826·MAD);
* flat spots: ``flat_min_samples`` or more consecutive identical values (kept, only logged:
  they may be real, as in the Gullfaks laser record whose calibration is documented as faulty).

What is done: runs of at most ``max_fill_samples`` invalid samples are filled by linear
interpolation between the neighbouring valid samples (at the ends of a record: the nearest valid
value); anything longer, or a bad fraction above ``max_bad_fraction``, makes the record refused
with a :class:`~wectune.errors.DataError` naming the source, the time span and the reason.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from wectune.errors import DataError
from wectune.waves.record import QualityLog


@dataclasses.dataclass(frozen=True)
class QCSettings:
    """Thresholds of quality control.

    Attributes
    ----------
    max_fill_samples : int
        Longest run of invalid samples that is filled (linear interpolation).
    max_bad_fraction : float
        Largest fraction of invalid samples (filled or not) a record may hold.
    spike_sigma : float
        Spike threshold in robust standard deviations.
    flat_min_samples : int
        Shortest run of identical values reported as a flat spot.
    max_abs_m : float
        Elevations beyond ±this (m) are invalid.
    """

    max_fill_samples: int = 4
    max_bad_fraction: float = 0.05
    spike_sigma: float = 8.0
    flat_min_samples: int = 8
    max_abs_m: float = 50.0


DEFAULT_QC = QCSettings()


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) index pairs of the True runs of a boolean array."""
    m = np.asarray(mask, dtype=bool)
    if m.size == 0:
        return []
    edges = np.flatnonzero(np.diff(np.concatenate(([False], m, [False])).astype(np.int8)))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist()))


def _robust_sigma(x: np.ndarray) -> float:
    med = np.median(x)
    return float(1.4826 * np.median(np.abs(x - med)))


def detect_spikes(z: np.ndarray, valid: np.ndarray, sigma: float) -> np.ndarray:
    """Boolean mask of isolated spikes among the valid samples of ``z`` (see module doc)."""
    out = np.zeros(z.size, dtype=bool)
    idx = np.flatnonzero(valid)
    if idx.size < 16:
        return out
    v = z[idx]
    s = _robust_sigma(v)
    if not s > 0:
        return out
    pad = np.pad(v, 2, mode="reflect")  # "edge" would hide a spike in the last sample
    windows = np.lib.stride_tricks.sliding_window_view(pad, 5)
    local = np.median(windows, axis=1)
    spike = (np.abs(v - local) > sigma * s) & (np.abs(v - np.median(v)) > sigma * s)
    out[idx[spike]] = True
    return out


def detect_flat(z: np.ndarray, valid: np.ndarray, min_samples: int) -> list[tuple[int, int]]:
    """Runs of at least ``min_samples`` identical consecutive valid values."""
    same = np.zeros(z.size, dtype=bool)
    same[1:] = (z[1:] == z[:-1]) & valid[1:] & valid[:-1]
    found = []
    for a, b in runs(same):
        start = a - 1  # the first sample of the run is the one the repeats equal
        if b - start >= min_samples:
            found.append((start, b))
    return found


def _span(a: int, b: int, fs_hz: float) -> tuple[float, float]:
    return a / fs_hz, b / fs_hz


def _where(label: str, a: int, b: int, fs_hz: float, start_time) -> str:
    t0, t1 = _span(a, b, fs_hz)
    text = f"t = {t0:.2f}–{t1:.2f} s"
    if start_time is not None:
        us = np.timedelta64(1, "us")
        ta = start_time + np.round(t0 * 1e6) * us
        tb = start_time + np.round(t1 * 1e6) * us
        text += f" ({ta.astype('datetime64[s]')} – {tb.astype('datetime64[s]')} UTC)"
    return text


def apply_qc(z: np.ndarray, bad: dict[str, np.ndarray], fs_hz: float, label: str,
             log: QualityLog, start_time=None, settings: QCSettings = DEFAULT_QC) -> np.ndarray:
    """Check, log and repair one series; return the repaired elevation or raise DataError.

    Parameters
    ----------
    z : numpy.ndarray
        Elevation, m (any value at the positions marked bad).
    bad : dict
        kind → boolean mask of samples the source marks invalid (flag, fill value, missing ...).
    fs_hz : float
        Sampling rate, Hz.
    label : str
        Source name for messages (file and block).
    log : QualityLog
        Findings are appended here.
    start_time : numpy.datetime64, optional
        For messages in UTC.
    settings : QCSettings

    Returns
    -------
    numpy.ndarray
        The elevation with the short invalid runs filled.
    """
    z = np.array(z, dtype=np.float64, copy=True)
    n = z.size
    if n < 2:
        raise DataError(f"{label}: only {n} sample(s); nothing to analyse")
    invalid = np.zeros(n, dtype=bool)
    masks = dict(bad)
    known = np.zeros(n, dtype=bool)
    for m in bad.values():
        known |= np.asarray(m, dtype=bool)
    masks["non_finite"] = ~np.isfinite(z) & ~known
    with np.errstate(invalid="ignore"):
        masks["implausible"] = np.isfinite(z) & (np.abs(z) > settings.max_abs_m) & ~known
    for kind, mask in masks.items():
        mask = np.asarray(mask, dtype=bool)
        for a, b in runs(mask):
            t0, t1 = _span(a, b, fs_hz)
            detail = f"{b - a} sample(s)"
            if kind == "implausible":
                detail += f", |z| up to {np.nanmax(np.abs(z[a:b])):.4g} m > {settings.max_abs_m} m"
            log.add(kind, t0, t1, b - a, "marked invalid", detail)
        invalid |= mask
    spikes = detect_spikes(z, ~invalid, settings.spike_sigma)
    for a, b in runs(spikes):
        t0, t1 = _span(a, b, fs_hz)
        log.add("spike", t0, t1, b - a, "marked invalid",
                f"value(s) {np.array2string(z[a:b], precision=3)} m, more than "
                f"{settings.spike_sigma} robust σ from the local and overall medians")
    invalid |= spikes
    for a, b in detect_flat(z, ~invalid, settings.flat_min_samples):
        t0, t1 = _span(a, b, fs_hz)
        log.add("flat", t0, t1, b - a, "kept", f"{b - a} identical values {z[a]:.4g} m")
    n_bad = int(invalid.sum())
    if n_bad == n:
        raise DataError(f"{label}: refused — no valid sample in {_where(label, 0, n, fs_hz, start_time)}")
    for a, b in runs(invalid):
        if b - a > settings.max_fill_samples:
            kinds = sorted(k for k, m in masks.items() if np.any(np.asarray(m)[a:b]))
            if np.any(spikes[a:b]):
                kinds.append("spike")
            raise DataError(
                f"{label}: refused — gap of {b - a} invalid samples ({(b - a) / fs_hz:.1f} s) at "
                f"{_where(label, a, b, fs_hz, start_time)} ({', '.join(kinds)}) is longer than the "
                f"{settings.max_fill_samples} samples that may be filled")
    if n_bad > settings.max_bad_fraction * n:
        raise DataError(
            f"{label}: refused — {n_bad} of {n} samples ({100 * n_bad / n:.1f} %) invalid in "
            f"{_where(label, 0, n, fs_hz, start_time)}, more than "
            f"{100 * settings.max_bad_fraction:g} %")
    good = np.flatnonzero(~invalid)
    for a, b in runs(invalid):
        if a == 0 or b == n:
            z[a:b] = z[good[0]] if a == 0 else z[good[-1]]
            method = "filled (nearest valid value, record end)"
        else:
            z[a:b] = np.interp(np.arange(a, b), [a - 1, b], [z[a - 1], z[b]])
            method = "filled (linear interpolation)"
        t0, t1 = _span(a, b, fs_hz)
        log.add("gap", t0, t1, b - a, method, f"{b - a} invalid sample(s)")
    return z
