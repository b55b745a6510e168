"""ADMM for the constrained optimum of one window, with FFT operators and a duality certificate.

Problem (real coordinates u = (Re Fp_k, Im Fp_k) of the band's bins, see
:mod:`wectune.bound.problem`)::

    maximise  P(u) = cᵀu − ½ uᵀHu     (H diagonal, > 0)
    subject to  A_b u ∈ [l_b, h_b]   for each constraint block b,

with the force block A_f u = fp(t_j)/Fmax ∈ [−1, 1] and the stroke block
A_x u = Ψu/Xmax ∈ [(−Xmax − x_free)/Xmax, (Xmax − x_free)/Xmax], both synthesis operators at
the M collocation instants (an inverse real FFT after a per-bin complex factor G_b = 1/Fmax or
D_k/Xmax). The iteration is the ADMM of OSQP (Stellato et al. 2020) with over-relaxation α:

    u ← (H + Σ_b ρ_b A_bᵀA_b)⁻¹ (c + Σ_b A_bᵀ(ρ_b z_b − y_b))
    ẑ_b ← α A_b u + (1 − α) z_b
    z_b ← clip(ẑ_b + y_b/ρ_b, l_b, h_b),    y_b ← y_b + ρ_b (ẑ_b − z_b).

A_bᵀA_b = (M/2)|G_b|² is diagonal in k (uniform collocation over the period), so the linear
system OSQP factorises is here an elementwise division, and changing ρ costs nothing: ρ is
rebalanced whenever the primal and dual residuals drift apart (OSQP's rule). One iteration is
two FFT pairs of length M.

Certificate. For any multipliers y and any u feasible at the collocation points,

    P(u) ≤ D(y) = ½ Σ_k |c_k − (Aᵀy)_k|² / H_k + Σ_b Σ_j max(y_bj l_bj, y_bj h_bj),

so D(y) is an upper bound of the collocation problem for every y, and the solver stops when the
relative gap (D − P)/D and the largest violation of the limits at the collocation points (a
fraction of the limit) are both below their tolerances. Infeasibility is certified by Farkas:
a change δy of the multipliers with −σ_C(δy) > |Re Σ conj(u_k)(Aᵀδy)_k| for every feasible
u proves that no feasible force exists. Parseval on the collocation grid bounds the latter:
‖Fp‖₂ ≤ √2 Fmax under the force limit, and ‖D Fp + X_free‖₂ ≤ √2 Xmax on the band under
the stroke limit, so it is at most √2 Fmax ‖Aᵀδy‖₂, or (√2 Xmax + ‖X_free‖₂)‖Aᵀδy / D‖₂.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.fft as sfft
from numba import njit

from wectune.bound.problem import WindowProblem

#: Over-relaxation of the z and y updates (OSQP's default).
RELAXATION = 1.8

#: Iterations between checks of the certificate, residuals, ρ and limits.
CHECK_EVERY = 25

#: Each block's ρ is rebalanced when the normalised primal/dual residual ratio leaves [1/RHO_TRIGGER,
#: RHO_TRIGGER].
RHO_TRIGGER = 10.0

STATUS_OPTIMAL = "optimal"
STATUS_INFEASIBLE = "infeasible"
STATUS_MAX_ITERATIONS = "max_iterations"
STATUS_TIME_LIMIT = "time_limit"


@dataclass
class Block:
    """One constraint block: values A u = synth(gain · u) at the collocation instants."""

    name: str
    gain: np.ndarray          # (K,) complex, per-bin factor G_b
    lower: np.ndarray         # (M,)
    upper: np.ndarray         # (M,)
    # Farkas bound: for a force feasible for this block, Re Σ conj(u_k) d_k ≤ bound(d)
    pairing_bound: object
    rho: float = 1.0
    r_prim: float = 0.0
    z: np.ndarray = field(default=None)
    y: np.ndarray = field(default=None)
    w: np.ndarray = field(default=None)


@dataclass
class Outcome:
    """Result of :func:`solve_window`.

    Attributes
    ----------
    pto_N : (K,) complex ndarray
        The PTO force amplitudes on the band, N.
    multipliers : dict
        Final multipliers y_b per block name (normalised units, W), for diagnostics.
    status : str
        ``optimal``, ``infeasible``, ``max_iterations`` or ``time_limit``.
    iterations : int
    primal_W : float
        P(u), W.
    dual_bound_W : float
        D(y), W: an upper bound of the collocation problem.
    residual : float
        Largest violation of a limit at the collocation points, fraction of the limit.
    dual_residual : float
        ‖Hu − c + Aᵀy‖∞, W/N.
    solve_s : float
        Wall time, s.
    """

    pto_N: np.ndarray
    multipliers: dict
    status: str
    iterations: int
    primal_W: float
    dual_bound_W: float
    residual: float
    dual_residual: float
    solve_s: float


class _Operators:
    """Synthesis at the collocation instants and its adjoint, on the band's bins."""

    def __init__(self, bins: np.ndarray, m: int) -> None:
        self.bins = bins
        self.m = m
        self.half_m = 0.5 * m
        self._spec = np.zeros(m // 2 + 1, dtype=complex)

    def synth(self, coef: np.ndarray) -> np.ndarray:
        """Re Σ coef_k e^{iω_k t_j}, j = 0 … M−1."""
        spec = self._spec
        spec[self.bins] = coef * self.half_m
        return sfft.irfft(spec, self.m)

    def adjoint(self, values: np.ndarray) -> np.ndarray:
        """Adjoint of :meth:`synth` in the real coordinates (Re, Im) written as complex."""
        return sfft.rfft(values)[self.bins]


@njit(cache=True)
def _update_block(a, z, y, lower, upper, rho, alpha, w):
    """One block's z and y updates in place; ``w`` ← ρ z − y for the next u-update.

    Returns max |a − z|, the block's primal residual. The fused loop does the arithmetic of
    the plain formulas (module docstring) in one pass over the collocation instants.
    """
    r_max = 0.0
    beta = 1.0 - alpha
    for j in range(a.size):
        zh = alpha * a[j] + beta * z[j]
        zn = zh + y[j] / rho
        if zn < lower[j]:
            zn = lower[j]
        elif zn > upper[j]:
            zn = upper[j]
        yj = y[j] + rho * (zh - zn)
        d = abs(a[j] - zn)
        if d > r_max:
            r_max = d
        z[j] = zn
        y[j] = yj
        w[j] = rho * zn - yj
    return r_max


def _box_support(y: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """σ_C(y) = Σ max(y l, y h): the support function of the box."""
    return float(np.sum(np.maximum(y * lower, y * upper)))


def _violation(values: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    return float(max(0.0, np.max(values - upper), np.max(lower - values)))


def solve_window(prob: WindowProblem, blocks: list[Block], m: int, *, gap_tol: float,
                 residual_tol: float, max_iterations: int,
                 time_limit_s: float | None) -> Outcome:
    """Solve the collocation problem of one window (see the module docstring).

    Parameters
    ----------
    prob : WindowProblem
    blocks : list of Block
        The constraint blocks (empty: the unconstrained optimum, in closed form).
    m : int
        Number of collocation instants (each block's arrays have this length).
    gap_tol, residual_tol : float
        Stopping tolerances (relative duality gap; violation as a fraction of the limit).
    max_iterations : int
    time_limit_s : float or None
    """
    start = time.perf_counter()
    h = prob.curvature
    c = prob.linear
    if not blocks:
        u = c / h
        p = float(np.sum(np.real(u * np.conj(c)) - 0.5 * h * np.abs(u) ** 2))
        return Outcome(u, {}, STATUS_OPTIMAL, 0, p, prob.unconstrained_power_W(), 0.0, 0.0,
                       time.perf_counter() - start)
    ops = _Operators(prob.bins, m)
    gain_sq = [ops.half_m * np.abs(b.gain) ** 2 for b in blocks]
    # Start ρ where the constraint terms of the normal matrix match the largest curvature: the
    # adaptive rule below moves it from there.
    scale = float(np.max(sum(gain_sq)))
    rho0 = 0.3 * float(np.max(h)) / scale
    for b in blocks:
        b.rho = rho0
        b.z = np.clip(np.zeros(m), b.lower, b.upper)
        b.y = np.zeros(m)
        b.w = b.rho * b.z - b.y
    alpha = RELAXATION
    status = STATUS_MAX_ITERATIONS
    ref = None        # (iteration, Aᵀy, σ_C(y)) at the start of the infeasibility baseline
    u = np.zeros_like(c)
    p_val = d_val = math.nan
    viol = math.inf
    r_dual = math.inf
    it = 0
    for it in range(1, max_iterations + 1):
        q = h.copy()
        rhs = c.copy()
        for b, g2 in zip(blocks, gain_sq):
            q += b.rho * g2
            rhs += np.conj(b.gain) * ops.adjoint(b.w)
        u = rhs / q
        values = []
        for b in blocks:
            a = ops.synth(b.gain * u)
            values.append(a)
            b.r_prim = _update_block(a, b.z, b.y, b.lower, b.upper, b.rho, alpha, b.w)
        if it % CHECK_EVERY and it != max_iterations:
            continue
        at_y = sum(np.conj(b.gain) * ops.adjoint(b.y) for b in blocks)
        grad = c - at_y
        support = sum(_box_support(b.y, b.lower, b.upper) for b in blocks)
        p_val = float(np.sum(np.real(u * np.conj(c)) - 0.5 * h * np.abs(u) ** 2))
        d_val = float(np.sum(np.abs(grad) ** 2 / (2.0 * h))) + support
        viol = max(_violation(a, b.lower, b.upper) for a, b in zip(values, blocks))
        r_dual = float(np.max(np.abs(h * u - grad)))
        denom = max(abs(d_val), abs(p_val), 1e-300)
        if abs(d_val - p_val) <= gap_tol * denom and viol <= residual_tol:
            status = STATUS_OPTIMAL
            break
        if ref is not None:
            d_at = at_y - ref[1]
            d_support = support - ref[2]
            # Farkas: for any feasible u, δyᵀAu = Re Σ conj(u_k)(Aᵀδy)_k lies below σ_C(δy)
            # and, in modulus, below each block's bound; σ_C(δy) < −bound proves that no
            # feasible u exists. The baseline doubles in length, so a diverging y (which is
            # how ADMM meets an infeasible problem) makes −σ_C(δy) grow past the bound.
            if d_support < 0 and -d_support > min(b.pairing_bound(d_at) for b in blocks):
                status = STATUS_INFEASIBLE
                break
        if ref is None or it >= 2 * ref[0]:
            ref = (it, at_y, support)
        if time_limit_s is not None and time.perf_counter() - start > time_limit_s:
            status = STATUS_TIME_LIMIT
            break
        # OSQP's rule, per block: balance its normalised primal residual against the dual one.
        dual_scale = max(float(np.max(np.abs(h * u))), float(np.max(np.abs(at_y))),
                         float(np.max(np.abs(c))), 1e-300)
        if r_dual > 0:
            for a, b in zip(values, blocks):
                prim_scale = max(float(np.max(np.abs(a))), float(np.max(np.abs(b.z))), 1e-300)
                rp = b.r_prim
                if rp <= 0:
                    continue
                ratio = math.sqrt((rp / prim_scale) / (r_dual / dual_scale))
                if ratio > RHO_TRIGGER or ratio < 1.0 / RHO_TRIGGER:
                    b.rho *= ratio
                    b.w = b.rho * b.z - b.y
    return Outcome(u, {b.name: b.y.copy() for b in blocks}, status, it, p_val, d_val, viol,
                   r_dual, time.perf_counter() - start)
