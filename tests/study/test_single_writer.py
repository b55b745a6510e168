"""One writer per study output folder and per sweep store, and what killed runs leave.

Real processes, synchronised on events, never on elapsed time: a command run through
``tests/study/pausing.py`` stops at a chosen call and says so in a flag file, and the test
acts on that known state (a second writer started, a SIGKILL sent) before letting it go.

- two studies on one ``--out``: the second refuses in one line (exit 2) naming the first;
  the first completes;
- two sweeps on one store: the second refuses naming the first and deletes nothing (a
  scratch file of the first's survives); the store equals a single sweep's;
- ``study --overwrite`` SIGKILLed between its two renames: the next run puts the old run
  back and says so; SIGKILLed before removing the old run: the next run removes it and says
  so; nothing hidden is left;
- a SIGKILLed study leaves none of its pool's workers alive 5 s later.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

PYTHON = sys.executable
PAUSING = str(Path(__file__).with_name("pausing.py"))
#: Safety net only (a hung command fails the test instead of blocking the suite).
HANG_S = 300



def _fast_toml(records: str) -> str:
    """The shipped configuration on ``records`` (a TOML list), without figures and report."""
    from wectune.study.config import default_config_text

    text = default_config_text()
    text = text.replace("figures = true", "figures = false", 1)
    text = text.replace("report = true", "report = false", 1)
    start = text.index("specs = [", text.index("[records]"))
    stop = text.index("]", start) + 1
    return text[:start] + f"specs = {records}" + text[stop:]


def _env(tmp_path: Path) -> dict:
    return dict(os.environ, PYTHONUNBUFFERED="1", WECTUNE_CACHE_DIR=str(tmp_path / "cache"))


def _paused(tmp_path: Path, target: str, when: str, match: str, args: list[str],
            name: str = "a") -> tuple[subprocess.Popen, Path, Path]:
    flag, go = tmp_path / f"{name}.paused", tmp_path / f"{name}.go"
    log = open(tmp_path / f"{name}.log", "wb")
    proc = subprocess.Popen([PYTHON, PAUSING, str(flag), str(go), target, when, match, "--",
                             *args], stdout=log, stderr=subprocess.STDOUT, env=_env(tmp_path),
                            start_new_session=True, cwd=tmp_path)
    return proc, flag, go


def _wait_paused(proc: subprocess.Popen, flag: Path, tmp_path: Path, name: str = "a") -> None:
    deadline = time.monotonic() + HANG_S
    while not flag.exists():
        if proc.poll() is not None:
            pytest.fail(f"ended (code {proc.returncode}) before pausing: "
                        + (tmp_path / f"{name}.log").read_text())
        if time.monotonic() > deadline:
            pytest.fail(f"did not pause within {HANG_S} s")
        time.sleep(0.02)


def _kill(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    proc.wait(timeout=60)


def _wectune(tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([PYTHON, "-m", "wectune", *args], capture_output=True, text=True,
                          env=_env(tmp_path), cwd=tmp_path, timeout=HANG_S)


def _hidden(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


@pytest.fixture
def fast_toml(tmp_path):
    path = tmp_path / "fast.toml"
    path.write_text(_fast_toml('["builtin:S1"]'))
    return str(path)


def _study(fast_toml, out, *extra):
    return ["study", fast_toml, "--out", str(out), "--no-progress", "--jobs", "1",
            "--no-cache", *extra]


def test_two_studies_on_one_out_the_second_refuses(tmp_path, fast_toml):
    out = tmp_path / "out"
    # folders beside --out named like staging folders but not proven a stale one of this
    # --out's: another name's, and one of this name without wectune's marker; never removed
    dead = 2 ** 22 + 12345
    foreign = [tmp_path / f".thesis.partial-{dead}", tmp_path / f".out.partial-{dead}"]
    for path in foreign:
        path.mkdir()
        (path / "chapter.tex").write_text("mine")
    proc, flag, go = _paused(tmp_path, "wectune.study.outputs:commit_run_folder", "before",
                             "", _study(fast_toml, out))
    try:
        _wait_paused(proc, flag, tmp_path)           # the first holds --out, about to commit
        second = _wectune(tmp_path, *_study(fast_toml, out))
        assert second.returncode == 2, second.stderr
        lines = second.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in second.stderr, second.stderr
        assert f"pid {proc.pid} on " in lines[0] and "wectune study" in lines[0], lines[0]
        assert not out.exists()                       # the second wrote nothing
        go.touch()
        assert proc.wait(timeout=HANG_S) == 0, (tmp_path / "a.log").read_text()
    finally:
        _kill(proc)
    assert (out / "provenance.json").is_file() and (out / "results.nc").is_file()
    assert not any(p.name.startswith("out-") for p in tmp_path.iterdir())
    assert _hidden(out) == [] and _hidden(tmp_path) == sorted(p.name for p in foreign)
    assert all((p / "chapter.tex").read_text() == "mine" for p in foreign)


def test_sweep_on_an_ordinary_folder_deletes_nothing(tmp_path, capsys):
    """``wectune sweep builtin:S1 --store notstore`` on a folder of the user's: one line,
    exit 2, every file kept (even one named like a scratch file)."""
    pytest.importorskip("distributed")
    from wectune.cli import main

    folder = tmp_path / "notstore"
    (folder / "sub").mkdir(parents=True)
    files = {folder / "sub" / "video.partial": b"video",
             folder / "sub" / "x.0123456789abcdef0123456789abcdef.partial": b"x",
             folder / "notes.txt": b"notes"}
    for path, data in files.items():
        path.write_bytes(data)
    assert main(["sweep", "builtin:S1", "--store", str(folder), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a wectune sweep store" in err[0], err
    assert {p: p.read_bytes() for p in files} == files
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notstore"]


def _first_run(tmp_path, fast_toml, out) -> str:
    first = _wectune(tmp_path, *_study(fast_toml, out))
    assert first.returncode == 0, first.stderr
    return (out / "provenance.json").read_text()


def test_overwrite_killed_between_its_renames_is_restored(tmp_path, fast_toml):
    out = tmp_path / "out"
    old = _first_run(tmp_path, fast_toml, out)
    proc, flag, go = _paused(tmp_path, "os:rename", "after", ".out.replaced-",
                             _study(fast_toml, out, "--overwrite"))
    try:
        _wait_paused(proc, flag, tmp_path)
        _kill(proc)                                  # SIGKILL between the two renames
    finally:
        _kill(proc)
    assert not out.exists()
    # what the kill left: the new run staged, the old one hidden, a stale lock
    assert _hidden(tmp_path) == sorted([f".out.partial-{proc.pid}",
                                        f".out.replaced-{proc.pid}", ".out.wectune-lock"])
    nxt = _wectune(tmp_path, *_study(fast_toml, out))
    assert nxt.returncode == 0, nxt.stderr
    assert "restored the previous run" in nxt.stderr and f".out.replaced-{proc.pid}" in \
        nxt.stderr, nxt.stderr
    assert (out / "provenance.json").read_text() == old   # the old run, back in place
    assert len([p for p in tmp_path.iterdir() if p.name.startswith("out-")]) == 1
    assert _hidden(tmp_path) == []


def test_overwrite_killed_before_removing_the_old_run_is_cleaned_up(tmp_path, fast_toml):
    out = tmp_path / "out"
    old = _first_run(tmp_path, fast_toml, out)
    proc, flag, go = _paused(tmp_path, "shutil:rmtree", "before", ".out.replaced-",
                             _study(fast_toml, out, "--overwrite"))
    try:
        _wait_paused(proc, flag, tmp_path)
        _kill(proc)                                  # the new run is in place, the old hidden
    finally:
        _kill(proc)
    new = (out / "provenance.json").read_text()
    assert new != old
    assert _hidden(tmp_path) == [f".out.replaced-{proc.pid}", ".out.wectune-lock"]
    nxt = _wectune(tmp_path, *_study(fast_toml, out, "--overwrite"))
    assert nxt.returncode == 0, nxt.stderr
    assert f"removed .out.replaced-{proc.pid}" in nxt.stderr, nxt.stderr
    assert _hidden(tmp_path) == []
    assert (out / "provenance.json").read_text() not in (old, new)


def test_sigkilled_study_leaves_no_worker_behind(tmp_path, fast_toml):
    psutil = pytest.importorskip("psutil")
    out = tmp_path / "out"
    toml = tmp_path / "two.toml"
    toml.write_text(_fast_toml('["builtin:S1", "builtin:S4"]'))
    args = ["study", str(toml), "--out", str(out), "--no-progress", "--jobs", "2", "--no-cache"]
    # paused after the records ran, while its pool's workers are alive (figures and tables
    # are written with them)
    proc, flag, go = _paused(tmp_path, "wectune.study.study:_write_outputs", "before", "", args)
    try:
        _wait_paused(proc, flag, tmp_path)
        workers = psutil.Process(proc.pid).children(recursive=True)
        assert len(workers) >= 2 and all(w.is_running() for w in workers), workers
        os.kill(proc.pid, signal.SIGKILL)            # the study only, not its process group
        proc.wait(timeout=60)
        gone, alive = psutil.wait_procs(workers, timeout=5.0)
        alive = [w for w in alive if w.is_running() and w.status() != psutil.STATUS_ZOMBIE]
        assert not alive, f"workers still running 5 s after the study was killed: {alive}"
    finally:
        _kill(proc)
        for w in psutil.Process().children(recursive=True):
            if w.pid != proc.pid and "pausing.py" in " ".join(w.cmdline()):
                w.kill()


def _sweep(store, *extra):
    return ["sweep", "builtin:S1", "builtin:S4", "--store", str(store), "--no-progress",
            "--json", "--workers", "1", "--records-per-task", "1", "--commit-every", "0.01",
            *extra]


@pytest.mark.slow
def test_two_sweeps_on_one_store_the_second_refuses(tmp_path):
    pytest.importorskip("distributed")
    from wectune.pipeline.schema import TIMING_METRICS
    from wectune.study.sweep import open_sweep

    store = tmp_path / "s.zarr"
    proc, flag, go = _paused(tmp_path, "wectune.study.sweep_store:SweepStore.append", "after",
                             "", _sweep(store))
    try:
        _wait_paused(proc, flag, tmp_path)           # the first holds the store, mid-sweep
        # a scratch file of a write in progress (zarr's pattern): the second must not touch it
        scratch = store / "zarr.0123456789abcdef0123456789abcdef.partial"
        scratch.write_bytes(b"in progress")
        second = _wectune(tmp_path, *_sweep(store))
        assert second.returncode == 2, second.stderr
        lines = second.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in second.stderr, second.stderr
        assert f"pid {proc.pid} on " in lines[0] and "wectune sweep" in lines[0], lines[0]
        assert scratch.read_bytes() == b"in progress"
        scratch.unlink()
        go.touch()
        assert proc.wait(timeout=HANG_S) == 0, (tmp_path / "a.log").read_text()
    finally:
        _kill(proc)
    ref = tmp_path / "ref.zarr"
    single = _wectune(tmp_path, *_sweep(ref))
    assert single.returncode == 0, single.stderr
    a, b = open_sweep(store), open_sweep(ref)
    assert sorted(a["record_key"].values.tolist()) == sorted(b["record_key"].values.tolist())
    assert a.sizes["record"] == 2 and set(a["record_status"].values) == {"ok"}
    labels = sorted(a["record"].values.tolist())
    for name in b.data_vars:
        if name in TIMING_METRICS or name == "record_stamp":
            continue
        x, y = a[name].sel(record=labels).values, b[name].sel(record=labels).values
        if x.dtype.kind == "f":
            np.testing.assert_array_equal(x, y, err_msg=name)   # same code, same inputs
        else:
            assert x.tolist() == y.tolist(), name
    assert _hidden(tmp_path) == []
