"""Shared test fixtures: the location of the real buoy records and the slow-test switch."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = (REPO_ROOT.parent / "shared" / "data" / "real-waves").resolve()


def pytest_addoption(parser):
    parser.addoption("--skip-slow", action="store_true", default=False,
                     help="skip tests marked slow (CI runs them)")


def pytest_collection_modifyitems(config, items):
    if not config.getoption("--skip-slow"):
        return
    skip = pytest.mark.skip(reason="--skip-slow given")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def real_waves_dir() -> Path:
    """Folder of real measured records (``../shared/data/real-waves``).

    Missing folder: skipped locally, a failure when WECTUNE_REQUIRE_SHARED_DATA=1 (CI).
    """
    if not SHARED_DATA.is_dir():
        if os.environ.get("WECTUNE_REQUIRE_SHARED_DATA") == "1":
            pytest.fail(f"real-wave data folder not found: {SHARED_DATA}")
        pytest.skip(f"real-wave data folder not found: {SHARED_DATA}")
    return SHARED_DATA


@pytest.fixture(scope="session")
def hebrides_dir(real_waves_dir) -> Path:
    return real_waves_dir / "hebtools-datawell-hebrides-2005"


@pytest.fixture(scope="session")
def db():
    """The shipped hydrodynamic database (the paper's cylinder)."""
    from wectune.hydro import load_database

    return load_database()


@pytest.fixture(scope="session")
def rss(db):
    """Its radiation state-space at the default tolerance."""
    from wectune.hydro import radiation_state_space

    return radiation_state_space(db)
