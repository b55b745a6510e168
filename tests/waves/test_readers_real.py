"""Readers and quality control on the real buoy records in ../shared/data/real-waves."""
import shutil

import netCDF4
import numpy as np
import pytest

from wectune.errors import DataError
from wectune.waves import load_record, sea_state_statistics, welch_spectrum
from wectune.waves.qc import DEFAULT_QC, detect_spikes, runs
from wectune.waves.readers import list_records, read_series


def _summary(path, cols):
    out = []
    for line in path.read_text().splitlines():
        cells = line.split(",")
        t = np.datetime64(cells[0].rstrip("Z"), "s")
        out.append((t, [float(cells[c].rstrip("%")) for c in cols]))
    return out


def _nearest(table, t, max_s):
    best = min(table, key=lambda row: abs((row[0] - t) / np.timedelta64(1, "s")))
    assert abs((best[0] - t) / np.timedelta64(1, "s")) <= max_s
    return best[1]


@pytest.fixture(scope="module")
def hebrides(hebrides_dir):
    files = sorted(hebrides_dir.glob("*.raw"))
    assert len(files) == 48
    his = _summary(next(hebrides_dir.glob("*.his")), [4, 5])       # Tz (s), Hm0 (cm)
    hiw = _summary(next(hebrides_dir.glob("*.hiw")), [6])          # H1/3 (cm)
    rows = []
    for f in files:
        rec = load_record(str(f))
        st = sea_state_statistics(rec)
        omega, s = welch_spectrum(rec.elevation_m, rec.fs_hz)
        d = omega[1] - omega[0]
        tm02 = 2 * np.pi * np.sqrt(np.sum(s[1:]) / np.sum(s[1:] * omega[1:] ** 2))
        tz, hm0_cm = _nearest(his, rec.start_time.astype("datetime64[s]") + np.timedelta64(18, "m"), 120)
        (h13_cm,) = _nearest(hiw, rec.start_time.astype("datetime64[s]"), 120)
        rows.append(dict(rec=rec, hs=st["Hs_m"], std4=4 * np.std(rec.elevation_m), tm02=tm02,
                         his_hm0=hm0_cm / 100, his_tz=tz, hiw_h13=h13_cm / 100))
        assert d > 0
    return rows


def test_hebrides_variance_option_gives_4_std(hebrides):
    """With ``preserve_variance`` (an option) m0 over the full band is the record's variance,
    so Hs is 4σ to round-off."""
    from wectune.waves import WelchSettings

    scaled = WelchSettings(preserve_variance=True)
    for r in hebrides:
        hs = sea_state_statistics(r["rec"], settings=scaled)["Hs_m"]
        assert hs == pytest.approx(r["std4"], rel=1e-9), r["rec"].source
        assert 2.5 < r["hs"] < 4.0


def test_hebrides_default_m0_is_close_to_the_variance(hebrides):
    """The default (IEC) Hm0 is 4√m0 of the plain Welch spectrum. It differs from 4σ by the
    Hann taper's weighting of the samples (the cover layout puts every sample in a segment,
    but those near the ends in fewer): asserted within 6 % on each record and unbiased on
    average (mean within 1 %)."""
    ratios = np.array([r["hs"] / r["std4"] for r in hebrides])
    assert np.all(np.abs(ratios - 1) < 0.06)
    assert abs(ratios.mean() - 1) < 0.01


def test_hebrides_agrees_with_buoy_summaries(hebrides):
    """The buoy's on-board .his Hm0/Tz come from its own processing window (not the raw file's
    exact 30 min, and a different spectral estimate), so single records scatter; the day
    means agree closely. Tolerances: each record within 12 % (Hm0) / 12 % (Tz), day mean
    within 2 %; zero-crossing H1/3 (.hiw) is 0.90–0.98 of Hs for a Rayleigh-like sea."""
    hs = np.array([r["hs"] for r in hebrides])
    hm0 = np.array([r["his_hm0"] for r in hebrides])
    tm02 = np.array([r["tm02"] for r in hebrides])
    tz = np.array([r["his_tz"] for r in hebrides])
    h13 = np.array([r["hiw_h13"] for r in hebrides])
    assert np.all(np.abs(hs / hm0 - 1) < 0.12)
    assert abs(np.mean(hs / hm0) - 1) < 0.02
    assert np.all(np.abs(tm02 / tz - 1) < 0.12)
    assert abs(np.mean(tm02 / tz) - 1) < 0.02
    assert 0.90 < np.mean(h13 / hs) < 0.98


def test_hebrides_flagged_sample_logged_and_filled(hebrides_dir):
    rec = load_record(str(next(hebrides_dir.glob("*T16h00Z.raw"))))
    assert rec.quality.n_of_kind("flagged") == 1
    assert rec.quality.n_of_kind("gap") == 1
    assert rec.quality.n_of_kind("missing_samples") == 1  # 2303 of 2304 rows


def test_datawell_name_with_impossible_time_keeps_the_data(hebrides_dir, tmp_path):
    """A time in the file name that is not a UTC time: no start time, said so; same data."""
    src = next(hebrides_dir.glob("*T16h00Z.raw"))
    bad = tmp_path / "buoy}2005-07-01T99h99Z.raw"
    shutil.copy(src, bad)
    rec, ref = load_record(str(bad)), load_record(str(src))
    assert rec.start_time is None and ref.start_time is not None
    assert [e.kind for e in rec.quality.entries].count("start_time") == 1
    assert "'2005-07-01T99h99Z' is not a valid UTC time" in str(rec.quality.entries)
    np.testing.assert_array_equal(rec.elevation_m, ref.elevation_m)
    assert [r["spec"] for r in list_records(str(bad))] == [str(bad)]


CDIP_2020 = "cdip-067-san-nicolas/067.20201225_1200.20201225_1600.nc"


def test_cdip_gaps_found_and_long_gap_refused(real_waves_dir):
    """Blocks are laid on the contiguous data: the 30-min transmission gap (2304 fill values)
    is a row of its own, not two spoilt blocks; the blocks after it start right after it."""
    path = real_waves_dir / CDIP_2020
    rows = list_records(path)
    blocks = [r for r in rows if r["block"] is not None]
    assert [r["usable"] for r in blocks] == [True] * 7
    (gap,) = [r for r in rows if "invalid" in r["reason"]]
    assert gap["spec"] == "" and "2304 invalid sample(s) (fill_value" in gap["reason"]
    assert "longest run 1800.0 s" in gap["reason"]
    raw = read_series(path)
    fill = raw.bad["fill_value"]
    (a, b), = [(x, y) for x, y in runs(fill) if y - x > 4]
    after = [r for r in blocks if np.datetime64(r["start_time"]) > np.datetime64(gap["start_time"])]
    assert after[0]["start_time"] == str(raw.start_time + np.timedelta64(
        int(round(b / raw.fs_hz * 1e6)), "us"))
    with pytest.raises(DataError, match="wectune records"):
        load_record(str(path))  # the whole file has a 30-min gap
    rec = load_record(f"{path}#block=0")
    # CDIP's time of sample i is start + i/fs - FilterDelay (133.3 s)
    assert str(rec.start_time).startswith("2020-12-25T11:57:46")
    assert sea_state_statistics(rec)["Hs_m"] == pytest.approx(1.30, rel=0.04)  # CDIP waveHs


def test_cdip_one_sample_gap_filled_and_logged(real_waves_dir, tmp_path):
    path = tmp_path / "one_gap.nc"
    shutil.copy(real_waves_dir / CDIP_2020, path)
    with netCDF4.Dataset(path, "a") as ds:
        ds["XYZ"]["FlagPrimary"][1000] = 9
        ds["XYZ"]["z"][1000] = -999.99
        original = ds["XYZ"]["z"][999:1002].astype(float)
    rec = load_record(f"{path}#block=0")
    gaps = rec.quality.of_kind("gap")
    assert len(gaps) == 1 and gaps[0].n == 1 and "linear" in gaps[0].action
    assert gaps[0].start_s == pytest.approx(1000 / 1.28)
    assert rec.elevation_m[1000] == pytest.approx(0.5 * (original[0] + original[2]), abs=1e-6)


def test_gullfaks_spikes_and_nan_gap(real_waves_dir):
    path = real_waves_dir / "wafo-gullfaks-and-wat/gfaks89.dat"
    raw = read_series(path)
    found = np.flatnonzero(detect_spikes(raw.z_m, np.isfinite(raw.z_m), DEFAULT_QC.spike_sigma))
    documented = [1199.6, 3599.6, 5999.6, 9599.2, 9599.6, 14399.6, 15599.6]
    np.testing.assert_allclose(found / raw.fs_hz, documented, atol=1e-6)
    rows = list_records(path)
    (nan_rows,) = [r for r in rows if "invalid" in r["reason"]]  # the NaN gap, in no block
    assert nan_rows["spec"] == "" and "3000 invalid sample(s) (non_finite" in nan_rows["reason"]
    assert "1200.0 s" in nan_rows["reason"]
    assert all(r["usable"] for r in rows if r["spec"])
    rec = load_record(f"{path}#block=0")
    spk = rec.quality.of_kind("spike")
    assert [e.start_s for e in spk] == pytest.approx([1199.6])
    assert rec.elevation_m.max() < 10
    assert rec.quality.of_kind("flat")


def test_spotter_and_plain_csv(real_waves_dir):
    rec = load_record(f"{real_waves_dir}/sofar-spotter-pnnl/spot30857c_0005_FLT.csv.gz#block=3")
    assert rec.fs_hz == 2.5 and rec.n_samples == 4500
    assert 0.6 < sea_state_statistics(rec)["Hs_m"] < 1.1
    with pytest.raises(DataError, match="fs=1.28"):
        load_record(f"{real_waves_dir}/cdip-raw-examples/station134.csv")
    rec = load_record(f"{real_waves_dir}/cdip-raw-examples/station134.csv#fs=1.28")
    assert sea_state_statistics(rec)["Hs_m"] == pytest.approx(1.20, rel=0.02)
    assert rec.quality.of_kind("assumption")


def test_block_specs_name_the_blocks_list_records_names(real_waves_dir):
    """The quick listing (no statistics) gives exactly list_records' specs and start times,
    on every real file."""
    from wectune.waves.readers import block_specs, list_records

    rows = [r for r in list_records(real_waves_dir) if r.get("spec")]
    assert block_specs(real_waves_dir) == [(r["spec"], r.get("start_time")) for r in rows]
