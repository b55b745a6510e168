"""The sweep store's commit protocol: a record is visible once, whole, or not at all.

These tests write synthetic per-record outcomes straight into a store (no cluster) and break
the writer at each step of a flush, as a kill of the client would, then check what a reader
and a resumed writer see.
"""
from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr
import zarr

from wectune.errors import ConfigError, DataError
from wectune.pipeline.outcome import RecordOutcome
from wectune.study.sweep_store import SweepGroup, SweepStore

DIMS = ("estimator", "controller", "constraint")


def _outcome(i: int) -> RecordOutcome:
    """A deterministic outcome with the runner's layout (metrics, status, stats, coords)."""
    rng = np.random.default_rng(i)
    shape = (3, 2, 2)
    ds = xr.Dataset(
        {"cwr": (DIMS, rng.random(shape), {"units": "1"}),
         "energy_absorbed_J": (DIMS, 1e6 * rng.random(shape), {"units": "J"}),
         "status": (DIMS, np.where(rng.random(shape) > 0.9, "diverged", "ok")),
         "n_clamped_estimate": (("estimator",), np.arange(3, dtype=np.int64) + i),
         "wave_spectrum": (("omega",), rng.random(5), {"units": "m^2 s/rad"}),
         "Hs_m": ((), 1.0 + i, {"units": "m"})},
        coords={"estimator": ["EKF", "FLL", "HHT"], "controller": ["passive", "reactive"],
                "constraint": ["unconstrained", "500kN"],
                "fmax_N": ("constraint", [np.nan, 5e5], {"units": "N"}),
                "omega": ("omega", np.linspace(0.1, 0.5, 5), {"units": "rad/s"})})
    info = {"record_key": f"key{i:04d}", "record_status": "ok", "record_reason": "",
            "record_source": f"rec{i}.raw", "record_fs_hz": 1.28, "record_n_samples": 2304,
            "record_duration_s": 1800.0, "record_quality": json.dumps([{"kind": "gap", "n": i}]),
            "record_label": f"key{i:04d}", "record_start_time": "", "record_station": "",
            "record_mean_after_s": 60.0}
    ds = ds.assign({name: ((), value) for name, value in info.items()})
    return RecordOutcome.from_dataset(ds)


def _new_group(path) -> SweepGroup:
    return SweepStore(path).group("ab" * 32, {"config": "{}"})


def _reopen(path) -> SweepGroup:
    return SweepStore(path, create=False).find(None)


def _assert_records(path, indices):
    """The store holds exactly the outcomes ``indices`` once each, with their values."""
    grp = _reopen(path)
    ds = grp.to_dataset(path)
    keys = list(ds["record_key"].values)
    assert sorted(keys) == sorted(f"key{i:04d}" for i in indices)
    assert len(set(keys)) == len(keys)
    for i in indices:
        expected = _outcome(i)
        got = ds.sel(record=f"key{i:04d}")
        for name, (_, values, _) in expected.variables.items():
            if values.dtype.kind == "f":
                np.testing.assert_array_equal(got[name].values, values)  # bit-identical
            else:
                assert got[name].values.tolist() == values.tolist()
        assert got["record_source"].item() == f"rec{i}.raw"
        assert got["record_status"].item() == "ok"


def test_round_trip_keeps_values_coordinates_and_provenance(tmp_path):
    path = tmp_path / "s.zarr"
    grp = _new_group(path)
    assert grp.append([_outcome(i) for i in range(5)]) == 5
    _assert_records(path, range(5))
    ds = _reopen(path).to_dataset(path)
    assert ds["fmax_N"].attrs["units"] == "N"
    np.testing.assert_array_equal(ds["fmax_N"].values, [np.nan, 5e5])
    assert ds["cwr"].dims == ("record",) + DIMS
    assert ds["wave_spectrum"].dims == ("record", "omega")
    assert '"kind": "gap"' in ds["record_quality"].values[3]


def test_failed_record_is_stored_with_reason_and_no_numbers(tmp_path):
    path = tmp_path / "s.zarr"
    grp = _new_group(path)
    bad = RecordOutcome.failure("badkey", DataError("x.raw: 40 % of samples flagged"),
                                {"record_source": "x.raw", "record_label": "badkey"})
    grp.append([bad, _outcome(1)])
    ds = _reopen(path).to_dataset(path)
    row = ds.sel(record="badkey")
    assert row["record_status"].item() == "failed"
    assert row["record_reason"].item() == "DataError: x.raw: 40 % of samples flagged"
    assert np.all(np.isnan(row["cwr"].values))
    assert np.all(row["n_clamped_estimate"].values == -1)  # -1: no value, not a count
    assert ds.sel(record="key0001")["record_status"].item() == "ok"


def test_duplicate_keys_are_committed_once(tmp_path):
    path = tmp_path / "s.zarr"
    grp = _new_group(path)
    grp.append([_outcome(0), _outcome(1), _outcome(0)])
    assert _reopen(path).append([_outcome(1), _outcome(2)]) == 1
    _assert_records(path, range(3))


def test_kill_before_commit_leaves_no_record_and_resume_is_exact(tmp_path, monkeypatch):
    """Data written, count not updated (a kill between the two): invisible, then redone."""
    path = tmp_path / "s.zarr"
    _new_group(path).append([_outcome(i) for i in range(3)])

    def killed(self, written):
        raise KeyboardInterrupt

    grp = _reopen(path)
    with monkeypatch.context() as m:
        m.setattr(SweepStore, "_commit", killed)
        with pytest.raises(KeyboardInterrupt):
            grp.append([_outcome(i) for i in range(3, 7)])
    _assert_records(path, range(3))           # scratch slots 3..6 are not visible
    assert _reopen(path).append([_outcome(i) for i in range(3, 9)]) == 6
    _assert_records(path, range(9))


@pytest.mark.parametrize("fail_after", [0, 1, 5, 12])
def test_kill_during_data_write_is_harmless(tmp_path, monkeypatch, fail_after):
    """A kill after ``fail_after`` array writes of a flush: committed data intact."""
    path = tmp_path / "s.zarr"
    _new_group(path).append([_outcome(i) for i in range(2)])
    calls = {"n": 0}
    original = zarr.Array.__setitem__

    def flaky(self, key, value):
        if calls["n"] >= fail_after:
            raise KeyboardInterrupt
        calls["n"] += 1
        return original(self, key, value)

    grp = _reopen(path)
    with monkeypatch.context() as m:
        m.setattr(zarr.Array, "__setitem__", flaky)
        with pytest.raises(KeyboardInterrupt):
            grp.append([_outcome(i) for i in range(2, 5)])
    _assert_records(path, range(2))
    _reopen(path).append([_outcome(i) for i in range(2, 5)])
    _assert_records(path, range(5))


def test_grows_past_one_chunk(tmp_path, monkeypatch):
    import wectune.study.sweep_store as store_mod

    monkeypatch.setattr(store_mod, "RECORD_CHUNK", 4)
    path = tmp_path / "s.zarr"
    grp = _new_group(path)
    for start in range(0, 11, 3):             # flushes that straddle chunk boundaries
        grp.append([_outcome(i) for i in range(start, min(start + 3, 11))])
    _assert_records(path, range(11))


def test_changed_coordinates_are_refused(tmp_path):
    path = tmp_path / "s.zarr"
    grp = _new_group(path)
    grp.append([_outcome(0)])
    other = _outcome(1)
    dims, values, attrs = other.static["fmax_N"]
    other.static["fmax_N"] = (dims, np.array([np.nan, 4e5]), attrs)
    with pytest.raises(DataError, match="fmax_N"):
        grp.append([other])


def test_same_hash_other_configuration_is_refused(tmp_path):
    path = tmp_path / "s.zarr"
    SweepStore(path).group("cd" * 32, {"config": '{"dt_s": 0.1}'}).append([_outcome(0)])
    with pytest.raises(ConfigError, match="refusing to mix"):
        SweepStore(path).group("cd" * 32, {"config": '{"dt_s": 0.2}'})


def test_several_groups_need_a_choice(tmp_path):
    path = tmp_path / "s.zarr"
    store = SweepStore(path)
    store.group("11" * 32, {"config": "a"}).append([_outcome(0)])
    store.group("22" * 32, {"config": "b"}).append([_outcome(0)])
    with pytest.raises(ConfigError, match="several configurations"):
        SweepStore(path, create=False).find(None)
    assert SweepStore(path, create=False).find("2222").config_hash == "22" * 32


def test_not_a_store(tmp_path):
    (tmp_path / "plain").mkdir()
    (tmp_path / "plain" / "x.txt").write_text("hello")
    with pytest.raises(DataError, match="not"):
        SweepStore(tmp_path / "plain", create=False)
    with pytest.raises(DataError, match="no such sweep store"):
        SweepStore(tmp_path / "missing.zarr", create=False)


def test_leftover_temporary_files_of_a_killed_write_are_removed(tmp_path):
    """A writer killed mid-write leaves zarr's ``*.partial`` scratch files: the holder of the
    store's lock removes them when it opens the store (zarr would warn about them on every
    listing); a reader, or a writer without the lock, changes nothing."""
    import warnings

    from wectune import locking
    from wectune.study.sweep_store import SweepStore

    path = tmp_path / "s.zarr"
    SweepStore(path)
    stray = path / "zarr.0123456789abcdef0123456789abcdef.partial"
    stray.write_bytes(b"half a chunk")
    SweepStore(path, read_only=True)          # a reader changes nothing
    SweepStore(path)                          # no lock held: changes nothing
    assert stray.exists()
    with locking.held(tmp_path / "other.zarr", "test") as other:
        SweepStore(path, lock=other)          # the lock of another store does not count
    assert stray.exists()
    with locking.held(path, "test") as lock, warnings.catch_warnings():
        warnings.simplefilter("error")
        store = SweepStore(path, lock=lock)
        store.groups()
    assert not stray.exists()
    users = path / "notes.partial"           # not zarr's pattern: never touched
    users.write_text("mine")
    with locking.held(path, "test") as lock:
        SweepStore(path, lock=lock)
    assert users.read_text() == "mine"


def test_an_ordinary_folder_is_refused_and_nothing_deleted(tmp_path):
    """``--store`` naming an ordinary folder: refused before anything in it is touched, even
    files named like zarr's scratch files, lock held or not."""
    from wectune import locking
    from wectune.study.sweep_store import SweepStore

    folder = tmp_path / "notstore"
    (folder / "sub").mkdir(parents=True)
    files = {folder / "sub" / "video.partial": b"v",
             folder / "zarr.0123456789abcdef0123456789abcdef.partial": b"z",
             folder / "x.txt": b"x"}
    for f, data in files.items():
        f.write_bytes(data)
    (folder / "zarr.json").write_text('{"zarr_format": 3, "node_type": "group", '
                                     '"attributes": {}}')
    with locking.held(folder, "test") as lock:
        with pytest.raises(DataError, match="not a wectune sweep store"):
            SweepStore(folder, lock=lock)
    (folder / "zarr.json").unlink()
    with locking.held(folder, "test") as lock:
        with pytest.raises(DataError, match="not a wectune sweep store"):
            SweepStore(folder, lock=lock)
    assert {f: f.read_bytes() for f in files} == files
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notstore"]  # lock file gone


@pytest.mark.parametrize("protocol", [4, 5])
def test_an_outcome_survives_pickling_whole(protocol):
    """Outcomes travel worker → client as one in-band pickle: every field comes back."""
    import pickle

    import cloudpickle

    o = _outcome(3)
    o.stamp = "rec3.raw|50666|123"
    failed = RecordOutcome.failure("bad", DataError("rec9.raw: not a record file"),
                                   {"record_source": "rec9.raw"}, stamp="s")
    for original in (o, failed):
        for blob in (pickle.dumps(original, protocol=protocol), cloudpickle.dumps(original)):
            back = pickle.loads(blob)
            assert type(back) is RecordOutcome
            assert (back.key, back.status, back.reason, back.stamp) == \
                (original.key, original.status, original.reason, original.stamp)
            assert json.dumps(back.info, sort_keys=True) == json.dumps(original.info,
                                                                       sort_keys=True)
            for table in ("variables", "static"):
                a, b = getattr(original, table), getattr(back, table)
                assert a.keys() == b.keys()
                for name in a:
                    assert a[name][0] == b[name][0] and a[name][2] == b[name][2]
                    assert a[name][1].dtype == b[name][1].dtype
                    np.testing.assert_array_equal(a[name][1], b[name][1])
    # one frame's worth of bytes: no out-of-band buffers even under protocol 5
    buffers = []
    pickle.dumps(o, protocol=5, buffer_callback=buffers.append)
    assert buffers == []
