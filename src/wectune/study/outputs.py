"""Run folders: a study's outputs appear complete or not at all, and never mix runs.

A run is written into a hidden staging folder beside its destination
(``.<name>.partial-<pid>``) and moved into place with one :func:`os.rename` when everything
is written. A crash or Ctrl-C leaves no destination folder (the staging folder is removed on
Ctrl-C; after a hard kill it stays hidden and is cleaned up by the next run once its process
is gone).

Re-running into a folder that already holds results never mixes them: by default the new run
goes to a new folder ``<out>-<YYYYmmdd-HHMMSS>`` beside it (the old results stay untouched);
with ``overwrite`` the old folder is replaced as a whole, after the new run is complete.
"""
from __future__ import annotations

import contextlib
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

from wectune.errors import ConfigError

#: The file that marks a folder as a complete wectune study run.
MARKER = "provenance.json"


@dataclass
class RunFolder:
    """Where a run is staged and where it ends up."""

    staging: Path
    final: Path
    replaced: Path | None = None   # an existing run that ``overwrite`` replaces
    note: str = ""


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def clean_stale_partials(parent: Path) -> list[Path]:
    """Remove staging folders left by runs whose process no longer exists."""
    removed = []
    if not parent.is_dir():
        return removed
    for path in parent.glob(".*.partial-*"):
        try:
            pid = int(path.name.rsplit("-", 1)[1])
        except ValueError:
            continue
        if pid != os.getpid() and not _pid_alive(pid):
            shutil.rmtree(path, ignore_errors=True)
            removed.append(path)
    return removed


def _is_empty(path: Path) -> bool:
    return path.is_dir() and not any(path.iterdir())


def plan_run_folder(out: str | os.PathLike, overwrite: bool = False) -> RunFolder:
    """Decide the final folder of a run and create its staging folder.

    Raises
    ------
    ConfigError
        ``out`` exists and is a file, or holds files that are not a wectune run and
        ``overwrite`` is given (wectune replaces only its own runs).
    """
    out = Path(out).absolute()
    parent = out.parent
    parent.mkdir(parents=True, exist_ok=True)
    clean_stale_partials(parent)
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
    return run.final


def abandon_run_folder(run: RunFolder) -> None:
    """Remove the staging folder of a run that did not finish."""
    with contextlib.suppress(FileNotFoundError):
        shutil.rmtree(run.staging)
