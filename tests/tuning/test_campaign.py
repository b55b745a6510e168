"""The tuning campaign: selection on training records, held-out evaluation, no leakage."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr

from wectune.pipeline.executors import LocalExecutor
from wectune.tuning import (Candidate, TuneSpec, candidates_from_grid, run_tuning,
                            score_candidate, select_best, split_records)

CONTROLLERS = ("passive", "reactive")
#: The campaign of the integration tests: the paper's laws and one constraint-aware law.
SPEC = TuneSpec(fmax_N=5e5, controllers=("passive", "reactive", "reactive-opt"))


def _group(cwr, excursion, p2a, status=None, record_status=None):
    """A one-candidate group: values over (record, controller)."""
    cwr = np.asarray(cwr, float)
    n = cwr.shape[0]
    shape = (n, 1, len(CONTROLLERS), 1)
    dims = ("record", "estimator", "controller", "constraint")
    status = np.full(cwr.shape, "ok", dtype=object) if status is None else np.asarray(status,
                                                                                      object)
    return xr.Dataset(
        {"cwr": (dims, cwr.reshape(shape)),
         "energy_absorbed_J": (dims, (1e6 * cwr).reshape(shape)),
         "max_excursion_m": (dims, np.asarray(excursion, float).reshape(shape)),
         "p2a": (dims, np.asarray(p2a, float).reshape(shape)),
         "status": (dims, status.reshape(shape)),
         "record_status": ("record", np.asarray(record_status or ["ok"] * n, object))},
        coords={"record": [f"r{i}" for i in range(n)], "estimator": ["FLL"],
                "controller": list(CONTROLLERS), "constraint": ["Fmax=500kN"]})


def test_score_is_the_mean_over_training_records_and_feasibility_is_per_record():
    ds = _group(cwr=[[0.2, 0.4], [0.4, 0.6]], excursion=[[2.0, 3.9], [3.0, 4.5]],
                p2a=[[8, 30], [10, 40]])
    spec = TuneSpec(fmax_N=5e5)
    passive = score_candidate(ds, "FLL", "passive", spec, xmax_m=4.0)
    reactive = score_candidate(ds, "FLL", "reactive", spec, xmax_m=4.0)
    assert passive["score"] == pytest.approx(0.3, rel=1e-12)
    assert passive["feasible"] and passive["why"] == ""
    assert reactive["score"] == pytest.approx(0.5, rel=1e-12)
    assert not reactive["feasible"] and "excursion 4.5 m exceeds xmax 4 m" in reactive["why"]
    energy = score_candidate(ds, "FLL", "passive", TuneSpec(objective="energy"), 4.0)
    assert energy["score"] == pytest.approx(3e5, rel=1e-12)
    rated = score_candidate(ds, "FLL", "passive", TuneSpec(max_p2a=8.5), 4.0)
    assert not rated["feasible"] and "mean p2a 9 exceeds" in rated["why"]


def test_a_failed_run_or_unread_record_is_handled_openly():
    ds = _group(cwr=[[0.2, 0.4], [0.4, 0.6], [np.nan, np.nan]],
                excursion=[[1, 1], [1, 1], [np.nan, np.nan]], p2a=[[5, 5]] * 3,
                status=[["ok", "ok"], ["ok", "diverged at 12 s"], ["ok", "ok"]],
                record_status=["ok", "ok", "failed"])
    passive = score_candidate(ds, "FLL", "passive", TuneSpec(), 4.0)
    assert passive["n_records"] == 2 and passive["feasible"]   # the unread record is left out
    reactive = score_candidate(ds, "FLL", "reactive", TuneSpec(), 4.0)
    assert not reactive["feasible"]
    assert reactive["why"] == "the run failed on 1 of 2 training records"


def test_select_best_takes_the_highest_feasible_score():
    scores = [{"score": 0.9, "feasible": False}, {"score": 0.5, "feasible": True},
              {"score": 0.7, "feasible": True}, {"score": math.nan, "feasible": True}]
    assert select_best(scores) is scores[2]
    assert select_best([scores[0]]) is None


@pytest.mark.parametrize("kwargs, match", [
    ({"objective": "power"}, "--objective must be one of"),
    ({"fmax_N": 0.0}, "--fmax must be a positive"),
    ({"xmax_m": -1.0}, "--xmax must be a positive"),
    ({"max_p2a": 0.5}, "--max-p2a must be a ratio"),
    ({"controllers": ()}, "at least one controller"),
])
def test_bad_spec_is_refused(kwargs, match):
    from wectune.errors import ConfigError

    with pytest.raises(ConfigError, match=match):
        TuneSpec(**kwargs)


@pytest.fixture(scope="module")
def campaign(tmp_path_factory, hebrides_dir):
    from wectune.study.config import default_config

    files = sorted(str(p) for p in hebrides_dir.glob("*.raw"))[:6]
    split = split_records(files, how="time", train_fraction=4 / 6)
    candidates = candidates_from_grid({"fll": {"gamma": [0.08, 0.16]},
                                       "constant": {"value_rad_s": [0.6, 0.8]}})
    store = tmp_path_factory.mktemp("tune") / "tune.zarr"
    result = run_tuning(default_config(), split, candidates, SPEC, store,
                        executor=LocalExecutor(2))
    return result, split, candidates, store


def test_training_groups_never_hold_a_held_out_record(campaign):
    from wectune.study.sweep import open_sweep
    from wectune.study.sweep_store import SweepStore

    result, split, _, store = campaign
    test_sources = set(split.test)
    for group in SweepStore(store, create=False, read_only=True).groups():
        ds = open_sweep(store, group.name)
        sources = {str(s) for s in ds["record_source"].values}
        role = json.loads(group.meta["parameters"])["tune"]
        if role == "train":
            assert not sources & test_sources
            assert sources == set(split.train)
        else:
            assert sources == test_sources


def test_choice_is_the_best_training_score(campaign):
    result, _, _, _ = campaign
    for chosen in result["chosen"]:
        rows = [c for c in result["candidates"] if c["method"] == chosen["method"]
                and c["controller"] == chosen["controller"] and c["feasible"]]
        assert chosen["train_score"] == max(r["score"] for r in rows)
    best = result["best_causal"]
    feasible = [c for c in result["candidates"] if c["feasible"] and c["causal"]]
    assert best["train_score"] == max(c["score"] for c in feasible)


def test_held_out_ratio_is_formed_from_the_held_out_rows(campaign):
    result, split, _, _ = campaign
    assert result["n_records"] == 6 and result["split"]["n_test"] == 2
    rows = {(r["name"], r["controller"]): r for r in result["held_out"]}
    ref = rows[("HHT", "reactive")]
    best = rows[(result["best_causal"]["name"], result["best_causal"]["controller"])]
    assert result["ratio_best_causal_to_offline_hht"] == pytest.approx(
        best["energy_absorbed_J_mean"] / ref["energy_absorbed_J_mean"], rel=1e-12)
    for row in result["held_out"]:
        assert row["n_records"] == 2
        # the paper's laws are compared with the optimum at their limits, which bounds them
        # (a strongly clipped constraint-aware force can exceed the band-limited optimum)
        if row["controller"] in CONTROLLERS:
            assert row["fraction_of_bound_force_max"] <= 1 + 1e-3
        assert row["causal"] == (row["method"] != "hht")
    # the stroke is a feasibility condition of the choice: the chosen one keeps it in
    # training, and the held-out excursion of every run is reported
    assert all(math.isfinite(r["max_excursion_m_max"]) for r in result["held_out"])


def test_best_causal_reproduces_with_wectune_simulate(campaign):
    """The printed best causal method, run by `wectune simulate` on each held-out record,
    gives the held-out mean CWR (the same pipeline; same record and case, same numbers)."""
    from typer.testing import CliRunner

    from wectune.cli import app

    result, split, _, _ = campaign
    best = result["best_causal"]
    args = ["--estimator", best["estimator"], "--controller", best["controller"],
            "--fmax", str(result["fmax_N"])]
    for k, v in best["params"].items():
        args += ["--param", f"{k}={v!r}"]
    cwr = []
    for record in split.test:
        out = CliRunner().invoke(app, ["simulate", record, *args, "--json"])
        assert out.exit_code == 0, out.output
        cwr.append(json.loads(out.stdout)["cwr"])
    row = next(r for r in result["held_out"] if r["name"] == best["name"]
               and r["controller"] == best["controller"])
    assert np.mean(cwr) == pytest.approx(row["cwr_mean"], rel=1e-12)


def test_resumed_campaign_gives_the_same_result(campaign):
    from wectune.study.config import default_config

    result, split, candidates, store = campaign
    again = run_tuning(default_config(), split, candidates, SPEC, store,
                       executor=LocalExecutor(1))

    def strip(r):
        return json.dumps({k: v for k, v in r.items() if k != "store"}, sort_keys=True,
                          default=str)
    assert strip(again) == strip(result)
