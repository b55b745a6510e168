"""Fixtures of the hydro tests: the shipped database and a small synthetic one."""
from __future__ import annotations

import numpy as np
import pytest

from wectune.hydro import HydroDatabase, load_database


@pytest.fixture(scope="session")
def shipped_db() -> HydroDatabase:
    return load_database()


@pytest.fixture()
def small_db() -> HydroDatabase:
    omega = np.linspace(0.1, 3.0, 30)
    return HydroDatabase.from_arrays(
        omega, 2e5 + 1e4 * np.cos(omega), 5e4 * omega * np.exp(-omega),
        (1e5 + 2e4j) * np.exp(-omega), 2.2e5, 3.2e5, 7.9e5, 5.0, 4.0,
    )
