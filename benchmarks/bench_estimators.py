"""Estimator cost: EKF and FLL per sample against filterpy's ExtendedKalmanFilter on the same
harmonic model; HHT on 30-minute records at 10 Hz and 1.28 Hz and on a Hebrides record, with the
compiled sift (default) against emd's own sift, and the whole estimator against the previous
configuration (emd sift + LAPACK least squares for the end extension). Prints JSON (medians)."""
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


def hebrides_force():
    """Excitation force of one Hebrides Waverider record, or None without the shared data."""
    from pathlib import Path

    folder = (Path(__file__).resolve().parents[2] / "shared" / "data" / "real-waves"
              / "hebtools-datawell-hebrides-2005")
    files = sorted(folder.glob("*.raw")) if folder.is_dir() else []
    if not files:
        return None
    import wectune.waves as waves
    from wectune.hydro import load_database

    return waves.excitation_force(waves.load_record(str(files[5])), load_database()).values


def bench_hht(repeat=7):
    """HHT records: the sift alone (compiled vs emd) and the whole estimate (now vs before)."""
    import contextlib

    from wectune.estimators import _sift
    from wectune.estimators.hht import imf_cap, sift

    @contextlib.contextmanager
    def lapack_ar_fit():
        # the previous end-extension fit: numpy's LAPACK least squares (OpenBLAS threads)
        saved = _sift.ar_lstsq
        _sift.ar_lstsq = lambda X, y: np.linalg.lstsq(X, y, rcond=None)[0]
        try:
            yield
        finally:
            _sift.ar_lstsq = saved

    records = {}
    for fs in (1.28, 10.0):
        tt = np.arange(0.0, 1800.0, 1.0 / fs)
        rng = np.random.default_rng(0)
        w = np.linspace(0.4, 1.6, 60)
        records[f"two_wave_{fs:g}hz"] = (
            0.69 * 2 * np.cos(2 * np.pi / 6 * tt) + np.cos(2 * np.pi / 8 * tt), 1.0 / fs)
        records[f"irregular_{fs:g}hz"] = (
            sum(a * np.cos(wi * tt + rng.uniform(0, 2 * np.pi))
                for wi, a in zip(w, np.exp(-((w - 0.8) / 0.25) ** 2))), 1.0 / fs)
    heb = hebrides_force()
    if heb is not None:
        records["hebrides_1.28hz"] = (heb, 1.0 / 1.28)
    now, ref = make_estimator("hht"), make_estimator("hht", library="emd")
    out = {}
    for name, (y, dt) in records.items():
        cap = imf_cap(y.size)
        now.estimate(y, dt)  # compile / load the numba cache
        ref.estimate(y, dt)
        t_c = median_time(lambda: sift(y, cap, "compiled"), repeat)
        t_e = median_time(lambda: sift(y, cap, "emd"), repeat)
        t_now = median_time(lambda: now.estimate(y, dt), repeat)
        with lapack_ar_fit():
            t_before = median_time(lambda: ref.estimate(y, dt), repeat)
        out[f"hht_{name}_s"] = t_now
        out[f"hht_{name}_before_s"] = t_before
        out[f"hht_{name}_speedup"] = t_before / t_now
        out[f"sift_{name}_compiled_s"] = t_c
        out[f"sift_{name}_emd_s"] = t_e
        out[f"sift_{name}_speedup_vs_emd"] = t_e / t_c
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
    res.update(bench_hht())
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    import logging
    logging.disable(logging.INFO)
    main()
