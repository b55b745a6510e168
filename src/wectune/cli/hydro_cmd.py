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


def _hydro(
    output: Path = typer.Option(..., "-o", "--output", help="netCDF file to write."),
    radius: float = typer.Option(5.0, "--radius", help="Cylinder radius, m."),
    draught: float = typer.Option(4.0, "--draught", help="Draught, m."),
    mass: float = typer.Option(3.2e5, "--mass", help="Body mass, kg."),
    water_depth: float = typer.Option(math.inf, "--water-depth",
                                      help="Water depth, m (default: deep water)."),
    omega_min: float = typer.Option(0.02, "--omega-min", help="Lowest frequency, rad/s."),
    omega_max: float = typer.Option(4.0, "--omega-max", help="Highest frequency, rad/s."),
    n_omega: int = typer.Option(200, "--n-omega", help="Number of frequencies (uniform grid)."),
    panel_size: float = typer.Option(0.25, "--panel-size",
                                     help="Mesh resolution: panel size, m."),
    lid: bool = typer.Option(True, "--lid/--no-lid",
                             help="Interior lid for irregular-frequency removal."),
    rho: float = typer.Option(1025.0, "--rho", help="Water density, kg/m^3."),
    g: float = typer.Option(9.81, "--g", help="Gravity, m/s^2."),
    json_out: bool = typer.Option(False, "--json", help="Print the database summary as JSON."),
    progress: bool = typer.Option(True, "--progress/--no-progress", help="Show a progress bar."),
) -> None:
    """Compute the heave database of a truncated vertical cylinder with Capytaine."""
    _logs_to_stderr()
    from rich.console import Console
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                               TimeElapsedColumn, TimeRemainingColumn)

    from wectune.hydro.bem import CylinderSpec, compute_database

    if not (0 < omega_min < omega_max) or not math.isfinite(omega_max):
        fail(f"--omega-min/--omega-max must satisfy 0 < min < max < inf, got "
             f"{omega_min!r}, {omega_max!r}")
    if n_omega < 2:
        fail(f"--n-omega must be at least 2, got {n_omega}")
    spec = CylinderSpec(radius_m=radius, draught_m=draught, mass_kg=mass,
                        water_depth_m=water_depth, panel_size_m=panel_size, lid=lid,
                        rho_kg_m3=rho, g_m_s2=g)
    spec.validate()
    _warn_if_not_floating(spec)
    grid = np.linspace(omega_min, omega_max, n_omega)
    with Progress(TextColumn("BEM solves"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), TimeRemainingColumn(),
                  disable=not progress, transient=False,
                  console=Console(stderr=True)) as bar:
        task = bar.add_task("bem", total=2 * n_omega + 1)
        db = compute_database(spec, grid,
                              progress=lambda done, total: bar.update(task, completed=done))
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
    _save_and_report(db, output, json_out)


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
                   f"{summary['omega_max']:g} rad/s", err=True)


def register(app: typer.Typer) -> None:
    """Add this area's commands to app."""
    app.command("hydro")(_hydro)
    app.command("hydro-wamit")(_hydro_wamit)
    app.command("info")(_info)
