"""Benchmark of the time-domain simulator (prints JSON).

A 30-minute sea at 1.28 Hz (the buoy's rate) is simulated at the default step (dt ≤ 0.1 s,
here 0.78125/8 s) by

(a) ``wectune.sim.simulate`` (exact FOH discretisation, compiled step loop), and
(b) the reference a user would write without wectune: ``scipy.integrate.solve_ivp`` (RK45)
    on the Cummins equation with the radiation convolution evaluated directly
    (:mod:`wectune.sim.reference`),

checks that they agree within 1 % in absorbed energy, and reports wectune's median time per
run (passive and reactive, constrained, with a time-varying estimate), the speed ratio, and
whether a fresh process loads the compiled kernel from numba's cache instead of compiling.
It also times one record's 16 runs (4 ω̂ series × 2 controllers × 2 limits, as a study runs
them) with the force and gains redone on every call, with them prepared once per record, and
in one batched pass (``simulate_many``, what the study runner uses).

Usage: ``python benchmarks/bench_sim.py [--record SPEC] [--repeats N]``. Without ``--record``
the sea is a fixed-seed JONSWAP realisation (Hs 2 m, ωp 0.8 rad/s) made here, so the figure
does not depend on any data file.
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time

import numpy as np
import xarray as xr

FS_HZ = 1.28
DURATION_S = 1800.0


def synthetic_force(db, seed: int = 7, hs: float = 2.0, wp: float = 0.8) -> xr.DataArray:
    """Excitation force of a JONSWAP sea (Hs ``hs`` m, ωp ``wp`` rad/s; default 2 m,
    0.8 rad/s), FFT synthesis at 1.28 Hz."""
    dt = 1.0 / FS_HZ
    n = int(round(DURATION_S * FS_HZ))
    omega = 2 * np.pi * np.fft.rfftfreq(n, dt)
    band = (omega > 0.2) & (omega < 3.5)
    gamma = 3.3
    w = omega[band]
    sigma = np.where(w <= wp, 0.07, 0.09)
    dens = (wp / w) ** 5 * np.exp(-1.25 * (wp / w) ** 4) * gamma ** np.exp(
        -((w - wp) ** 2) / (2 * sigma**2 * wp**2))
    dens *= (hs / 4) ** 2 / np.trapezoid(dens, w)
    spec = np.zeros(omega.size, dtype=complex)
    rng = np.random.default_rng(seed)
    spec[band] = (np.sqrt(2 * dens * omega[1]) * db.excitation_N_per_m(w)
                  * np.exp(1j * rng.uniform(0, 2 * np.pi, w.size)) * n / 2)
    t = dt * np.arange(n)
    return xr.DataArray(np.fft.irfft(spec, n), coords={"time": t}, dims="time")


def record_force(db, spec: str) -> xr.DataArray:
    from wectune.waves import excitation_force, load_record

    return excitation_force(load_record(spec), db)


def tracking_estimate(fe: xr.DataArray) -> np.ndarray:
    """A wandering frequency estimate on the force's grid (stands in for a tracker)."""
    t = fe["time"].values
    return 0.8 + 0.08 * np.sin(2 * np.pi * t / 173.0) + 0.03 * np.sin(2 * np.pi * t / 37.0)


def time_runs(fe, db, rss, controller, omega, repeats: int) -> tuple[float, dict]:
    """Median wall time of one run from the raw force and ω̂ (gains computed in the run)."""
    from wectune.control import pto_gains
    from wectune.sim import simulate

    simulate(fe, db, pto_gains(controller, omega, db), fmax_N=5e5, rss=rss)  # warm caches
    walls, res = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = simulate(fe, db, pto_gains(controller, omega, db), fmax_N=5e5, rss=rss)
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls), res.metrics


def record_combinations(fe, db, rss, repeats: int) -> dict:
    """Cost of one record's 16 runs (4 ω̂ series × 2 controllers × 2 limits), two ways.

    ``per_call``: each run passes the raw force to ``simulate`` with gains computed from ω̂
    for that run (the force is validated and upsampled, the gains computed, on every call).
    ``prepared``: the force is prepared once per record (``prepare_force``) and the gains
    once per (estimate, controller) (``pto_gains``), shared by both limits. ``batched``: as
    ``prepared``, in one ``simulate_many`` pass. The three must give identical metrics.
    """
    from wectune.control import pto_gains
    from wectune.sim import prepare_force, simulate, simulate_many

    t = fe["time"].values
    omegas = [tracking_estimate(fe),
              0.75 + 0.05 * np.sin(2 * np.pi * t / 61.0),
              0.85 + 0.1 * np.cos(2 * np.pi * t / 233.0),
              np.full(t.size, 0.8)]
    combos = [(w, c, k) for w in range(len(omegas)) for c in ("passive", "reactive")
              for k in (None, 5e5)]

    def per_call() -> list[dict]:
        return [simulate(fe, db, pto_gains(c, omegas[w], db), fmax_N=k, rss=rss).metrics
                for w, c, k in combos]

    def prepared() -> list[dict]:
        force = prepare_force(fe)
        out, gains = [], {}
        for w, c, k in combos:
            if (w, c) not in gains:
                gains[(w, c)] = pto_gains(c, omegas[w], db)
            out.append(simulate(force, db, gains[(w, c)], fmax_N=k, rss=rss).metrics)
        return out

    def batched() -> list[dict]:
        force = prepare_force(fe)
        gains = {(w, c): pto_gains(c, omegas[w], db) for w, c, _ in combos}
        runs = [(gains[(w, c)], k) for w, c, k in combos]
        return [r.metrics for r in simulate_many(force, db, runs, rss=rss)]

    def strip(ms):
        return [{k: v for k, v in m.items() if k not in ("elapsed_s", "model_setup_s")}
                for m in ms]

    # NaN-free metrics in these runs, so == compares every value exactly
    same = strip(per_call()) == strip(prepared()) == strip(batched())
    walls = {"per_call": [], "prepared": [], "batched": []}
    for _ in range(repeats):
        for name, fn in (("per_call", per_call), ("prepared", prepared),
                         ("batched", batched)):
            t0 = time.perf_counter()
            fn()
            walls[name].append(time.perf_counter() - t0)
    med = {k: statistics.median(v) for k, v in walls.items()}
    return {"n_runs": len(combos),
            "per_call_s_per_record": med["per_call"],
            "prepared_s_per_record": med["prepared"],
            "batched_s_per_record": med["batched"],
            "per_call_ms_per_run": 1e3 * med["per_call"] / len(combos),
            "prepared_ms_per_run": 1e3 * med["prepared"] / len(combos),
            "batched_ms_per_run": 1e3 * med["batched"] / len(combos),
            "speedup": med["per_call"] / med["prepared"],
            "batched_speedup_over_prepared": med["prepared"] / med["batched"],
            "identical_metrics": same,
            "target_ms_per_run_max": 2.5}


_CHILD = r"""
import json, time
t0 = time.perf_counter()
import wectune.sim.simulator as sim_mod
from wectune.sim import _kernel
sim_mod._ensure_compiled("run")
sim_mod._ensure_compiled("run_batch")
stats = _kernel.run.stats
print(json.dumps({"import_and_first_call_s": time.perf_counter() - t0,
                  "cache_hits": int(sum(stats.cache_hits.values())),
                  "cache_misses": int(sum(stats.cache_misses.values()))}))
"""


def fresh_process_load() -> dict:
    """Import + first kernel call in a new interpreter: a cache hit means no compilation."""
    out = subprocess.run([sys.executable, "-c", _CHILD], capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--record", default=None, help="record spec (default: synthetic)")
    parser.add_argument("--repeats", type=int, default=51)
    args = parser.parse_args(argv)

    from wectune.hydro import load_database, radiation_state_space
    from wectune.sim.reference import direct_convolution_run

    db = load_database()
    rss = radiation_state_space(db)
    fe = synthetic_force(db) if args.record is None else record_force(db, args.record)
    omega = tracking_estimate(fe)

    runs = {}
    for controller in ("passive", "reactive"):
        wall, metrics = time_runs(fe, db, rss, controller, omega, args.repeats)
        runs[controller] = {"median_wall_s": wall, "kernel_reported_elapsed_s":
                            metrics["elapsed_s"], "dt_s": metrics["dt_s"],
                            "n_steps": metrics["n_steps"],
                            "energy_absorbed_J": metrics["energy_absorbed_J"]}

    # Reference on the same grid and gains (taken from wectune's time series).
    from wectune.control import pto_gains
    from wectune.sim import simulate

    res = simulate(fe, db, pto_gains("passive", omega, db), fmax_N=5e5, rss=rss,
                   timeseries=True)
    ts = res.timeseries
    t0 = time.perf_counter()
    ref = direct_convolution_run(ts["excitation_force_N"].values, res.metrics["dt_s"], db,
                                 ts["damping_N_s_per_m"].values,
                                 ts["stiffness_N_per_m"].values, 5e5)
    ref_wall = time.perf_counter() - t0
    e_w, e_r = res.metrics["energy_absorbed_J"], ref["energy_absorbed_J"]
    rel = e_w / e_r - 1
    pc = runs["passive"]["median_wall_s"]
    report = {
        "benchmark": "sim",
        "input": args.record or "synthetic JONSWAP Hs 2 m, wp 0.8 rad/s, 30 min at 1.28 Hz",
        "duration_s": res.metrics["duration_s"],
        "dt_s": res.metrics["dt_s"],
        "radiation_order": rss.order,
        "wectune": runs,
        "wectune_time_per_30min_run_s": pc,
        "real_time_factor": res.metrics["duration_s"] / pc,
        "reference": {"method": "scipy solve_ivp RK45, direct convolution (40 s kernel)",
                      "wall_s": ref_wall, "n_rhs": ref["n_rhs"],
                      "energy_absorbed_J": e_r},
        "energy_rel_difference": rel,
        "agree_within_1pct": abs(rel) < 0.01,
        "speedup_vs_reference": ref_wall / pc,
        "targets": {"time_per_run_s_max": 5e-3, "speedup_min": 1000.0},
        "per_record_16_runs": record_combinations(fe, db, rss, max(5, args.repeats // 5)),
        "fresh_process": fresh_process_load(),
    }
    print(json.dumps(report, indent=2))
    ok = report["agree_within_1pct"] and report["per_record_16_runs"]["identical_metrics"]
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
