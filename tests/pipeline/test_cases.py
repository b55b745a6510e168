"""The case vocabulary: one parser for the CLI, the TOML configuration and the sweep grids."""
from __future__ import annotations

import pytest

from wectune.errors import ParameterError
from wectune.pipeline.cases import (CaseError, CaseSet, ConstraintSpec, estimator_spec,
                                    parse_controller, parse_estimator, parse_fmax, parse_param)
from wectune.study.config import loads_config


@pytest.mark.parametrize("text, method, at, value", [
    ("ekf", "ekf", None, None), ("EKF", "ekf", None, None), (" Fll ", "fll", None, None),
    ("hht", "hht", None, None),
    ("const:we", "constant", "omega_e", None), ("CONST:WP", "constant", "omega_p", None),
    ("const:w1", "constant", "omega_1", None),
    ("const:omega_e", "constant", "omega_e", None),
    ("const:force_omega_1", "constant", "force_omega_1", None),
    ("constant:0.6", "constant", None, 0.6), ("const:0.7854", "constant", None, 0.7854),
])
def test_estimator_forms(text, method, at, value):
    spec = parse_estimator(text)
    assert (spec.method, spec.at, spec.value_rad_s) == (method, at, value)


def test_cli_and_toml_spell_the_same_constant_tuning():
    toml = loads_config('[records]\nspecs = ["builtin:S1"]\n[[estimators]]\nname = "c"\n'
                        'method = "constant"\nat = "omega_e"\n[[constraints]]\nname = "u"\n'
                        'fmax_N = "none"\n')
    cli = parse_estimator("const:we")
    assert (toml.estimators[0].method, toml.estimators[0].at) == (cli.method, cli.at)
    assert cli.label == "const:omega_e"


@pytest.mark.parametrize("text, words", [
    ("kalman", "--estimator must be one of"),
    ("const:", "--estimator must be one of"),
    ("const:omega_x", "must be one of"),
    ("const:-1", "positive frequency"),
])
def test_bad_estimator_names_the_option(text, words):
    with pytest.raises(ParameterError, match=words) as info:
        parse_estimator(text)
    assert str(info.value).startswith("--estimator")


def test_parameters_are_checked_by_the_estimator():
    assert parse_estimator("fll", {"gamma": 0.2}).params == {"gamma": 0.2}
    with pytest.raises(CaseError) as info:
        parse_estimator("fll", {"no_such": 1})
    assert "no_such" in str(info.value) and info.value.key == "--estimator"
    with pytest.raises(CaseError, match="takes no estimator parameters"):
        parse_estimator("const:we", {"gamma": 0.2})
    with pytest.raises(CaseError) as info:
        estimator_spec("ekf", at="omega_e", where="estimators[1]")
    assert info.value.key == "estimators[1].at"


def test_controller_and_fmax():
    assert parse_controller("Reactive") == "reactive"
    with pytest.raises(ParameterError, match="--controller"):
        parse_controller("latching")
    assert parse_fmax("none") is None and parse_fmax("NONE") is None
    assert parse_fmax("5e5") == 5e5 and parse_fmax(3.0) == 3.0
    for bad in ("lots", "-5", "0", "nan", True):
        with pytest.raises(ParameterError, match="--fmax"):
            parse_fmax(bad)


def test_parse_param_types():
    assert parse_param("gamma=0.2") == ("gamma", 0.2)
    assert parse_param("max_imfs=3") == ("max_imfs", 3)
    assert parse_param("flag=false") == ("flag", False)
    assert parse_param("x=none") == ("x", None)
    with pytest.raises(ParameterError, match="key=value"):
        parse_param("nokey")


def test_case_set_identity_follows_what_changes_numbers():
    a = CaseSet.single(parse_estimator("fll"), "passive", 5e5)
    b = CaseSet.single(parse_estimator("fll", {"gamma": 0.2}), "passive", 5e5)
    c = CaseSet.single(parse_estimator("fll"), "passive", 5e5, mean_after_s=30.0)
    assert len({a.content_hash(), b.content_hash(), c.content_hash()}) == 3
    assert a.content_hash() == CaseSet.single(parse_estimator("FLL"), "Passive",
                                              5e5).content_hash()
    assert a.constraints == (ConstraintSpec("500kN", 5e5),)
    with pytest.raises(ParameterError, match="duplicate"):
        CaseSet((parse_estimator("ekf"), parse_estimator("EKF")), ("passive",),
                (ConstraintSpec("u", None),))
