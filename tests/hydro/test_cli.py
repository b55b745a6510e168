"""The `wectune info` and `wectune hydro` command-line contract."""
from __future__ import annotations

import json

import numpy as np
import pytest

from wectune.cli import main
from wectune.hydro import load_database

INFO_KEYS = {"natural_frequency_rad_s", "hydrostatic_stiffness_N_per_m", "added_mass_inf_kg",
             "mass_kg", "radius_m", "draught_m", "omega_min", "omega_max"}


def test_info_json_on_shipped_database(capsys, shipped_db):
    assert main(["info", "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert INFO_KEYS <= set(payload)
    assert payload["natural_frequency_rad_s"] == pytest.approx(
        shipped_db.natural_frequency_rad_s(), rel=1e-12)
    assert payload["radius_m"] == 5.0 and payload["draught_m"] == 4.0


def test_info_on_a_given_file(capsys, small_db, tmp_path):
    path = tmp_path / "mine.nc"
    small_db.save(path)
    assert main(["info", "--hydro", str(path), "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["omega_min"] == pytest.approx(0.1) and payload["omega_max"] == pytest.approx(3)


def test_corrupted_file_is_one_line_error_exit_2(capsys, tmp_path):
    bad = tmp_path / "bad.nc"
    bad.write_text("not a netCDF file")
    assert main(["info", "--hydro", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("wectune: error: ") and str(bad) in err
    assert "Traceback" not in err and err.count("\n") == 1


def test_incomplete_file_is_one_line_error_exit_2(capsys, small_db, tmp_path):
    path = tmp_path / "partial.nc"
    ds = small_db.dataset.drop_vars(["hydrostatic_stiffness"])
    from wectune.hydro.database import save_dataset
    save_dataset(ds, path)
    assert main(["info", "--hydro", str(path), "--json"]) == 2
    err = capsys.readouterr().err
    assert "'hydrostatic_stiffness' is missing" in err and "Traceback" not in err


@pytest.mark.parametrize("args", [
    ["--radius", "-1"], ["--omega-min", "3", "--omega-max", "2"], ["--n-omega", "1"],
    ["--panel-size", "10"], ["--water-depth", "2"],
])
def test_hydro_rejects_bad_options(capsys, tmp_path, args):
    out = tmp_path / "x.nc"
    assert main(["hydro", "-o", str(out), *args]) == 2
    assert capsys.readouterr().err.startswith("wectune: error: ")
    assert not out.exists()


@pytest.mark.slow
def test_coarse_regeneration_matches_shipped_database(tmp_path, shipped_db, capsys):
    """`wectune hydro` on a coarse mesh (0.5 m panels) reproduces the shipped (0.25 m) one.

    Mesh convergence (docs/physics.md) puts the 0.5 m mesh within 0.6 % (A) and 1.1 % (B, of
    max B) of a 0.18 m mesh, so 1.5 % / 2 % here leaves room only for rounding.
    """
    out = tmp_path / "coarse.nc"
    code = main(["hydro", "-o", str(out), "--panel-size", "0.5", "--omega-min", "0.2",
                 "--omega-max", "3.0", "--n-omega", "29", "--no-progress", "--json"])
    assert code == 0
    assert json.loads(capsys.readouterr().out)["omega_max"] == pytest.approx(3.0)
    coarse = load_database(out)
    w = coarse.omega_rad_s
    np.testing.assert_allclose(coarse.added_mass_kg(w), shipped_db.added_mass_kg(w), rtol=0.015)
    b_ref = shipped_db.radiation_damping_N_s_per_m(w)
    assert np.max(np.abs(coarse.radiation_damping_N_s_per_m(w) - b_ref)) < 0.02 * b_ref.max()
    he_ref = shipped_db.excitation_N_per_m(w)
    assert np.max(np.abs(coarse.excitation_N_per_m(w) - he_ref)) < 0.01 * np.abs(he_ref).max()
    assert coarse.natural_frequency_rad_s() == pytest.approx(
        shipped_db.natural_frequency_rad_s(), abs=0.005)
    assert coarse.dataset.attrs["capytaine_version"]
    assert float(coarse.dataset.attrs["panel_size_m"]) == 0.5
    # the CWR's width is stored with the database: the cylinder's diameter
    assert coarse.characteristic_width() == (10.0, "stored in the database: the cylinder's "
                                                   "diameter 2 r")


def test_hydro_warns_when_mass_is_not_the_displaced_mass():
    from wectune.cli.hydro_cmd import _warn_if_not_floating
    from wectune.hydro.bem import CylinderSpec
    import io
    import contextlib

    buf = io.StringIO()
    with contextlib.redirect_stderr(buf):
        _warn_if_not_floating(CylinderSpec())                        # paper body: 3.2e5 vs 3.22e5
        assert buf.getvalue() == ""
        _warn_if_not_floating(CylinderSpec(radius_m=3.0))            # mass left at 3.2e5
    assert "hydrostatic equilibrium" in buf.getvalue()
