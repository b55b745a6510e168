"""The vocabulary of a case: which estimator, which PTO law, which force limit.

A *case* is one combination estimator × controller × constraint run on a record. Its three
parts are defined here once, and parsed here once, whether they come from the command line
(``--estimator fll --param gamma=0.2``, ``--estimator const:we``, ``--fmax 5e5``), from a study
configuration (``[[estimators]]`` tables) or from a sweep's parameter grid.

Estimator spec
    ``method`` is a tracking estimator of :mod:`wectune.estimators` (``ekf``, ``fll``,
    ``hht``) or ``constant``: the PTO tuned to one frequency of the record for the whole run,
    either a statistic of the record (``at``, one of :data:`CONSTANT_TARGETS`) or a fixed
    ``value_rad_s``. On the command line a constant tuning is written ``const:<target>`` with
    the target's name or its short form (``wp``, ``we``, ``w1``), or ``const:<rad/s>``.
Controller
    ``passive`` or ``reactive`` (the paper's, :data:`wectune.control.CONTROLLERS`), or a
    constraint-aware law or smooth saturation: ``passive-opt``, ``reactive-opt``,
    ``reactive-total``, ``reactive-soft`` (:data:`wectune.control.CONSTRAINED_CONTROLLERS`).
Constraint
    The saturation ``fmax_N`` of the PTO force (passive control) or of each of its terms
    (reactive control), N; of the total force for the constraint-aware laws; ``None`` for
    none. The constraint-aware laws design for the excursion limit ``stroke_limit_m`` too.
Information
    What the estimator is given (an attribute of the estimator spec): ``known``, the
    excitation force computed from the whole record (the reference study's setting), or
    ``observed``, the force estimated causally from the measured motion by the observer of
    the case set (:mod:`wectune.observer`), with the estimator and the PTO law in a closed loop
    (:func:`wectune.sim.closed_loop.simulate_closed_loop`). Only causal estimators
    (:data:`CAUSAL_METHODS`) can be observed.

Names are case-insensitive on input and stored in lower case.
"""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field
from typing import Any, Iterable

from wectune.constants import DEFAULT_DT_S
from wectune.control.pto import ALL_CONTROLLERS, canonical_controller
from wectune.control.pto import CONTROLLERS  # noqa: F401  (the default set; study.config uses it)
from wectune.errors import ParameterError
from wectune.estimators import ESTIMATOR_NAMES

#: The tuning that keeps one frequency of the record for the whole run.
CONSTANT_METHOD = "constant"
#: Every value ``method`` may take.
ESTIMATION_METHODS = ESTIMATOR_NAMES + (CONSTANT_METHOD,)
#: Frequencies of a record a constant tuning can use (statistics of the record, rad/s).
CONSTANT_TARGETS = ("omega_p", "omega_e", "omega_1", "force_omega_e", "force_omega_1")
#: Short names of constant targets on the command line (``const:we``).
CONSTANT_ALIASES = {"wp": "omega_p", "we": "omega_e", "w1": "omega_1",
                    "wefe": "force_omega_e", "w1fe": "force_omega_1"}
#: What an estimator can be given: the force of the whole record, or its causal estimate.
INFORMATION = ("known", "observed")
#: Estimators whose output at t uses only their input up to t (they can run observed).
CAUSAL_METHODS = ("ekf", "fll", "hht-online")
#: Finest simulation step accepted, s: three orders of magnitude below the shortest wave
#: period a buoy resolves and the body's natural period.
MIN_DT_S = 1e-3
#: Default estimates left out of the mean estimated frequency, s (the study's and the CLI's).
DEFAULT_MEAN_AFTER_S = 60.0


@dataclass(frozen=True)
class EstimatorSpec:
    """One estimator of a case.

    Attributes
    ----------
    name : str
        Label on the ``estimator`` coordinate (e.g. ``"EKF"``).
    method : str
        One of :data:`ESTIMATION_METHODS`.
    params : dict
        Keyword parameters of :func:`wectune.estimators.make_estimator` (empty: its
        defaults). None for a constant tuning.
    at : str or None
        For ``constant``: the record statistic tuned at (:data:`CONSTANT_TARGETS`), unless
        ``value_rad_s`` is given.
    value_rad_s : float or None
        For ``constant``: a fixed frequency, rad/s.
    information : str
        ``"known"`` or ``"observed"`` (see the module docstring).
    """

    name: str
    method: str
    params: dict = field(default_factory=dict)
    at: str | None = None
    value_rad_s: float | None = None
    information: str = "known"

    @property
    def observed(self) -> bool:
        """True when the estimator runs on the observer's estimate, in the closed loop."""
        return self.information == "observed"

    @property
    def is_constant(self) -> bool:
        """True for a constant tuning (no estimator runs)."""
        return self.method == CONSTANT_METHOD

    @property
    def causal(self) -> bool:
        """True when the tuning at time t depends only on the past: a causal estimator
        (:data:`CAUSAL_METHODS`) or a fixed frequency (``value_rad_s``); the offline HHT and
        a constant tuning at a statistic of the whole record are not."""
        if self.is_constant:
            return self.value_rad_s is not None
        return self.method in CAUSAL_METHODS

    @property
    def uses(self) -> str:
        """``"past"`` for a causal tuning, ``"whole record"`` otherwise (:attr:`causal`)."""
        return "past" if self.causal else "whole record"

    @property
    def label(self) -> str:
        """The spec written as on the command line (``fll``, ``const:omega_e``, ``const:0.6``)."""
        if self.is_constant:
            return f"const:{self.at}" if self.at is not None else f"const:{self.value_rad_s:g}"
        return self.method + ("@observed" if self.observed else "")


@dataclass(frozen=True)
class ConstraintSpec:
    """One force limit of a case: ``fmax_N`` None means unconstrained (N).

    Attributes
    ----------
    name : str
        Label on the ``constraint`` coordinate (e.g. ``"500kN"``).
    fmax_N : float or None
        The saturation of the PTO force (passive control) or of each of its terms (reactive
        control), N; None (``"none"`` in a configuration): unconstrained.
    """

    name: str
    fmax_N: float | None


class CaseError(ParameterError):
    """A bad part of a case, naming the entry and the field (``estimators[2].at``).

    Attributes
    ----------
    key : str
        Where the problem is: ``where.field``, or ``where`` alone for a command-line option.
    problem : str
        What is wrong.
    """

    def __init__(self, where: str, field: str | None, problem: str) -> None:
        self.key = where if (not field or where.startswith("-")) else f"{where}.{field}"
        self.problem = problem
        super().__init__(f"{self.key}: {problem}")


def estimator_spec(method: str, *, name: str | None = None, params: dict | None = None,
                   at: str | None = None, value_rad_s: float | None = None,
                   information: str = "known", where: str = "estimator") -> EstimatorSpec:
    """A validated :class:`EstimatorSpec`.

    Parameters
    ----------
    method : str
        One of :data:`ESTIMATION_METHODS` (any case).
    name : str, optional
        Its label (default: the method, upper case, or ``const-<target>``).
    params : dict, optional
        Estimator parameters; each is checked by building the estimator once.
    at, value_rad_s
        For a constant tuning: exactly one of them.
    information : {"known", "observed"}
        What the estimator is given; ``observed`` needs a causal estimator.
    where : str
        How the caller names this entry in errors (``--estimator``, ``estimators[2]``).

    Raises
    ------
    CaseError
        Naming the entry, the field and what is wrong.
    """
    key = str(method).strip().lower()
    params = dict(params or {})
    if key not in ESTIMATION_METHODS:
        raise CaseError(where, "method", f"must be one of {', '.join(ESTIMATION_METHODS)}, "
                                         f"got {method!r}")
    info = str(information).strip().lower()
    if info not in INFORMATION:
        raise CaseError(where, "information", f"must be one of {', '.join(INFORMATION)}, got "
                                              f"{information!r}")
    if info == "observed" and key not in CAUSAL_METHODS:
        raise CaseError(where, "information", f"{key!r} cannot run observed: it is not causal "
                                              f"(causal estimators: {', '.join(CAUSAL_METHODS)})")
    if key == CONSTANT_METHOD:
        if params:
            raise CaseError(where, "params", "a constant tuning takes no estimator parameters "
                                             f"(got {', '.join(sorted(params))})")
        if (at is None) == (value_rad_s is None):
            raise CaseError(where, "at", "a constant tuning needs exactly one of 'at' "
                                         f"({', '.join(CONSTANT_TARGETS)}) or 'value_rad_s'")
        if at is not None:
            target = CONSTANT_ALIASES.get(str(at).strip().lower(), str(at).strip().lower())
            if target not in CONSTANT_TARGETS:
                raise CaseError(where, "at", f"must be one of {', '.join(CONSTANT_TARGETS)} "
                                             f"(or {', '.join(CONSTANT_ALIASES)}), got {at!r}")
            at = target
        if value_rad_s is not None:
            value_rad_s = float(value_rad_s)
            if not (math.isfinite(value_rad_s) and value_rad_s > 0):
                raise CaseError(where, "value_rad_s", "must be a positive frequency in rad/s, "
                                                      f"got {value_rad_s!r}")
        default_name = f"const-{at}" if at is not None else f"const-{value_rad_s:g}"
        return EstimatorSpec(name or default_name, key, {}, at, value_rad_s)
    if at is not None or value_rad_s is not None:
        raise CaseError(where, "at" if at is not None else "value_rad_s",
                        f"only a 'constant' tuning takes this key, not {key!r}")
    check_estimator_params(key, params, where)
    default_name = key.upper() + ("-observed" if info == "observed" else "")
    return EstimatorSpec(name or default_name, key, params, information=info)


def check_estimator_params(method: str, params: dict, where: str) -> None:
    """Build the estimator once, so a bad parameter fails before any record is read."""
    from wectune.estimators import make_estimator

    try:
        make_estimator(method, **params)
    except (ParameterError, TypeError, ValueError) as exc:
        raise CaseError(where, "params", str(exc)) from None


def parse_estimator(text: str, params: dict | None = None, *, information: str = "known",
                    where: str = "--estimator") -> EstimatorSpec:
    """An estimator spec from its command-line form.

    ``ekf``, ``fll``, ``hht`` (any case), with ``params``; ``const:<target>`` with a target of
    :data:`CONSTANT_TARGETS` or its short name (``wp``, ``we``, ``w1``), or ``const:<rad/s>``.

    Raises
    ------
    ParameterError
        Unknown method or target, parameters given to a constant tuning, a bad parameter.
    """
    raw = str(text).strip()
    low = raw.lower()
    for prefix in ("const:", "constant:"):
        if low.startswith(prefix):
            target = raw[len(prefix):].strip()
            if not target:
                break
            try:
                value = float(target)
            except ValueError:
                return estimator_spec(CONSTANT_METHOD, params=params, at=target,
                                      information=information, where=where)
            return estimator_spec(CONSTANT_METHOD, params=params, value_rad_s=value,
                                  information=information, where=where)
    if low in ESTIMATOR_NAMES:
        return estimator_spec(low, params=params, information=information, where=where)
    raise ParameterError(f"{where} must be one of {', '.join(ESTIMATOR_NAMES)}, const:wp, "
                         f"const:we, const:w1, const:<statistic> or const:<rad/s>, got {text!r}")


def parse_controller(text: str, *, where: str = "--controller") -> str:
    """A controller name (any case) as stored: one of :data:`ALL_CONTROLLERS` (the paper's
    :data:`CONTROLLERS` and the constraint-aware laws), a constraint-aware law possibly with
    parameters (``reactive-opt:amplitude_scale=0.7``, :func:`wectune.control.split_controller`)
    in canonical form."""
    key = str(text).strip().lower().replace(" ", "")
    try:
        return canonical_controller(key)
    except ParameterError as exc:
        raise ParameterError(f"{where} must be one of {', '.join(ALL_CONTROLLERS)} (the "
                             f"constraint-aware ones optionally with :amplitude_scale=S), got "
                             f"{text!r}: {exc}") from None


def parse_limit(value: Any, *, where: str, what: str) -> float | None:
    """A limit: a positive finite number, or ``none``/``inf``/``off`` (or None) for none.

    ``what`` names the quantity in errors (``"a force in N"``, ``"a stroke in m"``).
    """
    if value is None:
        return None
    if isinstance(value, str):
        if value.strip().lower() in ("none", "inf", "off"):
            return None
        try:
            value = float(value)
        except ValueError:
            raise ParameterError(f"{where} must be {what} or 'none', got {value!r}") from None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{where} must be {what} or 'none', got {value!r}")
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ParameterError(f"{where} must be positive and finite (or 'none'), got {value!r}")
    return value


def parse_fmax(value: Any, *, where: str = "--fmax") -> float | None:
    """A force limit: a positive force in N, or ``none``/``inf``/``off`` for none."""
    return parse_limit(value, where=where, what="a force in N")


def parse_param(text: str, *, where: str = "--param") -> tuple[str, Any]:
    """``k=v`` -> (k, v) with v as bool, None, int, float or str (in that order of trial)."""
    key, sep, raw = str(text).partition("=")
    key = key.strip()
    if not sep or not key:
        raise ParameterError(f"{where} {text!r}: expected key=value")
    raw = raw.strip()
    if raw.lower() in ("true", "false"):
        return key, raw.lower() == "true"
    if raw.lower() in ("none", "null"):
        return key, None
    for conv in (int, float):
        try:
            return key, conv(raw)
        except ValueError:
            pass
    return key, raw


def constraint_name(fmax_N: float | None) -> str:
    """Default label of a force limit (``unconstrained``, ``500kN``)."""
    if fmax_N is None:
        return "unconstrained"
    if fmax_N >= 1e3 and float(fmax_N / 1e3).is_integer():
        return f"{fmax_N / 1e3:g}kN"
    return f"{fmax_N:g}N"


#: Constrained optima a study can compute: the PTO force limited (at each controller's
#: comparison limit, :func:`wectune.bound.comparison_fmax_N`), or the force and the stroke.
BOUND_SETS = ("force", "force+stroke")


@dataclass(frozen=True)
class BoundSpec:
    """The constrained optima computed for every record (:mod:`wectune.bound`).

    Each case (controller, constraint) is compared with the optimum whose force limit is the
    controller's comparison limit: Fmax for passive control (its force is saturated at Fmax),
    2 Fmax for reactive control (each of its two terms is), none when unconstrained; with
    ``force+stroke`` also |x| ≤ ``xmax_m``.

    Attributes
    ----------
    sets : tuple of str
        Some of :data:`BOUND_SETS`.
    xmax_m : float or None
        Stroke limit of ``force+stroke``, m; None: the body's draught.
    collocation_per_sample : int
        Collocation points per sample of the force (see :class:`wectune.bound.BoundConfig`).
    omega_min_rad_s, omega_max_rad_s : float or None
        Band of the optimal force, rad/s; None: the database grid's edges.
    """

    sets: tuple[str, ...] = ("force",)
    xmax_m: float | None = None
    collocation_per_sample: int = 4
    omega_min_rad_s: float | None = None
    omega_max_rad_s: float | None = None

    def __post_init__(self) -> None:
        sets = tuple(str(x).strip().lower() for x in self.sets)
        if not sets or any(x not in BOUND_SETS for x in sets) or len(set(sets)) != len(sets):
            raise CaseError("bound", "sets", f"must be distinct entries of "
                                             f"{', '.join(BOUND_SETS)}, got {list(self.sets)!r}")
        object.__setattr__(self, "sets", sets)
        if self.xmax_m is not None and not (math.isfinite(self.xmax_m) and self.xmax_m > 0):
            raise CaseError("bound", "xmax_m", f"must be a positive stroke in m, got "
                                               f"{self.xmax_m!r}")
        n = self.collocation_per_sample
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise CaseError("bound", "collocation_per_sample", f"must be a whole number >= 1, "
                                                               f"got {n!r}")
        for name in ("omega_min_rad_s", "omega_max_rad_s"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v > 0):
                raise CaseError("bound", name, f"must be a positive frequency, got {v!r}")


@dataclass(frozen=True)
class CaseSet:
    """Everything that determines a record's numbers: the cases and how they are run.

    Attributes
    ----------
    estimators : tuple of EstimatorSpec
    controllers : tuple of str
    constraints : tuple of ConstraintSpec
    dt_s : float
        Largest simulation step, s.
    mean_after_s : float
        Estimates before this time are left out of the estimate statistics, s (at most half
        the record).
    water_depth_m : float or None
        Water depth for the wave power (and so the CWR), m; None: deep water.
    stroke_limit_m : float or None
        Stroke limit whose exceedance each run reports (``stroke_exceedance_fraction``), m;
        None: the body's draught.
    bound : BoundSpec or None
        The constrained optima to compute for each record (:class:`BoundSpec`); None: none.
    observer : ObserverConfig or None
        The excitation-force observer of the observed estimators
        (:class:`wectune.observer.ObserverConfig`; its defaults when there are observed
        estimators and none is given; None when there are none).
    """

    estimators: tuple[EstimatorSpec, ...]
    controllers: tuple[str, ...]
    constraints: tuple[ConstraintSpec, ...]
    dt_s: float = DEFAULT_DT_S
    mean_after_s: float = DEFAULT_MEAN_AFTER_S
    water_depth_m: float | None = None
    observer: Any = None
    stroke_limit_m: float | None = None
    bound: Any = None

    def __post_init__(self) -> None:
        if self.stroke_limit_m is not None and not (math.isfinite(self.stroke_limit_m)
                                                     and self.stroke_limit_m > 0):
            raise ParameterError(f"stroke_limit_m must be positive, got {self.stroke_limit_m!r}")
        if self.bound is not None and not isinstance(self.bound, BoundSpec):
            raise ParameterError(f"bound must be a BoundSpec, got {type(self.bound).__name__}")
        if any(e.observed for e in self.estimators):
            from wectune.observer import ObserverConfig

            if self.observer is None:
                object.__setattr__(self, "observer", ObserverConfig())
            elif not isinstance(self.observer, ObserverConfig):
                raise ParameterError(f"observer must be an ObserverConfig, got "
                                     f"{type(self.observer).__name__}")
        else:
            object.__setattr__(self, "observer", None)
        for name, items in (("estimators", self.estimators), ("controllers", self.controllers),
                            ("constraints", self.constraints)):
            if not items:
                raise ParameterError(f"a case set needs at least one of {name}")
        for attr in ("estimators", "constraints"):
            names = [x.name for x in getattr(self, attr)]
            dup = sorted({n for n in names if names.count(n) > 1})
            if dup:
                raise ParameterError(f"{attr}: duplicate name(s) {', '.join(dup)}")
        if len(set(self.controllers)) != len(self.controllers):
            raise ParameterError(f"controllers repeat: {list(self.controllers)}")
        for c in self.controllers:
            parse_controller(c, where="controllers")
        if not (math.isfinite(self.dt_s) and MIN_DT_S <= self.dt_s):
            raise ParameterError(f"dt_s must be at least {MIN_DT_S:g} s, got {self.dt_s!r} "
                                 "(a finer step resolves nothing more of the body's motion and "
                                 "costs memory in proportion)")
        if self.water_depth_m is not None and not (math.isfinite(self.water_depth_m)
                                                   and self.water_depth_m > 0):
            raise ParameterError(f"water_depth_m must be a positive depth in m, got "
                                 f"{self.water_depth_m!r}")
        if not (math.isfinite(self.mean_after_s) and self.mean_after_s >= 0):
            raise ParameterError(f"mean_after_s must be >= 0 s, got {self.mean_after_s!r}")

    @classmethod
    def single(cls, estimator: EstimatorSpec, controller: str, fmax_N: float | None, *,
               dt_s: float = DEFAULT_DT_S, mean_after_s: float = DEFAULT_MEAN_AFTER_S,
               water_depth_m: float | None = None, observer=None,
               stroke_limit_m: float | None = None) -> "CaseSet":
        """One case (what ``wectune simulate`` runs)."""
        return cls((estimator,), (parse_controller(controller),),
                   (ConstraintSpec(constraint_name(fmax_N), fmax_N),), dt_s=dt_s,
                   mean_after_s=mean_after_s, water_depth_m=water_depth_m, observer=observer,
                   stroke_limit_m=stroke_limit_m)

    def cases(self) -> Iterable[tuple[EstimatorSpec, str, ConstraintSpec]]:
        """Every combination, estimator-major (the order of the dataset's dimensions)."""
        for e in self.estimators:
            for c in self.controllers:
                for k in self.constraints:
                    yield e, c, k

    def to_dict(self) -> dict:
        """Plain data (JSON-able)."""
        return asdict(self)

    def content_hash(self) -> str:
        """sha256 of the case set (part of every result's identity)."""
        text = json.dumps(self.to_dict(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()

    def with_estimator_params(self, point: dict[str, dict[str, Any]]) -> "CaseSet":
        """Copy whose estimators named in ``point`` take its parameters over their own."""
        from dataclasses import replace

        estimators = tuple(replace(e, params={**e.params, **point[e.name]})
                           if e.name in point else e for e in self.estimators)
        return replace(self, estimators=estimators)
