"""Results layout, CSV tables and the claims section, on synthetic datasets with known answers."""
from __future__ import annotations

import csv

import numpy as np
import pytest
import xarray as xr

from tests.study.synthetic import FORCE_FREQS, synthetic_record
from wectune.study.claims import evaluate_claims
from wectune.study.results import (check_results, stack_records, summary, write_results,
                                   write_tables)

DIMS = ("record", "estimator", "controller", "constraint")


def test_layout_and_netcdf_round_trip(synth_study, tmp_path):
    ds = synth_study
    assert ds["cwr"].dims == DIMS
    assert ds.sizes == {"record": 4, "estimator": 4, "controller": 2, "constraint": 2,
                        "omega": 400}
    assert ds["omega_hat_mean"].dims == ("record", "estimator")
    assert ds["Hs_m"].dims == ("record",)
    assert ds["cwr"].attrs["units"] == "1" and ds["energy_absorbed_J"].attrs["units"] == "J"
    path = tmp_path / "results.nc"
    write_results(ds.assign_attrs(configuration={"a": 1}), path)
    back = xr.load_dataset(path)
    assert list(back["record"].values) == ["two-wave", "S1", "S2", "S3"]
    np.testing.assert_array_equal(back["cwr"].values, ds["cwr"].values)
    assert back.attrs["configuration"] == '{"a": 1}'
    assert str(back["status"].values[0, 0, 0, 0]) == "ok"


def test_check_results_flags_nan_with_ok_status(synth_cfg):
    labels = list(FORCE_FREQS)
    ds = stack_records([synthetic_record(synth_cfg, s,
                                           diverge=("HHT", "reactive", "unconstrained"))
                          for s in labels], labels)
    assert check_results(ds) == []  # NaN with status "diverged" is consistent
    bad = ds.copy(deep=True)
    bad["p2a"][1, 0, 0, 0] = np.nan
    problems = check_results(bad)
    assert len(problems) == 1 and problems[0].startswith("p2a: 1 non-finite")


def test_tables_mirror_the_paper(synth_study, tmp_path):
    paths = write_tables(synth_study, tmp_path)
    with open(paths["table1_sea_states.csv"]) as fh:
        t1 = list(csv.reader(fh))
    assert t1[0] == ["quantity", "units", "two-wave", "S1", "S2", "S3"]
    assert [r[0] for r in t1[1:]] == ["Hs_m", "omega_p", "omega_e", "omega_1",
                                      "wave_power_W_per_m"]
    with open(paths["table2_frequencies.csv"]) as fh:
        t2 = list(csv.reader(fh))
    assert t2[1][:4] == ["force_omega_e", "rad/s", "0.940", "0.540"]
    assert t2[3][0] == "omega_hat_mean[EKF]" and t2[3][3] == "0.560"  # 0.55 + 0.01
    with open(paths["metrics.csv"]) as fh:
        rows = list(csv.reader(fh))
    assert len(rows) == 1 + 4 * 4 * 2 * 2
    assert rows[0][-1] == "status"


def test_summary_has_every_combination(synth_study):
    s = summary(synth_study)
    assert set(s) == {"two-wave", "S1", "S2", "S3"}
    combos = s["S2"]["combinations"]
    assert len(combos) == 16
    assert {"cwr", "energy_absorbed_J", "p2a", "omega_hat_mean", "status"} <= set(combos[0])


def _by_key(claims):
    return {c.key: c for c in claims}


def test_claims_state_paper_measured_tolerance_and_verdict(synth_study):
    claims = _by_key(evaluate_claims(synth_study))
    assert set(claims) == {"ekf_tracks_omega_1", "fll_tracks_omega_e", "hht_off_spectral",
                           "hht_uncorrelated", "hht_gain_pc", "hht_gain_rc_constrained",
                           "narrowband_small_gain", "rc_unconstrained"}
    for c in claims.values():
        d = c.as_dict()
        assert {"paper", "measured", "tolerance", "verdict"} <= set(d)
        assert d["tolerance"]["why"] and d["tolerance"]["kind"] in ("absolute",
                                                                   "confidence interval")
    # the synthetic numbers are built like the paper's: EKF 0.01 above ω1,fe, the HHT mean
    # 25 % above it, PC gains 1.02 / 1.30 / 1.15 (mean 1.157 against the paper's 1.16)
    for key in ("ekf_tracks_omega_1", "fll_tracks_omega_e", "hht_gain_pc",
                "hht_gain_rc_constrained"):
        assert claims[key].verdict == "agrees", (key, claims[key].measured_text)
    assert claims["hht_gain_pc"].measured == pytest.approx((1.02 + 1.30 + 1.15) / 3)
    assert "max ×1.30 (S2)" in claims["hht_gain_pc"].measured_text
    assert claims["hht_gain_pc"].numbers["gain_over_ekf"]["S1"] == pytest.approx(1.02)
    # HHT 25.0 % above ω1,fe against the paper's 22.0 %: 3.05 points, just beyond the 3
    assert claims["hht_off_spectral"].measured == pytest.approx(0.25)
    assert claims["hht_off_spectral"].verdict == "agrees in direction only"
    # the unconstrained maximum ×1.30 is far below the paper's ×2.64: direction only
    assert claims["rc_unconstrained"].verdict == "agrees in direction only"
    # three sea states: no confidence interval, so a correlation is not decided
    assert claims["hht_uncorrelated"].verdict == "not evaluated"
    assert claims["narrowband_small_gain"].verdict == "agrees in direction only"


def test_claims_follow_the_numbers(synth_cfg):
    """Change the numbers and the verdicts and texts change: nothing is hard-coded."""
    labels = list(FORCE_FREQS)
    recs = [synthetic_record(synth_cfg, s, hht_gain=0.9 if s == "S2" else None,
                             ekf_offset=0.2) for s in labels]
    claims = _by_key(evaluate_claims(stack_records(recs, labels)))
    # 0.2 rad/s above ω1,fe is still nearer ω1,fe than ωe,fe, but far beyond the tolerance
    assert claims["ekf_tracks_omega_1"].verdict == "agrees in direction only"
    assert claims["hht_gain_pc"].verdict == "disagrees"
    assert "min ×0.90" in claims["hht_gain_pc"].measured_text
    assert claims["fll_tracks_omega_e"].verdict == "agrees"
    recs = [synthetic_record(synth_cfg, s, ekf_offset=-0.1) for s in labels]
    claims = _by_key(evaluate_claims(stack_records(recs, labels)))
    assert claims["ekf_tracks_omega_1"].verdict == "disagrees"  # nearer ωe,fe on average


def test_claims_leave_out_failed_runs_and_say_so(synth_cfg):
    labels = list(FORCE_FREQS)
    recs = [synthetic_record(synth_cfg, s, diverge=("HHT", "passive", "500kN") if s == "S3"
                             else None) for s in labels]
    c = _by_key(evaluate_claims(stack_records(recs, labels)))["hht_gain_pc"]
    assert "left out (status not ok): S3" in c.measured_text
    assert "S3" not in c.numbers["gain_over_ekf"]


def test_claims_not_evaluated_without_the_estimator(synth_study):
    ds = synth_study.drop_sel(estimator="HHT")
    claims = _by_key(evaluate_claims(ds))
    assert claims["hht_gain_pc"].verdict == "not evaluated"
    assert claims["hht_gain_pc"].measured is None
    assert claims["ekf_tracks_omega_1"].verdict == "agrees"
