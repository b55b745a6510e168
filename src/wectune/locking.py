"""One writer per sweep store and per study output folder.

A writer holds an exclusive lock on a small file beside its target (``.<name>.wectune-lock``)
for the whole run: an advisory ``flock`` on the file, whose content names the holder (host,
PID, command, start time). A second writer finds the lock taken and refuses, naming the
holder. The operating system releases a ``flock`` when its holder dies, however it dies, so a
lock file left by a killed run is stale by construction and the next run takes it over (and
says whose it was). On a file system without ``flock`` the holder's PID is checked instead:
a lock of a process that no longer exists on this host is stale; one of another host is
respected.

Only the holder of a target's lock removes scratch files in it (a sweep store's interrupted
zarr writes, a study's staging folders): nothing of another running writer is deleted.
"""
from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import json
import os
import socket
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

from wectune.errors import ConfigError

try:  # POSIX
    import fcntl
except ImportError:  # pragma: no cover - Windows: PID-based locks only
    fcntl = None  # type: ignore[assignment]


class LockHeld(ConfigError):
    """The target is being written by another wectune process."""


def lock_path(target: str | os.PathLike) -> Path:
    """The lock file of ``target``: ``.<name>.wectune-lock`` in its (real) parent folder.

    The parent is resolved, so every spelling of a target (relative, through a symbolic link
    to its folder) has the same lock.
    """
    target = Path(target).expanduser()
    parent = Path(os.path.realpath(target.absolute().parent))
    return parent / f".{target.name}.wectune-lock"


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this host."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def describe(holder: dict) -> str:
    """``'wectune sweep' (pid 123 on host, since 2026-...)``."""
    what = holder.get("command") or "another wectune process"
    return (f"{what} (pid {holder.get('pid', '?')} on {holder.get('host', '?')}, "
            f"since {holder.get('started', '?')})")


@dataclass
class RunLock:
    """A held lock (see the module docstring); release with :meth:`release`."""

    target: Path
    path: Path
    holder: dict
    previous: dict | None = None    # the stale holder this lock took over, if any
    _fd: int | None = field(default=None, repr=False)

    @property
    def held(self) -> bool:
        return self._fd is not None

    def covers(self, target: str | os.PathLike) -> bool:
        """Whether this held lock is the lock of ``target``."""
        return self.held and lock_path(target) == self.path

    def release(self) -> None:
        fd, self._fd = self._fd, None
        if fd is None:
            return
        # Unlink while still holding: a process that opened the old file before the unlink
        # finds, once it has the flock, that the path is no longer its file, and retries.
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.path)
        with contextlib.suppress(OSError):
            if fcntl is not None:
                fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)

    def __enter__(self) -> "RunLock":
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def _read(fd: int) -> dict:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        data = os.read(fd, 65536)
        holder = json.loads(data.decode("utf-8")) if data else {}
    except (OSError, ValueError, UnicodeDecodeError):
        return {}
    return holder if isinstance(holder, dict) else {}


def _write(fd: int, holder: dict) -> None:
    data = json.dumps(holder, sort_keys=True).encode("utf-8")
    os.ftruncate(fd, 0)
    os.lseek(fd, 0, os.SEEK_SET)
    os.write(fd, data)
    os.fsync(fd)


def acquire(target: str | os.PathLike, command: str, *, what: str = "") -> RunLock:
    """Take the lock of ``target`` for this process, or refuse.

    Parameters
    ----------
    target : path
        The store or output folder to be written (it need not exist yet).
    command : str
        Who holds the lock, for the message of a refused writer (``"wectune sweep"``).
    what : str
        How the target is named in messages (default: its path).

    Raises
    ------
    LockHeld
        Another live process holds the lock; the message names it and the lock file.
    """
    target = Path(target)
    path = lock_path(target)
    name = what or str(target)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"{name}: cannot create its folder {path.parent} "
                          f"({exc.strerror or exc})") from None
    holder = {"host": socket.gethostname(), "pid": os.getpid(), "command": command,
              "target": str(target.absolute()),
              "started": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}
    for _ in range(100):
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o644)
        except OSError as exc:
            raise ConfigError(f"{name}: cannot create its lock file {path} "
                              f"({exc.strerror or exc}); the folder holding it must be "
                              "writable") from None
        try:
            locked = _flock(fd)
            if locked is False:
                other = _read(fd)
                extra = ""
                if other.get("host") == holder["host"] and isinstance(other.get("pid"), int) \
                        and not pid_alive(other["pid"]):
                    extra = " (that process is gone, but one it started still holds the lock)"
                raise LockHeld(f"{name}: being written by {describe(other)}{extra}; one "
                               f"writer at a time (lock file {path})")
            try:
                st = os.fstat(fd)
                now = os.stat(path)
            except FileNotFoundError:
                os.close(fd)
                continue   # released and unlinked meanwhile: try again
            if (st.st_ino, st.st_dev) != (now.st_ino, now.st_dev):
                os.close(fd)
                continue
            previous = _read(fd) or None
            if locked is None and previous is not None and _alive_elsewhere(previous, holder):
                raise LockHeld(f"{name}: being written by {describe(previous)}; one writer "
                               f"at a time (lock file {path})")
            _write(fd, holder)
        except BaseException:
            with contextlib.suppress(OSError):
                os.close(fd)
            raise
        return RunLock(target=target, path=path, holder=holder, previous=previous, _fd=fd)
    raise LockHeld(f"{name}: cannot take the lock file {path} (it keeps changing)")


def _flock(fd: int) -> bool | None:
    """True: locked; False: held by another; None: this file system has no flock."""
    if fcntl is None:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    except OSError as exc:
        if exc.errno in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL):
            return None
        raise
    return True


def _alive_elsewhere(previous: dict, me: dict) -> bool:
    """Without flock: is the recorded holder possibly alive (another host, or alive here)?"""
    pid = previous.get("pid")
    if previous.get("host") != me["host"]:
        return True
    return isinstance(pid, int) and pid != me["pid"] and pid_alive(pid)


@contextlib.contextmanager
def held(target: str | os.PathLike, command: str, *, what: str = "") -> Iterator[RunLock]:
    """:func:`acquire` as a context manager (released on exit, whatever happens)."""
    lock = acquire(target, command, what=what)
    try:
        yield lock
    finally:
        lock.release()
