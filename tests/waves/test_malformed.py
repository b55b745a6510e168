"""Malformed input: always a clear DataError/ConfigError or a logged repair, never a traceback."""
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wectune.errors import ConfigError, DataError
from wectune.waves import load_record, sea_state_statistics

GOOD_ROW = "0, {z}, 3, -4"


def _check(path, spec_suffix=""):
    try:
        rec = load_record(f"{path}{spec_suffix}")
    except (DataError, ConfigError) as exc:
        assert str(path) in str(exc)  # the message names the file
        return None
    assert np.all(np.isfinite(rec.elevation_m))
    assert np.all(np.abs(rec.elevation_m) <= 50.0)
    return rec


cells = st.one_of(st.integers(-10**6, 10**6).map(str), st.just("abc"), st.just(""),
                  st.just("1e400"), st.just("nan"), st.floats(allow_nan=True).map(repr))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(lines=st.lists(st.lists(cells, min_size=0, max_size=6).map(", ".join), max_size=40))
def test_datawell_raw_arbitrary_rows(tmp_path, lines):
    path = tmp_path / "buoy}2005-07-01T00h00Z.raw"
    path.write_text("\n".join(lines))
    _check(path)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cut=st.integers(0, 60), junk=st.sampled_from(["", "x", ",,", "1,2", "1 2 3", "nan"]),
       where=st.integers(0, 199))
def test_text_file_damaged(tmp_path, cut, junk, where):
    t = np.arange(200) * 0.5
    z = np.cos(2 * np.pi * t / 8)
    lines = [f"{a:.2f} {b:.4f}" for a, b in zip(t, z)]
    lines[where] = lines[where][:cut] + junk
    path = tmp_path / "rec.dat"
    path.write_text("\n".join(lines) + "\n")
    rec = _check(path)
    if rec is not None and rec.n_samples == 200:
        assert np.max(np.abs(rec.elevation_m - z)) < 1.0 + 1e-9


@pytest.mark.parametrize("content,match", [
    ("", "empty"), ("\n\n", "empty"), ("time,z\n", "header only"),
    ("0 1\n1 2\n1 3\n", "not increasing"), ("0, 1, 2, 3\n0, 1, 2\n", "line 2 has 3"),
    ("0 1\n0.5 abc\n", "line 2, column 2"),
])
def test_clear_messages(tmp_path, content, match):
    path = tmp_path / "bad.dat"
    path.write_text(content)
    with pytest.raises((DataError, ConfigError), match=match):
        load_record(str(path))


def test_huge_values_are_marked_and_repaired_or_refused(tmp_path):
    t = np.arange(400) * 0.5
    z = np.cos(2 * np.pi * t / 8)
    z[100] = 1e300
    path = tmp_path / "huge.dat"
    path.write_text("\n".join(f"{a} {float(b)!r}" for a, b in zip(t, z)))
    rec = load_record(str(path))
    assert rec.quality.of_kind("implausible")[0].n == 1
    assert abs(rec.elevation_m[100]) < 1.0
    z[100:200] = 1e300
    path.write_text("\n".join(f"{a} {float(b)!r}" for a, b in zip(t, z)))
    with pytest.raises(DataError, match=r"refused.*100 invalid samples.*implausible"):
        load_record(str(path))


def test_missing_time_steps_filled_or_refused(tmp_path):
    t = np.arange(400) * 0.5
    z = np.cos(2 * np.pi * t / 8)
    keep = np.ones(400, bool)
    keep[50] = False
    path = tmp_path / "gap.dat"
    path.write_text("\n".join(f"{a} {b}" for a, b in zip(t[keep], z[keep])))
    rec = load_record(str(path) + "#units=m")
    assert rec.n_samples == 400 and rec.quality.n_of_kind("missing_samples") == 1
    assert rec.elevation_m[50] == pytest.approx(0.5 * (z[49] + z[51]))
    assert sea_state_statistics(rec)["omega_p"] == pytest.approx(2 * np.pi / 8, rel=0.05)
    keep[100:120] = False
    path.write_text("\n".join(f"{a} {b}" for a, b in zip(t[keep], z[keep])))
    with pytest.raises(DataError, match="missing_samples"):
        load_record(str(path))


@pytest.mark.parametrize("damage", ["truncated", "bit flipped", "not deflate"])
def test_damaged_gzip_is_a_data_error_naming_the_file(tmp_path, damage):
    """Every way a gzip member can be damaged ends in a DataError naming the file, never in
    zlib's own error."""
    import gzip

    from wectune.errors import DataError
    from wectune.waves import load_record

    body = "time,z\n" + "".join(f"{i / 1.28},{(i % 7) * 0.1}\n" for i in range(3000))
    data = gzip.compress(body.encode())
    blob = {"truncated": data[: len(data) // 2],
            "bit flipped": data[:40] + bytes([data[40] ^ 0xFF]) + data[41:],
            "not deflate": b"\x1f\x8b" + bytes(range(200))}[damage]
    path = tmp_path / "rec.csv.gz"
    path.write_bytes(blob)
    with pytest.raises(DataError) as info:
        load_record(str(path))
    assert str(path) in str(info.value) and "damaged gzip" in str(info.value)
