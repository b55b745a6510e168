"""The claims' verdicts on constructed results: a right direction with a wrong size is
"agrees in direction only", never "agrees"; correlations are judged by their interval."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tests.study.synthetic import FORCE_FREQS, synthetic_record
from wectune.study.claims import (GAIN_TOL, evaluate_claims, fisher_interval,
                                  magnitude_verdict)
from wectune.study.results import stack_records


def _gain_claims(cfg, gain: float):
    labels = list(FORCE_FREQS)
    ds = stack_records([synthetic_record(cfg, s, hht_gain=gain) for s in labels], labels)
    return {c.key: c for c in evaluate_claims(ds)}


@pytest.mark.parametrize("gain, verdict", [
    (1.16, "agrees"),                        # the paper's +16 %
    (1.16 + 0.9 * GAIN_TOL, "agrees"),       # inside the tolerance
    (1.16 + 1.5 * GAIN_TOL, "agrees in direction only"),
    (1.50, "agrees in direction only"),      # HHT better, but ×1.50 is not the paper's ×1.16
    (0.95, "disagrees"),                     # HHT worse: the direction is wrong
])
def test_passive_gain_verdict_needs_the_magnitude(synth_cfg, gain, verdict):
    c = _gain_claims(synth_cfg, gain)["hht_gain_pc"]
    assert c.paper == 1.16 and c.tolerance["value"] == GAIN_TOL
    assert c.measured == pytest.approx(gain)
    assert c.verdict == verdict, c.measured_text


def test_constrained_rc_gain_off_by_more_than_the_tolerance_is_direction_only(synth_cfg):
    # the case: ×1.42 measured against the paper's ×1.18 (×1.13 / ×1.23)
    c = _gain_claims(synth_cfg, 1.42)["hht_gain_rc_constrained"]
    assert c.verdict == "agrees in direction only"
    c = _gain_claims(synth_cfg, 1.20)["hht_gain_rc_constrained"]
    assert c.verdict == "agrees"


def test_magnitude_verdict_cases():
    assert magnitude_verdict(True, 1.0, 1.05, 0.1) == "agrees"
    assert magnitude_verdict(True, 1.0, 0.85, 0.1) == "agrees in direction only"
    assert magnitude_verdict(False, 1.0, 1.0, 0.1) == "disagrees"
    assert magnitude_verdict(True, 1.0, float("nan"), 0.1) == "disagrees"


def test_fisher_interval_against_the_closed_form():
    r, n = 0.5, 28
    lo, hi = fisher_interval(r, n)
    z, s = math.atanh(0.5), 1 / 5
    assert lo == pytest.approx(math.tanh(z - 1.959964 * s), abs=1e-6)
    assert hi == pytest.approx(math.tanh(z + 1.959964 * s), abs=1e-6)
    assert all(math.isnan(v) for v in fisher_interval(0.9, 3))
    # Spearman's interval is wider by √1.06
    lo_s, hi_s = fisher_interval(r, n, spearman=True)
    assert lo_s < lo and hi_s > hi


def test_fisher_interval_covers_the_true_correlation():
    """Over many samples of bivariate normal pairs with ρ = 0.6, the 95 % interval covers ρ
    in 95 ± 2 % of them (binomial 3σ over 2000 trials is 1.5 %)."""
    rng = np.random.default_rng(7)
    rho, n, trials = 0.6, 12, 2000
    cov = [[1, rho], [rho, 1]]
    hits = 0
    for _ in range(trials):
        x = rng.multivariate_normal([0, 0], cov, size=n)
        lo, hi = fisher_interval(float(np.corrcoef(x.T)[0, 1]), n)
        hits += lo <= rho <= hi
    assert hits / trials == pytest.approx(0.95, abs=0.02)


def test_hht_correlation_decided_by_its_interval(synth_cfg):
    """Six sea states whose HHT mean tracks ω1,fe exactly: r = 1, the interval excludes 0, so
    'uncorrelated' disagrees; scrambled HHT means give an interval containing 0."""
    from wectune.study.claims import _claim_hht_uncorrelated, _View

    freqs = {"S1": (0.54, 0.55), "S2": (0.66, 0.73), "S3": (0.59, 0.63),
             "S4": (0.56, 0.59), "S5": (0.72, 0.76), "S6": (0.82, 0.87)}
    import tests.study.synthetic as synth

    saved = dict(synth.FORCE_FREQS), dict(synth.HHT_GAIN)
    try:
        synth.FORCE_FREQS.update(freqs)
        synth.HHT_GAIN.update({s: 1.1 for s in freqs})
        labels = list(freqs)
        ds = stack_records([synthetic_record(synth_cfg, s) for s in labels], labels)
    finally:
        synth.FORCE_FREQS.clear(), synth.FORCE_FREQS.update(saved[0])
        synth.HHT_GAIN.clear(), synth.HHT_GAIN.update(saved[1])
    c = _claim_hht_uncorrelated(_View(ds, "two-wave"))
    assert c.measured == pytest.approx(1.0) and c.verdict == "disagrees"
    hht = ds["omega_hat_mean"].sel(estimator="HHT").values.copy()
    ds["omega_hat_mean"].loc[dict(estimator="HHT")] = hht[[3, 0, 5, 1, 4, 2]] * [1, 1.2, 0.9,
                                                                                   1.1, 1, 0.95]
    c = _claim_hht_uncorrelated(_View(ds, "two-wave"))
    lo, hi = c.numbers["ci95"]
    assert lo <= 0 <= hi and c.verdict == "agrees"
