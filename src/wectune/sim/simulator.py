"""Time-domain simulation of the heaving body with a frequency-tuned PTO, and its metrics.

Energy sign convention (README, "Physics and conventions"): the PTO force on the body is ``fp = f_damping +
f_spring`` (after saturation). Absorbed energy ``E = ∫ −f_damping ẋ dt`` (≥ 0 for Bp ≥ 0),
mean power ``P̄ = E / T``, instantaneous PTO power ``p = −fp ẋ``, PTO rating
``p2a = max|p| / P̄``, net reactive energy ``Er = ∫ −f_spring ẋ dt``, gross reactive energy
``∫ |f_spring ẋ| dt``, ``reactive_ratio = Er / E`` (= P̄r / P̄), capture width ratio
``CWR = P̄ / (2 r Pζ)``. Energy balance: ``∫ fe ẋ dt = ∫ −fp ẋ dt + ∫ (C z) ẋ dt + ΔE_stored``
with ``E_stored = ½ (m + A∞) ẋ² + ½ S x²``; its relative residual is reported.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from wectune.control import PTOSchedule, pto_gains
from wectune.errors import ParameterError
from wectune.sim import _kernel
from wectune.sim.discretise import discrete_system, state_space_for
from wectune.sim.resample import hold_indices, simulation_step, upsample_band_limited

#: Default saturation of the PTO force (PC) or of each PTO term (RC), N.
DEFAULT_FMAX_N = 5e5

#: Default upper bound of the simulation step, s.
DEFAULT_DT_S = 0.1

#: |x| beyond which a run is declared diverged, m (a physically meaningless excursion).
DEFAULT_X_LIMIT_M = 1e4


@dataclass
class SimulationResult:
    """Outcome of :func:`simulate`.

    Attributes
    ----------
    metrics : dict
        Scalars (see :func:`simulate`); ``status`` is ``"ok"`` or ``"diverged"``.
    timeseries : xarray.Dataset or None
        Time series on the simulation grid when requested.
    """

    metrics: dict
    timeseries: xr.Dataset | None = field(default=None)

    @property
    def ok(self) -> bool:
        """True when the run reached the end of the record."""
        return self.metrics["status"] == "ok"


_COMPILED = False


def _ensure_compiled() -> None:
    """Load (or compile) the kernel once per process, outside any timed section."""
    global _COMPILED
    if _COMPILED:
        return
    n = 3
    # The force comes from a (read-only) PreparedForce: numba types read-only arrays apart.
    _kernel.run(np.eye(n), np.zeros(n), np.zeros(n), np.zeros(n), _read_only(np.zeros(2)),
                np.zeros(2), np.zeros(2), 0.1, math.inf, 1.0, np.zeros((6, 0)))
    _kernel.run_batch(np.eye(n), np.zeros(n), np.zeros(n), np.zeros(n),
                      _read_only(np.zeros(2)), _read_only(np.zeros(2, dtype=np.int64)),
                      np.zeros((1, 1)), np.zeros((1, 1)), 0.1, np.full(1, math.inf), 1.0)
    _COMPILED = True


def _force_series(fe, dt_s: float) -> tuple[np.ndarray, float, float]:
    """Values (N), sampling interval (s) and start time (s) of the excitation force."""
    if isinstance(fe, xr.DataArray):
        if "time" not in fe.coords:
            raise ParameterError("excitation force: DataArray needs a 'time' coordinate (s)")
        t = np.asarray(fe["time"].values, dtype=float)
        values = np.asarray(fe.values, dtype=float).reshape(-1)
        if t.size != values.size:
            raise ParameterError("excitation force: must be one-dimensional along 'time'")
        if t.size < 2:
            raise ParameterError("excitation force: needs at least two samples")
        steps = np.diff(t)
        dt_in = float(np.median(steps))
        if not (dt_in > 0 and np.all(np.abs(steps - dt_in) <= 1e-6 * dt_in)):
            raise ParameterError("excitation force: the time coordinate must be uniform and "
                                 "increasing")
        t0 = float(t[0])
    else:
        values = np.asarray(fe, dtype=float).reshape(-1)
        if values.size < 2:
            raise ParameterError("excitation force: needs at least two samples")
        dt_in, t0 = float(dt_s), 0.0
    if not np.all(np.isfinite(values)):
        bad = int(np.count_nonzero(~np.isfinite(values)))
        raise ParameterError(f"excitation force: {bad} non-finite sample(s)")
    return values, dt_in, t0


def _read_only(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class PreparedForce:
    """An excitation force already put on the simulation grid, for many :func:`simulate` calls.

    Made by :func:`prepare_force`. Validating the force, choosing the step and the
    band-limited upsampling depend only on the force and the requested step, not on the PTO,
    so a study that simulates one record under many estimators, controllers and limits does
    them once. The arrays are read-only: a prepared force cannot change under its users.

    Attributes
    ----------
    values_N : ndarray
        The force at its input samples, N.
    dt_in_s : float
        Input sampling interval, s.
    t0_s : float
        Time of the first sample, s.
    dt_requested_s : float
        The largest step asked for, s.
    dt_s : float
        Simulation step (largest ≤ ``dt_requested_s`` dividing ``dt_in_s``), s.
    factor : int
        ``dt_in_s / dt_s``.
    fe_sim_N : ndarray
        The force on the simulation grid, N.
    t_in_s, t_sim_s : ndarray
        Input and simulation times, s.
    hold_index : ndarray
        For each simulation sample, the index of the input sample held there (zero-order
        hold of a series given on the force's grid).
    """

    values_N: np.ndarray
    dt_in_s: float
    t0_s: float
    dt_requested_s: float
    dt_s: float
    factor: int
    fe_sim_N: np.ndarray
    t_in_s: np.ndarray
    t_sim_s: np.ndarray
    hold_index: np.ndarray

    @property
    def n_sim(self) -> int:
        """Number of simulation samples."""
        return int(self.fe_sim_N.size)


def prepare_force(fe, dt_s: float = DEFAULT_DT_S) -> PreparedForce:
    """Validate an excitation force and put it on the simulation grid once.

    Parameters
    ----------
    fe : xarray.DataArray or array_like
        Excitation force, N, as for :func:`simulate` (a DataArray on a uniform ``time``
        coordinate in s, or an array already on the ``dt_s`` grid).
    dt_s : float
        Largest simulation step, s.

    Returns
    -------
    PreparedForce
        To pass as ``fe`` to :func:`simulate`; the results are identical to passing ``fe``.

    Raises
    ------
    ParameterError
        A force without a uniform time coordinate, with fewer than two samples or with
        non-finite samples; a non-positive step.
    """
    values, dt_in, t0 = _force_series(fe, dt_s)
    return _prepare(values, dt_in, t0, float(dt_s))


def _prepare(values: np.ndarray, dt_in: float, t0: float, dt_requested: float) -> PreparedForce:
    dt, factor = simulation_step(dt_in, dt_requested)
    t_in = t0 + dt_in * np.arange(values.size)
    fe_sim = upsample_band_limited(values, factor)
    t_sim = t0 + dt * np.arange(fe_sim.size)
    hold = _hold_map(t_in, t_in, factor, fe_sim.size, t_sim)
    return PreparedForce(_read_only(values.copy()), dt_in, t0, dt_requested, dt, factor,
                         _read_only(fe_sim), _read_only(t_in), _read_only(t_sim),
                         _read_only(hold))


def _prepared(fe, dt_s: float | None) -> PreparedForce:
    """The prepared force for a call: ``fe`` itself when it was prepared for this step."""
    if isinstance(fe, PreparedForce):
        if dt_s is None or float(dt_s) == fe.dt_requested_s:
            return fe
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ParameterError(f"dt_s must be positive and finite, got {dt_s!r}")
        return _prepare(fe.values_N, fe.dt_in_s, fe.t0_s, float(dt_s))
    return prepare_force(fe, DEFAULT_DT_S if dt_s is None else dt_s)


def _estimate_series(omega_hat, t_in: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Times (s) and values (rad/s) of the frequency estimate."""
    if isinstance(omega_hat, xr.Dataset):
        if "omega_rad_s" not in omega_hat:
            raise ParameterError("omega_hat: Dataset has no 'omega_rad_s' variable")
        omega_hat = omega_hat["omega_rad_s"]
    if isinstance(omega_hat, xr.DataArray) and omega_hat.ndim == 1:
        if "time" not in omega_hat.coords:
            raise ParameterError("omega_hat: DataArray needs a 'time' coordinate (s)")
        t = np.asarray(omega_hat["time"].values, dtype=float)
        if np.any(np.diff(t) <= 0):
            raise ParameterError("omega_hat: the time coordinate must be increasing")
        return t, np.asarray(omega_hat.values, dtype=float)
    w = np.asarray(omega_hat, dtype=float)
    if w.ndim == 0:
        return t_in[:1], w.reshape(1)
    w = w.reshape(-1)
    if w.size != t_in.size:
        raise ParameterError(f"omega_hat: {w.size} samples but the excitation force has "
                             f"{t_in.size}; give a constant, an array on the force's grid or "
                             "a DataArray with a 'time' coordinate")
    return t_in, w


def _hold_map(t_est: np.ndarray, t_in: np.ndarray, factor: int, n_sim: int,
              t_sim: np.ndarray) -> np.ndarray:
    """Index into the estimate series of the estimate held at each simulation sample."""
    if t_est.size == t_in.size and (t_est is t_in or np.array_equal(t_est, t_in)):
        # Estimates on the force's grid: every factor-th simulation sample starts a new one.
        return np.minimum(np.arange(n_sim) // factor, t_in.size - 1)
    return hold_indices(t_est, t_sim)


def _estimate_hold(force: PreparedForce, t_est: np.ndarray) -> np.ndarray:
    """Hold map of an estimate series onto the simulation grid (the force's own if equal)."""
    t_in = force.t_in_s
    if t_est is t_in or (t_est.size == t_in.size and np.array_equal(t_est, t_in)):
        return force.hold_index
    return hold_indices(t_est, force.t_sim_s)


def _on_grid(values, idx_est: np.ndarray, idx_in: np.ndarray, n_est: int, n_in: int,
             what: str) -> np.ndarray:
    """Expand a constant or a series on the estimate (or force) grid onto the simulation grid."""
    vals = np.asarray(values, dtype=float).reshape(-1)
    if vals.size == 1:
        return np.full(idx_in.size, float(vals[0]))
    if vals.size == n_est:
        return np.ascontiguousarray(vals[idx_est])
    if vals.size == n_in:
        return np.ascontiguousarray(vals[idx_in])
    raise ParameterError(f"{what}: {vals.size} samples, expected 1, {n_est} or {n_in}")


def _nan_metrics() -> dict:
    keys = ("energy_absorbed_J", "mean_power_W", "cwr", "p2a", "max_force_N",
            "max_power_W", "max_excursion_m", "max_velocity_m_s", "reactive_energy_net_J",
            "reactive_energy_gross_J", "reactive_ratio", "energy_excitation_J",
            "energy_radiated_J", "energy_stored_change_J", "energy_balance_rel_error")
    return {k: math.nan for k in keys}


def simulate(fe, db, controller: str = "passive", omega_hat=None, fmax_N: float | None = DEFAULT_FMAX_N,
             dt_s: float | None = None, rss=None, wave_power_W_per_m: float | None = None,
             timeseries: bool = False, schedule: PTOSchedule | None = None,
             x_limit_m: float = DEFAULT_X_LIMIT_M) -> SimulationResult:
    """Simulate the body in heave under a PTO tuned to ω̂(t), from rest.

    Parameters
    ----------
    fe : xarray.DataArray, array_like or PreparedForce
        Excitation force, N: a DataArray on a uniform ``time`` coordinate (s), an array
        already on the ``dt_s`` grid, or a :class:`PreparedForce` (:func:`prepare_force`,
        the same numbers without redoing the resampling on every call). A coarser force is
        upsampled band-limited.
    db : HydroDatabase
        Body and hydrodynamic coefficients.
    controller : {"passive", "reactive"}
        PTO law (:func:`wectune.control.pto_gains`).
    omega_hat : float, array_like, xarray.DataArray or xarray.Dataset
        Estimated frequency, rad/s: a constant, an array on the force's input grid, or a series
        with a ``time`` coordinate (e.g. an estimator's output Dataset). Held constant until
        the next estimate (zero-order hold, causal).
    fmax_N : float or None
        Saturation of the PTO force (PC) or of each term (RC), N; ``None`` or ``inf`` for none.
    dt_s : float, optional
        Largest simulation step, s (default: the step a PreparedForce was prepared for, else
        ``DEFAULT_DT_S``). The step used is the largest one ≤ ``dt_s`` that divides the
        force's sampling interval (reported as ``metrics["dt_s"]``).
    rss : RadiationStateSpace, optional
        Radiation state-space; by default fitted once per database object and cached.
    wave_power_W_per_m : float, optional
        Incident wave power per metre of crest, W/m, for the CWR (NaN without it).
    timeseries : bool
        Also return time series (x, ẋ, fe, fp and its terms, ω̂, Bp, Sp, cumulative energies).
    schedule : PTOSchedule, optional
        Gains given directly instead of ``controller`` + ``omega_hat`` (constant or on the
        force's input grid). ``schedule=pto_gains(controller, w, db)`` gives the same result
        as ``controller=controller, omega_hat=w`` for ``w`` on the force's grid, so gains can
        be computed once and reused across PTO limits.
    x_limit_m : float
        |x| beyond which the run stops with status ``"diverged"``, m.

    Returns
    -------
    SimulationResult
        ``metrics`` holds: cwr, energy_absorbed_J, mean_power_W, wave_power_W_per_m, p2a,
        max_force_N, max_power_W, max_excursion_m, max_velocity_m_s, reactive_energy_net_J,
        reactive_energy_gross_J, reactive_ratio, energy_excitation_J, energy_radiated_J,
        energy_stored_change_J, energy_balance_rel_error, n_clamped, n_nonfinite,
        n_saturated_damping, n_saturated_spring, status ("ok" / "diverged"),
        diverged_at_s, duration_s, dt_s, n_steps, controller, fmax_N, elapsed_s (wall time of
        this call, excluding the one-time kernel load and model set-up), model_setup_s (the
        radiation fit and discretisation when not cached). A diverged run has NaN energy
        metrics.

    Raises
    ------
    ParameterError
        Bad controller, fmax, step, or inputs of inconsistent length.
    """
    _ensure_compiled()
    start = time.perf_counter()
    fmax = math.inf if fmax_N is None else float(fmax_N)
    if not (fmax > 0) or math.isnan(fmax):
        raise ParameterError(f"fmax_N must be positive (or None for no saturation), got {fmax_N!r}")
    if not (math.isfinite(x_limit_m) and x_limit_m > 0):
        raise ParameterError(f"x_limit_m must be positive and finite, got {x_limit_m!r}")
    force = _prepared(fe, dt_s)
    dt = force.dt_s
    fe_sim, t_in, t_sim, idx_in = force.fe_sim_N, force.t_in_s, force.t_sim_s, force.hold_index

    if schedule is None:
        if omega_hat is None:
            raise ParameterError("simulate: give omega_hat (or a PTO schedule)")
        t_est, w_est = _estimate_series(omega_hat, t_in)
        schedule = pto_gains(controller, w_est, db)
        idx_est = _estimate_hold(force, t_est)
    else:
        # Gains given directly are a constant or a series on the force's grid; the frequency
        # they were tuned to (NaN for custom gains) is carried through for the metrics.
        t_est, idx_est = t_in, idx_in
        controller = schedule.controller
    bp = _on_grid(schedule.damping_N_s_per_m, idx_est, idx_in, t_est.size, t_in.size,
                  "PTO damping")
    sp = _on_grid(schedule.stiffness_N_per_m, idx_est, idx_in, t_est.size, t_in.size,
                  "PTO stiffness")
    omega_sim = _on_grid(schedule.omega_used_rad_s, idx_est, idx_in, t_est.size, t_in.size,
                         "omega_hat")

    # Building the model (radiation fit, matrix exponential) is one-time, cached work like
    # loading the database: it is reported apart and kept out of elapsed_s.
    setup_start = time.perf_counter()
    rss = state_space_for(db, rss)
    sysd = discrete_system(db, rss, dt)
    setup_s = time.perf_counter() - setup_start
    n_t = fe_sim.size
    ts = np.zeros((6, n_t if timeseries else 0))
    status, n_done, acc, state = _kernel.run(sysd.phi, sysd.g0, sysd.g1, sysd.c_rad, fe_sim,
                                             bp, sp, dt, fmax, float(x_limit_m), ts)
    metrics = _metrics(status, n_done, acc, state, sysd, dt, n_t, t_sim, schedule,
                       wave_power_W_per_m, controller, fmax, omega_sim)
    series = None
    if timeseries:
        series = _timeseries(ts, t_sim, fe_sim, bp, sp, omega_sim, n_done)
    metrics["model_setup_s"] = setup_s
    metrics["elapsed_s"] = time.perf_counter() - start - setup_s
    return SimulationResult(metrics, series)


def simulate_many(fe, db, runs, *, dt_s: float | None = None, rss=None,
                  wave_power_W_per_m: float | None = None,
                  x_limit_m: float = DEFAULT_X_LIMIT_M) -> list[SimulationResult]:
    """Simulate several PTO settings on one excitation force in one compiled pass.

    Each result is bit-identical to ``simulate(fe, db, schedule=schedule, fmax_N=fmax_N,
    ...)`` for its run (the batched kernel does the same arithmetic per run, vectorised
    across runs); a record's 16 combinations take about 0.4× the time of 16 calls. No time
    series: use :func:`simulate` with ``timeseries=True`` for the run that needs them.

    Parameters
    ----------
    fe : xarray.DataArray, array_like or PreparedForce
        Excitation force, N, as for :func:`simulate`.
    db : HydroDatabase
        Body and hydrodynamic coefficients.
    runs : sequence of (PTOSchedule, float or None)
        Per run: the PTO gains (a constant or a series on the force's input grid,
        :func:`wectune.control.pto_gains`) and the saturation ``fmax_N`` of the PTO force
        (PC) or of each term (RC), N (``None`` or ``inf`` for none).
    dt_s, rss, wave_power_W_per_m, x_limit_m
        As for :func:`simulate`.

    Returns
    -------
    list of SimulationResult
        One per run, in order, with the metrics of :func:`simulate`. ``elapsed_s`` is each
        run's share (1/R) of the batch's wall time.

    Raises
    ------
    ParameterError
        Bad fmax, step, limit, or gains of the wrong length (naming the run).
    """
    _ensure_compiled()
    start = time.perf_counter()
    runs = list(runs)
    if not (math.isfinite(x_limit_m) and x_limit_m > 0):
        raise ParameterError(f"x_limit_m must be positive and finite, got {x_limit_m!r}")
    force = _prepared(fe, dt_s)
    dt = force.dt_s
    n_in = force.t_in_s.size
    n_runs = len(runs)
    if n_runs == 0:
        return []
    fmax = np.empty(n_runs)
    bp_in = np.empty((n_in, n_runs))
    sp_in = np.empty((n_in, n_runs))
    omega_means = []
    schedules = []
    for r, (schedule, fmax_N) in enumerate(runs):
        if not isinstance(schedule, PTOSchedule):
            raise ParameterError(f"simulate_many: run {r}: expected a PTOSchedule, got "
                                 f"{type(schedule).__name__}")
        f = math.inf if fmax_N is None else float(fmax_N)
        if not (f > 0) or math.isnan(f):
            raise ParameterError(f"simulate_many: run {r}: fmax_N must be positive (or None "
                                 f"for no saturation), got {fmax_N!r}")
        fmax[r] = f
        bp_in[:, r] = _on_input_grid(schedule.damping_N_s_per_m, n_in, r, "PTO damping")
        sp_in[:, r] = _on_input_grid(schedule.stiffness_N_per_m, n_in, r, "PTO stiffness")
        omega = _on_input_grid(schedule.omega_used_rad_s, n_in, r, "omega_hat")
        # The mean over the simulation samples, as simulate() reports it.
        omega_sim = omega[force.hold_index]
        omega_means.append(omega_sim)
        schedules.append(schedule)
    setup_start = time.perf_counter()
    rss = state_space_for(db, rss)
    sysd = discrete_system(db, rss, dt)
    setup_s = time.perf_counter() - setup_start
    n_t = force.fe_sim_N.size
    status, n_done, acc, state = _kernel.run_batch(
        sysd.phi, sysd.g0, sysd.g1, sysd.c_rad, force.fe_sim_N, force.hold_index, bp_in,
        sp_in, dt, fmax, float(x_limit_m))
    results = []
    for r, schedule in enumerate(schedules):
        m = _metrics(int(status[r]), int(n_done[r]), acc[r], state[:, r], sysd, dt, n_t,
                     force.t_sim_s, schedule, wave_power_W_per_m, schedule.controller,
                     float(fmax[r]), omega_means[r])
        m["model_setup_s"] = setup_s / n_runs
        results.append(SimulationResult(m, None))
    elapsed = (time.perf_counter() - start - setup_s) / n_runs
    for res in results:
        res.metrics["elapsed_s"] = elapsed
    return results


def _on_input_grid(values, n_in: int, run: int, what: str) -> np.ndarray:
    """A constant or a series on the force's input grid, as n_in values."""
    vals = np.asarray(values, dtype=float).reshape(-1)
    if vals.size == 1:
        return np.full(n_in, float(vals[0]))
    if vals.size == n_in:
        return vals
    raise ParameterError(f"simulate_many: run {run}: {what}: {vals.size} samples, expected 1 "
                         f"or {n_in} (the force's input grid)")


def _metrics(status, n_done, acc, state, sysd, dt, n_t, t_sim, schedule, wave_power,
             controller, fmax, omega_sim) -> dict:
    duration = dt * (n_t - 1)
    m: dict = {
        "status": "ok" if status == _kernel.STATUS_OK else "diverged",
        "diverged_at_s": math.nan if status == _kernel.STATUS_OK else float(t_sim[n_done - 1]),
        "controller": controller,
        "fmax_N": fmax if math.isfinite(fmax) else None,
        "dt_s": dt,
        "duration_s": duration,
        "n_steps": int(n_t - 1),
        "n_clamped": int(schedule.n_clamped),
        "n_nonfinite": int(schedule.n_nonfinite),
        "n_saturated_damping": int(acc[_kernel.ACC_N_SAT_DAMPING]),
        "n_saturated_spring": int(acc[_kernel.ACC_N_SAT_SPRING]),
        "omega_hat_mean_rad_s": float(np.mean(omega_sim)) if np.isfinite(omega_sim).all()
        else math.nan,
        "wave_power_W_per_m": math.nan if wave_power is None else float(wave_power),
    }
    if status != _kernel.STATUS_OK:
        m.update(_nan_metrics())
        return m
    e_abs = float(acc[_kernel.ACC_E_ABSORBED])
    e_r = float(acc[_kernel.ACC_E_REACTIVE])
    p_mean = e_abs / duration
    x, v = float(state[0]), float(state[1])
    stored = 0.5 * sysd.inertia_kg * v * v + 0.5 * sysd.stiffness_N_per_m * x * x
    e_exc = float(acc[_kernel.ACC_E_EXCITATION])
    e_rad = float(acc[_kernel.ACC_E_RADIATED])
    residual = e_exc - (e_abs + e_r + e_rad + stored)
    scale = max(abs(e_exc), abs(e_abs) + abs(e_r) + abs(e_rad) + abs(stored))
    width = 2.0 * sysd.radius_m
    m.update({
        "energy_absorbed_J": e_abs,
        "mean_power_W": p_mean,
        "cwr": p_mean / (width * m["wave_power_W_per_m"]) if wave_power else math.nan,
        "p2a": float(acc[_kernel.ACC_MAX_POWER]) / p_mean if p_mean > 0 else math.nan,
        "max_force_N": float(acc[_kernel.ACC_MAX_FORCE]),
        "max_power_W": float(acc[_kernel.ACC_MAX_POWER]),
        "max_excursion_m": float(acc[_kernel.ACC_MAX_X]),
        "max_velocity_m_s": float(acc[_kernel.ACC_MAX_V]),
        "reactive_energy_net_J": e_r,
        "reactive_energy_gross_J": float(acc[_kernel.ACC_E_REACTIVE_GROSS]),
        "reactive_ratio": e_r / e_abs if e_abs > 0 else math.nan,
        "energy_excitation_J": e_exc,
        "energy_radiated_J": e_rad,
        "energy_stored_change_J": stored,
        "energy_balance_rel_error": residual / scale if scale > 0 else 0.0,
    })
    return m


def _timeseries(ts, t_sim, fe_sim, bp, sp, omega_sim, n_done) -> xr.Dataset:
    sl = slice(0, n_done)
    coords = {"time": ("time", t_sim[sl], {"units": "s"})}

    def var(values, units, long_name):
        return ("time", np.array(values[sl], dtype=float),
                {"units": units, "long_name": long_name})

    return xr.Dataset(
        {
            "position_m": var(ts[0], "m", "heave position x"),
            "velocity_m_s": var(ts[1], "m/s", "heave velocity"),
            "excitation_force_N": var(fe_sim, "N", "excitation force fe"),
            "pto_force_N": var(ts[2] + ts[3], "N", "PTO force fp (after saturation)"),
            "pto_damping_force_N": var(ts[2], "N", "damping term of the PTO force"),
            "pto_spring_force_N": var(ts[3], "N", "spring term of the PTO force"),
            "omega_hat_rad_s": var(omega_sim, "rad/s", "frequency the PTO is tuned to (held)"),
            "damping_N_s_per_m": var(bp, "N s/m", "PTO damping Bp"),
            "stiffness_N_per_m": var(sp, "N/m", "PTO stiffness Sp"),
            "energy_absorbed_J": var(ts[4], "J", "cumulative absorbed energy"),
            "reactive_energy_J": var(ts[5], "J", "cumulative net reactive energy"),
        },
        coords=coords,
        attrs={"energy_sign_convention": "absorbed = integral of -f_damping * velocity"},
    )
