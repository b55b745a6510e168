"""Excitation-force observer: a Kalman filter on the Cummins state-space from measured motion.

The controller of a real device does not know the excitation force fe(t); it measures the heave
position and velocity and knows the PTO force it applies. :func:`build_observer` discretises a
Kalman filter of the body with its radiation states and an excitation model (N harmonic
oscillators over a band, or a random walk); :func:`observe` runs it over a simulated trajectory;
the closed loop (:mod:`wectune.sim.closed_loop`) runs it inside the compiled simulation.
Model, discretisation and tuning: docs/physics.md ("Excitation-force observer").
"""
from __future__ import annotations

import numpy as np
import xarray as xr

from wectune.errors import ParameterError
from wectune.observer.model import (MODELS, RATES, ObserverConfig, ObserverModel,
                                    build_observer, goodness_of_fit, measurement_noise)


def observe(trajectory: xr.Dataset, db, rss, config: ObserverConfig | None = None,
            factor: int = 1) -> xr.Dataset:
    """Run the observer over a simulated trajectory (open loop: the estimate is not used).

    Parameters
    ----------
    trajectory : xarray.Dataset
        Time series on the simulation grid with ``position_m``, ``velocity_m_s`` and
        ``pto_force_N`` (what :func:`wectune.sim.simulate` returns with ``timeseries=True``);
        ``excitation_force_N``, if present, is compared with the estimate.
    db : HydroDatabase
    rss : RadiationStateSpace
    config : ObserverConfig, optional
        Default: ``ObserverConfig()``.
    factor : int
        Simulation steps per record sample (the "buoy" rate is every ``factor`` steps).

    Returns
    -------
    xarray.Dataset
        ``excitation_force_estimate_N`` (and ``excitation_force_N``) on the observer's samples;
        attributes ``goodness_of_fit`` after ``transient_s`` (when the truth is given), the
        model's time constant and the configuration.
    """
    from wectune.observer import _kernel

    cfg = ObserverConfig() if config is None else config
    for name in ("position_m", "velocity_m_s", "pto_force_N"):
        if name not in trajectory:
            raise ParameterError(f"observe: trajectory has no {name!r}")
    t = np.asarray(trajectory["time"].values, dtype=float)
    if t.size < 2:
        raise ParameterError("observe: trajectory needs at least two samples")
    dt = float(t[1] - t[0])
    model = build_observer(cfg, db, rss, dt, factor)
    x = np.ascontiguousarray(trajectory["position_m"].values, dtype=float)
    v = np.ascontiguousarray(trajectory["velocity_m_s"].values, dtype=float)
    fp = np.ascontiguousarray(trajectory["pto_force_N"].values, dtype=float)
    n_obs = (x.size - 1) // model.steps + 1
    noise = measurement_noise(cfg, n_obs)
    out = np.zeros(n_obs)
    _kernel.run(x, v, fp, model.steps, noise, model.phi_bb, model.phi_be, model.phi_ee,
                model.gain, model.fe_row, model.phi_sim, model.g0_sim, model.g1_sim, out)
    idx = np.arange(n_obs) * model.steps
    data = {"excitation_force_estimate_N": ("time", out, {"units": "N",
                                                         "long_name": "observed fe"})}
    attrs = {"transient_s": model.transient_s, "time_constant_s": model.time_constant_s,
             "dt_s": model.dt_s, **cfg.to_attrs()}
    if "excitation_force_N" in trajectory:
        truth = np.asarray(trajectory["excitation_force_N"].values, dtype=float)[idx]
        data["excitation_force_N"] = ("time", truth, {"units": "N", "long_name": "true fe"})
        keep = t[idx] - t[0] >= model.transient_s
        attrs["goodness_of_fit"] = goodness_of_fit(out[keep], truth[keep])
    return xr.Dataset(data, coords={"time": ("time", t[idx], {"units": "s"})}, attrs=attrs)


__all__ = ["MODELS", "RATES", "ObserverConfig", "ObserverModel", "build_observer",
           "goodness_of_fit", "measurement_noise", "observe"]
