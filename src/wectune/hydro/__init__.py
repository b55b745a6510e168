"""Hydrodynamics: BEM with Capytaine, the database (I/O, validation, interpolation), radiation
and excitation kernels, the radiation state-space model and WAMIT import.

Capytaine is imported only by :mod:`wectune.hydro.bem`, and the kernels and the state-space
(scipy.linalg) on first use, so loading a database stays fast.
"""
import importlib

from wectune.hydro.database import (HydroDatabase, OutOfGridWarning, load_database,
                                    shipped_database_path)

_LAZY = {"radiation_kernel": "kernels", "excitation_kernel": "kernels",
         "RadiationStateSpace": "statespace", "radiation_state_space": "statespace"}

__all__ = [
    "HydroDatabase", "OutOfGridWarning", "load_database", "shipped_database_path",
    "radiation_kernel", "excitation_kernel", "RadiationStateSpace", "radiation_state_space",
]


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(f"wectune.hydro.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'wectune.hydro' has no attribute {name!r}")
