"""Agreement of wectune's sea-state statistics with MHKiT's on the real records.

    python benchmarks/mhkit_agreement.py [FOLDER ...]

(default: the Hebrides, CDIP 067 and Spotter folders of ../shared/data/real-waves)

For every usable 30-minute block that ``wectune records`` lists in the folder (and its
sub-folders), the same quality-controlled elevation array goes to both libraries:

* wectune: :func:`wectune.waves.sea_state_statistics` with its defaults (Welch, Hann,
  segments of the power of two nearest 400 s, the ``cover`` layout, constant detrend per
  segment, no rescaling; ρ = 1025 kg/m³, g = 9.81 m/s²);
* MHKiT (``mhkit.wave.resource``): ``elevation_spectrum(eta, fs, nnft=nperseg,
  noverlap=nperseg // 2)`` with its defaults (Hann, a linear detrend of the whole record,
  scipy's Welch layout), then ``significant_wave_height``, ``energy_period``,
  ``peak_period``, ``frequency_moment`` (Tm01 = m0/m1: MHKiT 1.1.2's
  ``average_wave_period`` returns √(m0/m1)) and ``energy_flux(deep=True)`` with g = 9.81 (the
  same g) and with MHKiT's default g = 9.80665.

Also wectune with ``layout="scipy"`` (the segments MHKiT uses) to separate the layout from
the definitions. Prints JSON: per statistic, the median and largest relative difference
|wectune / MHKiT − 1| and the number of records over 1 %. MHKiT is not a dependency of
wectune (``pip install mhkit`` for this script).
"""
from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))


def _mhkit_stats(z, fs, nperseg, g):
    import pandas as pd
    from mhkit.wave import resource

    eta = pd.DataFrame({"eta": z}, index=np.arange(z.size) / fs)
    s = resource.elevation_spectrum(eta, fs, nperseg, noverlap=nperseg // 2)
    return {
        "Hm0_m": float(np.squeeze(resource.significant_wave_height(s))),
        "Te_s": float(np.squeeze(resource.energy_period(s))),
        "Tp_s": float(np.squeeze(resource.peak_period(s))),
        # MHKiT 1.1.2's average_wave_period returns sqrt(m0/m1), not the IEC m0/m1: Tm01
        # is formed here from its moments
        "Tm01_s": float(np.squeeze(resource.frequency_moment(s, 0))
                        / np.squeeze(resource.frequency_moment(s, 1))),
        "mhkit_average_wave_period": float(np.squeeze(resource.average_wave_period(s))),
        "J_W_per_m": float(np.squeeze(resource.energy_flux(s, 100.0, deep=True, g=g))),
    }


def _summary(ratios: np.ndarray) -> dict:
    d = np.abs(ratios - 1.0)
    return {"median_rel": float(np.median(d)), "max_rel": float(np.max(d)),
            "n_over_1pct": int(np.sum(d > 0.01)), "mean_ratio": float(np.mean(ratios))}


def main(folders: list[str]) -> dict:
    from wectune.waves import WelchSettings, load_record, sea_state_statistics
    from wectune.waves.readers import list_records

    rows = [r for folder in folders for r in list_records(folder) if r["usable"]
            and abs(r["duration_s"] - 1800.0) <= 2.0 / r["fs_hz"] + 1e-9]
    keys = ("Hm0_m", "Te_s", "Tp_s", "Tm01_s", "J_W_per_m")
    ours, ours_scipy, theirs, theirs_g0 = [], [], [], []
    per_record = []
    for r in rows:
        rec = load_record(r["spec"])
        z, fs = rec.elevation_m, rec.fs_hz
        nperseg = WelchSettings().segment_length(fs, z.size)
        a = sea_state_statistics(rec)
        b = sea_state_statistics(rec, settings=WelchSettings(layout="scipy"))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            m = _mhkit_stats(z, fs, nperseg, 9.81)
            m0 = _mhkit_stats(z, fs, nperseg, 9.80665)
        ours.append([a[k] for k in keys])
        ours_scipy.append([b[k] for k in keys])
        theirs.append([m[k] for k in keys])
        theirs_g0.append([m0[k] for k in keys])
        per_record.append({"spec": r["spec"], "Hm0_rel": a["Hm0_m"] / m["Hm0_m"] - 1,
                           "mhkit_average_wave_period_over_sqrt_m0_m1":
                               m["mhkit_average_wave_period"] / np.sqrt(m["Tm01_s"]),
                           "J_rel": a["J_W_per_m"] / m["J_W_per_m"] - 1})
    ours, ours_scipy = np.array(ours), np.array(ours_scipy)
    theirs, theirs_g0 = np.array(theirs), np.array(theirs_g0)
    out = {"n_records": len(rows),
           "by_folder": {k: sum(1 for r in rows if Path(r["file"]).parent.name == k)
                         for k in sorted({Path(r["file"]).parent.name for r in rows})},
           "wectune_default_vs_mhkit_g9.81": {k: _summary(ours[:, i] / theirs[:, i])
                                              for i, k in enumerate(keys)},
           "wectune_scipy_layout_vs_mhkit_g9.81": {k: _summary(ours_scipy[:, i] / theirs[:, i])
                                                   for i, k in enumerate(keys)},
           "wectune_default_vs_mhkit_default_g": {
               "J_W_per_m": _summary(ours[:, 4] / theirs_g0[:, 4])},
           "by_folder_default_vs_mhkit": {
               folder: {k: _summary(ours[sel, i] / theirs[sel, i])
                        for i, k in enumerate(keys) if k in ("Hm0_m", "J_W_per_m")}
               for folder in sorted({Path(r["file"]).parent.name for r in rows})
               for sel in [np.array([Path(r["file"]).parent.name == folder for r in rows])]},
           "worst_Hm0": sorted(per_record, key=lambda p: -abs(p["Hm0_rel"]))[:3]}
    return out


if __name__ == "__main__":
    shared = ROOT.parent / "shared" / "data" / "real-waves"
    folders = sys.argv[1:] or [str(shared / d) for d in (
        "hebtools-datawell-hebrides-2005", "cdip-067-san-nicolas", "sofar-spotter-pnnl")]
    json.dump(main(folders), sys.stdout, indent=2)
    sys.stdout.write("\n")
