"""Mesh-convergence study of the BEM database: A and B on successively finer meshes."""
from __future__ import annotations

import dataclasses
from typing import Sequence

import numpy as np

from wectune.hydro.bem import CylinderSpec, compute_database


def mesh_convergence(spec: CylinderSpec, panel_sizes_m: Sequence[float],
                     omega_rad_s: Sequence[float], *, n_threads: int | None = None) -> dict:
    """Solve on each panel size and compare every mesh with the finest one.

    Parameters
    ----------
    spec : CylinderSpec
        Body and solver settings (its ``panel_size_m`` is replaced by each of ``panel_sizes_m``).
    panel_sizes_m : sequence of float
        Panel sizes, m; the smallest is the reference.
    omega_rad_s : array
        Frequencies of the comparison, rad/s.

    Returns
    -------
    dict
        ``panel_size_m`` → dict with ``max_rel_diff_added_mass``,
        ``max_rel_diff_radiation_damping`` (relative to the reference's max |·| over the band, so
        that near-zero B at high ω does not dominate), ``max_rel_diff_excitation``,
        ``natural_frequency_rad_s``, ``hydrostatic_stiffness_N_per_m`` and ``n_hull_panels``.
    """
    sizes = sorted(float(h) for h in panel_sizes_m)
    omega = np.asarray(omega_rad_s, dtype=float)
    dbs = {h: compute_database(dataclasses.replace(spec, panel_size_m=h), omega,
                               n_threads=n_threads) for h in sizes}
    ref = dbs[sizes[0]]
    a_ref, b_ref = ref.added_mass_kg(omega), ref.radiation_damping_N_s_per_m(omega)
    he_ref = ref.excitation_N_per_m(omega)
    out = {}
    for h in sizes:
        db = dbs[h]
        out[h] = {
            "max_rel_diff_added_mass": float(np.max(np.abs(db.added_mass_kg(omega) - a_ref)
                                                    / np.abs(a_ref))),
            "max_rel_diff_radiation_damping": float(
                np.max(np.abs(db.radiation_damping_N_s_per_m(omega) - b_ref))
                / np.max(np.abs(b_ref))),
            "max_rel_diff_excitation": float(np.max(np.abs(db.excitation_N_per_m(omega) - he_ref))
                                             / np.max(np.abs(he_ref))),
            "natural_frequency_rad_s": db.natural_frequency_rad_s(),
            "hydrostatic_stiffness_N_per_m": db.hydrostatic_stiffness_N_per_m,
            "added_mass_inf_kg": db.added_mass_inf_kg,
            "n_hull_panels": int(db.dataset.attrs["n_hull_panels"]),
        }
    return out
