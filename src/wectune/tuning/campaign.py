"""A tuning campaign: choose estimator parameters on training records, judge them on the rest.

The campaign answers "which controller to deploy": every candidate (an estimator setting,
:mod:`wectune.tuning.grid`) runs under every controller on the *training* records at one
force limit; the best feasible candidate of each estimator × controller is chosen by the
objective; the chosen ones, the paper's methods with their published parameters and the
paper's offline HHT run on the *held-out* records, with the constrained optimum
(:mod:`wectune.bound`) as the yardstick.

Objective (over the training records whose reading succeeded):

- ``cwr``: mean capture width ratio;
- ``energy``: mean absorbed energy.

A candidate is *feasible* for a controller when its run succeeded on every training record
and its largest excursion stays within ``xmax_m`` on every one (default: the body's draught,
beyond which linear hydrodynamics does not hold) and, when ``max_p2a`` is given, its mean
peak-to-average power ratio (the PTO rating) is at most ``max_p2a``.

The reference is the paper's offline HHT (its published parameters) under reactive control
at the same force limit; ``ratio_best_causal_to_offline_hht`` is the held-out mean absorbed
energy of the best causal method (chosen on the training records only) over the reference's,
and ``ratio_best_causal_to_best_offline_hht`` the same over the offline HHT under whichever
controller absorbs most on the held-out records (the stricter comparison).

Every stage runs as a sweep (:func:`wectune.study.sweep.run_sweep`) into one Zarr store:
the training candidates each in their own group (on the training records only), the held-out
evaluation in another (on the held-out records only), so a campaign resumes like a sweep and
no held-out record is ever run under a training configuration.
"""
from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from wectune.errors import ConfigError
from wectune.pipeline.cases import (BoundSpec, ConstraintSpec, constraint_name,
                                    estimator_spec)
from wectune.tuning.grid import Candidate
from wectune.tuning.split import RecordSplit

#: Objectives a campaign can maximise (see the module docstring).
OBJECTIVES = ("cwr", "energy")
#: The per-record metric each objective averages.
OBJECTIVE_METRIC = {"cwr": "cwr", "energy": "energy_absorbed_J"}
#: Held-out energy ratio the "beat the paper" goal asks of the best causal method.
TARGET_RATIO = 1.10
#: The paper's methods, run with their published parameters on the held-out records
#: (name -> method); ``HHT`` is the offline reference.
PAPER_METHODS = {"EKF": "ekf", "FLL": "fll", "HHT": "hht", "HHT-online": "hht-online"}
REFERENCE = ("HHT", "reactive")
#: How each method is labelled on the ``estimator`` coordinate.
METHOD_LABELS = {method: name for name, method in PAPER_METHODS.items()}


def method_label(method: str) -> str:
    """The label of a method (``fll`` -> ``FLL``, ``hht-online`` -> ``HHT-online``)."""
    return METHOD_LABELS.get(method, method)
#: Controllers a campaign tunes for by default: the paper's laws, the constraint-aware ones
#: (:mod:`wectune.control`), and the reactive optimum designed for a smaller amplitude than
#: estimated (more power for more stroke: feasibility on the training records decides).
DEFAULT_CONTROLLERS = ("passive", "reactive", "passive-opt", "reactive-opt",
                       "reactive-opt:amplitude_scale=0.85", "reactive-opt:amplitude_scale=0.7",
                       "reactive-total", "reactive-soft")
#: Bound sets of the held-out evaluation: the force limit alone, and force and stroke.
BOUND_SETS = ("force", "force+stroke")


@dataclass(frozen=True)
class TuneSpec:
    """What a campaign optimises and under which limits.

    Attributes
    ----------
    fmax_N : float
        Force limit of every run, N (passive: of the force; reactive: of each term, as in
        the paper; the constraint-aware laws: of the total force).
    xmax_m : float or None
        Excursion a feasible candidate keeps within on every training record, m; None: the
        body's draught.
    objective : str
        One of :data:`OBJECTIVES`.
    controllers : tuple of str
        PTO laws to tune for (every candidate runs under each).
    max_p2a : float or None
        Largest mean peak-to-average power ratio a feasible candidate may have; None: no
        rating limit.
    """

    fmax_N: float = 5e5
    xmax_m: float | None = None
    objective: str = "cwr"
    controllers: tuple[str, ...] = DEFAULT_CONTROLLERS
    max_p2a: float | None = None

    def __post_init__(self) -> None:
        if self.objective not in OBJECTIVES:
            raise ConfigError(f"--objective must be one of {', '.join(OBJECTIVES)}, got "
                              f"{self.objective!r}")
        if not (math.isfinite(self.fmax_N) and self.fmax_N > 0):
            raise ConfigError(f"--fmax must be a positive force in N, got {self.fmax_N!r}")
        if self.xmax_m is not None and not (math.isfinite(self.xmax_m) and self.xmax_m > 0):
            raise ConfigError(f"--xmax must be a positive excursion in m, got {self.xmax_m!r}")
        if self.max_p2a is not None and not (math.isfinite(self.max_p2a)
                                             and self.max_p2a >= 1):
            raise ConfigError(f"--max-p2a must be a ratio >= 1, got {self.max_p2a!r}")
        if not self.controllers:
            raise ConfigError("tune: at least one controller is required")


def _constraint(spec: TuneSpec) -> ConstraintSpec:
    return ConstraintSpec(constraint_name(spec.fmax_N), spec.fmax_N)


def _training_config(cfg, candidate: Candidate, spec: TuneSpec, xmax_m: float):
    return dataclasses.replace(
        cfg, estimators=(candidate.spec(method_label(candidate.method)),),
        controllers=tuple(spec.controllers), constraints=(_constraint(spec),), bound=None,
        stroke_limit_m=xmax_m)


def _ok_records(ds) -> np.ndarray:
    return np.flatnonzero(np.asarray(ds["record_status"].values) == "ok")


def _case(ds, name: str, controller: str, variable: str, records) -> np.ndarray:
    """``variable`` of one case (the campaign's one constraint) over ``records``."""
    sel = ds[variable].isel(record=records).sel(estimator=name, controller=controller)
    if "constraint" in sel.dims:
        sel = sel.isel(constraint=0)
    return np.ravel(sel.values)


def _case_values(ds, name: str, controller: str, metric: str, records) -> np.ndarray:
    return _case(ds, name, controller, metric, records).astype(float)


def _case_status(ds, name: str, controller: str, records) -> np.ndarray:
    return np.asarray([str(v) for v in _case(ds, name, controller, "status", records)])


def score_candidate(ds, name: str, controller: str, spec: TuneSpec, xmax_m: float) -> dict:
    """Training score and feasibility of one candidate under one controller.

    Parameters
    ----------
    ds : xr.Dataset
        The candidate's group of the store (records along ``record``).
    name : str
        The candidate's estimator label in ``ds``.
    controller : str
        The PTO law.
    spec : TuneSpec
        Objective and limits.
    xmax_m : float
        Excursion limit of feasibility, m.

    Returns
    -------
    dict
        ``score`` (the objective; NaN when no record ran), ``feasible``, ``why`` (the first
        reason it is not, or ""), ``n_records``, ``cwr_mean``, ``energy_absorbed_J_mean``,
        ``max_excursion_m_max``, ``p2a_mean``.
    """
    records = _ok_records(ds)
    out: dict[str, Any] = {"n_records": int(records.size)}
    if records.size == 0:
        return {**out, "score": math.nan, "feasible": False,
                "why": "no training record was read", "cwr_mean": math.nan,
                "energy_absorbed_J_mean": math.nan, "max_excursion_m_max": math.nan,
                "p2a_mean": math.nan}
    status = _case_status(ds, name, controller, records)
    metric = {m: _case_values(ds, name, controller, m, records)
              for m in ("cwr", "energy_absorbed_J", "max_excursion_m", "p2a")}
    ran = status == "ok"
    out.update({
        "cwr_mean": _mean(metric["cwr"][ran]),
        "energy_absorbed_J_mean": _mean(metric["energy_absorbed_J"][ran]),
        "max_excursion_m_max": float(np.max(metric["max_excursion_m"][ran]))
        if ran.any() else math.nan,
        "p2a_mean": _mean(metric["p2a"][ran]),
    })
    out["score"] = out[f"{OBJECTIVE_METRIC[spec.objective]}_mean"]
    why = ""
    if not ran.all():
        why = f"the run failed on {int((~ran).sum())} of {ran.size} training records"
    elif not np.isfinite(metric[OBJECTIVE_METRIC[spec.objective]]).all():
        why = "the objective is not finite on every training record"
    elif out["max_excursion_m_max"] > xmax_m:
        why = f"excursion {out['max_excursion_m_max']:.3g} m exceeds xmax {xmax_m:.3g} m"
    elif spec.max_p2a is not None and not out["p2a_mean"] <= spec.max_p2a:
        why = f"mean p2a {out['p2a_mean']:.3g} exceeds max_p2a {spec.max_p2a:.3g}"
    out["feasible"] = not why
    out["why"] = why
    return out


def _mean(values: np.ndarray) -> float:
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    return float(values.mean()) if values.size else math.nan


def select_best(scores: list[dict]) -> dict | None:
    """The feasible entry of ``scores`` with the highest ``score`` (ties: the first)."""
    best = None
    for entry in scores:
        if entry["feasible"] and math.isfinite(entry["score"]) and \
                (best is None or entry["score"] > best["score"]):
            best = entry
    return best


def _tuned_names(best: dict[tuple[str, str], dict]) -> dict[str, tuple[Candidate, str]]:
    """Held-out labels of the chosen candidates: one per distinct candidate."""
    names: dict[str, tuple[Candidate, str]] = {}
    by_key: dict[str, str] = {}
    for (_method, _controller), entry in best.items():
        cand: Candidate = entry["candidate"]
        if cand.key in by_key:
            continue
        if cand.method == "constant":
            base = f"fixed-{float(cand.params['value_rad_s']):g}"
        else:
            base = f"{method_label(cand.method)}-tuned"
        name, i = base, 2
        while name in names or name in PAPER_METHODS:
            name, i = f"{base}-{i}", i + 1
        names[name] = (cand, cand.key)
        by_key[cand.key] = name
    return names


def held_out_config(cfg, tuned: dict[str, tuple[Candidate, str]], spec: TuneSpec,
                    xmax_m: float):
    """The held-out evaluation: the paper's methods and the chosen candidates, with bounds."""
    estimators = [estimator_spec(method, name=name) for name, method in PAPER_METHODS.items()]
    estimators += [cand.spec(name) for name, (cand, _) in tuned.items()]
    controllers = tuple(dict.fromkeys(tuple(spec.controllers) + (REFERENCE[1],)))
    return dataclasses.replace(
        cfg, estimators=tuple(estimators), controllers=controllers,
        constraints=(_constraint(spec),), stroke_limit_m=xmax_m,
        bound=BoundSpec(sets=BOUND_SETS, xmax_m=xmax_m))


def evaluate_held_out(ds, name: str, controller: str) -> dict:
    """Held-out figures of one method (estimator label × controller) over the read records."""
    records = _ok_records(ds)
    status = _case_status(ds, name, controller, records)
    ran = status == "ok"
    out: dict[str, Any] = {"n_records": int(records.size), "n_failed_runs": int((~ran).sum())}
    for metric in ("cwr", "energy_absorbed_J", "mean_power_W", "p2a",
                   "stroke_exceedance_fraction"):
        out[f"{metric}_mean"] = _mean(_case_values(ds, name, controller, metric, records)[ran])
    for metric in ("max_excursion_m", "max_force_N"):
        values = _case_values(ds, name, controller, metric, records)[ran]
        out[f"{metric}_max"] = float(np.max(values)) if values.size else math.nan
    if "fraction_of_bound" in ds:
        for bset in ds["bound_set"].values:
            key = "fraction_of_bound_" + str(bset).replace("+", "_")
            values = _case_values(ds.sel(bound_set=bset), name, controller,
                                  "fraction_of_bound", records)[ran]
            out[key + "_mean"] = _mean(values)
            finite = values[np.isfinite(values)]
            # above 1: the run beat the optimum over forces band-limited to the database
            # grid (a clipped force has harmonics above it), see wectune.bound
            out[key + "_max"] = float(finite.max()) if finite.size else math.nan
    return out


def run_tuning(cfg, split: RecordSplit, candidates: list[Candidate], spec: TuneSpec,
               store_path: str | os.PathLike, *, executor=None,
               progress: bool = False) -> dict:
    """Run a tuning campaign (module docstring) and return its result.

    Parameters
    ----------
    cfg : StudyConfig
        Body, time step, ``mean_after_s``, water depth (its estimators, controllers,
        constraints and records are replaced by the campaign's).
    split : RecordSplit
        Training and held-out records.
    candidates : list of Candidate
        The settings to try (:func:`wectune.tuning.grid.default_candidates`).
    spec : TuneSpec
        Objective, limits, controllers.
    store_path : path
        Zarr store of the campaign's sweeps (resumable).
    executor : DaskExecutor or LocalExecutor, optional
        Where records run (default: a local Dask cluster of two workers).
    progress : bool
        Progress bars on stderr.

    Returns
    -------
    dict
        JSON-able: the split, the limits, every candidate's training scores, the chosen
        candidate per estimator × controller, ``best_causal`` (``estimator``,
        ``controller``, ``params`` as ``wectune simulate`` takes them), ``held_out`` (every
        method's held-out figures, fractions of the bound included), ``reference`` and
        ``ratio_best_causal_to_offline_hht``.
    """
    from wectune.study.sweep import open_sweep, run_sweep

    if not candidates:
        raise ConfigError("tune: no candidates to try")
    context = cfg.context_spec.load()
    xmax = spec.xmax_m if spec.xmax_m is not None else float(context.db.draught_m)
    if not (math.isfinite(xmax) and xmax > 0):
        raise ConfigError("tune: the database gives no draught; give --xmax")
    training = [(_training_config(cfg, c, spec, xmax),
                 {"tune": "train", "candidate": c.key}) for c in candidates]
    train_report = run_sweep(cfg, store_path, list(split.train), configurations=training,
                             executor=executor, progress=progress)
    if train_report.n_lost:
        raise ConfigError(f"tune: {train_report.n_lost} training tasks were lost by the "
                          "cluster; run the same command again to finish them")

    scores: list[dict] = []
    for cand, group in zip(candidates, train_report.groups):
        ds = open_sweep(store_path, group)
        for controller in spec.controllers:
            entry = score_candidate(ds, method_label(cand.method), controller, spec, xmax)
            scores.append({"candidate": cand, "method": cand.method,
                           "controller": controller, "causal": cand.causal, **entry})
    best: dict[tuple[str, str], dict] = {}
    for method in dict.fromkeys(c.method for c in candidates):
        for controller in spec.controllers:
            chosen = select_best([s for s in scores if s["method"] == method
                                  and s["controller"] == controller])
            if chosen is not None:
                best[(method, controller)] = chosen
    causal_best = select_best([s for s in scores if s["causal"]])
    tuned = _tuned_names(best)
    name_of = {key: name for name, (_, key) in tuned.items()}

    evaluation = held_out_config(cfg, tuned, spec, xmax)
    test_report = run_sweep(cfg, store_path, list(split.test),
                            configurations=[(evaluation, {"tune": "held-out"})],
                            executor=executor, progress=progress)
    if test_report.n_lost:
        raise ConfigError(f"tune: {test_report.n_lost} held-out tasks were lost by the "
                          "cluster; run the same command again to finish them")
    test_ds = open_sweep(store_path, test_report.groups[0])

    held_out = []
    for est in evaluation.estimators:
        tuned_entry = tuned.get(est.name)
        for controller in evaluation.controllers:
            row = {"name": est.name, "method": est.method, "controller": controller,
                   "tuned": tuned_entry is not None,
                   "causal": tuned_entry[0].causal if tuned_entry
                   else Candidate(est.method).causal,
                   "params": dict(tuned_entry[0].params) if tuned_entry else {},
                   **evaluate_held_out(test_ds, est.name, controller)}
            held_out.append(row)
    reference = next(r for r in held_out if (r["name"], r["controller"]) == REFERENCE)
    offline = [r for r in held_out if r["name"] == REFERENCE[0]]
    best_offline = max(offline, key=lambda r: (np.nan_to_num(r["energy_absorbed_J_mean"],
                                                             nan=-np.inf)))

    result: dict[str, Any] = {
        "n_records": len(split.train) + len(split.test),
        "split": split.as_dict(),
        "objective": spec.objective,
        "fmax_N": spec.fmax_N,
        "xmax_m": xmax,
        "max_p2a": spec.max_p2a,
        "controllers": list(spec.controllers),
        "store": str(store_path),
        "candidates": [{k: (v.command_line() if k == "candidate" else v)
                        for k, v in s.items()} for s in scores],
        "chosen": [{"method": m, "controller": c, "name": name_of[e["candidate"].key],
                    "params": dict(e["candidate"].params), "train_score": e["score"]}
                   for (m, c), e in best.items()],
        "held_out": held_out,
        "reference": {"name": REFERENCE[0], "controller": REFERENCE[1],
                      "energy_absorbed_J_mean": reference["energy_absorbed_J_mean"],
                      "cwr_mean": reference["cwr_mean"]},
        "best_offline_hht": {"name": REFERENCE[0], "controller": best_offline["controller"],
                             "energy_absorbed_J_mean": best_offline["energy_absorbed_J_mean"],
                             "cwr_mean": best_offline["cwr_mean"]},
        "target_ratio": TARGET_RATIO,
    }
    if causal_best is None:
        result.update(best_causal=None, ratio_best_causal_to_offline_hht=math.nan,
                      ratio_best_causal_to_offline_hht_cwr=math.nan,
                      ratio_best_causal_to_best_offline_hht=math.nan, target_reached=False)
        return result
    cand: Candidate = causal_best["candidate"]
    name = name_of[cand.key]
    row = next(r for r in held_out
               if r["name"] == name and r["controller"] == causal_best["controller"])
    ratio = row["energy_absorbed_J_mean"] / reference["energy_absorbed_J_mean"]
    result.update({
        "best_causal": {**cand.command_line(), "controller": causal_best["controller"],
                        "name": name, "train_score": causal_best["score"]},
        "best_causal_held_out": row,
        "ratio_best_causal_to_offline_hht": ratio,
        "ratio_best_causal_to_offline_hht_cwr": row["cwr_mean"] / reference["cwr_mean"],
        "ratio_best_causal_to_best_offline_hht":
            row["energy_absorbed_J_mean"] / best_offline["energy_absorbed_J_mean"],
        "target_reached": bool(ratio >= TARGET_RATIO),
    })
    return result
