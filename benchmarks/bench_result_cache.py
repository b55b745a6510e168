"""The study's per-record cache: plain-data entries (npz + JSON index, sha256-verified)
against the pickle files it replaced, for one record's outcome with and without the figures'
time series. Prints JSON: medians over repeated interleaved runs, in one process."""
from __future__ import annotations

import json
import pickle
import statistics
import tempfile
import time
from pathlib import Path

from wectune.pipeline.identity import configuration_key, result_key
from wectune.pipeline.tasks import RecordTask, ResultCache, execute
from wectune.study.config import default_config
from wectune.waves import load_record

REPEATS = 21


def main() -> None:
    cfg = default_config()
    ctx = cfg.context_spec.load()
    ckey = configuration_key(cfg.cases, ctx)
    out = {}
    for detail in (False, True):
        task = RecordTask(spec="builtin:S1", label="S1", detail=detail)
        outcome = execute(task, cfg.cases, ctx, configuration_key=ckey)
        key = result_key(load_record(task.spec).content_hash(), ckey, label="S1",
                         detail=detail)
        with tempfile.TemporaryDirectory() as tmp:
            cache = ResultCache(Path(tmp))
            pkl = Path(tmp) / "old.pkl"
            t = {"npz_store": [], "npz_load": [], "pickle_store": [], "pickle_load": []}
            for _ in range(REPEATS):
                t0 = time.perf_counter()
                cache.store(key, outcome)
                t1 = time.perf_counter()
                assert cache.load(key) is not None
                t2 = time.perf_counter()
                pkl.write_bytes(pickle.dumps(outcome, protocol=5))
                t3 = time.perf_counter()
                pickle.loads(pkl.read_bytes())
                t4 = time.perf_counter()
                t["npz_store"].append(t1 - t0)
                t["npz_load"].append(t2 - t1)
                t["pickle_store"].append(t3 - t2)
                t["pickle_load"].append(t4 - t3)
            size = sum(p.stat().st_size for p in Path(tmp).iterdir() if p.suffix != ".pkl")
            row = {k + "_ms": 1e3 * statistics.median(v) for k, v in t.items()}
            row["npz_bytes"] = size
            row["pickle_bytes"] = pkl.stat().st_size
            row["load_ratio_npz_over_pickle"] = row["npz_load_ms"] / row["pickle_load_ms"]
        out["with_detail" if detail else "numbers_only"] = row
    out["record_compute_s"] = outcome.elapsed_s
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
