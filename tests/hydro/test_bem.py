"""Capytaine BEM run of the cylinder: irregular-frequency removal by the lid."""
from __future__ import annotations

import numpy as np
import pytest

from wectune.errors import DataError, ParameterError
from wectune.hydro.bem import CylinderSpec, compute_database

# The first irregular frequency of r = 5 m, d = 4 m is near sqrt(g k coth(k d)), k = 2.405/r,
# i.e. 2.22 rad/s; a fine grid around it on a coarse (0.5 m) mesh.
OMEGA = np.linspace(2.0, 2.6, 31)


def test_without_lid_the_irregular_frequency_is_caught():
    with pytest.raises(DataError, match="irregular frequencies"):
        compute_database(CylinderSpec(panel_size_m=0.5, lid=False), OMEGA)


def test_with_lid_damping_is_positive_and_smooth():
    db = compute_database(CylinderSpec(panel_size_m=0.5, lid=True), OMEGA)
    b = db.dataset["radiation_damping"].values.ravel()
    assert np.all(b > 0)
    assert np.all(np.diff(b) < 0)          # monotone decay beyond the peak, no spike


def test_spec_is_validated():
    with pytest.raises(ParameterError, match="radius_m"):
        compute_database(CylinderSpec(radius_m=0.0), OMEGA)
    with pytest.raises(ParameterError, match="strictly increasing"):
        compute_database(CylinderSpec(panel_size_m=0.5), OMEGA[::-1])
