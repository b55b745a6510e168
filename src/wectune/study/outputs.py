"""Run folders: a study's outputs appear complete or not at all, and never mix runs.

A run is written into a hidden staging folder beside its destination
(``.<name>.partial-<pid>``, marked as wectune's by a file naming its host and process) and
moved into place with one :func:`os.rename` when everything is written. A crash or Ctrl-C
leaves no destination folder (the staging folder is removed on Ctrl-C; after a hard kill it
stays hidden and is cleaned up by the next run into the same ``--out``).

One run at a time per ``--out``: the study holds the lock of ``out``
(:mod:`wectune.locking`) from planning to commit, and only the lock's holder cleans up, and
only folders proven to be wectune's (a staging marker of a process gone from this host, a
replaced run holding its :data:`MARKER`) whose names belong to that ``out``.

Re-running into a folder that already holds results never mixes them: by default the new run
goes to a new folder ``<out>-<YYYYmmdd-HHMMSS>`` beside it (the old results stay untouched);
with ``overwrite`` the old folder is replaced as a whole, after the new run is complete: it is
renamed to ``.<name>.replaced-<pid>``, the new run renamed into place, and the old removed. A
run killed between the two renames leaves no ``out``: the next run into it puts the old run
back (and says so); one killed before the removal leaves the old run hidden, and the next
run removes it (and says so).
"""
from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import socket
import time
from dataclasses import dataclass
from pathlib import Path

from wectune.errors import ConfigError

#: The file that marks a folder as a complete wectune study run.
MARKER = "provenance.json"
#: The file that marks a staging folder as wectune's (host and PID of its run).
STAGING_MARKER = ".wectune-staging"


@dataclass
class RunFolder:
    """Where a run is staged and where it ends up."""

    staging: Path
    final: Path
    replaced: Path | None = None   # an existing run that ``overwrite`` replaces
    note: str = ""


def _pid_alive(pid: int) -> bool:
    from wectune.locking import pid_alive

    return pid_alive(pid)


def _owned_names(out: Path) -> re.Pattern:
    """Names of the hidden folders of runs into ``out``: its staging folders (of ``out`` or
    of a new ``out-<stamp>[-n]`` beside it) and a replaced run."""
    name = re.escape(out.name)
    return re.compile(rf"\.{name}(-\d{{8}}-\d{{6}}(-\d+)?)?\.(partial|replaced)-(\d+)")


def _stale_staging(path: Path) -> bool:
    """A staging folder of wectune's whose process is gone from this host."""
    try:
        marker = json.loads((path / STAGING_MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return False
    if not isinstance(marker, dict) or marker.get("host") != socket.gethostname():
        return False
    pid = marker.get("pid")
    return isinstance(pid, int) and pid != os.getpid() and not _pid_alive(pid)


def recover(out: Path, lock) -> list[str]:
    """Clean up after runs into ``out`` that were killed; returns what was done (notes).

    Only with ``out``'s lock held (else nothing is done): stale staging folders of ``out``
    are removed; a run hidden by an interrupted ``--overwrite`` is put back when ``out`` is
    missing, removed when ``out`` holds the run that replaced it.
    """
    notes: list[str] = []
    parent = out.parent
    if lock is None or not lock.covers(out) or not parent.is_dir():
        return notes
    pattern = _owned_names(out)
    for path in sorted(parent.iterdir()):
        m = pattern.fullmatch(path.name)
        if m is None or not path.is_dir() or path.is_symlink():
            continue
        if m.group(3) == "partial":
            if _stale_staging(path):
                shutil.rmtree(path, ignore_errors=True)
                notes.append(f"removed {path.name}, the staging folder of an interrupted run")
            continue
        # a replaced run: only of ``out`` itself, holding a complete run, its process gone
        if m.group(1) or not (path / MARKER).is_file() or int(m.group(4)) == os.getpid() \
                or _pid_alive(int(m.group(4))):
            continue
        if not out.exists():
            os.rename(path, out)
            notes.append(f"an earlier --overwrite into {out} was interrupted between its "
                         f"renames: restored the previous run from {path.name}")
        elif (out / MARKER).is_file():
            shutil.rmtree(path, ignore_errors=True)
            notes.append(f"removed {path.name}, the previous run that an interrupted "
                         f"--overwrite had already replaced in {out}")
    return notes


def _is_empty(path: Path) -> bool:
    return path.is_dir() and not any(path.iterdir())


def plan_run_folder(out: str | os.PathLike, overwrite: bool = False,
                    lock=None) -> RunFolder:
    """Decide the final folder of a run and create its staging folder.

    ``lock``, the held lock of ``out`` (:func:`wectune.locking.acquire`), lets this run clean
    up after killed runs into ``out`` first (:func:`recover`; what it did is in the note).

    Raises
    ------
    ConfigError
        ``out`` exists and is a file, or holds files that are not a wectune run and
        ``overwrite`` is given (wectune replaces only its own runs).
    """
    out = Path(out).absolute()
    parent = out.parent
    parent.mkdir(parents=True, exist_ok=True)
    notes = recover(out, lock)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a folder")
    final, replaced, note = out, None, ""
    if out.is_dir() and not _is_empty(out):
        is_run = (out / MARKER).is_file()
        if overwrite:
            if not is_run:
                raise ConfigError(f"--out {out}: holds files that are not a wectune study run; "
                                  "refusing to replace it (choose another --out)")
            replaced = out
            note = f"replaces the previous run in {out}"
        else:
            stamp = time.strftime("%Y%m%d-%H%M%S")
            final = out.with_name(f"{out.name}-{stamp}")
            n = 2
            while final.exists():
                final = out.with_name(f"{out.name}-{stamp}-{n}")
                n += 1
            note = (f"{out} already holds results; this run is written to {final} "
                    "(use --overwrite to replace them)")
    staging = parent / f".{final.name}.partial-{os.getpid()}"
    if staging.exists():
        shutil.rmtree(staging)
    staging.mkdir()
    (staging / STAGING_MARKER).write_text(
        json.dumps({"host": socket.gethostname(), "pid": os.getpid(), "final": str(final)}),
        encoding="utf-8")
    note = "; ".join(notes + ([note] if note else []))
    return RunFolder(staging=staging, final=final, replaced=replaced, note=note)


def commit_run_folder(run: RunFolder) -> Path:
    """Move the complete staging folder into place (replacing the old run if asked)."""
    if run.replaced is not None:
        trash = run.replaced.with_name(f".{run.replaced.name}.replaced-{os.getpid()}")
        os.rename(run.replaced, trash)
        try:
            os.rename(run.staging, run.final)
        except BaseException:
            os.rename(trash, run.replaced)
            raise
        shutil.rmtree(trash, ignore_errors=True)
    else:
        os.rename(run.staging, run.final)
    # After the rename: a kill before it leaves a staging folder still marked (cleaned up by
    # the next run), a kill after it a hidden marker in the run (never anything removed).
    with contextlib.suppress(FileNotFoundError):
        (run.final / STAGING_MARKER).unlink()
    return run.final


def abandon_run_folder(run: RunFolder) -> None:
    """Remove the staging folder of a run that did not finish."""
    with contextlib.suppress(FileNotFoundError):
        shutil.rmtree(run.staging)
