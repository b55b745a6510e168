"""The body's context: loaded once per process, its state-space fit kept on disk."""
from __future__ import annotations

import numpy as np
import pytest

from wectune.hydro import load_database, radiation_state_space
from wectune.pipeline.context import fitted_state_space, load_context


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("WECTUNE_CACHE_DIR", str(tmp_path))
    return tmp_path / "statespace"


def _same(a, b):
    for name in ("A", "B", "C"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert (a.order, a.fit_error, a.dt_s, a.duration_s) == \
        (b.order, b.fit_error, b.dt_s, b.duration_s)


def test_cached_fit_is_the_fit_bit_for_bit(cache):
    db = load_database()
    fresh = radiation_state_space(db, rel_tol=0.01)
    first = fitted_state_space(db, 0.01)
    files = list(cache.glob("*.npz"))
    assert len(files) == 1
    again = fitted_state_space(db, 0.01)
    _same(fresh, first)
    _same(fresh, again)
    fitted_state_space(db, 0.002)  # another tolerance: another entry
    assert len(list(cache.glob("*.npz"))) == 2


def test_a_damaged_cache_file_is_fitted_again(cache):
    db = load_database()
    fitted_state_space(db, 0.01)
    (path,) = cache.glob("*.npz")
    path.write_bytes(b"not an npz file")
    _same(radiation_state_space(db, rel_tol=0.01), fitted_state_space(db, 0.01))


def test_context_is_built_once_per_process():
    a = load_context(None)
    assert load_context("shipped") is a
    assert a.characteristic_width_m == 2 * a.db.radius_m
    assert load_context(None, radiation_rel_tol=0.002) is not a
