"""Benchmark of the default study, end to end, in fresh processes (prints JSON).

``wectune study`` (the main job, ``make study``) on the shipped default — two-wave case and
S1–S6 × {EKF, FLL, HHT, constant at ωe} × {PC, RC} × {unconstrained, 500 kN}, figures and
report included — is timed as a user runs it, in a new process each time:

- cold: empty numba cache and empty per-record cache (first run on a fresh machine);
- warm: numba's compiled code cached, per-record results not cached (a changed
  configuration, or ``--no-cache``);
- warm + results cached: both caches kept (re-running the same study);
- warm, one process (``--jobs 1``): the baseline for the two-process speed-up.

Peak memory is the largest sum of the resident set sizes of the study process and its worker
processes, sampled every 20 ms. Medians over ``--repeats`` runs (cold runs use a new cache
folder each time).

``--baseline-src DIR`` also times the warm study of another source tree (e.g. an earlier
commit's ``src/``), interleaved with this one's, and reports the ratio baseline / this.

Usage: ``python benchmarks/bench_study.py [--repeats N] [--baseline-src DIR]``.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil


def _tree_rss(proc: psutil.Process) -> int:
    total = 0
    for p in [proc] + proc.children(recursive=True):
        try:
            total += p.memory_info().rss
        except psutil.Error:
            pass
    return total


def run_once(out: Path, numba_cache: Path, result_cache: Path, jobs: int | None,
             src: Path | None = None) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(numba_cache),
               WECTUNE_CACHE_DIR=str(result_cache))
    if src is not None:
        env["PYTHONPATH"] = str(src)
    cmd = [sys.executable, "-m", "wectune", "study", "--out", str(out), "--no-progress",
           "--json"]
    if jobs is not None:
        cmd += ["--jobs", str(jobs)]
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    ps = psutil.Process(proc.pid)
    peak = 0
    while proc.poll() is None:
        try:
            peak = max(peak, _tree_rss(ps))
        except psutil.Error:
            pass
        time.sleep(0.02)
    wall = time.perf_counter() - start
    stdout, stderr = proc.communicate()
    if proc.returncode != 0:
        raise SystemExit(f"study failed ({proc.returncode}): {stderr.decode()[-2000:]}")
    summary = json.loads(stdout)
    return {"wall_s": wall, "peak_rss_MB": peak / 2**20,
            "study_elapsed_s": summary["elapsed_s"], "stderr": stderr.decode().strip()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--baseline-src", type=Path, default=None)
    args = parser.parse_args()
    if args.baseline_src is not None:
        compare(args.repeats, args.baseline_src)
        return
    runs: dict[str, list[dict]] = {"cold": [], "warm": [], "warm_results_cached": [],
                                   "warm_one_process": []}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        warm_numba = tmp / "numba-warm"
        for i in range(args.repeats):
            runs["cold"].append(run_once(tmp / f"cold{i}", tmp / f"numba-cold{i}",
                                         tmp / f"res-cold{i}", None))
        run_once(tmp / "prime", warm_numba, tmp / "res-prime", None)  # fills the numba cache
        kept = tmp / "res-kept"
        run_once(tmp / "prime2", warm_numba, kept, None)  # fills the result cache
        for i in range(args.repeats):
            runs["warm"].append(run_once(tmp / f"warm{i}", warm_numba, tmp / f"res-w{i}", None))
            runs["warm_results_cached"].append(run_once(tmp / f"cached{i}", warm_numba, kept,
                                                        None))
            runs["warm_one_process"].append(run_once(tmp / f"one{i}", warm_numba,
                                                     tmp / f"res-o{i}", 1))
    out = {"repeats": args.repeats, "cores": os.cpu_count()}
    for key, items in runs.items():
        out[key] = {
            "wall_s_median": statistics.median(r["wall_s"] for r in items),
            "wall_s_all": [round(r["wall_s"], 2) for r in items],
            "peak_rss_MB_max": max(r["peak_rss_MB"] for r in items),
            "study_elapsed_s_median": statistics.median(r["study_elapsed_s"] for r in items),
            "stderr_lines": sorted({line for r in items for line in r["stderr"].splitlines()}),
        }
    out["two_process_speedup_warm"] = (out["warm_one_process"]["wall_s_median"]
                                       / out["warm"]["wall_s_median"])
    out["targets"] = {"cold_wall_s": 20.0, "warm_wall_s": 8.0, "peak_rss_MB": 1536.0}
    print(json.dumps(out, indent=2))


def compare(repeats: int, baseline: Path) -> None:
    """Warm study of this tree and of ``baseline``, interleaved (same machine load)."""
    trees = {"this": Path(__file__).resolve().parents[1] / "src", "baseline": baseline}
    walls: dict[str, list[float]] = {t: [] for t in trees}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for tree, src in trees.items():  # fill each tree's numba cache
            run_once(tmp / f"prime-{tree}", tmp / f"numba-{tree}", tmp / f"res-p-{tree}",
                     None, src)
        for i in range(repeats):
            for tree, src in trees.items():
                walls[tree].append(run_once(tmp / f"{tree}{i}", tmp / f"numba-{tree}",
                                            tmp / f"res-{tree}{i}", None, src)["wall_s"])
    out = {t: {"warm_wall_s_median": statistics.median(w),
               "warm_wall_s_all": [round(x, 2) for x in w]} for t, w in walls.items()}
    out["baseline_over_this"] = (out["baseline"]["warm_wall_s_median"]
                                 / out["this"]["warm_wall_s_median"])
    out["load_average_1min"] = os.getloadavg()[0]
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
