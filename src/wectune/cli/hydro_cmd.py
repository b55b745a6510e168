"""CLI commands of the hydro area: ``wectune hydro`` (BEM) and ``wectune info``."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import numpy as np
import typer

from wectune.cli._common import fail, print_json


def _logs_to_stderr() -> None:
    """Send log records (Capytaine's included) to stderr, keeping stdout for --json."""
    import logging

    from rich.console import Console
    from rich.logging import RichHandler

    stderr = Console(stderr=True)
    root = logging.getLogger()
    if not root.handlers:
        # Capytaine installs a stdout Rich handler on import unless one exists already.
        logging.basicConfig(level=logging.WARNING, format="%(message)s",
                            handlers=[RichHandler(console=stderr, show_path=False)])
    for handler in root.handlers:
        if isinstance(handler, RichHandler):
            handler.console = stderr


def _warn_if_not_floating(spec) -> None:
    """A freely floating body has the displaced mass; say so when the given mass differs."""
    displaced = spec.rho_kg_m3 * math.pi * spec.radius_m ** 2 * spec.draught_m
    if abs(spec.mass_kg - displaced) > 0.05 * displaced:
        typer.echo(f"wectune: warning: --mass {spec.mass_kg:g} kg differs from the displaced "
                   f"mass rho*pi*r^2*d = {displaced:g} kg by more than 5 %: the body is not "
                   "in hydrostatic equilibrium", err=True)


def _parse_cog(text: str | None) -> tuple[float, float, float] | None:
    """``--cog x,y,z`` in m (None when not given)."""
    if text is None:
        return None
    parts = [p.strip() for p in text.split(",")]
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        fail(f"--cog must be three finite coordinates x,y,z in m, got {text!r}")
    return values


def _hydro(
    output: Path = typer.Option(..., "-o", "--output", help="netCDF file to write."),
    mesh: Optional[Path] = typer.Option(
        None, "--mesh", help="Hull mesh of any body, in a format Capytaine reads (.gdf, .mar, "
                             ".pnl, .hst; .stl, .obj, .msh ... with meshio or trimesh), m, z "
                             "up, free surface at z = 0; panels above it are clipped off. "
                             "Without it: the truncated cylinder of --radius/--draught."),
    radius: Optional[float] = typer.Option(None, "--radius",
                                           help="Cylinder radius, m (default 5)."),
    draught: Optional[float] = typer.Option(None, "--draught",
                                            help="Cylinder draught, m (default 4)."),
    mass: Optional[float] = typer.Option(
        None, "--mass", help="Body mass, kg (cylinder default 3.2e5; with --mesh the "
                             "displaced mass rho V)."),
    cog: Optional[str] = typer.Option(
        None, "--cog", help="With --mesh: centre of gravity x,y,z, m (default: the centre of "
                            "buoyancy; heave does not depend on it)."),
    width_m: Optional[float] = typer.Option(
        None, "--width-m", help="Characteristic width of the capture width ratio, m, stored "
                                "in the database (default: the cylinder's diameter 2 r; with "
                                "--mesh the diameter of the circle of the waterplane area)."),
    water_depth: float = typer.Option(math.inf, "--water-depth",
                                      help="Water depth, m (default: deep water)."),
    omega_min: float = typer.Option(0.02, "--omega-min", help="Lowest frequency, rad/s."),
    omega_max: float = typer.Option(4.0, "--omega-max", help="Highest frequency, rad/s."),
    n_omega: int = typer.Option(200, "--n-omega", help="Number of frequencies (uniform grid)."),
    panel_size: Optional[float] = typer.Option(
        None, "--panel-size", help="Cylinder mesh resolution: panel size, m (default 0.25)."),
    lid: bool = typer.Option(True, "--lid/--no-lid",
                             help="Interior lid for irregular-frequency removal."),
    rho: float = typer.Option(1025.0, "--rho", help="Water density, kg/m^3."),
    g: float = typer.Option(9.81, "--g", help="Gravity, m/s^2."),
    json_out: bool = typer.Option(False, "--json", help="Print the database summary as JSON."),
    progress: bool = typer.Option(True, "--progress/--no-progress", help="Show a progress bar."),
) -> None:
    """Compute the heave database of a body with Capytaine: a truncated vertical cylinder,
    or any hull mesh (--mesh)."""
    _logs_to_stderr()
    from rich.console import Console
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                               TimeElapsedColumn, TimeRemainingColumn)

    from wectune.hydro.bem import (DEFAULT_PANEL_SIZE_M, PAPER_DRAUGHT_M, PAPER_MASS_KG,
                                   PAPER_RADIUS_M, CylinderSpec, MeshSpec, compute_database,
                                   compute_mesh_database)

    if not (0 < omega_min < omega_max) or not math.isfinite(omega_max):
        fail(f"--omega-min/--omega-max must satisfy 0 < min < max < inf, got "
             f"{omega_min!r}, {omega_max!r}")
    if n_omega < 2:
        fail(f"--n-omega must be at least 2, got {n_omega}")
    if mesh is not None:
        given = [name for name, v in (("--radius", radius), ("--draught", draught),
                                      ("--panel-size", panel_size)) if v is not None]
        if given:
            fail(f"{', '.join(given)} describe(s) the cylinder; with --mesh the geometry and "
                 "its panels are the mesh file's")
        spec = MeshSpec(path=str(mesh), mass_kg=mass, center_of_mass_m=_parse_cog(cog),
                        width_m=width_m, water_depth_m=water_depth, lid=lid, rho_kg_m3=rho,
                        g_m_s2=g)
        compute = compute_mesh_database
    else:
        if cog is not None:
            fail("--cog is for a --mesh body (the cylinder's centre of gravity is at half "
                 "its draught)")
        spec = CylinderSpec(radius_m=PAPER_RADIUS_M if radius is None else radius,
                            draught_m=PAPER_DRAUGHT_M if draught is None else draught,
                            mass_kg=PAPER_MASS_KG if mass is None else mass,
                            water_depth_m=water_depth,
                            panel_size_m=DEFAULT_PANEL_SIZE_M if panel_size is None
                            else panel_size, lid=lid, rho_kg_m3=rho, g_m_s2=g,
                            width_m=width_m)
        spec.validate()
        _warn_if_not_floating(spec)
        compute = compute_database
    spec.validate()
    grid = np.linspace(omega_min, omega_max, n_omega)
    with Progress(TextColumn("BEM solves"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), TimeRemainingColumn(),
                  disable=not progress, transient=False,
                  console=Console(stderr=True)) as bar:
        task = bar.add_task("bem", total=2 * n_omega + 1)
        db = compute(spec, grid, progress=lambda done, total: bar.update(task, completed=done))
    _save_and_report(db, output, json_out)


def _info(
    hydro: Optional[Path] = typer.Option(None, "--hydro",
                                         help="Database netCDF (default: the shipped one)."),
    json_out: bool = typer.Option(False, "--json", help="Print as JSON."),
) -> None:
    """Summarise a hydrodynamic database (natural frequency, stiffness, A_inf, grid)."""
    from wectune.hydro import load_database

    db = load_database(hydro)
    summary = db.summary()
    summary["source"] = str(hydro) if hydro is not None else "shipped:" + Path(db.source).name
    if json_out:
        print_json(summary)
        return
    for key, value in summary.items():
        typer.echo(f"{key:32s} {value}")


def _hydro_wamit(
    stem: Path = typer.Argument(..., help="WAMIT output path without extension "
                                          "(reads STEM.1, STEM.3, STEM.hst)."),
    output: Path = typer.Option(..., "-o", "--output", help="netCDF file to write."),
    mass: float = typer.Option(..., "--mass", help="Body mass, kg (not in WAMIT's outputs)."),
    rho: float = typer.Option(1025.0, "--rho", help="Water density of the run, kg/m^3."),
    g: float = typer.Option(9.81, "--g", help="Gravity of the run, m/s^2."),
    length_scale: float = typer.Option(1.0, "--length-scale",
                                       help="WAMIT's ULEN, m (undoes non-dimensionalisation)."),
    radius: float = typer.Option(math.nan, "--radius", help="Body radius, m (metadata)."),
    draught: float = typer.Option(math.nan, "--draught", help="Draught, m (metadata)."),
    water_depth: float = typer.Option(math.inf, "--water-depth", help="Water depth, m."),
    width_m: Optional[float] = typer.Option(
        None, "--width-m", help="Characteristic width of the capture width ratio, m, stored in "
                                "the database (default: 2 x --radius if given, else the "
                                "diameter of the circle of the waterplane area S/(rho g))."),
    wave_direction: float = typer.Option(0.0, "--wave-direction",
                                         help="Heading taken from the .3 file, degrees."),
    omega_first: bool = typer.Option(False, "--omega-column",
                                     help="First column holds omega (rad/s), not the period."),
    json_out: bool = typer.Option(False, "--json", help="Print the database summary as JSON."),
) -> None:
    """Import WAMIT .1/.3/.hst outputs of a heaving body into a wectune database."""
    from wectune.hydro.wamit import import_wamit

    db = import_wamit(stem, mass_kg=mass, radius_m=radius, draught_m=draught, rho_kg_m3=rho,
                      g_m_s2=g, length_scale_m=length_scale, water_depth_m=water_depth,
                      wave_direction_deg=wave_direction,
                      period_column="omega" if omega_first else "period")
    db = with_width(db, width_m)
    _save_and_report(db, output, json_out)


def with_width(db, width_m: float | None):
    """The database with its characteristic width stored: ``width_m`` if given, else the one
    it resolves to (:meth:`HydroDatabase.characteristic_width`)."""
    from wectune.hydro import HydroDatabase

    if width_m is not None and not (math.isfinite(width_m) and width_m > 0):
        fail(f"--width-m must be a positive width in m, got {width_m!r}")
    width, source = ((width_m, "given (--width-m)") if width_m is not None
                     else db.characteristic_width())
    source = source.replace(" (the database stores no width)", "")
    ds = db.dataset.copy()
    ds.attrs.update({"characteristic_width_m": float(width),
                     "characteristic_width_source": source})
    return HydroDatabase(ds, db.source)


def _save_and_report(db, output: Path, json_out: bool) -> None:
    """Write the database (atomically) and print its summary: JSON on stdout or one line on
    stderr."""
    db.save(output)
    summary = db.summary()
    summary["source"] = str(output)
    if json_out:
        print_json(summary)
    else:
        typer.echo(f"wrote {output}: natural frequency {summary['natural_frequency_rad_s']:.4f} "
                   f"rad/s, {summary['n_omega']} frequencies {summary['omega_min']:g}.."
                   f"{summary['omega_max']:g} rad/s, mass {summary['mass_kg']:.6g} kg, CWR "
                   f"width {summary['characteristic_width_m']:.4g} m "
                   f"({summary['characteristic_width_source']})", err=True)


def register(app: typer.Typer) -> None:
    """Add this area's commands to app."""
    app.command("hydro")(_hydro)
    app.command("hydro-wamit")(_hydro_wamit)
    app.command("info")(_info)
