"""Readers keep every good sample: collision-free time grid, blocks on contiguous data,
recursion into folders, and the accounting of every sample of every real file."""
from __future__ import annotations

import gzip
import json

import netCDF4
import numpy as np
import pytest

from wectune.cli import main
from wectune.errors import DataError
from wectune.waves import load_record
from wectune.waves.readers import (BLOCK_SHORT_SAMPLES, data_files, grid_slots, is_record_file,
                                   list_records, read_series)
from wectune.waves.record import QualityLog

#: Usable 30-minute blocks of every real file (a block of 1800 s, or up to 2 samples short).
#: CDIP 067 2022: its good-flag runs hold 60 + 120 + 60 min (shared README), so 8.
USABLE_30MIN = {
    "cdip-067-san-nicolas/067.20201225_1200.20201225_1600.nc": 7,
    "cdip-067-san-nicolas/067.20220102_0000.20220102_0600.nc": 8,
    "cdip-raw-examples/cdip.raw": 1,
    "cdip-raw-examples/station134.csv": 0,  # no time column: needs #fs=1.28
    "cdip-raw-examples/station181.csv": 0,
    "cdip-raw-examples/station222.csv": 0,
    "sofar-spotter-pnnl/spot1945_0026_FLT.CSV.gz": 45,
    "sofar-spotter-pnnl/spot30857c_0005_FLT.csv.gz": 7,
    "wafo-gullfaks-and-wat/gfaks89.dat": 8,
    "wafo-gullfaks-and-wat/gfaksr89.dat": 8,
    "wafo-gullfaks-and-wat/sea.dat": 1,  # 9524 samples at 4 Hz: 2381 s, one block of 1800 s
    **{f"hebtools-datawell-hebrides-2005/buoy}}2005-07-01T{h:02d}h{m:02d}Z.raw": 1
       for h in range(24) for m in (0, 30)},
}


@pytest.fixture(scope="module")
def all_rows(real_waves_dir):
    return list_records(real_waves_dir)


def _rel(row, root):
    return str(row["file"]).split(str(root) + "/", 1)[1]


def test_usable_30_minute_blocks_of_every_real_file(all_rows, real_waves_dir):
    counts = {}
    for r in all_rows:
        key = _rel(r, real_waves_dir)
        counts.setdefault(key, 0)
        if r["usable"] and abs(r["n_samples"] - 1800 * r["fs_hz"]) <= BLOCK_SHORT_SAMPLES:
            counts[key] += 1
    assert counts == USABLE_30MIN


def _samples_in_file(path) -> int:
    """Samples a real file holds, counted without wectune's readers."""
    name = path.name.lower()
    if name.endswith(".nc"):
        with netCDF4.Dataset(path) as ds:
            g = ds.groups.get("XYZ", ds)
            return int(g.variables["z" if "XYZ" in ds.groups else "xyzZDisplacement"].size)
    raw = path.read_bytes()
    text = (gzip.decompress(raw) if raw[:2] == b"\x1f\x8b" else raw).decode("latin-1")
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith(("#", "%"))]
    first = lines[0].replace(",", " ").split()
    try:
        [float(c) for c in first]
        return len(lines)
    except ValueError:
        return len(lines) - 1  # a header line


def test_no_sample_silently_dropped(all_rows, real_waves_dir):
    """Per readable real file: the samples in the rows of `records` (usable blocks: kept;
    the other rows: refused, with their reason) add up to the samples in the file."""
    by_file = {}
    for r in all_rows:
        by_file.setdefault(r["file"], []).append(r)
    checked = 0
    for f, rows in by_file.items():
        if len(rows) == 1 and rows[0]["block"] is None and rows[0]["spec"] == f and \
                not rows[0]["usable"]:
            continue  # the file itself is refused (no rate), said in its one row
        path = real_waves_dir / _rel(rows[0], real_waves_dir)
        kept = sum(r["n_file_samples"] for r in rows if r["usable"])
        refused = sum(r["n_file_samples"] for r in rows if not r["usable"])
        assert all(r["reason"] for r in rows if not r["usable"])
        assert kept + refused == _samples_in_file(path), f
        checked += 1
    assert checked == len(USABLE_30MIN) - 3


def test_large_spotter_log_is_read_without_collisions(real_waves_dir, capsys):
    folder = real_waves_dir / "sofar-spotter-pnnl"
    path = folder / "spot1945_0026_FLT.CSV.gz"
    raw = read_series(path)
    assert raw.n_read == 218556 and raw.n_refused == 0
    assert int(raw.from_file.sum()) == raw.n_read  # one slot per sample
    (jitter,) = [e for e in raw.log if e.kind == "irregular_time"]
    assert "by up to 0.2 s" in jitter.detail  # at most half a 0.4-s step
    assert main(["records", str(folder), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["records"]
    assert sum(r["usable"] for r in rows if r["file"] == str(path)) == 45
    assert main(["records", str(folder)]) == 0


def test_half_step_clock_after_a_gap_keeps_every_sample():
    """After a 3.4-s gap the clock sits half a step off the 0.4-s grid: numpy's
    half-to-even rounding sent neighbours to one slot. Ties go to the later slot, a taken
    slot to the next one: every sample kept, each within one step of its stamp."""
    dt = 0.4
    t = np.concatenate([np.arange(10) * dt, 3.6 + 3.4 + np.arange(500) * dt])
    t[10:] = np.round((t[10:] - 0.2) / dt) * dt + 0.2  # exactly half a step off
    t[10:] += 1e-9 * np.random.default_rng(0).standard_normal(500)  # clock round-off
    log = QualityLog()
    slots, kept = grid_slots(t, 1 / dt, "x", log)
    assert kept.all() and np.all(np.diff(slots) > 0)
    assert np.all(np.abs(slots * dt - (t - t[0])) <= dt + 1e-9)
    assert log.of_kind("irregular_time")
    # a tie alone goes to the later slot
    s, _ = grid_slots(np.array([0.0, 0.6, 1.4]), 2.5, "x", QualityLog())
    assert s.tolist() == [0, 2, 4]


def test_stamps_faster_than_the_rate_are_refused_and_counted():
    t = np.concatenate([np.arange(20) * 0.4, 8.0 + np.arange(10) * 0.1, 9.0 + np.arange(20) * 0.4])
    log = QualityLog()
    slots, kept = grid_slots(t, 2.5, "x", log)
    (entry,) = log.of_kind("time_collision")
    assert entry.n == int((~kept).sum()) > 0 and entry.action == "refused"
    assert np.all(np.diff(slots) > 0) and slots.size == kept.sum()


def test_duplicated_stamps_refused_naming_the_sample():
    with pytest.raises(DataError, match="not increasing at sample 2"):
        grid_slots(np.array([0.0, 0.4, 0.4, 1.2]), 2.5, "x", QualityLog())


def test_records_recurses_into_sub_folders(real_waves_dir, capsys):
    assert main(["records", str(real_waves_dir), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["records"]
    files = {_rel(r, real_waves_dir) for r in rows}
    assert files == set(USABLE_30MIN)
    assert not [p for p in data_files(real_waves_dir) if not is_record_file(p)]
    for name in ("a_LOC.CSV", "b.his", "README.md", ".hidden.csv", "c.hiw"):
        assert not is_record_file(name)
    for name in ("a_FLT.CSV.GZ", "b.raw", "c.nc", "d.dat", "e.txt"):
        assert is_record_file(name)


def test_block_spec_after_a_gap_is_the_listed_block(real_waves_dir):
    path = real_waves_dir / "cdip-067-san-nicolas/067.20220102_0000.20220102_0600.nc"
    rows = [r for r in list_records(path) if r["spec"]]
    assert [r["block"] for r in rows] == list(range(8)) and all(r["usable"] for r in rows)
    rec = load_record(rows[5]["spec"])
    assert str(rec.start_time) == rows[5]["start_time"]
    assert rec.n_samples == 2304
