"""The same collocation QP as dense matrices, for general-purpose QP solvers (comparison only).

:func:`dense_qp` writes the problem of one window (:mod:`wectune.bound.problem`) as

    minimise ½ x̃ᵀ P x̃ + qᵀ x̃   subject to  l ≤ A x̃ ≤ u,

in scaled variables x̃ = (Re Fp, Im Fp) / F_s (F_s = Fmax, else 1e5 N) and objective units
P_s = F_s² max H, with A the explicit collocation matrix (M × 2K per constraint block). The
matrices are dense: M × 2K entries per block (≈ 21 million for a 30-minute 1.28 Hz record at
4 points per sample), which is why wectune solves the problem with FFT operators
(:mod:`wectune.bound.admm`) and uses these only to cross-check it on short windows and to
measure the alternatives (benchmarks/bench_bound.py). :func:`solve_dense` runs Clarabel,
OSQP or SCS on it when installed (the optional extra ``qp``).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from wectune.bound.config import BoundConfig
from wectune.bound.core import _blocks, collocation_points
from wectune.bound.problem import WindowProblem, force_series, window_problem
from wectune.errors import ParameterError

SOLVERS = ("clarabel", "osqp", "scs")


@dataclass(frozen=True)
class DenseQP:
    """A window's collocation QP in matrix form (see the module docstring)."""

    P_diag: np.ndarray     # (2K,)
    q: np.ndarray          # (2K,)
    A: np.ndarray          # (n_rows, 2K)
    lower: np.ndarray      # (n_rows,)
    upper: np.ndarray      # (n_rows,)
    force_scale_N: float   # F_s
    power_scale_W: float   # P_s
    problem: WindowProblem

    def power_W(self, x: np.ndarray) -> float:
        """Mean power of a scaled solution x̃, W."""
        return -self.power_scale_W * float(0.5 * np.sum(self.P_diag * x * x) + self.q @ x)

    def pto_N(self, x: np.ndarray) -> np.ndarray:
        """The PTO force amplitudes of a scaled solution, N."""
        k = self.problem.n_frequencies
        return self.force_scale_N * (x[:k] + 1j * x[k:])


def dense_qp(fe, db, config: BoundConfig) -> DenseQP:
    """The whole force as one window (``config.window_s`` is not used), as a dense QP."""
    series = force_series(fe)
    prob = window_problem(series.values_N, series.dt_s, series.t0_s, db,
                          config.omega_min_rad_s, config.omega_max_rad_s)
    m = collocation_points(prob.n_samples, config.collocation_per_sample)
    blocks = _blocks(prob, config, m)
    t = np.arange(m) / m
    theta = 2.0 * np.pi * np.outer(t, prob.bins)           # ω_k t_j
    cos, sin = np.cos(theta), np.sin(theta)
    rows, lo, hi = [], [], []
    for b in blocks:
        g = b.gain
        # Re(g Fp e^{iθ}) = (g_r a − g_i b) cos θ − (g_i a + g_r b) sin θ
        rows.append(np.hstack([g.real * cos - g.imag * sin, -g.imag * cos - g.real * sin]))
        lo.append(b.lower)
        hi.append(b.upper)
    f_s = config.fmax_N if config.fmax_N is not None else 1e5
    h = prob.curvature
    p_s = f_s * f_s * float(np.max(h))
    c = prob.linear
    a = np.vstack(rows) * f_s if rows else np.zeros((0, 2 * h.size))
    return DenseQP(np.concatenate([h, h]) * f_s * f_s / p_s,
                   -np.concatenate([c.real, c.imag]) * f_s / p_s, a,
                   np.concatenate(lo) if lo else np.zeros(0),
                   np.concatenate(hi) if hi else np.zeros(0), f_s, p_s, prob)


def solve_dense(qp: DenseQP, solver: str, *, tol: float = 1e-7,
                time_limit_s: float = 600.0) -> dict:
    """Solve a :class:`DenseQP` with a general-purpose QP solver.

    Parameters
    ----------
    qp : DenseQP
    solver : {"clarabel", "osqp", "scs"}
    tol : float
        The solver's (relative) tolerances.
    time_limit_s : float
        Passed to the solver where it has one.

    Returns
    -------
    dict
        ``mean_power_W``, ``status`` (the solver's own), ``solve_s`` (setup + solve),
        ``iterations``, ``pto_N``.

    Raises
    ------
    ParameterError
        An unknown solver, or one that is not installed (``pip install wectune[qp]``).
    """
    import scipy.sparse as sp

    if solver not in SOLVERS:
        raise ParameterError(f"solver {solver!r} is not one of {', '.join(SOLVERS)}")
    try:
        module = __import__(solver)
    except ImportError:
        raise ParameterError(f"solver {solver!r} is not installed (pip install "
                             "'wectune[qp]')") from None
    n = qp.q.size
    p = sp.diags(qp.P_diag).tocsc()
    start = time.perf_counter()
    if solver == "clarabel":
        a = sp.csc_matrix(np.vstack([qp.A, -qp.A]))
        b = np.concatenate([qp.upper, -qp.lower])
        settings = module.DefaultSettings()
        settings.verbose = False
        settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = tol
        settings.time_limit = time_limit_s
        sol = module.DefaultSolver(sp.triu(p).tocsc(), qp.q, a, b,
                                   [module.NonnegativeConeT(b.size)], settings).solve()
        x, status, iters = np.asarray(sol.x), str(sol.status), int(sol.iterations)
    elif solver == "osqp":
        prob = module.OSQP()
        prob.setup(sp.triu(p).tocsc(), qp.q, sp.csc_matrix(qp.A), qp.lower, qp.upper,
                   verbose=False, eps_abs=tol, eps_rel=tol, max_iter=200000,
                   time_limit=time_limit_s, polishing=True)
        res = prob.solve()
        x = np.asarray(res.x)
        status, iters = str(res.info.status), int(res.info.iter)
    else:
        a = sp.csc_matrix(np.vstack([qp.A, -qp.A]))
        b = np.concatenate([qp.upper, -qp.lower])
        data = {"P": sp.triu(p).tocsc(), "A": a, "b": b, "c": qp.q}
        sol = module.SCS(data, {"l": b.size}, verbose=False, eps_abs=tol, eps_rel=tol,
                         max_iters=200000, time_limit_secs=time_limit_s).solve()
        x = np.asarray(sol["x"])
        status, iters = str(sol["info"]["status"]), int(sol["info"]["iter"])
    elapsed = time.perf_counter() - start
    ok = x.size == n and np.all(np.isfinite(x))
    return {"mean_power_W": qp.power_W(x) if ok else math.nan, "status": status,
            "solve_s": elapsed, "iterations": iters,
            "pto_N": qp.pto_N(x) if ok else None}
