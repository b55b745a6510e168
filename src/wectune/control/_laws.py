"""Compiled per-update arithmetic of the constraint-aware PTO laws (docs/physics.md,
"Constraint-aware tuning").

At one update the controller knows ω̂, the estimated excitation force amplitude F̂ and the
body's A(ω̂), B(ω̂). For a monochromatic wave of that frequency and amplitude (phase reference:
F̂ real) the body's velocity phasor is ``V = F̂ / (Zi + Zp)`` with the intrinsic impedance
``Zi = B + iX``, ``X = ω(m + A) − S/ω``, and the PTO impedance ``Zp = Bp − i Sp/ω``
(``fp = −Bp ẋ − Sp x``). The absorbed power, the PTO force and the excursion amplitudes are

    P = ½ Re(F̂ V*) − ½ B |V|² = |F̂|²/(8B) − ½ B |V − F̂/(2B)|²,
    |Fp| = |F̂ − Zi V|,     |X| = |V| / ω.

The reactive law maximises P over V (any V is reached by some Bp ≥ 0, Sp ∈ ℝ) subject to
|Fp| ≤ Fmax (a disc centred on the free response F̂/Zi, radius Fmax/|Zi|) and |V| ≤ ω Xmax
(a disc centred on 0): P is a concave quadratic centred on V0 = F̂/(2B), so the optimum is the
Euclidean projection of V0 onto the intersection of two discs, in closed form. The passive law
(Sp = 0) maximises P over Bp ≥ 0 alone: P rises up to Bp = |Zi| and falls after, |Fp| rises and
|V| falls with Bp, so the optimum is |Zi| clipped to the interval the two limits allow.

These functions are called at every controller update, inside the open-loop schedule
(:func:`wectune.control.pto_gains`) and inside the compiled closed loop, so both use the same
arithmetic.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _inside(re, im, c_re, c_im, r):
    d_re = re - c_re
    d_im = im - c_im
    return d_re * d_re + d_im * d_im <= r * r * (1.0 + 1e-12)


@njit(cache=True)
def reactive_optimum(w, b, reactance, sp_rc, amp, fmax, vmax):
    """(Bp, Sp, binding) of the reactive law at one update.

    Parameters
    ----------
    w : float
        Frequency, rad/s (> 0).
    b, reactance : float
        B(ω) (N s/m, > 0) and X = ω(m + A) − S/ω (N s/m).
    sp_rc : float
        The paper's RC stiffness ω²(m + A) − S (N/m), returned as it is when no limit binds
        (so that the unconstrained law is the paper's RC bit for bit).
    amp : float
        Estimated excitation force amplitude, N (≥ 0).
    fmax : float
        Limit of the PTO force amplitude, N (``inf``: none).
    vmax : float
        Limit of the velocity amplitude, m/s (ω Xmax; ``inf``: none).

    Returns
    -------
    bp, sp : float
        PTO damping (N s/m) and stiffness (N/m).
    binding : int
        0 unconstrained optimum (the paper's RC), 1 force limit, 2 stroke limit, 3 both,
        4 the limits cannot both hold at this amplitude (the force limit is kept, the
        excursion made as small as it allows).
    """
    rc_sp = sp_rc
    # V0 = F / (2B) is real with the force as phase reference.
    p_re = amp / (2.0 * b)
    if not (amp > 0.0):
        return b, rc_sp, 0
    z2 = b * b + reactance * reactance
    # disc 1 (force): centre F / Zi = F (B − iX) / |Zi|², radius Fmax / |Zi|
    c_re = amp * b / z2
    c_im = -amp * reactance / z2
    r1 = fmax / math.sqrt(z2)
    in1 = _inside(p_re, 0.0, c_re, c_im, r1)
    in2 = p_re <= vmax * (1.0 + 1e-12)
    if in1 and in2:
        return b, rc_sp, 0
    v_re = p_re
    v_im = 0.0
    binding = 0
    found = False
    # projection on disc 1 alone
    if not in1:
        d_re = p_re - c_re
        d_im = -c_im
        d = math.hypot(d_re, d_im)
        q_re = c_re + r1 * d_re / d
        q_im = c_im + r1 * d_im / d
        if q_re * q_re + q_im * q_im <= vmax * vmax * (1.0 + 1e-12):
            v_re, v_im, binding, found = q_re, q_im, 1, True
    # projection on disc 2 alone
    if not found and not in2:
        q_re = vmax
        q_im = 0.0
        if _inside(q_re, q_im, c_re, c_im, r1):
            v_re, v_im, binding, found = q_re, q_im, 2, True
    if not found:
        # both limits bind: the optimum is a crossing of the two circles, the one nearer V0
        dc = math.hypot(c_re, c_im)
        if dc > r1 + vmax or dc < abs(r1 - vmax):
            # no crossing (the discs do not meet): keep the force limit, smallest motion
            v_re = c_re - r1 * c_re / dc
            v_im = c_im - r1 * c_im / dc
            binding = 4
        else:
            a = (vmax * vmax - r1 * r1 + dc * dc) / (2.0 * dc)
            h = math.sqrt(max(vmax * vmax - a * a, 0.0))
            u_re = c_re / dc
            u_im = c_im / dc
            x1_re = a * u_re - h * u_im
            x1_im = a * u_im + h * u_re
            x2_re = a * u_re + h * u_im
            x2_im = a * u_im - h * u_re
            d1 = (x1_re - p_re) ** 2 + x1_im * x1_im
            d2 = (x2_re - p_re) ** 2 + x2_im * x2_im
            if d1 <= d2:
                v_re, v_im = x1_re, x1_im
            else:
                v_re, v_im = x2_re, x2_im
            binding = 3
    # Zp = F / V − Zi ;  Bp = Re Zp, Sp = −ω Im Zp
    v2 = v_re * v_re + v_im * v_im
    zp_re = amp * v_re / v2 - b
    zp_im = -amp * v_im / v2 - reactance
    bp = zp_re if zp_re > 0.0 else 0.0
    return bp, -w * zp_im, binding


@njit(cache=True)
def passive_optimum(b, reactance, bp_pc, amp, fmax, vmax):
    """(Bp, binding) of the passive law at one update (arguments as :func:`reactive_optimum`;
    ``bp_pc`` the paper's PC damping |Zi|, returned as it is when no limit binds).

    Bp = |Zi| (the paper's PC) clipped to [B_x, B_f]: B_f the largest damping whose force
    amplitude stays within Fmax, B_x the smallest whose velocity amplitude stays within vmax;
    when B_x > B_f the force limit is kept (binding 4).
    """
    bp = bp_pc
    if not (amp > 0.0):
        return bp, 0
    z2 = b * b + reactance * reactance
    b_f = math.inf
    if amp > fmax:
        # Bp F = Fmax sqrt((B + Bp)² + X²): the positive root of a quadratic in Bp
        f2 = fmax * fmax
        den = amp * amp - f2
        b_f = (f2 * b + fmax * math.sqrt(f2 * b * b + den * z2)) / den
    b_x = 0.0
    if vmax < math.inf:
        need = (amp / vmax) ** 2 - reactance * reactance
        if need > 0.0:
            b_x = math.sqrt(need) - b
    if b_x > b_f:
        return b_f, 4
    if bp > b_f:
        return b_f, 1
    if bp < b_x:
        return b_x, 2
    return bp, 0


@njit(cache=True)
def reactive_optimum_many(w, b, reactance, sp_rc, amp, fmax, xmax, bp_out, sp_out, bind_out):
    """:func:`reactive_optimum` over arrays (vmax = ω Xmax)."""
    for k in range(w.size):
        vmax = w[k] * xmax
        bp, sp, bd = reactive_optimum(w[k], b[k], reactance[k], sp_rc[k], amp[k], fmax, vmax)
        bp_out[k] = bp
        sp_out[k] = sp
        bind_out[k] = bd


@njit(cache=True)
def passive_optimum_many(w, b, reactance, bp_pc, amp, fmax, xmax, bp_out, bind_out):
    """:func:`passive_optimum` over arrays (vmax = ω Xmax)."""
    for k in range(w.size):
        vmax = w[k] * xmax
        bp, bd = passive_optimum(b[k], reactance[k], bp_pc[k], amp[k], fmax, vmax)
        bp_out[k] = bp
        bind_out[k] = bd


def _warm() -> None:
    """Compile (or load) the kernels once, outside any timed section."""
    one = np.ones(1)
    reactive_optimum_many(one, one, one, one, one, 1.0, 1.0, np.zeros(1), np.zeros(1),
                          np.zeros(1, dtype=np.int64))
    passive_optimum_many(one, one, one, one, one, 1.0, 1.0, np.zeros(1),
                         np.zeros(1, dtype=np.int64))
