"""The settings of a constrained-optimum computation, validated once.

:class:`BoundConfig` holds everything that defines a bound apart from the excitation force and
the body: the PTO force and stroke limits, the frequency band of the PTO force, the
discretisation (collocation density, window) and the solver's tolerances and limits. It is
frozen, so a configuration can key a cache or be recorded as provenance
(:meth:`BoundConfig.as_attrs`), and every field is checked when it is made: a bad value raises
:class:`wectune.errors.ParameterError` naming the field.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from wectune.errors import ParameterError

#: Band of the PTO force by default: ``None`` for either edge means the edge of the database's
#: frequency grid (0.02-4.0 rad/s for the shipped one), the widest band on which the body's
#: coefficients are computed rather than extrapolated. Without limits the optimum
#: Σ|Fe|²/(8B) is then dominated by the lowest bins, where B(ω) → 0; with a force limit the
#: bound changes by well under 1 % when the lower edge moves (docs/physics.md).
DEFAULT_OMEGA_MIN_RAD_S = None
DEFAULT_OMEGA_MAX_RAD_S = None

#: Collocation points per sample of the excitation force by default.
DEFAULT_COLLOCATION_PER_SAMPLE = 4


def _positive_or_none(name: str, value) -> float | None:
    if value is None:
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"BoundConfig.{name} must be a number or None, got {value!r}") \
            from None
    if not (math.isfinite(v) and v > 0):
        raise ParameterError(f"BoundConfig.{name} must be positive and finite (or None), "
                             f"got {value!r}")
    return v


def _int_at_least(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ParameterError(f"BoundConfig.{name} must be an integer >= {minimum}, "
                             f"got {value!r}")
    return int(value)


def _fraction(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"BoundConfig.{name} must be a number, got {value!r}") from None
    if not (math.isfinite(v) and 0 < v < 1):
        raise ParameterError(f"BoundConfig.{name} must lie in (0, 1), got {value!r}")
    return v


@dataclass(frozen=True)
class BoundConfig:
    """What defines a constrained optimum, besides the excitation force and the body.

    Attributes
    ----------
    fmax_N : float or None
        Limit of the PTO force, |fp(t)| ≤ fmax_N, N. ``None``: no force limit.
    xmax_m : float or None
        Limit of the heave excursion, |x(t)| ≤ xmax_m, m. ``None``: no stroke limit.
    omega_min_rad_s, omega_max_rad_s : float or None
        Requested band of the PTO force, rad/s; ``None``: the edge of the database's
        frequency grid. The band used is the FFT bins of the window inside it, inside the
        database's grid and strictly below the window's Nyquist frequency, with B(ω) > 0;
        its actual edges are reported.
    collocation_per_sample : int
        Collocation points (where the limits are imposed) per sample of the excitation
        force; the collocation grid is uniform, with the smallest FFT-friendly number of
        points at least ``collocation_per_sample`` × the window's samples.
    check_oversample : int
        The limits are checked between collocation points on a grid this many times finer
        (the worst violation is reported).
    window_s : float or None
        ``None``: the whole force is one period. Otherwise the force is cut into consecutive
        windows of this length (the shortest samples that fit; a remainder shorter than a
        window is left out and the covered duration reported), each solved as one period.
    gap_tol : float
        Relative duality gap at which the solver stops, (D − P) / D.
    residual_tol : float
        Largest constraint violation at the collocation points at which the solver stops,
        as a fraction of the limit.
    max_iterations : int
        Iteration limit of the solver per window (status ``"max_iterations"`` beyond it).
    time_limit_s : float or None
        Wall-time limit per window, s (status ``"time_limit"`` beyond it); ``None``: none.
        A time limit makes the outcome depend on the machine's speed; without one the
        result is deterministic.

    Raises
    ------
    ParameterError
        A field out of its range, naming the field.
    """

    fmax_N: float | None = None
    xmax_m: float | None = None
    omega_min_rad_s: float | None = DEFAULT_OMEGA_MIN_RAD_S
    omega_max_rad_s: float | None = DEFAULT_OMEGA_MAX_RAD_S
    collocation_per_sample: int = DEFAULT_COLLOCATION_PER_SAMPLE
    check_oversample: int = 8
    window_s: float | None = None
    gap_tol: float = 1e-4
    residual_tol: float = 1e-3
    max_iterations: int = 20000
    time_limit_s: float | None = None

    def __post_init__(self) -> None:
        set_ = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        set_("fmax_N", _positive_or_none("fmax_N", self.fmax_N))
        set_("xmax_m", _positive_or_none("xmax_m", self.xmax_m))
        set_("window_s", _positive_or_none("window_s", self.window_s))
        set_("time_limit_s", _positive_or_none("time_limit_s", self.time_limit_s))
        for name in ("omega_min_rad_s", "omega_max_rad_s"):
            set_(name, _positive_or_none(name, getattr(self, name)))
        if (self.omega_min_rad_s is not None and self.omega_max_rad_s is not None
                and not self.omega_min_rad_s < self.omega_max_rad_s):
            raise ParameterError(
                f"BoundConfig.omega_min_rad_s ({self.omega_min_rad_s!r}) must be below "
                f"omega_max_rad_s ({self.omega_max_rad_s!r})")
        _int_at_least("collocation_per_sample", self.collocation_per_sample, 1)
        _int_at_least("check_oversample", self.check_oversample, 2)
        _int_at_least("max_iterations", self.max_iterations, 1)
        set_("gap_tol", _fraction("gap_tol", self.gap_tol))
        set_("residual_tol", _fraction("residual_tol", self.residual_tol))

    @property
    def constraint_set(self) -> str:
        """``"none"``, ``"force"``, ``"stroke"`` or ``"force+stroke"``."""
        if self.fmax_N is None:
            return "none" if self.xmax_m is None else "stroke"
        return "force" if self.xmax_m is None else "force+stroke"

    def replace(self, **changes) -> "BoundConfig":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def as_attrs(self) -> dict:
        """The fields as netCDF-safe attributes (``None`` written as ``"none"``)."""
        return {f"config_{k}": ("none" if v is None else v)
                for k, v in dataclasses.asdict(self).items()}


#: How each PTO law's force limit maps onto the bound it is compared with. Passive control
#: saturates its one force term at ±Fmax, so its force never exceeds Fmax. Reactive control,
#: as in the reference study, saturates each of its two terms (damping and spring) at ±Fmax,
#: so its total force can reach 2 Fmax: a bound at Fmax would not bound it. The constraint-
#: aware laws and the smooth saturations (:data:`wectune.control.CONSTRAINED_CONTROLLERS`)
#: limit the total force to Fmax.
CONTROLLER_FORCE_FACTOR = {"passive": 1.0, "reactive": 2.0, "passive-opt": 1.0,
                           "reactive-opt": 1.0, "reactive-total": 1.0, "reactive-soft": 1.0}


def comparison_fmax_N(controller: str, fmax_N: float | None) -> float | None:
    """The force limit of the bound a controller with limit ``fmax_N`` is compared with.

    Parameters
    ----------
    controller : {"passive", "reactive"}
        The PTO law (:mod:`wectune.control`).
    fmax_N : float or None
        The controller's saturation, N: of the force (passive) or of each term (reactive).
        ``None``: unsaturated.

    Returns
    -------
    float or None
        ``fmax_N`` for passive control, ``2 fmax_N`` for reactive control (its total force
        can reach the sum of its two saturated terms); ``None`` for ``None``.

    Raises
    ------
    ParameterError
        An unknown controller or a limit that is not positive.
    """
    law = str(controller).partition(":")[0]  # a law's parameters do not change its limit
    if law not in CONTROLLER_FORCE_FACTOR:
        raise ParameterError(f"controller {controller!r} is not one of "
                             f"{', '.join(CONTROLLER_FORCE_FACTOR)}")
    f = _positive_or_none("fmax_N", fmax_N)
    return None if f is None else CONTROLLER_FORCE_FACTOR[law] * f


def config_for_controller(controller: str, fmax_N: float | None,
                          base: BoundConfig | None = None) -> BoundConfig:
    """``base`` (default :class:`BoundConfig`) with the force limit a controller is compared
    with (:func:`comparison_fmax_N`); the stroke limit and discretisation are kept."""
    base = BoundConfig() if base is None else base
    return base.replace(fmax_N=comparison_fmax_N(controller, fmax_N))
