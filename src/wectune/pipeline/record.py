"""The work done for one record: the only composition of the per-record stages.

spectrum → statistics → excitation force → estimates → PTO gains → simulations → metrics.

:func:`run_record` runs every case of a :class:`~wectune.pipeline.cases.CaseSet` on one record:
the spectrum, the force and each estimate are computed once and reused by every case, the
gains of each estimator × controller once for all constraints, and the simulations go through
the simulator in one batch (:func:`wectune.sim.simulate_many`, bit-identical to one call
each). The CLI (``simulate``, ``estimate``), the study and the sweep all call it, so the same
record and case give the same numbers everywhere. It is a pure function of its inputs:
nothing here is random or depends on the machine.
"""
from __future__ import annotations

import contextlib
import json
import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from wectune.errors import DataError, ParameterError
from wectune.pipeline.cases import CaseSet, EstimatorSpec
from wectune.pipeline.context import Context, check_water_depth
from wectune.pipeline.schema import (BOUND_VARS, ESTIMATE_STATS, N_CLAMPED_ESTIMATE,
                                     RECORD_VARS, SEA_STATE_STATS, SPECTRUM_OMEGA_RAD_S,
                                     run_metrics)


@dataclass
class RecordResult:
    """All cases of one record.

    Attributes
    ----------
    label : str
        The record's label.
    dataset : xr.Dataset
        The per-record dataset (:mod:`wectune.pipeline.schema`): dims estimator ×
        controller × constraint, estimator, omega; the record's identity variables.
    detail : xr.Dataset or None
        Time series for the figures, when asked for: ``omega_hat`` (estimator, time), the
        HHT's ``hht_omega``/``hht_amplitude`` (time), and for one case per estimator (the
        most constrained reactive control, or the nearest the case set has)
        ``excitation_force_N``, ``position_m``, ``pto_force_N``, ``energy_absorbed_cum_J``,
        ``energy_reactive_cum_J`` over (estimator, time_sim).
    series : dict or None
        With ``timeseries``: estimator name -> the full time series of its first controller
        and constraint (:func:`wectune.sim.simulate`'s, or for an observed estimator the
        closed loop's, with the true and the estimated excitation force).
    """

    label: str
    dataset: xr.Dataset
    detail: xr.Dataset | None = None
    series: dict | None = None


def default_label(source: str) -> str:
    """A short label from a record source (``builtin:S1`` -> ``S1``, ``a/b.raw#block=2`` ->
    ``b#block=2``)."""
    if source.startswith("builtin:"):
        return source[len("builtin:"):]
    path, _, block = source.partition("#")
    stem = Path(path).name
    for suffix in (".gz", ".csv", ".raw", ".nc", ".txt", ".dat"):
        if stem.lower().endswith(suffix):
            stem = stem[: -len(suffix)]
    return f"{stem}#{block}" if block else stem


@contextlib.contextmanager
def fft_grid_leaves_the_database():
    """Silence only the database's out-of-grid warning for the spectra and the force.

    A record's FFT/Welch grid runs from ω = 0 to its Nyquist frequency (4.02 rad/s at
    1.28 Hz), beyond any database grid by construction; the database's documented rule
    (He clamped below the grid, 0 above) is the intended behaviour there, so the warning
    carries no information. Every other warning still shows.
    """
    from wectune.hydro.database import OutOfGridWarning

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=OutOfGridWarning)
        yield


# ---------------------------------------------------------------------------------------------
# estimates


@dataclass
class Estimate:
    """One estimator's result on one record.

    Attributes
    ----------
    omega : float or xr.Dataset
        The constant frequency (rad/s) or the estimator's output.
    stats : dict
        ``omega_hat_mean``/``_p05``/``_p95`` (rad/s) after ``mean_after_s``, ``n_clamped``.
    error : str or None
        Why there is no estimate (its cases then have this status and NaN metrics).
    summary : dict or None
        For a tracking estimator: :func:`wectune.estimators.summarise` after
        ``mean_after_s`` (mean, median, p05, p95, min, max, rad/s).
    constant_amplitude_N : float or None
        For a constant tuning: the excitation amplitude the constraint-aware laws design for,
        √2 × the force's standard deviation over the record (N; a record statistic, like the
        tuning frequency).
    """

    omega: Any
    stats: dict
    error: str | None = None
    summary: dict | None = None
    constant_amplitude_N: float | None = None

    @property
    def series(self):
        """What the PTO is tuned to: a constant or the estimate on the force's grid, rad/s."""
        if isinstance(self.omega, xr.Dataset):
            return self.omega["omega_rad_s"].values
        return self.omega

    @property
    def amplitude(self):
        """The estimated excitation amplitude with each estimate (N), or None if none."""
        if isinstance(self.omega, xr.Dataset):
            return self.omega["amplitude"].values if "amplitude" in self.omega else None
        return self.constant_amplitude_N


def _nan_stats() -> dict:
    return {"omega_hat_mean": math.nan, "omega_hat_p05": math.nan, "omega_hat_p95": math.nan,
            "n_clamped": 0}


def estimate(spec: EstimatorSpec, fe: xr.DataArray, dt_s: float, stats: dict,
             mean_after_s: float) -> Estimate:
    """Run one estimator on the force (or take the constant), with its statistics.

    The statistics leave out the estimates before ``mean_after_s``; an estimator that fails
    on this record (a constant signal, say) gives an :class:`Estimate` with ``error``.
    """
    if spec.is_constant:
        value = float(spec.value_rad_s if spec.value_rad_s is not None else stats[spec.at])
        if not (math.isfinite(value) and value > 0):
            return Estimate(value, _nan_stats(),
                            f"constant {spec.at}: not a positive frequency ({value!r})")
        return Estimate(value, {"omega_hat_mean": value, "omega_hat_p05": value,
                                "omega_hat_p95": value, "n_clamped": 0},
                        constant_amplitude_N=float(math.sqrt(2.0) * np.std(fe.values)))
    from wectune.estimators import make_estimator, summarise

    try:
        out = make_estimator(spec.method, **spec.params).estimate(fe, dt_s)
    except (DataError, ParameterError) as exc:
        return Estimate(math.nan, _nan_stats(), f"estimator failed: {exc}")
    s = summarise(out["omega_rad_s"].values, out["time"].values, mean_after_s)
    return Estimate(out, {"omega_hat_mean": s["mean"], "omega_hat_p05": s["p05"],
                          "omega_hat_p95": s["p95"],
                          "n_clamped": int(out.attrs.get("n_clamped", 0))}, summary=s)


def mean_after(cases_mean_after_s: float, record) -> float:
    """The time before which estimates are left out of their statistics for this record:
    ``mean_after_s``, at most half the record, s."""
    return min(float(cases_mean_after_s), 0.5 * float(record.duration_s))


def record_statistics(record, context: Context, *,
                      water_depth_m: float | None = None) -> tuple[xr.Dataset, dict]:
    """The record's Welch spectrum (wave and force) and its statistics, from one estimate.

    Returns
    -------
    spectrum : xr.Dataset
        :func:`wectune.waves.spectra.spectrum` with the force spectrum of the body.
    stats : dict
        :data:`~wectune.pipeline.schema.SEA_STATE_STATS` (wave power at ``water_depth_m``,
        deep water when None).
    """
    from wectune.waves.spectra import spectrum, spectrum_statistics

    with fft_grid_leaves_the_database():
        sp = spectrum(record, context.db)
        depth = math.inf if water_depth_m is None else water_depth_m
        return sp, spectrum_statistics(sp, water_depth_m=depth)


def record_force(record, context: Context) -> xr.DataArray:
    """The excitation force of the record on the body, on the record's grid, N."""
    from wectune.waves import excitation_force

    with fft_grid_leaves_the_database():
        return excitation_force(record, context.db)


def estimator_statistics(spec: EstimatorSpec, fe: xr.DataArray, record,
                         mean_after_s: float) -> tuple[Estimate, dict]:
    """One tracking estimator on a record's force, as :func:`run_record` runs it, and the
    full summary of its estimate (``wectune estimate``)."""
    est = estimate(spec, fe, record.dt_s, {}, mean_after(mean_after_s, record))
    return est, dict(est.summary or {})


# ---------------------------------------------------------------------------------------------
# the composition


def capture_width_ratio(mean_power_W: float, wave_power_W_per_m: float,
                        width_m: float) -> float:
    """CWR = P̄ / (width · Pζ): mean absorbed power over the wave power the body's width
    intercepts (NaN when the width or the wave power is unknown or zero)."""
    if not (math.isfinite(width_m) and width_m > 0 and math.isfinite(wave_power_W_per_m)
            and wave_power_W_per_m > 0):
        return math.nan
    return mean_power_W / (width_m * wave_power_W_per_m)


def _detail_case(cases: CaseSet) -> tuple[str, str]:
    """The (controller, constraint) whose time series the figures show: the paper's
    constrained reactive control, or the nearest the case set has."""
    controller = "reactive" if "reactive" in cases.controllers else cases.controllers[-1]
    finite = [(k.fmax_N, k.name) for k in cases.constraints if k.fmax_N is not None]
    constraint = min(finite)[1] if finite else cases.constraints[0].name
    return controller, constraint


def _spectra(sp: xr.Dataset) -> dict[str, tuple]:
    """The record's wave and force spectra on the fixed ω grid (for the figures)."""
    omega = sp["omega"].values
    out = {}
    for src, dst in (("wave_density", "wave_spectrum"), ("force_density", "force_spectrum")):
        values = np.interp(SPECTRUM_OMEGA_RAD_S, omega, sp[src].values, left=0.0, right=0.0)
        out[dst] = (("omega",), values, {"units": sp[src].attrs.get("units", ""),
                                         "long_name": sp[src].attrs.get("long_name", dst)})
    return out


def run_record(record, cases: CaseSet, context: Context, *, label: str | None = None,
               detail: bool = False, timeseries: bool = False) -> RecordResult:
    """Run every case of ``cases`` on one record.

    Parameters
    ----------
    record : SeaRecord
        The sea record (elevation, m).
    cases : CaseSet
        Estimators, controllers, constraints, simulation step, ``mean_after_s``, depth.
    context : Context
        The body (:func:`wectune.pipeline.load_context`).
    label : str, optional
        The record's label (default from its source).
    detail : bool
        Also return the time series the figures need (:attr:`RecordResult.detail`).
    timeseries : bool
        Keep the full time series of the first controller and constraint of each estimator
        (:attr:`RecordResult.series`; meant for single cases, as ``wectune simulate
        --timeseries`` runs).
    Returns
    -------
    RecordResult

    Notes
    -----
    The excitation force is computed once on the record's grid (the estimators see what a
    controller measuring at the buoy's rate sees) and the simulator resamples it to
    ``cases.dt_s``. An estimator that fails on this record gives status
    ``"estimator failed: ..."`` and NaN metrics for its cases; a diverged simulation keeps
    the simulator's status.
    """
    from wectune.control import AMPLITUDE_CONTROLLERS, base_law, pto_gains
    from wectune.sim import prepare_force, simulate, simulate_many

    db, rss = context.db, context.rss
    check_water_depth(cases.water_depth_m, db)
    label = label or default_label(record.source)
    # one Welch estimate for the statistics and the figures
    sp, stats = record_statistics(record, context, water_depth_m=cases.water_depth_m)
    spectra = _spectra(sp)
    fe = record_force(record, context)
    after = mean_after(cases.mean_after_s, record)
    estimates = {e.name: estimate(e, fe, record.dt_s, stats, after)
                 for e in cases.estimators if not e.observed}
    ts_case = _detail_case(cases) if detail else None
    if timeseries:
        ts_case = (cases.controllers[0], cases.constraints[0].name)

    # The force goes onto the simulation grid once, the gains of each estimator ×
    # controller are computed once for all constraints, and the runs go through the
    # simulator in one batch. Only the runs whose time series are wanted run on their own.
    force = prepare_force(fe, cases.dt_s)
    metrics: dict[tuple, dict] = {}
    series: dict[str, xr.Dataset] = {}
    batch: list[tuple[tuple, Any, float | None]] = []
    for e in cases.estimators:
        if e.observed:
            estimates[e.name] = _observed_runs(e, cases, context, fe, after, ts_case,
                                               metrics, series)
            continue
        est = estimates[e.name]
        for c in cases.controllers:
            if est.error is not None:
                for k in cases.constraints:
                    metrics[(e.name, c, k.name)] = {"status": est.error}
                continue
            aware = base_law(c) in AMPLITUDE_CONTROLLERS
            gains = None if aware else pto_gains(c, est.series, db)
            for k in cases.constraints:
                if aware:
                    # the constraint-aware laws design for each constraint's limit
                    try:
                        gains = pto_gains(c, est.series, db, amplitude_N=est.amplitude,
                                          fmax_N=k.fmax_N, xmax_m=cases.stroke_limit_m)
                    except ParameterError as exc:
                        metrics[(e.name, c, k.name)] = {"status": f"controller failed: {exc}"}
                        continue
                if ts_case == (c, k.name):
                    res = simulate(force, db, gains, fmax_N=k.fmax_N, rss=rss, timeseries=True,
                                   stroke_limit_m=cases.stroke_limit_m)
                    metrics[(e.name, c, k.name)] = res.metrics
                    if res.timeseries is not None:
                        series[e.name] = res.timeseries
                else:
                    metrics[(e.name, c, k.name)] = {}  # keeps the cases' order
                    batch.append(((e.name, c, k.name), gains, k.fmax_N))
    estimates = {e.name: estimates[e.name] for e in cases.estimators}  # the cases' order
    results = simulate_many(force, db, [(g, f) for _, g, f in batch], rss=rss,
                            stroke_limit_m=cases.stroke_limit_m)
    for (case, _, _), res in zip(batch, results):
        metrics[case] = res.metrics
    wave_power = float(stats["wave_power_W_per_m"])
    for m in metrics.values():
        if "mean_power_W" in m:
            m["cwr"] = capture_width_ratio(m["mean_power_W"], wave_power,
                                           context.characteristic_width_m)

    bounds = record_bounds(cases, context, fe) if cases.bound is not None else None
    ds = record_dataset(cases, metrics, estimates, stats, spectra, bounds,
                        context.characteristic_width_m)
    ds = with_record_identity(ds, record, label=label, mean_after_s=after)
    out_detail = _detail_dataset(cases, estimates, series, fe, ts_case) if detail else None
    return RecordResult(label=label, dataset=ds, detail=out_detail,
                        series=series if timeseries else None)


def _observed_runs(spec: EstimatorSpec, cases: CaseSet, context: Context, fe: xr.DataArray,
                   after: float, ts_case, metrics: dict, series: dict) -> Estimate:
    """The closed-loop runs of an observed estimator, one per controller × constraint.

    The loop feeds back: what the estimator sees depends on the PTO, so its estimate differs
    from case to case. The estimator's statistics are those of its run under the first
    controller and constraint of the case set.
    """
    from wectune.estimators import summarise
    from wectune.sim.closed_loop import simulate_closed_loop

    first = None
    for c in cases.controllers:
        for k in cases.constraints:
            want_ts = ts_case == (c, k.name)
            try:
                res = simulate_closed_loop(fe, context.db, context.rss,
                                           (spec.method, dict(spec.params)), c, k.fmax_N,
                                           cases.observer, dt_s=cases.dt_s,
                                           timeseries=want_ts,
                                           stroke_limit_m=cases.stroke_limit_m)
            except (DataError, ParameterError) as exc:
                metrics[(spec.name, c, k.name)] = {"status": f"closed loop failed: {exc}"}
                continue
            metrics[(spec.name, c, k.name)] = res.metrics
            if want_ts and res.timeseries is not None:
                series[spec.name] = res.timeseries
            if first is None:
                first = res
    if first is None or not np.all(np.isfinite(first.omega_hat_rad_s)):
        return Estimate(math.nan, _nan_stats(), "closed loop failed (no finite estimate)")
    s = summarise(first.omega_hat_rad_s, first.time_controller_s, after)
    omega = xr.Dataset({"omega_rad_s": ("time", first.omega_hat_rad_s, {"units": "rad/s"})},
                       coords={"time": ("time", first.time_controller_s, {"units": "s"})})
    return Estimate(omega, {"omega_hat_mean": s["mean"], "omega_hat_p05": s["p05"],
                            "omega_hat_p95": s["p95"],
                            "n_clamped": int(first.metrics.get("n_clamped", 0))}, summary=s)


def record_bounds(cases: CaseSet, context: Context, fe: xr.DataArray) -> dict:
    """The constrained optimum each case is compared with, per bound set.

    Returns
    -------
    dict
        (controller, constraint name, bound set) -> the :func:`wectune.bound.
        constrained_optimum` Dataset. Cases that share the limits share one solve.
    """
    from wectune.bound import BoundConfig, comparison_fmax_N, constrained_optimum

    spec = cases.bound
    xmax = spec.xmax_m if spec.xmax_m is not None else float(context.db.draught_m)
    if "force+stroke" in spec.sets and not (math.isfinite(xmax) and xmax > 0):
        raise ParameterError("bound: the database gives no draught; set bound.xmax_m for "
                             "the force+stroke optimum")
    solved: dict[tuple, xr.Dataset] = {}
    out = {}
    for c in cases.controllers:
        for k in cases.constraints:
            fmax = comparison_fmax_N(c, k.fmax_N)
            for bset in spec.sets:
                limits = (fmax, xmax if bset == "force+stroke" else None)
                if limits not in solved:
                    cfg = BoundConfig(fmax_N=limits[0], xmax_m=limits[1],
                                      collocation_per_sample=spec.collocation_per_sample,
                                      omega_min_rad_s=spec.omega_min_rad_s,
                                      omega_max_rad_s=spec.omega_max_rad_s)
                    with fft_grid_leaves_the_database():
                        solved[limits] = constrained_optimum(fe, context.db, cfg)
                out[(c, k.name, bset)] = solved[limits]
    return out


def record_dataset(cases: CaseSet, metrics: dict, estimates: dict, stats: dict,
                   spectra: dict | None = None, bounds: dict | None = None,
                   width_m: float = math.nan) -> xr.Dataset:
    """The per-record dataset of :mod:`wectune.pipeline.schema` from the stages' outputs.

    Built in one constructor call: every later assignment would re-align and merge the whole
    dataset again.
    """
    table = run_metrics()
    est_names = [e.name for e in cases.estimators]
    ctrls = list(cases.controllers)
    cons = [k.name for k in cases.constraints]
    shape = (len(est_names), len(ctrls), len(cons))
    dims = ("estimator", "controller", "constraint")
    index = {(e, c, k): (i, j, l) for i, e in enumerate(est_names)
             for j, c in enumerate(ctrls) for l, k in enumerate(cons)}
    data_vars = {}
    for name, (units, long_name) in table.items():
        arr = np.full(shape, np.nan)
        for case, m in metrics.items():
            v = m.get(name)
            if v is not None:
                arr[index[case]] = float(v)
        data_vars[name] = (dims, arr, {"units": units, "long_name": long_name})
    status = np.empty(shape, dtype=object)
    for case, m in metrics.items():
        status[index[case]] = str(m.get("status", "ok"))
    data_vars["status"] = (dims, status.astype(str), {"long_name": "run status ('ok' or why "
                                                                    "there are no numbers)"})
    for name, (units, long_name) in ESTIMATE_STATS.items():
        data_vars[name] = (("estimator",), np.array([estimates[e].stats[name] for e in est_names]),
                           {"units": units, "long_name": long_name})
    data_vars["n_clamped_estimate"] = (("estimator",), np.array(
        [estimates[e].stats["n_clamped"] for e in est_names], dtype=np.int64),
        {"units": N_CLAMPED_ESTIMATE[0], "long_name": N_CLAMPED_ESTIMATE[1]})
    for name, (units, long_name) in SEA_STATE_STATS.items():
        data_vars[name] = ((), float(stats.get(name, math.nan)),
                           {"units": units, "long_name": long_name})
    fmax = np.array([math.nan if k.fmax_N is None else k.fmax_N for k in cases.constraints])
    coords = {
        "estimator": ("estimator", est_names),
        "estimator_method": ("estimator", [e.method for e in cases.estimators]),
        "estimator_information": ("estimator", [e.information for e in cases.estimators]),
        "estimator_uses": ("estimator", [e.uses for e in cases.estimators],
                           {"long_name": "what the tuning frequency at time t depends on: "
                                         "'past' (causal) or 'whole record'"}),
        "controller": ("controller", ctrls),
        "constraint": ("constraint", cons),
        "fmax_N": ("constraint", fmax, {"units": "N", "long_name": "PTO force limit (NaN: none)"}),
    }
    if spectra:
        data_vars.update(spectra)
        coords["omega"] = ("omega", SPECTRUM_OMEGA_RAD_S, {"units": "rad/s"})
    if bounds is not None:
        sets = list(cases.bound.sets)
        coords["bound_set"] = ("bound_set", sets)
        bdims = ("controller", "constraint", "bound_set")
        bshape = (len(ctrls), len(cons), len(sets))
        for name, (units, long_name, source) in BOUND_VARS.items():
            text = name == "bound_status"
            arr = np.empty(bshape, dtype=object) if text else np.full(bshape, np.nan)
            for j, c in enumerate(ctrls):
                for l, k in enumerate(cons):
                    for b, bset in enumerate(sets):
                        value = bounds[(c, k, bset)][source].values.item()
                        arr[j, l, b] = str(value) if text else float(value)
            attrs = {"long_name": long_name, **({"units": units} if units else {})}
            data_vars[name] = (bdims, arr.astype(str) if text else arr, attrs)
        bound_power = data_vars["bound_mean_power_W"][1]
        wave_power = float(stats.get("wave_power_W_per_m", math.nan))
        data_vars["bound_cwr"] = (bdims, np.vectorize(
            lambda p: capture_width_ratio(p, wave_power, width_m), otypes=[float])(bound_power),
            {"units": "1", "long_name": "capture width ratio of the constrained optimum"})
        mean_power = data_vars["mean_power_W"][1]
        fraction = mean_power[:, :, :, None] / bound_power[None, :, :, :]
        data_vars["fraction_of_bound"] = (
            dims + ("bound_set",), fraction,
            {"units": "1", "long_name": "mean absorbed power over the constrained optimum's "
                                        "(the controller's comparison limit)"})
    return xr.Dataset(data_vars, coords=coords)


def record_info(record, *, label: str | None = None, mean_after_s: float = math.nan,
                key: str | None = None) -> dict:
    """The values of :data:`~wectune.pipeline.schema.RECORD_VARS` for a record."""
    summary = record.summary()
    return {
        "record_key": key if key is not None else record.content_hash(),
        "record_status": "ok",
        "record_reason": "",
        "record_source": str(summary["source"]),
        "record_label": label or default_label(record.source),
        "record_station": str(summary.get("station") or ""),
        "record_start_time": str(summary.get("start_time") or ""),
        "record_quality": json.dumps(summary.get("quality", []), default=str),
        "record_fs_hz": float(summary["fs_hz"]),
        "record_n_samples": int(summary["n_samples"]),
        "record_duration_s": float(summary["duration_s"]),
        "record_mean_after_s": float(mean_after_s),
    }


def with_record_identity(ds: xr.Dataset, record, *, label: str,
                         mean_after_s: float) -> xr.Dataset:
    """Add the record's identity variables (scalars) to its dataset."""
    info = record_info(record, label=label, mean_after_s=mean_after_s)
    new = {}
    for name, (units, long_name) in RECORD_VARS.items():
        attrs = {"long_name": long_name}
        if units:
            attrs["units"] = units
        new[name] = xr.Variable((), info[name], attrs)
    return ds.assign(new)


def _detail_dataset(cases: CaseSet, estimates: dict, series: dict, fe: xr.DataArray,
                    case) -> xr.Dataset:
    time_s = fe["time"].values
    names = [e.name for e in cases.estimators]
    omega = np.full((len(names), time_s.size), np.nan)
    hht = None
    for i, e in enumerate(cases.estimators):
        est = estimates[e.name]
        if est.error is not None:
            continue
        if isinstance(est.omega, xr.Dataset):
            omega[i] = est.omega["omega_rad_s"].values  # the observed ones too: same grid
            if e.method == "hht" and hht is None and "amplitude" in est.omega:
                hht = est.omega
        else:
            omega[i] = float(est.omega)
    ds = xr.Dataset(
        {"omega_hat": (("estimator", "time"), omega, {"units": "rad/s"})},
        coords={"estimator": ("estimator", names),
                "time": ("time", time_s, {"units": "s"})},
        attrs={"combination": f"{case[0]} control, {case[1]}" if case else ""})
    if hht is not None:
        ds["hht_omega"] = ("time", hht["omega_rad_s"].values, {"units": "rad/s"})
        ds["hht_amplitude"] = ("time", hht["amplitude"].values, {"units": "N"})
    if series:
        t_sim = max((s["time"].values for s in series.values()), key=len)
        wanted = [("excitation_force_N", "excitation_force_N", "N"),
                  ("position_m", "position_m", "m"), ("pto_force_N", "pto_force_N", "N"),
                  ("energy_absorbed_J", "energy_absorbed_cum_J", "J"),
                  ("reactive_energy_J", "energy_reactive_cum_J", "J")]
        for src, dst, units in wanted:
            arr = np.full((len(names), t_sim.size), np.nan)
            for i, n in enumerate(names):
                if n in series and src in series[n]:
                    v = series[n][src].values  # a diverged run stops early: rest stays NaN
                    arr[i, : v.size] = v
            ds[dst] = (("estimator", "time_sim"), arr, {"units": units})
        ds = ds.assign_coords(time_sim=("time_sim", t_sim, {"units": "s"}))
    return ds
