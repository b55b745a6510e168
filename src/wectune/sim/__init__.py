"""Time-domain simulation: the Cummins equation with a radiation state-space and a PTO.

:func:`simulate` integrates the body from rest with a compiled (numba) step loop using the
exact first-order-hold discretisation of the linear part and an implicit, exact solve of the
(saturated) PTO force at each step; see :mod:`wectune.sim._kernel` and
:mod:`wectune.sim.discretise`. :mod:`wectune.sim.reference` holds an independent
direct-convolution integrator (scipy ``solve_ivp``) used for validation and benchmarks.
:func:`prepare_force` puts a force on the simulation grid once for many runs, and
:func:`simulate_many` runs many PTO settings on one force in one vectorised pass.
"""
from wectune.constants import DEFAULT_DT_S, DEFAULT_FMAX_N
from wectune.sim.simulator import (
    METRICS,
    PreparedForce,
    SimulationResult,
    prepare_force,
    simulate,
    simulate_many,
)

__all__ = ["DEFAULT_DT_S", "DEFAULT_FMAX_N", "METRICS", "PreparedForce", "SimulationResult",
           "prepare_force", "simulate", "simulate_many"]
