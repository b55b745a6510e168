"""Boundary-element computation of a body in heave with Capytaine.

Two kinds of body: the paper's truncated vertical cylinder (:class:`CylinderSpec`,
:func:`compute_database`) and any hull mesh a user brings in a format Capytaine reads
(:class:`MeshSpec`, :func:`compute_mesh_database`). Both are solved by one routine
(:func:`solve_heave`), and every database written stores the characteristic width its
capture width ratios refer to (``characteristic_width_m`` with ``characteristic_width_source``).

The cylinder's hull is meshed with Capytaine's rotation-symmetric cylinder mesh (the solver then works on
one angular wedge, which makes a fine mesh affordable), clipped at the free surface. An interior
lid just below the free surface removes the irregular frequencies (the first one of this body
lies near 2.2 rad/s, inside the band of a 1.28 Hz buoy). A∞ comes from an ω = ∞ radiation solve.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from wectune.constants import GRAVITY_M_S2, RHO_SEAWATER_KG_M3
from wectune.errors import ParameterError
from wectune.hydro.database import DOF, HydroDatabase, _matrix, _UNITS, waterplane_width_m

#: The paper's body.
PAPER_RADIUS_M = 5.0
PAPER_DRAUGHT_M = 4.0
PAPER_MASS_KG = 3.2e5

#: Default frequency grid: 0.02 .. 4.0 rad/s every 0.02 rad/s (covers a 1.28 Hz buoy's band).
DEFAULT_OMEGA_MIN = 0.02
DEFAULT_OMEGA_MAX = 4.0
DEFAULT_N_OMEGA = 200
#: Default panel size, m (shown converged to 1 % in docs/physics.md).
DEFAULT_PANEL_SIZE_M = 0.25


@dataclass(frozen=True)
class CylinderSpec:
    """Geometry, mass and solver settings of a BEM run (SI units)."""

    radius_m: float = PAPER_RADIUS_M
    draught_m: float = PAPER_DRAUGHT_M
    mass_kg: float = PAPER_MASS_KG
    water_depth_m: float = math.inf
    panel_size_m: float = DEFAULT_PANEL_SIZE_M
    lid: bool = True
    lid_depth_m: float | None = None
    rho_kg_m3: float = RHO_SEAWATER_KG_M3
    g_m_s2: float = GRAVITY_M_S2
    width_m: float | None = None

    def validate(self) -> None:
        """Raise ParameterError on a non-physical value."""
        _check_width(self.width_m)
        for name in ("radius_m", "draught_m", "mass_kg", "panel_size_m", "rho_kg_m3", "g_m_s2"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(f"{name} must be a positive finite number, got {value!r}")
        if not (self.water_depth_m > self.draught_m):
            raise ParameterError(f"water_depth_m ({self.water_depth_m!r}) must exceed the "
                                 f"draught ({self.draught_m!r} m); use inf for deep water")
        if self.panel_size_m > min(self.radius_m, self.draught_m):
            raise ParameterError(f"panel_size_m = {self.panel_size_m!r} is larger than the "
                                 "radius or the draught: the mesh would have no resolution")

    @property
    def resolution(self) -> tuple[int, int, int]:
        """Panels (along a radius, around, down the side) for the requested panel size."""
        h = self.panel_size_m
        return (max(2, math.ceil(self.radius_m / h)),
                max(8, math.ceil(2 * math.pi * self.radius_m / h)),
                max(2, math.ceil(self.draught_m / h)))

    @property
    def lid_z_m(self) -> float:
        """Vertical position of the interior lid (just below the free surface), m."""
        depth = self.lid_depth_m if self.lid_depth_m is not None else 0.01 * self.draught_m
        return -float(depth)


def _check_width(width_m: float | None) -> None:
    if width_m is not None and not (math.isfinite(width_m) and width_m > 0):
        raise ParameterError(f"width_m must be a positive finite width in m, got {width_m!r}")


def default_omega_grid() -> np.ndarray:
    """The default frequency grid, rad/s."""
    return np.linspace(DEFAULT_OMEGA_MIN, DEFAULT_OMEGA_MAX, DEFAULT_N_OMEGA)


def make_body(spec: CylinderSpec):
    """Capytaine FloatingBody of the wetted cylinder (heave dof, lid if requested)."""
    from wectune._optional import require

    cpt = require("capytaine", "bem", "a BEM computation (wectune hydro)")

    nr, ntheta, nz = spec.resolution
    # A cylinder twice the draught centred on z = 0, clipped at the free surface, gives the
    # wetted side and bottom with no panel on the waterplane.
    hull = cpt.mesh_vertical_cylinder(length=2 * spec.draught_m, radius=spec.radius_m,
                                      center=(0.0, 0.0, 0.0), resolution=(nr, ntheta, 2 * nz),
                                      axial_symmetry=True, name="cylinder").immersed_part()
    lid = None
    if spec.lid:
        # Upward normal on purpose: mesh_disk keeps its rotation symmetry only in its native
        # orientation (a rotated disk loses it, and the whole solve falls back to dense
        # matrices); FloatingBody flips the lid's normals itself.
        lid = cpt.mesh_disk(radius=spec.radius_m, center=(0.0, 0.0, spec.lid_z_m),
                            normal=(0.0, 0.0, 1.0), resolution=(nr, ntheta),
                            axial_symmetry=True, name="lid")
    return cpt.FloatingBody(mesh=hull, lid_mesh=lid, dofs=cpt.rigid_body_dofs(only=[DOF]),
                            center_of_mass=(0.0, 0.0, -spec.draught_m / 2),
                            mass=spec.mass_kg, name="cylinder")


def _check_grid(omega_rad_s: Sequence[float]) -> np.ndarray:
    omega = np.asarray(omega_rad_s, dtype=float)
    if omega.ndim != 1 or omega.size < 2:
        raise ParameterError("the frequency grid needs at least 2 values")
    if not np.all(np.isfinite(omega)) or omega[0] <= 0 or np.any(np.diff(omega) <= 0):
        raise ParameterError("the frequency grid must be finite, positive and strictly increasing")
    return omega


def solve_heave(body, omega_rad_s: np.ndarray, *, rho_kg_m3: float, g_m_s2: float,
                water_depth_m: float, progress: Callable[[int, int], None] | None = None,
                n_threads: int | None = None):
    """Radiation and diffraction of a Capytaine body in heave on a frequency grid, and ω = ∞.

    Parameters
    ----------
    body : capytaine.FloatingBody
        The wetted body with a ``Heave`` dof (and a lid, if any).
    omega_rad_s : array
        Frequency grid, rad/s (finite, increasing).
    rho_kg_m3, g_m_s2, water_depth_m : float
        Water density, gravity, depth (``inf`` for deep water).
    progress : callable(done, total), optional
        Called after each solved problem.
    n_threads : int, optional
        Threads per solve (default: Capytaine's choice).

    Returns
    -------
    xarray.Dataset
        Capytaine's dataset (``assemble_dataset``) on the grid with ``added_mass_inf`` and the
        heave ``hydrostatic_stiffness`` (from the hull mesh) added; no inertia yet.
    """
    from wectune._optional import require

    cpt = require("capytaine", "bem", "a BEM computation (wectune hydro)")
    from capytaine.io.xarray import assemble_dataset

    solver = cpt.BEMSolver()
    env = dict(rho=rho_kg_m3, g=g_m_s2, water_depth=water_depth_m)
    problems = []
    for w in omega_rad_s:
        problems.append(cpt.RadiationProblem(body=body, radiating_dof=DOF, omega=float(w), **env))
        problems.append(cpt.DiffractionProblem(body=body, wave_direction=0.0, omega=float(w),
                                               **env))
    total = len(problems) + 1
    results = []
    for i, problem in enumerate(problems):
        results.append(solver.solve(problem, keep_details=False, n_threads=n_threads))
        if progress is not None:
            progress(i + 1, total)
    inf_result = solver.solve(cpt.RadiationProblem(body=body, radiating_dof=DOF, omega=np.inf,
                                                   **env), keep_details=False, n_threads=n_threads)
    if progress is not None:
        progress(total, total)
    ds = assemble_dataset(results, hydrostatics=False, attrs=dict(solver.exportable_settings))
    ds = ds.sel(omega=omega_rad_s, method="nearest")
    stiffness = float(np.asarray(body.compute_hydrostatic_stiffness(
        rho=rho_kg_m3, g=g_m_s2).sel(influenced_dof=DOF, radiating_dof=DOF).values))
    ds["added_mass_inf"] = _matrix(inf_result.added_mass[DOF], "added_mass_inf")
    ds["hydrostatic_stiffness"] = _matrix(stiffness, "hydrostatic_stiffness")
    return ds


def _finish(ds, mass_kg: float, attrs: dict, label: str) -> HydroDatabase:
    """Units, inertia and metadata on a solved dataset, validated into a database."""
    import capytaine as cpt

    ds["inertia_matrix"] = _matrix(mass_kg, "inertia_matrix")
    for name, units in _UNITS.items():
        if name in ds:
            ds[name].attrs["units"] = units
    ds["omega"].attrs["units"] = "rad/s"
    ds.attrs.update(attrs)
    ds.attrs.update({"capytaine_version": cpt.__version__,
                     "complex_convention": "exp(-i omega t) (Capytaine)",
                     "generator": "wectune hydro"})
    ds.attrs = {k: (str(v) if isinstance(v, bool) else v) for k, v in ds.attrs.items()}
    return HydroDatabase.from_dataset(ds, label)


def compute_database(spec: CylinderSpec | None = None, omega_rad_s: Sequence[float] | None = None,
                     *, progress: Callable[[int, int], None] | None = None,
                     n_threads: int | None = None) -> HydroDatabase:
    """Run Capytaine for a truncated vertical cylinder in heave.

    Parameters
    ----------
    spec : CylinderSpec, optional
        Geometry, mass, depth and mesh settings; defaults to the paper's body.
    omega_rad_s : array, optional
        Frequency grid in rad/s (default :func:`default_omega_grid`).
    progress : callable(done, total), optional
        Called after each solved problem (radiation and diffraction per frequency, plus ω = ∞).
    n_threads : int, optional
        Threads per solve (default: Capytaine's choice).

    Returns
    -------
    HydroDatabase
        With A(ω), B(ω), He = Froude–Krylov + diffraction, A∞, S (from the mesh) and m, and
        the geometry, the characteristic width (``spec.width_m``, default the diameter 2 r),
        solver settings and Capytaine version as attributes.
    """
    spec = spec or CylinderSpec()
    spec.validate()
    omega = _check_grid(default_omega_grid() if omega_rad_s is None else omega_rad_s)
    body = make_body(spec)
    ds = solve_heave(body, omega, rho_kg_m3=spec.rho_kg_m3, g_m_s2=spec.g_m_s2,
                     water_depth_m=spec.water_depth_m, progress=progress, n_threads=n_threads)
    nr, ntheta, nz = spec.resolution
    width, width_source = ((spec.width_m, "given (--width-m)") if spec.width_m is not None
                           else (2.0 * spec.radius_m, "the cylinder's diameter 2 r"))
    attrs = {
        "title": "Hydrodynamic database of a truncated vertical cylinder in heave",
        "geometry": "truncated vertical cylinder",
        "radius_m": spec.radius_m, "draught_m": spec.draught_m, "mass_kg": spec.mass_kg,
        "characteristic_width_m": float(width), "characteristic_width_source": width_source,
        "water_depth_m": "inf" if math.isinf(spec.water_depth_m) else spec.water_depth_m,
        "panel_size_m": spec.panel_size_m,
        "mesh_resolution_nr_ntheta_nz": f"{nr} {ntheta} {nz}",
        "n_hull_panels": int(body.mesh.nb_faces),
        "n_lid_panels": int(body.lid_mesh.nb_faces) if body.lid_mesh is not None else 0,
        "lid": int(spec.lid), "lid_z_m": spec.lid_z_m if spec.lid else "none",
        "irregular_frequency_removal": "interior lid" if spec.lid else "none",
        "hydrostatic_stiffness_source": "Capytaine, from the hull mesh",
    }
    label = (f"Capytaine run (r = {spec.radius_m:g} m, d = {spec.draught_m:g} m, "
             f"panel {spec.panel_size_m:g} m, lid {'on' if spec.lid else 'off'})")
    return _finish(ds, spec.mass_kg, attrs, label)


# ---------------------------------------------------------------------------------------------
# any body: a hull mesh from a file


@dataclass(frozen=True)
class MeshSpec:
    """A body given by its hull mesh, in heave (SI units).

    Attributes
    ----------
    path : str
        Mesh file in a format Capytaine's ``load_mesh`` reads (WAMIT ``.gdf``, Nemoh ``.mar``,
        HAMS ``.pnl``, Hydrostar ``.hst`` natively; STL, OBJ, MSH and others with ``meshio``
        or ``trimesh`` installed), in metres with z up and the free surface at z = 0. Panels
        above the free surface are clipped off.
    mass_kg : float or None
        Body mass, kg; None: the displaced mass ρ V (a freely floating body).
    center_of_mass_m : (x, y, z) or None
        Centre of gravity, m; None: the centre of buoyancy. Heave alone does not depend on
        it; it is stored with the database.
    width_m : float or None
        Characteristic width of the capture width ratio, m; None: the diameter of the circle
        of the waterplane area, ``2 sqrt(S / (ρ g π))``.
    water_depth_m : float
        Water depth, m (``inf``: deep water).
    lid : bool
        Add an interior lid (Capytaine's ``generate_lid``) just below the free surface,
        removing the irregular frequencies.
    lid_depth_m : float or None
        Depth of the lid below the free surface, m; None: 1 % of the draught.
    rho_kg_m3, g_m_s2 : float
        Water density, gravity.
    """

    path: str
    mass_kg: float | None = None
    center_of_mass_m: tuple[float, float, float] | None = None
    width_m: float | None = None
    water_depth_m: float = math.inf
    lid: bool = True
    lid_depth_m: float | None = None
    rho_kg_m3: float = RHO_SEAWATER_KG_M3
    g_m_s2: float = GRAVITY_M_S2

    def validate(self) -> None:
        """Raise ParameterError on a non-physical value."""
        _check_width(self.width_m)
        for name in ("rho_kg_m3", "g_m_s2"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(f"{name} must be a positive finite number, got {value!r}")
        if self.mass_kg is not None and not (math.isfinite(self.mass_kg) and self.mass_kg > 0):
            raise ParameterError(f"mass_kg must be a positive finite mass in kg, got "
                                 f"{self.mass_kg!r}")
        if self.center_of_mass_m is not None:
            cog = tuple(self.center_of_mass_m)
            if len(cog) != 3 or not all(math.isfinite(float(v)) for v in cog):
                raise ParameterError(f"center_of_mass_m must be three finite coordinates "
                                     f"(x, y, z) in m, got {self.center_of_mass_m!r}")
        if self.lid_depth_m is not None and not (math.isfinite(self.lid_depth_m)
                                                 and self.lid_depth_m > 0):
            raise ParameterError(f"lid_depth_m must be a positive depth in m, got "
                                 f"{self.lid_depth_m!r}")
        if not (self.water_depth_m > 0):
            raise ParameterError(f"water_depth_m must be positive (inf for deep water), got "
                                 f"{self.water_depth_m!r}")


def load_hull(path: str):
    """The wetted part of a hull mesh file (Capytaine mesh, free surface at z = 0).

    Raises
    ------
    DataError
        The file is missing, its format is not one Capytaine reads here, it cannot be parsed,
        or no panel lies below the free surface.
    """
    from wectune._optional import require
    from wectune.errors import DataError

    cpt = require("capytaine", "bem", "a BEM computation (wectune hydro --mesh)")
    target = Path(path)
    if not target.is_file():
        raise DataError(f"{target}: mesh file not found")
    try:
        mesh = cpt.load_mesh(str(target))
    except (ValueError, TypeError, OSError, IndexError, KeyError) as exc:
        raise DataError(f"{target}: cannot be read as a mesh by Capytaine ({exc}); formats "
                        "read natively: .gdf, .mar, .pnl, .hst; STL/OBJ/MSH and others need "
                        "meshio or trimesh installed") from None
    if mesh.nb_faces == 0:
        raise DataError(f"{target}: the mesh has no panels")
    wetted = mesh.immersed_part()
    if wetted.nb_faces == 0:
        raise DataError(f"{target}: no panel lies below the free surface z = 0 (the mesh "
                        "must be in metres with z up, the free surface at z = 0)")
    return wetted, mesh.nb_faces - wetted.nb_faces


def make_mesh_body(spec: MeshSpec):
    """Capytaine FloatingBody of a mesh file's wetted hull (heave dof, lid if requested),
    and the facts of the mesh: draught, volume, centre of buoyancy, clipped panels."""
    from wectune._optional import require
    from wectune.errors import DataError

    cpt = require("capytaine", "bem", "a BEM computation (wectune hydro --mesh)")
    hull, n_clipped = load_hull(spec.path)
    draught = -float(np.min(hull.vertices[:, 2]))
    lid = None
    lid_z = None
    if spec.lid:
        lid_z = -(spec.lid_depth_m if spec.lid_depth_m is not None else 0.01 * draught)
        lid = hull.generate_lid(z=lid_z)
        if lid.nb_faces == 0:
            lid, lid_z = None, None
    probe = cpt.FloatingBody(mesh=hull, dofs=cpt.rigid_body_dofs(only=[DOF]))
    volume = float(probe.volume)
    if not (math.isfinite(volume) and volume > 0):
        raise DataError(f"{spec.path}: the wetted mesh encloses no positive volume "
                        f"({volume:g} m^3): are the normals pointing into the water?")
    buoyancy = tuple(float(v) for v in np.asarray(probe.center_of_buoyancy).ravel())
    mass = spec.mass_kg if spec.mass_kg is not None else spec.rho_kg_m3 * volume
    cog = (tuple(float(v) for v in spec.center_of_mass_m) if spec.center_of_mass_m is not None
           else buoyancy)
    body = cpt.FloatingBody(mesh=hull, lid_mesh=lid, dofs=cpt.rigid_body_dofs(only=[DOF]),
                            center_of_mass=cog, mass=mass, name=Path(spec.path).stem)
    facts = {"draught_m": draught, "volume_m3": volume, "center_of_buoyancy_m": buoyancy,
             "center_of_mass_m": cog, "mass_kg": mass, "n_clipped_panels": n_clipped,
             "lid_z_m": lid_z}
    return body, facts


def compute_mesh_database(spec: MeshSpec, omega_rad_s: Sequence[float] | None = None, *,
                          progress: Callable[[int, int], None] | None = None,
                          n_threads: int | None = None) -> HydroDatabase:
    """Run Capytaine in heave for a body given by its hull mesh.

    Parameters
    ----------
    spec : MeshSpec
        Mesh file, mass, centre of gravity, width, depth and lid.
    omega_rad_s : array, optional
        Frequency grid in rad/s (default :func:`default_omega_grid`).
    progress : callable(done, total), optional
        Called after each solved problem.
    n_threads : int, optional
        Threads per solve.

    Returns
    -------
    HydroDatabase
        A(ω), B(ω), He, A∞, S from the wetted mesh, m (default ρ V), the draught, the
        characteristic width and where it came from, the centre of gravity and of buoyancy,
        and the mesh's file name and panel counts as attributes.

    Raises
    ------
    DataError
        An unreadable mesh, no wetted panel, no enclosed volume, or no waterplane (a fully
        submerged body has no heave stiffness: the database would be refused).
    ParameterError
        A non-physical value in ``spec``.
    """
    from wectune.errors import DataError

    spec.validate()
    omega = _check_grid(default_omega_grid() if omega_rad_s is None else omega_rad_s)
    body, facts = make_mesh_body(spec)
    if not (spec.water_depth_m > facts["draught_m"]):
        raise ParameterError(f"water_depth_m ({spec.water_depth_m!r}) must exceed the mesh's "
                             f"draught ({facts['draught_m']:g} m); use inf for deep water")
    ds = solve_heave(body, omega, rho_kg_m3=spec.rho_kg_m3, g_m_s2=spec.g_m_s2,
                     water_depth_m=spec.water_depth_m, progress=progress, n_threads=n_threads)
    stiffness = float(ds["hydrostatic_stiffness"].values.ravel()[0])
    if not (stiffness > 0):
        raise DataError(f"{spec.path}: the wetted mesh has no waterplane (heave stiffness "
                        f"{stiffness:g} N/m): a body in heave must pierce the free surface")
    area = stiffness / (spec.rho_kg_m3 * spec.g_m_s2)
    if spec.width_m is not None:
        width, width_source = spec.width_m, "given (--width-m)"
    else:
        width = waterplane_width_m(area)
        width_source = (f"diameter of the circle of the waterplane area S/(rho g) = "
                        f"{area:.4g} m^2")
    cog, cob = facts["center_of_mass_m"], facts["center_of_buoyancy_m"]
    attrs = {
        "title": "Hydrodynamic database of a body in heave (mesh)",
        "geometry": "mesh",
        "mesh_file": Path(spec.path).name,
        "draught_m": facts["draught_m"], "mass_kg": facts["mass_kg"],
        "mass_source": "given (--mass)" if spec.mass_kg is not None else "displaced water rho V",
        "displaced_volume_m3": facts["volume_m3"],
        "center_of_mass_m": " ".join(f"{v:.9g}" for v in cog),
        "center_of_mass_source": ("given (--cog)" if spec.center_of_mass_m is not None
                                  else "the centre of buoyancy"),
        "center_of_buoyancy_m": " ".join(f"{v:.9g}" for v in cob),
        "waterplane_area_m2": area,
        "characteristic_width_m": float(width), "characteristic_width_source": width_source,
        "water_depth_m": "inf" if math.isinf(spec.water_depth_m) else spec.water_depth_m,
        "n_hull_panels": int(body.mesh.nb_faces),
        "n_clipped_panels": int(facts["n_clipped_panels"]),
        "n_lid_panels": int(body.lid_mesh.nb_faces) if body.lid_mesh is not None else 0,
        "lid": int(body.lid_mesh is not None),
        "lid_z_m": facts["lid_z_m"] if facts["lid_z_m"] is not None else "none",
        "irregular_frequency_removal": ("interior lid (Capytaine generate_lid)"
                                        if body.lid_mesh is not None else "none"),
        "hydrostatic_stiffness_source": "Capytaine, from the hull mesh",
    }
    label = f"Capytaine run of {attrs['mesh_file']} (lid {'on' if attrs['lid'] else 'off'})"
    return _finish(ds, facts["mass_kg"], attrs, label)
