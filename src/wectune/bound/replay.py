"""Open-loop replay: the body under a given PTO force, with the simulator's own discretisation.

The time-domain simulator applies a PTO law (passive or reactive gains); to check an optimal
force in the time domain it must instead be applied as a prescribed input. This module does
that with the simulator's discrete system (:func:`wectune.sim.discretise.discrete_system`,
the exact first-order-hold discretisation of the Cummins equation with the radiation
state-space), without touching the simulator: the input is u = fe + fp, both put on the
simulation grid by band-limited (periodic) interpolation, and

    s[k+1] = Φ s[k] + Γ0 u[k] + Γ1 u[k+1],   s = [x, ẋ, z].

With ``periodic=True`` (the bound's assumption: the window is one period) the start state is
the one that makes the trajectory periodic, s0 = Φ^N s0 + (the state after one period from
rest), so no start-up transient is included; with ``periodic=False`` the body starts at rest,
as in the simulator.
"""
from __future__ import annotations

import numpy as np

from wectune.bound.problem import force_series, one_sided, synthesise
from wectune.errors import ParameterError


def _fine(values: np.ndarray, factor: int) -> np.ndarray:
    """The periodic band-limited interpolant of ``values`` at ``factor`` points per sample."""
    if factor == 1:
        return values.copy()
    return synthesise(one_sided(values), None, values.size * factor)


def _run(phi: np.ndarray, g_in: np.ndarray, g1: np.ndarray, u: np.ndarray,
         w0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """States s[k] = w[k] + Γ1 u[k], k = 0 … n, for w[k+1] = Φ w[k] + (Φ Γ1 + Γ0) u[k]."""
    n = u.size
    w = np.empty((n + 1, w0.size))
    w[0] = w0
    for k in range(n):
        w[k + 1] = phi @ w[k] + g_in * u[k]
    return w, w[:-1] + np.outer(u, g1)


def replay_open_loop(fe, fp, db, *, rss=None, dt_s: float = 0.1,
                     periodic: bool = True) -> dict:
    """Integrate the body under an excitation force and a prescribed PTO force.

    Parameters
    ----------
    fe, fp : xarray.DataArray
        Excitation and PTO forces over the same uniform ``time`` coordinate (s), N.
    db : HydroDatabase
    rss : RadiationStateSpace, optional
        Default: the database's cached fit (as the simulator uses).
    dt_s : float
        Largest simulation step, s (the step used divides the forces' step, as in the
        simulator).
    periodic : bool
        Start from the periodic state (the record is one period) instead of rest.

    Returns
    -------
    dict
        ``time_s``, ``position_m``, ``velocity_m_s``, ``pto_force_N``, ``excitation_force_N``
        on the simulation grid (one period: the sample at T is not repeated), and
        ``mean_power_W`` (−mean(fp ẋ)), ``max_force_N``, ``max_excursion_m``, ``dt_s``.

    Raises
    ------
    ParameterError
        Forces on different grids.
    """
    from wectune.sim.discretise import discrete_system, state_space_for
    from wectune.sim.resample import simulation_step

    a = force_series(fe)
    b = force_series(fp)
    if a.values_N.size != b.values_N.size or abs(a.dt_s - b.dt_s) > 1e-9 * a.dt_s:
        raise ParameterError("replay_open_loop: fe and fp must share their time grid")
    dt, factor = simulation_step(a.dt_s, dt_s)
    fe_f = _fine(a.values_N, factor)
    fp_f = _fine(b.values_N, factor)
    u = fe_f + fp_f
    sysd = discrete_system(db, state_space_for(db, rss), dt)
    phi, g0, g1 = sysd.phi, sysd.g0, sysd.g1
    g_in = phi @ g1 + g0
    n = u.size
    w0 = -g1 * u[0]               # s[0] = w[0] + Γ1 u[0] = 0: at rest
    if periodic:
        # The input is periodic (u[n] = u[0]): w0 = (I − Φⁿ)⁻¹ w_n(from rest).
        w_rest, _ = _run(phi, g_in, g1, u, np.zeros(g0.size))
        w0 = np.linalg.solve(np.eye(g0.size) - np.linalg.matrix_power(phi, n), w_rest[-1])
    _, s = _run(phi, g_in, g1, u, w0)
    x, v = s[:, 0], s[:, 1]
    return {
        "time_s": a.t0_s + dt * np.arange(n),
        "position_m": x,
        "velocity_m_s": v,
        "pto_force_N": fp_f,
        "excitation_force_N": fe_f,
        # Uniform samples of one period: their mean is the trapezoidal rule's.
        "mean_power_W": float(-np.mean(fp_f * v)),
        "max_force_N": float(np.max(np.abs(fp_f))),
        "max_excursion_m": float(np.max(np.abs(x))),
        "dt_s": dt,
    }
