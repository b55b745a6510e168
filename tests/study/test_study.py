"""The study end to end: a reduced study, the Hebrides records, the CLI, crashes and Ctrl-C."""
from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from wectune.cli import main
from wectune.study.claims import VERDICTS, evaluate_claims
from wectune.study.config import default_config
from wectune.study.figures import FIGURE_FILES
from wectune.study.results import check_results
from wectune.study.study import run_study

DIMS = ("record", "estimator", "controller", "constraint")


@pytest.fixture(autouse=True)
def _private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("WECTUNE_CACHE_DIR", str(tmp_path / "cache"))


@pytest.fixture(scope="module")
def reduced(tmp_path_factory):
    """Two sea states (S1 narrowband, S2 bimodal) × every estimator, controller, constraint."""
    os.environ["WECTUNE_CACHE_DIR"] = str(tmp_path_factory.mktemp("cache"))
    cfg = default_config().with_records(["builtin:S1", "builtin:S2"])
    out = tmp_path_factory.mktemp("study") / "out"
    return run_study(cfg, out, jobs=1, progress=False), cfg


def test_reduced_study_layout(reduced):
    result, cfg = reduced
    ds = xr.load_dataset(result.paths["results"])
    assert ds["cwr"].dims == DIMS
    assert ds.sizes["record"] == 2 and ds.sizes["estimator"] == 4
    assert ds.sizes["controller"] == len(cfg.controllers) == 4
    assert ds.sizes["constraint"] == 2
    assert list(ds["estimator_method"].values) == ["ekf", "fll", "hht", "constant"]
    for name in ("energy_absorbed_J", "mean_power_W", "p2a", "max_force_N", "max_excursion_m",
                 "reactive_energy_net_J", "reactive_energy_gross_J", "reactive_ratio"):
        assert ds[name].dims == DIMS, name
    for name in ("Hs_m", "omega_p", "omega_e", "omega_1", "force_omega_e", "force_omega_1",
                 "wave_power_W_per_m", "record_key", "record_source"):
        assert ds[name].dims == ("record",), name
    assert ds["omega_hat_mean"].dims == ("record", "estimator")
    # every metric finite, or the run says why not
    assert check_results(ds) == []
    ok = ds["status"] == "ok"
    assert bool(np.isfinite(ds["cwr"].where(ok, 0.0)).all())
    # the constant baseline is tuned at the record's omega_e
    np.testing.assert_allclose(ds["omega_hat_mean"].sel(estimator="const-we"), ds["omega_e"],
                               rtol=1e-12)
    # the 500 kN case respects its limit (PC force; RC each term, so the sum is within 2x)
    pc = ds["max_force_N"].sel(controller="passive", constraint="500kN").where(ok)
    assert float(pc.max()) <= 5e5 * (1 + 1e-9)
    assert json.loads(ds.attrs["record_hashes"]).keys() == {"S1", "S2"}


def test_reduced_study_writes_every_output(reduced):
    result, _ = reduced
    folder = result.folder
    for name in ("report.html", "results.nc", "provenance.json", "summary.json", "study.toml",
                 "tables/table1_sea_states.csv", "tables/table2_frequencies.csv",
                 "tables/metrics.csv"):
        assert (folder / name).is_file(), name
    expected = set(FIGURE_FILES) - {"two_wave"}  # no two-wave case in this reduced study
    assert set(result.paths["figures"]) == expected
    prov = json.loads((folder / "provenance.json").read_text())
    assert {"wectune_version", "database_sha256", "records", "configuration",
            "date_utc", "elapsed_s"} <= set(prov)
    assert [r["label"] for r in prov["records"]] == ["S1", "S2"]
    assert all(len(r["sha256"]) == 64 for r in prov["records"])
    assert not [p for p in folder.parent.iterdir() if ".partial-" in p.name]


def test_claims_section_comes_from_the_numbers(reduced):
    result, _ = reduced
    ds = xr.load_dataset(result.paths["results"])
    html = (result.folder / "report.html").read_text()
    claims = {c.key: c for c in evaluate_claims(ds)}
    # recompute one number independently from results.nc and find it in the report
    ekf = ds["omega_hat_mean"].sel(estimator="EKF").values
    f1 = ds["force_omega_1"].values
    err = float(np.mean(np.abs(ekf - f1) / f1))
    assert claims["ekf_tracks_omega_1"].numbers["mean_rel_err_target"] == pytest.approx(err)
    assert f"= {100 * err:.1f} %" in html
    e = ds["energy_absorbed_J"].sel(controller="passive", constraint="500kN")
    gain_s2 = float(e.sel(record="S2", estimator="HHT") / e.sel(record="S2",
                                                                   estimator="EKF"))
    assert claims["hht_gain_pc"].numbers["gain_over_ekf"]["S2"] == pytest.approx(gain_s2)
    for c in claims.values():
        assert c.measured_text and c.measured_text in html.replace("&#x27;", "'")
        assert c.verdict in VERDICTS
    summary = json.loads((result.folder / "summary.json").read_text())
    assert [c["verdict"] for c in summary["claims"]] == [c.verdict for c in claims.values()]
    for c in summary["claims"]:
        assert {"paper", "measured", "tolerance", "verdict"} <= set(c)


def test_cache_reuses_per_record_work(tmp_path):
    cfg = dataclasses.replace(default_config().with_records(["builtin:S4"]),
                              outputs=dataclasses.replace(default_config().outputs,
                                                          figures=False, report=False))
    first = run_study(cfg, tmp_path / "a", jobs=1, progress=False)
    second = run_study(cfg, tmp_path / "b", jobs=1, progress=False)
    p1 = json.loads((first.folder / "provenance.json").read_text())
    p2 = json.loads((second.folder / "provenance.json").read_text())
    assert [r["cached"] for r in p1["records"]] == [False]
    assert [r["cached"] for r in p2["records"]] == [True]
    a = xr.load_dataset(first.paths["results"])
    b = xr.load_dataset(second.paths["results"])
    xr.testing.assert_identical(a.drop_attrs(), b.drop_attrs())


@pytest.mark.slow
def test_hebrides_six_records(hebrides_dir, tmp_path):
    cfg = default_config().with_records([str(hebrides_dir)])
    cfg = dataclasses.replace(cfg, records=dataclasses.replace(cfg.records, max_records=6))
    result = run_study(cfg, tmp_path / "heb", jobs=2, progress=False)
    ds = xr.load_dataset(result.paths["results"])
    assert ds.sizes["record"] == 6 and result.skipped == []
    assert check_results(ds) == []
    assert bool((ds["Hs_m"] > 1.0).all())  # README: Hs 2.9-3.7 m for these records
    assert (result.folder / "report.html").is_file()


# --------------------------------------------------------------------------------------------
# CLI


def test_config_error_is_one_line_and_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[records]\nspecs = ["builtin:S1"]\n[[estimators]]\nname = "X"\n'
                   'method = "kalman"\n[[constraints]]\nname = "a"\nfmax_N = "none"\n')
    rc = main(["study", str(bad), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and err.startswith("wectune: error: ")
    assert "estimators[0].method" in err and "bad.toml" in err
    assert not (tmp_path / "out").exists()


def test_init_writes_the_default_and_refuses_to_overwrite(tmp_path, capsys):
    path = tmp_path / "my.toml"
    assert main(["study", str(path), "--init"]) == 0
    assert path.read_text() == (tmp_path / "my.toml").read_text()
    from wectune.study.config import load_config
    assert load_config(path).content_hash() == default_config().content_hash()
    assert main(["study", str(path), "--init"]) == 2
    assert "already exists" in capsys.readouterr().err


def test_cli_json_and_rerun_goes_to_a_new_folder(tmp_path, capsys):
    out = tmp_path / "out"
    args = ["study", "--records", "builtin:two-wave", "--out", str(out), "--json", "--jobs", "2"]
    assert main(args) == 0
    first = json.loads(capsys.readouterr().out)
    assert first["folder"] == str(out)
    combos = first["sea_states"]["two-wave"]["combinations"]
    assert len(combos) == 4 * 4 * 2 and {"cwr", "energy_absorbed_J", "p2a", "omega_hat_mean"} <= set(
        combos[0])
    assert main(args) == 0
    captured = capsys.readouterr()
    second = json.loads(captured.out)
    assert second["folder"] != str(out) and "already holds results" in captured.err
    assert (out / "results.nc").is_file()


def test_crash_while_writing_leaves_no_output(tmp_path, monkeypatch):
    import wectune.study.results as results

    def boom(*a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(results, "write_tables", boom)
    cfg = default_config().with_records(["builtin:S5"])
    with pytest.raises(RuntimeError, match="disk full"):
        run_study(cfg, tmp_path / "out", jobs=1, progress=False)
    assert not (tmp_path / "out").exists()
    assert not [p for p in tmp_path.iterdir() if ".partial-" in p.name]


def _default_sigint() -> None:
    # A job started in the background by a non-interactive shell (nohup, `cmd &`, some CI
    # runners) inherits SIGINT ignored, and an ignored signal stays ignored across exec:
    # Python then installs no KeyboardInterrupt handler. Ctrl-C is what is tested here.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize("how", ["ctrl-c", "sigterm", "sigterm-to-the-group"])
def test_ctrl_c_leaves_no_corrupt_output(tmp_path, how):
    """Ctrl-C, or a batch system's SIGTERM (to the study or to its whole process group):
    exit code 130, no output folder, no staging folder left."""
    out = tmp_path / "out"
    env = dict(os.environ, WECTUNE_CACHE_DIR=str(tmp_path / "cache"))
    # The study pauses once its first record is back, the others still running on its pool
    # (tests/study/pausing.py): the signal lands mid-study whatever the machine's speed.
    flag, go = tmp_path / "paused", tmp_path / "go"
    pausing = str(Path(__file__).with_name("pausing.py"))
    proc = subprocess.Popen([sys.executable, pausing, str(flag), str(go),
                             "wectune.pipeline.executors:Progress.advance", "after", "", "--",
                             "study", "--out", str(out), "--no-progress", "--jobs", "2"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=_default_sigint, start_new_session=True)
    deadline = time.monotonic() + 300   # a safety net for a hung study, not a synchronisation
    while not flag.exists():
        if proc.poll() is not None:
            pytest.fail(f"study ended before it could be interrupted: {proc.communicate()}")
        if time.monotonic() > deadline:
            pytest.fail("the study ran no record within 300 s")
        time.sleep(0.02)
    if how == "ctrl-c":
        proc.send_signal(signal.SIGINT)
    elif how == "sigterm":
        proc.send_signal(signal.SIGTERM)
    else:
        os.killpg(proc.pid, signal.SIGTERM)      # the study and its pool's workers
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert not out.exists()
    assert not list(tmp_path.glob(".out.partial-*")), "staging folder left behind"


def test_records_option_takes_several_values(tmp_path, capsys):
    """`--records a b c` (what a shell glob expands to): every value is a record."""
    out = tmp_path / "out"
    args = ["study", "--records", "builtin:S1", "builtin:S4", "--out", str(out), "--json",
            "--jobs", "1", "--no-cache", "--no-progress"]
    assert main(args) == 0
    payload = json.loads(capsys.readouterr().out)
    assert sorted(payload["sea_states"]) == ["S1", "S4"]
    # a stray argument without --records is a usage error, not a silently ignored record
    assert main(["study", "builtin:S1", "--out", str(tmp_path / "other")]) == 2
    err = capsys.readouterr().err
    assert "unexpected argument 'builtin:S1'" in err and "Traceback" not in err
    assert not (tmp_path / "other").exists()


CAUSAL_TOML = """
[records]
specs = ["builtin:S1"]
[[estimators]]
name = "EKF"
method = "ekf"
[[estimators]]
name = "EKF-observed"
method = "ekf"
information = "observed"
[[estimators]]
name = "FLL"
method = "fll"
[[estimators]]
name = "FLL-observed"
method = "fll"
information = "observed"
[[estimators]]
name = "HHT-online"
method = "hht-online"
[[estimators]]
name = "HHT-online-observed"
method = "hht-online"
information = "observed"
[control]
controllers = ["passive", "reactive"]
[[constraints]]
name = "500kN"
fmax_N = 5e5
[outputs]
figures = false
"""


@pytest.mark.slow
def test_hebrides_causal_penalty_is_reported(hebrides_dir, tmp_path):
    """Observed vs known on real records, written to the report and its table: whatever the
    sign (a finding, not a target), every method and controller has a finite penalty."""
    import csv

    from wectune.study.config import loads_config

    records = [str(p) for p in sorted(hebrides_dir.glob("*.raw"))[:6]]
    cfg = loads_config(CAUSAL_TOML, origin="causal.toml").with_records(records)
    result = run_study(cfg, tmp_path / "out", jobs=2, progress=False, use_cache=False)
    assert result.skipped == []
    with open(result.paths["tables"]["causal_penalty.csv"]) as fh:
        rows = list(csv.DictReader(fh))
    assert {(r["method"], r["controller"]) for r in rows} == {
        (m, c) for m in ("ekf", "fll", "hht-online") for c in ("passive", "reactive")}
    for r in rows:
        assert int(r["n_records"]) == 6
        assert np.isfinite(float(r["penalty_mean"]))
        assert float(r["penalty_min"]) <= float(r["penalty_mean"]) <= float(r["penalty_max"])
    html = open(result.paths["report"]).read()
    assert "id='causal'" in html and "HHT-online-observed" in html
