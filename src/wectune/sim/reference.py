"""Independent reference: the Cummins equation with the convolution integral evaluated directly.

This is the straightforward way to simulate the body without wectune's state-space and
discretisation: :func:`scipy.integrate.solve_ivp` (RK45) on ``[x, ẋ]``, with the radiation
term ``∫₀ᵗ K(t − τ) ẋ(τ) dτ`` evaluated at every right-hand-side call by the trapezoidal rule
over the kernel's support, from the velocity history recorded during the integration. The
kernel is K(t) = (2/π) ∫ B(ω) cos(ωt) dω (:func:`wectune.hydro.radiation_kernel`).

It is slow (tens of microseconds per right-hand side, six per step) and is used only to
validate :func:`wectune.sim.simulate` and to measure its speed-up.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp


def direct_convolution_run(fe_N: np.ndarray, dt_s: float, db, damping_N_s_per_m: np.ndarray,
                           stiffness_N_per_m: np.ndarray, fmax_N: float | None = None,
                           kernel_duration_s: float = 40.0, rtol: float = 1e-7) -> dict:
    """Simulate from rest with a directly evaluated radiation convolution.

    Parameters
    ----------
    fe_N : (N,) array
        Excitation force on a uniform grid of step ``dt_s`` starting at 0, N (linear in
        between samples).
    dt_s : float
        Sampling step of ``fe_N`` and of the gains, s; also the largest RK45 step and the
        kernel quadrature step.
    db : HydroDatabase
    damping_N_s_per_m, stiffness_N_per_m : (N,) arrays
        PTO gains at the samples, held until the next sample (zero-order hold).
    fmax_N : float or None
        Saturation of each PTO term, N.
    kernel_duration_s : float
        Support of the kernel used in the convolution, s.
    rtol : float
        Relative tolerance of RK45.

    Returns
    -------
    dict
        ``time_s``, ``position_m``, ``velocity_m_s``, ``damping_force_N``,
        ``spring_force_N`` (arrays on the input grid), ``energy_absorbed_J``,
        ``reactive_energy_net_J``, ``n_rhs`` (right-hand-side evaluations).
    """
    from wectune.hydro import radiation_kernel

    fe = np.asarray(fe_N, dtype=float)
    n = fe.size
    t_grid = dt_s * np.arange(n)
    bp = np.asarray(damping_N_s_per_m, dtype=float)
    sp = np.asarray(stiffness_N_per_m, dtype=float)
    fmax = math.inf if fmax_N is None else float(fmax_N)
    M = db.mass_kg + db.added_mass_inf_kg
    S = db.hydrostatic_stiffness_N_per_m
    tau = dt_s * np.arange(int(round(kernel_duration_s / dt_s)) + 1)
    weights = radiation_kernel(db, tau) * dt_s
    weights[0] *= 0.5
    weights[-1] *= 0.5

    cap = 16 * n + 16
    hist_t = np.empty(cap)
    hist_v = np.empty(cap)
    state = {"n": 0, "calls": 0}

    def gains(t: float) -> tuple[float, float]:
        k = min(int(t / dt_s + 1e-9), n - 1)
        return bp[k], sp[k]

    def forces(t: float, x: float, v: float) -> tuple[float, float]:
        b, s = gains(t)
        return (min(max(-b * v, -fmax), fmax), min(max(-s * x, -fmax), fmax))

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        x, v = y
        state["calls"] += 1
        # Keep the history increasing in time: drop what a rejected step left beyond t.
        m = int(np.searchsorted(hist_t[: state["n"]], t, side="left"))
        if m >= cap:
            m = cap - 1
        hist_t[m] = t
        hist_v[m] = v
        state["n"] = m + 1
        past = t - tau
        lo = int(np.searchsorted(hist_t[: m + 1], past[-1], side="left"))
        v_past = np.interp(past, hist_t[lo: m + 1], hist_v[lo: m + 1], left=0.0)
        v_past[past < 0] = 0.0  # at rest before t = 0
        conv = float(weights @ v_past)
        fd, fs = forces(t, x, v)
        f = float(np.interp(t, t_grid, fe))
        return np.array([v, (f + fd + fs - S * x - conv) / M])

    sol = solve_ivp(rhs, (0.0, t_grid[-1]), [0.0, 0.0], method="RK45", t_eval=t_grid,
                    max_step=dt_s, rtol=rtol, atol=[1e-9, 1e-9])
    x, v = sol.y
    fd = np.minimum(np.maximum(-bp * v, -fmax), fmax)
    fs = np.minimum(np.maximum(-sp * x, -fmax), fmax)
    return {
        "time_s": t_grid,
        "position_m": x,
        "velocity_m_s": v,
        "damping_force_N": fd,
        "spring_force_N": fs,
        "energy_absorbed_J": float(np.trapezoid(-fd * v, t_grid)),
        "reactive_energy_net_J": float(np.trapezoid(-fs * v, t_grid)),
        "n_rhs": state["calls"],
        "success": bool(sol.success),
    }
