"""PTO laws: passive / reactive gains from an estimated frequency, clamping, constant tuning.

Saturation of the PTO force (PC: the force; RC: each term) is applied inside the simulator's
step loop, where the force is computed (:mod:`wectune.sim`).
"""
from wectune.control.pto import (
    CONSTANT_TUNINGS,
    CONTROLLERS,
    PTOSchedule,
    constant_tuning_frequency,
    gains_at,
    pto_gains,
    safe_omega,
)

__all__ = ["CONSTANT_TUNINGS", "CONTROLLERS", "PTOSchedule", "constant_tuning_frequency",
           "gains_at", "pto_gains", "safe_omega"]
