"""The reference study's claims, checked against the numbers of a run, with their magnitudes.

Each claim of the reference study (its §V–VI and conclusion) is turned into one measurable
figure, evaluated on the study dataset, and reported beside the paper's own figure with a
tolerance and a verdict:

- ``"agrees"``: the effect has the paper's direction and its size is within the tolerance of
  the paper's figure (for a correlation: the confidence interval says what the paper says);
- ``"agrees in direction only"``: the direction is the paper's, the size is not;
- ``"disagrees"``: the direction is not the paper's;
- ``"not evaluated"``: the run lacks the estimator, controller or sea states the claim needs.

Nothing here knows the expected answer: every measured number comes from the dataset, and the
tolerances below were fixed, with their reasons, from what limits the comparison (rounding of
the paper's tables, the scatter of spectral statistics of a 30-min record, other seas than the
paper's), not from the outcome of any run.

Conventions:

- the claims about real seas use every sea state except the two-wave case (and regular waves);
- "constrained" is the constraint with the smallest finite ``fmax_N``; the paper's passive
  control results are constrained at 500 kN, so the passive claims use it too;
- energy gains are ratios of absorbed energy, HHT over EKF (or FLL), per sea state; runs whose
  status is not ``"ok"`` are left out and counted;
- the narrowband measure is β = ω1,fe/ωe,fe − 1 of the force spectrum (0 for a single tone);
- confidence intervals of correlations are 95 % intervals over the records by Fisher's z
  transform: z = atanh(r) ± 1.96 σ with σ = 1/√(n−3) for Pearson's r and √(1.06/(n−3)) for
  Spearman's ρ (Fieller, Hartley & Pearson 1957); they need at least four records.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

#: The verdicts, in the order of agreement.
VERDICTS = ("agrees", "agrees in direction only", "disagrees", "not evaluated")

#: Tolerance on a mean relative deviation |ω̄ − ω_spectral|/ω_spectral (absolute, as a
#: fraction). The paper's Table II is rounded to 0.01 rad/s, i.e. ±0.5 % to ±1 % of its
#: 0.54–0.87 rad/s; the spectral statistics of one 30-min record scatter by 1–2 % with the
#: Welch settings (segment phase interference); and the paper's estimator settings are only
#: partly stated. Three percentage points cover the first two with room for the third.
DEVIATION_TOL = 0.03

#: "Converges to a spectral frequency": mean relative deviation at most this (the direction of
#: the HHT claim is that its mean does *not* converge).
CONVERGENCE_RTOL = 0.05

#: Tolerance on a mean energy gain (HHT over EKF or FLL), absolute on the ratio. The paper's
#: gains are for six real Belmullet records; a run has other seas (stand-ins sharing only
#: their spectral statistics, or the user's records), and the paper's own per-sea-state gains
#: spread by about ±0.1 around their mean (×1.0x in S1 to ×1.27/×1.37 in S2), so another set
#: of seas can move the mean by about that much. ±0.10 is that spread.
GAIN_TOL = 0.10

#: Tolerance on the *largest* gain over the sea states: an extreme of six ratios carries the
#: whole per-sea-state spread, not its mean's, and an unconstrained run's energy grows without
#: bound near resonance; ±0.5 on the ratio (a fifth of the paper's ×2.64).
MAX_GAIN_TOL = 0.50

#: The bandwidths of the seas must span at least this in β for the bandwidth claim to be
#: tested: β is a ratio of two statistics that each scatter by ~1 % on a 30-min record, so
#: differences of β below 0.02 are not resolved.
BETA_SPAN_MIN = 0.02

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
    """One claim of the paper beside this run's measurement.

    Attributes
    ----------
    key, statement : str
        Identifier and the claim in words.
    quantity : str
        What ``paper`` and ``measured`` are (with units).
    paper, measured : float or None
        The paper's figure and this run's (None: the paper gives none / not measured).
    tolerance : dict
        ``kind`` ("absolute" or "confidence interval"), ``value`` and ``why``.
    verdict : str
        One of :data:`VERDICTS`.
    paper_text, measured_text : str
        The same in words, with the per-sea-state detail.
    numbers : dict
        Every number behind the verdict.
    """

    key: str
    statement: str
    quantity: str
    paper: float | None
    tolerance: dict
    paper_text: str
    measured: float | None = None
    measured_text: str = ""
    verdict: str = "not evaluated"
    numbers: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"key": self.key, "statement": self.statement, "quantity": self.quantity,
                "paper": self.paper, "measured": self.measured, "tolerance": self.tolerance,
                "verdict": self.verdict, "paper_text": self.paper_text,
                "measured_text": self.measured_text, "numbers": self.numbers}


def magnitude_verdict(direction_ok: bool, paper: float, measured: float,
                      tolerance: float) -> str:
    """The verdict of a claim whose figure is compared within an absolute tolerance.

    Parameters
    ----------
    direction_ok : bool
        The measured effect has the paper's direction.
    paper, measured : float
        The paper's figure and this run's.
    tolerance : float
        Largest |measured − paper| that still agrees in size.
    """
    if not direction_ok or not math.isfinite(measured):
        return "disagrees"
    return "agrees" if abs(measured - paper) <= tolerance else "agrees in direction only"


def fisher_interval(r: float, n: int, spearman: bool = False,
                    level_z: float = 1.959963984540054) -> tuple[float, float]:
    """95 % confidence interval of a correlation over ``n`` records (Fisher's z).

    Returns (nan, nan) for fewer than four records or a non-finite r.
    """
    if n < 4 or not math.isfinite(r):
        return float("nan"), float("nan")
    sigma = math.sqrt((1.06 if spearman else 1.0) / (n - 3))
    z = math.atanh(min(max(r, -0.999999), 0.999999))
    return math.tanh(z - level_z * sigma), math.tanh(z + level_z * sigma)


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


def _r_text(name: str, r: float, ci: tuple[float, float], n: int) -> str:
    if not math.isfinite(r):
        return f"{name}: too few records for a correlation"
    if not math.isfinite(ci[0]):
        return f"{name} = {r:.2f} over {n} records (too few for an interval)"
    return f"{name} = {r:.2f}, 95 % interval [{ci[0]:.2f}, {ci[1]:.2f}] over {n} records"


def sea_origin(ds: xr.Dataset, two_wave: str = "two-wave") -> str:
    """Where the study's seas come from: ``"stand-ins"`` (every sea state a builtin synthetic
    record), ``"records"`` (none is), or ``"mixed"``."""
    if "record_source" not in ds:
        return "records"
    labels = [str(s) for s in ds["record"].values]
    sources = [str(v) for v, s in zip(np.atleast_1d(ds["record_source"].values), labels)
               if s != two_wave and not s.startswith("regular")]
    builtin = [src.startswith("builtin:") for src in sources]
    if builtin and all(builtin):
        return "stand-ins"
    return "mixed" if any(builtin) else "records"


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


def _abs_tol(value: float, why: str) -> dict:
    return {"kind": "absolute", "value": value, "why": why}


_NAMES = {"force_omega_1": "ω1,fe", "force_omega_e": "ωe,fe"}


def _claim_tracks(view: _View, method: str, target: str, other: str, key: str,
                  label: str, paper_two_wave: float) -> Claim:
    nt, no = _NAMES[target], _NAMES[other]
    paper_err = _paper_mean_rel(method.upper(), target)
    claim = Claim(
        key=key,
        statement=f"The mean {label} estimate converges to the {nt} of the excitation force "
                  "spectrum.",
        quantity=f"mean |ω̄ − {nt}| / {nt} over the sea states (fraction)",
        paper=paper_err,
        tolerance=_abs_tol(DEVIATION_TOL, "the paper's Table II is rounded to 0.01 rad/s "
                           "and a 30-min record's spectral statistics scatter by 1–2 %"),
        paper_text=f"S1–S6: mean |ω̄−{nt}|/{nt} = {100 * paper_err:.1f} % (Table II); "
                   f"two-wave: {paper_two_wave:.2f} rad/s vs {nt} "
                   f"{0.96 if target == 'force_omega_1' else 0.94:.2f}.")
    if view.est(method) is None or not view.seas:
        claim.measured_text = f"no {label} estimator or no sea states in this run"
        return claim
    w = view.omega(method, view.seas)
    ft = view.stat(target, view.seas)
    err_t = _mean_rel(w, ft)
    err_o = _mean_rel(w, view.stat(other, view.seas))
    r = _pearson(w, ft)
    ci = fisher_interval(r, len(view.seas))
    claim.measured = err_t
    claim.numbers = {"mean_rel_err_target": err_t, "mean_rel_err_other": err_o,
                     "pearson_r_target": r, "pearson_r_ci95": list(ci),
                     "omega_hat_mean": dict(zip(view.seas, w.tolist()))}
    parts = [f"{len(view.seas)} sea states: mean |ω̄−{nt}|/{nt} = {100 * err_t:.1f} %, "
             f"against {no}: {100 * err_o:.1f} %; {_r_text(f'Pearson r with {nt}', r, ci, len(view.seas))}"]
    if view.two_wave is not None:
        w2 = float(view.omega(method, [view.two_wave])[0])
        t2 = float(view.stat(target, [view.two_wave])[0])
        parts.append(f"two-wave: {w2:.3f} rad/s vs {nt} {t2:.3f}")
        claim.numbers["two_wave"] = {"omega_hat_mean": w2, "target": t2}
    claim.measured_text = "; ".join(parts) + "."
    # direction: the mean estimate is nearer to its spectral frequency than to the other one
    claim.verdict = magnitude_verdict(err_t < err_o, paper_err, err_t, DEVIATION_TOL)
    return claim


def _claim_hht_off_spectral(view: _View) -> Claim:
    p = {k: np.array(v) for k, v in PAPER_TABLE2.items()}
    paper_dev = _mean_rel(p["HHT"], p["force_omega_1"])
    claim = Claim(
        key="hht_off_spectral",
        statement="The mean HHT estimate matches neither ωe,fe nor ω1,fe: it lies above both.",
        quantity="mean (ω̄_HHT − ω1,fe) / ω1,fe over the sea states (fraction)",
        paper=paper_dev,
        tolerance=_abs_tol(DEVIATION_TOL, "as for the EKF and FLL means: Table II's rounding "
                           "and the scatter of a 30-min record's statistics"),
        paper_text=f"S1–S6: the HHT mean lies {100 * paper_dev:.0f} % above ω1,fe on "
                   "average (Table II).")
    if view.est("hht") is None or not view.seas:
        claim.measured_text = "no HHT estimator or no sea states in this run"
        return claim
    w = view.omega("hht", view.seas)
    f1 = view.stat("force_omega_1", view.seas)
    fe = view.stat("force_omega_e", view.seas)
    dev1 = float(np.mean((w - f1) / f1))
    deve = float(np.mean((w - fe) / fe))
    claim.measured = dev1
    claim.numbers = {"mean_rel_dev_force_omega_1": dev1, "mean_rel_dev_force_omega_e": deve,
                     "omega_hat_mean": dict(zip(view.seas, w.tolist()))}
    claim.measured_text = (f"HHT mean lies {100 * dev1:+.1f} % from ω1,fe and {100 * deve:+.1f} % "
                           f"from ωe,fe on average over {len(view.seas)} sea states.")
    claim.verdict = magnitude_verdict(dev1 > CONVERGENCE_RTOL and deve > CONVERGENCE_RTOL,
                                      paper_dev, dev1, DEVIATION_TOL)
    return claim


def _claim_hht_uncorrelated(view: _View) -> Claim:
    p = {k: np.array(v) for k, v in PAPER_TABLE2.items()}
    r_paper = _pearson(p["HHT"], p["force_omega_1"])
    ci_paper = fisher_interval(r_paper, 6)
    claim = Claim(
        key="hht_uncorrelated",
        statement="The mean HHT estimate has no correlation with the spectral frequencies.",
        quantity="Pearson r between the HHT means and ω1,fe over the records",
        paper=0.0,
        tolerance={"kind": "confidence interval", "value": 0.95,
                   "why": "agrees when the 95 % interval of r (Fisher z over the records) "
                          "contains 0, disagrees when it excludes 0"},
        paper_text=f"stated: no correlation (r = 0). The paper's own Table II gives r = "
                   f"{r_paper:.2f} [{ci_paper[0]:.2f}, {ci_paper[1]:.2f}] over its six seas.")
    if view.est("hht") is None or len(view.seas) < 3:
        claim.measured_text = "no HHT estimator or fewer than three sea states in this run"
        return claim
    w = view.omega("hht", view.seas)
    f1 = view.stat("force_omega_1", view.seas)
    r = _pearson(w, f1)
    ci = fisher_interval(r, len(view.seas))
    claim.numbers = {"pearson_r_force_omega_1": r, "ci95": list(ci), "n_records": len(view.seas)}
    claim.measured_text = _r_text("Pearson r with ω1,fe", r, ci, len(view.seas)) + "."
    if not math.isfinite(r) or not math.isfinite(ci[0]):
        return claim
    claim.measured = r
    claim.verdict = "agrees" if ci[0] <= 0.0 <= ci[1] else "disagrees"
    if claim.verdict == "agrees" and ci[1] - ci[0] > 1.0:
        claim.measured_text += " (Too few records to tell: the interval is wide.)"
    return claim


def _gain_claim(view: _View, key: str, controller: str, constraint: str | None,
                statement: str, paper: float, paper_text: str, require_all: bool) -> Claim:
    claim = Claim(key=key, statement=statement,
                  quantity="mean energy gain E_HHT / E_EKF and E_HHT / E_FLL over the sea "
                           "states, averaged over both (ratio)",
                  paper=paper,
                  tolerance=_abs_tol(GAIN_TOL, "the paper's per-sea-state gains spread by "
                                     "about ±0.1 around their mean; other seas can move the "
                                     "mean by that"),
                  paper_text=paper_text)
    needed = [view.est(m) for m in ("hht", "ekf", "fll")]
    if (None in needed or constraint is None or controller not in
            [str(c) for c in view.ds["controller"].values] or not view.seas):
        claim.measured_text = ("this run lacks HHT, EKF, FLL, the controller, the constraint "
                               "or sea states needed")
        return claim
    parts, directions, means = [], [], []
    for over in ("ekf", "fll"):
        g, left_out = view.gains(controller, constraint, over)
        if not g:
            parts.append(f"over {over.upper()}: no valid runs")
            directions.append(False)
            continue
        vals = np.array(list(g.values()))
        best = max(g, key=g.get)
        claim.numbers[f"gain_over_{over}"] = g
        claim.numbers[f"mean_gain_over_{over}"] = float(vals.mean())
        means.append(float(vals.mean()))
        parts.append(f"HHT/{over.upper()} energy: mean ×{vals.mean():.2f}, max ×{vals.max():.2f} "
                     f"({best}), min ×{vals.min():.2f}"
                     + (f"; left out (status not ok): {', '.join(left_out)}" if left_out
                        else ""))
        directions.append(bool(np.all(vals > 1.0)) if require_all else bool(vals.mean() > 1.0))
    claim.measured_text = f"{controller}, {constraint}: " + "; ".join(parts) + "."
    if not means:
        claim.verdict = "disagrees"
        return claim
    claim.measured = float(np.mean(means))
    claim.verdict = magnitude_verdict(all(directions), paper, claim.measured, GAIN_TOL)
    if not all(directions):
        claim.measured_text += (" This run does not show the HHT advantage "
                                + ("in every sea state." if require_all else "on average."))
    return claim


def _claim_narrowband(view: _View) -> Claim:
    claim = Claim(
        key="narrowband_small_gain",
        statement="The HHT advantage is small in narrowband seas and largest in broadband "
                  "(mixed) seas.",
        quantity="Spearman ρ between the bandwidth β = ω1,fe/ωe,fe − 1 and the passive-control "
                 "gain (mean over EKF and FLL) over the records",
        paper=None,
        tolerance={"kind": "confidence interval", "value": 0.95,
                   "why": "agrees when ρ > 0 and its 95 % interval (Fisher z) excludes 0; "
                          "direction only when ρ > 0 but the interval contains 0; tested only "
                          f"when the seas' β spans at least {BETA_SPAN_MIN}"},
        paper_text="no figure: PC gains lowest for S1 (narrowband swell, β = 0.02 in Table II) "
                   "and highest for S2 (bimodal, β = 0.11): ×1.27 over EKF, ×1.37 over FLL.")
    constraint = view.constrained or view.unconstrained
    if (None in [view.est(m) for m in ("hht", "ekf", "fll")] or len(view.seas) < 3
            or "passive" not in [str(c) for c in view.ds["controller"].values]):
        claim.measured_text = ("needs HHT, EKF, FLL, passive control and at least three sea "
                               "states")
        return claim
    g_ekf, _ = view.gains("passive", constraint, "ekf")
    g_fll, _ = view.gains("passive", constraint, "fll")
    seas = [s for s in view.seas if s in g_ekf and s in g_fll]
    if len(seas) < 3:
        claim.measured_text = "fewer than three sea states with valid passive runs"
        return claim
    beta = view.stat("force_omega_1", seas) / view.stat("force_omega_e", seas) - 1.0
    gain = np.array([(g_ekf[s] + g_fll[s]) / 2 for s in seas])
    narrow, broad = seas[int(np.argmin(beta))], seas[int(np.argmax(beta))]
    rho = _spearman(beta, gain)
    ci = fisher_interval(rho, len(seas), spearman=True)
    span = float(np.ptp(beta))
    claim.numbers = {"bandwidth_beta": dict(zip(seas, beta.tolist())),
                     "mean_gain": dict(zip(seas, gain.tolist())), "spearman_rho": rho,
                     "ci95": list(ci), "beta_span": span,
                     "narrowest": narrow, "broadest": broad}
    g_narrow, g_broad = float(gain[seas.index(narrow)]), float(gain[seas.index(broad)])
    claim.measured_text = (
        f"passive, {constraint}: narrowest sea {narrow} (β = {beta.min():.3f}) gain "
        f"×{g_narrow:.2f}; broadest {broad} (β = {beta.max():.3f}) gain ×{g_broad:.2f}; "
        + _r_text("Spearman ρ(β, gain)", rho, ci, len(seas)) + ".")
    if span < BETA_SPAN_MIN:
        claim.measured_text += (f" Not tested: the seas' bandwidths span only {span:.3f} in β "
                                f"(at least {BETA_SPAN_MIN} needed).")
        return claim
    if not math.isfinite(rho):
        return claim
    claim.measured = rho
    if rho <= 0:
        claim.verdict = "disagrees"
        claim.measured_text += " In this run the gain does not grow with bandwidth."
    elif math.isfinite(ci[0]) and ci[0] > 0:
        claim.verdict = "agrees"
    else:
        claim.verdict = "agrees in direction only"
    return claim


def _claim_unconstrained_rc(view: _View) -> Claim:
    claim = Claim(
        key="rc_unconstrained",
        statement="Unconstrained RC: HHT absorbs much more, at physically impossible "
                  "excursions.",
        quantity="largest energy gain E_HHT / E_EKF over the sea states (ratio); direction: "
                 "mean gains over EKF and FLL above 1 and excursions beyond the draught",
        paper=2.64,
        tolerance=_abs_tol(MAX_GAIN_TOL, "a maximum over six seas carries their whole spread, "
                           "and unconstrained energy grows without bound near resonance"),
        paper_text="HHT up to ×2.64 over EKF and ×1.67 over FLL; body motion from −10 to 10 m "
                   "(draught 4 m).")
    needed = [view.est(m) for m in ("hht", "ekf", "fll")]
    if (None in needed or view.unconstrained is None or "reactive" not in
            [str(c) for c in view.ds["controller"].values] or not view.seas):
        claim.measured_text = ("this run lacks HHT, EKF, FLL, reactive control, an "
                               "unconstrained case or sea states")
        return claim
    g_ekf, left_ekf = view.gains("reactive", view.unconstrained, "ekf")
    g_fll, left_fll = view.gains("reactive", view.unconstrained, "fll")
    if not g_ekf or not g_fll:
        claim.measured_text = "no valid unconstrained reactive runs"
        claim.verdict = "disagrees"
        return claim
    ve, vf = np.array(list(g_ekf.values())), np.array(list(g_fll.values()))
    claim.numbers = {"gain_over_ekf": g_ekf, "gain_over_fll": g_fll}
    draught = 4.0
    exc_ok = True
    xmax = float("nan")
    if "max_excursion_m" in view.ds:
        sel = dict(controller="reactive", constraint=view.unconstrained, record=view.seas)
        ok = view.ds["status"].sel(sel) == "ok"
        xmax = float(view.ds["max_excursion_m"].sel(sel).where(ok).max())
        claim.numbers["max_excursion_m"] = xmax
        if "draught_m" in view.ds.attrs:
            draught = float(view.ds.attrs["draught_m"])
        exc_ok = xmax > draught
    claim.measured = float(ve.max())
    best = max(g_ekf, key=g_ekf.get)
    claim.measured_text = (
        f"reactive, {view.unconstrained}: HHT/EKF up to ×{ve.max():.2f} ({best}), mean "
        f"×{ve.mean():.2f}; HHT/FLL up to ×{vf.max():.2f}, mean ×{vf.mean():.2f}"
        + (f"; left out: {', '.join(sorted(set(left_ekf + left_fll)))}"
           if left_ekf or left_fll else "")
        + (f"; largest excursion {xmax:.1f} m" if math.isfinite(xmax) else "") + ".")
    direction = bool(ve.mean() > 1.0 and vf.mean() > 1.0 and exc_ok)
    claim.verdict = magnitude_verdict(direction, 2.64, claim.measured, MAX_GAIN_TOL)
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
        In the paper's order, each with the paper's figure, this run's, the tolerance and
        the verdict.
    """
    view = _View(ds, two_wave)
    constrained = view.constrained
    return [
        _claim_tracks(view, "ekf", "force_omega_1", "force_omega_e", "ekf_tracks_omega_1",
                      "EKF", 0.96),
        _claim_tracks(view, "fll", "force_omega_e", "force_omega_1", "fll_tracks_omega_e",
                      "FLL", 0.93),
        _claim_hht_off_spectral(view),
        _claim_hht_uncorrelated(view),
        _gain_claim(view, "hht_gain_pc", "passive", constrained,
                    "Under passive control, tuning with HHT absorbs more energy than with EKF "
                    "or FLL in every sea state.", 1.16,
                    "+16 % on average (conclusion); gain in all cases, up to ×1.27 over EKF "
                    "and ×1.37 over FLL (S2).", require_all=True),
        _gain_claim(view, "hht_gain_rc_constrained", "reactive", constrained,
                    "Under constrained reactive control, HHT absorbs more energy on average.",
                    1.18, "×1.13 over EKF and ×1.23 over FLL on average (§V-D): ×1.18 over "
                    "both, as the conclusion's +18 %.", require_all=False),
        _claim_narrowband(view),
        _claim_unconstrained_rc(view),
    ]
