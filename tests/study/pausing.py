"""Run a wectune command that pauses at one chosen call until the test lets it go.

    python tests/study/pausing.py FLAG GO TARGET WHEN MATCH -- wectune-args...

``TARGET`` is ``module:attr[.attr]`` (e.g. ``wectune.study.sweep_store:SweepStore.append``),
``WHEN`` is ``before`` or ``after`` the call, ``MATCH`` a text that ``repr`` of the call's
arguments must contain (``""``: any call). At the first matching call the process writes its
PID to ``FLAG`` and waits until ``GO`` exists: the test acts on a known state of the command
(the event), never on how long the command takes. A signal ends the wait as it would end the
call (Ctrl-C raises KeyboardInterrupt there).
"""
from __future__ import annotations

import functools
import importlib
import os
import sys
import time
from pathlib import Path


def _patch(flag: Path, go: Path, target: str, when: str, match: str) -> None:
    module_name, _, attr_path = target.partition(":")
    owner = importlib.import_module(module_name)
    *parents, name = attr_path.split(".")
    for part in parents:
        owner = getattr(owner, part)
    original = getattr(owner, name)
    state = {"paused": False}

    def pause() -> None:
        state["paused"] = True
        tmp = flag.with_name(flag.name + ".tmp")
        tmp.write_text(str(os.getpid()))
        os.replace(tmp, flag)
        while not go.exists():
            time.sleep(0.02)

    @functools.wraps(original)
    def wrapper(*args, **kwargs):
        hit = not state["paused"] and (not match or match in repr(args) + repr(kwargs))
        if hit and when == "before":
            pause()
        result = original(*args, **kwargs)
        if hit and when == "after":
            pause()
        return result

    setattr(owner, name, wrapper)


def main(argv: list[str]) -> int:
    flag, go, target, when, match, sep, *rest = argv
    assert sep == "--" and when in ("before", "after")
    _patch(Path(flag), Path(go), target, when, match)
    from wectune.cli import main as wectune_main

    return wectune_main(rest)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
