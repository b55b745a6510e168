"""Sweep throughput: records per second with 1 and 2 dask workers, parallel efficiency, the
projected time of a year of half-hourly records, and where the time of one record goes.

Baseline: the serial study runner (``run_records`` with ``jobs=1``, in this process) on the
same records. One record-run is one record × all combinations of the default configuration
(EKF, FLL, HHT, constant at ωe × passive, reactive × unconstrained, 500 kN = 16 simulations).

Usage::

    python benchmarks/bench_sweep.py [--records N] [--repeats R]

Prints JSON. Cluster start-up and a first warm-up pass over the records are timed apart from
the steady rate (a second pass into a fresh store), so imports and numba cache loads in fresh
worker processes are excluded from it but included in ``wall_s``. The serial baseline gets the
same warm-up pass.
"""
from __future__ import annotations

import argparse
import cProfile
import json
import pstats
import shutil
import statistics
import tempfile
import time
from pathlib import Path

HEBRIDES = (Path(__file__).resolve().parents[2] / "shared" / "data" / "real-waves"
            / "hebtools-datawell-hebrides-2005")
YEAR_RECORDS = 17_520


def _specs(cfg, n: int) -> list[str]:
    from wectune.study.study import resolve_records

    specs = resolve_records(cfg.with_records([str(HEBRIDES)]))
    return specs[:n]


def _serial(cfg, specs, db, rss) -> dict:
    from wectune.study.runner import RecordTask, run_records

    tasks = [RecordTask(spec=s, label=str(i), detail=False) for i, s in enumerate(specs)]
    run_records(tasks, cfg, db, rss, jobs=1, use_cache=False)  # a full warm-up pass
    t0 = time.perf_counter()
    run_records(tasks, cfg, db, rss, jobs=1, use_cache=False)
    wall = time.perf_counter() - t0
    return {"records": len(specs), "wall_s": wall, "records_per_s": len(specs) / wall}


def _sweep(cfg, specs, n_workers: int, **kw) -> dict:
    from distributed import Client, LocalCluster

    from wectune.study.sweep import run_sweep

    tmp = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    try:
        t0 = time.perf_counter()
        with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            startup = time.perf_counter() - t0
            # A full warm-up pass in a store of its own: a fresh worker process runs its
            # first records up to twice as slowly (imports, numba cache loads, allocator
            # warm-up), a one-off cost of seconds that a year of records does not see.
            t1 = time.perf_counter()
            run_sweep(cfg, tmp / "warm.zarr", specs, client=client, **kw)
            warm = time.perf_counter() - t1
            t1 = time.perf_counter()
            report = run_sweep(cfg, tmp / "s.zarr", specs, client=client, **kw)
            steady = time.perf_counter() - t1
        wall = time.perf_counter() - t0
        assert report.n_done == len(specs), report.as_dict()
        return {"workers": n_workers, "records": len(specs), "cluster_startup_s": startup,
                "warm_up_pass_s": warm, "steady_s": steady, "records_per_s": len(specs) / steady, "wall_s": wall}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _profile(cfg, specs, db, rss) -> dict:
    """Share of one record's time in each stage (cumulative, in this process)."""
    from wectune.study.runner import run_record
    from wectune.waves import load_record

    records = [load_record(s) for s in specs]
    run_record(records[0], cfg, db, rss)  # warm
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    for r in records:
        run_record(r, cfg, db, rss)
    prof.disable()
    total = time.perf_counter() - t0
    stats = pstats.Stats(prof)
    wanted = {"sea_state_statistics": "statistics", "excitation_force": "excitation force",
              "_estimate": "estimators (all)", "simulate": "simulations (all)",
              "_spectra": "stored spectra", "_record_dataset": "result dataset"}
    shares = {}
    for (file, line, name), row in stats.stats.items():  # type: ignore[attr-defined]
        if name in wanted and "wectune" in file:
            shares[wanted[name]] = shares.get(wanted[name], 0.0) + row[3]
    per_method = {}
    for e in cfg.estimators:
        from wectune.study.runner import _estimate
        from wectune.waves import excitation_force
        from wectune.waves.spectra import sea_state_statistics

        r = records[0]
        fe = excitation_force(r, db)
        st = sea_state_statistics(r, db)
        t = time.perf_counter()
        _estimate(e, fe, r.dt_s, st, cfg.mean_after_s)
        per_method[e.name] = time.perf_counter() - t
    t = time.perf_counter()
    for r in records:
        load_record(r.source)
    load = (time.perf_counter() - t) / len(records)
    return {"per_record_s": total / len(records),
            "stages_s_per_record": {k: v / len(records) for k, v in shares.items()},
            "estimator_s_one_record": per_method,
            "client_load_record_s": load}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--records", type=int, default=48)
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()

    from wectune.hydro import load_database, radiation_state_space
    from wectune.study.config import default_config

    cfg = default_config()
    specs = _specs(cfg, args.records)
    db = load_database(None)
    rss = radiation_state_space(db, rel_tol=cfg.radiation_rel_tol)
    serial = [_serial(cfg, specs, db, rss) for _ in range(args.repeats)]
    one = [_sweep(cfg, specs, 1) for _ in range(args.repeats)]
    two = [_sweep(cfg, specs, 2) for _ in range(args.repeats)]
    r_serial = statistics.median(s["records_per_s"] for s in serial)
    r1 = statistics.median(s["records_per_s"] for s in one)
    r2 = statistics.median(s["records_per_s"] for s in two)
    out = {
        "records": len(specs),
        "combinations_per_record": len(cfg.estimators) * len(cfg.controllers)
        * len(cfg.constraints),
        "serial_runner": serial,
        "sweep_1_worker": one,
        "sweep_2_workers": two,
        "records_per_s": {"serial": r_serial, "1_worker": r1, "2_workers": r2},
        "sweep_1_worker_vs_serial": r1 / r_serial,
        "parallel_efficiency_2_workers": r2 / (2 * r1),
        "records_per_s_per_core": r2 / 2,
        "target_records_per_s_per_core": 20.0,
        "projected_year_s": YEAR_RECORDS / r2,
        "projected_year_min": YEAR_RECORDS / r2 / 60,
        "profile": _profile(cfg, specs[:8], db, rss),
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
