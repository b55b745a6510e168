"""Cost of the constraint-aware PTO laws per update and of the HHT's mode-mixing mitigation per
30-minute record. Prints JSON (medians of interleaved repeats, one process).

Per update: the compiled law (``wectune.control._laws``; what the closed loop calls at every
controller sample) over 10⁵ random updates (ω̂, amplitude, limits binding in about every
second update), against the paper's reactive gains computed the same way (interpolation of A
and B, the formula) — the baseline of an update that ignores the limits; and the open-loop
``pto_gains`` of a whole 30-minute record (2304 updates at 1.28 Hz) per update, law against
paper. Per record: the offline HHT with each sift on a Hebrides record, and the online HHT
(5-minute window, an update every sample) with the plain and the masked sift.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
from numba import njit

from wectune.control import _laws, pto_gains
from wectune.control.pto import _tables
from wectune.sim._closed_loop_kernel import CTRL_REACTIVE, CTRL_REACTIVE_OPT, gains

REPEAT = 15


@njit(cache=True)
def _loop(code, w, amp, fmax, xmax, grid, added_mass, damping, mass, stiffness, out):
    acc = 0.0
    for k in range(w.size):
        bp, sp, bd = gains(code, w[k], grid, added_mass, damping, mass, stiffness, amp[k],
                           fmax[k], xmax)
        acc += bp + 1e-9 * sp + bd
    out[0] = acc


def per_update(db) -> dict:
    t = _tables(db)
    rng = np.random.default_rng(0)
    n = 100_000
    w = rng.uniform(0.4, 1.6, n)
    amp = rng.uniform(1e4, 1.5e6, n)
    fmax = rng.uniform(1e5, 1e6, n)
    out = np.zeros(1)
    args = (t.grid, t.added_mass_kg, t.damping_N_s_per_m, t.mass_kg, t.stiffness_N_per_m, out)
    for code in (CTRL_REACTIVE, CTRL_REACTIVE_OPT):
        _loop(code, w[:10], amp[:10], fmax[:10], 4.0, *args)
    times = {"reactive": [], "reactive-opt": [], "passive-opt": []}
    bind = np.zeros(n, dtype=np.int64)
    bp = np.empty(n)
    sp = np.empty(n)
    from wectune.control.pto import _impedance_parts

    b, x = _impedance_parts(w, db)
    sp_rc = w * w * (db.mass_kg + np.asarray(db.added_mass_kg(w))) - \
        db.hydrostatic_stiffness_N_per_m
    for _ in range(REPEAT):
        for name, code in (("reactive", CTRL_REACTIVE), ("reactive-opt", CTRL_REACTIVE_OPT)):
            t0 = time.perf_counter()
            _loop(code, w, amp, fmax, 4.0, *args)
            times[name].append((time.perf_counter() - t0) / n)
        t0 = time.perf_counter()
        _laws.passive_optimum_many(w, b, x, np.hypot(b, x), amp, 5e5, 4.0, bp, bind)
        times["passive-opt"].append((time.perf_counter() - t0) / n)
    _laws.reactive_optimum_many(w, b, x, sp_rc, amp, 5e5, 4.0, bp, sp, bind)
    binding = float(np.count_nonzero(bind)) / n
    med = {k: float(np.median(v)) * 1e6 for k, v in times.items()}
    return {"compiled_us_per_update": med,
            "law_over_paper": med["reactive-opt"] / med["reactive"],
            "fraction_binding": binding,
            "note": "passive-opt: the law alone on precomputed B, X; reactive(-opt): "
                    "interpolation + law, as in the closed loop"}


def record_gains(db) -> dict:
    rng = np.random.default_rng(1)
    n = 2304
    w = rng.uniform(0.4, 1.6, n)
    amp = rng.uniform(1e4, 1.5e6, n)
    pto_gains("reactive-opt", w, db, amplitude_N=amp, fmax_N=5e5)
    times = {"reactive": [], "reactive-opt": [], "passive-opt": []}
    for _ in range(REPEAT):
        for c in times:
            t0 = time.perf_counter()
            pto_gains(c, w, db, amplitude_N=amp, fmax_N=5e5)
            times[c].append((time.perf_counter() - t0) / n)
    med = {k: float(np.median(v)) * 1e6 for k, v in times.items()}
    return {"pto_gains_us_per_update_30min_record": med}


def hht_costs(db) -> dict:
    import logging

    logging.disable(logging.CRITICAL)
    folder = (Path(__file__).resolve().parents[2] / "shared" / "data" / "real-waves"
              / "hebtools-datawell-hebrides-2005")
    files = sorted(folder.glob("*.raw")) if folder.is_dir() else []
    if not files:
        return {"skipped": "no Hebrides records"}
    import wectune.waves as waves
    from wectune.estimators import make_estimator

    fe = waves.excitation_force(waves.load_record(str(files[5])), db)
    variants = {"plain (compiled)": ("hht", {}), "mask (compiled)": ("hht", {"sift": "mask"}),
                "mask (emd)": ("hht", {"sift": "mask", "library": "emd"}),
                "ensemble, 8 (emd)": ("hht", {"sift": "ensemble"}),
                "ceemdan, 8 (emd)": ("hht", {"sift": "ceemdan"}),
                "online plain": ("hht-online", {}),
                "online mask": ("hht-online", {"sift": "mask"})}
    for m, p in variants.values():
        make_estimator(m, **p).estimate(fe)
    times = {k: [] for k in variants}
    for _ in range(5):
        for k, (m, p) in variants.items():
            t0 = time.perf_counter()
            make_estimator(m, **p).estimate(fe)
            times[k].append(time.perf_counter() - t0)
    return {"s_per_30min_record": {k: float(np.median(v)) for k, v in times.items()},
            "record": files[5].name, "n_samples": int(fe.size)}


def main() -> None:
    from wectune.hydro import load_database

    db = load_database()
    out = {"per_update": per_update(db), "open_loop": record_gains(db),
           "hht": hht_costs(db)}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
