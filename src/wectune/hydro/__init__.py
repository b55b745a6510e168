"""Hydrodynamics: BEM with Capytaine, the database (I/O, validation, interpolation), radiation
and excitation kernels, the radiation state-space model and WAMIT import.

Capytaine is imported only by :mod:`wectune.hydro.bem`, so loading a database stays fast.
"""
from wectune.hydro.database import (HydroDatabase, OutOfGridWarning, load_database,
                                    shipped_database_path)
from wectune.hydro.kernels import excitation_kernel, radiation_kernel
from wectune.hydro.statespace import RadiationStateSpace, radiation_state_space

__all__ = [
    "HydroDatabase", "OutOfGridWarning", "load_database", "shipped_database_path",
    "radiation_kernel", "excitation_kernel", "RadiationStateSpace", "radiation_state_space",
]
