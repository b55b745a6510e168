"""Tuning campaigns: estimator parameters chosen on training records, judged on held-out ones.

- :mod:`~wectune.tuning.grid`: the candidates (estimator settings) and their TOML grid;
- :mod:`~wectune.tuning.split`: training and held-out records;
- :mod:`~wectune.tuning.campaign`: the objective, the selection and the held-out evaluation
  against the paper's offline HHT and the constrained optimum.
"""
from wectune.tuning.campaign import (OBJECTIVES, TARGET_RATIO, TuneSpec, run_tuning,
                                     score_candidate, select_best)
from wectune.tuning.grid import (DEFAULT_GRID, MAX_CANDIDATES, Candidate, candidates_from_grid,
                                 default_candidates, load_grid)
from wectune.tuning.split import SPLITS, RecordSplit, split_records

__all__ = ["OBJECTIVES", "TARGET_RATIO", "TuneSpec", "run_tuning", "score_candidate",
           "select_best", "DEFAULT_GRID", "MAX_CANDIDATES", "Candidate",
           "candidates_from_grid", "default_candidates", "load_grid", "SPLITS", "RecordSplit",
           "split_records"]
