"""Time-domain simulation of the heaving body with a frequency-tuned PTO, and its metrics.

Energy sign convention (README, "Physics and conventions"): the PTO force on the body is ``fp = f_damping +
f_spring`` (after saturation). Absorbed energy ``E = ∫ −f_damping ẋ dt`` (≥ 0 for Bp ≥ 0),
mean power ``P̄ = E / T``, instantaneous PTO power ``p = −fp ẋ``, PTO rating
``p2a = max|p| / P̄``, net reactive energy ``Er = ∫ −f_spring ẋ dt``, gross reactive energy
``∫ |f_spring ẋ| dt``, ``reactive_ratio = Er / E`` (= P̄r / P̄). Energy balance: ``∫ fe ẋ dt = ∫ −fp ẋ dt + ∫ (C z) ẋ dt + ΔE_stored``
with ``E_stored = ½ (m + A∞) ẋ² + ½ S x²``; its relative residual is reported.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from wectune.constants import DEFAULT_DT_S, DEFAULT_FMAX_N
from wectune.control import PTOSchedule
from wectune.control.pto import SATURATION_CODES
from wectune.errors import ParameterError
from wectune.sim import _kernel
from wectune.sim.discretise import discrete_system, state_space_for
from wectune.sim.resample import simulation_step, upsample_band_limited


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


_COMPILED: set[str] = set()


def _ensure_compiled(kernel: str) -> None:
    """Load (or compile) one kernel (``"run"`` or ``"run_batch"``) once per process, outside
    any timed section; a process loads only the kernels it uses."""
    if kernel in _COMPILED:
        return
    n = 3
    # The force comes from a (read-only) PreparedForce: numba types read-only arrays apart.
    if kernel == "run":
        _kernel.run(np.eye(n), np.zeros(n), np.zeros(n), np.zeros(n), _read_only(np.zeros(2)),
                    np.zeros(2), np.zeros(2), 0.1, math.inf, 1.0, math.inf, np.zeros((6, 0)), 0)
    else:
        _kernel.run_batch(np.eye(n), np.zeros(n), np.zeros(n), np.zeros(n),
                          _read_only(np.zeros(2)), _read_only(np.zeros(2, dtype=np.int64)),
                          np.zeros((1, 1)), np.zeros((1, 1)), 0.1, np.full(1, math.inf), 1.0,
                          math.inf, np.zeros(1, dtype=np.int64))
    _COMPILED.add(kernel)


def _force_series(fe, dt_s: float) -> tuple[np.ndarray, float, float]:
    """Values (N), sampling interval (s) and start time (s) of the excitation force."""
    from wectune.series import uniform_series

    if isinstance(fe, xr.DataArray):
        if "time" not in fe.coords:
            raise ParameterError("excitation force: DataArray needs a 'time' coordinate (s)")
        dt_s = None
    s = uniform_series(fe, dt_s, what="excitation force", data_error=ParameterError)
    return s.values, s.dt_s, s.t0_s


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


#: Bytes a simulation needs per simulation sample, at most: the upsampled force and its
#: spectrum, the time and hold arrays, and the time series a run may keep (position, velocity,
#: PTO force, energies), with headroom for the FFT's work arrays.
BYTES_PER_SIM_SAMPLE = 256


def _check_memory(n_sim: int, dt_s: float, duration_s: float) -> None:
    from wectune.resources import available_memory_bytes

    need = n_sim * BYTES_PER_SIM_SAMPLE
    have = available_memory_bytes()
    if have is not None and need > have:
        raise ParameterError(
            f"a simulation of {duration_s:g} s at a step of {dt_s:g} s ({n_sim} steps) needs "
            f"about {need / 2**30:.1f} GiB; {have / 2**30:.1f} GiB are available: use a "
            "larger step or a shorter record")


def _prepare(values: np.ndarray, dt_in: float, t0: float, dt_requested: float) -> PreparedForce:
    dt, factor = simulation_step(dt_in, dt_requested)
    _check_memory((values.size - 1) * factor + 1, dt, values.size * dt_in)
    t_in = t0 + dt_in * np.arange(values.size)
    fe_sim = upsample_band_limited(values, factor)
    t_sim = t0 + dt * np.arange(fe_sim.size)
    # Every factor-th simulation sample starts a new input sample (zero-order hold).
    hold = np.minimum(np.arange(fe_sim.size) // factor, t_in.size - 1)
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


def stroke_limit(db, stroke_limit_m: float | None) -> float:
    """The stroke limit of a run, m: the one given, else the body's draught (beyond it the
    body leaves or enters the water and linear theory does not hold); NaN when neither is
    known."""
    if stroke_limit_m is None:
        return float(getattr(db, "draught_m", math.nan))
    value = float(stroke_limit_m)
    if not (value > 0) or math.isnan(value):
        raise ParameterError(f"stroke_limit_m must be positive, got {stroke_limit_m!r}")
    return value


def simulate(fe, db, schedule: PTOSchedule, *, fmax_N: float | None = DEFAULT_FMAX_N,
             dt_s: float | None = None, rss=None, timeseries: bool = False,
             x_limit_m: float = DEFAULT_X_LIMIT_M,
             stroke_limit_m: float | None = None) -> SimulationResult:
    """Simulate the body in heave from rest under a PTO schedule.

    Parameters
    ----------
    fe : xarray.DataArray, array_like or PreparedForce
        Excitation force, N: a DataArray on a uniform ``time`` coordinate (s), an array
        already on the ``dt_s`` grid, or a :class:`PreparedForce` (:func:`prepare_force`,
        the same numbers without redoing the resampling on every call). A coarser force is
        upsampled band-limited.
    db : HydroDatabase
        Body and hydrodynamic coefficients.
    schedule : PTOSchedule
        The PTO gains (:func:`wectune.control.pto_gains` of a controller at an estimated
        frequency, or :meth:`PTOSchedule.custom`): a constant or a series on the force's
        input grid, each value held until the next input sample (zero-order hold, causal).
    fmax_N : float or None
        Saturation of the PTO force (PC) or of each term (RC), N; of the total force for the
        schedule's ``saturation`` ``total`` / ``soft`` (the constraint-aware laws); ``None``
        or ``inf`` for none.
    dt_s : float, optional
        Largest simulation step, s (default: the step a PreparedForce was prepared for, else
        ``DEFAULT_DT_S``). The step used is the largest one ≤ ``dt_s`` that divides the
        force's sampling interval (reported as ``metrics["dt_s"]``).
    rss : RadiationStateSpace, optional
        Radiation state-space; by default fitted once per database object and cached.
    timeseries : bool
        Also return time series (x, ẋ, fe, fp and its terms, ω̂, Bp, Sp, cumulative energies).
    x_limit_m : float
        |x| beyond which the run stops with status ``"diverged"``, m.
    stroke_limit_m : float, optional
        The stroke limit whose exceedance is reported (``stroke_exceedance_fraction``), m;
        default the body's draught (``db.draught_m``).

    Returns
    -------
    SimulationResult
        ``metrics`` holds the quantities of :data:`METRICS` (energies, extremes and counts of
        the run, with the units given there), ``status`` ("ok" / "diverged") and
        ``controller``. A diverged run has NaN energy metrics. Ratios to the incident wave
        power (CWR) are not the simulator's: :mod:`wectune.pipeline` forms them from the
        record's statistics.

    Raises
    ------
    ParameterError
        Bad schedule, fmax, step, or inputs of inconsistent length.
    """
    _ensure_compiled("run")
    start = time.perf_counter()
    fmax = math.inf if fmax_N is None else float(fmax_N)
    if not (fmax > 0) or math.isnan(fmax):
        raise ParameterError(f"fmax_N must be positive (or None for no saturation), got {fmax_N!r}")
    if not (math.isfinite(x_limit_m) and x_limit_m > 0):
        raise ParameterError(f"x_limit_m must be positive and finite, got {x_limit_m!r}")
    if not isinstance(schedule, PTOSchedule):
        raise ParameterError(f"simulate: schedule must be a PTOSchedule (wectune.control."
                             f"pto_gains), got {type(schedule).__name__}")
    force = _prepared(fe, dt_s)
    dt = force.dt_s
    fe_sim, t_sim, idx_in = force.fe_sim_N, force.t_sim_s, force.hold_index
    n_in = force.t_in_s.size
    bp = _on_input_grid(schedule.damping_N_s_per_m, n_in, "PTO damping")[idx_in]
    sp = _on_input_grid(schedule.stiffness_N_per_m, n_in, "PTO stiffness")[idx_in]
    omega_sim = _on_input_grid(schedule.omega_used_rad_s, n_in, "omega_hat")[idx_in]

    # Building the model (radiation fit, matrix exponential) is one-time, cached work like
    # loading the database: it is reported apart and kept out of elapsed_s.
    setup_start = time.perf_counter()
    rss = state_space_for(db, rss)
    sysd = discrete_system(db, rss, dt)
    setup_s = time.perf_counter() - setup_start
    n_t = fe_sim.size
    ts = np.zeros((6, n_t if timeseries else 0))
    x_stroke = stroke_limit(db, stroke_limit_m)
    status, n_done, acc, state = _kernel.run(sysd.phi, sysd.g0, sysd.g1, sysd.c_rad, fe_sim,
                                             bp, sp, dt, fmax, float(x_limit_m),
                                             _kernel_stroke(x_stroke), ts,
                                             SATURATION_CODES[schedule.saturation])
    metrics = _schedule_metrics(status, n_done, acc, state, sysd, t_sim, schedule, x_stroke)
    series = None
    if timeseries:
        series = _timeseries(ts, t_sim, fe_sim, bp, sp, omega_sim, n_done)
    metrics["model_setup_s"] = setup_s
    metrics["elapsed_s"] = time.perf_counter() - start - setup_s
    return SimulationResult(metrics, series)


def simulate_many(fe, db, runs, *, dt_s: float | None = None, rss=None,
                  x_limit_m: float = DEFAULT_X_LIMIT_M,
                  stroke_limit_m: float | None = None) -> list[SimulationResult]:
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
    dt_s, rss, x_limit_m, stroke_limit_m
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
    _ensure_compiled("run_batch")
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
    modes = np.zeros(n_runs, dtype=np.int64)
    bp_in = np.empty((n_in, n_runs))
    sp_in = np.empty((n_in, n_runs))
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
        modes[r] = SATURATION_CODES[schedule.saturation]
        where = f"simulate_many: run {r}: "
        bp_in[:, r] = _on_input_grid(schedule.damping_N_s_per_m, n_in, where + "PTO damping")
        sp_in[:, r] = _on_input_grid(schedule.stiffness_N_per_m, n_in,
                                     where + "PTO stiffness")
        schedules.append(schedule)
    setup_start = time.perf_counter()
    rss = state_space_for(db, rss)
    sysd = discrete_system(db, rss, dt)
    setup_s = time.perf_counter() - setup_start
    x_stroke = stroke_limit(db, stroke_limit_m)
    status, n_done, acc, state = _kernel.run_batch(
        sysd.phi, sysd.g0, sysd.g1, sysd.c_rad, force.fe_sim_N, force.hold_index, bp_in,
        sp_in, dt, fmax, float(x_limit_m), _kernel_stroke(x_stroke), modes)
    results = []
    for r, schedule in enumerate(schedules):
        m = _schedule_metrics(int(status[r]), int(n_done[r]), acc[r], state[:, r], sysd,
                              force.t_sim_s, schedule, x_stroke)
        m["model_setup_s"] = setup_s / n_runs
        results.append(SimulationResult(m, None))
    elapsed = (time.perf_counter() - start - setup_s) / n_runs
    for res in results:
        res.metrics["elapsed_s"] = elapsed
    return results


def _on_input_grid(values, n_in: int, what: str) -> np.ndarray:
    """A constant or a series on the force's input grid, as n_in values."""
    vals = np.asarray(values, dtype=float).reshape(-1)
    if vals.size == 1:
        return np.full(n_in, float(vals[0]))
    if vals.size == n_in:
        return vals
    raise ParameterError(f"{what}: {vals.size} samples, expected 1 or {n_in} (the force's "
                         "input grid)")


#: Every number :func:`simulate` reports: name -> (units, description). The one table of the
#: simulator's quantities; the pipeline's datasets take their ``units`` from it.
METRICS: dict[str, tuple[str, str]] = {
    "energy_absorbed_J": ("J", "absorbed energy, integral of -f_damping * velocity"),
    "mean_power_W": ("W", "mean absorbed power"),
    "p2a": ("1", "PTO rating: peak over mean absorbed power"),
    "max_force_N": ("N", "largest |PTO force|"),
    "max_power_W": ("W", "largest |instantaneous PTO power|"),
    "max_excursion_m": ("m", "largest |heave position|"),
    "max_velocity_m_s": ("m/s", "largest |heave velocity|"),
    "reactive_energy_net_J": ("J", "net reactive energy, integral of -f_spring * velocity"),
    "reactive_energy_gross_J": ("J", "gross reactive energy, integral of |f_spring * velocity|"),
    "reactive_ratio": ("1", "net reactive over absorbed energy"),
    "energy_excitation_J": ("J", "work of the excitation force"),
    "energy_radiated_J": ("J", "energy radiated away"),
    "energy_stored_change_J": ("J", "change of the stored (kinetic + potential) energy"),
    "energy_balance_rel_error": ("1", "relative residual of the energy balance"),
    "n_clamped": ("1", "PTO tuning frequencies clamped to the database grid or replaced"),
    "n_nonfinite": ("1", "non-finite PTO tuning frequencies (held from the last finite)"),
    "n_saturated_damping": ("1", "steps with the damping term (PC: the force; total or soft "
                                 "saturation: the total force) saturated"),
    "n_saturated_spring": ("1", "steps with the spring term saturated"),
    "diverged_at_s": ("s", "time the run diverged (NaN: it did not)"),
    "duration_s": ("s", "simulated duration"),
    "dt_s": ("s", "simulation step"),
    "n_steps": ("1", "simulation steps"),
    "stroke_limit_m": ("m", "stroke limit of the exceedance figure (default: the draught)"),
    "stroke_exceedance_fraction": ("1", "fraction of the time |x| exceeds the stroke limit "
                                        "(beyond the draught linear theory does not hold)"),
    "elapsed_s": ("s", "wall-clock time of the run (varies from run to run)"),
    "model_setup_s": ("s", "wall-clock time of the model set-up (varies from run to run)"),
}

#: Metrics that are NaN when a run diverges.
_ENERGY_METRICS = ("energy_absorbed_J", "mean_power_W", "p2a", "max_force_N", "max_power_W",
                   "max_excursion_m", "max_velocity_m_s", "reactive_energy_net_J",
                   "reactive_energy_gross_J", "reactive_ratio", "energy_excitation_J",
                   "energy_radiated_J", "energy_stored_change_J", "energy_balance_rel_error",
                   "stroke_exceedance_fraction")


def run_metrics(status: int, n_done: int, acc: np.ndarray, state: np.ndarray, sysd,
                t_sim: np.ndarray, *, controller: str, n_clamped: int, n_nonfinite: int,
                stroke_limit_m: float = math.nan) -> dict:
    """The metrics of :data:`METRICS` from a kernel's status, accumulators and final state.

    The one place the run's quantities are formed from what a step loop accumulated (the
    open-loop kernels here and the closed loop's, :mod:`wectune.sim.closed_loop`).

    Parameters
    ----------
    status, n_done : int
        The kernel's status and the number of samples it reached.
    acc : ndarray
        Its accumulators (``_kernel.ACC_*``).
    state : ndarray
        The final state (x, v, radiation states).
    sysd : DiscreteCummins
        The discretised body (step, inertia, stiffness).
    t_sim : ndarray
        Times of the simulation samples, s.
    controller : str
        The PTO law that ran.
    n_clamped, n_nonfinite : int
        Tuning frequencies clamped to the grid, and how many of them were non-finite.
    stroke_limit_m : float
        The stroke limit the kernel counted exceedances of, m (NaN: none known).
    """
    dt = sysd.dt_s
    n_t = t_sim.size
    duration = dt * (n_t - 1)
    m: dict = {
        "status": "ok" if status == _kernel.STATUS_OK else "diverged",
        "diverged_at_s": math.nan if status == _kernel.STATUS_OK else float(t_sim[n_done - 1]),
        "controller": controller,
        "dt_s": dt,
        "duration_s": duration,
        "n_steps": int(n_t - 1),
        "n_clamped": int(n_clamped),
        "n_nonfinite": int(n_nonfinite),
        "n_saturated_damping": int(acc[_kernel.ACC_N_SAT_DAMPING]),
        "n_saturated_spring": int(acc[_kernel.ACC_N_SAT_SPRING]),
        "stroke_limit_m": float(stroke_limit_m),
    }
    if status != _kernel.STATUS_OK:
        m.update({k: math.nan for k in _ENERGY_METRICS})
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
    m.update({
        "energy_absorbed_J": e_abs,
        "mean_power_W": p_mean,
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
        "stroke_exceedance_fraction": (float(acc[_kernel.ACC_N_OVER_STROKE]) / (n_t - 1)
                                       if math.isfinite(stroke_limit_m) and n_t > 1
                                       else math.nan),
    })
    return m


def _schedule_metrics(status, n_done, acc, state, sysd, t_sim, schedule, x_stroke) -> dict:
    return run_metrics(status, n_done, acc, state, sysd, t_sim, controller=schedule.controller,
                       n_clamped=schedule.n_clamped, n_nonfinite=schedule.n_nonfinite,
                       stroke_limit_m=x_stroke)


def _kernel_stroke(x_stroke: float) -> float:
    """The kernels' stroke threshold: none (``inf``) when the limit is unknown."""
    return x_stroke if math.isfinite(x_stroke) else math.inf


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
