"""Estimator cost: EKF and FLL per sample against filterpy's ExtendedKalmanFilter on the same
harmonic model; HHT on 30-minute records at 10 Hz and 1.28 Hz. Prints JSON (medians)."""
from __future__ import annotations

import json
import math
import time

import numpy as np

from wectune.estimators import make_estimator


def median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def filterpy_ekf(y, dt):
    from filterpy.kalman import ExtendedKalmanFilter

    f = ExtendedKalmanFilter(dim_x=3, dim_z=1)
    f.x = np.array([y[0], 0.0, 0.7])
    f.P = np.diag([1.0, 1.0, 0.25])
    f.R = np.array([[1e-2]])
    f.Q = dt * np.diag([0.5, 0.5, 1e-4])
    H = np.array([[1.0, 0.0, 0.0]])
    out = np.empty(y.size)
    for k, z in enumerate(y):
        f.update(np.array([z]), lambda x: H, lambda x: x[:1])
        c, s = math.cos(f.x[2] * dt), math.sin(f.x[2] * dt)
        p0 = c * f.x[0] + s * f.x[1]
        p1 = -s * f.x[0] + c * f.x[1]
        f.F = np.array([[c, s, dt * p1], [-s, c, -dt * p0], [0.0, 0.0, 1.0]])
        out[k] = f.x[2]
        f.x = np.array([p0, p1, f.x[2]])
        f.P = f.F @ f.P @ f.F.T + f.Q
    return out


def main():
    dt = 1.0 / 1.28
    t = np.arange(0.0, 1800.0, dt)
    y = 0.69 * 2 * np.cos(2 * np.pi / 6 * t) + np.cos(2 * np.pi / 8 * t)
    y = y / (math.sqrt(2.0) * y.std())
    long_y = np.tile(y, 20)  # 46 080 samples
    res = {"n_samples_online": int(long_y.size)}
    for method in ("ekf", "fll"):
        est = make_estimator(method)
        est.estimate(long_y[:100], dt)  # compile / load the cache
        s = median_time(lambda: est.estimate(long_y, dt), 7)
        res[f"{method}_us_per_sample"] = 1e6 * s / long_y.size
    fp = median_time(lambda: filterpy_ekf(y, dt), 3)
    res["filterpy_ekf_us_per_sample"] = 1e6 * fp / y.size
    res["ekf_speedup_vs_filterpy"] = res["filterpy_ekf_us_per_sample"] / res["ekf_us_per_sample"]
    res["fll_speedup_vs_filterpy"] = res["filterpy_ekf_us_per_sample"] / res["fll_us_per_sample"]
    hht = make_estimator("hht")
    for fs in (10.0, 1.28):
        tt = np.arange(0.0, 1800.0, 1.0 / fs)
        yy = 0.69 * 2 * np.cos(2 * np.pi / 6 * tt) + np.cos(2 * np.pi / 8 * tt)
        rng = np.random.default_rng(0)
        sea = sum(a * np.cos(w * tt + rng.uniform(0, 2 * np.pi))
                  for w, a in zip(np.linspace(0.4, 1.6, 60), np.exp(-((np.linspace(0.4, 1.6, 60)
                                                                   - 0.8) / 0.25) ** 2)))
        hht.estimate(yy[:2000], 1.0 / fs)
        res[f"hht_two_wave_{fs:g}hz_s"] = median_time(lambda: hht.estimate(yy, 1.0 / fs), 5)
        res[f"hht_irregular_{fs:g}hz_s"] = median_time(lambda: hht.estimate(sea, 1.0 / fs), 5)
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    import logging
    logging.disable(logging.INFO)
    main()
