"""PTO laws: passive / reactive gains from an estimated frequency, clamping, constant tuning.

Saturation of the PTO force (PC: the force; RC: each term; the constraint-aware laws and the
smooth saturations: the total force) is applied inside the simulator's step loop, where the
force is computed (:mod:`wectune.sim`); a schedule carries its controller's saturation mode.
"""
from wectune.control.pto import (
    ALL_CONTROLLERS,
    AMPLITUDE_CONTROLLERS,
    CONSTANT_TUNINGS,
    CONSTRAINED_CONTROLLERS,
    CONTROLLERS,
    SATURATION,
    base_law,
    canonical_controller,
    design_limits,
    split_controller,
    PTOSchedule,
    constant_tuning_frequency,
    gains_at,
    pto_gains,
    safe_omega,
)

__all__ = ["ALL_CONTROLLERS", "AMPLITUDE_CONTROLLERS", "CONSTANT_TUNINGS",
           "CONSTRAINED_CONTROLLERS", "CONTROLLERS", "SATURATION", "base_law", "canonical_controller", "design_limits",
           "split_controller", "PTOSchedule", "constant_tuning_frequency",
           "gains_at", "pto_gains", "safe_omega"]
