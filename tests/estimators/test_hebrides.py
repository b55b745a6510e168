"""EKF and FLL on every 30-minute Hebrides Waverider record: finite, bounded, reported.

The relation of the means to ω1,fe and ωe,fe is printed (pytest -s), not asserted: the paper's
claim (EKF ≈ ω1,fe, FLL ≈ ωe,fe) is a finding to check, not a target.
"""
from __future__ import annotations

import numpy as np
import pytest

from wectune.estimators import make_estimator


@pytest.mark.slow
def test_every_hebrides_record(hebrides_dir):
    import wectune.waves as waves
    from wectune.hydro import load_database

    db = load_database()
    files = sorted(p for p in hebrides_dir.iterdir() if p.suffix == ".raw")
    assert len(files) >= 40
    rows = []
    for path in files:
        rec = waves.load_record(str(path))
        fe = waves.excitation_force(rec, db)
        stats = waves.sea_state_statistics(rec, db)
        row = [path.name, stats["force_omega_1"], stats["force_omega_e"]]
        for method in ("ekf", "fll"):
            ds = make_estimator(method).estimate(fe, rec.dt_s)
            w = ds.omega_rad_s.values
            assert np.all(np.isfinite(w)), f"{method} NaN on {path.name}"
            lo, hi = ds.attrs["omega_min_rad_s"], ds.attrs["omega_max_rad_s"]
            # no divergence: the estimate stays off the clamps after the transient
            tail = w[ds.time.values > 300.0]
            assert lo < np.median(tail) < hi
            row.append(float(tail.mean()))
        rows.append(row)
    arr = np.array([r[1:] for r in rows])
    print("\nrecord  w1_fe  we_fe  ekf_mean  fll_mean")
    for r in rows:
        print(f"{r[0]}  {r[1]:.3f}  {r[2]:.3f}  {r[3]:.3f}  {r[4]:.3f}")
    for j, name in ((2, "ekf"), (3, "fll")):
        print(f"{name}: mean(est - w1_fe) = {np.mean(arr[:, j] - arr[:, 0]):+.3f}, "
              f"mean(est - we_fe) = {np.mean(arr[:, j] - arr[:, 1]):+.3f} rad/s")
