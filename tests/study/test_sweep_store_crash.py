"""Crash consistency of the sweep store, and what plain xarray and zarr see in it.

Fault injection: a writer is stopped at write step k — every write of the store (each file
zarr puts, each metadata file, folder and rename of :mod:`wectune.study.sweep_store`) counts
as a step — for every k of store creation, group creation, the first commit and a second
commit. The stop raises an exception that no code of the store catches, so the folder is left
as a kill at that point would leave it (every single file write is atomic; a kill inside one
leaves a zarr ``*.partial`` scratch file, tested in test_sweep_store.py). Then:

- the store opens (or does not exist, if creation had not finished), and a reader sees
  exactly the records committed before the stop: none, the first commit's, or both commits';
- plain ``xr.open_zarr(store, group=G)`` sees the same;
- a resumed writer (holding the lock, as ``wectune sweep`` does) stores every record once,
  bit-identical to an uninterrupted writer's store, and leaves no trace of the interruption.

The same at sweep level: ``run_sweep`` stopped at each step of its first commit, then run
again, gives the uninterrupted sweep's records.
"""
from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
import xarray as xr
import zarr
import zarr.storage._local as zarr_local

import wectune.study.sweep_store as store_mod
from wectune import locking
from wectune.errors import DataError
from wectune.study.sweep_store import STORE_FORMAT, SweepStore
from tests.study.test_sweep_store import _outcome as _make_outcome

HASH = "ab" * 32
META = {"config": "{}", "parameters": "{}"}
FIRST, SECOND = list(range(3)), list(range(3, 5))


_OUTCOMES: dict = {}


def _outcome(i: int):
    """The outcome of test_sweep_store (made once: the writer does not change it)."""
    if i not in _OUTCOMES:
        _OUTCOMES[i] = _make_outcome(i)
    return _OUTCOMES[i]


class Killed(BaseException):
    """Stands for a SIGKILL: not an Exception, so no handler of the code under test runs."""


class FaultPlan:
    """Counts write steps; raises :class:`Killed` at step ``kill_at`` (None: never)."""

    def __init__(self, kill_at: int | None) -> None:
        self.kill_at = kill_at
        self.steps: list[str] = []

    def hit(self, name: str) -> None:
        if self.kill_at is not None and len(self.steps) == self.kill_at:
            raise Killed(name)
        self.steps.append(name)


@pytest.fixture
def faults(monkeypatch):
    """Install a :class:`FaultPlan` on the store's own steps and on zarr's file writes."""
    installed = {}
    original_put = zarr_local._put

    def install(kill_at):
        plan = FaultPlan(kill_at)

        def put(path, value, exclusive=False):
            plan.hit(f"zarr:{path.parent.name}/{path.name}")
            return original_put(path, value, exclusive=exclusive)

        monkeypatch.setattr(zarr_local, "_put", put)
        monkeypatch.setattr(store_mod, "_fault_hook", plan.hit)
        installed["plan"] = plan
        return plan

    def remove():
        monkeypatch.setattr(zarr_local, "_put", original_put)
        monkeypatch.setattr(store_mod, "_fault_hook", None)

    install.remove = remove
    return install


def _write(path, flushes=(FIRST, SECOND)) -> None:
    """What a sweep does to a new store: create it, then its flushes (writer holds the lock)."""
    with locking.held(path, "test") as lock:
        grp = SweepStore(path, lock=lock).group(HASH, META)
        for indices in flushes:
            grp.append([_outcome(i) for i in indices])


def _keys(ds) -> list[str]:
    return sorted(str(k) for k in ds["record_key"].values)


def _expected_keys(indices) -> list[str]:
    return sorted(f"key{i:04d}" for i in indices)


def _assert_identical_records(ds, ref) -> None:
    """Same records, each variable bit-identical (floats compared bit for bit)."""
    assert _keys(ds) == _keys(ref)
    ds = ds.sortby("record_key")
    ref = ref.sortby("record_key")
    for name in ref.variables:
        a, b = ds[name].values, ref[name].values
        if a.dtype.kind in "fc":
            assert a.tobytes() == b.tobytes(), name
        else:
            assert a.tolist() == b.tolist(), name


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    path = tmp_path_factory.mktemp("ref") / "ref.zarr"
    _write(path)
    return SweepStore(path, create=False, read_only=True).find(None).to_dataset()


def test_every_write_step_is_counted(tmp_path, faults):
    plan = faults(None)
    _write(tmp_path / "s.zarr")
    names = plan.steps
    # store creation, group creation, the array writes of both commits, the two commits
    for step in ("store:mkdtemp", "store:meta", "store:rename", "group:mkdir", "group:meta",
                 "commit:root", "commit:group"):
        assert step in names, step
    assert names.count("commit:root") == 2
    assert sum(n.startswith("zarr:") for n in names) > 50


#: The fast suite stops the writer at every step of this module's own (creation, group,
#: commit) and at every SAMPLE-th of zarr's file writes; the slow one at every step.
SAMPLE = 6


@pytest.mark.parametrize("flushes, every_step", [
    pytest.param((FIRST,), False, id="creation-group-first-commit-sampled"),
    pytest.param((FIRST,), True, id="creation-group-first-commit", marks=pytest.mark.slow),
    pytest.param((FIRST, SECOND), True, id="and-a-second-commit", marks=pytest.mark.slow)])
def test_a_writer_stopped_at_any_write_step_leaves_a_store_that_opens_and_resumes(
        tmp_path, faults, reference, flushes, every_step):
    counting = faults(None)
    _write(tmp_path / "count.zarr", flushes)
    faults.remove()
    steps = [k for k, name in enumerate(counting.steps)
             if every_step or not name.startswith("zarr:") or k % SAMPLE == 0]
    assert len(steps) >= 20
    seen_states = set()
    for k in steps:
        path = tmp_path / f"s{k}.zarr"
        faults(k)
        with pytest.raises(Killed):
            _write(path, flushes)
        faults.remove()
        # what a reader sees: nothing, or exactly the records committed before the stop
        if not path.exists():
            committed = []
        else:
            store = SweepStore(path, create=False, read_only=True)
            groups = store.groups()
            committed = sorted(groups[0].committed_keys()) if groups else []
            if groups:
                with warnings.catch_warnings():
                    warnings.simplefilter("error")
                    plain = xr.open_zarr(path, group=groups[0].name)
                assert _keys(plain) == committed, k
                assert plain["start_time"].dtype.kind == "M"
        assert committed in (_expected_keys([]), _expected_keys(FIRST),
                             _expected_keys(FIRST + SECOND)), (k, committed)
        seen_states.add(len(committed))
        # the resumed writer: every record once, bit-identical to the uninterrupted store
        with locking.held(path, "test") as lock:
            grp = SweepStore(path, lock=lock).group(HASH, META)
            done = set(grp.committed_keys())
            todo = [_outcome(i) for i in FIRST + SECOND if f"key{i:04d}" not in done]
            assert grp.append(todo) == len(todo)
        ds = SweepStore(path, create=False, read_only=True).find(None).to_dataset()
        _assert_identical_records(ds, reference)
        assert not list(tmp_path.glob(f".s{k}.zarr.wectune-new-*")), k  # staging removed
        assert not [p for p in path.rglob("*.partial")], k
        # the folder holds nothing the committed state does not describe
        root = json.loads((path / "zarr.json").read_text())
        listed = set(root["consolidated_metadata"]["metadata"])
        on_disk = {str(p.parent.relative_to(path)) for p in path.rglob("zarr.json")} - {"."}
        assert on_disk == listed, k
    # stopped before the commit of each flush, and after the last (the group file) as well
    assert seen_states == {0, 3, 5}.intersection(range(len(sum(flushes, [])) + 1))


def test_plain_xarray_and_zarr_see_exactly_the_committed_records(tmp_path):
    """After a flush stopped between its array growth and its commit, every way of reading
    the store shows the committed records only, without warnings."""
    path = tmp_path / "s.zarr"
    grp = SweepStore(path).group(HASH, META)
    first = [_make_outcome(i) for i in FIRST]
    first[1].info["record_start_time"] = "2005-07-01T06:30:00"
    grp.append(first)

    def stop(self, written):
        raise Killed("before the commit")

    store = SweepStore(path, create=False)
    with pytest.raises(Killed):
        orig = SweepStore._commit
        SweepStore._commit = stop
        try:
            store.group(HASH, META).append([_outcome(i) for i in SECOND])
        finally:
            SweepStore._commit = orig
    name = grp.name
    # the arrays on disk were grown to 5 records: the committed metadata says 3
    assert json.loads((path / name / "cwr" / "zarr.json").read_text())["shape"][0] == 5
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        root = xr.open_zarr(path)                 # consolidated: no warning
        ds = xr.open_zarr(path, group=name)
        direct = zarr.open_group(str(path), mode="r")[name]
        by_path = zarr.open_group(str(path), path=name, mode="r")
    assert root.attrs["wectune_sweep_store"] == STORE_FORMAT
    assert list(root.attrs["wectune_groups"]) == [name]
    assert ds.sizes["record"] == 3
    assert direct["cwr"].shape[0] == 3 and by_path["cwr"].shape[0] == 3
    assert "start_time" in ds.coords and ds["start_time"].dtype == np.dtype("datetime64[ns]")
    st = ds["start_time"].values
    assert np.isnat(st[0]) and np.isnat(st[2])
    assert st[1] == np.datetime64("2005-07-01T06:30:00")
    assert [str(v) for v in ds["record"].values] == [f"key{i:04d}" for i in FIRST]
    assert "fmax_N" in ds.coords
    assert int(ds.attrs["wectune_sweep"]["n_committed"]) == 3


def test_stores_of_earlier_formats_are_refused_in_one_message(tmp_path):
    for fmt in (1, 2):
        path = tmp_path / f"old{fmt}.zarr"
        path.mkdir()
        (path / "zarr.json").write_text(json.dumps(
            {"zarr_format": 3, "node_type": "group", "attributes": {"wectune_sweep_store": fmt}}))
        with pytest.raises(DataError, match=f"format {fmt} .*reads format {STORE_FORMAT} only"):
            SweepStore(path, create=False, read_only=True)


def test_an_uncommitted_group_folder_is_removed_by_the_lock_holder_only(tmp_path):
    path = tmp_path / "s.zarr"
    SweepStore(path)
    leftover = path / "cfg-0123456789abcdef"
    leftover.mkdir()
    (leftover / "zarr.json").write_text("{}")
    SweepStore(path)                           # no lock: nothing removed
    assert leftover.exists()
    user = path / "notes"                     # not a group's name: never touched
    user.mkdir()
    with locking.held(path, "test") as lock:
        SweepStore(path, lock=lock)
    assert not leftover.exists() and user.exists()


# ---------------------------------------------------------------------------------------------
# the same at sweep level


def _run(store, specs):
    from tests.study.test_sweep_machinery import fake_load, fake_task
    from wectune.pipeline.executors import LocalExecutor
    from wectune.study.config import default_config
    from wectune.study.sweep import run_sweep

    # a commit every 2 records: store creation, group creation and several commits
    return run_sweep(default_config(), store, specs, executor=LocalExecutor(1, task_fn=fake_task),
                     load_fn=fake_load, flush_records=2, flush_seconds=1e9)


@pytest.mark.parametrize("every_step", [
    pytest.param(False, id="sampled"), pytest.param(True, id="every-step", marks=pytest.mark.slow)])
def test_a_sweep_stopped_at_any_write_step_resumes_to_the_uninterrupted_records(
        tmp_path, faults, every_step):
    from wectune.study.sweep import open_sweep

    specs = [f"fake:{i}" for i in range(5)] + ["fake:13"]     # fake:13 fails: stored failed
    ref = tmp_path / "ref.zarr"
    counting = faults(None)
    _run(ref, specs)
    faults.remove()
    reference = open_sweep(ref)
    assert reference.sizes["record"] == 6
    first_commit_end = counting.steps.index("commit:group")
    # slow: every step of the sweep's writes; fast: this module's steps up to the end of the
    # first commit (creation of the store, of the group, the first commit) and some of zarr's
    steps = [k for k, name in enumerate(counting.steps)
             if every_step or k <= first_commit_end and (not name.startswith("zarr:")
                                                         or k % (3 * SAMPLE) == 0)]
    assert len(steps) >= 8
    for k in steps:
        store = tmp_path / f"s{k}.zarr"
        faults(k)
        with pytest.raises(Killed):
            _run(store, specs)
        faults.remove()
        rep = _run(store, specs)
        assert rep.n_lost == 0
        assert rep.n_skipped + rep.n_done + rep.n_failed == len(specs), k
        _assert_identical_records(open_sweep(store), reference)


def test_a_flush_interrupted_while_writing_a_coordinate_is_retried_in_process(
        tmp_path, monkeypatch, reference):
    """Ctrl-C while the first flush writes a coordinate (its array created, its values not
    yet written); the sweep's clean-up flush retries with the same objects and commits."""
    path = tmp_path / "s.zarr"
    original = zarr.Array.__setitem__
    state = {"hit": False}

    def interrupted(self, key, value):
        if not state["hit"] and self.name.endswith("/estimator"):
            state["hit"] = True
            raise KeyboardInterrupt
        return original(self, key, value)

    with locking.held(path, "test") as lock:
        grp = SweepStore(path, lock=lock).group(HASH, META)
        batch = [_outcome(i) for i in FIRST + SECOND]
        monkeypatch.setattr(zarr.Array, "__setitem__", interrupted)
        with pytest.raises(KeyboardInterrupt):
            grp.append(batch)
        assert state["hit"]
        monkeypatch.setattr(zarr.Array, "__setitem__", original)
        assert grp.append(batch) == len(batch)
    ds = SweepStore(path, create=False, read_only=True).find(None).to_dataset()
    _assert_identical_records(ds, reference)
