"""Readers never crash: real files mutated (bytes flipped, truncated, fields changed) end in a
record or a DataError naming the file, for every reader kind.

A few hundred cases per kind here; ``@pytest.mark.slow`` runs 2,000 per kind. Examples are
derandomised (the same cases on every run) so that a failure reproduces.
"""
from __future__ import annotations

import gzip
import warnings
from pathlib import Path

import netCDF4
import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from wectune.errors import DataError
from wectune.waves import load_record
from wectune.waves.readers import list_records
from wectune.waves.record import SeaRecord

FAST, SLOW = 200, 2000

#: Cell values a damaged or hostile text file may hold.
TOKENS = ["", "nan", "inf", "-inf", "1e308", "-1e400", "1e-320", "abc", "0x10", "1,2", " ",
          "999999999999999999999", "-0", "NaN", "1e30", "0", "-1", "I", "V", "\x00", "é"]


@pytest.fixture(scope="module")
def bases(real_waves_dir, tmp_path_factory):
    """One real file per reader kind (the Spotter one 3000 samples of a real log),
    as bytes, and the real CDIP arrays to rebuild netCDF files with changed fields."""
    folder = tmp_path_factory.mktemp("fuzz")
    raw = sorted((real_waves_dir / "hebtools-datawell-hebrides-2005").glob("*.raw"))[0]
    spot = real_waves_dir / "sofar-spotter-pnnl" / "spot30857c_0005_FLT.csv.gz"
    lines = gzip.decompress(spot.read_bytes()).decode().splitlines()
    lines = lines[:1] + lines[1801:4801]  # past the filter restarts (flag I)
    dat = real_waves_dir / "wafo-gullfaks-and-wat" / "sea.dat"
    nc = real_waves_dir / "cdip-067-san-nicolas" / "067.20220102_0000.20220102_0600.nc"
    with netCDF4.Dataset(nc) as ds:
        g = ds.groups["XYZ"]
        xyz = {name: np.ma.filled(g[name][:], np.nan) if g[name].ndim else g[name][...].item()
               for name in ("z", "FlagPrimary", "SampleRate", "FilterDelay", "t")}
        xyz["t_units"] = g["t"].units
    return {"folder": folder,
            "datawell": (raw.name, raw.read_bytes()),
            "spotter": ("spot_FLT.csv.gz", gzip.compress("\n".join(lines).encode() + b"\n",
                                                        mtime=0)),
            "text": ("sea.dat", dat.read_bytes()),
            "cdip": ("cdip.nc", nc.read_bytes()),
            "xyz": xyz}


def _outcome(path: Path) -> str:
    """A record or a DataError naming the file, for the whole file and for its first usable
    block; `records` lists the file without raising."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a warning would be an extra line on stderr
        rows = list_records(path)
        assert rows and all(r["usable"] or r["reason"] for r in rows)
        specs = [str(path)] + [r["spec"] for r in rows if r["usable"] and r["spec"]][:1]
        result = "refused"
        for spec in specs:
            try:
                rec = load_record(spec)
            except DataError as exc:
                assert str(path) in str(exc)
                assert spec == str(path), "a usable block must load"
                continue
            assert isinstance(rec, SeaRecord)
            assert np.all(np.isfinite(rec.elevation_m)) and rec.fs_hz > 0
            result = "record"
    event(result)  # the mix shows with --hypothesis-show-statistics
    return result


def _flip(data: bytes, flips) -> bytes:
    b = bytearray(data)
    for pos, x in flips:
        b[pos % len(b)] ^= x
    return bytes(b)


byte_flips = st.lists(st.tuples(st.integers(0, 10**9), st.integers(1, 255)), min_size=1,
                      max_size=8)


def _text_mutation():
    return st.one_of(
        st.tuples(st.just("cell"), st.integers(0, 10**6), st.integers(0, 7),
                  st.sampled_from(TOKENS)),
        st.tuples(st.just("drop"), st.integers(0, 10**6), st.integers(1, 50)),
        st.tuples(st.just("dup"), st.integers(0, 10**6), st.integers(1, 5)),
        st.tuples(st.just("swap"), st.integers(0, 10**6), st.integers(0, 10**6)),
        st.tuples(st.just("line"), st.integers(0, 10**6), st.sampled_from(TOKENS)),
    )


def _mutate_text(data: bytes, mutations, gz: bool) -> bytes:
    text = (gzip.decompress(data) if gz else data).decode("latin-1")
    lines = text.splitlines()
    for m in mutations:
        if not lines:
            break
        i = m[1] % len(lines)
        if m[0] == "cell":
            sep = "," if "," in lines[i] else " "
            cells = lines[i].split(sep)
            cells[m[2] % len(cells)] = m[3]
            lines[i] = sep.join(cells)
        elif m[0] == "drop":
            del lines[i:i + m[2]]
        elif m[0] == "dup":
            lines[i:i] = [lines[i]] * m[2]
        elif m[0] == "swap":
            j = m[2] % len(lines)
            lines[i], lines[j] = lines[j], lines[i]
        else:
            lines[i] = m[2]
    out = ("\n".join(lines) + "\n").encode("latin-1", errors="replace")
    return gzip.compress(out, mtime=0) if gz else out


def _damage(kind_data, how):
    name, data = kind_data
    if how[0] == "flip":
        return _flip(data, how[1])
    if how[0] == "truncate":
        return data[: how[1] % (len(data) + 1)]
    return _mutate_text(data, how[1], gz=name.endswith(".gz"))


damage = st.one_of(st.tuples(st.just("flip"), byte_flips),
                   st.tuples(st.just("truncate"), st.integers(0, 10**9)),
                   st.tuples(st.just("fields"), st.lists(_text_mutation(), min_size=1,
                                                         max_size=4)))


def _run_text_kind(bases, kind, how):
    name, _ = bases[kind]
    path = bases["folder"] / name
    path.write_bytes(_damage(bases[kind], how))
    _outcome(path)


def _text_test(kind, n):
    @settings(max_examples=n, deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.function_scoped_fixture,
                                     HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(how=damage)
    def run(bases, how):
        _run_text_kind(bases, kind, how)

    return run


# ----------------------------------------------------------------------------- netCDF
NC_FIELDS = {
    "SampleRate": [0.0, -1.28, np.nan, np.inf, 1e30, 1e-30, "masked"],
    "FilterDelay": [np.nan, 1e30, -1e9, np.inf, "masked", 9.96921e36],
    "t0": [np.nan, 1e30, -1e30, 9.2e18, -9.2e18],
    "t_units": [None, "garbage", "seconds since notadate", "days since 1-01-01",
                "nanoseconds since 9999-12-31 23:59:59", "", "seconds since"],
    "FlagPrimary": ["short", "2d", "string", "float_nan", "scalar", "empty"],
    "z": ["scalar", "empty", "2d", "string", "all_nan", "huge", "one"],
    "t": ["reversed", "constant", "short", "nan_inside", "empty"],
    "drop": ["z", "FlagPrimary", "SampleRate", "FilterDelay", "t"],
    "layout": ["flat", "flat_bad_units", "flat_no_units"],
}


def _write_nc(path: Path, xyz: dict, field: str, choice):
    """A CDIP-like netCDF with the real XYZ arrays and one field changed."""
    v = {k: (np.array(val) if isinstance(val, np.ndarray) else val) for k, val in xyz.items()}
    flat = field == "layout"
    with netCDF4.Dataset(path, "w") as ds:
        g = ds if flat else ds.createGroup("XYZ")
        n = v["z"].size

        def var(name, data, dtype=None, fill=None):
            if field == "drop" and choice == name:
                return
            data = np.asarray(data)
            dims = tuple(f"{name}_d{i}" for i in range(data.ndim))
            for d, size in zip(dims, data.shape):
                g.createDimension(d, size)
            x = g.createVariable(flat_name(name), dtype or data.dtype, dims,
                                 fill_value=fill)
            if data.size:
                x[...] = data
            return x

        def flat_name(name):
            if not flat:
                return name
            return {"z": "xyzZDisplacement", "FlagPrimary": "xyzFlagPrimary",
                    "SampleRate": "xyzSampleRate", "FilterDelay": "xyzFilterDelay",
                    "t": "xyzStartTime"}[name]

        z = v["z"]
        if field == "z":
            z = {"scalar": np.float32(1.0), "empty": np.zeros(0, np.float32),
                 "2d": z.reshape(2, -1), "string": None, "all_nan": np.full(n, np.nan),
                 "huge": np.full(n, 1e30), "one": z[:1]}[choice]
        if field == "z" and choice == "string":
            x = g.createVariable(flat_name("z"), str, ())
            x[...] = "not a number"
        else:
            var("z", np.asarray(z, dtype=np.float32), fill=np.float32(np.nan))
        flags = v["FlagPrimary"]
        if field == "FlagPrimary":
            if choice == "string":
                x = g.createVariable(flat_name("FlagPrimary"), str, ())
                x[...] = "1"
                flags = None
            else:
                flags = {"short": flags[:-3], "2d": flags.reshape(2, -1),
                         "float_nan": np.where(np.arange(n) % 7 == 0, np.nan, flags),
                         "scalar": np.uint8(1), "empty": np.zeros(0, np.uint8)}[choice]
        if flags is not None:
            var("FlagPrimary", flags)
        for name in ("SampleRate", "FilterDelay"):
            value = v[name]
            if field == name and choice != "masked":
                value = choice
            x = var(name, np.float32(value), fill=np.float32(np.nan) if field == name
                    and choice == "masked" else None)
            if x is not None and field == name and choice == "masked":
                x[...] = np.ma.masked
        t = np.asarray(v["t"], dtype=np.float64)
        if flat:
            x = var("t", np.float64(0.0))
            if x is not None and choice != "flat_no_units":
                x.units = ("seconds since 2022-01-02 00:00:00" if choice == "flat" else
                           "fortnights since yesterday")
            return
        if field == "t0":
            t = t.copy()
            t[0] = choice
        if field == "t":
            t = {"reversed": t[::-1], "constant": np.zeros_like(t), "short": t[:10],
                 "nan_inside": np.where(np.arange(n) == n // 2, np.nan, t),
                 "empty": t[:0]}[choice]
        x = var("t", t)
        if x is not None:
            units = v["t_units"] if field != "t_units" else choice
            if units is not None:
                x.units = units


nc_fields = st.sampled_from([(f, c) for f, cs in NC_FIELDS.items() for c in cs])
nc_damage = st.one_of(st.tuples(st.just("flip"), byte_flips),
                      st.tuples(st.just("truncate"), st.integers(0, 10**9)),
                      st.tuples(st.just("fields"), nc_fields))


def _run_nc(bases, how):
    path = bases["folder"] / "cdip.nc"
    if how[0] == "fields":
        path.unlink(missing_ok=True)
        field, choice = how[1]
        _write_nc(path, bases["xyz"], field, choice)
    else:
        path.write_bytes(_damage(bases["cdip"], how))
    _outcome(path)


def _nc_test(n):
    @settings(max_examples=n, deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.function_scoped_fixture,
                                     HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(how=nc_damage)
    def run(bases, how):
        _run_nc(bases, how)

    return run


# ----------------------------------------------------------------------------- the tests
test_datawell_mutations = _text_test("datawell", FAST)
test_spotter_mutations = _text_test("spotter", FAST)
test_text_mutations = _text_test("text", FAST)
test_cdip_mutations = _nc_test(FAST)
test_datawell_mutations_many = pytest.mark.slow(_text_test("datawell", SLOW))
test_spotter_mutations_many = pytest.mark.slow(_text_test("spotter", SLOW))
test_text_mutations_many = pytest.mark.slow(_text_test("text", SLOW))
test_cdip_mutations_many = pytest.mark.slow(_nc_test(SLOW))


@pytest.mark.parametrize("field, choice", [(f, c) for f, cs in NC_FIELDS.items() for c in cs])
def test_every_cdip_field_change(bases, field, choice):
    """Each changed field of the netCDF list, once: a record or a DataError."""
    from unittest import mock

    with mock.patch(f"{__name__}.event"):
        _run_nc(bases, ("fields", (field, choice)))


def test_unchanged_bases_are_records(bases):
    """The fuzz starts from files that read: a mutation that refuses is the mutation's."""
    from unittest import mock

    for kind in ("datawell", "spotter", "text"):
        path = bases["folder"] / bases[kind][0]
        path.write_bytes(bases[kind][1])
        with mock.patch(f"{__name__}.event"):
            assert _outcome(path) == "record", kind
    path = bases["folder"] / "cdip-ok.nc"
    _write_nc(path, bases["xyz"], "none", None)
    assert list_records(path)[0]["usable"] or any(r["usable"] for r in list_records(path))


@pytest.mark.parametrize("case", ["gzip", "huge_step", "delay_fill", "huge_t0", "rate_0",
                                  "flags_2d", "bit_flip"])
def test_campaign_reproducers_exit_2_in_one_line(bases, case, capsys):
    """The reliability campaign's reader reproducers through the CLI: exit 2, one line."""
    from wectune.cli import main

    folder = bases["folder"]
    if case == "gzip":
        path = folder / "bad_FLT.csv.gz"
        path.write_bytes(bases["spotter"][1][:500])
    elif case == "huge_step":
        path = folder / "step_FLT.csv"
        path.write_text("millis,GPS_Epoch_Time(s),outx(mm),outy(mm),outz(mm)\n" + "".join(
            f"{i},{1.6e9 + 250 * i:.2f},0,0,{(i % 5) * 10},\n" for i in range(50)))
    elif case == "bit_flip":
        path = folder / "flip.nc"
        data = bytearray(bases["cdip"][1])
        for k in range(0, len(data), 997):
            data[k] ^= 0xFF
        path.write_bytes(bytes(data))
    else:
        path = folder / f"{case}.nc"
        path.unlink(missing_ok=True)
        field, choice = {"delay_fill": ("FilterDelay", "masked"), "huge_t0": ("t0", 9.2e18),
                         "rate_0": ("SampleRate", 0.0), "flags_2d": ("FlagPrimary", "2d")}[case]
        _write_nc(path, bases["xyz"], field, choice)
    assert main(["spectrum", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and "Traceback" not in err
