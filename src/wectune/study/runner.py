"""The per-record unit of work of a study, and the study runner over records.

:func:`run_record` runs every combination estimator × controller × constraint on one record:
the excitation force, the spectral statistics and each estimate are computed once and reused
by all the simulations. It is a pure function of its inputs (record, configuration, database,
radiation state-space): deterministic, with picklable inputs and outputs, so the study runner
(processes on this machine) and the sweeps (Dask workers) get identical numbers from it.

:func:`run_records` runs many records on a process pool with a progress bar and a per-record
cache on disk (keyed by the record's content hash, the configuration, the database and the
code), so a re-run computes only what changed.
"""
from __future__ import annotations

import contextlib
import hashlib
import math
import os
import pickle
import signal
import sys
import time
import warnings
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any, Callable

import numpy as np
import xarray as xr

from wectune.errors import DataError, ParameterError, WectuneError
from wectune.study.config import EstimatorSpec, StudyConfig
from wectune.study.results import ESTIMATE_STATS, SEA_STATE_STATS, metric_units

#: Common frequency grid of the spectra stored with each record, rad/s.
SPECTRUM_OMEGA_RAD_S = np.round(np.arange(0.01, 4.0 + 1e-9, 0.01), 6)

#: Metrics of the simulator that are not numbers per run (kept elsewhere or redundant).
_NON_NUMERIC = {"status", "controller", "fmax_N"}


@dataclass
class RecordResult:
    """All combinations of one record.

    Attributes
    ----------
    label : str
        The record's ``sea_state`` label.
    dataset : xr.Dataset
        Dims estimator × controller × constraint: every numeric metric of the simulator and
        ``status``; ``omega_hat_mean``/``_p05``/``_p95`` and ``n_clamped`` over estimator;
        the record's statistics as scalars; ``wave_spectrum`` and ``force_spectrum`` over
        ``omega``; attrs ``record_hash``, ``source``, ``mean_after_s``.
    detail : xr.Dataset or None
        Time series for the figures (when asked for): ``omega_hat`` (estimator, time), the
        HHT's ``hht_omega``/``hht_amplitude`` (time), and for one combination (reactive,
        most constrained) ``excitation_force_N``, ``position_m``, ``pto_force_N``,
        ``energy_absorbed_cum_J``, ``energy_reactive_cum_J`` over (estimator, time_sim).
    """

    label: str
    dataset: xr.Dataset
    detail: xr.Dataset | None = None


def default_label(source: str) -> str:
    """A short sea-state label from a record source (``builtin:S1`` -> ``S1``)."""
    if source.startswith("builtin:"):
        return source[len("builtin:"):]
    path, _, block = source.partition("#")
    stem = Path(path).name
    for suffix in (".gz", ".csv", ".raw", ".nc", ".txt", ".dat"):
        if stem.lower().endswith(suffix):
            stem = stem[: -len(suffix)]
    return f"{stem}#{block}" if block else stem


# ---------------------------------------------------------------------------------------------
# estimates


@dataclass
class _Estimate:
    omega: object                 # float (constant) or xr.Dataset (estimator output)
    stats: dict                   # omega_hat_mean / _p05 / _p95, n_clamped
    error: str | None = None      # why there is no estimate


def _estimate(spec: EstimatorSpec, fe: xr.DataArray, dt_s: float, stats: dict,
              mean_after_s: float) -> _Estimate:
    """Run one estimator on the force (or take the constant), with its summary statistics."""
    if spec.method == "constant":
        value = float(spec.value_rad_s if spec.value_rad_s is not None else stats[spec.at])
        if not (math.isfinite(value) and value > 0):
            return _Estimate(value, _nan_estimate_stats(),
                             f"constant {spec.at}: not a positive frequency ({value!r})")
        return _Estimate(value, {"omega_hat_mean": value, "omega_hat_p05": value,
                                 "omega_hat_p95": value, "n_clamped": 0})
    from wectune.estimators import make_estimator, summarise

    try:
        out = make_estimator(spec.method, **spec.params).estimate(fe, dt_s)
    except (DataError, ParameterError) as exc:
        return _Estimate(math.nan, _nan_estimate_stats(), f"estimator failed: {exc}")
    omega = out["omega_rad_s"].values
    time_s = out["time"].values
    s = summarise(omega, time_s, mean_after_s)
    return _Estimate(out, {"omega_hat_mean": s["mean"], "omega_hat_p05": s["p05"],
                           "omega_hat_p95": s["p95"],
                           "n_clamped": int(out.attrs.get("n_clamped", 0))})


def _nan_estimate_stats() -> dict:
    return {"omega_hat_mean": math.nan, "omega_hat_p05": math.nan, "omega_hat_p95": math.nan,
            "n_clamped": 0}


# ---------------------------------------------------------------------------------------------
# the unit of work


def _detail_combination(cfg: StudyConfig) -> tuple[str, str]:
    """The (controller, constraint) whose time series the figures show: the paper's
    constrained reactive control, or the nearest the configuration has."""
    controller = "reactive" if "reactive" in cfg.controllers else cfg.controllers[-1]
    finite = [(k.fmax_N, k.name) for k in cfg.constraints if k.fmax_N is not None]
    constraint = min(finite)[1] if finite else cfg.constraints[0].name
    return controller, constraint


@contextlib.contextmanager
def _fft_grid_is_meant_to_leave_the_database():
    """Silence only the database's out-of-grid warning for the spectra and the force.

    A record's FFT/Welch grid runs from ω = 0 to its Nyquist frequency (4.02 rad/s at
    1.28 Hz), beyond any database grid by construction; the database's documented rule
    (He clamped below the grid, 0 above) is the intended behaviour there, so the warning
    carries no information for a study. Every other warning still shows.
    """
    from wectune.hydro.database import OutOfGridWarning

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=OutOfGridWarning)
        yield


def _spectra(sp: xr.Dataset) -> dict[str, tuple]:
    """The record's wave and force spectra on the study's fixed ω grid (for the figures)."""
    omega = sp["omega"].values
    out = {}
    for src, dst in (("wave_density", "wave_spectrum"), ("force_density", "force_spectrum")):
        values = np.interp(SPECTRUM_OMEGA_RAD_S, omega, sp[src].values, left=0.0, right=0.0)
        out[dst] = (("omega",), values, {"units": sp[src].attrs.get("units", ""),
                                         "long_name": sp[src].attrs.get("long_name", dst)})
    return out


def run_record(record, cfg: StudyConfig, db, rss, *, label: str | None = None,
               detail: bool = False) -> RecordResult:
    """Run every estimator × controller × constraint combination on one record.

    Parameters
    ----------
    record : SeaRecord
        The sea record (elevation, m).
    cfg : StudyConfig
        The study configuration (estimators, controllers, constraints, dt, mean_after_s).
    db : HydroDatabase
        Hydrodynamic database of the body.
    rss : RadiationStateSpace
        Radiation state-space of ``db``.
    label : str, optional
        The record's sea-state label (default from its source).
    detail : bool
        Also return the time series the figures need (estimates, Hilbert spectrum of the
        dominant IMF, fe / x / fp and cumulative energies of one combination).

    Returns
    -------
    RecordResult

    Notes
    -----
    The excitation force is computed once on the record's grid (the estimators see what a
    controller measuring at the buoy's rate sees) and the simulator resamples it to ``dt_s``.
    An estimator that fails on this record (e.g. a constant signal) gives status
    ``"estimator failed: ..."`` and NaN metrics for its combinations; a diverged simulation
    keeps the simulator's status. Nothing here is random: the same inputs give the same
    numbers.
    """
    from wectune.control import pto_gains
    from wectune.sim import prepare_force, simulate, simulate_many
    from wectune.waves import excitation_force
    from wectune.waves.spectra import spectrum, spectrum_statistics

    label = label or default_label(record.source)
    with _fft_grid_is_meant_to_leave_the_database():
        sp = spectrum(record, db)            # one Welch estimate for statistics and figures
        depth = math.inf if cfg.water_depth_m is None else cfg.water_depth_m
        stats = spectrum_statistics(sp, water_depth_m=depth)
        fe = excitation_force(record, db)
        spectra = _spectra(sp)
    duration = float(record.duration_s)
    mean_after = min(cfg.mean_after_s, 0.5 * duration)
    estimates = {e.name: _estimate(e, fe, record.dt_s, stats, mean_after)
                 for e in cfg.estimators}
    ts_combo = _detail_combination(cfg) if detail else None

    # The force goes onto the simulation grid once, the gains of each estimator ×
    # controller are computed once for all constraints, and the runs go through the
    # simulator in one batch (bit-identical to one call each, 2.5× cheaper for 16 runs).
    # Only the runs whose time series the figures need are simulated on their own.
    force = prepare_force(fe, cfg.dt_s)
    wave_power = stats["wave_power_W_per_m"]
    metrics: dict[tuple, dict] = {}
    series: dict[str, xr.Dataset] = {}
    batch: list[tuple[tuple, Any, float | None]] = []
    for e in cfg.estimators:
        est = estimates[e.name]
        for c in cfg.controllers:
            if est.error is not None:
                for k in cfg.constraints:
                    metrics[(e.name, c, k.name)] = {"status": est.error}
                continue
            omega = (est.omega["omega_rad_s"].values if isinstance(est.omega, xr.Dataset)
                     else est.omega)
            gains = pto_gains(c, omega, db)
            for k in cfg.constraints:
                if ts_combo == (c, k.name):
                    res = simulate(force, db, schedule=gains, fmax_N=k.fmax_N, rss=rss,
                                   wave_power_W_per_m=wave_power, timeseries=True)
                    metrics[(e.name, c, k.name)] = res.metrics
                    if res.timeseries is not None:
                        series[e.name] = res.timeseries
                else:
                    metrics[(e.name, c, k.name)] = {}  # keeps the combinations' order
                    batch.append(((e.name, c, k.name), gains, k.fmax_N))
    results = simulate_many(force, db, [(g, f) for _, g, f in batch], rss=rss,
                            wave_power_W_per_m=wave_power)
    for (combo, _, _), res in zip(batch, results):
        metrics[combo] = res.metrics

    ds = _record_dataset(cfg, metrics, estimates, stats, spectra)
    ds.attrs.update({"record_hash": record.content_hash(), "source": record.source,
                     "label": label, "mean_after_s": mean_after, "duration_s": duration,
                     "fs_hz": float(record.fs_hz)})
    out_detail = _detail_dataset(cfg, estimates, series, fe, ts_combo) if detail else None
    return RecordResult(label=label, dataset=ds, detail=out_detail)


def _record_dataset(cfg: StudyConfig, metrics: dict, estimates: dict, stats: dict,
                    spectra: dict | None = None) -> xr.Dataset:
    # Built in one constructor call: every later assignment would re-align and merge the
    # whole dataset (a few ms per record, a tenth of a record's time in a sweep).
    est_names = [e.name for e in cfg.estimators]
    ctrls = list(cfg.controllers)
    cons = [k.name for k in cfg.constraints]
    names: list[str] = []
    for m in metrics.values():
        for key, value in m.items():
            if (key not in _NON_NUMERIC and key not in names
                    and isinstance(value, (int, float, np.number)) and not isinstance(value, bool)):
                names.append(key)
    shape = (len(est_names), len(ctrls), len(cons))
    dims = ("estimator", "controller", "constraint")
    data_vars = {}
    for name in names:
        arr = np.full(shape, np.nan)
        for (e, c, k), m in metrics.items():
            v = m.get(name)
            if isinstance(v, (int, float, np.number)) and v is not None:
                arr[est_names.index(e), ctrls.index(c), cons.index(k)] = float(v)
        data_vars[name] = (dims, arr, {"units": metric_units(name)})
    status = np.empty(shape, dtype=object)
    for (e, c, k), m in metrics.items():
        status[est_names.index(e), ctrls.index(c), cons.index(k)] = str(m.get("status", "ok"))
    data_vars["status"] = (dims, status.astype(str), {"long_name": "run status ('ok' or why "
                                                                    "there are no numbers)"})
    for name in ESTIMATE_STATS:
        data_vars[name] = (("estimator",), np.array([estimates[e].stats[name] for e in est_names]),
                           {"units": "rad/s", "long_name": f"{name} of the estimated frequency"})
    data_vars["n_clamped_estimate"] = (("estimator",), np.array(
        [estimates[e].stats["n_clamped"] for e in est_names], dtype=np.int64),
        {"units": "1", "long_name": "estimate samples clamped to the physical band"})
    for name, (units, long_name) in SEA_STATE_STATS.items():
        data_vars[name] = ((), float(stats.get(name, math.nan)),
                           {"units": units, "long_name": long_name})
    fmax = np.array([math.nan if k.fmax_N is None else k.fmax_N for k in cfg.constraints])
    coords = {
        "estimator": ("estimator", est_names),
        "estimator_method": ("estimator", [e.method for e in cfg.estimators]),
        "controller": ("controller", ctrls),
        "constraint": ("constraint", cons),
        "fmax_N": ("constraint", fmax, {"units": "N", "long_name": "PTO force limit (NaN: none)"}),
    }
    if spectra:
        data_vars.update(spectra)
        coords["omega"] = ("omega", SPECTRUM_OMEGA_RAD_S, {"units": "rad/s"})
    return xr.Dataset(data_vars, coords=coords)


def _detail_dataset(cfg, estimates: dict, series: dict, fe: xr.DataArray,
                    combo) -> xr.Dataset:
    time_s = fe["time"].values
    names = [e.name for e in cfg.estimators]
    omega = np.full((len(names), time_s.size), np.nan)
    hht = None
    for i, e in enumerate(cfg.estimators):
        est = estimates[e.name]
        if est.error is not None:
            continue
        if isinstance(est.omega, xr.Dataset):
            omega[i] = est.omega["omega_rad_s"].values
            if e.method == "hht" and hht is None and "amplitude" in est.omega:
                hht = est.omega
        else:
            omega[i] = float(est.omega)
    ds = xr.Dataset(
        {"omega_hat": (("estimator", "time"), omega, {"units": "rad/s"})},
        coords={"estimator": ("estimator", names),
                "time": ("time", time_s, {"units": "s"})},
        attrs={"combination": f"{combo[0]} control, {combo[1]}" if combo else ""})
    if hht is not None:
        ds["hht_omega"] = ("time", hht["omega_rad_s"].values, {"units": "rad/s"})
        ds["hht_amplitude"] = ("time", hht["amplitude"].values, {"units": "N"})
    if series:
        t_sim = max((s["time"].values for s in series.values()), key=len)
        wanted = (("excitation_force_N", "excitation_force_N", "N"),
                  ("position_m", "position_m", "m"), ("pto_force_N", "pto_force_N", "N"),
                  ("energy_absorbed_J", "energy_absorbed_cum_J", "J"),
                  ("reactive_energy_J", "energy_reactive_cum_J", "J"))
        for src, dst, units in wanted:
            arr = np.full((len(names), t_sim.size), np.nan)
            for i, n in enumerate(names):
                if n in series and src in series[n]:
                    v = series[n][src].values  # a diverged run stops early: rest stays NaN
                    arr[i, : v.size] = v
            ds[dst] = (("estimator", "time_sim"), arr, {"units": units})
        ds = ds.assign_coords(time_sim=("time_sim", t_sim, {"units": "s"}))
    return ds


# ---------------------------------------------------------------------------------------------
# cache


def code_hash() -> str:
    """sha256 over wectune's source files: cached results never outlive a code change."""
    import wectune

    h = hashlib.sha256()
    root = Path(wectune.__file__).parent
    for path in sorted(root.rglob("*.py")):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    for name in ("numpy", "xarray", "scipy", "emd"):
        module = sys.modules.get(name) or __import__(name)
        h.update(f"{name}={getattr(module, '__version__', '?')}".encode())
    return h.hexdigest()


def cache_dir() -> Path:
    """Folder of the per-record cache: ``$WECTUNE_CACHE_DIR`` or the user cache folder."""
    env = os.environ.get("WECTUNE_CACHE_DIR")
    if env:
        return Path(env) / "study"
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "wectune" / "study"


def cache_key(record_hash: str, label: str, detail: bool, cfg: StudyConfig, db_hash: str,
              code: str) -> str:
    text = "|".join([record_hash, label, str(detail), cfg.content_hash(), db_hash, code])
    return hashlib.sha256(text.encode()).hexdigest()


def _cache_load(key: str) -> RecordResult | None:
    path = cache_dir() / f"{key}.pkl"
    try:
        with open(path, "rb") as fh:
            result = pickle.load(fh)
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError):
        return None
    return result if isinstance(result, RecordResult) else None


def _cache_store(key: str, result: RecordResult) -> None:
    from wectune.io import write_bytes_atomic

    try:
        write_bytes_atomic(cache_dir() / f"{key}.pkl", pickle.dumps(result, protocol=5))
    except OSError:
        pass  # a cache that cannot be written only costs time on the next run


# ---------------------------------------------------------------------------------------------
# many records


@dataclass(frozen=True)
class RecordTask:
    """One record to run: its load spec, label and whether its detail is wanted."""

    spec: str
    label: str
    detail: bool


@dataclass
class TaskOutcome:
    task: RecordTask
    result: RecordResult | None
    error: str | None
    cached: bool
    elapsed_s: float


_WORKER: dict = {}


def _worker_init(cfg, db, rss, db_hash, code, use_cache) -> None:
    # The parent handles Ctrl-C and stops the pool; a worker must not die half-way on its own.
    # SIGTERM (a batch system ending the job, often sent to the whole process group) keeps
    # its default in a worker: the worker just ends, and the parent's handler (the CLI's)
    # stops the pool and removes the staging folder.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _WORKER.update(cfg=cfg, db=db, rss=rss, db_hash=db_hash, code=code, use_cache=use_cache)


def _run_task(task: RecordTask) -> TaskOutcome:
    from wectune.waves import load_record

    w = _WORKER
    start = time.perf_counter()
    try:
        record = load_record(task.spec)
    except WectuneError as exc:
        return TaskOutcome(task, None, str(exc), False, time.perf_counter() - start)
    key = cache_key(record.content_hash(), task.label, task.detail, w["cfg"], w["db_hash"],
                    w["code"])
    if w["use_cache"]:
        cached = _cache_load(key)
        if cached is not None:
            return TaskOutcome(task, cached, None, True, time.perf_counter() - start)
    try:
        result = run_record(record, w["cfg"], w["db"], w["rss"], label=task.label,
                            detail=task.detail)
    except WectuneError as exc:
        return TaskOutcome(task, None, str(exc), False, time.perf_counter() - start)
    if w["use_cache"]:
        _cache_store(key, result)
    return TaskOutcome(task, result, None, False, time.perf_counter() - start)


def make_pool(jobs: int, cfg: StudyConfig, db, rss, *, use_cache: bool = True):
    """A process pool whose workers hold the configuration, database and state-space.

    Workers are forked (POSIX) so they inherit the imported modules and the compiled kernels
    instead of importing and loading them again, which costs more than a default study's
    records; all workers are started here, before any other thread of this process runs.
    """
    init_args = (cfg, db, rss, db.content_hash(), code_hash(), use_cache)
    method = "fork" if "fork" in _start_methods() else "spawn"
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=get_context(method),
                               initializer=_worker_init, initargs=init_args)
    pool.submit(_noop).result()  # launch the workers now
    return pool


def _start_methods() -> list[str]:
    import multiprocessing

    return multiprocessing.get_all_start_methods()


def _noop() -> None:
    return None


def stop_pool(pool, *, abort: bool = False) -> None:
    """Shut a pool down; ``abort`` also terminates workers still running (Ctrl-C, crash)."""
    if pool is None:
        return
    if abort:
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in list((getattr(pool, "_processes", None) or {}).values()):
            proc.terminate()
    else:
        pool.shutdown(wait=True)


def run_records(tasks: list[RecordTask], cfg: StudyConfig, db, rss, *, jobs: int = 1,
                use_cache: bool = True,
                on_done: Callable[[TaskOutcome], None] | None = None,
                pool=None) -> list[TaskOutcome]:
    """Run records, in worker processes when ``jobs`` > 1 (or a ``pool`` is given).

    Parameters
    ----------
    tasks : list of RecordTask
    cfg, db, rss
        As for :func:`run_record`.
    jobs : int
        Worker processes (1: in this process).
    use_cache : bool
        Read and write the per-record cache (:func:`cache_dir`).
    on_done : callable, optional
        Called with each outcome as it finishes (progress reporting).
    pool : ProcessPoolExecutor, optional
        A pool from :func:`make_pool` to use (and leave running).

    Returns
    -------
    list of TaskOutcome
        One per task, in task order; a record that cannot be loaded or run carries its error.
    """
    if pool is None and (jobs <= 1 or len(tasks) <= 1):
        _worker_init_inline(cfg, db, rss, db.content_hash(), code_hash(), use_cache)
        outcomes = []
        for t in tasks:
            outcome = _run_task(t)
            outcomes.append(outcome)
            if on_done:
                on_done(outcome)
        return outcomes
    own = pool is None
    if own:
        pool = make_pool(min(jobs, len(tasks)), cfg, db, rss, use_cache=use_cache)
    done: dict[RecordTask, TaskOutcome] = {}
    try:
        futures = {pool.submit(_run_task, t): t for t in tasks}
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                outcome = f.result()
                done[futures[f]] = outcome
                if on_done:
                    on_done(outcome)
    except BaseException:
        stop_pool(pool, abort=True)
        raise
    if own:
        stop_pool(pool)
    return [done[t] for t in tasks]


def _worker_init_inline(cfg, db, rss, db_hash, code, use_cache) -> None:
    _WORKER.update(cfg=cfg, db=db, rss=rss, db_hash=db_hash, code=code, use_cache=use_cache)
