"""The compiled closed loop: plant, observer, frequency estimator and PTO law in one loop.

The plant is the simulator's (:mod:`wectune.sim._kernel`): the same FOH discretisation, the
same implicit solve of the saturated PTO force (``_solve_pto``) and the same energy quadrature,
written out in the same order, so that with the same gains the results are bit-identical. At
every observer sample the observer (:mod:`wectune.observer._kernel`) corrects its estimate with
the measured x, v (plus seeded noise); at every controller sample (the record's interval) the
frequency estimator steps once on the estimated force (or, with the oracle, on the true one)
and the PTO gains are recomputed from ω̂ by the PTO law (the arithmetic of
:func:`wectune.control.pto_gains`). The gains of controller sample k act from simulation sample
k·factor + delay on: a controller that measures at t_k cannot apply gains computed from that
measurement at t_k itself, so ``delay`` ≥ 1 with the observer; ``delay`` = 0 is allowed with
the oracle (whose input does not depend on the motion), which is the open-loop simulator's
timing.

Estimator codes: 0 EKF, 1 FLL, 2 online HHT (their compiled steps are called one sample at a
time; their state arrays persist, so the sequence of estimates is the one their own batch call
gives on the same input). Controller codes: 0 passive, 1 reactive, 2 passive-opt,
3 reactive-opt, 4 reactive-total, 5 reactive-soft; the constraint-aware laws (2, 3) read the
estimator's amplitude at the same sample (:mod:`wectune.control._laws`, the arithmetic of
:func:`wectune.control.pto_gains`), and the saturation mode of the PTO force is the
controller's (:data:`wectune.control.SATURATION`).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from wectune.control._laws import passive_optimum, reactive_optimum
from wectune.estimators import _hht_online
from wectune.estimators.ekf import ekf_step
from wectune.estimators.fll import fll_kernel
from wectune.observer import _kernel as obs
from wectune.sim._kernel import (ACC_E_ABSORBED, ACC_E_EXCITATION, ACC_E_RADIATED,
                                 ACC_E_REACTIVE, ACC_E_REACTIVE_GROSS, ACC_MAX_FORCE,
                                 ACC_MAX_POWER, ACC_MAX_V, ACC_MAX_X, ACC_N_OVER_STROKE,
                                 ACC_N_SAT_DAMPING, ACC_N_SAT_SPRING, N_ACC, STATUS_DIVERGED,
                                 SAT_PER_TERM, STATUS_OK, solve_pto)

EST_EKF, EST_FLL, EST_HHT = 0, 1, 2
CTRL_PASSIVE, CTRL_REACTIVE = 0, 1
CTRL_PASSIVE_OPT, CTRL_REACTIVE_OPT, CTRL_REACTIVE_TOTAL, CTRL_REACTIVE_SOFT = 2, 3, 4, 5
#: controller name -> code
CTRL_CODES = {"passive": CTRL_PASSIVE, "reactive": CTRL_REACTIVE,
              "passive-opt": CTRL_PASSIVE_OPT, "reactive-opt": CTRL_REACTIVE_OPT,
              "reactive-total": CTRL_REACTIVE_TOTAL, "reactive-soft": CTRL_REACTIVE_SOFT}
N_TS = 6


@njit(cache=True)
def interp(x, xp, fp):
    """np.interp(x, xp, fp) for a scalar inside [xp[0], xp[-1]], with numpy's arithmetic."""
    n = xp.size
    if x >= xp[n - 1]:
        return fp[n - 1]
    if x <= xp[0]:
        return fp[0]
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if xp[mid] <= x:
            lo = mid
        else:
            hi = mid
    if xp[lo] == x:
        return fp[lo]
    slope = (fp[lo + 1] - fp[lo]) / (xp[lo + 1] - xp[lo])
    return slope * (x - xp[lo]) + fp[lo]


@njit(cache=True)
def gains(code, w, grid, added_mass, damping, mass, stiffness, amp=0.0, fmax=np.inf,
          xmax=np.inf):
    """(Bp, Sp, binding) of the PTO law at ω already clamped to the grid (pto_gains'
    arithmetic); ``amp`` (N), ``fmax`` (N) and ``xmax`` (m) are read by the constraint-aware
    laws only."""
    a = interp(w, grid, added_mass)
    b = interp(w, grid, damping)
    if code == CTRL_PASSIVE or code == CTRL_PASSIVE_OPT:
        reactance = w * (mass + a) - stiffness / w
        bp = math.hypot(b, reactance)
        if code == CTRL_PASSIVE:
            return bp, 0.0, 0
        bp, bd = passive_optimum(b, reactance, bp, abs(amp), fmax, w * xmax)
        return bp, 0.0, bd
    sp = w * w * (mass + a) - stiffness
    if code == CTRL_REACTIVE_OPT:
        reactance = w * (mass + a) - stiffness / w
        bp, sp, bd = reactive_optimum(w, b, reactance, sp, abs(amp), fmax, w * xmax)
        return bp, sp, bd
    return b, sp, 0


@njit(cache=True)
def _estimate(method, y, first, dt, ekf_x, ekf_p, ekf_q, ekf_r, ekf_lo, ekf_hi, ekf_scale,
              ekf_tau, ekf_aux, fll_state, fll_kappa, fll_gamma, fll_gain, fll_tau, fll_scale,
              fll_lo, fll_hi, hht_hist, hht_ip, hht_fp, hht_ist, hht_fst, hht_kh, buf, o1, o2,
              o3, e_t, e_m, e_k):
    """One estimator step; ``first`` applies the first-sample part of the estimator's reset.
    Returns ω̂ (rad/s), or NaN if the estimator's state became non-finite."""
    if method == EST_EKF:
        if first:
            if ekf_scale > 0.0:
                ekf_x[0] = y / ekf_scale
            elif y != 0.0:
                ekf_x[0] = math.copysign(1.0 / math.sqrt(2.0), y)
            else:
                ekf_x[0] = 0.0
        if ekf_step(y, dt, ekf_x, ekf_p, ekf_q, ekf_r, ekf_lo, ekf_hi, ekf_scale, ekf_tau,
                    ekf_aux, e_t, e_m, e_k, o3):
            return o3[0]
        return math.nan
    if method == EST_FLL:
        if first:
            fll_state[3] = y / fll_scale
        buf[0] = y
        bad = fll_kernel(buf, dt, fll_state, fll_kappa, fll_gamma, fll_gain, fll_tau,
                         fll_scale, fll_lo, fll_hi, o1, o2, o3)
        return o1[0] if bad < 0 else math.nan
    return _hht_online.step(y, hht_hist, hht_ip, hht_fp, hht_ist, hht_fst, hht_kh)


@njit(cache=True)
def _amplitude(method, o2, o3, hht_fst):
    """The amplitude the estimator gave with its last estimate (input units)."""
    if method == EST_EKF:
        return o3[1]
    if method == EST_FLL:
        return o2[0]
    return hht_fst[1]


@njit(cache=True)
def _tune(k, wk, w_lo, w_hi, ctrl, grid, added_mass, damping, mass, stiffness, omega_out,
          bp_out, sp_out, amp, fmax, xmax, bind_out):
    """Controller sample k: the estimate clamped to the grid and the gains at it; returns 1
    when the estimate was clamped."""
    clamped = 0
    if wk < w_lo:
        wk = w_lo
        clamped = 1
    elif wk > w_hi:
        wk = w_hi
        clamped = 1
    omega_out[k] = wk
    if not math.isfinite(amp):
        amp = 0.0
    bpk, spk, bd = gains(ctrl, wk, grid, added_mass, damping, mass, stiffness, amp, fmax,
                         xmax)
    bp_out[k] = bpk
    sp_out[k] = spk
    bind_out[0] += 1 if bd != 0 else 0
    return clamped


@njit(cache=True)
def run(phi, g0, g1, c_rad, fe, factor, delay, dt, fmax, x_limit, x_stroke,
        ctrl, sat_mode, xmax_design, amp_scale, bind_out, grid, added_mass, damping, mass, stiffness, w_lo, w_hi,
        method, oracle, fe_ctrl, dt_ctrl,
        ekf_x, ekf_p, ekf_q, ekf_r, ekf_lo, ekf_hi, ekf_scale, ekf_tau, ekf_aux,
        fll_state, fll_kappa, fll_gamma, fll_gain, fll_tau, fll_scale, fll_lo, fll_hi,
        hht_hist, hht_ip, hht_fp, hht_ist, hht_fst, hht_kh,
        obs_steps, noise, o_bb, o_be, o_ee, o_gain, o_row, o_phi, o_g0, o_g1,
        omega_out, bp_out, sp_out, fe_hat_out, ts_out):
    """Integrate the closed loop from rest (see the module docstring).

    ``sat_mode`` is the saturation mode of the PTO force (``_kernel.SAT_*``), ``xmax_design``
    the excursion limit of a constraint-aware law (m), ``amp_scale`` its amplitude scale (it
    designs for amp_scale × the estimated amplitude), ``bind_out[0]`` counts the updates at
    which a limit changed its gains.

    Returns
    -------
    status, n_done, acc, state, n_ctrl_done, n_clamped, est_failed
        As :func:`wectune.sim._kernel.run`, plus the controller samples processed, the ω̂
        values clamped to the database grid, and 1 if the estimator diverged (the run stops).
    """
    n = phi.shape[0]
    N = fe.shape[0]
    want_ts = ts_out.shape[1] == N
    s = np.zeros(n)
    w = np.zeros(n)
    nb_o = o_bb.shape[0]
    xh = np.zeros(nb_o + o_be.shape[1])
    r_o = np.zeros(nb_o)
    tmp_o = np.zeros(nb_o + o_be.shape[1])
    buf = np.zeros(1)
    o1 = np.zeros(1)
    o2 = np.zeros(1)
    o3 = np.zeros(3)
    e_t = np.empty((3, 3))
    e_m = np.empty((3, 3))
    e_k = np.empty(3)
    acc = np.zeros(N_ACC)
    e_abs = 0.0
    e_rea = 0.0
    e_rea_gross = 0.0
    e_exc = 0.0
    e_rad = 0.0
    max_pw = 0.0
    max_f = 0.0
    max_x = 0.0
    max_v = 0.0
    n_sat_d = 0.0
    n_sat_s = 0.0
    n_over = 0.0
    fd = 0.0
    fs = 0.0
    q = 0.0
    u = fe[0]
    p_d = 0.0
    p_s = 0.0
    p_e = 0.0
    p_r = 0.0
    if want_ts:
        for j in range(N_TS):
            ts_out[j, 0] = 0.0
    dt_half = 0.5 * dt
    status = STATUS_OK
    n_done = N
    n_ctrl = omega_out.shape[0]
    k_done = 0            # controller samples processed
    k_obs = 0             # observer samples processed
    fe_hat = 0.0
    n_clamped = 0
    est_failed = 0
    for j in range(N):
        # --- the state at sample j is final: measure, observe, estimate ---
        if j % obs_steps == 0:
            fe_hat = obs.update(xh, r_o, k_obs > 0, o_bb, o_be, o_ee, o_gain, o_row,
                                s[0] + noise[k_obs, 0], s[1] + noise[k_obs, 1], tmp_o)
            fe_hat_out[k_obs] = fe_hat
            k_obs += 1
        if j % factor == 0 and k_done == j // factor and k_done < n_ctrl:
            y = fe_ctrl[k_done] if oracle else fe_hat
            wk = _estimate(method, y, k_done == 0, dt_ctrl, ekf_x, ekf_p, ekf_q, ekf_r,
                           ekf_lo, ekf_hi, ekf_scale, ekf_tau, ekf_aux, fll_state, fll_kappa,
                           fll_gamma, fll_gain, fll_tau, fll_scale, fll_lo, fll_hi, hht_hist,
                           hht_ip, hht_fp, hht_ist, hht_fst, hht_kh, buf, o1, o2, o3,
                           e_t, e_m, e_k)
            if not math.isfinite(wk):
                est_failed = 1
                status = STATUS_DIVERGED
                n_done = j + 1
                break
            n_clamped += _tune(k_done, wk, w_lo, w_hi, ctrl, grid, added_mass, damping, mass,
                               stiffness, omega_out, bp_out, sp_out,
                               _amplitude(method, o2, o3, hht_fst) * amp_scale, fmax,
                               xmax_design, bind_out)
            k_done += 1
        if j == N - 1:
            break
        # --- step to sample j + 1 with the gains of controller sample (j + 1 − delay) // f ---
        i = j + 1
        if delay == 0 and i % factor == 0 and k_done == i // factor and k_done < n_ctrl:
            # oracle timing of the open-loop simulator: the estimate of t_k acts at t_k
            y = fe_ctrl[k_done]
            wk = _estimate(method, y, k_done == 0, dt_ctrl, ekf_x, ekf_p, ekf_q, ekf_r,
                           ekf_lo, ekf_hi, ekf_scale, ekf_tau, ekf_aux, fll_state, fll_kappa,
                           fll_gamma, fll_gain, fll_tau, fll_scale, fll_lo, fll_hi, hht_hist,
                           hht_ip, hht_fp, hht_ist, hht_fst, hht_kh, buf, o1, o2, o3,
                           e_t, e_m, e_k)
            if not math.isfinite(wk):
                est_failed = 1
                status = STATUS_DIVERGED
                n_done = i
                break
            n_clamped += _tune(k_done, wk, w_lo, w_hi, ctrl, grid, added_mass, damping, mass,
                               stiffness, omega_out, bp_out, sp_out,
                               _amplitude(method, o2, o3, hht_fst) * amp_scale, fmax,
                               xmax_design, bind_out)
            k_done += 1
        kg = (i - delay) // factor if i >= delay else 0
        if kg > n_ctrl - 1:
            kg = n_ctrl - 1
        bp = bp_out[kg]
        sp = sp_out[kg]
        fe1 = fe[i]
        for a in range(n):
            acc_a = g0[a] * u + g1[a] * fe1
            for b in range(n):
                acc_a += phi[a, b] * s[b]
            w[a] = acc_a
        q_prev = q
        q, fd, fs, sat_t = solve_pto(w[0], w[1], g1[0], g1[1], bp, sp, fmax, sat_mode)
        for a in range(n):
            s[a] = w[a] + g1[a] * q
        x = s[0]
        v = s[1]
        if not (abs(x) <= x_limit and np.isfinite(v)):
            status = STATUS_DIVERGED
            n_done = i
            break
        u = fe1 + q
        conv = 0.0
        for a in range(2, n):
            conv += c_rad[a] * s[a]
        p_d1 = -fd * v
        p_s1 = -fs * v
        p_e1 = fe1 * v
        p_r1 = conv * v
        e_abs += dt_half * (p_d + p_d1)
        e_rea += dt_half * (p_s + p_s1)
        e_rea_gross += dt_half * (abs(p_s) + abs(p_s1))
        e_exc += dt_half * (p_e + p_e1)
        e_rad += dt_half * (p_r + p_r1)
        p_d = p_d1
        p_s = p_s1
        p_e = p_e1
        p_r = p_r1
        pw = abs(p_d1 + p_s1)
        if pw > max_pw:
            max_pw = pw
        f = abs(q)
        if f > max_f:
            max_f = f
        if abs(x) > max_x:
            max_x = abs(x)
        if abs(v) > max_v:
            max_v = abs(v)
        if sat_mode == SAT_PER_TERM:
            if abs(fd) >= fmax:
                n_sat_d += 1.0
            if abs(fs) >= fmax:
                n_sat_s += 1.0
        else:
            n_sat_d += sat_t
        if abs(x) > x_stroke:
            n_over += 1.0
        if want_ts:
            ts_out[0, i] = x
            ts_out[1, i] = v
            ts_out[2, i] = fd
            ts_out[3, i] = fs
            ts_out[4, i] = e_abs
            ts_out[5, i] = e_rea
        # the observer's model of the response to the PTO force it applied (known)
        obs.forced_step(r_o, o_phi, o_g0, o_g1, q_prev, q, tmp_o)
    acc[ACC_E_ABSORBED] = e_abs
    acc[ACC_E_REACTIVE] = e_rea
    acc[ACC_E_REACTIVE_GROSS] = e_rea_gross
    acc[ACC_E_EXCITATION] = e_exc
    acc[ACC_E_RADIATED] = e_rad
    acc[ACC_MAX_POWER] = max_pw
    acc[ACC_MAX_FORCE] = max_f
    acc[ACC_MAX_X] = max_x
    acc[ACC_MAX_V] = max_v
    acc[ACC_N_SAT_DAMPING] = n_sat_d
    acc[ACC_N_SAT_SPRING] = n_sat_s
    acc[ACC_N_OVER_STROKE] = n_over
    return status, n_done, acc, s, k_done, n_clamped, est_failed
