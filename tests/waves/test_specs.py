"""Record specs: one parser, the same forms accepted by every command that takes a record."""
from __future__ import annotations

import json

import numpy as np
import pytest

from wectune.cli import main
from wectune.errors import ConfigError
from wectune.waves import load_record
from wectune.waves.specs import parse_file_options


@pytest.fixture(scope="module")
def bare_text(tmp_path_factory):
    """A text file of elevations without a time column (needs ``#fs=``): builtin:S1."""
    path = tmp_path_factory.mktemp("specs") / "elevation.txt"
    np.savetxt(path, load_record("builtin:S1").elevation_m)
    return path


def test_options_are_typed_and_checked():
    assert parse_file_options("a.raw#block=2,block_s=600") == ("a.raw",
                                                               {"block": 2, "block_s": 600.0})
    assert parse_file_options("a.txt#fs=1.28,units=CM,column=z") == (
        "a.txt", {"fs": 1.28, "units": "cm", "column": "z"})
    assert parse_file_options("a.raw") == ("a.raw", {})


@pytest.mark.parametrize("options, words", [
    ("foo=1", "unknown option 'foo' (accepted: block, block_s, fs, units, column)"),
    ("qc=1", "unknown option 'qc'"),
    ("block=x", "block='x': must be a whole number"),
    ("block=-1", "must be a whole number >= 0"),
    ("fs=0", "fs='0': must be a positive sampling rate"),
    ("units=km", "units='km': must be m, cm or mm"),
    ("block_s=600", "block_s given without block=N"),
    ("block", "is not of the form key=value"),
])
def test_bad_options_name_the_option(options, words):
    with pytest.raises(ConfigError) as info:
        parse_file_options(f"a.raw#{options}")
    assert words in str(info.value) and "'a.raw#" in str(info.value)


@pytest.mark.parametrize("command", [
    ["simulate", "{spec}", "--estimator", "ekf", "--controller", "passive"],
    ["estimate", "{spec}"],
    ["spectrum", "{spec}"],
    ["study", "--records", "{spec}", "--out", "{tmp}/out"],
])
@pytest.mark.parametrize("options", ["foo=1", "qc=1", "block=x"])
def test_every_command_refuses_a_bad_option_in_one_line(command, options, hebrides_dir,
                                                        tmp_path, capsys):
    raw = sorted(hebrides_dir.glob("*.raw"))[0]
    argv = [a.format(spec=f"{raw}#{options}", tmp=tmp_path) for a in command]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert options.split("=")[0] in err and str(raw) in err
    assert not (tmp_path / "out").exists()


def test_study_runs_a_block_spec(hebrides_dir, tmp_path, capsys):
    raw = sorted(hebrides_dir.glob("*.raw"))[0]
    toml = tmp_path / "one.toml"
    toml.write_text('[records]\nspecs = ["builtin:S1"]\n[[estimators]]\nname = "EKF"\n'
                    'method = "ekf"\n[control]\ncontrollers = ["passive"]\n'
                    '[[constraints]]\nname = "500kN"\nfmax_N = 5e5\n'
                    '[outputs]\nfigures = false\nreport = false\n')
    assert main(["study", str(toml), "--records", f"{raw}#block=1,block_s=600", "--out",
                 str(tmp_path / "out"), "--json", "--no-progress", "--jobs", "1"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["skipped_records"] == []
    assert list(payload["sea_states"]) == [f"{raw.stem}#block=1,block_s=600"]


def test_sweep_runs_a_bare_text_file_with_its_rate(bare_text, tmp_path, capsys):
    toml = tmp_path / "one.toml"
    toml.write_text('[records]\nspecs = ["builtin:S1"]\n[[estimators]]\nname = "c"\n'
                    'method = "constant"\nat = "omega_e"\n[control]\ncontrollers = ["passive"]\n'
                    '[[constraints]]\nname = "500kN"\nfmax_N = 5e5\n')
    store = tmp_path / "s.zarr"
    assert main(["sweep", str(toml), f"{bare_text}#fs=1.28", "--store", str(store),
                 "--workers", "1", "--no-progress", "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert (payload["run"]["n_done"], payload["run"]["n_failed"]) == (1, 0)
    from wectune.study.sweep import open_sweep

    ds = open_sweep(store)
    # the same elevations as builtin:S1 at the same rate: the same record
    assert ds["record_key"].values[0] != ""
    assert float(ds["Hs_m"].values[0]) == pytest.approx(
        float(4 * load_record("builtin:S1").elevation_m.std()), rel=0.02)
    assert main(["sweep", str(toml), f"{bare_text}#foo=1", "--store", str(store),
                 "--workers", "1"]) == 2
    assert "unknown option 'foo'" in capsys.readouterr().err


def test_block_0_of_a_file_a_sample_short_is_the_whole_file(hebrides_dir):
    """A 30-minute Waverider file a sample or two short of 1800 s: `records` lists it as one
    usable record, and `#block=0` gives that record (one rule for both)."""
    from wectune.waves.readers import list_records

    short = [p for p in sorted(hebrides_dir.glob("*.raw"))
             if load_record(str(p)).n_samples < 2304]
    assert short, "the shared Hebrides folder has files just short of 1800 s"
    path = short[0]
    whole = load_record(str(path))
    block = load_record(f"{path}#block=0")
    np.testing.assert_array_equal(block.elevation_m, whole.elevation_m)
    assert block.source == f"{path}#block=0"
    (row,) = list_records(str(path))
    assert row["usable"] and row["n_samples"] == whole.n_samples
    with pytest.raises(ConfigError, match="block=1 out of range"):
        load_record(f"{path}#block=1")
