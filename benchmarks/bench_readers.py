"""Readers on the 26-hour Spotter log (spot1945_0026_FLT.CSV.gz: 218 556 samples at 2.5 Hz).

Timed in one process, interleaved, medians of ``--repeats`` runs (default 7):

* ``read_series``: decompress, parse, place the samples on the grid (no quality control);
* ``split_blocks``: that plus quality control of every 30-minute block on the contiguous
  data (the records a study or a sweep loads);
* ``list_records``: that plus each block's Welch spectrum and Hm0 (``wectune records``);
* baseline: ``pandas.read_csv`` of the same gzip file (parse only, the step a user would
  otherwise start from, with no grid, flags or quality control); ratios are wectune /
  pandas.

Usage: ``python benchmarks/bench_readers.py [--repeats N] [--file PATH]``. Prints JSON;
target: ``split_blocks`` ≤ 2 s.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
SPOTTER = (ROOT.parent / "shared" / "data" / "real-waves" / "sofar-spotter-pnnl"
           / "spot1945_0026_FLT.CSV.gz")
TARGET_S = 2.0


def main() -> dict:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--file", default=str(SPOTTER))
    args = parser.parse_args()
    import pandas as pd

    from wectune.waves.readers import list_records, read_series, split_blocks

    path = Path(args.file)
    cases = {
        "read_series": lambda: read_series(path),
        "split_blocks": lambda: split_blocks(path),
        "list_records": lambda: list_records(path),
        "pandas_read_csv": lambda: pd.read_csv(
            path, skiprows=1, names=["millis", "t_s", "x_mm", "y_mm", "z_mm", "flag"]),
    }
    for fn in cases.values():  # warm imports and caches
        fn()
    times = {k: [] for k in cases}
    for _ in range(args.repeats):
        for name, fn in cases.items():
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
    med = {k: statistics.median(v) for k, v in times.items()}
    blocks = split_blocks(path)
    return {
        "file": str(path), "repeats": args.repeats,
        "n_samples": read_series(path).n_read,
        "n_blocks": len(blocks), "n_usable": sum(not isinstance(b, Exception) for b in blocks),
        "median_s": med, "min_s": {k: min(v) for k, v in times.items()},
        "ratio_to_pandas": {k: med[k] / med["pandas_read_csv"] for k in med},
        "target_s": TARGET_S, "split_blocks_within_target": med["split_blocks"] <= TARGET_S,
    }


if __name__ == "__main__":
    json.dump(main(), sys.stdout, indent=2)
    sys.stdout.write("\n")
