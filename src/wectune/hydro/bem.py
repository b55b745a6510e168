"""Boundary-element computation of a truncated vertical cylinder in heave with Capytaine.

The hull is meshed with Capytaine's rotation-symmetric cylinder mesh (the solver then works on
one angular wedge, which makes a fine mesh affordable), clipped at the free surface. An interior
lid just below the free surface removes the irregular frequencies (the first one of this body
lies near 2.2 rad/s, inside the band of a 1.28 Hz buoy). A∞ comes from an ω = ∞ radiation solve.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from wectune.constants import GRAVITY_M_S2, RHO_SEAWATER_KG_M3
from wectune.errors import ParameterError
from wectune.hydro.database import DOF, HydroDatabase, _matrix, _UNITS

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

    def validate(self) -> None:
        """Raise ParameterError on a non-physical value."""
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
        the geometry, solver settings and Capytaine version as attributes.
    """
    from wectune._optional import require

    cpt = require("capytaine", "bem", "a BEM computation (wectune hydro)")
    from capytaine.io.xarray import assemble_dataset

    spec = spec or CylinderSpec()
    spec.validate()
    omega = _check_grid(default_omega_grid() if omega_rad_s is None else omega_rad_s)
    body = make_body(spec)
    solver = cpt.BEMSolver()
    env = dict(rho=spec.rho_kg_m3, g=spec.g_m_s2, water_depth=spec.water_depth_m)
    problems = []
    for w in omega:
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
    ds = ds.sel(omega=omega, method="nearest")
    stiffness = float(np.asarray(body.compute_hydrostatic_stiffness(
        rho=spec.rho_kg_m3, g=spec.g_m_s2).values).ravel()[0])
    ds["added_mass_inf"] = _matrix(inf_result.added_mass[DOF], "added_mass_inf")
    ds["hydrostatic_stiffness"] = _matrix(stiffness, "hydrostatic_stiffness")
    ds["inertia_matrix"] = _matrix(spec.mass_kg, "inertia_matrix")
    for name, units in _UNITS.items():
        if name in ds:
            ds[name].attrs["units"] = units
    ds["omega"].attrs["units"] = "rad/s"
    nr, ntheta, nz = spec.resolution
    ds.attrs.update({
        "title": "Hydrodynamic database of a truncated vertical cylinder in heave",
        "geometry": "truncated vertical cylinder",
        "radius_m": spec.radius_m, "draught_m": spec.draught_m, "mass_kg": spec.mass_kg,
        "water_depth_m": "inf" if math.isinf(spec.water_depth_m) else spec.water_depth_m,
        "panel_size_m": spec.panel_size_m,
        "mesh_resolution_nr_ntheta_nz": f"{nr} {ntheta} {nz}",
        "n_hull_panels": int(body.mesh.nb_faces),
        "n_lid_panels": int(body.lid_mesh.nb_faces) if body.lid_mesh is not None else 0,
        "lid": int(spec.lid), "lid_z_m": spec.lid_z_m if spec.lid else "none",
        "irregular_frequency_removal": "interior lid" if spec.lid else "none",
        "hydrostatic_stiffness_source": "Capytaine, from the hull mesh",
        "capytaine_version": cpt.__version__,
        "complex_convention": "exp(-i omega t) (Capytaine)",
        "generator": "wectune hydro",
    })
    ds.attrs = {k: (str(v) if isinstance(v, bool) else v) for k, v in ds.attrs.items()}
    label = (f"Capytaine run (r = {spec.radius_m:g} m, d = {spec.draught_m:g} m, "
             f"panel {spec.panel_size_m:g} m, lid {'on' if spec.lid else 'off'})")
    return HydroDatabase.from_dataset(ds, label)
