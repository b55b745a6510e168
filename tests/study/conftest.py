"""Fixtures of the study tests: synthetic study datasets with known answers."""
from __future__ import annotations

import pytest

from tests.study.synthetic import FORCE_FREQS, SYNTH_TOML, synthetic_record
from wectune.study.config import loads_config
from wectune.pipeline.schema import stack_records


@pytest.fixture

def synth_cfg():
    return loads_config(SYNTH_TOML, origin="synthetic.toml")


@pytest.fixture
def synth_study(synth_cfg):
    labels = list(FORCE_FREQS)
    return stack_records([synthetic_record(synth_cfg, s) for s in labels], labels)
