"""Database I/O, validation on load and interpolation rules."""
from __future__ import annotations

import warnings

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

from wectune.errors import DataError, ParameterError
from wectune.hydro import HydroDatabase, OutOfGridWarning, load_database
from wectune.hydro.database import _separate_complex


def test_round_trip_keeps_every_number(small_db, tmp_path):
    path = tmp_path / "db.nc"
    small_db.save(path)
    back = load_database(path)
    assert back.content_hash() == small_db.content_hash()
    np.testing.assert_array_equal(back.omega_rad_s, small_db.omega_rad_s)
    assert back.radius_m == 5.0 and back.draught_m == 4.0 and np.isinf(back.water_depth_m)


def test_file_has_capytaine_layout(small_db, tmp_path):
    path = tmp_path / "db.nc"
    small_db.save(path)
    with xr.open_dataset(path) as ds:
        assert ds["added_mass"].dims == ("omega", "influenced_dof", "radiating_dof")
        assert ds["excitation_force"].dims == ("omega", "wave_direction", "influenced_dof",
                                               "complex")
        assert list(ds["complex"].values) == ["re", "im"]
        assert all("units" in ds[v].attrs for v in ds.data_vars)


def test_excitation_convention_is_exp_plus_iwt(small_db):
    # Capytaine stores exp(-iwt) amplitudes: the file holds the conjugate of the API's value.
    stored = small_db.dataset["excitation_force"].values.ravel()
    np.testing.assert_allclose(np.conj(stored), small_db.excitation_N_per_m(small_db.omega_rad_s))


def _write_broken(small_db, tmp_path, mutate):
    ds = _separate_complex(small_db.dataset.copy(deep=True))
    ds = mutate(ds)
    path = tmp_path / "broken.nc"
    ds.to_netcdf(path)
    return path


@pytest.mark.parametrize("mutate, fragment", [
    (lambda ds: ds.drop_vars("radiation_damping"), "'radiation_damping' is missing"),
    (lambda ds: ds.drop_vars("added_mass_inf"), "'added_mass_inf' is missing"),
    (lambda ds: ds.assign(added_mass=ds["added_mass"].where(ds.omega != ds.omega[3])),
     "non-finite"),
    (lambda ds: ds.assign_coords(omega=ds.omega.values[::-1].copy()), "not strictly increasing"),
    (lambda ds: ds.assign(added_mass=(("omega", "x"),
                                      np.ones((ds.sizes["omega"], 2)))), "dimensions"),
    (lambda ds: ds.assign(radiation_damping=-ds["radiation_damping"]), "negative"),
])
def test_corrupted_database_names_file_and_problem(small_db, tmp_path, mutate, fragment):
    path = _write_broken(small_db, tmp_path, mutate)
    with pytest.raises(DataError) as err:
        load_database(path)
    assert str(path) in str(err.value)
    assert fragment in str(err.value)


def test_not_netcdf_and_missing_file(tmp_path):
    junk = tmp_path / "junk.nc"
    junk.write_bytes(b"CDF\x01 truncated")
    with pytest.raises(DataError, match="junk.nc"):
        load_database(junk)
    with pytest.raises(DataError, match="not found"):
        load_database(tmp_path / "absent.nc")


def test_truncated_shipped_file_is_refused(shipped_db, tmp_path):
    data = (load_database.__globals__["shipped_database_path"]()).read_bytes()
    cut = tmp_path / "cut.nc"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(DataError, match="cut.nc"):
        load_database(cut)


def test_interpolation_inside_grid_is_linear(small_db):
    w = small_db.omega_rad_s
    mid = 0.5 * (w[4] + w[5])
    a = small_db.added_mass_kg(w[[4, 5]])
    assert small_db.added_mass_kg(mid) == pytest.approx(a.mean(), rel=1e-12)
    he = small_db.excitation_N_per_m(w[[4, 5]])
    assert small_db.excitation_N_per_m(mid) == pytest.approx(he.mean(), rel=1e-12)


def test_out_of_grid_rules_and_one_warning_per_call(small_db):
    w = np.array([0.01, 0.05, 1.0, 3.5, 10.0])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        a = small_db.added_mass_kg(w)
        b = small_db.radiation_damping_N_s_per_m(w)
        he = small_db.excitation_N_per_m(w)
    assert sum(issubclass(c.category, OutOfGridWarning) for c in caught) == 3
    assert a[0] == a[1] == small_db.added_mass_kg(small_db.omega_min)   # clamp below
    assert a[3] == a[4] == small_db.added_mass_inf_kg                   # A -> A_inf above
    assert b[3] == b[4] == 0.0 and he[3] == he[4] == 0.0                 # B, He -> 0 above
    assert b[0] == small_db.radiation_damping_N_s_per_m(small_db.omega_min)


def test_inside_grid_gives_no_warning(small_db):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        small_db.added_mass_kg(small_db.omega_rad_s)


def test_non_finite_frequency_is_a_parameter_error(small_db):
    with pytest.raises(ParameterError):
        small_db.radiation_damping_N_s_per_m([1.0, np.nan])


def test_natural_frequency_solves_its_equation(small_db):
    wn = small_db.natural_frequency_rad_s()
    residual = wn ** 2 * (small_db.mass_kg + small_db.added_mass_kg(wn)) \
        - small_db.hydrostatic_stiffness_N_per_m
    assert abs(residual) < 1e-6 * small_db.hydrostatic_stiffness_N_per_m


def test_from_arrays_validates(small_db):
    with pytest.raises(DataError, match="not strictly increasing"):
        HydroDatabase.from_arrays([1.0, 0.5], [1, 1], [1, 1], [1j, 1j], 1.0, 1.0, 1.0, 1.0, 1.0)


def test_plain_capytaine_run_with_omega_inf_on_its_grid(small_db, tmp_path):
    # Capytaine users often solve omega = inf on the same grid: A_inf is taken from it.
    ds = small_db.dataset
    inf = ds.isel(omega=[-1]).assign_coords(omega=[np.inf], period=("omega", [0.0]))
    inf["added_mass"] = inf["added_mass"] * 0 + 1.234e5
    inf["radiation_damping"] = inf["radiation_damping"] * 0
    inf["excitation_force"] = inf["excitation_force"] * 0
    full = xr.concat([ds.drop_vars("added_mass_inf"), inf.drop_vars("added_mass_inf")],
                     dim="omega", data_vars="minimal", coords="minimal", compat="override")
    path = tmp_path / "plain.nc"
    _separate_complex(full).to_netcdf(path)
    db = load_database(path)
    assert db.added_mass_inf_kg == pytest.approx(1.234e5)
    assert np.isfinite(db.omega_max) and db.omega_rad_s.size == small_db.omega_rad_s.size



@settings(max_examples=200, deadline=None)
@given(st.floats(min_value=0.02, max_value=4.0))
def test_interpolated_values_stay_between_neighbours(shipped_db, w):
    db = shipped_db
    grid = db.omega_rad_s
    i = min(max(int(np.searchsorted(grid, w)) - 1, 0), grid.size - 2)
    for f in (db.added_mass_kg, db.radiation_damping_N_s_per_m):
        lo, hi = sorted(f(grid[i:i + 2]))
        assert lo - 1e-9 * abs(hi) <= f(w) <= hi + 1e-9 * abs(hi)
    assert db.radiation_damping_N_s_per_m(w) >= 0.0
