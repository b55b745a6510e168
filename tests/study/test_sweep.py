"""Sweeps on real dask processes with the real per-record pipeline.

- the 48 Hebrides records on a LocalCluster of 2 workers give the serial study runner's
  numbers, bit for bit;
- a real ``dask scheduler`` with two ``dask worker`` processes, one killed mid-sweep: every
  record still ends in the store exactly once;
- a client interrupted (SIGINT, and SIGKILL of its whole process group) and re-run: every
  record exactly once, values identical to the uninterrupted run;

Interruptions land on an event, not after a delay: the client runs through
``tests/study/pausing.py`` and pauses after its first commit, with fewer records submitted
than the sweep has, so it is mid-way whatever the machine's speed.
- an unreadable record is stored with its reason and the others complete.

Every process a test starts is killed at its end; ports are free ones picked at run time.
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import zarr

from wectune.study.config import default_config
from wectune.study.results import TIMING_METRICS
from wectune.pipeline.executors import DaskExecutor, Job, LocalExecutor
from wectune.pipeline.tasks import RecordTask
from wectune.study.study import resolve_records, unique_labels
from wectune.study.sweep import open_sweep, run_sweep, summarize_store

PYTHON = sys.executable
DASK = str(Path(sys.executable).with_name("dask"))
#: Metrics that measure the machine, not the physics (excluded from equality checks).
TIMING_VARS = set(TIMING_METRICS)
#: Records of the interruption and worker-loss tests.
N_SUBSET = 24
#: Records in flight at most in those tests (``--window``): fewer than N_SUBSET, so a client
#: paused after its first commit is mid-way by construction.
WINDOW = 8
PAUSING = str(Path(__file__).with_name("pausing.py"))

pytestmark = pytest.mark.slow


# ---------------------------------------------------------------------------------------------
# helpers


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONUNBUFFERED"] = "1"
    return env


def _start(args: list[str], log: Path) -> subprocess.Popen:
    """A process in its own session (so it and its children can be killed together)."""
    fh = open(log, "wb")
    return subprocess.Popen(args, stdout=fh, stderr=subprocess.STDOUT, env=_env(),
                            start_new_session=True)


def _kill_group(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    proc.wait(timeout=30)


def _committed(store: Path) -> int:
    """Records committed so far (read as another process would: zarr.json is replaced
    atomically, so a read sees the old or the new count)."""
    try:
        root = zarr.open_group(str(store), mode="r")
        return sum(int(g.attrs["wectune_sweep"]["n_committed"]) for _, g in root.groups())
    except Exception:  # noqa: BLE001 - store not created yet
        return 0


def _sweep_cli(specs: list[str], store: Path, *extra: str) -> list[str]:
    # frequent commits, so that a kill lands while most records are still to do
    return [PYTHON, "-m", "wectune", "sweep", *specs, "--store", str(store), "--no-progress",
            "--json", "--commit-every", "0.3", *extra]


def _assert_same_records(ds, ref):
    """Every record of ``ds`` once; identical values to ``ref`` for each (timing excluded)."""
    got_keys = list(ds["record_key"].values)
    assert len(got_keys) == len(set(got_keys)), "a record is stored twice"
    labels = list(ds["record"].values)
    for name in ref.data_vars:
        if name in TIMING_VARS or name == "record_quality":
            continue
        a = ds[name].sel(record=labels).values
        b = ref[name].sel(record=labels).values
        if a.dtype.kind == "f":
            np.testing.assert_array_equal(a, b, err_msg=name)  # bit-identical
        else:
            assert a.tolist() == b.tolist(), name


# ---------------------------------------------------------------------------------------------
# fixtures


@pytest.fixture(scope="module")
def cfg():
    return default_config()


@pytest.fixture(scope="module")
def hebrides_specs(hebrides_dir, cfg):
    specs = resolve_records(cfg.with_records([str(hebrides_dir)]))
    assert len(specs) == 48
    return specs


@pytest.fixture(scope="module")
def reference(tmp_path_factory, cfg, hebrides_specs):
    """The uninterrupted sweep of the 48 records on a LocalCluster with 2 workers."""
    store = tmp_path_factory.mktemp("ref") / "ref.zarr"
    report = run_sweep(cfg, store, hebrides_specs, executor=DaskExecutor(n_workers=2))
    assert report.n_lost == 0
    return store, report


# ---------------------------------------------------------------------------------------------
# tests


def test_hebrides_sweep_equals_serial_study_runner(reference, cfg, hebrides_specs):
    store, report = reference
    assert (report.n_done, report.n_failed, report.n_skipped) == (48, 0, 0)
    ds = open_sweep(store)
    assert ds.sizes["record"] == 48

    jobs = [Job(RecordTask(spec=s, label=l), cfg.cases, cfg.context_spec, "")
            for s, l in zip(hebrides_specs, unique_labels(hebrides_specs))]
    serial = []
    LocalExecutor(1).run(jobs, lambda job, outcome: serial.append(outcome))
    assert all(o.ok for o in serial), [o.reason for o in serial if not o.ok]
    compared = 0
    for o in serial:
        sds = o.to_dataset()
        row = ds.sel(record=o.label)
        assert row["record_key"].item() == o.key
        for name, var in sds.data_vars.items():
            if name in TIMING_VARS:
                continue
            if var.dtype.kind == "f":
                # same code, same inputs: bit-identical, not merely close
                np.testing.assert_array_equal(row[name].values, var.values, err_msg=name)
            else:
                assert row[name].values.tolist() == var.values.tolist(), name
            compared += 1
        for name in sds.coords:
            np.testing.assert_array_equal(ds[name].values, sds[name].values)
    assert compared >= 48 * 10

    # a re-run of the same sweep does nothing and changes nothing
    again = run_sweep(cfg, store, hebrides_specs, executor=DaskExecutor(n_workers=2))
    assert (again.n_skipped, again.n_done, again.n_failed) == (48, 0, 0)
    assert open_sweep(store).sizes["record"] == 48

    summary = summarize_store(store)
    assert (summary["records_done"], summary["records_failed"]) == (48, 0)
    combos = summary["groups"][0]["combinations"]
    assert len(combos) == len(cfg.estimators) * len(cfg.controllers) * len(cfg.constraints)
    pc = [c for c in combos if c["controller"] == "passive"]
    ok = ds["status"] == "ok"
    expect = float(ds["cwr"].sel(estimator="EKF", controller="passive",
                                 constraint="unconstrained")
                   .where(ok.sel(estimator="EKF", controller="passive",
                                 constraint="unconstrained")).mean())
    got = next(c for c in pc if c["estimator"] == "EKF" and c["constraint"] == "unconstrained")
    assert got["cwr_mean"] == pytest.approx(expect, rel=1e-12)


def _paused_sweep_cli(specs: list[str], store: Path, flag: Path, go: Path,
                     *extra: str) -> list[str]:
    """The sweep client of :func:`_sweep_cli`, pausing right after its first commit until
    ``go`` exists (``tests/study/pausing.py``), with at most WINDOW records ever submitted
    before it pauses: whatever the machine's speed, the sweep is mid-way while paused."""
    cli = _sweep_cli(specs, store, "--window", str(WINDOW), *extra)
    return [PYTHON, PAUSING, str(flag), str(go), "wectune.study.sweep_store:SweepStore.append",
            "after", "", "--", *cli[3:]]


def _wait_paused(flag: Path, proc: subprocess.Popen, log: Path) -> None:
    deadline = time.monotonic() + 300   # a safety net for a hung client, not a synchronisation
    while not flag.exists():
        if proc.poll() is not None:
            pytest.fail(f"sweep exited with code {proc.returncode} before its first commit: "
                        + log.read_text())
        if time.monotonic() > deadline:
            pytest.fail("no commit within 300 s")
        time.sleep(0.02)


@pytest.mark.parametrize("how", ["sigint", "sigkill"])
def test_interrupted_client_rerun_gives_every_record_once(tmp_path, reference, hebrides_specs,
                                                          how):
    ref_store, _ = reference
    specs = hebrides_specs[:N_SUBSET]
    store = tmp_path / "s.zarr"
    flag, go, log = tmp_path / "paused", tmp_path / "go", tmp_path / "client.log"
    proc = _start(_paused_sweep_cli(specs, store, flag, go, "--workers", "2"), log)
    try:
        _wait_paused(flag, proc, log)          # the event: first commit done, client paused
        n_at_kill = _committed(store)
        if how == "sigint":
            proc.send_signal(signal.SIGINT)    # Ctrl-C: commits what arrived, then exits
            proc.wait(timeout=60)
            assert proc.returncode == 130, log.read_text()
        else:
            os.killpg(proc.pid, signal.SIGKILL)  # client and its workers die at once
            proc.wait(timeout=30)
    finally:
        _kill_group(proc)
    n_after = _committed(store)
    assert 1 <= n_at_kill <= n_after <= WINDOW < N_SUBSET

    rerun = subprocess.run(_sweep_cli(specs, store, "--workers", "2"), capture_output=True,
                           text=True, env=_env(), timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    run = json.loads(rerun.stdout)["run"]
    assert run["n_skipped"] == n_after
    assert run["n_done"] == N_SUBSET - n_after

    ds = open_sweep(store)
    assert ds.sizes["record"] == N_SUBSET
    _assert_same_records(ds, open_sweep(ref_store))


def test_worker_killed_mid_sweep_every_record_once(tmp_path, reference, hebrides_specs):
    ref_store, _ = reference
    specs = hebrides_specs[:N_SUBSET]
    store = tmp_path / "s.zarr"
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs = []
    try:
        sched = _start([DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                        "--no-dashboard"], tmp_path / "scheduler.log")
        procs.append(sched)
        workers = [_start([DASK, "worker", address, "--nthreads", "1", "--nworkers", "1",
                           "--no-dashboard", "--death-timeout", "60",
                           "--name", f"w{i}"], tmp_path / f"worker{i}.log") for i in range(2)]
        procs.extend(workers)
        flag, go, log = tmp_path / "paused", tmp_path / "go", tmp_path / "client.log"
        client = _start(_paused_sweep_cli(specs, store, flag, go, "--scheduler", address), log)
        procs.append(client)
        _wait_paused(flag, client, log)           # at most WINDOW of the records submitted
        _kill_group(workers[0])                   # SIGKILL: no goodbye to the scheduler
        go.touch()                                # the client goes on with one worker
        client.wait(timeout=300)
        assert client.returncode == 0, log.read_text()
        text = log.read_text()
        run = json.loads(text[text.index("{"):])["run"]
        assert run["n_lost"] == 0
        assert run["n_done"] + run["n_failed"] == N_SUBSET
    finally:
        for p in reversed(procs):
            _kill_group(p)
    ds = open_sweep(store)
    assert ds.sizes["record"] == N_SUBSET
    ref = open_sweep(ref_store)
    _assert_same_records(ds, ref)


def test_bad_record_is_stored_with_reason(tmp_path, hebrides_specs):
    folder = tmp_path / "records"
    folder.mkdir()
    for spec in hebrides_specs[:3]:
        shutil.copy(spec.partition("#")[0], folder)
    bad = folder / "buoy}2005-07-01T99h99Z.raw"
    bad.write_text("this is not,a Datawell\nraw file at all\n")
    store = tmp_path / "s.zarr"
    out = subprocess.run(_sweep_cli([str(folder)], store, "--workers", "2"),
                         capture_output=True, text=True, env=_env(), timeout=300)
    assert out.returncode == 0, out.stderr
    summary = subprocess.run([PYTHON, "-m", "wectune", "sweep", "--summary", str(store),
                              "--json"], capture_output=True, text=True, env=_env(), timeout=60)
    assert summary.returncode == 0, summary.stderr
    data = json.loads(summary.stdout)
    assert (data["records_done"], data["records_failed"]) == (3, 1)
    failure = data["groups"][0]["failures"][0]
    assert failure["source"].endswith("99h99Z.raw")
    assert failure["reason"].startswith("DataError: ")
    assert "99h99Z.raw" in failure["reason"]            # the message names the file
    ds = open_sweep(store)
    row = ds.isel(record=int(np.flatnonzero(ds["record_status"].values == "failed")[0]))
    assert np.all(np.isnan(row["cwr"].values))

    # The user fixes the file (here: another half-hour's data) and runs the sweep again: the
    # file is read again (new size and time stamp), stored under its new content, and its
    # old failure no longer counts as one.
    shutil.copy(hebrides_specs[3].partition("#")[0], bad)
    out = subprocess.run(_sweep_cli([str(folder)], store, "--workers", "1"),
                         capture_output=True, text=True, env=_env(), timeout=300)
    assert out.returncode == 0, out.stderr
    run = json.loads(out.stdout)["run"]
    assert (run["n_done"], run["n_failed"], run["n_skipped"]) == (1, 0, 3)
    summary = subprocess.run([PYTHON, "-m", "wectune", "sweep", "--summary", str(store),
                              "--json"], capture_output=True, text=True, env=_env(), timeout=60)
    data = json.loads(summary.stdout)
    assert (data["records_done"], data["records_failed"], data["records_superseded"]) == \
        (4, 0, 1)
    assert data["groups"][0]["failures"] == []
    assert open_sweep(store).sizes["record"] == 5      # the old failure is kept, not rewritten


def test_study_report_from_sweep_store(tmp_path, reference, cfg):
    ref_store, _ = reference
    out = subprocess.run([PYTHON, "-m", "wectune", "sweep", "--store", str(ref_store),
                          "--report", str(tmp_path / "rep"), "--json"],
                         capture_output=True, text=True, env=_env(), timeout=300)
    assert out.returncode == 0, out.stderr
    paths = json.loads(out.stdout)
    html = Path(paths["report"]).read_text()
    assert "id='claims'" in html and "48 sea states" in html
    n_cases = len(cfg.estimators) * len(cfg.controllers) * len(cfg.constraints)
    assert Path(paths["tables"]["metrics.csv"]).read_text().count("\n") == 1 + 48 * n_cases
    assert paths["figures"] and all(Path(p).is_file() for p in paths["figures"].values())
    # a year's report can be cut to its first records in time order
    out = subprocess.run([PYTHON, "-m", "wectune", "sweep", "--store", str(ref_store),
                          "--report", str(tmp_path / "rep5"), "--max-records", "5", "--json"],
                         capture_output=True, text=True, env=_env(), timeout=300)
    assert out.returncode == 0, out.stderr
    metrics = Path(json.loads(out.stdout)["tables"]["metrics.csv"]).read_text()
    assert metrics.count("\n") == 1 + 5 * n_cases
    assert "00h00Z" in metrics and "02h00Z" in metrics and "02h30Z" not in metrics
    bad = subprocess.run([PYTHON, "-m", "wectune", "sweep", "--store", str(ref_store),
                          "--report", str(tmp_path / "rep0"), "--max-records", "0"],
                         capture_output=True, text=True, env=_env(), timeout=120)
    assert bad.returncode == 2 and "--max-records" in bad.stderr and not (tmp_path / "rep0").exists()
