"""The constrained optimum: the most energy any PTO force within the limits could absorb.

Public interface::

    from wectune.bound import BoundConfig, constrained_optimum, config_for_controller

    fe = excitation_force(record, db)
    ds = constrained_optimum(fe, db, BoundConfig(fmax_N=5e5, xmax_m=2.5))
    ds["mean_power_W"], ds["dual_bound_W"], ds["status"]

    # the bound a controller with limit Fmax is compared with (RC's total force reaches 2 Fmax)
    constrained_optimum(fe, db, config_for_controller("reactive", 5e5))

:func:`replay_open_loop` integrates the body under a given PTO force with the simulator's own
discretisation (to check an optimum in the time domain). The mathematics is in docs/physics.md,
"The constrained optimum".
"""
from wectune.bound.config import (CONTROLLER_FORCE_FACTOR, DEFAULT_COLLOCATION_PER_SAMPLE,
                                  DEFAULT_OMEGA_MAX_RAD_S, DEFAULT_OMEGA_MIN_RAD_S, BoundConfig,
                                  comparison_fmax_N, config_for_controller)
from wectune.bound.core import STATUS_ORDER, collocation_points, constrained_optimum

__all__ = ["BoundConfig", "CONTROLLER_FORCE_FACTOR", "DEFAULT_COLLOCATION_PER_SAMPLE",
           "DEFAULT_OMEGA_MAX_RAD_S", "DEFAULT_OMEGA_MIN_RAD_S", "STATUS_ORDER",
           "collocation_points", "comparison_fmax_N", "config_for_controller",
           "constrained_optimum", "replay_open_loop"]


def __getattr__(name):
    if name == "replay_open_loop":
        from wectune.bound.replay import replay_open_loop

        return replay_open_loop
    raise AttributeError(name)
