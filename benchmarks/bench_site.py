"""``wectune site`` on a year of half-hourly records (17,520), target ≤ 10 s.

The store is synthetic, written through the store's own write API
(:meth:`wectune.study.sweep_store.SweepStore.append`, commits of 2048 records as a sweep
makes them) without running simulations: every record has the per-record dataset's full
layout for the default combinations (4 estimators × 2 controllers × 2 constraints: every
metric of :func:`wectune.pipeline.schema.run_metrics`, the estimate statistics, the sea-state
statistics, the wave and force spectra on the 400-point grid, the identity variables), with
seeded random values; start times every 30 min through 2024.

Timed, interleaved, ``--repeats`` times, each a fresh process (``python -m wectune``, as a
user runs it):

- ``wectune site STORE --json`` (the assessment);
- ``wectune site STORE --json --out DIR`` (with the heat maps and the HTML page);
- baseline: what a user would otherwise write: ``open_sweep(STORE)`` (the whole group) and
  pandas (``pd.cut`` of Hm0 and Te, ``groupby(...).mean()`` of the power per combination).

Also: the time to write the store (per commit of 2048 records), and its size.

Usage::

    python benchmarks/bench_site.py [--records 17520] [--repeats 3] [--keep DIR]

Prints JSON.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ESTIMATORS = ["EKF", "FLL", "HHT", "const-we"]
CONTROLLERS = ["passive", "reactive"]
CONSTRAINTS = ["unconstrained", "500kN"]
DIMS = ("estimator", "controller", "constraint")
COMMIT = 2048


def _outcomes(start: int, stop: int, seed: int = 0):
    from wectune.pipeline.outcome import RecordOutcome
    from wectune.pipeline.schema import (ESTIMATE_STATS, SEA_STATE_STATS,
                                         SPECTRUM_OMEGA_RAD_S, run_metrics)

    shape = (len(ESTIMATORS), len(CONTROLLERS), len(CONSTRAINTS))
    metrics = run_metrics()
    static = {"estimator": (("estimator",), np.array(ESTIMATORS, dtype=object), {}),
              "controller": (("controller",), np.array(CONTROLLERS, dtype=object), {}),
              "constraint": (("constraint",), np.array(CONSTRAINTS, dtype=object), {}),
              "fmax_N": (("constraint",), np.array([np.nan, 5e5]), {"units": "N"}),
              "omega": (("omega",), SPECTRUM_OMEGA_RAD_S, {"units": "rad/s"})}
    t0 = np.datetime64("2024-01-01T00:00:00", "s")
    out = []
    for i in range(start, stop):
        rng = np.random.default_rng([seed, i])
        hs = float(rng.gamma(4.0, 0.5))
        te = float(rng.uniform(4.0, 13.0))
        variables = {}
        for name, (units, _) in metrics.items():
            if name in ("status", "controller"):
                continue
            variables[name] = (DIMS, rng.random(shape) * 1e5, {"units": units})
        variables["status"] = (DIMS, np.full(shape, "ok", dtype=object), {})
        for name, (units, _) in ESTIMATE_STATS.items():
            variables[name] = (("estimator",), rng.random(len(ESTIMATORS)), {"units": units})
        variables["n_clamped_estimate"] = (("estimator",), np.zeros(len(ESTIMATORS), np.int64),
                                           {"units": "1"})
        for name, (units, _) in SEA_STATE_STATS.items():
            variables[name] = ((), np.float64(rng.random()), {"units": units})
        variables["Hs_m"] = ((), np.float64(hs), {"units": "m"})
        variables["omega_e"] = ((), np.float64(2 * math.pi / te), {"units": "rad/s"})
        variables["wave_power_W_per_m"] = ((), np.float64(490.0 * hs * hs * te),
                                           {"units": "W/m"})
        for name in ("wave_spectrum", "force_spectrum"):
            variables[name] = (("omega",), rng.random(SPECTRUM_OMEGA_RAD_S.size), {})
        start_time = str(t0 + np.timedelta64(1800 * i, "s"))
        info = {"record_key": f"{seed:02d}{i:062d}", "record_status": "ok",
                "record_reason": "", "record_source": f"/data/buoy/{start_time}.raw",
                "record_label": start_time, "record_station": "synthetic",
                "record_start_time": start_time,
                "record_quality": json.dumps([{"kind": "spike", "n": int(rng.integers(5))}]),
                "record_fs_hz": 1.28, "record_n_samples": 2304.0,
                "record_duration_s": 1800.0, "record_mean_after_s": 60.0}
        out.append(RecordOutcome(key=info["record_key"], status="ok",
                                 stamp=info["record_source"], info=info,
                                 variables=variables, static=static))
    return out


def build_store(path: Path, n: int) -> dict:
    from wectune import locking
    from wectune.study.sweep_store import SweepStore

    commits = []
    with locking.held(path, "bench_site") as lock:
        store = SweepStore(path, lock=lock)
        grp = store.group("be" * 32, {"config": "{}", "parameters": "{}"})
        for start in range(0, n, COMMIT):
            batch = _outcomes(start, min(n, start + COMMIT))
            t = time.perf_counter()
            store.append({grp: batch})
            commits.append(time.perf_counter() - t)
    size = sum(f.stat().st_size for f in path.rglob("*") if f.is_file())
    return {"commits": len(commits), "commit_s_median": statistics.median(commits),
            "commit_s_max": max(commits), "store_MB": size / 1e6}


BASELINE = """
import sys, time
import numpy as np, pandas as pd
from wectune.study.sweep import open_sweep
t = time.perf_counter()
ds = open_sweep(sys.argv[1])
df = pd.DataFrame({"hm0": ds["Hs_m"].values, "te": 2 * np.pi / ds["omega_e"].values})
hb = pd.cut(df["hm0"], np.arange(0, df["hm0"].max() + 0.5, 0.5), right=False)
tb = pd.cut(df["te"], np.arange(0, df["te"].max() + 1.0, 1.0), right=False)
out = {}
for e in ds["estimator"].values:
    for c in ds["controller"].values:
        for k in ds["constraint"].values:
            p = ds["mean_power_W"].sel(estimator=e, controller=c, constraint=k).values
            out[(e, c, k)] = pd.Series(p).groupby([hb, tb], observed=True).mean()
print(len(out))
"""


def _timed(args: list[str]) -> float:
    t = time.perf_counter()
    proc = subprocess.run(args, capture_output=True, text=True)
    elapsed = time.perf_counter() - t
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(args)} failed: {proc.stderr}")
    return elapsed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--records", type=int, default=17_520)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--keep", type=Path, default=None, help="build the store here and keep it")
    a = ap.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="bench_site_")) if a.keep is None else a.keep
    folder.mkdir(parents=True, exist_ok=True)
    store = folder / "year.zarr"
    t = time.perf_counter()
    built = build_store(store, a.records) if not store.exists() else {"reused": True}
    built["build_s"] = time.perf_counter() - t
    py = sys.executable
    runs = {"site_json": [], "site_json_out": [], "baseline_open_sweep_pandas": []}
    for r in range(a.repeats):
        runs["site_json"].append(_timed([py, "-m", "wectune", "site", str(store), "--json"]))
        out = folder / f"site{r}"
        runs["site_json_out"].append(_timed([py, "-m", "wectune", "site", str(store), "--json",
                                             "--out", str(out)]))
        runs["baseline_open_sweep_pandas"].append(_timed([py, "-c", BASELINE, str(store)]))
    med = {k: statistics.median(v) for k, v in runs.items()}
    result = {"records": a.records, "repeats": a.repeats, "store": built,
              "runs_s": runs, "median_s": med,
              "ratio_baseline_over_site_json": med["baseline_open_sweep_pandas"] / med["site_json"],
              "target_s": 10.0, "meets_target": med["site_json"] <= 10.0,
              "load_average": os.getloadavg()}
    print(json.dumps(result, indent=2))
    if a.keep is None:
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
