"""Study configuration: the shipped default, and one clear error per kind of mistake."""
from __future__ import annotations

import numpy as np
import pytest

from wectune.errors import ConfigError
from wectune.study.config import default_config, default_config_text, load_config, loads_config

MINIMAL = """
[records]
specs = ["builtin:S1"]
[[estimators]]
name = "EKF"
method = "ekf"
[[constraints]]
name = "free"
fmax_N = "none"
"""


def test_default_reproduces_the_paper_axes():
    cfg = default_config()
    assert [s for s in cfg.records.specs] == ["builtin:two-wave"] + [f"builtin:S{i}"
                                                                     for i in range(1, 7)]
    assert [(e.name, e.method) for e in cfg.estimators] == [
        ("EKF", "ekf"), ("FLL", "fll"), ("HHT", "hht"), ("const-we", "constant")]
    assert cfg.estimators[3].at == "omega_e"
    # the paper's laws, and the constraint-aware ones beside them
    assert cfg.controllers == ("passive", "reactive", "passive-opt", "reactive-opt")
    assert [(k.name, k.fmax_N) for k in cfg.constraints] == [("unconstrained", None),
                                                             ("500kN", 5e5)]
    assert cfg.dt_s == 0.1


def test_init_text_loads_identically(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text(default_config_text())
    assert load_config(path).content_hash() == default_config().content_hash()


def test_minimal_config_gets_defaults():
    cfg = loads_config(MINIMAL)
    assert cfg.controllers == ("passive", "reactive")
    assert cfg.database == "shipped"
    assert cfg.outputs.report is True


@pytest.mark.parametrize("text, key, words", [
    (MINIMAL + "\n[study]\ndt_s = 0.1\ndtt = 3\n", "study.dtt", "unknown key"),
    (MINIMAL + "\n[bogus]\nx = 1\n", "bogus", "unknown section"),
    (MINIMAL + "\n[study]\ndt_s = \"fast\"\n", "study.dt_s", "must be a number"),
    (MINIMAL + "\n[study]\ndt_s = -0.1\n", "study.dt_s", "positive"),
    (MINIMAL + "\n[study]\ndt_s = 5.0\n", "study.dt_s", "at most"),
    (MINIMAL + "\n[study]\nmean_after_s = -1\n", "study.mean_after_s", ">= 0"),
    (MINIMAL + "\n[control]\ncontrollers = [\"latching\"]\n", "control.controllers[0]",
     "must be one of"),
    (MINIMAL + "\n[outputs]\nfigures = 1\n", "outputs.figures", "true or false"),
    (MINIMAL + "\n[outputs]\ntimeseries_window_s = [0.0]\n", "outputs.timeseries_window_s",
     "start_s"),
    (MINIMAL.replace('fmax_N = "none"', "fmax_N = -5.0"), "constraints[0].fmax_N", "positive"),
    (MINIMAL.replace('fmax_N = "none"', 'fmax_N = "lots"'), "constraints[0].fmax_N",
     "must be a number"),
    (MINIMAL.replace('method = "ekf"', 'method = "pll"'), "estimators[0].method",
     "must be one of"),
    (MINIMAL.replace('method = "ekf"', 'method = "ekf"\nparams = {no_such = 1}'),
     "estimators[0].params", "no_such"),
    (MINIMAL.replace('method = "ekf"', 'method = "constant"'), "estimators[0].at",
     "exactly one"),
    (MINIMAL.replace('method = "ekf"', 'method = "constant"\nat = "omega_x"'),
     "estimators[0].at", "must be one of"),
    (MINIMAL.replace('method = "ekf"', 'method = "ekf"\nat = "omega_e"'), "estimators[0].at",
     "only a 'constant'"),
    (MINIMAL + '\n[[estimators]]\nname = "EKF"\nmethod = "fll"\n', "estimators[1].name",
     "duplicate"),
    (MINIMAL.replace('specs = ["builtin:S1"]', "specs = []"), "records.specs", "no records"),
    (MINIMAL.replace('specs = ["builtin:S1"]', "specs = [3]"), "records.specs[0]",
     "non-empty string"),
    (MINIMAL.replace('specs = ["builtin:S1"]', 'specs = ["builtin:S1"]\nmax_records = 0'),
     "records.max_records", "positive integer"),
    ("[records]\nspecs = [\"builtin:S1\"]\n", "estimators", "required"),
])
def test_errors_name_the_key(text, key, words):
    with pytest.raises(ConfigError) as info:
        loads_config(text, origin="my.toml")
    msg = str(info.value)
    assert msg.startswith("my.toml: key '"), msg
    assert f"'{key}'" in msg, msg
    assert words in msg, msg
    assert "\n" not in msg


def test_bool_is_not_a_number():
    with pytest.raises(ConfigError, match="study.dt_s.*got a boolean"):
        loads_config(MINIMAL + "\n[study]\ndt_s = true\n")


def test_not_toml_and_missing_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[study\n")
    with pytest.raises(ConfigError, match="bad.toml: not valid TOML"):
        load_config(bad)
    with pytest.raises(ConfigError, match="not found"):
        load_config(tmp_path / "missing.toml")


def test_relative_paths_resolve_against_the_file(tmp_path):
    (tmp_path / "sub").mkdir()
    path = tmp_path / "sub" / "s.toml"
    path.write_text(MINIMAL.replace('specs = ["builtin:S1"]',
                                    'specs = ["builtin:S1", "rec.csv#block=2"]\n'
                                    'paths = ["data"]')
                    + '\n[study]\ndatabase = "db.nc"\n')
    cfg = load_config(path)
    assert cfg.records.specs[1] == str(tmp_path / "sub" / "rec.csv") + "#block=2"
    assert cfg.records.paths == (str(tmp_path / "sub" / "data"),)
    assert cfg.database == str(tmp_path / "sub" / "db.nc")


def test_hash_ignores_outputs_but_not_numbers():
    a = loads_config(MINIMAL)
    b = loads_config(MINIMAL + "\n[outputs]\nfigures = false\n")
    c = loads_config(MINIMAL + "\n[study]\ndt_s = 0.05\n")
    assert a.content_hash() == b.content_hash() != c.content_hash()


def test_with_records_splits_specs_and_paths():
    cfg = default_config().with_records(["builtin:S3", "/data/folder"])
    assert cfg.records.specs == ("builtin:S3",)
    assert cfg.records.paths == ("/data/folder",)


def test_water_depth_sets_the_wave_power_of_every_record():
    from wectune.pipeline import load_context, run_record
    from wectune.waves import load_record

    assert loads_config(MINIMAL).water_depth_m is None          # absent: deep water
    with pytest.raises(ConfigError, match="water_depth_m"):
        loads_config(MINIMAL + "\n[study]\nwater_depth_m = -5.0\n", origin="my.toml")
    deep = loads_config(MINIMAL)
    shallow = loads_config(MINIMAL + "\n[study]\nwater_depth_m = 20.0\n")
    assert shallow.water_depth_m == 20.0 and shallow.content_hash() != deep.content_hash()
    ctx = load_context()
    rec = load_record("builtin:S1")
    a = run_record(rec, deep.cases, ctx).dataset
    b = run_record(rec, shallow.cases, ctx).dataset
    # same sea, same body: more power per metre of crest at 20 m, so a lower CWR
    assert float(b["wave_power_W_per_m"]) > float(a["wave_power_W_per_m"])
    np.testing.assert_array_equal(a["energy_absorbed_J"].values, b["energy_absorbed_J"].values)
    assert np.all(b["cwr"].values < a["cwr"].values)


def test_with_tuned_adds_the_chosen_methods_once(tmp_path):
    cfg = default_config()
    result = {"chosen": [
        {"method": "fll", "controller": "reactive-opt:amplitude_scale=0.7",
         "name": "FLL-tuned", "params": {"gamma": 0.04}},
        {"method": "fll", "controller": "passive", "name": "FLL-tuned",
         "params": {"gamma": 0.04}},
        {"method": "constant", "controller": "passive", "name": "fixed-0.6",
         "params": {"value_rad_s": 0.6}}],
        "split": {"train": ["a.raw"], "test": ["b.raw"]}}
    tuned = cfg.with_tuned(result, "tune.json")
    names = [e.name for e in tuned.estimators]
    assert names == [e.name for e in cfg.estimators] + ["FLL-tuned", "fixed-0.6"]
    assert tuned.estimators[-2].params == {"gamma": 0.04}
    assert tuned.estimators[-1].value_rad_s == 0.6 and tuned.estimators[-1].causal
    assert tuned.controllers == cfg.controllers + ("reactive-opt:amplitude_scale=0.7",)
    assert tuned.tuned_from == {"source": "tune.json", "train": ["a.raw"], "test": ["b.raw"]}
    # where the methods were tuned changes no number: the same cache key as without it
    import dataclasses
    assert tuned.content_hash() == dataclasses.replace(tuned, tuned_from=None).content_hash()
    with pytest.raises(ConfigError, match="tune.json: not a wectune tune result"):
        cfg.with_tuned({"held_out": []}, "tune.json")
    with pytest.raises(ConfigError, match=r"tune.json: chosen\[0\]"):
        cfg.with_tuned({"chosen": [{"method": "fll", "controller": "bang", "name": "x"}]},
                       "tune.json")
