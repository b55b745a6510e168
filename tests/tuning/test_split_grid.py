"""Record splits and candidate grids of a tuning campaign."""
from __future__ import annotations

import numpy as np
import pytest

from wectune.errors import ConfigError
from wectune.tuning import (DEFAULT_GRID, MAX_CANDIDATES, Candidate, candidates_from_grid,
                            default_candidates, load_grid, split_records)


def _times(specs):
    # spec "r<k>" starts at hour k, given out of order below
    return {s: np.datetime64("2005-07-01T00:00") + np.timedelta64(int(s[1:]), "h")
            for s in specs}


def test_time_split_trains_on_the_earliest_records():
    specs = ["r5", "r1", "r3", "r0", "r4", "r2"]
    times = _times(specs)
    split = split_records(specs, how="time", train_fraction=0.5, start_time=times.get)
    assert split.train == ("r0", "r1", "r2")
    assert split.test == ("r3", "r4", "r5")
    assert max(times[s] for s in split.train) < min(times[s] for s in split.test)


def test_time_split_refuses_a_record_without_start_time():
    with pytest.raises(ConfigError, match="r1 has no start time"):
        split_records(["r0", "r1"], start_time=lambda s: None if s == "r1" else
                      np.datetime64("2005-07-01"))


def test_file_split_keeps_the_blocks_of_a_file_together():
    specs = [f"/data/f{i}.raw#block={b}" for i in range(30) for b in range(3)]
    split = split_records(specs, how="file", train_fraction=0.5)
    train_files = {s.split("#")[0] for s in split.train}
    test_files = {s.split("#")[0] for s in split.test}
    assert not train_files & test_files
    assert len(split.train) + len(split.test) == len(specs)
    # a hash split of 30 files at 0.5: the train share is binomial, within 4 sigma of 15
    assert abs(len(train_files) - 15) <= 4 * np.sqrt(30 * 0.25)
    assert split_records(specs, how="file", train_fraction=0.5) == split


def test_listed_split_holds_out_the_list_and_whole_files():
    specs = ["a.raw", "b.raw#block=0", "b.raw#block=1", "c.raw"]
    split = split_records(specs, test=["b.raw", "c.raw"])
    assert split.train == ("a.raw",)
    assert split.test == ("b.raw#block=0", "b.raw#block=1", "c.raw")
    with pytest.raises(ConfigError, match="d.raw is not one of"):
        split_records(specs, test=["d.raw"])
    with pytest.raises(ConfigError, match="no training records"):
        split_records(specs, test=specs)


@pytest.mark.parametrize("fraction", [0.0, 1.0, -0.2, float("nan"), 2])
def test_bad_train_fraction_is_refused(fraction):
    with pytest.raises(ConfigError, match="--train-fraction"):
        split_records(["a", "b"], how="file", train_fraction=fraction)


def test_bad_split_rule_is_refused():
    with pytest.raises(ConfigError, match="--split must be one of"):
        split_records(["a", "b"], how="random")


def test_default_grid_has_twenty_candidates_with_the_paper_defaults():
    cands = default_candidates()
    assert len(cands) == sum(int(np.prod([len(v) for v in t.values()]))
                             for t in DEFAULT_GRID.values()) == 20
    assert len({c.key for c in cands}) == 20
    fll = [c for c in cands if c.method == "fll"]
    assert any(c.params["gamma"] == 0.16 and abs(c.params["kappa"] - 2 ** 0.5) < 1e-15
               for c in fll)
    assert all(c.causal for c in cands)


def test_candidate_command_line_form():
    assert Candidate("fll", {"gamma": 0.1}).command_line() == {"estimator": "fll",
                                                               "params": {"gamma": 0.1}}
    assert Candidate("constant", {"value_rad_s": 0.7}).command_line() == {
        "estimator": "const:0.7", "params": {}}
    assert not Candidate("hht").causal


@pytest.mark.parametrize("grid, match", [
    ({"kalman": {"q_omega": [1e-4]}}, "key 'kalman': not an estimation method"),
    ({"fll": {"gamma": []}}, "key 'fll.gamma': must be a non-empty array"),
    ({"fll": {"gamma": [0.1, 0.1]}}, "key 'fll.gamma': values repeat"),
    ({"fll": {"gama": [0.1]}}, "key 'fll' with {'gama': 0.1}"),
    ({"constant": {"at": ["omega_e"]}}, "a fixed tuning takes only value_rad_s"),
    ({"ekf": {"q_omega": [float(i + 1) * 1e-6 for i in range(MAX_CANDIDATES + 1)]}},
     "more than"),
])
def test_bad_grid_names_the_key(grid, match):
    with pytest.raises(ConfigError, match=match):
        candidates_from_grid(grid, origin="g.toml")


def test_grid_file(tmp_path):
    path = tmp_path / "g.toml"
    path.write_text("[FLL]\ngamma = [0.08, 0.16]\nkappa = [1.0, 1.5]\n\n"
                    "[constant]\nvalue_rad_s = [0.7]\n")
    cands = load_grid(path)
    assert [c.method for c in cands] == ["fll"] * 4 + ["constant"]
    path.write_text("[fll\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_grid(path)
    with pytest.raises(ConfigError, match="no such tuning grid"):
        load_grid(tmp_path / "missing.toml")
