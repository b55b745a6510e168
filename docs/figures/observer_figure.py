"""Draw docs/figures/observer.png: the observed excitation force against the true one on a
Hebrides record, and the goodness of fit against sensor noise for both excitation models.

Run from the repository root: ``python docs/figures/observer_figure.py`` (needs ../shared).
"""
from __future__ import annotations

import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

warnings.simplefilter("ignore")


def main() -> Path:
    import wectune.waves as waves
    from wectune.control import pto_gains
    from wectune.hydro import load_database, radiation_state_space
    from wectune.observer import ObserverConfig, observe
    from wectune.sim import simulate

    root = Path(__file__).resolve().parents[2]
    folder = root.parent / "shared" / "data" / "real-waves" / "hebtools-datawell-hebrides-2005"
    rec = waves.load_record(str(sorted(folder.glob("*.raw"))[5]))
    db = load_database()
    rss = radiation_state_space(db)
    fe = waves.excitation_force(rec, db)
    traj = simulate(fe, db, schedule=pto_gains("reactive", 0.8, db), fmax_N=5e5, rss=rss,
                    timeseries=True).timeseries
    factor = int(round(rec.dt_s / float(traj.time[1] - traj.time[0])))
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6.5))
    for cfg, style, label in ((ObserverConfig(), "-", "harmonic, no noise"),
                              (ObserverConfig(x_noise_std_m=0.02, v_noise_std_m=0.02), ":",
                               "harmonic, 2 cm / 2 cm/s noise")):
        out = observe(traj, db, rss, cfg, factor=factor)
        sel = out.sel(time=slice(600, 800))
        if style == "-":
            ax1.plot(sel.time, sel.excitation_force_N / 1e3, "k", lw=1.6, label="true fe")
        ax1.plot(sel.time, sel.excitation_force_estimate_N / 1e3, style, lw=1.1,
                 label=f"{label} (GoF {out.attrs['goodness_of_fit']:.3f})")
    ax1.set_xlabel("time (s)")
    ax1.set_ylabel("excitation force (kN)")
    ax1.legend(fontsize=8, loc="upper right")
    ax1.set_title("Observer at 1.28 Hz, Hebrides record " + Path(rec.source).name, fontsize=9)
    stds = np.array([0.0, 0.002, 0.005, 0.01, 0.02, 0.05])
    for model, rate, mk in (("harmonic", "buoy", "o-"), ("random-walk", "buoy", "s-"),
                            ("harmonic", "controller", "o--"),
                            ("random-walk", "controller", "s--")):
        g = [observe(traj, db, rss, ObserverConfig(model=model, rate=rate, x_noise_std_m=s,
                                                   v_noise_std_m=s, seed=1),
                     factor=factor).attrs["goodness_of_fit"] for s in stds]
        ax2.plot(stds * 1e3, g, mk, label=f"{model}, {rate} rate")
    ax2.set_xlabel("sensor noise std of x (mm) and v (mm/s)")
    ax2.set_ylabel("goodness of fit")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8)
    fig.tight_layout()
    path = Path(__file__).with_name("observer.png")
    fig.savefig(path, dpi=110)
    return path


if __name__ == "__main__":
    print(main())
