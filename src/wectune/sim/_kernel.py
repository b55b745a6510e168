"""The compiled step loop of the Cummins integrator.

State ``s = [x, ẋ, z]`` (heave position, velocity, radiation states). The linear part
(body, hydrostatics, radiation state-space) is discretised exactly for an input force that is
linear between samples (first-order hold, FOH):

    s[k+1] = Φ s[k] + Γ0 u[k] + Γ1 u[k+1],     u = fe + fp.

The PTO force at the new sample, ``fp[k+1] = fp(s[k+1])``, depends on the new state, so each
step solves that scalar equation exactly instead of using the previous step's force (which
would be one step late and cost an order of accuracy). With ``w = Φ s[k] + Γ0 u[k] + Γ1 fe[k+1]``
the new state is ``s[k+1] = w + Γ1 q`` with ``q = fp[k+1]``; each PTO term
``sat(−Bp ẋ)`` and ``sat(−Sp x)`` is piecewise linear in ``q`` and the equation has one root,
found by trying the unsaturated case first and then the saturated ones.

Three saturation modes (``SAT_*``): the paper's, each term clipped to ±Fmax on its own (the
total may reach 2 Fmax); the total force clipped to ±Fmax with both terms scaled by the same
factor (their ratio, and so the law's phase, is kept); and a soft limiter of the total,
``fp = Fmax tanh(f/Fmax)`` with ``f = −Bp ẋ − Sp x``, both terms again scaled together. In
every mode the PTO force is a monotone function of the state, so the implicit equation for
``q`` has one root.

Energies are integrated with the trapezoidal rule on the same samples (second order, like the
FOH treatment of the PTO force).
"""
from __future__ import annotations

import numpy as np
from numba import njit

#: Indices of the accumulator array returned by :func:`run`.
ACC_E_ABSORBED = 0      # ∫ −f_damping ẋ dt, J
ACC_E_REACTIVE = 1      # ∫ −f_spring ẋ dt (net), J
ACC_E_REACTIVE_GROSS = 2  # ∫ |f_spring ẋ| dt, J
ACC_E_EXCITATION = 3    # ∫ fe ẋ dt, J
ACC_E_RADIATED = 4      # ∫ (C z) ẋ dt, J
ACC_MAX_POWER = 5       # max |fp ẋ|, W
ACC_MAX_FORCE = 6       # max |fp|, N
ACC_MAX_X = 7           # max |x|, m
ACC_MAX_V = 8           # max |ẋ|, m/s
ACC_N_SAT_DAMPING = 9   # samples where the damping term is saturated
ACC_N_SAT_SPRING = 10   # samples where the spring term is saturated
ACC_N_OVER_STROKE = 11  # samples where |x| exceeds the stroke limit
N_ACC = 12

STATUS_OK = 0
STATUS_DIVERGED = 1

#: Saturation modes of the PTO force (see the module docstring).
SAT_PER_TERM = 0
SAT_TOTAL = 1
SAT_SOFT = 2


@njit(cache=True)
def _sat(f, fmax):
    if f > fmax:
        return fmax
    if f < -fmax:
        return -fmax
    return f


@njit(cache=True)
def _solve_pto(wx, wv, gx, gv, bp, sp, fmax):
    """Root q of q = sat(−bp (wv + gv q)) + sat(−sp (wx + gx q)); returns (q, fd, fs)."""
    # Mode 0: term linear; +1 / −1: term saturated at +fmax / −fmax.
    for md in (0, 1, -1):
        for ms in (0, 1, -1):
            den = 1.0
            rhs = 0.0
            if md == 0:
                den += bp * gv
                rhs -= bp * wv
            else:
                rhs += md * fmax
            if ms == 0:
                den += sp * gx
                rhs -= sp * wx
            else:
                rhs += ms * fmax
            q = rhs / den
            fd_lin = -bp * (wv + gv * q)
            fs_lin = -sp * (wx + gx * q)
            tol = 1e-9 * fmax
            ok_d = (abs(fd_lin) <= fmax + tol) if md == 0 else (md * fd_lin >= fmax - tol)
            ok_s = (abs(fs_lin) <= fmax + tol) if ms == 0 else (ms * fs_lin >= fmax - tol)
            if ok_d and ok_s:
                fd = _sat(fd_lin, fmax) if md == 0 else md * fmax
                fs = _sat(fs_lin, fmax) if ms == 0 else ms * fmax
                return fd + fs, fd, fs
    # Unreachable for a monotone equation; a fixed-point pass keeps the loop safe regardless.
    q = 0.0
    fd = 0.0
    fs = 0.0
    for _ in range(50):
        fd = _sat(-bp * (wv + gv * q), fmax)
        fs = _sat(-sp * (wx + gx * q), fmax)
        q = fd + fs
    return q, fd, fs


@njit(cache=True)
def _solve_pto_total(wx, wv, gx, gv, bp, sp, fmax, mode):
    """Root q of q = lim(−bp (wv + gv q) − sp (wx + gx q)) with lim the total clip
    (``SAT_TOTAL``) or ``fmax tanh(·/fmax)`` (``SAT_SOFT``); both terms scaled by q / f.
    Returns (q, fd, fs, saturated) with saturated 1 where the limit acts (clip: |q| = fmax;
    soft: the unlimited force exceeds fmax)."""
    # The unlimited root with the arithmetic of _solve_pto's unsaturated mode, so that a
    # step where the limit does not act is the paper's step bit for bit.
    den = 1.0
    den += bp * gv
    rhs = 0.0
    rhs -= bp * wv
    den += sp * gx
    rhs -= sp * wx
    q0 = rhs / den
    fd0 = -bp * (wv + gv * q0)
    fs0 = -sp * (wx + gx * q0)
    if not (fmax < np.inf):
        return fd0 + fs0, fd0, fs0, 0
    if mode == SAT_TOTAL and abs(fd0 + fs0) <= fmax:
        return fd0 + fs0, fd0, fs0, 0
    # f(q) = a − c q is the unlimited total force once the new state is w + Γ1 q.
    a = -bp * wv - sp * wx
    c = bp * gv + sp * gx
    q_lin = a / (1.0 + c)
    if mode == SAT_TOTAL:
        if q_lin > 0.0:
            q = fmax
            sat = 1
        else:
            q = -fmax
            sat = 1
    else:
        # Newton on g(q) = q − F tanh((a − c q)/F): g' = 1 + c sech² > 0 (|c| ≪ 1).
        q = fmax * np.tanh(q_lin / fmax)
        for _ in range(30):
            th = np.tanh((a - c * q) / fmax)
            g = q - fmax * th
            dg = 1.0 + c * (1.0 - th * th)
            step = g / dg
            q -= step
            if abs(step) <= 1e-13 * fmax:
                break
        sat = 1 if abs(a - c * q) > fmax else 0
    fd_lin = -bp * (wv + gv * q)
    fs_lin = -sp * (wx + gx * q)
    f_lin = fd_lin + fs_lin
    # both terms scaled by the same factor q / f; the total stays q exactly (within ±Fmax)
    # and a term that is zero stays exactly zero
    if fs_lin == 0.0:
        return q, q, 0.0, sat
    if fd_lin == 0.0:
        return q, 0.0, q, sat
    fd = fd_lin * (q / f_lin)
    return q, fd, q - fd, sat


@njit(cache=True)
def solve_pto(wx, wv, gx, gv, bp, sp, fmax, mode):
    """The PTO force of a step in saturation mode ``mode``: (q, fd, fs, saturated total)."""
    if mode == SAT_PER_TERM:
        q, fd, fs = _solve_pto(wx, wv, gx, gv, bp, sp, fmax)
        return q, fd, fs, 0
    return _solve_pto_total(wx, wv, gx, gv, bp, sp, fmax, mode)


@njit(cache=True)
def run(phi, g0, g1, c_rad, fe, bp, sp, dt, fmax, x_limit, x_stroke, ts_out, mode):
    """Integrate the Cummins equation with a PTO from rest.

    Parameters
    ----------
    phi : (n, n) float64
        State transition matrix exp(A dt).
    g0, g1 : (n,) float64
        FOH input vectors for u[k] and u[k+1] (input in N).
    c_rad : (n,) float64
        Row giving the convolution term C z from the full state (zeros on x, ẋ).
    fe : (N,) float64
        Excitation force at the samples, N.
    bp, sp : (N,) float64
        PTO damping (N s/m) and stiffness (N/m) at the samples.
    dt : float
        Time step, s (only for the energy quadrature; Φ, Γ0, Γ1 already contain it).
    fmax : float
        Saturation of each PTO term (``SAT_PER_TERM``) or of the total force, N (``inf``
        for none).
    x_limit : float
        |x| above which the run is declared diverged, m.
    x_stroke : float
        Stroke limit, m: samples with |x| above it are counted (``inf`` for none).
    ts_out : (6, N) or (6, 0) float64
        If it has N columns, filled with x, ẋ, f_damping, f_spring, cumulative absorbed
        energy and cumulative net reactive energy.
    mode : int
        Saturation mode (``SAT_*``). With ``SAT_TOTAL`` / ``SAT_SOFT`` the steps where the
        total force is limited are counted as damping saturations.

    Returns
    -------
    status : int
        STATUS_OK or STATUS_DIVERGED.
    n_done : int
        Number of samples integrated (N when OK).
    acc : (N_ACC,) float64
        Accumulated energies and extrema (see the ACC_* indices).
    state : (n,) float64
        The last state integrated.
    """
    n = phi.shape[0]
    N = fe.shape[0]
    want_ts = ts_out.shape[1] == N
    s = np.zeros(n)
    w = np.zeros(n)
    acc = np.zeros(N_ACC)
    # Accumulators live in locals (registers) during the loop and go to ``acc`` on return;
    # the arithmetic and its order are those of the plain formulas, so results do not change.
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
    # Sample 0: at rest, the PTO force is zero.
    fd = 0.0
    fs = 0.0
    u = fe[0]
    p_d = 0.0
    p_s = 0.0
    p_e = 0.0
    p_r = 0.0
    if want_ts:
        for j in range(6):
            ts_out[j, 0] = 0.0
    dt_half = 0.5 * dt
    status = STATUS_OK
    n_done = N
    for k in range(N - 1):
        fe1 = fe[k + 1]
        for i in range(n):
            acc_i = g0[i] * u + g1[i] * fe1
            for j in range(n):
                acc_i += phi[i, j] * s[j]
            w[i] = acc_i
        q, fd, fs, sat_t = solve_pto(w[0], w[1], g1[0], g1[1], bp[k + 1], sp[k + 1], fmax,
                                     mode)
        for i in range(n):
            s[i] = w[i] + g1[i] * q
        x = s[0]
        v = s[1]
        if not (abs(x) <= x_limit and np.isfinite(v)):
            status = STATUS_DIVERGED
            n_done = k + 1
            break
        u = fe1 + q
        conv = 0.0
        for i in range(2, n):
            conv += c_rad[i] * s[i]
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
        if mode == SAT_PER_TERM:
            if abs(fd) >= fmax:
                n_sat_d += 1.0
            if abs(fs) >= fmax:
                n_sat_s += 1.0
        else:
            n_sat_d += sat_t
        if abs(x) > x_stroke:
            n_over += 1.0
        if want_ts:
            ts_out[0, k + 1] = x
            ts_out[1, k + 1] = v
            ts_out[2, k + 1] = fd
            ts_out[3, k + 1] = fs
            ts_out[4, k + 1] = e_abs
            ts_out[5, k + 1] = e_rea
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
    return status, n_done, acc, s


@njit(cache=True)
def run_batch(phi, g0, g1, c_rad, fe, hold, bp_in, sp_in, dt, fmax, x_limit, x_stroke, mode):
    """Integrate R runs that share the body and the excitation force, in one pass.

    Each run is integrated with exactly the arithmetic of :func:`run` (same operations in the
    same order), so its results are bit-identical to a :func:`run` call with the same
    inputs. The runs are laid out along the last axis and every per-step loop runs over
    them innermost, so the compiler vectorises the state update, the unsaturated PTO solve
    and the energy quadrature across runs (SIMD); only the rare saturated PTO solves and
    divergences take a scalar path (benchmarks/README.md has the cost against :func:`run`
    calls).

    Parameters
    ----------
    phi, g0, g1, c_rad : as for :func:`run`
    fe : (N,) float64
        Excitation force on the simulation grid, N.
    hold : (N,) int64
        Index into the gain arrays of the gain sample held at each simulation sample.
    bp_in, sp_in : (M, R) float64
        PTO damping (N s/m) and stiffness (N/m) of each run on the gains' own grid.
    dt : float
        Time step, s.
    fmax : (R,) float64
        Saturation of each PTO term per run, N (``inf`` for none).
    x_limit : float
        |x| above which a run is declared diverged, m.
    x_stroke : float
        Stroke limit, m: samples with |x| above it are counted (``inf`` for none).
    mode : (R,) int64
        Saturation mode of each run (``SAT_*``); runs not in ``SAT_PER_TERM`` take the
        scalar path whenever their force is limited.

    Returns
    -------
    status : (R,) int64
    n_done : (R,) int64
    acc : (R, N_ACC) float64
    state : (n, R) float64
        As for :func:`run`, one per run. A diverged run's values are those at its divergence;
        it is then restarted from rest (results discarded) so its numbers stay finite and do
        not slow the others.
    """
    n = phi.shape[0]
    N = fe.shape[0]
    R = bp_in.shape[1]
    s = np.zeros((n, R))
    w = np.zeros((n, R))
    u = np.empty(R)
    q = np.zeros(R)
    fdv = np.zeros(R)
    fsv = np.zeros(R)
    satv = np.zeros(R)
    trouble = np.zeros(R, np.bool_)
    active = np.ones(R, np.bool_)
    status = np.zeros(R, np.int64)
    n_done = np.full(R, N, np.int64)
    state = np.zeros((n, R))
    a = np.zeros((N_ACC, R))      # accumulators, run innermost (vectorised)
    acc = np.zeros((R, N_ACC))
    p_d = np.zeros(R)
    p_s = np.zeros(R)
    p_e = np.zeros(R)
    p_r = np.zeros(R)
    conv = np.zeros(R)
    for r in range(R):
        u[r] = fe[0]
    dt_half = 0.5 * dt
    gx = g1[0]
    gv = g1[1]
    n_active = R
    for k in range(N - 1):
        fe1 = fe[k + 1]
        for i in range(n):
            ai = g0[i]
            bi = g1[i] * fe1
            for r in range(R):
                w[i, r] = ai * u[r] + bi
        for i in range(n):
            for j in range(n):
                pij = phi[i, j]
                for r in range(R):
                    w[i, r] += pij * s[j, r]
        h = hold[k + 1]
        # The unsaturated root for every run (as _solve_pto's first mode, same arithmetic);
        # runs where a term would exceed its limit are solved afterwards by _solve_pto.
        n_trouble = 0
        for r in range(R):
            bp = bp_in[h, r]
            sp = sp_in[h, r]
            fm = fmax[r]
            wx = w[0, r]
            wv = w[1, r]
            den = 1.0
            den += bp * gv
            rhs = 0.0
            rhs -= bp * wv
            den += sp * gx
            rhs -= sp * wx
            qq = rhs / den
            fd_lin = -bp * (wv + gv * qq)
            fs_lin = -sp * (wx + gx * qq)
            tol = 1e-9 * fm
            # the other modes take the scalar path every step, so that each run is
            # bit-identical to its run() call
            ok = (abs(fd_lin) <= fm + tol) & (abs(fs_lin) <= fm + tol) & (mode[r] == 0)
            satv[r] = 0.0
            fd = min(max(fd_lin, -fm), fm)
            fs = min(max(fs_lin, -fm), fm)
            fdv[r] = fd
            fsv[r] = fs
            q[r] = fd + fs
            trouble[r] = not ok
            n_trouble += 0 if ok else 1
        if n_trouble:
            for r in range(R):
                if trouble[r]:
                    qq, fd, fs, st = solve_pto(w[0, r], w[1, r], gx, gv, bp_in[h, r],
                                               sp_in[h, r], fmax[r], mode[r])
                    q[r] = qq
                    fdv[r] = fd
                    fsv[r] = fs
                    satv[r] = st
        for i in range(n):
            gi = g1[i]
            for r in range(R):
                s[i, r] = w[i, r] + gi * q[r]
        n_bad = 0
        for r in range(R):
            n_bad += 0 if (abs(s[0, r]) <= x_limit and np.isfinite(s[1, r])) else 1
        if n_bad:
            for r in range(R):
                if abs(s[0, r]) <= x_limit and np.isfinite(s[1, r]):
                    continue
                if active[r]:
                    status[r] = STATUS_DIVERGED
                    n_done[r] = k + 1
                    active[r] = False
                    n_active -= 1
                    for m in range(N_ACC):
                        acc[r, m] = a[m, r]
                    for i in range(n):
                        state[i, r] = s[i, r]
                for i in range(n):
                    s[i, r] = 0.0
                q[r] = 0.0
                fdv[r] = 0.0
                fsv[r] = 0.0
            if n_active == 0:
                break
        for r in range(R):
            u[r] = fe1 + q[r]
            conv[r] = 0.0
        for i in range(2, n):
            ci = c_rad[i]
            for r in range(R):
                conv[r] += ci * s[i, r]
        for r in range(R):
            x = s[0, r]
            v = s[1, r]
            fd = fdv[r]
            fs = fsv[r]
            p_d1 = -fd * v
            p_s1 = -fs * v
            p_e1 = fe1 * v
            p_r1 = conv[r] * v
            a[ACC_E_ABSORBED, r] += dt_half * (p_d[r] + p_d1)
            a[ACC_E_REACTIVE, r] += dt_half * (p_s[r] + p_s1)
            a[ACC_E_REACTIVE_GROSS, r] += dt_half * (abs(p_s[r]) + abs(p_s1))
            a[ACC_E_EXCITATION, r] += dt_half * (p_e[r] + p_e1)
            a[ACC_E_RADIATED, r] += dt_half * (p_r[r] + p_r1)
            p_d[r] = p_d1
            p_s[r] = p_s1
            p_e[r] = p_e1
            p_r[r] = p_r1
            pw = abs(p_d1 + p_s1)
            a[ACC_MAX_POWER, r] = pw if pw > a[ACC_MAX_POWER, r] else a[ACC_MAX_POWER, r]
            f = abs(q[r])
            a[ACC_MAX_FORCE, r] = f if f > a[ACC_MAX_FORCE, r] else a[ACC_MAX_FORCE, r]
            ax = abs(x)
            a[ACC_MAX_X, r] = ax if ax > a[ACC_MAX_X, r] else a[ACC_MAX_X, r]
            av = abs(v)
            a[ACC_MAX_V, r] = av if av > a[ACC_MAX_V, r] else a[ACC_MAX_V, r]
            if mode[r] == SAT_PER_TERM:
                a[ACC_N_SAT_DAMPING, r] += 1.0 if abs(fd) >= fmax[r] else 0.0
                a[ACC_N_SAT_SPRING, r] += 1.0 if abs(fs) >= fmax[r] else 0.0
            else:
                a[ACC_N_SAT_DAMPING, r] += satv[r]
            a[ACC_N_OVER_STROKE, r] += 1.0 if ax > x_stroke else 0.0
    for r in range(R):
        if active[r]:
            for m in range(N_ACC):
                acc[r, m] = a[m, r]
            for i in range(n):
                state[i, r] = s[i, r]
    return status, n_done, acc, state
