"""PTO laws: passive and reactive gains tuned to an estimated wave frequency.

Sign convention (README, "Physics and conventions"): the PTO force on the body is

* passive control (PC): ``fp = −Bp(t) ẋ`` with
  ``Bp = sqrt(B(ω̂)² + (ω̂ (m + A(ω̂)) − S/ω̂)²)``, ``Sp = 0``;
* reactive control (RC): ``fp = −Bp(t) ẋ − Sp(t) x`` with ``Bp = B(ω̂)`` and
  ``Sp = ω̂² (m + A(ω̂)) − S``.

Constraint-aware laws (docs/physics.md, "Constraint-aware tuning"), each a controller name:

* ``reactive-opt``: at each update, the Bp, Sp that maximise the power absorbed from a
  monochromatic wave at ω̂ of the estimated excitation amplitude F̂, subject to the PTO force
  amplitude ≤ Fmax and the excursion amplitude ≤ Xmax (closed form: the projection of the
  unconstrained optimum onto two discs, :mod:`wectune.control._laws`); the total force is
  clipped to ±Fmax in the simulation as a backstop (irregular seas exceed the design wave);
* ``passive-opt``: the same for a damper alone (Sp = 0): |Zi| clipped to what the limits
  allow; force clipped to ±Fmax;
* ``reactive-total``: the paper's RC gains, the *total* force clipped to ±Fmax with both
  terms scaled together (instead of each term clipped on its own);
* ``reactive-soft``: the paper's RC gains with a soft limiter of the total force,
  ``fp = Fmax tanh(f/Fmax)``, both terms scaled together.

For all four ``fmax_N`` limits the total PTO force, |fp| ≤ Fmax (the paper's RC lets each term
reach Fmax, so its total reaches 2 Fmax). Without limits (``fmax_N=None``, ``xmax_m=inf``)
``reactive-opt`` is the paper's RC and ``passive-opt`` its PC, bit for bit.

A(ω̂) and B(ω̂) are interpolated linearly on the database's grid. Before that, ω̂ is made safe:
values outside the grid are clamped to its ends, non-finite values are replaced by the last
finite estimate (causal hold; before the first finite estimate, by the body's natural frequency,
where both laws reduce to their mildest setting). Every replaced or clamped value is counted in
:attr:`PTOSchedule.n_clamped`, so nothing is silently wrong and no NaN reaches the simulator.
"""
from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np

from wectune.errors import ParameterError

#: The paper's PTO laws (the default controllers of a study).
CONTROLLERS = ("passive", "reactive")

#: The constraint-aware laws and the smooth saturations (module docstring).
CONSTRAINED_CONTROLLERS = ("passive-opt", "reactive-opt", "reactive-total", "reactive-soft")

#: Every controller name :func:`pto_gains` knows.
ALL_CONTROLLERS = CONTROLLERS + CONSTRAINED_CONTROLLERS

#: Controllers whose gains depend on the estimated excitation amplitude and the limits.
AMPLITUDE_CONTROLLERS = ("passive-opt", "reactive-opt")

#: How each controller's force is limited in the simulation (:mod:`wectune.sim._kernel`):
#: ``per-term`` each term clipped to ±Fmax (PC: the force), ``total`` the total force clipped
#: with both terms scaled together, ``soft`` Fmax tanh(f / Fmax) on the total.
SATURATION = {"passive": "per-term", "reactive": "per-term", "passive-opt": "total",
              "reactive-opt": "total", "reactive-total": "total", "reactive-soft": "soft"}

#: Saturation names -> the simulator kernel's mode codes.
SATURATION_CODES = {"per-term": 0, "total": 1, "soft": 2}

#: The paper's law each controller starts from (its gains without limits).
BASE_LAW = {"passive": "passive", "reactive": "reactive", "passive-opt": "passive",
            "reactive-opt": "reactive", "reactive-total": "reactive",
            "reactive-soft": "reactive"}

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
    saturation : str
        How the simulator limits the force (``per-term``, ``total``, ``soft``; see
        :data:`SATURATION`).
    n_binding : int
        Updates at which a limit changed the gains of a constraint-aware law (0 otherwise).
    """

    controller: str
    damping_N_s_per_m: np.ndarray
    stiffness_N_per_m: np.ndarray
    omega_used_rad_s: np.ndarray
    n_clamped: int = 0
    n_nonfinite: int = 0
    saturation: str = "per-term"
    n_binding: int = 0

    def __post_init__(self) -> None:
        if self.saturation not in SATURATION_CODES:
            raise ParameterError(f"PTO schedule: saturation must be one of "
                                 f"{', '.join(SATURATION_CODES)}, got {self.saturation!r}")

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


#: Parameters a controller name may carry (``reactive-opt:amplitude_scale=0.7``): name ->
#: the controllers that take it.
CONTROLLER_PARAMETERS = {"amplitude_scale": AMPLITUDE_CONTROLLERS}


def split_controller(controller: str) -> tuple[str, dict]:
    """The law and the parameters of a controller name (``law`` or ``law:key=value,...``).

    ``amplitude_scale`` (constraint-aware laws, default 1): the laws design for a wave of
    ``amplitude_scale`` × the estimated amplitude (below 1: less conservative, the force clip
    acting more often; above 1: more margin on the stroke).

    Raises
    ------
    ParameterError
        Unknown law or parameter, a parameter the law does not take, a bad value.
    """
    text = str(controller)
    base, sep, rest = text.partition(":")
    if base not in ALL_CONTROLLERS:
        raise ParameterError(f"controller {base!r} is not one of {', '.join(ALL_CONTROLLERS)}")
    params: dict = {}
    if sep:
        for item in rest.split(","):
            key, eq, value = item.partition("=")
            key = key.strip()
            if not eq or key not in CONTROLLER_PARAMETERS:
                raise ParameterError(f"controller {text!r}: {item!r} is not key=value with key "
                                     f"one of {', '.join(CONTROLLER_PARAMETERS)}")
            if base not in CONTROLLER_PARAMETERS[key]:
                raise ParameterError(f"controller {text!r}: {base} takes no {key} (only "
                                     f"{', '.join(CONTROLLER_PARAMETERS[key])} do)")
            try:
                v = float(value)
            except ValueError:
                v = math.nan
            if not (math.isfinite(v) and v > 0):
                raise ParameterError(f"controller {text!r}: {key} must be a positive number, "
                                     f"got {value!r}")
            params[key] = v
    return base, params


def canonical_controller(controller: str) -> str:
    """The controller name as stored: the law, with its parameters that differ from the
    defaults in a fixed order (``reactive-opt:amplitude_scale=0.7``)."""
    base, params = split_controller(controller)
    parts = [f"{k}={params[k]!r}" for k in CONTROLLER_PARAMETERS
             if k in params and params[k] != 1.0]
    return base + (":" + ",".join(parts) if parts else "")


def _check_controller(controller: str) -> str:
    split_controller(controller)
    return controller


def base_law(controller: str) -> str:
    """The law of a controller name without its parameters (``reactive-opt``)."""
    return split_controller(controller)[0]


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
    if BASE_LAW[base_law(controller)] == "passive":
        reactance = w * (m + A) - S / w
        return np.hypot(B, reactance), np.zeros_like(w)
    return B.copy(), w * w * (m + A) - S


def _impedance_parts(w: np.ndarray, db) -> tuple[np.ndarray, np.ndarray]:
    """B(ω) and the intrinsic reactance ω(m + A) − S/ω at ω inside the grid (N s/m)."""
    t = _tables(db)
    A = np.interp(w, t.grid, t.added_mass_kg)
    B = np.interp(w, t.grid, t.damping_N_s_per_m)
    return B, w * (t.mass_kg + A) - t.stiffness_N_per_m / w


def _amplitude(amplitude_N, shape, what: str = "amplitude_N") -> np.ndarray:
    """The excitation amplitude per update, N: |value|, non-finite values held from the last
    finite one (0 before any)."""
    a = np.abs(np.array(amplitude_N, dtype=float, ndmin=1)).reshape(-1)
    n = int(np.prod(shape)) if len(shape) else 1
    if a.size == 1:
        a = np.full(n, float(a[0]))
    if a.size != n:
        raise ParameterError(f"{what}: {a.size} values, expected 1 or {n} (one per "
                             "frequency estimate)")
    bad = ~np.isfinite(a)
    if bad.any():
        idx = np.where(~bad, np.arange(a.size), -1)
        np.maximum.accumulate(idx, out=idx)
        a = np.where(idx >= 0, a[np.maximum(idx, 0)], 0.0)
    return a


def design_limits(db, fmax_N: float | None, xmax_m: float | None) -> tuple[float, float]:
    """(Fmax, Xmax) of a constraint-aware law: ``inf`` for no force limit; Xmax the given one,
    else the body's draught (``inf`` if unknown or ``xmax_m=inf``).

    Raises
    ------
    ParameterError
        A limit that is not positive.
    """
    fmax = math.inf if fmax_N is None else float(fmax_N)
    if not (fmax > 0) or math.isnan(fmax):
        raise ParameterError(f"fmax_N must be positive (or None for none), got {fmax_N!r}")
    if xmax_m is None:
        xmax = float(getattr(db, "draught_m", math.nan))
        xmax = math.inf if not (xmax > 0) else xmax
    else:
        xmax = float(xmax_m)
        if not (xmax > 0) or math.isnan(xmax):
            raise ParameterError(f"xmax_m must be positive (or inf for none), got {xmax_m!r}")
    return fmax, xmax


def pto_gains(controller: str, omega_hat_rad_s, db, *, amplitude_N=None,
              fmax_N: float | None = None, xmax_m: float | None = None) -> PTOSchedule:
    """PTO gains tuned to the estimated frequency ω̂ (a series or a constant).

    Parameters
    ----------
    controller : str
        PTO law, one of :data:`ALL_CONTROLLERS` (see the module docstring for the formulas),
        with its parameters for the constraint-aware laws (:func:`split_controller`:
        ``reactive-opt:amplitude_scale=0.7``).
    omega_hat_rad_s : float or array_like
        Estimated wave frequency, rad/s. Out-of-grid values are clamped, non-finite values held
        from the last finite one; both are counted.
    db : HydroDatabase
        Hydrodynamic database (A(ω), B(ω), m, S).
    amplitude_N : float or array_like, optional
        Estimated excitation force amplitude, N, one per ω̂ (or one for all); needed by the
        constraint-aware laws (:data:`AMPLITUDE_CONTROLLERS`), ignored by the others.
    fmax_N : float or None
        The force limit the constraint-aware laws design for, N (None: none). The simulator's
        ``fmax_N`` must be the same (the schedule does not saturate anything itself).
    xmax_m : float or None
        Their excursion limit, m; None: the body's draught; ``inf``: none.

    Returns
    -------
    PTOSchedule
        Gains shaped like ``omega_hat_rad_s``, with the controller's saturation mode.

    Raises
    ------
    ParameterError
        Unknown controller; a constraint-aware law without an amplitude; bad limits.
    """
    law, law_params = split_controller(controller)
    w, n_clamped, n_nonfinite = safe_omega(omega_hat_rad_s, db)
    bp, sp = gains_at(law, w, db)
    n_binding = 0
    if law in AMPLITUDE_CONTROLLERS:
        if amplitude_N is None:
            raise ParameterError(f"controller {controller!r} needs the estimated excitation "
                                 "amplitude (amplitude_N): the estimator gives none")
        from wectune.control import _laws

        fmax, xmax = design_limits(db, fmax_N, xmax_m)
        shape = np.shape(w)
        wf = np.ascontiguousarray(w, dtype=float).reshape(-1)
        amp = _amplitude(amplitude_N, shape) * law_params.get("amplitude_scale", 1.0)
        b, reactance = _impedance_parts(wf, db)
        binding = np.zeros(wf.size, dtype=np.int64)
        bp_out = np.empty(wf.size)
        if law == "reactive-opt":
            sp_out = np.empty(wf.size)
            _laws.reactive_optimum_many(wf, b, reactance,
                                        np.ascontiguousarray(sp, dtype=float).reshape(-1), amp,
                                        fmax, xmax, bp_out, sp_out, binding)
            sp = sp_out.reshape(shape)
        else:
            _laws.passive_optimum_many(wf, b, reactance,
                                       np.ascontiguousarray(bp, dtype=float).reshape(-1), amp,
                                       fmax, xmax, bp_out, binding)
        bp = bp_out.reshape(shape)
        n_binding = int(np.count_nonzero(binding))
    return PTOSchedule(controller, bp, sp, w, n_clamped, n_nonfinite, SATURATION[law],
                       n_binding)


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
