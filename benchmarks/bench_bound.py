"""Benchmark of the constrained optimum (prints JSON).

(a) The target: a 30-minute 1.28 Hz record with |fp| ≤ 500 kN and |x| ≤ 2.5 m at the default
    discretisation (the database's band, 4 collocation points per sample), solved by
    wectune's FFT-operator ADMM (:mod:`wectune.bound.admm`) on one core; also force only.
(b) Side by side on a 5-minute window of the same force (where dense matrices are still
    tractable): the same ADMM, and the dense collocation QP (:mod:`wectune.bound.dense`)
    solved by Clarabel (interior point), OSQP (ADMM with a sparse factorisation) and SCS
    (ADMM on the homogeneous embedding), each at a relative tolerance of 1e-7. Their optimal
    powers are compared with Clarabel's and their times with the FFT ADMM's.

The ADMM runs are repeated interleaved and their medians reported; the dense solvers run
``--dense-repeats`` times each (default 1: they take tens of seconds). Threads are limited to
one before any import.

Usage: ``python benchmarks/bench_bound.py [--record SPEC] [--repeats N]
[--dense-repeats N] [--window-s S] [--skip-dense]``. Without ``--record`` the first Hebrides
record of ../shared is used when present, else a fixed-seed JONSWAP sea (Hs 3 m).
"""
from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "RAYON_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import xarray as xr  # noqa: E402

HEBRIDES = (Path(__file__).resolve().parents[1].parent / "shared" / "data" / "real-waves"
            / "hebtools-datawell-hebrides-2005" / "buoy}2005-07-01T00h00Z.raw")


def synthetic_force(db, seed: int = 7) -> xr.DataArray:
    """Excitation force of a JONSWAP sea (Hs 3 m, ωp 0.6 rad/s), FFT synthesis at 1.28 Hz."""
    from bench_sim import synthetic_force as jonswap_force

    return jonswap_force(db, seed, hs=3.0, wp=0.6)


def load_force(db, spec: str | None) -> tuple[xr.DataArray, str]:
    from wectune.hydro import OutOfGridWarning
    from wectune.waves import excitation_force, load_record

    if spec is None and HEBRIDES.is_file():
        spec = str(HEBRIDES)
    if spec is None:
        return synthetic_force(db), "synthetic JONSWAP Hs 3 m, wp 0.6 rad/s, 1.28 Hz, 30 min"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OutOfGridWarning)
        return excitation_force(load_record(spec), db), spec


def summary(ds) -> dict:
    keys = ("mean_power_W", "dual_bound_W", "duality_gap_rel", "residual_rel",
            "max_violation_rel", "iterations", "n_frequencies", "n_collocation")
    out = {k: ds[k].item() for k in keys}
    out["status"] = str(ds.status.values)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--record", default=None)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--dense-repeats", type=int, default=1)
    parser.add_argument("--window-s", type=float, default=300.0)
    parser.add_argument("--skip-dense", action="store_true")
    args = parser.parse_args()

    from wectune.bound import BoundConfig, constrained_optimum
    from wectune.hydro import load_database

    db = load_database()
    fe, source = load_force(db, args.record)
    n_win = int(round(args.window_s / float(fe.time[1] - fe.time[0])))
    fe_win = fe.isel(time=slice(0, n_win))
    cases = {
        "30min_force_stroke": (fe, BoundConfig(fmax_N=5e5, xmax_m=2.5)),
        "30min_force": (fe, BoundConfig(fmax_N=5e5)),
        "window_force_stroke": (fe_win, BoundConfig(fmax_N=5e5, xmax_m=2.5)),
    }
    constrained_optimum(fe_win, db, cases["window_force_stroke"][1])   # load compiled code
    times = {k: [] for k in cases}
    results = {}
    for _ in range(args.repeats):
        for key, (f, cfg) in cases.items():
            ds = constrained_optimum(f, db, cfg)
            times[key].append(float(ds.solve_s))
            results[key] = summary(ds)
    out = {"source": source, "repeats": args.repeats,
           "window_s": n_win * float(fe.time[1] - fe.time[0])}
    for key in cases:
        out[key] = {**results[key], "solve_s_median": statistics.median(times[key]),
                    "solve_s_all": times[key]}
    out["target_30min_force_stroke_le_2s"] = out["30min_force_stroke"]["solve_s_median"] <= 2.0

    if not args.skip_dense:
        from wectune.bound.dense import SOLVERS, dense_qp, solve_dense

        qp = dense_qp(fe_win, db, cases["window_force_stroke"][1])
        dense = {"rows": int(qp.A.shape[0]), "variables": int(qp.A.shape[1])}
        admm_p = out["window_force_stroke"]["mean_power_W"]
        admm_t = out["window_force_stroke"]["solve_s_median"]
        for solver in SOLVERS:
            runs = []
            for _ in range(args.dense_repeats):
                try:
                    runs.append(solve_dense(qp, solver))
                except Exception as exc:  # a solver missing or failing is a figure too
                    runs.append({"status": f"error: {exc}", "solve_s": float("nan"),
                                 "mean_power_W": float("nan"), "iterations": 0})
            t = statistics.median(r["solve_s"] for r in runs)
            dense[solver] = {"status": runs[-1]["status"],
                             "iterations": runs[-1]["iterations"],
                             "mean_power_W": runs[-1]["mean_power_W"], "solve_s": t,
                             "time_ratio_vs_fft_admm": t / admm_t}
        ref = dense["clarabel"]["mean_power_W"]
        for solver in SOLVERS:
            dense[solver]["rel_diff_vs_clarabel"] = dense[solver]["mean_power_W"] / ref - 1
        dense["fft_admm_rel_diff_vs_clarabel"] = admm_p / ref - 1
        out["dense_window_comparison"] = dense
    json.dump(out, sys.stdout, indent=2, default=float)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
