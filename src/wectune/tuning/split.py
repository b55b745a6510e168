"""Training and held-out records of a tuning campaign.

Three ways to split, each deterministic:

- ``time`` (default): records in order of their start time; the first ``train_fraction``
  train, the rest are held out. This is the deployment question — tune on the past, judge on
  what came after — and keeps neighbouring (correlated) half-hours mostly on one side.
- ``file``: each source file goes wholly to one side by a hash of its name, so no two blocks
  of one file are split across the sides; the training share is close to ``train_fraction``
  (exact only on average).
- an explicit list of held-out records (``--test``): every other record trains.

The held-out records are never run under a training candidate (the campaign runs each side
in its own groups), and a record given on both sides is refused.
"""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from wectune.errors import ConfigError

#: Ways to split records (see the module docstring).
SPLITS = ("time", "file")


@dataclass(frozen=True)
class RecordSplit:
    """Training and held-out record specs.

    Attributes
    ----------
    train, test : tuple of str
        Record specs of each side, in the order they run.
    how : str
        ``"time"``, ``"file"`` or ``"list"``.
    train_fraction : float or None
        The requested training share (None for an explicit list).
    """

    train: tuple[str, ...]
    test: tuple[str, ...]
    how: str
    train_fraction: float | None = None

    def as_dict(self) -> dict:
        return {"how": self.how, "train_fraction": self.train_fraction,
                "n_train": len(self.train), "n_test": len(self.test),
                "train": list(self.train), "test": list(self.test)}


def _file_of(spec: str) -> str:
    return spec.split("#", 1)[0]


def _start_times(specs: list[str]) -> dict[str, np.datetime64 | None]:
    """Start time of each spec: each file's blocks listed once (no record read twice);
    a spec the listing does not name (a builtin, other options) is loaded."""
    from pathlib import Path

    from wectune.waves import load_record
    from wectune.waves.readers import block_specs

    listed: dict[str, str | None] = {}
    for file in dict.fromkeys(_file_of(s) for s in specs):
        if Path(file).is_file():
            listed.update(block_specs(file))
    out = {}
    for spec in specs:
        if spec in listed and listed[spec] is not None:
            out[spec] = np.datetime64(listed[spec])
        else:
            out[spec] = load_record(spec).start_time
    return out


def _check_sides(train: list[str], test: list[str]) -> None:
    if not train:
        raise ConfigError("tune: no training records (the split leaves every record held out)")
    if not test:
        raise ConfigError("tune: no held-out records (the split leaves every record for "
                          "training)")
    both = sorted(set(train) & set(test))
    if both:
        raise ConfigError(f"tune: record {both[0]} is both a training and a held-out record")


def split_records(specs: list[str], *, how: str = "time", train_fraction: float = 0.5,
                  test: list[str] | None = None,
                  start_time: Callable[[str], np.datetime64 | None] | None = None
                  ) -> RecordSplit:
    """Split record specs into training and held-out records.

    Parameters
    ----------
    specs : list of str
        Every record of the campaign (files already split into blocks).
    how : {"time", "file"}
        The split rule (module docstring); ignored when ``test`` is given.
    train_fraction : float
        Share of the records that train, in (0, 1).
    test : list of str, optional
        Explicit held-out records (specs as in ``specs``, or files whose blocks are all held
        out); every other record trains.
    start_time : callable, optional
        ``spec -> numpy.datetime64 or None`` for the time split (default: read the record).

    Raises
    ------
    ConfigError
        A bad fraction or rule, a held-out record that is not among ``specs``, a record without
        a start time under the time split, or a side left empty.
    """
    specs = list(dict.fromkeys(specs))
    if test is not None:
        wanted = set(test)
        held = [s for s in specs if s in wanted or _file_of(s) in wanted]
        unknown = sorted(wanted - set(held) - {_file_of(s) for s in held})
        if unknown:
            raise ConfigError(f"--test: {unknown[0]} is not one of the campaign's records")
        train = [s for s in specs if s not in set(held)]
        _check_sides(train, held)
        return RecordSplit(tuple(train), tuple(held), "list")
    if not (isinstance(train_fraction, (int, float)) and math.isfinite(train_fraction)
            and 0 < train_fraction < 1):
        raise ConfigError(f"--train-fraction must be between 0 and 1 (exclusive), got "
                          f"{train_fraction!r}")
    if how == "time":
        if start_time is None:
            start_time = _start_times(specs).get
        times = []
        for spec in specs:
            t = start_time(spec)
            if t is None or np.isnat(np.datetime64(t)):
                raise ConfigError(f"--split time: record {spec} has no start time; use "
                                  "--split file or --test")
            times.append(np.datetime64(t, "ns"))
        order = sorted(range(len(specs)), key=lambda i: (times[i], specs[i]))
        n_train = min(max(1, round(train_fraction * len(specs))), len(specs) - 1) \
            if len(specs) > 1 else 1
        train = [specs[i] for i in order[:n_train]]
        held = [specs[i] for i in order[n_train:]]
    elif how == "file":
        def side(spec: str) -> float:
            digest = hashlib.sha256(_file_of(spec).encode()).digest()
            return int.from_bytes(digest[:8], "big") / 2 ** 64
        train = [s for s in specs if side(s) < train_fraction]
        held = [s for s in specs if side(s) >= train_fraction]
    else:
        raise ConfigError(f"--split must be one of {', '.join(SPLITS)}, got {how!r}")
    _check_sides(train, held)
    return RecordSplit(tuple(train), tuple(held), how, float(train_fraction))
