"""Compiled step of the online HHT estimator (see :mod:`wectune.estimators.hht_online`).

One call per input sample: the sample enters a window of the last ``window_n`` samples, and
when an update is due the window is decomposed and the instantaneous frequency of its dominant
IMF at the window's right end is returned (otherwise the last estimate is held). Everything is
compiled, so the closed-loop simulation calls it inside its own compiled loop.

Integer parameters ``ip``: window_n, min_n, update_every, ext_n, pad_n, ar_order, max_imfs
(≤ 0: ⌊log₂ n⌋ − 1 of the decomposed length), fit_n (samples the AR predictors are fitted to),
sift (0 plain, 1 masked), mask phases. Float parameters ``fp``: dt_s, omega_lo, omega_hi,
omega0, mask amplitude (over the window's standard deviation). Integer state ``ist``: samples seen, updates, failed sifts, clamped, negative,
end fallbacks, length of the cached Hilbert kernel. Float state ``fst``: [last estimate, the
dominant IMF's instantaneous amplitude at the window's end at the last update; before the
first update, √2 × the RMS of the samples seen (the amplitude of a sinusoid of that power)].
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from wectune.estimators import _sift

IP_WINDOW, IP_MIN, IP_EVERY, IP_EXT, IP_PAD, IP_ORDER, IP_MAX_IMFS, IP_FIT, IP_SIFT, \
    IP_PHASES = range(10)
FP_DT, FP_LO, FP_HI, FP_OMEGA0, FP_MASK_AMP = range(5)
IS_COUNT, IS_UPDATES, IS_FAILED, IS_CLAMPED, IS_NEGATIVE, IS_FALLBACK, IS_KH_N = range(7)
N_IP, N_FP, N_IST, N_FST = 10, 5, 7, 2


@njit(cache=True)
def ar_fit(x, n, order, fit_n):
    """AR(order) predictor of the last ``fit_n`` samples of x[:n] by Burg's method:
    x[i] ≈ Σ_j coef[j] x[i − 1 − j].

    Burg's reflection coefficients have |k| ≤ 1, so the predictor is stable by construction
    (a least-squares fit to a short segment often is not: its continuation then grows without
    bound). Stops early, keeping the lower order, when the prediction error vanishes.
    """
    start = n - min(n, fit_n)
    m = n - start
    f = x[start:n].copy()
    b = x[start:n].copy()
    a = np.zeros(order + 1)
    a[0] = 1.0
    tmp = np.zeros(order + 1)
    for p in range(order):
        num = 0.0
        den = 0.0
        for i in range(p + 1, m):
            num += f[i] * b[i - 1]
            den += f[i] * f[i] + b[i - 1] * b[i - 1]
        if not den > 0.0:
            break
        k = -2.0 * num / den
        for i in range(p + 2):
            tmp[i] = a[i] + k * a[p + 1 - i]
        for i in range(p + 2):
            a[i] = tmp[i]
        for i in range(m - 1, p, -1):
            fi = f[i]
            f[i] = fi + k * b[i - 1]
            b[i] = b[i - 1] + k * fi
    coef = np.empty(order)
    for j in range(order):
        coef[j] = -a[j + 1]
    return coef


@njit(cache=True)
def ar_predict(c, n, coef, n_out, out):
    """Continue c[:n] by n_out samples with the predictor into out[:n_out]."""
    order = coef.size
    for t in range(n_out):
        acc = 0.0
        for j in range(order):
            k = t - 1 - j
            acc += coef[j] * (out[k] if k >= 0 else c[n + k])
        out[t] = acc


@njit(cache=True)
def _extend_end(seq, n, order, fit_n, pad_n, limit, taper, out):
    """AR continuation of seq[:n] by pad_n samples, tapered; mirror if unstable. Returns 1 if
    it fell back to the mirror."""
    ok = n > 4 * order
    if ok:
        coef = ar_fit(seq, n, order, fit_n)
        ar_predict(seq, n, coef, pad_n, out)
        for t in range(pad_n):
            if not (math.isfinite(out[t]) and abs(out[t]) <= limit):
                ok = False
                break
    fell = 0
    if not ok:
        fell = 1
        for t in range(pad_n):
            k = n - 2 - t
            out[t] = seq[k] if k >= 0 else 0.0
    for t in range(pad_n):
        out[t] *= taper[t]
    return fell


@njit(cache=True)
def hilbert_kernel(m, out):
    """The circular kernel of scipy.signal.hilbert's imaginary part for length m:
    H(x)_n = Σ_k x_k out[(n − k) mod m], out[j] = (2/m) Σ_{k=1}^{K} sin(2π j k / m)."""
    big_k = m // 2 - 1 if m % 2 == 0 else (m - 1) // 2
    out[0] = 0.0
    for j in range(1, m):
        th = 2.0 * math.pi * j / m
        den = math.sin(0.5 * th)
        out[j] = 2.0 / m * math.sin(0.5 * big_k * th) * math.sin(0.5 * (big_k + 1) * th) / den


@njit(cache=True)
def _wrap(d):
    while d > math.pi:
        d -= 2.0 * math.pi
    while d <= -math.pi:
        d += 2.0 * math.pi
    return d


@njit(cache=True)
def end_frequency(x, nw, ip, fp, ist, kh, amp_out):
    """Instantaneous frequency (rad/s) of the dominant IMF of x[:nw] at sample nw − 1; its
    instantaneous amplitude there (x's units) goes to ``amp_out[0]``.

    Returns NaN if the sift fails (the caller holds its last estimate).
    """
    order = ip[IP_ORDER]
    ext_n = ip[IP_EXT]
    fit_n = ip[IP_FIT]
    dt = fp[FP_DT]
    # 1. the window continued by AR prediction, so that the sift's end effects fall past it
    lc = nw + (ext_n if nw > 4 * order else 0)
    xe = np.empty(lc)
    for i in range(nw):
        xe[i] = x[i]
    if lc > nw:
        coef = ar_fit(x, nw, order, fit_n)
        ar_predict(x, nw, coef, lc - nw, xe[nw:])
        lim = 3.0 * np.max(np.abs(x[:nw]))
        for i in range(nw, lc):
            if not (math.isfinite(xe[i]) and abs(xe[i]) <= lim):
                lc = nw  # unstable continuation: decompose the window alone
                ist[IS_FALLBACK] += 1
                break
        xe = xe[:lc]
    cap = max(1, int(math.floor(math.log2(lc))) - 1)
    if ip[IP_MAX_IMFS] > 0:
        cap = min(cap, ip[IP_MAX_IMFS])
    # 2. EMD (emd's sift with parabolic extrema, compiled)
    if ip[IP_SIFT] == 1:
        imfs, resid, status, iters = _sift._mask_sift(xe, cap, True, _sift.SD_THRESH,
                                                      _sift.MAX_ITERS, fp[FP_MASK_AMP],
                                                      ip[IP_PHASES])
    else:
        imfs, resid, status, iters = _sift._sift(xe, cap, True, _sift.SD_THRESH,
                                                 _sift.MAX_ITERS)
    if status != _sift.OK or imfs.shape[0] == 0:
        return math.nan
    # 3. dominant IMF: largest energy over the window
    best = 0
    best_e = -1.0
    for k in range(imfs.shape[0]):
        e = 0.0
        for i in range(nw):
            e += imfs[k, i] * imfs[k, i]
        if e > best_e:
            best_e = e
            best = k
    # 4. analytic signal near the end: the IMF over the window (its part over the prediction
    #    carries the sift's end effects and is dropped) continued at both ends by AR
    #    prediction and faded (half-Hann), as the offline HHT does; the Hilbert transform of
    #    the padded IMF is evaluated at the three samples around the current one only
    #    (circular kernel of the padded length)
    c = imfs[best, :nw].copy()
    pad_n = min(ip[IP_PAD], nw - 1)
    m = nw + 2 * pad_n
    padded = np.empty(m)
    if pad_n > 0:
        taper = np.empty(pad_n)
        for t in range(pad_n):
            taper[t] = 0.5 * (1.0 + math.cos(math.pi * t / (pad_n - 1))) if pad_n > 1 else 1.0
        limit = 3.0 * np.max(np.abs(c))
        rev = c[::-1].copy()
        ext = np.empty(pad_n)
        ist[IS_FALLBACK] += _extend_end(rev, nw, order, fit_n, pad_n, limit, taper, ext)
        for t in range(pad_n):
            padded[pad_n - 1 - t] = ext[t]
        ist[IS_FALLBACK] += _extend_end(c, nw, order, fit_n, pad_n, limit, taper, ext)
        for t in range(pad_n):
            padded[pad_n + nw + t] = ext[t]
    for i in range(nw):
        padded[pad_n + i] = c[i]
    if ist[IS_KH_N] != m:
        hilbert_kernel(m, kh)
        ist[IS_KH_N] = m
    phase = np.empty(3)
    for q in range(3):
        i = pad_n + nw - 2 + q
        acc = 0.0
        for k in range(m):
            j = i - k
            if j < 0:
                j += m
            acc += padded[k] * kh[j]
        phase[q] = math.atan2(acc, padded[i])
        if q == 1:
            amp_out[0] = math.hypot(acc, padded[i])
    # 5. central difference of the unwrapped phase at the current sample
    return (_wrap(phase[1] - phase[0]) + _wrap(phase[2] - phase[1])) / (2.0 * dt)


@njit(cache=True)
def step(y, hist, ip, fp, ist, fst, kh):
    """Feed one sample; return the estimate (rad/s) valid from this sample on."""
    wn = ip[IP_WINDOW]
    for i in range(wn - 1):
        hist[i] = hist[i + 1]
    hist[wn - 1] = y
    ist[IS_COUNT] += 1
    count = ist[IS_COUNT]
    if ist[IS_UPDATES] == 0:
        # no decomposition yet: the amplitude of a sinusoid with the power seen so far
        nw0 = min(count, wn)
        acc = 0.0
        for i in range(wn - nw0, wn):
            acc += hist[i] * hist[i]
        fst[1] = math.sqrt(2.0 * acc / nw0)
    if count < ip[IP_MIN] or (count - ip[IP_MIN]) % ip[IP_EVERY] != 0:
        return fst[0]
    nw = min(count, wn)
    amp = np.empty(1)
    amp[0] = fst[1]
    w = end_frequency(hist[wn - nw:], nw, ip, fp, ist, kh, amp)
    ist[IS_UPDATES] += 1
    if not math.isfinite(w):
        ist[IS_FAILED] += 1
        return fst[0]
    if w < 0.0:
        ist[IS_NEGATIVE] += 1
    if w < fp[FP_LO]:
        w = fp[FP_LO]
        ist[IS_CLAMPED] += 1
    elif w > fp[FP_HI]:
        w = fp[FP_HI]
        ist[IS_CLAMPED] += 1
    fst[0] = w
    fst[1] = amp[0]
    return w


@njit(cache=True)
def run(y, hist, ip, fp, ist, fst, kh, out, out_amp):
    """:func:`step` over a chunk; ``out_amp`` receives the amplitude held with each estimate."""
    for k in range(y.size):
        out[k] = step(y[k], hist, ip, fp, ist, fst, kh)
        out_amp[k] = fst[1]
