"""Sweep throughput: records per second with 1 and 2 dask workers, parallel efficiency, the
projected time of a year of half-hourly records, and where the CPU time of a record goes.

Baseline: the serial study runner (``LocalExecutor(1)``, in this process) on the
48 Hebrides records. One record-run is one record × all combinations of the default
configuration (EKF, FLL, HHT, constant at ωe × passive, reactive × unconstrained, 500 kN =
16 simulations).

A year is 17,520 records, far more than the 48 real ones, and a sweep's fixed costs (group
creation, the last commit, the tail where one worker is idle) must not be spread over too few
records. The sweeps therefore run ``--copies`` versions of each Hebrides record: copy k has its
elevation scaled by 1 + k·10⁻⁶ (k = 0 is the record itself), a different record to the store
(another content hash) that costs exactly the same to compute.

Usage::

    python benchmarks/bench_sweep.py [--copies C] [--repeats R] [--records-per-task 4,1]

Prints JSON. Each sweep runs on the cluster ``wectune sweep`` starts itself
(:func:`wectune.pipeline.executors.dask_client`, i.e. its worker settings), with ``run_sweep``'s
defaults (window, commit interval) and the records per dask task given. Every timed sweep gets
a fresh cluster (start-up timed apart), a warm-up pass over the 48 originals into a store of
its own (fresh processes load numba caches and imports), then the timed sweep of 48 × C
records into a fresh store; the run's fixed costs (database hash, group creation, the last
commit, the tail where one worker idles) are inside the timed sweep, as they are in a real
one. CPU time per record of the client process (scheduler, client, store writer) and of the
worker processes comes from psutil. Serial, 1-worker and 2-worker runs are interleaved, R
times; rates are medians.
"""
from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import os
import shutil
import statistics
import tempfile
import time
from pathlib import Path

HEBRIDES = (Path(__file__).resolve().parents[2] / "shared" / "data" / "real-waves"
            / "hebtools-datawell-hebrides-2005")
YEAR_RECORDS = 17_520
#: Separator of a copy's spec: ``<file>@copy=<k>``.
COPY_TAG = "@copy="


def load_copy(spec: str):
    """Load ``<file>@copy=<k>``: the record with its elevation scaled by 1 + k·1e-6."""
    from wectune.waves import load_record

    path, _, k = spec.partition(COPY_TAG)
    record = load_record(path)
    if not k or int(k) == 0:
        return record
    return dataclasses.replace(record, elevation_m=record.elevation_m * (1 + int(k) * 1e-6),
                               source=spec)


def _originals(cfg) -> list[str]:
    from wectune.study.study import resolve_records

    return resolve_records(cfg.with_records([str(HEBRIDES)]))


def _serial(cfg, specs) -> dict:
    from wectune.pipeline.executors import Job, LocalExecutor
    from wectune.pipeline.tasks import RecordTask

    jobs = [Job(RecordTask(spec=s, label=str(i)), cfg.cases, cfg.context_spec, "")
            for i, s in enumerate(specs)]
    executor = LocalExecutor(1)

    def ok(job, outcome):
        assert outcome.ok, outcome.reason

    executor.run(jobs, ok)  # a full warm-up pass
    t0 = time.perf_counter()
    executor.run(jobs, ok)
    wall = time.perf_counter() - t0
    return {"records": len(specs), "wall_s": wall, "records_per_s": len(specs) / wall,
            "ms_per_record": 1e3 * wall / len(specs)}


def _cpu_s(proc) -> float:
    t = proc.cpu_times()
    return t.user + t.system


def _sweep(cfg, originals: list[str], copies: int, n_workers: int,
           records_per_task: int) -> dict:
    """One timed sweep of 48 × copies records on a fresh cluster (start-up and warm-up apart)."""
    import psutil

    from wectune.pipeline.executors import DaskExecutor, dask_client
    from wectune.pipeline.tasks import execute
    from wectune.study.sweep import run_sweep

    specs = [f"{s}{COPY_TAG}{k}" for k in range(copies) for s in originals]
    tmp = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    me = psutil.Process()
    task_fn = functools.partial(execute, load=load_copy)
    try:
        t0 = time.perf_counter()
        with dask_client(None, n_workers) as client:
            startup = time.perf_counter() - t0
            workers = [psutil.Process(pid) for pid in client.run(os.getpid).values()]
            executor = DaskExecutor(client=client, records_per_task=records_per_task,
                                    task_fn=task_fn)
            t1 = time.perf_counter()
            run_sweep(cfg, tmp / "warm.zarr", originals, executor=executor, load_fn=load_copy)
            warm = time.perf_counter() - t1
            c0, w0 = _cpu_s(me), [_cpu_s(w) for w in workers]
            t1 = time.perf_counter()
            report = run_sweep(cfg, tmp / "s.zarr", specs, executor=executor,
                               load_fn=load_copy)
            wall = time.perf_counter() - t1
            c1, w1 = _cpu_s(me), [_cpu_s(w) for w in workers]
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    assert report.n_done == len(specs) and report.n_failed == 0, report.as_dict()
    n = len(specs)
    return {"workers": n_workers, "records_per_task": records_per_task, "records": n,
            "cluster_startup_s": startup, "warm_up_pass_s": warm, "wall_s": wall,
            "records_per_s": n / wall,
            "client_cpu_ms_per_record": 1e3 * (c1 - c0) / n,
            "worker_cpu_ms_per_record": 1e3 * sum(b - a for a, b in zip(w0, w1)) / n,
            "load_average_1min": os.getloadavg()[0]}


def _median(runs: list[dict]) -> dict:
    return {k: statistics.median(r[k] for r in runs) for k in
            ("records_per_s", "client_cpu_ms_per_record", "worker_cpu_ms_per_record")}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--copies", type=int, default=20,
                        help="versions of each of the 48 records per sweep (default 20)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--records-per-task", default="4,1",
                        help="comma-separated records per dask task to measure (default 4,1)")
    args = parser.parse_args()

    from wectune.study.config import default_config

    cfg = default_config()
    originals = _originals(cfg)
    bundles = [int(b) for b in args.records_per_task.split(",")]
    serial, sweeps = [], {(b, n): [] for b in bundles for n in (1, 2)}
    # Interleaved (serial, then each bundle size with 1 and 2 workers, repeated): the machine's
    # speed drifts by ±15 % over minutes, and interleaving lets every figure see the same drift.
    for _ in range(args.repeats):
        serial.append(_serial(cfg, originals))
        for b in bundles:
            for n in (1, 2):
                sweeps[(b, n)].append(_sweep(cfg, originals, args.copies, n, b))
    r_serial = statistics.median(s["records_per_s"] for s in serial)
    out: dict = {"records_per_sweep": len(originals) * args.copies,
                 "combinations_per_record": len(cfg.estimators) * len(cfg.controllers)
                 * len(cfg.constraints),
                 "cores": os.cpu_count(),
                 "serial_runner": {"runs": serial, "records_per_s": r_serial}}
    for b in bundles:
        one = _median(sweeps[(b, 1)])
        two = _median(sweeps[(b, 2)])
        out[f"records_per_task_{b}"] = {
            "1_worker": {"median": one, "runs": sweeps[(b, 1)]},
            "2_workers": {"median": two, "runs": sweeps[(b, 2)]},
            "sweep_1_worker_vs_serial": one["records_per_s"] / r_serial,
            "parallel_efficiency_2_workers": two["records_per_s"] / (2 * one["records_per_s"]),
            "records_per_s_per_core": two["records_per_s"] / 2,
            "projected_year_min": YEAR_RECORDS / two["records_per_s"] / 60,
        }
    out["targets"] = {"records_per_s_per_core": 20.0, "parallel_efficiency_2_workers": 0.85,
                      "projected_year_min": 8.0}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
