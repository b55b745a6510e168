"""`wectune hydro --mesh`: any body a user brings, checked against Capytaine run directly on
the same mesh, and the characteristic width its capture width ratios refer to."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr

from wectune.cli import main

cpt = pytest.importorskip("capytaine")

RHO_KG_M3 = 1025.0
G_M_S2 = 9.81
RADIUS_M = 2.0
N_MERIDIANS = 24
#: A small grid keeps the BEM quick; it spans the sphere's natural frequency (≈ 2.3 rad/s).
OMEGA_ARGS = ["--omega-min", "0.3", "--omega-max", "3.5", "--n-omega", "8"]
OMEGA_RAD_S = np.linspace(0.3, 3.5, 8)
#: Same mesh, same solver, same settings: only floating-point order could differ.
BEM_REL_TOL = 1e-9


def _write_gdf(path, faces) -> None:
    """A WAMIT .gdf of quadrilateral panels, one quarter with x and y symmetry (ISX = ISY = 1)."""
    lines = ["floating hemisphere, r = 2 m", f"1.0 {G_M_S2}", "1 1", str(len(faces))]
    lines += [" ".join(f"{c:.17g}" for c in vertex) for face in faces for vertex in face]
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture(scope="module")
def sphere_gdf(tmp_path_factory):
    """A sphere of radius 2 m centred on the free surface: its wetted half, one quarter."""
    hemisphere = cpt.mesh_sphere(radius=RADIUS_M, center=(0.0, 0.0, 0.0),
                                 resolution=(12, N_MERIDIANS)).immersed_part()
    faces = hemisphere.vertices[hemisphere.faces]
    centres = faces.mean(axis=1)
    quarter = faces[(centres[:, 0] > 0) & (centres[:, 1] > 0)]
    path = tmp_path_factory.mktemp("mesh") / "sphere.gdf"
    _write_gdf(path, quarter)
    return path


@pytest.fixture(scope="module")
def sphere_db_path(sphere_gdf, tmp_path_factory):
    out = tmp_path_factory.mktemp("db") / "sphere.nc"
    assert main(["hydro", "--mesh", str(sphere_gdf), "-o", str(out), "--no-progress",
                 *OMEGA_ARGS]) == 0
    return out


def _direct_capytaine(mesh_path):
    """Capytaine on its own: the file's wetted hull, its generated lid 1 % of the draught below
    the free surface, heave, the same grid."""
    from capytaine.io.xarray import assemble_dataset

    hull = cpt.load_mesh(str(mesh_path)).immersed_part()
    draught = -float(hull.vertices[:, 2].min())
    lid = hull.generate_lid(z=-0.01 * draught)
    body = cpt.FloatingBody(mesh=hull, lid_mesh=lid, dofs=cpt.rigid_body_dofs(only=["Heave"]))
    # heave stiffness does not depend on the centre of gravity, but Capytaine asks for one
    body.center_of_mass = np.asarray(body.center_of_buoyancy)
    solver = cpt.BEMSolver()
    env = dict(rho=RHO_KG_M3, g=G_M_S2, water_depth=np.inf)
    results = []
    for w in OMEGA_RAD_S:
        results.append(solver.solve(cpt.RadiationProblem(body=body, radiating_dof="Heave",
                                                         omega=w, **env)))
        results.append(solver.solve(cpt.DiffractionProblem(body=body, wave_direction=0.0,
                                                           omega=w, **env)))
    ds = assemble_dataset(results, hydrostatics=False)
    stiffness = float(body.compute_hydrostatic_stiffness(rho=RHO_KG_M3, g=G_M_S2)
                      .sel(influenced_dof="Heave", radiating_dof="Heave"))
    return ds, stiffness, float(body.volume)


def test_mesh_database_agrees_with_capytaine_run_directly(sphere_gdf, sphere_db_path):
    from wectune.hydro import load_database

    direct, stiffness, volume = _direct_capytaine(sphere_gdf)
    db = load_database(sphere_db_path)
    mine = db.dataset
    heave = dict(influenced_dof="Heave", radiating_dof="Heave")
    np.testing.assert_allclose(mine["omega"].values, OMEGA_RAD_S, rtol=0, atol=0)
    for name in ("added_mass", "radiation_damping"):
        np.testing.assert_allclose(mine[name].sel(**heave).values,
                                   direct[name].sel(**heave).values, rtol=BEM_REL_TOL, atol=0)
    he_direct = (direct["Froude_Krylov_force"] + direct["diffraction_force"]).sel(
        influenced_dof="Heave").isel(wave_direction=0).values
    he_mine = mine["excitation_force"].sel(influenced_dof="Heave").isel(wave_direction=0).values
    np.testing.assert_allclose(he_mine, he_direct, rtol=BEM_REL_TOL, atol=0)
    # and the public API's e^{+iωt} convention is the conjugate of Capytaine's
    np.testing.assert_allclose(db.excitation_N_per_m(OMEGA_RAD_S), np.conj(he_direct),
                               rtol=BEM_REL_TOL, atol=0)
    assert db.hydrostatic_stiffness_N_per_m == pytest.approx(stiffness, rel=BEM_REL_TOL)
    # mass by default: the displaced water
    assert db.mass_kg == pytest.approx(RHO_KG_M3 * volume, rel=BEM_REL_TOL)
    assert db.draught_m == pytest.approx(RADIUS_M, rel=1e-12)


def test_default_width_is_the_waterplane_circle(sphere_db_path):
    from wectune.hydro import load_database

    db = load_database(sphere_db_path)
    # The waterplane of the faceted sphere is a regular 24-gon of circumradius r: S must be
    # rho g times its area (the divergence theorem on a polyhedron is exact up to rounding).
    polygon_area_m2 = 0.5 * N_MERIDIANS * RADIUS_M ** 2 * math.sin(2 * math.pi / N_MERIDIANS)
    assert db.hydrostatic_stiffness_N_per_m == pytest.approx(
        RHO_KG_M3 * G_M_S2 * polygon_area_m2, rel=1e-9)
    width, source = db.characteristic_width()
    assert width == pytest.approx(2 * math.sqrt(polygon_area_m2 / math.pi), rel=1e-12)
    assert "waterplane" in source
    # a plain Capytaine dataset (no width stored, no radius) resolves to the same width
    ds = db.dataset.copy()
    ds.attrs = {k: v for k, v in ds.attrs.items() if not k.startswith("characteristic_width")}
    from wectune.hydro import HydroDatabase

    plain = HydroDatabase(ds, "plain")
    w_plain, src_plain = plain.characteristic_width()
    assert w_plain == pytest.approx(width, rel=1e-12)
    assert "no width" in src_plain


def test_width_and_mass_options_are_stored(sphere_gdf, tmp_path, capsys):
    from wectune.hydro import load_database

    out = tmp_path / "wide.nc"
    assert main(["hydro", "--mesh", str(sphere_gdf), "-o", str(out), "--no-progress",
                 "--width-m", "4.5", "--mass", "15000", "--cog", "0,0,-0.5", "--json",
                 "--omega-min", "0.5", "--omega-max", "3", "--n-omega", "2"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["characteristic_width_m"] == 4.5
    assert "--width-m" in payload["characteristic_width_source"]
    db = load_database(out)
    assert db.characteristic_width_m == 4.5 and db.mass_kg == 15000.0
    assert db.dataset.attrs["center_of_mass_m"] == "0 0 -0.5"


@pytest.mark.parametrize("args, words", [
    (["--radius", "3"], "--radius"),
    (["--cog", "1,2"], "--cog"),
    (["--width-m", "-1"], "width"),
    (["--mass", "0"], "mass"),
])
def test_mesh_option_mistakes_are_one_line_errors(sphere_gdf, tmp_path, capsys, args, words):
    out = tmp_path / "x.nc"
    assert main(["hydro", "--mesh", str(sphere_gdf), "-o", str(out), "--no-progress",
                 *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("wectune: error: ") and words in err and err.count("\n") == 1
    assert not out.exists()


@pytest.mark.parametrize("content, suffix, words", [
    (None, ".gdf", "not found"),
    ("not a mesh\n", ".xyz", "cannot be read as a mesh"),
    ("title\n1 9.81\n0 0\n1\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n", ".gdf", "below the free surface"),
])
def test_unusable_mesh_files_are_named(tmp_path, capsys, content, suffix, words):
    mesh = tmp_path / f"hull{suffix}"
    if content is not None:
        mesh.write_text(content)
    assert main(["hydro", "--mesh", str(mesh), "-o", str(tmp_path / "x.nc"),
                 "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("wectune: error: ") and str(mesh) in err and words in err


STUDY_TOML = """
[study]
name = "sphere"
database = "{database}"
{width}
[records]
specs = ["builtin:S1"]

[[estimators]]
name = "FLL"
method = "fll"

[control]
controllers = ["passive"]

[[constraints]]
name = "unconstrained"
fmax_N = "none"

[outputs]
tables = false
figures = false
report = false
"""


def _study(tmp_path, database, width_line, name, capsys):
    cfg = tmp_path / f"{name}.toml"
    cfg.write_text(STUDY_TOML.format(database=database, width=width_line))
    out = tmp_path / name
    assert main(["study", str(cfg), "--out", str(out), "--no-cache", "--jobs", "1",
                 "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    with xr.open_dataset(out / "results.nc") as ds:
        sel = dict(estimator="FLL", controller="passive", constraint="unconstrained")
        values = {k: float(ds[k].sel(sel).isel(record=0)) for k in ("cwr", "mean_power_W")}
        values["wave_power_W_per_m"] = float(ds["wave_power_W_per_m"].isel(record=0))
        # results.nc says which width its CWR refer to
        assert ds.attrs["characteristic_width_m"] == payload["characteristic_width_m"]
        assert ds.attrs["characteristic_width_source"] == payload["characteristic_width_source"]
    return payload, values


def test_study_on_the_mesh_database_has_finite_cwr_with_the_stated_width(
        sphere_db_path, tmp_path, capsys):
    from wectune.hydro import load_database

    width = load_database(sphere_db_path).characteristic_width_m
    payload, v = _study(tmp_path, sphere_db_path, "", "default-width", capsys)
    assert payload["characteristic_width_m"] == pytest.approx(width, rel=1e-15)
    assert "waterplane" in payload["characteristic_width_source"]
    assert math.isfinite(v["cwr"]) and v["cwr"] > 0
    assert v["cwr"] == pytest.approx(v["mean_power_W"] / (width * v["wave_power_W_per_m"]),
                                     rel=1e-12)
    # the TOML's width replaces the database's, and the output says so
    payload5, v5 = _study(tmp_path, sphere_db_path, "characteristic_width_m = 5.0",
                          "width-5", capsys)
    assert payload5["characteristic_width_m"] == 5.0
    assert "configuration" in payload5["characteristic_width_source"]
    assert v5["mean_power_W"] == v["mean_power_W"]
    assert v5["cwr"] == pytest.approx(v["cwr"] * width / 5.0, rel=1e-12)
