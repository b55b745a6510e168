"""The constrained optimum of a record: the most energy any PTO force within the limits absorbs.

:func:`constrained_optimum` takes an excitation force (what
:func:`wectune.waves.excitation_force` returns) and the body's database, and finds the PTO
force fp(t) that maximises the mean absorbed power with |fp| ≤ Fmax and optionally
|x| ≤ Xmax, for the linear heave model in the frequency domain (each window treated as one
period; :mod:`wectune.bound.problem`), with the FFT-operator ADMM of :mod:`wectune.bound.admm`.
The mathematics, the discretisation and its convergence are in docs/physics.md ("The
constrained optimum").
"""
from __future__ import annotations

import math
import time

import numpy as np
import scipy.fft as sfft
import xarray as xr

from wectune.bound.admm import (STATUS_INFEASIBLE, STATUS_MAX_ITERATIONS, STATUS_OPTIMAL,
                                STATUS_TIME_LIMIT, Block, Outcome, solve_window)
from wectune.bound.config import BoundConfig
from wectune.bound.problem import (MIN_WINDOW_SAMPLES, WindowProblem, force_series,
                                   synthesise, window_problem)
from wectune.errors import ParameterError

#: Statuses from best to worst: a result with several windows carries its worst one.
STATUS_ORDER = (STATUS_OPTIMAL, STATUS_MAX_ITERATIONS, STATUS_TIME_LIMIT, STATUS_INFEASIBLE)


def _window_slices(n: int, dt_s: float, window_s: float | None) -> list[slice]:
    if window_s is None:
        return [slice(0, n)]
    n_w = int(round(window_s / dt_s))
    if n_w < MIN_WINDOW_SAMPLES:
        raise ParameterError(f"BoundConfig.window_s = {window_s!r} s holds {n_w} samples of "
                             f"step {dt_s:g} s; at least {MIN_WINDOW_SAMPLES} are needed")
    n_win = n // n_w
    if n_win == 0:
        raise ParameterError(f"BoundConfig.window_s = {window_s!r} s is longer than the "
                             f"excitation force ({n * dt_s:g} s)")
    return [slice(i * n_w, (i + 1) * n_w) for i in range(n_win)]


def collocation_points(n_samples: int, per_sample: int) -> int:
    """Collocation instants of a window: the smallest FFT-friendly M ≥ per_sample × N."""
    return int(sfft.next_fast_len(per_sample * n_samples, real=True))


def _blocks(prob: WindowProblem, cfg: BoundConfig, m: int) -> list[Block]:
    blocks = []
    k = prob.n_frequencies
    if cfg.fmax_N is not None:
        # Parseval on the collocation grid: Σ|Fp_k|² = 2 mean(fp²) ≤ 2 Fmax².
        f_norm = math.sqrt(2.0) * cfg.fmax_N
        blocks.append(Block("force", np.full(k, 1.0 / cfg.fmax_N, dtype=complex),
                            np.full(m, -1.0), np.full(m, 1.0),
                            lambda d: f_norm * float(np.linalg.norm(d))))
    if cfg.xmax_m is not None:
        xf_amp = prob.free_motion_amplitudes()
        x_free = synthesise(xf_amp, None, m)
        d = prob.position_per_force
        # Parseval: Σ_band |D_k Fp_k + X_free,k|² ≤ 2 mean(x²) ≤ 2 Xmax².
        x_norm = math.sqrt(2.0) * cfg.xmax_m + float(np.linalg.norm(xf_amp[prob.bins]))
        blocks.append(Block("stroke", d / cfg.xmax_m, (-cfg.xmax_m - x_free) / cfg.xmax_m,
                            (cfg.xmax_m - x_free) / cfg.xmax_m,
                            lambda dd: x_norm * float(np.linalg.norm(dd / d))))
    return blocks


def _diagnostics(prob: WindowProblem, out: Outcome, cfg: BoundConfig, m: int) -> dict:
    """Time-domain figures of a window's optimum on a grid check_oversample × finer."""
    mf = int(sfft.next_fast_len(cfg.check_oversample * m, real=True))
    fp = synthesise(out.pto_N, prob.bins, mf)
    v = synthesise(prob.velocity_amplitudes(out.pto_N), None, mf)
    x = synthesise(prob.position_amplitudes(out.pto_N), None, mf)
    p_in = fp * v                       # power the PTO delivers to the body, W
    max_f = float(np.max(np.abs(fp)))
    max_x = float(np.max(np.abs(x)))
    f_viol = 0.0 if cfg.fmax_N is None else max(0.0, max_f / cfg.fmax_N - 1.0)
    x_viol = 0.0 if cfg.xmax_m is None else max(0.0, max_x / cfg.xmax_m - 1.0)
    return {
        "max_force_N": max_f,
        "max_excursion_m": max_x,
        "max_velocity_m_s": float(np.max(np.abs(v))),
        "max_power_W": float(np.max(np.abs(p_in))),
        # The fine grid is uniform over the period: its mean is the integral's.
        "reactive_energy_J": float(np.mean(np.maximum(p_in, 0.0))) * prob.period_s,
        "force_violation_rel": f_viol,
        "excursion_violation_rel": x_viol,
        "n_check": mf,
    }


def _series(prob: WindowProblem, out: Outcome) -> dict:
    """The window's optimum at its own samples (exact samples of the trigonometric series)."""
    n = prob.n_samples
    fp = synthesise(out.pto_N, prob.bins, n)
    v = synthesise(prob.velocity_amplitudes(out.pto_N), None, n)
    x = synthesise(prob.position_amplitudes(out.pto_N), None, n)
    fe = synthesise(prob.excitation_N, None, n)
    return {"time": prob.t0_s + prob.dt_s * np.arange(n), "pto_force_N": fp,
            "position_m": x, "velocity_m_s": v, "excitation_force_N": fe,
            "absorbed_power_W": -fp * v}


def _worst(statuses: list[str]) -> str:
    return max(statuses, key=STATUS_ORDER.index)


def constrained_optimum(fe, db, config: BoundConfig | None = None, *,
                        timeseries: bool = False) -> xr.Dataset:
    """The PTO force of maximum mean absorbed power within the limits, and its figures.

    Parameters
    ----------
    fe : xarray.DataArray
        Excitation force over ``time`` (s, uniform), N — what
        :func:`wectune.waves.excitation_force` returns.
    db : HydroDatabase
        The body: m, S, A(ω), B(ω).
    config : BoundConfig, optional
        Limits (``fmax_N``, ``xmax_m``; ``None`` for none), band, discretisation, window and
        solver settings (default: :class:`BoundConfig`, no limits).
    timeseries : bool
        Also return the optimal fp(t), x(t), v(t), fe(t) and −fp v on the force's samples.

    Returns
    -------
    xarray.Dataset
        Scalar variables, each with ``units``: ``mean_power_W``, ``energy_absorbed_J``,
        ``dual_bound_W`` (certified upper bound of the collocation problem),
        ``duality_gap_W``, ``duality_gap_rel``, ``residual_rel`` (worst violation at the
        collocation points, fraction of the limit), ``max_force_N``, ``max_excursion_m``,
        ``max_velocity_m_s``, ``max_power_W``, ``reactive_energy_J`` (∫ max(fp v, 0) dt, the
        energy the PTO puts into the body), ``force_violation_rel`` and
        ``excursion_violation_rel`` (on a grid ``check_oversample`` × finer than the
        collocation), ``max_violation_rel`` (the worst of the two), ``unconstrained_power_W``
        (Σ|Fe_k|²/(8B_k) on the same band), ``status`` (string), ``solve_s``,
        ``iterations``, ``n_frequencies``, ``band_lo_rad_s``, ``band_hi_rad_s``,
        ``n_collocation``, ``collocation_per_sample``, ``fmax_N`` and ``xmax_m`` (NaN for
        none), ``duration_s`` (covered), ``n_windows``; per window (dimension ``window``):
        ``window_start_s``, ``window_mean_power_W``, ``window_duality_gap_rel``,
        ``window_status``, ``window_iterations``; with ``timeseries`` (dimension ``time``):
        ``pto_force_N``, ``position_m``, ``velocity_m_s``, ``excitation_force_N``,
        ``absorbed_power_W``. Unless ``status`` is ``"optimal"`` the power, energy and
        figures of the force are NaN: ``dual_bound_W`` is then still a valid upper bound
        (``max_iterations``, ``time_limit``) or NaN (``infeasible``). Deterministic: the same
        inputs give the same numbers (``solve_s`` apart), unless a time limit is reached.

    Raises
    ------
    ParameterError
        A malformed force, an empty band, a window that does not fit.
    """
    cfg = BoundConfig() if config is None else config
    if not isinstance(cfg, BoundConfig):
        raise ParameterError(f"config must be a BoundConfig, got {type(cfg).__name__}")
    start = time.perf_counter()
    series = force_series(fe)
    slices = _window_slices(series.values_N.size, series.dt_s, cfg.window_s)
    windows = []
    for sl in slices:
        prob = window_problem(series.values_N[sl], series.dt_s,
                              series.t0_s + sl.start * series.dt_s, db, cfg.omega_min_rad_s,
                              cfg.omega_max_rad_s)
        m = collocation_points(prob.n_samples, cfg.collocation_per_sample)
        out = solve_window(prob, _blocks(prob, cfg, m), m, gap_tol=cfg.gap_tol,
                           residual_tol=cfg.residual_tol, max_iterations=cfg.max_iterations,
                           time_limit_s=cfg.time_limit_s)
        diag = _diagnostics(prob, out, cfg, m) if out.status == STATUS_OPTIMAL else None
        windows.append((prob, out, diag, m))
    ds = _dataset(windows, cfg, timeseries)
    ds["solve_s"] = ((), time.perf_counter() - start,
                     {"units": "s", "long_name": "wall time of the whole computation"})
    return ds


def _dataset(windows: list, cfg: BoundConfig, timeseries: bool) -> xr.Dataset:
    probs = [w[0] for w in windows]
    outs = [w[1] for w in windows]
    diags = [w[2] for w in windows]
    status = _worst([o.status for o in outs])
    ok = status == STATUS_OPTIMAL
    duration = float(sum(p.period_s for p in probs))
    nan = math.nan
    energy = float(sum(o.primal_W * p.period_s for o, p in zip(outs, probs)))
    dual_energy = float(sum(o.dual_bound_W * p.period_s for o, p in zip(outs, probs)))
    mean_power = energy / duration if ok else nan
    dual_bound = dual_energy / duration if status != STATUS_INFEASIBLE else nan
    gap = dual_bound - mean_power
    agg = {}
    if ok:
        agg = {
            "max_force_N": max(d["max_force_N"] for d in diags),
            "max_excursion_m": max(d["max_excursion_m"] for d in diags),
            "max_velocity_m_s": max(d["max_velocity_m_s"] for d in diags),
            "max_power_W": max(d["max_power_W"] for d in diags),
            "reactive_energy_J": sum(d["reactive_energy_J"] for d in diags),
            "force_violation_rel": max(d["force_violation_rel"] for d in diags),
            "excursion_violation_rel": max(d["excursion_violation_rel"] for d in diags),
        }
    get = lambda key: agg.get(key, nan)  # noqa: E731
    unconstrained = float(sum(p.unconstrained_power_W() * p.period_s for p in probs)) / duration
    band_lo = min(float(p.omega_rad_s[0]) for p in probs)
    band_hi = max(float(p.omega_rad_s[-1]) for p in probs)
    m0 = windows[0][3]

    def scalar(value, units, long_name):
        return ((), value, {"units": units, "long_name": long_name})

    data = {
        "mean_power_W": scalar(mean_power, "W", "mean absorbed power of the optimal PTO force"),
        "energy_absorbed_J": scalar(energy if ok else nan, "J",
                                    "energy absorbed over the covered duration"),
        "dual_bound_W": scalar(dual_bound, "W", "certified upper bound D(y) of the mean power "
                               "(collocation problem)"),
        "duality_gap_W": scalar(gap, "W", "dual bound minus mean power"),
        "duality_gap_rel": scalar(gap / dual_bound if ok and dual_bound != 0 else
                                  (0.0 if ok else nan), "1",
                                  "duality gap relative to the dual bound"),
        "residual_rel": scalar(max(o.residual for o in outs), "1",
                               "worst limit violation at the collocation points, "
                               "fraction of the limit"),
        "max_force_N": scalar(get("max_force_N"), "N", "max |fp| (fine check grid)"),
        "max_excursion_m": scalar(get("max_excursion_m"), "m", "max |x| (fine check grid)"),
        "max_velocity_m_s": scalar(get("max_velocity_m_s"), "m/s", "max |v| (fine check grid)"),
        "max_power_W": scalar(get("max_power_W"), "W", "max |fp v| (fine check grid)"),
        "reactive_energy_J": scalar(get("reactive_energy_J"), "J",
                                    "energy the PTO puts into the body, integral of "
                                    "max(fp v, 0)"),
        "force_violation_rel": scalar(get("force_violation_rel"), "1",
                                      "max(0, max|fp|/fmax - 1) between collocation points"),
        "excursion_violation_rel": scalar(get("excursion_violation_rel"), "1",
                                          "max(0, max|x|/xmax - 1) between collocation "
                                          "points"),
        "max_violation_rel": scalar(max(get("force_violation_rel"),
                                        get("excursion_violation_rel")) if ok else nan, "1",
                                    "worst violation of a limit between collocation points"),
        "unconstrained_power_W": scalar(unconstrained, "W",
                                        "sum of |Fe_k|^2/(8 B_k) over the band"),
        "status": scalar(status, "1", "solver status (optimal, max_iterations, time_limit, "
                         "infeasible)"),
        "iterations": scalar(int(sum(o.iterations for o in outs)), "1",
                             "ADMM iterations, all windows"),
        "n_frequencies": scalar(int(probs[0].n_frequencies), "1",
                                "PTO force frequencies per window"),
        "band_lo_rad_s": scalar(band_lo, "rad/s", "lowest PTO force frequency"),
        "band_hi_rad_s": scalar(band_hi, "rad/s", "highest PTO force frequency"),
        "n_collocation": scalar(int(m0), "1", "collocation instants per window"),
        "collocation_per_sample": scalar(m0 / probs[0].n_samples, "1",
                                         "collocation instants per force sample"),
        "fmax_N": scalar(nan if cfg.fmax_N is None else cfg.fmax_N, "N",
                         "PTO force limit (NaN: none)"),
        "xmax_m": scalar(nan if cfg.xmax_m is None else cfg.xmax_m, "m",
                         "excursion limit (NaN: none)"),
        "duration_s": scalar(duration, "s", "duration covered by the windows"),
        "n_windows": scalar(len(windows), "1", "windows, each solved as one period"),
        "window_start_s": ("window", np.array([p.t0_s for p in probs]), {"units": "s"}),
        "window_mean_power_W": ("window", np.array([o.primal_W if o.status == STATUS_OPTIMAL
                                                    else nan for o in outs]), {"units": "W"}),
        "window_duality_gap_rel": ("window", np.array([
            (o.dual_bound_W - o.primal_W) / o.dual_bound_W
            if o.status == STATUS_OPTIMAL and o.dual_bound_W != 0 else
            (0.0 if o.status == STATUS_OPTIMAL else nan) for o in outs]), {"units": "1"}),
        "window_status": ("window", np.array([o.status for o in outs], dtype=object),
                          {"units": "1"}),
        "window_iterations": ("window", np.array([o.iterations for o in outs]),
                              {"units": "1"}),
    }
    ds = xr.Dataset(data)
    if timeseries:
        parts = [_series(p, o) for p, o in zip(probs, outs)]
        t = np.concatenate([s["time"] for s in parts])
        long = {"pto_force_N": ("N", "optimal PTO force fp"),
                "position_m": ("m", "heave position x"),
                "velocity_m_s": ("m/s", "heave velocity v"),
                "excitation_force_N": ("N", "excitation force fe (periodic per window)"),
                "absorbed_power_W": ("W", "instantaneous absorbed power -fp v")}
        for key, (units, name) in long.items():
            values = np.concatenate([s[key] for s in parts])
            if not ok:
                values = np.full_like(values, nan)
            ds[key] = ("time", values, {"units": units, "long_name": name})
        ds = ds.assign_coords(time=("time", t, {"units": "s"}))
    ds.attrs.update({
        "constraint_set": cfg.constraint_set,
        "method": "ADMM with FFT collocation operators, duality-gap certificate",
        "energy_sign_convention": "absorbed = integral of -fp * velocity",
        **cfg.as_attrs(),
    })
    return ds
