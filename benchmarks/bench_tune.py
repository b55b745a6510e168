"""Tuning campaign time: 48 Hebrides records × the default grid of 20 candidates.

The campaign (:func:`wectune.tuning.run_tuning`) runs every candidate under every controller
at 500 kN on the 24 training records (time split, half), then the paper's methods and the
chosen candidates on the 24 held-out records with the force and force+stroke optima. Timed:
the whole campaign into a fresh store, on a local Dask cluster of 2 workers (what
``wectune tune`` starts; cluster start-up included, as a user pays it) and, as the baseline,
serially in this process (``LocalExecutor(1)``, what a user without a cluster would run);
then a resumed campaign on the 2-worker store (everything already stored: the cost of
reading the groups back and selecting). Target: the 2-worker campaign within 5 minutes.

Usage::

    python benchmarks/bench_tune.py [--repeats R] [--records N]

Prints JSON; runs are interleaved R times and times are medians.
"""
from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

HEBRIDES = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "real-waves" / \
    "hebtools-datawell-hebrides-2005"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--records", type=int, default=48)
    args = parser.parse_args()

    from wectune.pipeline.executors import DaskExecutor, LocalExecutor
    from wectune.study.config import default_config
    from wectune.tuning import TuneSpec, default_candidates, run_tuning, split_records

    files = sorted(str(p) for p in HEBRIDES.glob("*.raw"))[: args.records]
    split = split_records(files, how="time", train_fraction=0.5)
    candidates = default_candidates()
    cfg = default_config()
    spec = TuneSpec(fmax_N=5e5)
    times: dict[str, list[float]] = {"dask_2_workers_s": [], "serial_s": [], "resumed_s": []}
    result = None
    for _ in range(args.repeats):
        for name, make in (("dask_2_workers_s", lambda: DaskExecutor(n_workers=2)),
                           ("serial_s", lambda: LocalExecutor(1))):
            with tempfile.TemporaryDirectory() as tmp:
                store = Path(tmp) / "tune.zarr"
                t0 = time.perf_counter()
                result = run_tuning(cfg, split, candidates, spec, store, executor=make())
                times[name].append(time.perf_counter() - t0)
                if name == "dask_2_workers_s":
                    t0 = time.perf_counter()
                    run_tuning(cfg, split, candidates, spec, store, executor=make())
                    times["resumed_s"].append(time.perf_counter() - t0)
    med = {k: statistics.median(v) for k, v in times.items()}
    runs = len(split.train) * len(candidates)
    print(json.dumps({
        "records": len(files), "candidates": len(candidates), "training_runs": runs,
        "controllers": list(spec.controllers), "repeats": args.repeats, "times_s": times,
        "median_s": med,
        "speedup_2_workers_over_serial": med["serial_s"] / med["dask_2_workers_s"],
        "within_5_min": med["dask_2_workers_s"] <= 300.0,
        "best_causal": result["best_causal"],
        "ratio_best_causal_to_offline_hht": result["ratio_best_causal_to_offline_hht"],
    }, indent=2))


if __name__ == "__main__":
    main()
