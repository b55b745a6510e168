"""The reference study's claims, checked against the numbers of a run.

Each claim of the reference study (its §V–VI and conclusion) is turned into a measurable
statement, evaluated on the study dataset, and reported beside the paper's own figures with a verdict: ``"agrees"``,
``"disagrees"`` or ``"not evaluated"`` (the run lacks the estimator, controller or sea states
the claim needs). Nothing here knows the expected answer: every number comes from the dataset.

Conventions:

- the claims about real seas use every sea state except the two-wave case (and regular waves);
- "constrained" is the constraint with the smallest finite ``fmax_N``; the paper's passive
  control results are constrained at 500 kN, so the passive claims use it too;
- energy gains are ratios of absorbed energy, HHT over EKF (or FLL), per sea state; runs whose
  status is not ``"ok"`` are left out and counted;
- the narrowband measure is β = ω1,fe/ωe,fe − 1 of the force spectrum (0 for a single tone).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

#: Relative tolerance for "the mean estimate converges to a spectral frequency".
CONVERGENCE_RTOL = 0.05

#: The paper's Table II (rad/s), for the report's side-by-side numbers.
PAPER_TABLE2 = {
    "force_omega_e": [0.54, 0.66, 0.59, 0.56, 0.72, 0.82],
    "force_omega_1": [0.55, 0.73, 0.63, 0.59, 0.76, 0.87],
    "EKF": [0.56, 0.75, 0.65, 0.60, 0.78, 0.88],
    "FLL": [0.53, 0.63, 0.57, 0.55, 0.70, 0.80],
    "HHT": [0.62, 1.01, 0.80, 0.73, 0.90, 0.97],
}
#: The paper's Table I.
PAPER_TABLE1 = {
    "Hs_m": [1.26, 1.43, 1.18, 1.39, 1.42, 1.62],
    "omega_p": [0.52, 1.22, 0.52, 0.57, 0.74, 0.93],
    "omega_e": [0.59, 0.94, 0.80, 0.80, 0.90, 0.97],
    "omega_1": [0.70, 1.18, 1.13, 1.18, 1.06, 1.08],
}
PAPER_SEA_STATES = ["S1", "S2", "S3", "S4", "S5", "S6"]


@dataclass
class Claim:
    """One claim of the paper beside this run's measurement."""

    key: str
    statement: str
    paper: str
    measured: str = ""
    verdict: str = "not evaluated"
    numbers: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"key": self.key, "statement": self.statement, "paper": self.paper,
                "measured": self.measured, "verdict": self.verdict, "numbers": self.numbers}


def _mean_rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.mean(np.abs(a - b) / b))


def _paper_mean_rel(est: str, ref: str) -> float:
    return _mean_rel(np.array(PAPER_TABLE2[est]), np.array(PAPER_TABLE2[ref]))


def _pearson(a: np.ndarray, b: np.ndarray) -> float:
    if a.size < 3 or np.ptp(a) == 0 or np.ptp(b) == 0:
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


def _spearman(a: np.ndarray, b: np.ndarray) -> float:
    rank = lambda x: np.argsort(np.argsort(x)).astype(float)  # noqa: E731 (no ties expected)
    return _pearson(rank(a), rank(b))


class _View:
    """Helpers over a study dataset: which estimator is which, which sea states count."""

    def __init__(self, ds: xr.Dataset, two_wave: str):
        self.ds = ds
        methods = (ds["estimator_method"].values if "estimator_method" in ds.coords
                   else [str(e).lower() for e in ds["estimator"].values])
        self.by_method: dict[str, str] = {}
        for name, method in zip(ds["estimator"].values, methods):
            self.by_method.setdefault(str(method), str(name))
        labels = [str(s) for s in ds["record"].values]
        self.two_wave = two_wave if two_wave in labels else None
        self.seas = [s for s in labels if s != two_wave and not s.startswith("regular")]
        self.constrained = self._constraint(constrained=True)
        self.unconstrained = self._constraint(constrained=False)

    def _constraint(self, constrained: bool) -> str | None:
        names = [str(k) for k in self.ds["constraint"].values]
        fmax = (self.ds["fmax_N"].values if "fmax_N" in self.ds.coords
                else np.full(len(names), np.nan))
        finite = [(f, n) for f, n in zip(fmax, names) if np.isfinite(f)]
        if constrained:
            return min(finite)[1] if finite else None
        free = [n for f, n in zip(fmax, names) if not np.isfinite(f)]
        return free[0] if free else None

    def est(self, method: str) -> str | None:
        return self.by_method.get(method)

    def omega(self, method: str, seas: list[str]) -> np.ndarray:
        return self.ds["omega_hat_mean"].sel(estimator=self.est(method),
                                             record=seas).values.astype(float)

    def stat(self, name: str, seas: list[str]) -> np.ndarray:
        return self.ds[name].sel(record=seas).values.astype(float)

    def gains(self, controller: str, constraint: str, over: str) -> tuple[dict, list[str]]:
        """E_HHT / E_over per sea state (ok runs only); also the sea states left out."""
        ds = self.ds
        out, left_out = {}, []
        for s in self.seas:
            sel = dict(record=s, controller=controller, constraint=constraint)
            e_h = ds["energy_absorbed_J"].sel(estimator=self.est("hht"), **sel)
            e_o = ds["energy_absorbed_J"].sel(estimator=self.est(over), **sel)
            ok = (str(ds["status"].sel(estimator=self.est("hht"), **sel).values) == "ok"
                  and str(ds["status"].sel(estimator=self.est(over), **sel).values) == "ok")
            if ok and float(e_o) > 0 and np.isfinite(float(e_h)):
                out[s] = float(e_h) / float(e_o)
            else:
                left_out.append(s)
        return out, left_out


def _fmt_list(values: dict | list, digits: int = 2) -> str:
    if isinstance(values, dict):
        return ", ".join(f"{k} {v:.{digits}f}" for k, v in values.items())
    return ", ".join(f"{v:.{digits}f}" for v in values)


def _claim_tracks(view: _View, method: str, target: str, other: str, key: str,
                  label: str, paper_two_wave: float) -> Claim:
    names = {"force_omega_1": "ω1,fe", "force_omega_e": "ωe,fe"}
    paper_err = _paper_mean_rel(method.upper(), target)
    claim = Claim(
        key=key,
        statement=f"The mean {label} estimate converges to the {names[target]} of the "
                  "excitation force spectrum.",
        paper=f"S1–S6: mean |ω̄−{names[target]}|/{names[target]} = {100 * paper_err:.1f} % "
              f"(Table II); two-wave: {paper_two_wave:.2f} rad/s vs {names[target]} "
              f"{0.96 if target == 'force_omega_1' else 0.94:.2f}.")
    if view.est(method) is None or not view.seas:
        claim.measured = f"no {label} estimator or no sea states in this run"
        return claim
    w = view.omega(method, view.seas)
    err_t = _mean_rel(w, view.stat(target, view.seas))
    err_o = _mean_rel(w, view.stat(other, view.seas))
    parts = [f"{len(view.seas)} sea states: mean |ω̄−{names[target]}|/{names[target]} = "
             f"{100 * err_t:.1f} %, against {names[other]}: {100 * err_o:.1f} %"]
    agrees = err_t <= CONVERGENCE_RTOL and err_t < err_o
    claim.numbers = {"mean_rel_err_target": err_t, "mean_rel_err_other": err_o,
                     "omega_hat_mean": dict(zip(view.seas, w.tolist()))}
    if view.two_wave is not None:
        w2 = float(view.omega(method, [view.two_wave])[0])
        t2 = float(view.stat(target, [view.two_wave])[0])
        parts.append(f"two-wave: {w2:.3f} rad/s vs {names[target]} {t2:.3f}")
        claim.numbers["two_wave"] = {"omega_hat_mean": w2, "target": t2}
        agrees = agrees and abs(w2 - t2) / t2 <= CONVERGENCE_RTOL
    claim.measured = "; ".join(parts) + "."
    claim.verdict = "agrees" if agrees else "disagrees"
    if not agrees:
        claim.measured += (f" This run does not reproduce the claim (tolerance "
                           f"{100 * CONVERGENCE_RTOL:.0f} %, and closer to {names[target]} "
                           f"than to {names[other]}).")
    return claim


def _claim_hht_uncorrelated(view: _View) -> Claim:
    p = {k: np.array(v) for k, v in PAPER_TABLE2.items()}
    claim = Claim(
        key="hht_uncorrelated",
        statement="The mean HHT estimate has no correlation with the spectral frequencies "
                  "(it matches neither ωe,fe nor ω1,fe).",
        paper=f"S1–S6: HHT mean lies {100 * _mean_rel(p['HHT'], p['force_omega_1']):.0f} % "
              f"above ω1,fe on average; note that the paper's own Table II gives a Pearson "
              f"r = {_pearson(p['HHT'], p['force_omega_1']):.2f} between the HHT means and "
              "ω1,fe, so 'no correlation' means 'no convergence' there.")
    if view.est("hht") is None or len(view.seas) < 1:
        claim.measured = "no HHT estimator or no sea states in this run"
        return claim
    w = view.omega("hht", view.seas)
    f1 = view.stat("force_omega_1", view.seas)
    fe = view.stat("force_omega_e", view.seas)
    dev1, deve = _mean_rel(w, f1), _mean_rel(w, fe)
    r = _pearson(w, f1)
    claim.numbers = {"mean_rel_dev_force_omega_1": dev1, "mean_rel_dev_force_omega_e": deve,
                     "pearson_r_force_omega_1": r,
                     "omega_hat_mean": dict(zip(view.seas, w.tolist()))}
    r_text = f"Pearson r with ω1,fe = {r:.2f}" if math.isfinite(r) else \
        "too few sea states for a correlation"
    claim.measured = (f"HHT mean deviates from ω1,fe by {100 * dev1:.1f} % and from ωe,fe by "
                      f"{100 * deve:.1f} % on average; {r_text}.")
    agrees = min(dev1, deve) > CONVERGENCE_RTOL
    claim.verdict = "agrees" if agrees else "disagrees"
    if not agrees:
        claim.measured += " In this run the HHT mean does converge to a spectral frequency."
    return claim


def _gain_claim(view: _View, key: str, controller: str, constraint: str | None,
                statement: str, paper: str, require_all: bool) -> Claim:
    claim = Claim(key=key, statement=statement, paper=paper)
    needed = [view.est(m) for m in ("hht", "ekf", "fll")]
    if (None in needed or constraint is None or controller not in
            [str(c) for c in view.ds["controller"].values] or not view.seas):
        claim.measured = ("this run lacks HHT, EKF, FLL, the controller, the constraint or "
                          "sea states needed")
        return claim
    parts, verdicts = [], []
    for over in ("ekf", "fll"):
        g, left_out = view.gains(controller, constraint, over)
        if not g:
            parts.append(f"over {over.upper()}: no valid runs")
            verdicts.append(False)
            continue
        vals = np.array(list(g.values()))
        best = max(g, key=g.get)
        claim.numbers[f"gain_over_{over}"] = g
        parts.append(f"HHT/{over.upper()} energy: mean ×{vals.mean():.2f}, max ×{vals.max():.2f} "
                     f"({best}), min ×{vals.min():.2f}"
                     + (f"; left out (status not ok): {', '.join(left_out)}" if left_out
                        else ""))
        verdicts.append(bool(np.all(vals > 1.0)) if require_all else bool(vals.mean() > 1.0))
    claim.measured = f"{controller}, {constraint}: " + "; ".join(parts) + "."
    claim.verdict = "agrees" if all(verdicts) else "disagrees"
    if not all(verdicts):
        claim.measured += (" This run does not show the HHT advantage "
                           + ("in every sea state." if require_all else "on average."))
    return claim


def _claim_narrowband(view: _View) -> Claim:
    claim = Claim(
        key="narrowband_small_gain",
        statement="The HHT advantage is small in narrowband seas and largest in broadband "
                  "(mixed) seas.",
        paper="PC: lowest CWR difference for S1 (narrowband swell), highest for S2 (bimodal): "
              "×1.27 over EKF, ×1.37 over FLL.")
    constraint = view.constrained or view.unconstrained
    if (None in [view.est(m) for m in ("hht", "ekf", "fll")] or len(view.seas) < 3
            or "passive" not in [str(c) for c in view.ds["controller"].values]):
        claim.measured = "needs HHT, EKF, FLL, passive control and at least three sea states"
        return claim
    g_ekf, _ = view.gains("passive", constraint, "ekf")
    g_fll, _ = view.gains("passive", constraint, "fll")
    seas = [s for s in view.seas if s in g_ekf and s in g_fll]
    if len(seas) < 3:
        claim.measured = "fewer than three sea states with valid passive runs"
        return claim
    beta = view.stat("force_omega_1", seas) / view.stat("force_omega_e", seas) - 1.0
    gain = np.array([(g_ekf[s] + g_fll[s]) / 2 for s in seas])
    narrow, broad = seas[int(np.argmin(beta))], seas[int(np.argmax(beta))]
    rho = _spearman(beta, gain)
    claim.numbers = {"bandwidth_beta": dict(zip(seas, beta.tolist())),
                     "mean_gain": dict(zip(seas, gain.tolist())), "spearman_rho": rho,
                     "narrowest": narrow, "broadest": broad}
    g_narrow, g_broad = float(gain[seas.index(narrow)]), float(gain[seas.index(broad)])
    claim.measured = (f"passive, {constraint}: narrowest sea {narrow} (β = {beta.min():.3f}) "
                      f"gain ×{g_narrow:.2f}; broadest {broad} (β = {beta.max():.3f}) gain "
                      f"×{g_broad:.2f}; Spearman ρ(β, gain) = {rho:.2f} over {len(seas)} "
                      "sea states.")
    agrees = g_narrow <= float(np.median(gain)) and rho > 0
    claim.verdict = "agrees" if agrees else "disagrees"
    if not agrees:
        claim.measured += " In this run the gain does not shrink with bandwidth."
    return claim


def _claim_unconstrained_rc(view: _View) -> Claim:
    claim = _gain_claim(
        view, "rc_unconstrained", "reactive", view.unconstrained,
        "Unconstrained RC: HHT absorbs much more, at physically impossible excursions.",
        "HHT up to ×2.64 over EKF and ×1.67 over FLL; body motion from −10 to 10 m "
        "(draught 4 m).", require_all=False)
    if claim.verdict == "not evaluated":
        return claim
    sel = dict(controller="reactive", constraint=view.unconstrained, record=view.seas)
    exc = view.ds["max_excursion_m"].sel(sel) if "max_excursion_m" in view.ds else None
    if exc is not None:
        ok = view.ds["status"].sel(sel) == "ok"
        xmax = float(exc.where(ok).max())
        claim.numbers["max_excursion_m"] = xmax
        claim.measured += f" Largest excursion {xmax:.1f} m."
    return claim


def evaluate_claims(ds: xr.Dataset, two_wave: str = "two-wave") -> list[Claim]:
    """Evaluate the paper's claims on a study dataset.

    Parameters
    ----------
    ds : xr.Dataset
        The study dataset (see :mod:`wectune.study.results`).
    two_wave : str
        Label of the two-wave sea state (excluded from the real-sea claims).

    Returns
    -------
    list of Claim
        In the paper's order, each with the measured numbers and a verdict.
    """
    view = _View(ds, two_wave)
    constrained = view.constrained
    return [
        _claim_tracks(view, "ekf", "force_omega_1", "force_omega_e", "ekf_tracks_omega_1",
                      "EKF", 0.96),
        _claim_tracks(view, "fll", "force_omega_e", "force_omega_1", "fll_tracks_omega_e",
                      "FLL", 0.93),
        _claim_hht_uncorrelated(view),
        _gain_claim(view, "hht_gain_pc", "passive", constrained,
                    "Under passive control, tuning with HHT absorbs more energy than with EKF "
                    "or FLL in every sea state.",
                    "Gain in all cases; up to ×1.27 over EKF and ×1.37 over FLL (S2); average "
                    "+16 % (conclusion).", require_all=True),
        _gain_claim(view, "hht_gain_rc_constrained", "reactive", constrained,
                    "Under constrained reactive control, HHT absorbs more energy on average.",
                    "Average ×1.13 over EKF and ×1.23 over FLL (§V-D); +18 % on average "
                    "(conclusion).", require_all=False),
        _claim_narrowband(view),
        _claim_unconstrained_rc(view),
    ]
