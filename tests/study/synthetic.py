"""Small synthetic study datasets with known answers, for the results / claims / report tests."""
from __future__ import annotations

import numpy as np

from wectune.pipeline.record import Estimate, record_dataset
from wectune.pipeline.schema import SPECTRUM_OMEGA_RAD_S
from wectune.sim import METRICS

SYNTH_TOML = """
[study]
name = "synthetic"
[records]
specs = ["builtin:two-wave", "builtin:S1", "builtin:S2", "builtin:S3"]
[[estimators]]
name = "EKF"
method = "ekf"
[[estimators]]
name = "FLL"
method = "fll"
[[estimators]]
name = "HHT"
method = "hht"
[[estimators]]
name = "const-we"
method = "constant"
at = "omega_e"
[[constraints]]
name = "unconstrained"
fmax_N = "none"
[[constraints]]
name = "500kN"
fmax_N = 5e5
"""

#: force_omega_e, force_omega_1 per sea state; S1 narrowband (beta small), S3 broad.
FORCE_FREQS = {"two-wave": (0.94, 0.96), "S1": (0.54, 0.55), "S2": (0.66, 0.73),
               "S3": (0.59, 0.66)}
#: HHT energy gain per sea state (passive and reactive), grows with bandwidth.
HHT_GAIN = {"two-wave": 1.05, "S1": 1.02, "S2": 1.30, "S3": 1.15}


def synthetic_record(cfg, label: str, *, hht_gain: float | None = None,
                     ekf_offset: float = 0.01, diverge: tuple | None = None):
    """One record's dataset shaped like run_record's, with the paper's behaviour built in."""
    fe_e, fe_1 = FORCE_FREQS[label]
    gain = HHT_GAIN[label] if hht_gain is None else hht_gain
    means = {"EKF": fe_1 + ekf_offset, "FLL": fe_e - 0.01, "HHT": fe_1 * 1.25,
             "const-we": fe_e * 1.1}
    estimates = {n: Estimate(w, {"omega_hat_mean": w, "omega_hat_p05": 0.9 * w,
                                 "omega_hat_p95": 1.1 * w, "n_clamped": 0})
                 for n, w in means.items()}
    metrics = {}
    for e in cfg.estimators:
        for c in cfg.controllers:
            for k in cfg.constraints:
                energy = 1e8 * (gain if e.name == "HHT" else 1.0)
                m = {name: 1.0 for name in METRICS}
                m["diverged_at_s"] = float("nan")
                m.update({"status": "ok", "cwr": energy / 1e9, "energy_absorbed_J": energy,
                          "mean_power_W": energy / 1800, "p2a": 5.0, "max_force_N": 4e5,
                          "max_excursion_m": 1.5 if k.fmax_N else 6.0,
                          "reactive_ratio": 0.05 if c == "reactive" else 0.0,
                          "controller": c})
                if diverge == (e.name, c, k.name):
                    m.update(status="diverged", cwr=float("nan"),
                             energy_absorbed_J=float("nan"), p2a=float("nan"))
                metrics[(e.name, c, k.name)] = m
    stats = {"Hs_m": 1.3, "omega_p": 0.5, "omega_e": 0.6, "omega_1": 0.7,
             "force_omega_e": fe_e, "force_omega_1": fe_1, "wave_power_W_per_m": 8000.0}
    ds = record_dataset(cfg.cases, metrics, estimates, stats)
    w = SPECTRUM_OMEGA_RAD_S
    ds["wave_spectrum"] = ("omega", np.exp(-((w - fe_e) / 0.1) ** 2), {"units": "m^2 s/rad"})
    ds["force_spectrum"] = ("omega", 1e10 * np.exp(-((w - fe_e) / 0.1) ** 2),
                            {"units": "N^2 s/rad"})
    ds = ds.assign_coords(omega=("omega", w, {"units": "rad/s"}))
    ds["record_key"] = ((), f"hash-{label}")
    ds["record_source"] = ((), f"builtin:{label}")
    ds["record_label"] = ((), label)
    return ds




def with_bound(ds):
    """A synthetic study with a constrained optimum per case: twice the best method's mean
    power (so every fraction is 0.5 at best), solved."""
    import xarray as xr

    ds = ds.assign_coords(bound_set=("bound_set", ["force"]))
    best = ds["mean_power_W"].max("estimator")
    power = (2.0 * best).expand_dims(bound_set=["force"], axis=-1)
    fmax = ds["fmax_N"] * xr.DataArray([1.0, 2.0], dims="controller",
                                        coords={"controller": ["passive", "reactive"]})
    shape = power.shape
    ds["bound_mean_power_W"] = power.assign_attrs(units="W")
    ds["bound_cwr"] = (power / (10.0 * ds["wave_power_W_per_m"])).assign_attrs(units="1")
    ds["bound_fmax_N"] = fmax.expand_dims(bound_set=["force"]).broadcast_like(
        power).transpose(*power.dims).assign_attrs(units="N")
    ds["bound_xmax_m"] = (power.dims, np.full(shape, np.nan), {"units": "m"})
    ds["bound_duality_gap_rel"] = (power.dims, np.full(shape, 1e-5), {"units": "1"})
    ds["bound_max_violation_rel"] = (power.dims, np.full(shape, 0.03), {"units": "1"})
    ds["bound_status"] = (power.dims, np.full(shape, "optimal"))
    ds["fraction_of_bound"] = (ds["mean_power_W"] / ds["bound_mean_power_W"]).assign_attrs(
        units="1")
    return ds
