"""The study's per-record cache holds plain data only: nothing read from it can run code.

- a cached result is the stored one, and a fresh computation (timings aside), bit for bit (numbers, labels, units, the figures' series);
- a pickle planted under any name an entry could have (the old ``<key>.pkl``, ``<key>.npz``,
  a blob whose name is its own sha256 behind a well-formed index) is never unpickled: the
  payload, which would create a file, does not run and the record is computed again;
- an entry whose bytes do not hash to the name its index gives, or whose index names another
  key, is a miss.
"""
from __future__ import annotations

import hashlib
import json
import os
import pickle

import pytest
import xarray as xr

from wectune.pipeline.identity import configuration_key, result_key
from wectune.pipeline.schema import TIMING_METRICS
from wectune.pipeline.tasks import ResultCache, RecordTask, execute
from wectune.study.config import default_config
from wectune.waves import load_record


class _Payload:
    """Unpickling this creates ``path`` (the proof that code ran)."""

    def __init__(self, path: str) -> None:
        self.path = path

    def __reduce__(self):
        return (os.system, (f"touch {self.path}",))


@pytest.fixture(scope="module")
def setup():
    cfg = default_config()
    ctx = cfg.context_spec.load()
    ckey = configuration_key(cfg.cases, ctx)
    task = RecordTask(spec="builtin:S4", label="S4", detail=True)
    record = load_record(task.spec)
    key = result_key(record.content_hash(), ckey, label="S4", detail=True)
    fresh = execute(task, cfg.cases, ctx, configuration_key=ckey)
    assert fresh.ok, fresh.reason
    return cfg, ctx, ckey, task, key, fresh


def _assert_same(a, b):
    assert (a.key, a.status, a.reason, a.stamp) == (b.key, b.status, b.reason, b.stamp)
    assert a.info.keys() == b.info.keys()
    for k in a.info:
        assert type(a.info[k]) is type(b.info[k]) and (a.info[k] == b.info[k]
                                                       or a.info[k] != a.info[k]), k
    # identical: same values bit for bit (NaN where NaN), dtypes, dims, attributes
    xr.testing.assert_identical(a.to_dataset(), b.to_dataset())
    for name, (dims, values, attrs) in a.variables.items():
        assert b.variables[name][1].dtype == values.dtype, name
    xr.testing.assert_identical(a.detail, b.detail)


def test_cached_result_is_the_fresh_one_bit_for_bit(tmp_path, setup):
    cfg, ctx, ckey, task, key, fresh = setup
    cache = ResultCache(tmp_path)
    first = execute(task, cfg.cases, ctx, configuration_key=ckey, cache=cache)
    assert not first.cached
    assert sorted(p.suffix for p in tmp_path.iterdir()) == [".json", ".npz"]
    assert not list(tmp_path.glob("*.pkl"))
    hit = execute(task, cfg.cases, ctx, configuration_key=ckey, cache=cache)
    assert hit.cached
    _assert_same(first, hit)  # what was stored comes back bit for bit
    # and equals a fresh computation bit for bit, but for the timings of the machine
    timing = set(TIMING_METRICS)
    xr.testing.assert_identical(fresh.to_dataset().drop_vars(timing, errors="ignore"),
                                hit.to_dataset().drop_vars(timing, errors="ignore"))
    xr.testing.assert_identical(fresh.detail, hit.detail)


def test_planted_pickles_are_never_executed(tmp_path, setup):
    cfg, ctx, ckey, task, key, fresh = setup
    proof = tmp_path / "code-ran"
    folder = tmp_path / "cache"
    folder.mkdir()
    evil = pickle.dumps(_Payload(str(proof)))
    # every name an entry could have, and a blob whose name is its own content hash
    (folder / f"{key}.pkl").write_bytes(evil)
    (folder / f"{key}.npz").write_bytes(evil)
    digest = hashlib.sha256(evil).hexdigest()
    (folder / f"{digest}.npz").write_bytes(evil)
    (folder / f"{key}.json").write_text(json.dumps({"format": ResultCache.FORMAT, "key": key,
                                                    "blob": digest}))
    cache = ResultCache(folder)
    assert cache.load(key) is None
    got = execute(task, cfg.cases, ctx, configuration_key=ckey, cache=cache)
    assert not proof.exists(), "a pickle from the cache folder was executed"
    assert got.ok and not got.cached
    # the recomputed result replaced the planted index and is used from then on
    again = execute(task, cfg.cases, ctx, configuration_key=ckey, cache=cache)
    assert again.cached
    _assert_same(got, again)
    assert not proof.exists()


def test_entry_not_matching_its_key_or_hash_is_a_miss(tmp_path, setup):
    cfg, ctx, ckey, task, key, fresh = setup
    cache = ResultCache(tmp_path)
    cache.store(key, fresh)
    assert cache.load(key) is not None
    index = json.loads((tmp_path / f"{key}.json").read_text())
    blob = tmp_path / f"{index['blob']}.npz"
    good = blob.read_bytes()

    # one byte changed: the blob no longer hashes to its name
    blob.write_bytes(good[:-1] + bytes([good[-1] ^ 1]))
    assert cache.load(key) is None
    blob.write_bytes(good)
    assert cache.load(key) is not None

    # an index copied under another key (the manifest still names the first)
    other = "0" * 64
    (tmp_path / f"{other}.json").write_text(json.dumps({**index, "key": other}))
    assert cache.load(other) is None
    (tmp_path / f"{other}.json").write_text(json.dumps(index))
    assert cache.load(other) is None
