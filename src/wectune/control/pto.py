"""PTO laws: passive and reactive gains tuned to an estimated wave frequency.

Sign convention (README, "Physics and conventions"): the PTO force on the body is

* passive control (PC): ``fp = −Bp(t) ẋ`` with
  ``Bp = sqrt(B(ω̂)² + (ω̂ (m + A(ω̂)) − S/ω̂)²)``, ``Sp = 0``;
* reactive control (RC): ``fp = −Bp(t) ẋ − Sp(t) x`` with ``Bp = B(ω̂)`` and
  ``Sp = ω̂² (m + A(ω̂)) − S``.

A(ω̂) and B(ω̂) are interpolated linearly on the database's grid. Before that, ω̂ is made safe:
values outside the grid are clamped to its ends, non-finite values are replaced by the last
finite estimate (causal hold; before the first finite estimate, by the body's natural frequency,
where both laws reduce to their mildest setting). Every replaced or clamped value is counted in
:attr:`PTOSchedule.n_clamped`, so nothing is silently wrong and no NaN reaches the simulator.
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from wectune.errors import ParameterError

#: The PTO laws :func:`pto_gains` knows.
CONTROLLERS = ("passive", "reactive")

#: Names of the constant-frequency tunings of a record's spectrum (``const:wp`` etc.).
CONSTANT_TUNINGS = {"wp": "omega_p", "we": "omega_e", "w1": "omega_1"}


@dataclass(frozen=True)
class PTOSchedule:
    """PTO gains as a function of time (or a single setting).

    Attributes
    ----------
    controller : str
        ``"passive"``, ``"reactive"`` or ``"custom"``.
    damping_N_s_per_m : ndarray
        Bp, N s/m, shaped like the frequency input.
    stiffness_N_per_m : ndarray
        Sp, N/m (zero for passive control).
    omega_used_rad_s : ndarray
        The frequency the gains were computed at, after clamping (rad/s); NaN for custom gains.
    n_clamped : int
        Number of ω̂ values outside the database grid or non-finite.
    n_nonfinite : int
        How many of those were non-finite.
    """

    controller: str
    damping_N_s_per_m: np.ndarray
    stiffness_N_per_m: np.ndarray
    omega_used_rad_s: np.ndarray
    n_clamped: int = 0
    n_nonfinite: int = 0

    @classmethod
    def custom(cls, damping_N_s_per_m, stiffness_N_per_m=0.0) -> "PTOSchedule":
        """Gains given directly (e.g. a sweep of constant Bp), not derived from a frequency.

        Raises
        ------
        ParameterError
            If a gain is non-finite.
        """
        bp = np.asarray(damping_N_s_per_m, dtype=float)
        sp = np.broadcast_to(np.asarray(stiffness_N_per_m, dtype=float), bp.shape).copy()
        for name, val in (("damping_N_s_per_m", bp), ("stiffness_N_per_m", sp)):
            if not np.all(np.isfinite(val)):
                raise ParameterError(f"PTO schedule: {name} must be finite")
        return cls("custom", bp, sp, np.full(bp.shape, np.nan))


def _check_controller(controller: str) -> str:
    if controller not in CONTROLLERS:
        raise ParameterError(f"controller {controller!r} is not one of {', '.join(CONTROLLERS)}")
    return controller


@dataclass(frozen=True)
class _Tables:
    """What the PTO laws read from a database, read once per database object.

    ``A`` and ``B`` are the database's own values at its grid nodes, so interpolating them
    linearly inside the grid gives exactly what the database's interpolation gives there.
    """

    grid: np.ndarray
    added_mass_kg: np.ndarray
    damping_N_s_per_m: np.ndarray
    mass_kg: float
    stiffness_N_per_m: float
    lo: float
    hi: float


#: Per-database tables; weak keys, so a database that is dropped is not kept alive.
_TABLES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _tables(db) -> _Tables:
    try:
        return _TABLES[db]
    except (KeyError, TypeError):
        pass
    grid = np.asarray(db.omega_rad_s, dtype=float)
    positive = grid[grid > 0]
    if positive.size == 0:
        raise ParameterError(f"{db.source}: the frequency grid has no positive value")
    t = _Tables(grid, np.asarray(db.added_mass_kg(grid), dtype=float),
                np.asarray(db.radiation_damping_N_s_per_m(grid), dtype=float),
                float(db.mass_kg), float(db.hydrostatic_stiffness_N_per_m),
                float(positive[0]), float(grid[-1]))
    try:
        _TABLES[db] = t
    except TypeError:
        pass  # an object that cannot be weakly referenced is simply read every time
    return t


def _grid_bounds(db) -> tuple[float, float]:
    """Lowest positive and highest grid frequency (S/ω needs ω > 0), rad/s."""
    t = _tables(db)
    return t.lo, t.hi


def safe_omega(omega_hat_rad_s, db) -> tuple[np.ndarray, int, int]:
    """Clamp ω̂ to the database grid and replace non-finite values (causally).

    Parameters
    ----------
    omega_hat_rad_s : float or array_like
        Estimated frequency, rad/s.
    db : HydroDatabase
        Provides the grid and, for a leading non-finite run, the natural frequency.

    Returns
    -------
    omega : ndarray
        Safe frequencies, rad/s, same shape as the input.
    n_clamped : int
        Values outside the grid or non-finite.
    n_nonfinite : int
        Non-finite values among them.
    """
    w = np.array(omega_hat_rad_s, dtype=float, ndmin=1)
    shape = np.shape(omega_hat_rad_s)
    lo, hi = _grid_bounds(db)
    n_nonfinite = int(np.count_nonzero(~np.isfinite(w)))
    n_out = int(np.count_nonzero(np.isfinite(w) & ((w < lo) | (w > hi))))
    # ±inf clamp to the grid's ends like any other out-of-range value; NaN is held below.
    w = np.where(np.isposinf(w), hi, np.where(np.isneginf(w), lo, w))
    w = np.clip(w, lo, hi)
    nan = np.isnan(w)
    if nan.any():
        # Hold the last finite estimate (causal); before any, the natural frequency.
        idx = np.where(~nan, np.arange(w.size), -1)
        np.maximum.accumulate(idx, out=idx)
        fill = float(np.clip(db.natural_frequency_rad_s(), lo, hi))
        w = np.where(idx >= 0, w[np.maximum(idx, 0)], fill)
    return w.reshape(shape), n_out + n_nonfinite, n_nonfinite


def gains_at(controller: str, omega_rad_s: np.ndarray, db) -> tuple[np.ndarray, np.ndarray]:
    """Bp (N s/m) and Sp (N/m) of a PTO law at frequencies already inside the grid."""
    w = np.asarray(omega_rad_s, dtype=float)
    t = _tables(db)
    m = t.mass_kg
    S = t.stiffness_N_per_m
    if w.size and np.isfinite(w).all() and w.min() >= t.grid[0] and w.max() <= t.grid[-1]:
        # Inside the grid the database interpolates its node values linearly: do it directly.
        A = np.interp(w, t.grid, t.added_mass_kg)
        B = np.interp(w, t.grid, t.damping_N_s_per_m)
    else:
        A = np.asarray(db.added_mass_kg(w), dtype=float)
        B = np.asarray(db.radiation_damping_N_s_per_m(w), dtype=float)
    if _check_controller(controller) == "passive":
        reactance = w * (m + A) - S / w
        return np.hypot(B, reactance), np.zeros_like(w)
    return B.copy(), w * w * (m + A) - S


def pto_gains(controller: str, omega_hat_rad_s, db) -> PTOSchedule:
    """PTO gains tuned to the estimated frequency ω̂ (a series or a constant).

    Parameters
    ----------
    controller : {"passive", "reactive"}
        PTO law (see the module docstring for the formulas).
    omega_hat_rad_s : float or array_like
        Estimated wave frequency, rad/s. Out-of-grid values are clamped, non-finite values held
        from the last finite one; both are counted.
    db : HydroDatabase
        Hydrodynamic database (A(ω), B(ω), m, S).

    Returns
    -------
    PTOSchedule
        Gains shaped like ``omega_hat_rad_s``.

    Raises
    ------
    ParameterError
        Unknown controller.
    """
    _check_controller(controller)
    w, n_clamped, n_nonfinite = safe_omega(omega_hat_rad_s, db)
    bp, sp = gains_at(controller, w, db)
    return PTOSchedule(controller, bp, sp, w, n_clamped, n_nonfinite)


def constant_tuning_frequency(name: str, stats: dict) -> float:
    """Frequency of a constant tuning: ``wp``, ``we``, ``w1`` of a record, or a number.

    Parameters
    ----------
    name : str
        ``"wp"``, ``"we"``, ``"w1"`` (keys ``omega_p``, ``omega_e``, ``omega_1`` of ``stats``)
        or a positive frequency in rad/s written as a number.
    stats : dict
        Output of :func:`wectune.waves.sea_state_statistics` (may be empty for a number).

    Returns
    -------
    float
        Tuning frequency, rad/s.

    Raises
    ------
    ParameterError
        Unknown name, or a number that is not a positive finite frequency.
    """
    if name in CONSTANT_TUNINGS:
        return float(stats[CONSTANT_TUNINGS[name]])
    try:
        value = float(name)
    except ValueError:
        raise ParameterError(f"constant tuning {name!r} is not wp, we, w1 or a frequency in "
                             "rad/s") from None
    if not (np.isfinite(value) and value > 0):
        raise ParameterError(f"constant tuning frequency {name!r} must be positive and finite "
                             "(rad/s)")
    return value
