"""One writer per target: the lock file of :mod:`wectune.locking`.

Two real processes, synchronised on events (the lock file naming the other process's PID),
never on elapsed time.
"""
from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys

import pytest

from wectune import locking

HOLDER = """
import sys
from wectune import locking
lock = locking.acquire(sys.argv[1], "holder-test")
print("held", flush=True)
sys.stdin.read()
"""


def _start_holder(target):
    proc = subprocess.Popen([sys.executable, "-c", HOLDER, str(target)],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "held"   # the event: the child holds the lock
    return proc


def test_second_writer_refuses_naming_the_holder(tmp_path):
    target = tmp_path / "s.zarr"
    proc = _start_holder(target)
    try:
        path = locking.lock_path(target)
        holder = json.loads(path.read_text())
        assert (holder["pid"], holder["host"]) == (proc.pid, socket.gethostname())
        with pytest.raises(locking.LockHeld) as err:
            locking.acquire(target, "second")
        msg = str(err.value)
        assert f"pid {proc.pid} on {socket.gethostname()}" in msg and "holder-test" in msg
        assert str(path) in msg and "\n" not in msg
        # another spelling of the same target has the same lock
        cwd = os.getcwd()
        os.chdir(tmp_path)
        try:
            with pytest.raises(locking.LockHeld):
                locking.acquire("s.zarr", "second")
        finally:
            os.chdir(cwd)
    finally:
        proc.kill()
        proc.wait(timeout=30)


def test_a_killed_holders_lock_is_stale_and_taken_over(tmp_path):
    target = tmp_path / "out"
    proc = _start_holder(target)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    assert locking.lock_path(target).exists()      # left behind by the kill
    with locking.held(target, "next") as lock:
        assert lock.previous["pid"] == proc.pid    # whose stale lock it was
        assert json.loads(lock.path.read_text())["pid"] == os.getpid()
    assert not locking.lock_path(target).exists()  # released: removed


def test_a_lock_file_of_a_dead_pid_without_flock_is_taken_over(tmp_path):
    """A lock file that no process holds (written by hand, or its holder gone): taken."""
    target = tmp_path / "out"
    locking.lock_path(target).write_text(json.dumps(
        {"pid": 2 ** 22 + 12345, "host": socket.gethostname(), "command": "old"}))
    with locking.held(target, "next") as lock:
        assert lock.previous["command"] == "old"


def test_in_one_process_the_lock_is_exclusive_too(tmp_path):
    with locking.held(tmp_path / "t", "first") as lock:
        assert lock.covers(tmp_path / "t") and not lock.covers(tmp_path / "u")
        with pytest.raises(locking.LockHeld, match=f"pid {os.getpid()}"):
            locking.acquire(tmp_path / "t", "second")
    assert not lock.held and not lock.covers(tmp_path / "t")
    with locking.held(tmp_path / "t", "third"):
        pass


def test_without_flock_the_holders_pid_decides(tmp_path, monkeypatch):
    """A file system without flock: a lock of a live process here, or of another host, is
    respected; one of a process gone from this host is stale."""
    monkeypatch.setattr(locking, "_flock", lambda fd: None)
    target = tmp_path / "s.zarr"
    path = locking.lock_path(target)
    here = socket.gethostname()
    for holder, refused in [({"pid": os.getppid(), "host": here}, True),
                            ({"pid": 2 ** 22 + 12345, "host": "another-host"}, True),
                            ({"pid": 2 ** 22 + 12345, "host": here}, False)]:
        path.write_text(json.dumps({**holder, "command": "old"}))
        if refused:
            with pytest.raises(locking.LockHeld, match=f"pid {holder['pid']} on "
                                                       f"{holder['host']}"):
                locking.acquire(target, "new")
        else:
            with locking.held(target, "new") as lock:
                assert lock.previous["pid"] == holder["pid"]


def test_a_lock_file_that_cannot_be_created_is_a_user_error(tmp_path, monkeypatch):
    from wectune.errors import ConfigError

    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(locking.os, "open", refuse)
    with pytest.raises(ConfigError, match=r"cannot create its lock file .*Permission denied"):
        locking.acquire(tmp_path / "s.zarr", "wectune sweep", what="store s.zarr")
