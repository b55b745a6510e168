"""Energy penalty of the observed (causal) closed loop against the known-force setting, on
every 30-minute Hebrides Waverider record in ../shared.

For each record, estimator (EKF, FLL, online HHT) and controller (passive and reactive, both
with Fmax = 500 kN):

* known: the estimator on the true excitation force, the gains applied open loop by the
  simulator (what a study computes today; bit-identical to the closed loop with the oracle);
* oracle, delayed: the closed loop fed the true force with the observer's one-step gain delay
  and the local interpolation (isolates what timing and interpolation cost);
* observed: the closed loop with the default observer (harmonic, 16 components, 1.28 Hz, no
  noise, perfect model), and with 1 cm / 1 cm/s sensor noise.

Penalty = 1 − E_observed / E_known (positive: the observed loop absorbs less). Prints JSON with
per-record values and the mean, median, min and max; nothing is tuned.
"""
from __future__ import annotations

import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

warnings.simplefilter("ignore")


def main(max_records: int | None = None) -> dict:
    import wectune.waves as waves
    from wectune.control import pto_gains
    from wectune.estimators import make_estimator
    from wectune.hydro import load_database, radiation_state_space
    from wectune.observer import ObserverConfig
    from wectune.sim import simulate
    from wectune.sim.closed_loop import simulate_closed_loop

    db = load_database()
    rss = radiation_state_space(db)
    folder = (Path(__file__).resolve().parents[2] / "shared" / "data" / "real-waves"
              / "hebtools-datawell-hebrides-2005")
    files = sorted(folder.glob("*.raw"))[:max_records]
    noisy = ObserverConfig(x_noise_std_m=0.01, v_noise_std_m=0.01, seed=0)
    rows = []
    start = time.perf_counter()
    for path in files:
        rec = waves.load_record(str(path))
        fe = waves.excitation_force(rec, db)
        for method in ("ekf", "fll", "hht-online"):
            w = make_estimator(method).estimate(fe)["omega_rad_s"].values
            for ctrl in ("passive", "reactive"):
                known = simulate(fe, db, schedule=pto_gains(ctrl, w, db), fmax_N=5e5,
                                 rss=rss).metrics
                orc = simulate_closed_loop(fe, db, rss, method, ctrl, 5e5, oracle=True,
                                           gain_delay_steps=1).metrics
                obs_run = simulate_closed_loop(fe, db, rss, method, ctrl, 5e5)
                obs = obs_run.metrics
                obn = simulate_closed_loop(fe, db, rss, method, ctrl, 5e5, noisy).metrics
                e = known["energy_absorbed_J"]
                rows.append({"record": path.name, "estimator": method, "controller": ctrl,
                             "known_mean_power_W": known["mean_power_W"],
                             "penalty_oracle_delayed": 1 - orc["energy_absorbed_J"] / e,
                             "penalty_observed": 1 - obs["energy_absorbed_J"] / e,
                             "penalty_observed_noise_1cm": 1 - obn["energy_absorbed_J"] / e,
                             "observer_gof": obs["observer_goodness_of_fit"],
                             "observer_gof_noise_1cm": obn["observer_goodness_of_fit"],
                             "omega_mean_known": float(np.mean(w)),
                             "omega_mean_observed": float(np.mean(obs_run.omega_hat_rad_s))})
    summary = {}
    for method in ("ekf", "fll", "hht-online"):
        for ctrl in ("passive", "reactive"):
            sel = [r for r in rows if r["estimator"] == method and r["controller"] == ctrl]
            s = {}
            for key in ("penalty_oracle_delayed", "penalty_observed",
                        "penalty_observed_noise_1cm", "observer_gof", "observer_gof_noise_1cm"):
                v = np.array([r[key] for r in sel])
                s[key] = {"mean": float(v.mean()), "median": float(np.median(v)),
                          "min": float(v.min()), "max": float(v.max())}
            kp = np.array([r["known_mean_power_W"] for r in sel])
            s["known_mean_power_kW_mean"] = float(kp.mean() / 1e3)
            summary[f"{method}/{ctrl}"] = s
    return {"n_records": len(files), "fmax_N": 5e5, "elapsed_s": time.perf_counter() - start,
            "summary": summary, "rows": rows}


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else None
    print(json.dumps(main(n), indent=1))
