"""Import WAMIT output files (``.1``, ``.3``, ``.hst``) of a heaving body.

WAMIT writes non-dimensional coefficients (WAMIT User Manual, chapter 4), with ρ the water
density, g gravity and L the length scale ``ULEN`` of the run:

* ``.1``  (``PER I J Ā B̄``):  A = Ā ρ L³,  B = B̄ ρ L³ ω  for translation–translation;
  PER = −1 is ω = 0 and PER = 0 is ω = ∞ (then only Ā is written).
* ``.3``  (``PER BETA I |X̄| phase Re Im``):  X = X̄ ρ g L² per metre of wave amplitude,
  time factor exp(+iωt) (the convention of :class:`~wectune.hydro.HydroDatabase`).
* ``.hst`` (``I J C̄``):  C₃₃ = C̄₃₃ ρ g L².

The first column is the wave period in seconds (WAMIT's default ``IPERIN = 1``); pass
``period_column="omega"`` for files written with frequencies in rad/s.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from wectune.constants import GRAVITY_M_S2, RHO_SEAWATER_KG_M3
from wectune.errors import DataError, ParameterError
from wectune.hydro.database import HydroDatabase

HEAVE_INDEX = 3


def _rows(path: Path, min_cols: int) -> list[list[float]]:
    if not path.is_file():
        raise DataError(f"{path}: WAMIT file not found")
    rows = []
    with path.open("r", encoding="utf-8", errors="replace") as fh:
        for lineno, line in enumerate(fh, start=1):
            parts = line.split()
            if not parts:
                continue
            try:
                values = [float(p) for p in parts]
            except ValueError:
                raise DataError(f"{path}:{lineno}: not a numeric WAMIT line: {line.strip()!r}"
                                ) from None
            if len(values) < min_cols:
                raise DataError(f"{path}:{lineno}: expected at least {min_cols} columns, "
                                f"got {len(values)}")
            rows.append(values)
    if not rows:
        raise DataError(f"{path}: WAMIT file is empty")
    return rows


def _omega_of(first: float, period_column: str) -> float:
    if period_column == "omega":
        return first
    return 2.0 * math.pi / first


def read_wamit_1(path, *, rho_kg_m3: float, length_scale_m: float, period_column: str = "period"):
    """Heave added mass and damping from a WAMIT ``.1`` file.

    Returns
    -------
    omega_rad_s, added_mass_kg, radiation_damping_N_s_per_m : ndarray (sorted by ω)
    added_mass_inf_kg : float or None (PER = 0 line)
    """
    path = Path(path)
    scale = rho_kg_m3 * length_scale_m ** 3
    omega, a, b, a_inf = [], [], [], None
    for row in _rows(path, 4):
        if int(row[1]) != HEAVE_INDEX or int(row[2]) != HEAVE_INDEX:
            continue
        per = row[0]
        if per == 0.0:
            a_inf = row[3] * scale
        elif per < 0:
            continue  # ω = 0 added mass: not used
        else:
            if len(row) < 5:
                raise DataError(f"{path}: heave line at PER = {per:g} has no damping column")
            w = _omega_of(per, period_column)
            omega.append(w)
            a.append(row[3] * scale)
            b.append(row[4] * scale * w)
    if len(omega) < 2:
        raise DataError(f"{path}: fewer than 2 finite-frequency heave (3,3) lines")
    order = np.argsort(omega)
    return (np.asarray(omega)[order], np.asarray(a)[order], np.asarray(b)[order], a_inf)


def read_wamit_3(path, *, rho_kg_m3: float, g_m_s2: float, length_scale_m: float,
                 wave_direction_deg: float = 0.0, period_column: str = "period"):
    """Heave excitation force per metre of amplitude (exp(+iωt)) from a WAMIT ``.3`` file.

    Returns
    -------
    omega_rad_s : ndarray, excitation_N_per_m : complex ndarray (sorted by ω)
    """
    path = Path(path)
    scale = rho_kg_m3 * g_m_s2 * length_scale_m ** 2
    omega, force = [], []
    for row in _rows(path, 7):
        if int(row[2]) != HEAVE_INDEX or not math.isclose(row[1], wave_direction_deg,
                                                          abs_tol=1e-6):
            continue
        if row[0] <= 0:
            continue
        omega.append(_omega_of(row[0], period_column))
        force.append(complex(row[5], row[6]) * scale)
    if len(omega) < 2:
        raise DataError(f"{path}: fewer than 2 heave lines for wave direction "
                        f"{wave_direction_deg:g} deg")
    order = np.argsort(omega)
    return np.asarray(omega)[order], np.asarray(force)[order]


def read_wamit_hst(path, *, rho_kg_m3: float, g_m_s2: float, length_scale_m: float) -> float:
    """Heave hydrostatic stiffness C₃₃ in N/m from a WAMIT ``.hst`` file."""
    path = Path(path)
    for row in _rows(path, 3):
        if int(row[0]) == HEAVE_INDEX and int(row[1]) == HEAVE_INDEX:
            return row[2] * rho_kg_m3 * g_m_s2 * length_scale_m ** 2
    raise DataError(f"{path}: no heave-heave (3 3) line")


def import_wamit(stem: str | os.PathLike, *, mass_kg: float, radius_m: float = math.nan,
                 draught_m: float = math.nan, rho_kg_m3: float = RHO_SEAWATER_KG_M3,
                 g_m_s2: float = GRAVITY_M_S2, length_scale_m: float = 1.0,
                 water_depth_m: float = math.inf, period_column: str = "period",
                 added_mass_inf_kg: float | None = None, wave_direction_deg: float = 0.0,
                 rel_tol_grid: float = 1e-5) -> HydroDatabase:
    """Build a :class:`HydroDatabase` from ``<stem>.1``, ``<stem>.3`` and ``<stem>.hst``.

    Parameters
    ----------
    stem : path
        Path without extension of the WAMIT outputs.
    mass_kg : float
        Body mass (WAMIT's ``.1/.3/.hst`` do not hold it), kg.
    radius_m, draught_m : float, optional
        Geometry, kept as metadata.
    rho_kg_m3, g_m_s2, length_scale_m : float
        ρ, g and WAMIT's ULEN used to undo the non-dimensionalisation.
    water_depth_m : float, optional
        Depth of the run (inf: deep water).
    period_column : {"period", "omega"}
        What the first column holds.
    added_mass_inf_kg : float, optional
        A∞ when the ``.1`` file has no PER = 0 line.
    wave_direction_deg : float, optional
        Heading (BETA, degrees) taken from the ``.3`` file.
    rel_tol_grid : float
        Tolerance for matching the ``.1`` and ``.3`` frequency grids (relative).

    Raises
    ------
    DataError
        Missing files, unreadable lines, grids that do not match, no A∞.
    """
    if period_column not in ("period", "omega"):
        raise ParameterError(f"period_column must be 'period' or 'omega', got {period_column!r}")
    for name, value in (("rho_kg_m3", rho_kg_m3), ("g_m_s2", g_m_s2),
                        ("length_scale_m", length_scale_m), ("mass_kg", mass_kg)):
        if not (math.isfinite(value) and value > 0):
            raise ParameterError(f"{name} must be a positive finite number, got {value!r}")
    stem = Path(stem)
    p1, p3, phst = (stem.with_name(stem.name + ext) for ext in (".1", ".3", ".hst"))
    omega, a, b, a_inf = read_wamit_1(p1, rho_kg_m3=rho_kg_m3, length_scale_m=length_scale_m,
                                      period_column=period_column)
    omega3, force = read_wamit_3(p3, rho_kg_m3=rho_kg_m3, g_m_s2=g_m_s2,
                                 length_scale_m=length_scale_m, period_column=period_column,
                                 wave_direction_deg=wave_direction_deg)
    if omega3.shape != omega.shape or not np.allclose(omega3, omega, rtol=rel_tol_grid, atol=0):
        raise DataError(f"{p3}: frequency grid ({omega3.size} values) differs from {p1} "
                        f"({omega.size} values)")
    stiffness = read_wamit_hst(phst, rho_kg_m3=rho_kg_m3, g_m_s2=g_m_s2,
                               length_scale_m=length_scale_m)
    if a_inf is None:
        if added_mass_inf_kg is None:
            raise DataError(f"{p1}: no infinite-frequency (PER = 0) line; pass added_mass_inf_kg")
        a_inf = added_mass_inf_kg
    return HydroDatabase.from_arrays(
        omega, a, b, force, a_inf, mass_kg, stiffness, radius_m, draught_m,
        rho_kg_m3=rho_kg_m3, g_m_s2=g_m_s2, water_depth_m=water_depth_m,
        attrs={"generator": "wectune WAMIT import", "wamit_stem": str(stem),
               "wamit_length_scale_m": length_scale_m},
        source=str(stem))
