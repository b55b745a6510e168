"""Causal closed loop: excitation force observed from the measured motion, frequency estimated
online, PTO retuned — all inside one compiled simulation.

:func:`simulate_closed_loop` integrates the body from rest as :func:`wectune.sim.simulate`
does, but the PTO gains are not given: at every controller sample (the force's input grid, the
buoy's 1.28 Hz for a Waverider record) the controller

1. corrects its Kalman observer of the excitation force (:mod:`wectune.observer`) with the
   measured heave position and velocity (plus seeded sensor noise) and the PTO force it has
   applied — at that rate or at every simulation step (``ObserverConfig.rate``);
2. steps the frequency estimator (``ekf``, ``fll`` or ``hht-online``; their own compiled
   steps, one sample at a time) on the estimated force — or, with ``oracle=True``, on the true
   force at that sample;
3. recomputes the PTO gains from ω̂ (the PTO law of :func:`wectune.control.pto_gains`; the
   constraint-aware laws also from the estimator's amplitude at that sample), which
   act from ``gain_delay_steps`` simulation steps later on (default: 1 step with the observer,
   the smallest causal delay; 0 with the oracle, the open-loop simulator's timing).

Everything the controller uses at time t is a function of the measurements up to t: the loop is
causal by construction. The true force drives the plant only. On the simulation grid it is
interpolated from the input grid by a local windowed-sinc filter (``interpolation="local"``,
half-width ``LOCAL_HALF_WIDTH`` input samples, Kaiser window β = ``LOCAL_KAISER_BETA``), so the
plant's force at t depends on the input force within ±half-width of t; with
``interpolation="band-limited"`` it is the simulator's own Fourier interpolation of the whole
record (:func:`wectune.sim.prepare_force`), which is not local. Two records whose elevations are
equal up to T1 therefore give identical controller signals up to T1 − span with
span = the excitation kernel's span (:func:`wectune.waves.force.kernel_span_s`) + the
interpolation's half-width (:func:`causal_span_s`).

Equivalence with the open-loop simulator: with ``oracle=True`` and ``gain_delay_steps=0`` the
estimator sees the same samples as ``make_estimator(...).estimate(fe)`` and the plant runs the
simulator's arithmetic, so the metrics are bit-identical to ``simulate(fe_sim, db,
schedule=pto_gains(controller, ω̂ held, db), fmax_N=...)`` on the same simulation-grid force, and
with ``interpolation="band-limited"`` to ``simulate(fe, db, schedule=pto_gains(controller, ω̂,
db), ...)`` itself (tested). The metrics have the simulator's names and meanings (CWR excepted:
compute it from ``mean_power_W`` with an explicit width and wave power).
"""
from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from wectune.control.pto import (CONTROLLERS, SATURATION, SATURATION_CODES, _check_controller,
                                 design_limits, split_controller)
from wectune.errors import ParameterError
from wectune.observer import ObserverConfig, build_observer, goodness_of_fit, measurement_noise
from wectune.sim.discretise import _IdentityCache, discrete_system, state_space_for
from wectune.sim.resample import simulation_step
from wectune.sim.simulator import run_metrics, stroke_limit

#: Estimators the closed loop can run (causal, online).
CLOSED_LOOP_ESTIMATORS = ("ekf", "fll", "hht-online")

#: Half-width of the local interpolation onto the simulation grid, input samples.
LOCAL_HALF_WIDTH = 16

#: Kaiser window parameter of the local interpolation.
LOCAL_KAISER_BETA = 8.0

DEFAULT_DT_S = 0.1
DEFAULT_FMAX_N = 5e5
DEFAULT_X_LIMIT_M = 1e4


@dataclass
class ClosedLoopResult:
    """Outcome of :func:`simulate_closed_loop`.

    Attributes
    ----------
    metrics : dict
        The simulator's metrics (same names, units and meanings) and the closed loop's own
        (see :func:`simulate_closed_loop`).
    timeseries : xarray.Dataset or None
        Time series when requested.
    omega_hat_rad_s : ndarray
        The estimated frequency at each controller sample, rad/s (NaN past a divergence).
    time_controller_s : ndarray
        Times of the controller samples, s.
    """

    metrics: dict
    timeseries: xr.Dataset | None = field(default=None)
    omega_hat_rad_s: np.ndarray | None = field(default=None)
    time_controller_s: np.ndarray | None = field(default=None)

    @property
    def ok(self) -> bool:
        """True when the run reached the end of the record."""
        return self.metrics["status"] == "ok"


def _estimator_spec(estimator) -> tuple[str, dict]:
    """(method, params) from a name, a (name, params) pair, a mapping or an EstimatorSpec."""
    if isinstance(estimator, str):
        method, params = estimator, {}
    elif isinstance(estimator, dict):
        method, params = estimator.get("method"), dict(estimator.get("params", {}))
    elif isinstance(estimator, (tuple, list)) and len(estimator) == 2:
        method, params = estimator[0], dict(estimator[1] or {})
    elif hasattr(estimator, "method"):
        method, params = estimator.method, dict(getattr(estimator, "params", {}) or {})
    else:
        raise ParameterError(f"closed loop: estimator must be a method name, (method, params) "
                             f"or an estimator spec, got {estimator!r}")
    method = str(method).lower()
    if method not in CLOSED_LOOP_ESTIMATORS:
        raise ParameterError(f"closed loop: estimator {method!r} cannot run in a causal loop; "
                             f"choose one of {list(CLOSED_LOOP_ESTIMATORS)}")
    return method, params


def _force_input(fe) -> tuple[np.ndarray, float, float]:
    """Values (N), sampling interval (s) and start time (s) of the true force, validated."""
    if not isinstance(fe, xr.DataArray) or "time" not in fe.coords:
        raise ParameterError("closed loop: the excitation force must be an xarray.DataArray "
                             "with a 'time' coordinate (as waves.excitation_force returns)")
    t = np.asarray(fe["time"].values, dtype=float)
    values = np.asarray(fe.values, dtype=float).reshape(-1)
    if t.size != values.size or t.size < 2:
        raise ParameterError("closed loop: the excitation force must be one-dimensional along "
                             "'time' with at least two samples")
    steps = np.diff(t)
    dt_in = float(np.median(steps))
    if not (dt_in > 0 and np.all(np.abs(steps - dt_in) <= 1e-6 * dt_in)):
        raise ParameterError("closed loop: the force's time coordinate must be uniform and "
                             "increasing")
    if not np.all(np.isfinite(values)):
        bad = int(np.count_nonzero(~np.isfinite(values)))
        raise ParameterError(f"closed loop: the excitation force has {bad} non-finite "
                             "sample(s)")
    return values, dt_in, float(t[0])


@functools.lru_cache(maxsize=16)
def local_interpolation_taps(factor: int, half_width: int = LOCAL_HALF_WIDTH,
                             beta: float = LOCAL_KAISER_BETA) -> np.ndarray:
    """(factor, 2 W + 1) taps of the windowed-sinc interpolator: output sample q·factor + r is
    Σ_d taps[r, d + W] x[q − d] (x zero outside the record). Cached, read-only."""
    w = int(half_width)
    d = np.arange(-w, w + 1)
    taps = np.zeros((factor, d.size))
    for r in range(factor):
        u = d + r / factor
        win = np.where(np.abs(u) < w, np.i0(beta * np.sqrt(np.clip(1 - (u / w) ** 2, 0, 1)))
                       / np.i0(beta), 0.0)
        taps[r] = np.sinc(u) * win
    taps[0] = 0.0
    taps[0, w] = 1.0   # exactly through the input samples
    taps.setflags(write=False)
    return taps


def upsample_local(values: np.ndarray, factor: int, half_width: int = LOCAL_HALF_WIDTH
                   ) -> np.ndarray:
    """Windowed-sinc interpolation by an integer factor: (n − 1)·factor + 1 samples through
    every input sample; the output at t depends on the input within ±half_width samples of t
    only (evaluated tap by tap in a fixed order, so bit for bit)."""
    x = np.asarray(values, dtype=float)
    n = x.size
    if factor == 1:
        return x.copy()
    taps = local_interpolation_taps(factor, half_width)
    w = int(half_width)
    padded = np.zeros(n + 2 * w + 1)
    padded[w:w + n] = x
    out = np.empty(n * factor)
    for r in range(factor):
        acc = np.zeros(n)
        for d in range(-w, w + 1):
            c = taps[r, d + w]
            if c != 0.0:
                acc += c * padded[w - d:w - d + n]
        out[r::factor] = acc
    return out[:(n - 1) * factor + 1]


def causal_span_s(db, dt_in_s: float, interpolation: str = "local") -> float:
    """How far back a change of the elevation reaches into the controller's signals, s: the
    excitation kernel's span plus the local interpolation's half-width (∞ if band-limited)."""
    from wectune.waves.force import kernel_span_s

    if interpolation != "local":
        return math.inf
    return kernel_span_s(db, dt_in_s) + LOCAL_HALF_WIDTH * dt_in_s


def _estimator_arrays(method: str, params: dict, dt_ctrl: float):
    """The estimator's compiled state (reset for ``dt_ctrl``) and its Python object."""
    from wectune.estimators import make_estimator

    est = make_estimator(method, **params)
    z1 = np.zeros(1)
    zi = np.zeros(1, dtype=np.int64)
    ekf = (np.zeros(3), np.eye(3), np.eye(3), 1.0, 0.1, 1.0, 0.0, 1.0, np.zeros(3))
    fll = (np.zeros(7), 1.0, 0.1, 0, 1.0, 1.0, 0.1, 1.0)
    hht = (z1.copy(), zi.copy(), np.ones(5), np.zeros(7, dtype=np.int64), z1.copy(), z1.copy())
    if method == "ekf":
        from wectune.sim._closed_loop_kernel import EST_EKF as code

        # the first sample's part of the reset (ψ0) is applied inside the compiled loop
        est.reset(dt_ctrl, 0.0)
        cfg = est.config
        ekf = (est._x, est._P, est._Q, float(cfg.r), float(est._lo), float(est._hi),
               float(est._scale), float(cfg.scale_tau_s), est._aux)
    elif method == "fll":
        from wectune.estimators.fll import _GAIN_CODE
        from wectune.sim._closed_loop_kernel import EST_FLL as code

        cfg = est.config
        if cfg.gain == "normalised" and cfg.input_scale is None:
            raise ParameterError("closed loop: fll with gain='normalised' needs input_scale "
                                 "(the whole-record normalisation is not causal)")
        est.reset(dt_ctrl, 0.0)
        fll = (est._state, float(cfg.kappa), float(cfg.gamma), int(_GAIN_CODE[cfg.gain]),
               float(cfg.power_tau_s), float(est._scale), float(est._lo), float(est._hi))
    else:
        from wectune.sim._closed_loop_kernel import EST_HHT as code

        est.reset(dt_ctrl)
        hht = est.kernel_state()
    return code, est, ekf, fll, hht


def _ensure_compiled() -> None:
    """Load (or compile) the closed-loop kernel once per process, outside any timed section."""
    global _COMPILED
    if _COMPILED:
        return
    from wectune.hydro import load_database

    db = load_database()
    t = np.arange(200) * 0.5
    fe = xr.DataArray(1e5 * np.sin(0.8 * t), coords={"time": t}, dims="time")
    for method in CLOSED_LOOP_ESTIMATORS:
        params = {"min_window_s": 40.0, "window_s": 40.0, "ar_fit_s": 20.0,
                  "pad_s": 5.0} if method == "hht-online" else {}
        _run(fe, db, None, (method, params), "passive", None, ObserverConfig(), False, None,
             0.5, "local", False, DEFAULT_X_LIMIT_M)
    _COMPILED = True


_COMPILED = False

#: Discretised observers per (database, state-space, configuration, step, factor).
_OBSERVER_CACHE = _IdentityCache(maxsize=32)


def simulate_closed_loop(fe, db, rss=None, estimator="ekf", controller: str = "passive",
                         fmax_N: float | None = DEFAULT_FMAX_N,
                         observer: ObserverConfig | None = None, *, oracle: bool = False,
                         gain_delay_steps: int | None = None, dt_s: float | None = None,
                         interpolation: str = "local", timeseries: bool = False,
                         x_limit_m: float = DEFAULT_X_LIMIT_M,
                         stroke_limit_m: float | None = None,
                         xmax_m: float | None = None) -> ClosedLoopResult:
    """Simulate the body under a PTO retuned online from the motion it measures (causal).

    Parameters
    ----------
    fe : xarray.DataArray
        True excitation force, N, on a uniform ``time`` coordinate in s (as
        :func:`wectune.waves.excitation_force` returns). Its grid is the controller's: the
        estimator steps once per input sample.
    db : HydroDatabase
        Body and hydrodynamic coefficients (of the plant; the observer's model is this one with
        the mismatch scalings of ``observer``).
    rss : RadiationStateSpace, optional
        Radiation state-space of ``db`` (fitted once per database and cached when None).
    estimator : str, (str, dict), mapping or EstimatorSpec
        ``"ekf"``, ``"fll"`` or ``"hht-online"`` with the keyword parameters of
        :func:`wectune.estimators.make_estimator`.
    controller : str
        PTO law, one of :data:`wectune.control.ALL_CONTROLLERS`.
    fmax_N : float or None
        Saturation of the PTO force (PC) or of each term (RC), N; of the total force for the
        constraint-aware laws and the smooth saturations (which also design for it); None
        for none.
    observer : ObserverConfig, optional
        Observer settings (model, components, band, noise, seed, mismatch, rate); default
        ``ObserverConfig()``.
    oracle : bool
        Feed the estimator the true force at the controller samples instead of the observer's
        estimate (the observer still runs and is reported).
    gain_delay_steps : int, optional
        Simulation steps between a controller sample and the gains computed there taking
        effect. Default 1 (observer) or 0 (oracle); the observer needs ≥ 1.
    dt_s : float, optional
        Largest simulation step, s (default 0.1); the step used divides the input interval.
    interpolation : {"local", "band-limited"}
        The plant's force between input samples (see the module docstring).
    timeseries : bool
        Also return time series.
    x_limit_m : float
        |x| beyond which the run stops as diverged, m.
    stroke_limit_m : float, optional
        Stroke limit of the exceedance figure, m (default: the body's draught), as for
        :func:`wectune.sim.simulate`.
    xmax_m : float, optional
        Excursion limit the constraint-aware laws design for, m (default: ``stroke_limit_m``,
        else the body's draught; ``inf`` for none).

    Returns
    -------
    ClosedLoopResult
        ``metrics``: the simulator's energy_absorbed_J, mean_power_W, p2a, max_force_N,
        max_power_W, max_excursion_m, max_velocity_m_s, reactive_energy_net_J,
        reactive_energy_gross_J, reactive_ratio, energy_excitation_J, energy_radiated_J,
        energy_stored_change_J, energy_balance_rel_error, n_clamped, n_nonfinite,
        n_saturated_damping, n_saturated_spring, status, diverged_at_s,
        duration_s, dt_s, n_steps, controller, elapsed_s (wall time after
        compilation and model set-up), model_setup_s; and estimator, fe_source ("observer" or
        "oracle"), gain_delay_steps, gain_delay_s, observer_dt_s,
        observer_goodness_of_fit (1 − ‖f̂ − f‖/‖f − f̄‖ at the observer's samples after
        observer_transient_s), observer_rms_error_N, observer_transient_s,
        estimator_failed (1 if the estimator's state became non-finite; the run then stops
        with status "diverged"), causal_span_s. ``timeseries``: on the simulation grid
        ``time`` the simulator's variables (position_m, velocity_m_s, excitation_force_N,
        pto_force_N and its terms, omega_hat_rad_s, damping_N_s_per_m, stiffness_N_per_m as
        applied, energy_absorbed_J, reactive_energy_J); on ``time_observer`` the true and the
        estimated excitation force at the observer's samples; on ``time_controller`` ω̂ and
        the gains computed there.

    Raises
    ------
    ParameterError
        An estimator that is not causal or unknown, a bad controller, fmax, step, delay or
        interpolation, a force that is not a uniform DataArray.
    """
    _ensure_compiled()
    cfg = ObserverConfig() if observer is None else observer
    if not isinstance(cfg, ObserverConfig):
        raise ParameterError("closed loop: observer must be an ObserverConfig")
    return _run(fe, db, rss, estimator, controller, fmax_N, cfg, bool(oracle),
                gain_delay_steps, DEFAULT_DT_S if dt_s is None else dt_s, interpolation,
                timeseries, x_limit_m, stroke_limit(db, stroke_limit_m),
                stroke_limit_m if xmax_m is None else xmax_m)


def _run(fe, db, rss, estimator, controller, fmax_N, cfg, oracle, gain_delay_steps, dt_s,
         interpolation, timeseries, x_limit_m, x_stroke=math.nan,
         xmax_m=None) -> ClosedLoopResult:
    from wectune.control.pto import _tables
    from wectune.sim import _closed_loop_kernel as clk

    start = time.perf_counter()
    method, params = _estimator_spec(estimator)
    controller = _check_controller(controller)
    fmax = math.inf if fmax_N is None else float(fmax_N)
    if not (fmax > 0) or math.isnan(fmax):
        raise ParameterError(f"fmax_N must be positive (or None for no saturation), got "
                             f"{fmax_N!r}")
    if not (math.isfinite(x_limit_m) and x_limit_m > 0):
        raise ParameterError(f"x_limit_m must be positive and finite, got {x_limit_m!r}")
    if interpolation not in ("local", "band-limited"):
        raise ParameterError(f"interpolation must be 'local' or 'band-limited', got "
                             f"{interpolation!r}")
    if gain_delay_steps is None:
        delay = 0 if oracle else 1
    else:
        if isinstance(gain_delay_steps, bool) or not isinstance(gain_delay_steps,
                                                                (int, np.integer)) \
                or gain_delay_steps < 0:
            raise ParameterError(f"gain_delay_steps must be a non-negative integer, got "
                                 f"{gain_delay_steps!r}")
        delay = int(gain_delay_steps)
        if delay == 0 and not oracle:
            raise ParameterError("gain_delay_steps = 0 needs oracle=True: gains computed from "
                                 "the motion measured at t cannot act at t")
    values, dt_in, t0 = _force_input(fe)
    if interpolation == "band-limited":
        from wectune.sim import prepare_force

        force = prepare_force(fe, dt_s)
        dt, factor, fe_sim = force.dt_s, force.factor, force.fe_sim_N
    else:
        dt, factor = simulation_step(dt_in, float(dt_s))
        fe_sim = upsample_local(values, factor)
    fe_sim = np.ascontiguousarray(fe_sim)
    n_sim = fe_sim.size
    n_ctrl = values.size
    setup_start = time.perf_counter()
    rss = state_space_for(db, rss)
    sysd = discrete_system(db, rss, dt)
    model = _OBSERVER_CACHE.get((db, rss), (cfg, float(dt), int(factor)),
                                lambda: build_observer(cfg, db, rss, dt, factor))
    setup_s = time.perf_counter() - setup_start
    n_obs = (n_sim - 1) // model.steps + 1
    noise = measurement_noise(cfg, n_obs)
    code, est, ekf, fll, hht = _estimator_arrays(method, params, dt_in)
    tab = _tables(db)
    omega_out = np.zeros(n_ctrl)
    bp_out = np.zeros(n_ctrl)
    sp_out = np.zeros(n_ctrl)
    fe_hat = np.zeros(n_obs)
    ts = np.zeros((clk.N_TS, n_sim if timeseries else 0))
    law, law_params = split_controller(controller)
    ctrl_code = clk.CTRL_CODES[law]
    _, xmax_design = design_limits(db, fmax_N, xmax_m)
    n_binding = np.zeros(1, dtype=np.int64)
    status, n_done, acc, state, k_done, n_clamped, est_failed = clk.run(
        sysd.phi, sysd.g0, sysd.g1, sysd.c_rad, fe_sim, factor, delay, dt, fmax,
        float(x_limit_m), x_stroke if math.isfinite(x_stroke) else math.inf, ctrl_code,
        SATURATION_CODES[SATURATION[law]], float(xmax_design),
        float(law_params.get("amplitude_scale", 1.0)), n_binding, tab.grid,
        tab.added_mass_kg, tab.damping_N_s_per_m, tab.mass_kg, tab.stiffness_N_per_m,
        tab.lo, tab.hi, code, oracle,
        np.ascontiguousarray(values), dt_in, *ekf, *fll, *hht, model.steps, noise,
        model.phi_bb, model.phi_be, model.phi_ee, model.gain, model.fe_row, model.phi_sim,
        model.g0_sim, model.g1_sim, omega_out, bp_out, sp_out, fe_hat, ts)
    t_sim = t0 + dt * np.arange(n_sim)
    hold = np.minimum(np.maximum(np.arange(n_sim) - delay, 0) // factor, n_ctrl - 1)
    m = run_metrics(int(status), int(n_done), acc, state, sysd, t_sim, controller=controller,
                    n_clamped=int(n_clamped), n_nonfinite=0, stroke_limit_m=x_stroke)
    obs_idx = np.arange(n_obs) * model.steps
    t_obs = t_sim[obs_idx]
    n_obs_done = min(n_obs, (int(n_done) - 1) // model.steps + 1)
    keep = (t_obs - t0 >= model.transient_s) & (np.arange(n_obs) < n_obs_done)
    truth = fe_sim[obs_idx]
    gof = goodness_of_fit(fe_hat[keep], truth[keep]) if keep.any() else math.nan
    m.update({
        "estimator": method,
        "fe_source": "oracle" if oracle else "observer",
        "gain_delay_steps": delay,
        "gain_delay_s": delay * dt,
        "observer_dt_s": model.dt_s,
        "observer_goodness_of_fit": gof,
        "observer_rms_error_N": float(np.sqrt(np.mean((fe_hat[keep] - truth[keep]) ** 2)))
        if keep.any() else math.nan,
        "observer_transient_s": model.transient_s,
        "estimator_failed": int(est_failed),
        "n_binding": int(n_binding[0]),
        "causal_span_s": causal_span_s(db, dt_in, interpolation),
        "model_setup_s": setup_s,
    })
    if method == "hht-online":
        m.update({f"hht_{k}": v for k, v in est.counters().items()})
    series = None
    if timeseries:
        series = _timeseries(ts, t_sim, fe_sim, omega_out, bp_out, sp_out, hold, int(n_done),
                             t_obs[:n_obs_done], truth[:n_obs_done], fe_hat[:n_obs_done],
                             t0 + dt_in * np.arange(n_ctrl), int(k_done))
        series.attrs.update({**cfg.to_attrs(), "estimator": method,
                             "fe_source": m["fe_source"], "gain_delay_steps": delay})
    m["elapsed_s"] = time.perf_counter() - start - setup_s
    omega = omega_out.copy()
    omega[int(k_done):] = math.nan  # controller samples the run did not reach
    return ClosedLoopResult(m, series, omega, t0 + dt_in * np.arange(n_ctrl))


def _timeseries(ts, t_sim, fe_sim, omega, bp, sp, hold, n_done, t_obs, fe_true, fe_hat,
                t_ctrl, k_done) -> xr.Dataset:
    sl = slice(0, n_done)

    def var(dim, values, units, long_name):
        return (dim, np.array(values, dtype=float), {"units": units, "long_name": long_name})

    return xr.Dataset(
        {
            "position_m": var("time", ts[0, sl], "m", "heave position x"),
            "velocity_m_s": var("time", ts[1, sl], "m/s", "heave velocity"),
            "excitation_force_N": var("time", fe_sim[sl], "N", "excitation force fe (true)"),
            "pto_force_N": var("time", ts[2, sl] + ts[3, sl], "N",
                               "PTO force fp (after saturation)"),
            "pto_damping_force_N": var("time", ts[2, sl], "N", "damping term of the PTO force"),
            "pto_spring_force_N": var("time", ts[3, sl], "N", "spring term of the PTO force"),
            "omega_hat_rad_s": var("time", omega[hold[sl]], "rad/s",
                                   "frequency the PTO is tuned to (as applied)"),
            "damping_N_s_per_m": var("time", bp[hold[sl]], "N s/m", "PTO damping Bp (applied)"),
            "stiffness_N_per_m": var("time", sp[hold[sl]], "N/m", "PTO stiffness Sp (applied)"),
            "energy_absorbed_J": var("time", ts[4, sl], "J", "cumulative absorbed energy"),
            "reactive_energy_J": var("time", ts[5, sl], "J", "cumulative net reactive energy"),
            "excitation_force_true_N": var("time_observer", fe_true, "N",
                                           "true excitation force at the observer's samples"),
            "excitation_force_estimate_N": var("time_observer", fe_hat, "N",
                                               "observer's estimate of the excitation force"),
            "omega_hat_controller_rad_s": var("time_controller", omega[:k_done], "rad/s",
                                              "frequency estimate at the controller samples"),
            "damping_controller_N_s_per_m": var("time_controller", bp[:k_done], "N s/m",
                                                "PTO damping computed at the controller "
                                                "samples"),
            "stiffness_controller_N_per_m": var("time_controller", sp[:k_done], "N/m",
                                                "PTO stiffness computed at the controller "
                                                "samples"),
        },
        coords={"time": ("time", t_sim[sl], {"units": "s"}),
                "time_observer": ("time_observer", t_obs, {"units": "s"}),
                "time_controller": ("time_controller", t_ctrl[:k_done], {"units": "s"})},
        attrs={"energy_sign_convention": "absorbed = integral of -f_damping * velocity"},
    )


__all__ = ["CLOSED_LOOP_ESTIMATORS", "ClosedLoopResult", "causal_span_s",
           "local_interpolation_taps", "simulate_closed_loop", "upsample_local",
           "CONTROLLERS"]
