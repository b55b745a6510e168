"""Compiled kernels of the HHT estimator: the EMD sift and the AR fit of the end extensions.

:func:`sift` reproduces ``emd.sift.sift(x, max_imfs=cap, extrema_opts={"parabolic_extrema":
True, "method": "numpypad"})`` of emd 0.8.1 step for step, in one compiled call:

* extrema: strict local maxima (minima) of the interior samples, as
  ``scipy.signal.argrelextrema(x, np.greater)``; with ``parabolic`` each is moved to the vertex
  of the parabola through it and its two neighbours (Rato et al. 2008, §3.2.1);
* end handling: two extrema added at each end by odd reflection of the locations and
  repetition of the end magnitudes (``np.pad`` modes ``reflect``/odd and ``median``/1),
  repeated while the padded extrema do not reach past both ends of the record;
* envelopes: the interpolating cubic spline with not-a-knot ends (what FITPACK's
  ``splrep(s=0)`` builds), solved by the Thomas algorithm, evaluated where emd evaluates it:
  at ``t0 + k`` for the first padded location ``t0``. With parabolic extrema ``t0`` is not an
  integer, so emd samples the envelopes ``frac(t0)`` of a sample later than the data they are
  subtracted from; this is kept, so that both backends give the same IMFs;
* one IMF: ``proto -= (upper + lower) / 2`` until the SD criterion
  Σ(next − proto)² / Σ next² < ``sd_thresh`` (0.1), at most 1001 iterations, or until the
  proto-IMF has fewer than two maxima or minima;
* the decomposition: stops after ``max_imfs`` IMFs, or when the residue has fewer than two
  (sample-located) maxima or minima, Σ|r| < 1e-8, or 20 log10(Σx² / Σr²) > 50 dB.

:func:`ar_lstsq` is the minimum-norm least-squares solution ``np.linalg.lstsq(X, y,
rcond=None)`` computed by Householder QR and an SVD of the small triangular factor. It runs
on the calling thread: LAPACK on a tall 2304 × 8 matrix would start OpenBLAS's thread pool,
which on a busy machine costs far more than the solve (benchmarks/README.md).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

MAX_ITERS = 1000
SD_THRESH = 0.1
SIFT_THRESH = 1e-8
ENERGY_THRESH_DB = 50.0
PAD_WIDTH = 2

# status codes returned by the compiled sift
OK = 0
NOT_CONVERGED = 1
TOO_FEW_EXTREMA = 2


@njit(cache=True)
def _extrema(x, sign, parabolic, locs, mags):
    """Strict local maxima of ``sign * x`` into ``locs``/``mags`` (as ``sign * value``); count."""
    m = 0
    for i in range(1, x.size - 1):
        y0 = sign * x[i - 1]
        y1 = sign * x[i]
        y2 = sign * x[i + 1]
        if y1 > y0 and y1 > y2:
            if parabolic:
                a = 0.5 * y0 - y1 + 0.5 * y2
                b = -2.5 * y0 + 4.0 * y1 - 1.5 * y2
                c = 3.0 * y0 - 3.0 * y1 + y2
                tp = -b / (2.0 * a)
                locs[m] = tp - 2.0 + i
                mags[m] = sign * (tp * b / 2.0 + c)
            else:
                locs[m] = i
                mags[m] = sign * y1
            m += 1
    return m


@njit(cache=True)
def _count_strict(x, sign):
    m = 0
    for i in range(1, x.size - 1):
        if sign * x[i] > sign * x[i - 1] and sign * x[i] > sign * x[i + 1]:
            m += 1
    return m


@njit(cache=True)
def _pad_once(locs, mags, m, out_locs, out_mags):
    """Two extrema each side: odd reflection of locations, end magnitudes repeated."""
    out_locs[2:m + 2] = locs[:m]
    out_mags[2:m + 2] = mags[:m]
    l0 = locs[0]
    ln = locs[m - 1]
    if m >= 3:
        out_locs[1] = 2.0 * l0 - locs[1]
        out_locs[0] = 2.0 * l0 - locs[2]
        out_locs[m + 2] = 2.0 * ln - locs[m - 2]
        out_locs[m + 3] = 2.0 * ln - locs[m - 3]
    else:  # np.pad reflects again about the new edge when the array is too short
        out_locs[1] = 2.0 * l0 - locs[1]
        out_locs[0] = 2.0 * out_locs[1] - l0
        out_locs[m + 2] = 2.0 * ln - locs[m - 2]
        out_locs[m + 3] = 2.0 * out_locs[m + 2] - ln
    out_mags[0] = mags[0]
    out_mags[1] = mags[0]
    out_mags[m + 2] = mags[m - 1]
    out_mags[m + 3] = mags[m - 1]
    return m + 4


@njit(cache=True)
def _padded_extrema(x, sign, parabolic):
    """Extrema padded until they reach past both ends; (locs, mags) or empty arrays if < 2."""
    n = x.size
    locs = np.empty(n)
    mags = np.empty(n)
    m = _extrema(x, sign, parabolic, locs, mags)
    if m <= 1:
        return locs[:0], mags[:0]
    out_l = np.empty(m + 4)
    out_m = np.empty(m + 4)
    m = _pad_once(locs, mags, m, out_l, out_m)
    while out_l[m - 1] < n or out_l[0] >= 0.0:
        nl = np.empty(m + 4)
        nm = np.empty(m + 4)
        m = _pad_once(out_l, out_m, m, nl, nm)
        out_l = nl
        out_m = nm
    return out_l, out_m


@njit(cache=True)
def _spline_moments(x, y):
    """Second derivatives of the not-a-knot cubic spline through (x, y).

    Needs ``x.size >= 5`` (two reduced rows); padded extrema number at least six.
    """
    n = x.size
    h = np.empty(n - 1)
    for i in range(n - 1):
        h[i] = x[i + 1] - x[i]
    k = n - 2  # unknowns M[1..n-2]; M[0], M[n-1] follow from the not-a-knot conditions
    sub = np.zeros(k)
    dia = np.empty(k)
    sup = np.zeros(k)
    rhs = np.empty(k)
    for j in range(k):
        i = j + 1
        sub[j] = h[i - 1]
        dia[j] = 2.0 * (h[i - 1] + h[i])
        sup[j] = h[i]
        rhs[j] = 6.0 * ((y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1])
    # M0 = ((h0 + h1) M1 - h0 M2) / h1, substituted into the first row
    h0, h1 = h[0], h[1]
    dia[0] = (h0 + h1) * (h0 + 2.0 * h1) / h1
    sup[0] = (h1 * h1 - h0 * h0) / h1
    sub[0] = 0.0
    # M[n-1] = ((a + b) M[n-2] - a M[n-3]) / b with a = h[n-2], b = h[n-3]
    a, b = h[n - 2], h[n - 3]
    dia[k - 1] = (a + b) * (a + 2.0 * b) / b
    sub[k - 1] = (b * b - a * a) / b
    sup[k - 1] = 0.0
    # Thomas algorithm (the reduced system is diagonally dominant)
    for j in range(1, k):
        w = sub[j] / dia[j - 1]
        dia[j] -= w * sup[j - 1]
        rhs[j] -= w * rhs[j - 1]
    mom = np.empty(n)
    mom[k] = rhs[k - 1] / dia[k - 1]
    for j in range(k - 2, -1, -1):
        mom[j + 1] = (rhs[j] - sup[j] * mom[j + 2]) / dia[j]
    mom[0] = ((h0 + h1) * mom[1] - h0 * mom[2]) / h1
    mom[n - 1] = ((a + b) * mom[n - 2] - a * mom[n - 3]) / b
    return mom


@njit(cache=True)
def _envelope(locs, mags, n, out):
    """Spline through the padded extrema at ``locs[0] + k`` for the ``n`` points in [0, n)."""
    mom = _spline_moments(locs, mags)
    t0 = locs[0]
    k0 = int(math.ceil(-t0))
    while t0 + k0 < 0.0:
        k0 += 1
    while k0 > 0 and t0 + (k0 - 1) >= 0.0:
        k0 -= 1
    seg = 0
    last = locs.size - 2
    for j in range(n):
        t = t0 + (k0 + j)
        while seg < last and t >= locs[seg + 1]:
            seg += 1
        xl = locs[seg]
        xr = locs[seg + 1]
        hh = xr - xl
        dl = xr - t
        dr = t - xl
        out[j] = (mom[seg] * dl * dl * dl + mom[seg + 1] * dr * dr * dr) / (6.0 * hh) \
            + (mags[seg] / hh - mom[seg] * hh / 6.0) * dl \
            + (mags[seg + 1] / hh - mom[seg + 1] * hh / 6.0) * dr


@njit(cache=True)
def _next_imf(proto, parabolic, sd_thresh, max_iters, upper, lower):
    """Sift ``proto`` in place into one IMF; return (iterations, converged)."""
    it, ok, _ = _next_imf_flag(proto, parabolic, sd_thresh, max_iters, upper, lower)
    return it, ok


@njit(cache=True)
def _next_imf_flag(proto, parabolic, sd_thresh, max_iters, upper, lower):
    """:func:`_next_imf`, also returning emd's ``continue_flag``: False when the proto-IMF
    ran out of extrema (no envelope), as emd's ``get_next_imf`` reports it."""
    n = proto.size
    niters = 0
    while True:
        if niters > max_iters:
            return niters, False, True
        niters += 1
        ul, um = _padded_extrema(proto, 1.0, parabolic)
        ll, lm = _padded_extrema(proto, -1.0, parabolic)
        if ul.size == 0 or ll.size == 0:
            return niters, True, False
        _envelope(ul, um, n, upper)
        _envelope(ll, lm, n, lower)
        num = 0.0
        den = 0.0
        for i in range(n):
            nxt = proto[i] - 0.5 * (upper[i] + lower[i])
            d = nxt - proto[i]
            num += d * d
            den += nxt * nxt
            proto[i] = nxt
        if num / den < sd_thresh:
            return niters, True, True


@njit(cache=True)
def _sift(x, max_imfs, parabolic, sd_thresh, max_iters):
    n = x.size
    imfs = np.zeros((max_imfs, n))
    resid = x.copy()
    upper = np.empty(n)
    lower = np.empty(n)
    e_x = 0.0
    for i in range(n):
        e_x += x[i] * x[i]
    layer = 0
    total_iters = 0
    if _count_strict(resid, 1.0) < 2 or _count_strict(resid, -1.0) < 2:
        return imfs[:0], resid, TOO_FEW_EXTREMA, 0
    while True:
        proto = resid.copy()
        it, ok = _next_imf(proto, parabolic, sd_thresh, max_iters, upper, lower)
        total_iters += it
        if not ok:
            return imfs[:layer], resid, NOT_CONVERGED, total_iters
        imfs[layer] = proto
        layer += 1
        # residue as emd forms it: the record minus the sum of all IMFs so far
        s_abs = 0.0
        e_r = 0.0
        for i in range(n):
            acc = imfs[0, i]
            for k in range(1, layer):
                acc += imfs[k, i]
            r = x[i] - acc
            resid[i] = r
            s_abs += abs(r)
            e_r += r * r
        if layer == max_imfs:
            break
        if _count_strict(resid, 1.0) < 2 or _count_strict(resid, -1.0) < 2:
            break
        if s_abs < SIFT_THRESH:
            break
        if e_r > 0.0 and 20.0 * math.log10(e_x) - 20.0 * math.log10(e_r) > ENERGY_THRESH_DB:
            break
    return imfs[:layer], resid, OK, total_iters


@njit(cache=True)
def _mask_sift(x, max_imfs, parabolic, sd_thresh, max_iters, mask_amp, nphases):
    """emd 0.8.1's ``mask_sift(x, max_imfs, mask_amp, mask_amp_mode="ratio_sig",
    mask_freqs="zc", mask_step_factor=2, nphases)`` with numpy padding, compiled.

    The first mask frequency is the zero-crossing rate of the plain first IMF (cycles per
    sample, ``crossings / n / 2``), halved for each further IMF; each IMF is the mean over
    ``nphases`` phases (uniform on [0, 2π)) of the first IMF of the residue plus the mask
    ``mask_amp · std(x) · cos(2π z t + φ)``, minus that mask. Stops after ``max_imfs`` IMFs,
    when an IMF is negligible (Σ|c| < 1e-8), or when no phase's proto-IMF kept its extrema.
    Returns (imfs, residue, status, iterations) like :func:`_sift`.
    """
    n = x.size
    imfs = np.zeros((max_imfs, n))
    upper = np.empty(n)
    lower = np.empty(n)
    total_iters = 0
    if _count_strict(x, 1.0) < 2 or _count_strict(x, -1.0) < 2:
        return imfs[:0], x.copy(), TOO_FEW_EXTREMA, 0
    first = x.copy()
    it, ok, _ = _next_imf_flag(first, parabolic, sd_thresh, max_iters, upper, lower)
    total_iters += it
    if not ok:
        return imfs[:0], x.copy(), NOT_CONVERGED, total_iters
    crossings = 0
    for i in range(n - 1):
        if np.sign(first[i + 1]) != np.sign(first[i]):
            crossings += 1
    z = crossings / n / 2.0
    mean = 0.0
    for i in range(n):
        mean += x[i]
    mean /= n
    var = 0.0
    for i in range(n):
        var += (x[i] - mean) ** 2
    amp = mask_amp * math.sqrt(var / n)
    resid = x.copy()
    proto = np.empty(n)
    acc = np.empty(n)
    layer = 0
    while True:
        zf = z / 2.0 ** layer * 2.0 * math.pi
        for i in range(n):
            acc[i] = 0.0
        any_continue = False
        for p in range(nphases):
            ph = 2.0 * math.pi * p / nphases
            for i in range(n):
                proto[i] = resid[i] + amp * math.cos(zf * i + ph)
            it, ok, cont = _next_imf_flag(proto, parabolic, sd_thresh, max_iters, upper,
                                          lower)
            total_iters += it
            if not ok:
                return imfs[:layer], resid, NOT_CONVERGED, total_iters
            any_continue = any_continue or cont
            for i in range(n):
                acc[i] += proto[i] - amp * math.cos(zf * i + ph)
        s_abs = 0.0
        for i in range(n):
            imfs[layer, i] = acc[i] / nphases
            s_abs += abs(imfs[layer, i])
        layer += 1
        for i in range(n):
            tot = imfs[0, i]
            for k in range(1, layer):
                tot += imfs[k, i]
            resid[i] = x[i] - tot
        if layer == max_imfs or s_abs < SIFT_THRESH or not any_continue:
            break
    return imfs[:layer], resid, OK, total_iters


def mask_sift(x: np.ndarray, max_imfs: int, parabolic_extrema: bool = True,
              mask_amp: float = 1.0, nphases: int = 4, sd_thresh: float = SD_THRESH,
              max_iters: int = MAX_ITERS) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Compiled masked sift (emd 0.8.1's ``mask_sift`` with numpy padding, see
    :func:`_mask_sift`); arguments and returns as :func:`sift`, plus the mask amplitude over
    the record's standard deviation and the number of mask phases."""
    xx = np.ascontiguousarray(x, dtype=np.float64)
    imfs, resid, status, iters = _mask_sift(xx, int(max_imfs), bool(parabolic_extrema),
                                            float(sd_thresh), int(max_iters), float(mask_amp),
                                            int(nphases))
    return np.ascontiguousarray(imfs), resid, int(status), int(iters)


def sift(x: np.ndarray, max_imfs: int, parabolic_extrema: bool = True,
         sd_thresh: float = SD_THRESH, max_iters: int = MAX_ITERS
         ) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Compiled EMD sift (emd 0.8.1's ``sift`` with numpy padding), see the module docstring.

    Parameters
    ----------
    x : numpy.ndarray
        Record, 1-D float64 (any units).
    max_imfs : int
        Upper bound on the number of IMFs (>= 1).
    parabolic_extrema : bool
        Refine extrema by parabolic interpolation.
    sd_thresh : float
        SD stopping threshold of one IMF's sift.
    max_iters : int
        The sift of one IMF fails after ``max_iters + 1`` iterations.

    Returns
    -------
    imfs : numpy.ndarray
        (n_imf, n) IMFs, highest frequency first, same units as ``x``.
    residue : numpy.ndarray
        ``x`` minus the sum of the IMFs.
    status : int
        ``OK``, ``NOT_CONVERGED`` or ``TOO_FEW_EXTREMA``.
    iterations : int
        Sifting iterations over all IMFs.
    """
    xx = np.ascontiguousarray(x, dtype=np.float64)
    imfs, resid, status, iters = _sift(xx, int(max_imfs), bool(parabolic_extrema),
                                       float(sd_thresh), int(max_iters))
    return np.ascontiguousarray(imfs), resid, int(status), int(iters)


@njit(cache=True)
def _householder_r(at, b):
    """Householder QR of A = atᵀ (``at`` is k × m, one row per column of A, so the loops run
    along contiguous memory): overwrite ``at`` so that its first k columns hold Rᵀ, and ``b``
    with Qᵀb."""
    k, m = at.shape
    v = np.empty(m)
    for j in range(k):
        norm = 0.0
        for i in range(j, m):
            norm += at[j, i] * at[j, i]
        norm = math.sqrt(norm)
        if norm == 0.0:
            continue
        alpha = -norm if at[j, j] >= 0.0 else norm
        for i in range(j, m):
            v[i] = at[j, i]
        v[j] -= alpha
        vv = 0.0
        for i in range(j, m):
            vv += v[i] * v[i]
        if vv == 0.0:
            continue
        for c in range(j, k):
            s = 0.0
            for i in range(j, m):
                s += v[i] * at[c, i]
            s *= 2.0 / vv
            for i in range(j, m):
                at[c, i] -= s * v[i]
        s = 0.0
        for i in range(j, m):
            s += v[i] * b[i]
        s *= 2.0 / vv
        for i in range(j, m):
            b[i] -= s * v[i]


def ar_lstsq(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Minimum-norm least-squares solution of X c = y, as ``np.linalg.lstsq(X, y, rcond=None)``.

    Singular values below ``eps · max(m, k) · s_max`` are treated as zero, like NumPy's default.
    """
    at = np.ascontiguousarray(np.asarray(X, dtype=np.float64).T).copy()
    b = np.array(y, dtype=np.float64)
    k, m = at.shape
    _householder_r(at, b)
    r = np.triu(at[:, :k].T)
    u, s, vt = np.linalg.svd(r)  # k × k: too small for OpenBLAS to start threads
    keep = s > np.finfo(np.float64).eps * max(m, k) * s[0]
    return vt[keep].T @ ((u[:, keep].T @ b[:k]) / s[keep])
