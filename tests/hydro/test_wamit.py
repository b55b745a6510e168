"""WAMIT import, tested on the files Capytaine's own WAMIT export writes for our cylinder."""
from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from wectune.errors import DataError
from wectune.hydro.wamit import import_wamit

capytaine_wamit = pytest.importorskip("capytaine.io.wamit")

# WAMIT files carry 6-7 significant digits (format 12.6e): "within rounding" is rel 1e-5.
ROUNDING = 1e-5


def _export(db, stem):
    ds = db.dataset.copy()
    if "forward_speed" not in ds.coords:
        ds = ds.assign_coords(forward_speed=0.0)
    a_inf = ds.isel(omega=[0]).assign_coords(omega=[np.inf], period=("omega", [0.0]))
    a_inf["added_mass"] = a_inf["added_mass"] * 0 + float(db.added_mass_inf_kg)
    a_inf["radiation_damping"] = a_inf["radiation_damping"] * 0
    with_inf = xr.concat([ds, a_inf], dim="omega", data_vars="minimal", coords="minimal",
                         compat="override")
    capytaine_wamit.export_wamit_1(with_inf, f"{stem}.1")
    capytaine_wamit.export_wamit_3(ds, f"{stem}.3")
    dofs = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]
    c = np.zeros((6, 6))
    c[2, 2] = db.hydrostatic_stiffness_N_per_m
    hst = xr.Dataset({"hydrostatic_stiffness": (("influenced_dof", "radiating_dof"), c)},
                     coords={"influenced_dof": dofs, "radiating_dof": dofs,
                             "rho": db.rho_kg_m3, "g": db.g_m_s2})
    capytaine_wamit.export_wamit_hst(hst, f"{stem}.hst")


def test_import_gives_back_the_capytaine_database(shipped_db, tmp_path):
    stem = tmp_path / "cyl"
    _export(shipped_db, stem)
    back = import_wamit(stem, mass_kg=shipped_db.mass_kg, radius_m=5.0, draught_m=4.0,
                        rho_kg_m3=shipped_db.rho_kg_m3, g_m_s2=shipped_db.g_m_s2,
                        length_scale_m=1.0)
    w = shipped_db.omega_rad_s
    np.testing.assert_allclose(back.omega_rad_s, w, rtol=ROUNDING)
    np.testing.assert_allclose(back.added_mass_kg(w), shipped_db.added_mass_kg(w), rtol=ROUNDING)
    b_ref = shipped_db.radiation_damping_N_s_per_m(w)
    np.testing.assert_allclose(back.radiation_damping_N_s_per_m(w), b_ref, rtol=ROUNDING,
                               atol=ROUNDING * b_ref.max())
    he_ref = shipped_db.excitation_N_per_m(w)
    np.testing.assert_allclose(back.excitation_N_per_m(w), he_ref, rtol=ROUNDING,
                               atol=ROUNDING * np.abs(he_ref).max())
    assert back.added_mass_inf_kg == pytest.approx(shipped_db.added_mass_inf_kg, rel=ROUNDING)
    assert back.hydrostatic_stiffness_N_per_m == pytest.approx(
        shipped_db.hydrostatic_stiffness_N_per_m, rel=ROUNDING)
    assert back.natural_frequency_rad_s() == pytest.approx(
        shipped_db.natural_frequency_rad_s(), rel=1e-5)


def test_length_scale_is_undone(shipped_db, tmp_path):
    # Files non-dimensionalised with L = 2 m must be read back with L = 2 m.
    stem = tmp_path / "cyl"
    _export(shipped_db, stem)
    base = import_wamit(stem, mass_kg=3.2e5)
    scaled = import_wamit(stem, mass_kg=3.2e5, length_scale_m=2.0)
    w = 1.0
    assert scaled.added_mass_kg(w) == pytest.approx(8 * base.added_mass_kg(w), rel=1e-12)
    assert scaled.hydrostatic_stiffness_N_per_m == pytest.approx(
        4 * base.hydrostatic_stiffness_N_per_m, rel=1e-12)
    assert abs(scaled.excitation_N_per_m(w)) == pytest.approx(
        4 * abs(base.excitation_N_per_m(w)), rel=1e-12)


def test_missing_or_garbled_files(shipped_db, tmp_path):
    stem = tmp_path / "cyl"
    _export(shipped_db, stem)
    (tmp_path / "cyl.hst").unlink()
    with pytest.raises(DataError, match=r"cyl\.hst: WAMIT file not found"):
        import_wamit(stem, mass_kg=3.2e5)
    (tmp_path / "cyl.hst").write_text("3 3 abc\n")
    with pytest.raises(DataError, match=r"cyl\.hst:1: not a numeric"):
        import_wamit(stem, mass_kg=3.2e5)


def test_cli_import_writes_a_database(shipped_db, tmp_path, capsys):
    from wectune.cli import main

    stem = tmp_path / "cyl"
    _export(shipped_db, stem)
    out = tmp_path / "from_wamit.nc"
    assert main(["hydro-wamit", str(stem), "-o", str(out), "--mass", "3.2e5", "--json"]) == 0
    payload = __import__("json").loads(capsys.readouterr().out)
    assert payload["natural_frequency_rad_s"] == pytest.approx(
        shipped_db.natural_frequency_rad_s(), rel=1e-5)
    assert main(["hydro-wamit", str(tmp_path / "nothing"), "-o", str(out), "--mass", "1"]) == 2
    assert "WAMIT file not found" in capsys.readouterr().err


def test_cli_import_stores_the_width(shipped_db, tmp_path, capsys):
    """Without --radius or --width-m the imported database has the waterplane circle's
    diameter 2 sqrt(S/(rho g pi)); --width-m is stored as given."""
    import json
    import math

    from wectune.cli import main
    from wectune.hydro import load_database

    stem = tmp_path / "cyl"
    _export(shipped_db, stem)
    plain, given = tmp_path / "plain.nc", tmp_path / "given.nc"
    assert main(["hydro-wamit", str(stem), "-o", str(plain), "--mass", "3.2e5", "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    db = load_database(plain)
    expected = 2 * math.sqrt(db.hydrostatic_stiffness_N_per_m
                             / (db.rho_kg_m3 * db.g_m_s2 * math.pi))
    assert payload["characteristic_width_m"] == pytest.approx(expected, rel=1e-12)
    assert "waterplane" in payload["characteristic_width_source"]
    assert db.dataset.attrs["characteristic_width_m"] == pytest.approx(expected, rel=1e-12)
    assert main(["hydro-wamit", str(stem), "-o", str(given), "--mass", "3.2e5",
                 "--width-m", "9.5"]) == 0
    assert load_database(given).characteristic_width() == (
        9.5, "stored in the database: given (--width-m)")
    assert main(["hydro-wamit", str(stem), "-o", str(tmp_path / "bad.nc"), "--mass", "3.2e5",
                 "--width-m", "0"]) == 2
