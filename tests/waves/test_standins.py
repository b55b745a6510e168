"""The stand-ins for the paper's S1–S6: Tables I and II within 2 %, bit-identical records."""

import numpy as np
import pytest

from wectune.waves import PAPER_TABLE, load_record, sea_state_statistics
from wectune.waves.builtins import (FIT_KEYS, STANDIN_COMPONENTS, STANDIN_SEEDS, fit_standin,
                                    standin_residuals)
from wectune.waves.spectra import DEFAULT_WELCH, WelchSettings

#: Every statistic of Tables I and II within 2 % (the stand-ins' specification; the fit
#: reaches 1.7 % at worst, S2's ωe).
TABLE_RTOL = 0.02

NAMES = ["S1", "S2", "S3", "S4", "S5", "S6"]


@pytest.mark.parametrize("name", NAMES)
def test_standins_match_table_1(name, db):
    rec = load_record(f"builtin:{name}")
    assert rec.n_samples == 2304 and rec.fs_hz == 1.28
    st = sea_state_statistics(rec, db)
    for key in ("Hs_m", "omega_p", "omega_e", "omega_1"):
        assert st[key] == pytest.approx(PAPER_TABLE[name][key], rel=TABLE_RTOL), key


@pytest.mark.parametrize("name", NAMES)
def test_standins_match_table_2_force_statistics(name, db):
    """ωe,fe and ω1,fe of |He|²S with the shipped body: the paper's Table II rows."""
    st = sea_state_statistics(load_record(f"builtin:{name}"), db)
    for key in ("force_omega_e", "force_omega_1"):
        assert st[key] == pytest.approx(PAPER_TABLE[name][key], rel=TABLE_RTOL), key
    assert st["force_omega_e"] <= st["force_omega_1"] < st["omega_1"]


@pytest.mark.parametrize("name", NAMES)
def test_standin_hs_holds_with_the_plain_welch_level(name):
    """Hm0 = 4√m0 of the Welch estimate without variance rescaling is within 2 % too."""
    plain = dict(preserve_variance=False)
    settings = WelchSettings(**{**DEFAULT_WELCH.__dict__, **plain})
    st = sea_state_statistics(load_record(f"builtin:{name}"), settings=settings)
    assert st["Hs_m"] == pytest.approx(PAPER_TABLE[name]["Hs_m"], rel=TABLE_RTOL)


@pytest.mark.parametrize("name", NAMES)
def test_residuals_are_the_statistics_of_the_shipped_record(name, db):
    """The fit's residuals are those of the record the study loads (same realisation)."""
    r = standin_residuals(STANDIN_COMPONENTS[name], STANDIN_SEEDS[name], PAPER_TABLE[name], db)
    st = sea_state_statistics(load_record(f"builtin:{name}"), db)
    expected = [st[k] / PAPER_TABLE[name][k] - 1 for k in FIT_KEYS]
    np.testing.assert_allclose(r[:len(FIT_KEYS)], expected, rtol=0, atol=1e-12)


@pytest.mark.slow
def test_fit_recovers_a_stand_in_from_a_perturbed_start(db):
    """From components 10 % off, the fit comes back to S5's table within 1 %."""
    start = tuple((hs * 1.1, wp * 0.95, max(g * 1.2, 1.0)) for hs, wp, g in
                  STANDIN_COMPONENTS["S5"])
    fit = fit_standin("S5", db, seeds=[STANDIN_SEEDS["S5"]], start=start, max_nfev=120)
    assert fit["max_rel_err"] < 0.01, fit


#: sha256 of the stand-ins (elevation bytes + fs): a change of any bit fails here.
STANDIN_HASHES = {
    "S1": "ee25ec7d63d1d5b7", "S2": "c56fe51aacf4c242", "S3": "df7a973debd24d06",
    "S4": "b2c429416c8eff76", "S5": "b813614e4be061bb", "S6": "2a04a8193995bcff",
}


@pytest.mark.parametrize("name", sorted(STANDIN_HASHES))
def test_standins_bit_identical(name):
    a = load_record(f"builtin:{name}")
    b = load_record(f"builtin:{name}")
    assert np.array_equal(a.elevation_m, b.elevation_m)
    assert a.content_hash()[:16] == STANDIN_HASHES[name]
