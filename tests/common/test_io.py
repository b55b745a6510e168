"""Atomic output: complete files or none, with the user's usual permissions."""
from __future__ import annotations

import os
import stat

import pytest

from wectune.io import atomic_path, write_text_atomic


def test_written_file_has_the_umask_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        write_text_atomic(tmp_path / "a.txt", "hello")
    finally:
        os.umask(old)
    mode = stat.S_IMODE((tmp_path / "a.txt").stat().st_mode)
    assert mode == 0o644
    assert (tmp_path / "a.txt").read_text() == "hello"


def test_failure_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "results.nc"
    target.write_text("old")
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(target) as tmp:
            tmp.write_text("half-writ")
            raise KeyboardInterrupt
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.nc"]
