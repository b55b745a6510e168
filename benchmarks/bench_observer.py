"""Causal loop costs: the excitation-force observer per sample (compiled, against the same
Kalman filter written with numpy per sample), a 30-minute closed-loop run after compilation
(against the open-loop estimate + simulate it replaces), and the online HHT on a 30-minute
1.28 Hz record with a 5-minute window updated every sample (against emd's library sift on the
same windows, extrapolated from a sample of windows); plus the online HHT's response to a
frequency step. Interleaved repeats, medians. Prints JSON."""
from __future__ import annotations

import json
import time
import warnings

import numpy as np

warnings.simplefilter("ignore")


def _force():
    from pathlib import Path

    import wectune.waves as waves
    from wectune.hydro import load_database

    db = load_database()
    folder = (Path(__file__).resolve().parents[2] / "shared" / "data" / "real-waves"
              / "hebtools-datawell-hebrides-2005")
    files = sorted(folder.glob("*.raw")) if folder.is_dir() else []
    rec = waves.load_record(str(files[5])) if files else waves.load_record("builtin:S2")
    return db, rec, waves.excitation_force(rec, db)


def numpy_observer(model, x, v, fp, steps, noise):
    """The same filter with numpy matrices, one observer sample at a time."""
    nb, n = model.n_body, model.n_states
    phi = np.zeros((n, n))
    phi[:nb, :nb], phi[:nb, nb:] = model.phi_bb, model.phi_be
    b = model.block
    for j in range(model.phi_ee.shape[0]):
        phi[nb + j * b:nb + (j + 1) * b, nb + j * b:nb + (j + 1) * b] = model.phi_ee[j]
    xh, r = np.zeros(n), np.zeros(nb)
    out = np.empty((x.size - 1) // steps + 1)
    for k in range(out.size):
        j = k * steps
        if k:
            xh = phi @ xh
            xh[:nb] += r
        xh = xh + model.gain @ (np.array([x[j], v[j]]) + noise[k] - xh[:2])
        out[k] = model.fe_row @ xh[nb:]
        r = np.zeros(nb)
        for i in range(steps):
            if j + i + 1 < x.size:
                r = model.phi_sim @ r + model.g0_sim * fp[j + i] + model.g1_sim * fp[j + i + 1]
    return out


def main(repeat: int = 7) -> dict:
    from wectune.control import pto_gains
    from wectune.estimators import make_estimator
    from wectune.hydro import radiation_state_space
    from wectune.observer import ObserverConfig, build_observer
    from wectune.observer import _kernel as obs_kernel
    from wectune.observer.model import measurement_noise
    from wectune.sim import simulate
    from wectune.sim.closed_loop import simulate_closed_loop

    db, rec, fe = _force()
    rss = radiation_state_space(db)
    traj = simulate(fe, db, schedule=pto_gains("reactive", 0.8, db), fmax_N=5e5, rss=rss,
                    timeseries=True).timeseries
    x, v, fp = (np.ascontiguousarray(traj[k].values) for k in ("position_m", "velocity_m_s",
                                                               "pto_force_N"))
    dt = float(traj.time[1] - traj.time[0])
    factor = int(round(rec.dt_s / dt))
    out: dict = {"record": rec.source, "n_record_samples": int(fe.size),
                 "n_sim_samples": int(x.size)}

    # 1. observer per sample
    for rate in ("buoy", "controller"):
        cfg = ObserverConfig(rate=rate)
        m = build_observer(cfg, db, rss, dt, factor)
        n_obs = (x.size - 1) // m.steps + 1
        noise = measurement_noise(cfg, n_obs)
        res = np.zeros(n_obs)

        def compiled():
            obs_kernel.run(x, v, fp, m.steps, noise, m.phi_bb, m.phi_be, m.phi_ee, m.gain,
                           m.fe_row, m.phi_sim, m.g0_sim, m.g1_sim, res)

        compiled()
        tc, tn = [], []
        for _ in range(repeat):
            t0 = time.perf_counter()
            compiled()
            tc.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            numpy_observer(m, x, v, fp, m.steps, noise)
            tn.append(time.perf_counter() - t0)
        out[f"observer_{rate}"] = {
            "states": m.n_states, "observer_samples": n_obs,
            "compiled_us_per_observer_sample": 1e6 * float(np.median(tc)) / n_obs,
            "numpy_us_per_observer_sample": 1e6 * float(np.median(tn)) / n_obs,
            "speedup": float(np.median(tn) / np.median(tc)),
            "note": "per observer sample, including the response to the PTO force stepped at "
                    "every simulation step"}

    # 2. closed loop, 30 minutes, after compilation; baseline: open-loop estimate + simulate
    loops = {}
    for method in ("ekf", "fll"):
        simulate_closed_loop(fe, db, rss, method, "reactive", 5e5)
        tl, to = [], []
        for _ in range(repeat):
            tl.append(simulate_closed_loop(fe, db, rss, method, "reactive",
                                           5e5).metrics["elapsed_s"])
            t0 = time.perf_counter()
            w = make_estimator(method).estimate(fe)["omega_rad_s"].values
            simulate(fe, db, schedule=pto_gains("reactive", w, db), fmax_N=5e5, rss=rss)
            to.append(time.perf_counter() - t0)
        loops[method] = {"closed_loop_ms": 1e3 * float(np.median(tl)),
                         "open_loop_estimate_plus_simulate_ms": 1e3 * float(np.median(to)),
                         "ratio": float(np.median(tl) / np.median(to))}
    tl = [simulate_closed_loop(fe, db, rss, "hht-online", "reactive",
                               5e5).metrics["elapsed_s"] for _ in range(3)]
    loops["hht-online"] = {"closed_loop_ms": 1e3 * float(np.median(tl))}
    out["closed_loop_30_min"] = loops

    # 3. online HHT: 5-minute window, updated every sample; baseline emd's sift per window
    est = make_estimator("hht-online")
    est.estimate(fe)
    th = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        ds = est.estimate(fe)
        th.append(time.perf_counter() - t0)
    n_up = ds.attrs["n_updates"]
    import emd

    nw = int(round(300.0 / rec.dt_s))
    y = fe.values
    picks = np.linspace(nw, y.size - 1, 25).astype(int)
    t0 = time.perf_counter()
    for k in picks:
        emd.sift.sift(y[k - nw + 1:k + 1], max_imfs=7,
                      extrema_opts={"parabolic_extrema": True, "method": "numpypad"})
    emd_per = (time.perf_counter() - t0) / picks.size
    out["hht_online_30_min"] = {
        "total_s": float(np.median(th)), "updates": int(n_up),
        "us_per_update": 1e6 * float(np.median(th)) / n_up,
        "emd_library_sift_per_window_ms": 1e3 * emd_per,
        "emd_library_sift_only_extrapolated_s": emd_per * n_up,
        "ratio_emd_sift_only_to_whole_online": emd_per * n_up / float(np.median(th))}

    # 4. response of the online HHT to a frequency step 0.6 -> 1.0 rad/s
    tt = np.arange(0.0, 1200.0, rec.dt_s)
    phase = np.where(tt < 700.0, 0.6 * tt, 0.6 * 700.0 + (tt - 700.0))
    w = make_estimator("hht-online").estimate(np.cos(phase), rec.dt_s).omega_rad_s.values
    after = tt >= 700.0
    cross = tt[after & (w > 0.8)][0] - 700.0
    within = tt[after & (np.abs(w - 1.0) > 0.01)]
    out["hht_online_step_response"] = {
        "midpoint_crossing_s": float(cross),
        "within_1_percent_after_s": float(within[-1] - 700.0 + rec.dt_s) if within.size
        else 0.0}
    return out


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
