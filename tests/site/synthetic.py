"""Synthetic sweep stores with known answers, written through the store's own API."""
from __future__ import annotations

import math

import numpy as np

from wectune.pipeline.outcome import RecordOutcome
from wectune.study.sweep_store import SweepStore

ESTIMATORS = ["EKF", "FLL"]
CONTROLLERS = ["passive", "reactive"]
CONSTRAINTS = ["unconstrained", "500kN"]
SHAPE = (len(ESTIMATORS), len(CONTROLLERS), len(CONSTRAINTS))
DIMS = ("estimator", "controller", "constraint")
STATIC = {"estimator": (("estimator",), np.array(ESTIMATORS, dtype=object), {}),
          "controller": (("controller",), np.array(CONTROLLERS, dtype=object), {}),
          "constraint": (("constraint",), np.array(CONSTRAINTS, dtype=object), {}),
          "fmax_N": (("constraint",), np.array([np.nan, 5e5]), {"units": "N"})}


def record(i: int, *, hs_m: float, te_s: float, start: str = "", duration_s: float = 1800.0,
           diverged: tuple | None = None, seed: int = 0) -> RecordOutcome:
    """Record ``i``: Hs ``hs_m``, Te ``te_s`` (stored as omega_e = 2π/Te), J = 0.49 Hs² Te
    (deep-water rule of thumb, kW/m), powers drawn from a seeded generator."""
    rng = np.random.default_rng([seed, i])
    power = 1e4 * hs_m ** 2 * rng.uniform(0.5, 1.5, SHAPE)
    status = np.full(SHAPE, "ok", dtype=object)
    if diverged is not None:
        status[diverged] = "diverged"
    variables = {
        "mean_power_W": (DIMS, power, {"units": "W"}),
        "max_force_N": (DIMS, 1e5 * hs_m * rng.uniform(1, 2, SHAPE), {"units": "N"}),
        "max_power_W": (DIMS, 5 * power * rng.uniform(1, 2, SHAPE), {"units": "W"}),
        "status": (DIMS, status, {}),
        "Hs_m": ((), np.float64(hs_m), {"units": "m"}),
        "omega_e": ((), np.float64(2 * math.pi / te_s), {"units": "rad/s"}),
        "wave_power_W_per_m": ((), np.float64(490.0 * hs_m ** 2 * te_s), {"units": "W/m"}),
    }
    info = {"record_key": f"k{seed}-{i:06d}", "record_status": "ok", "record_reason": "",
            "record_source": f"synthetic:{i}", "record_label": f"r{i:06d}",
            "record_station": "synthetic", "record_start_time": start,
            "record_quality": "[]", "record_fs_hz": 1.28, "record_n_samples": 2304.0,
            "record_duration_s": duration_s, "record_mean_after_s": 60.0}
    return RecordOutcome(key=info["record_key"], status="ok", info=info, variables=variables,
                         static=STATIC)


def write_store(path, outcomes, *, config_hash: str = "5e" * 32, parameters: str = "{}",
                flush: int = 2048, lock=None) -> SweepStore:
    store = SweepStore(path, lock=lock)
    grp = store.group(config_hash, {"config": "{}", "parameters": parameters})
    for i in range(0, len(outcomes), flush):
        grp.append(outcomes[i:i + flush])
    return store
