"""Exact first-order-hold discretisation of the linear body + radiation system, cached.

Continuous model, state ``s = [x, ẋ, z]``, input ``u = fe + fp`` (N):

    ẋ = v
    (m + A∞) v̇ = u − S x − C z
    ż = A_r z + B_r v

For ``u`` linear over a step of length ``h`` (first-order hold),
``s(h) = Φ s(0) + (Ψ1 − Ψ2) u(0) + Ψ2 u(h)`` with ``Φ = e^{A h}``,
``Ψ1 = ∫₀ʰ e^{Aσ} dσ b`` and ``Ψ2 = ∫₀ʰ e^{A(h−τ)} (τ/h) dτ b``; all three come from one
matrix exponential of the block matrix ``[[A h, b h, 0], [0, 0, 1], [0, 0, 0]]``.

The matrices depend only on the database (m, A∞, S), the radiation state-space and the step,
so they are computed once per (database, state-space, dt) and kept in a small cache: a study
that simulates each record 16 times pays for one matrix exponential. They are also kept on
disk (:func:`discretise_cached`: ``.npz``, no pickle, keyed by every input and the code), so
that a new process, such as a CLI command, neither recomputes them nor imports scipy.linalg.
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from wectune.errors import ParameterError


@dataclass(frozen=True)
class DiscreteCummins:
    """The discretised linear system for one (database, state-space, dt).

    Attributes
    ----------
    phi : (n, n) ndarray
        State transition matrix.
    g0, g1 : (n,) ndarray
        FOH input vectors (per N of force) for the samples at the start and end of a step.
    c_rad : (n,) ndarray
        Row mapping the full state to the convolution term C z (N).
    dt_s : float
        Step, s.
    inertia_kg : float
        m + A∞, kg.
    stiffness_N_per_m : float
        Hydrostatic stiffness S, N/m.
    """

    phi: np.ndarray
    g0: np.ndarray
    g1: np.ndarray
    c_rad: np.ndarray
    dt_s: float
    inertia_kg: float
    stiffness_N_per_m: float


def continuous_matrices(inertia_kg: float, stiffness_N_per_m: float, rss
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """System matrix, input vector (per N) and convolution row of the Cummins state-space."""
    Ar = np.atleast_2d(np.asarray(rss.A, dtype=float))
    Br = np.asarray(rss.B, dtype=float).reshape(-1)
    Cr = np.asarray(rss.C, dtype=float).reshape(-1)
    nr = Ar.shape[0]
    if Ar.shape != (nr, nr) or Br.size != nr or Cr.size != nr:
        raise ParameterError(f"radiation state-space has inconsistent shapes A{Ar.shape}, "
                             f"B({Br.size},), C({Cr.size},)")
    n = 2 + nr
    A = np.zeros((n, n))
    A[0, 1] = 1.0
    A[1, 0] = -stiffness_N_per_m / inertia_kg
    A[1, 2:] = -Cr / inertia_kg
    A[2:, 1] = Br
    A[2:, 2:] = Ar
    b = np.zeros(n)
    b[1] = 1.0 / inertia_kg
    c_rad = np.zeros(n)
    c_rad[2:] = Cr
    return A, b, c_rad


def discretise(inertia_kg: float, stiffness_N_per_m: float, rss, dt_s: float
               ) -> DiscreteCummins:
    """Exact FOH discretisation of the Cummins state-space (see the module docstring)."""
    if not (np.isfinite(dt_s) and dt_s > 0):
        raise ParameterError(f"dt_s must be positive and finite, got {dt_s!r}")
    from scipy.linalg import expm

    A, b, c_rad = continuous_matrices(inertia_kg, stiffness_N_per_m, rss)
    n = A.shape[0]
    big = np.zeros((n + 2, n + 2))
    big[:n, :n] = A * dt_s
    big[:n, n] = b * dt_s
    big[n, n + 1] = 1.0
    E = expm(big)
    phi = np.ascontiguousarray(E[:n, :n])
    psi1 = E[:n, n].copy()
    psi2 = E[:n, n + 1].copy()
    return DiscreteCummins(phi, psi1 - psi2, psi2, c_rad, float(dt_s), float(inertia_kg),
                           float(stiffness_N_per_m))


class _IdentityCache:
    """Small LRU cache keyed by object identity; holds the objects so ids cannot be reused."""

    def __init__(self, maxsize: int = 16) -> None:
        self.maxsize = maxsize
        self._data: OrderedDict = OrderedDict()

    def get(self, objs: tuple, extra: tuple, make):
        key = tuple(id(o) for o in objs) + extra
        hit = self._data.get(key)
        if hit is not None and all(a is b for a, b in zip(hit[0], objs)):
            self._data.move_to_end(key)
            return hit[1]
        value = make()
        self._data[key] = (objs, value)
        if len(self._data) > self.maxsize:
            self._data.popitem(last=False)
        return value

    def clear(self) -> None:
        self._data.clear()


_RSS_CACHE = _IdentityCache(maxsize=8)
_DISCRETE_CACHE = _IdentityCache(maxsize=32)


def state_space_for(db, rss=None):
    """The radiation state-space of ``db`` (fitted once per database object) or ``rss``."""
    if rss is not None:
        return rss
    from wectune.hydro import radiation_state_space

    return _RSS_CACHE.get((db,), (), lambda: radiation_state_space(db))


def discretise_cached(inertia_kg: float, stiffness_N_per_m: float, rss,
                      dt_s: float) -> DiscreteCummins:
    """:func:`discretise`, its result kept by :func:`wectune.io.cached_arrays` (bit-identical),
    keyed by every input (the inertia, the stiffness, the state-space's matrices, the step) and
    this module's source."""
    from pathlib import Path

    from wectune.io import cached_arrays

    def compute() -> dict:
        sysd = discretise(inertia_kg, stiffness_N_per_m, rss, dt_s)
        return {name: getattr(sysd, name) for name in ("phi", "g0", "g1", "c_rad", "dt_s",
                                                       "inertia_kg", "stiffness_N_per_m")}

    parts = [Path(__file__).read_bytes()]
    parts += [np.float64(v).tobytes() for v in (inertia_kg, stiffness_N_per_m, dt_s)]
    parts += [np.ascontiguousarray(m, dtype=np.float64).tobytes() for m in (rss.A, rss.B, rss.C)]
    f = cached_arrays("discrete", parts, compute)
    return DiscreteCummins(f["phi"], f["g0"], f["g1"], f["c_rad"], float(f["dt_s"]),
                           float(f["inertia_kg"]), float(f["stiffness_N_per_m"]))


def discrete_system(db, rss, dt_s: float) -> DiscreteCummins:
    """Cached :func:`discretise` for a database, its radiation state-space and a step."""
    def make() -> DiscreteCummins:
        return discretise_cached(db.mass_kg + db.added_mass_inf_kg,
                                 db.hydrostatic_stiffness_N_per_m, rss, dt_s)

    return _DISCRETE_CACHE.get((db, rss), (float(dt_s),), make)


def clear_caches() -> None:
    """Forget cached state-space fits and discretisations."""
    _RSS_CACHE.clear()
    _DISCRETE_CACHE.clear()
