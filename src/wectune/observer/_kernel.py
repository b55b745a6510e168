"""Compiled steps of the excitation-force observer (see :mod:`wectune.observer.model`).

The state estimate ``xh = [x, v, z, e]`` and the forced response ``r`` (the observer model's
body response to the known PTO force since the last observer sample) are updated in place, so
the closed-loop kernel and the offline run share the same arithmetic.
"""
from __future__ import annotations

from numba import njit


@njit(cache=True)
def forced_step(r, phi_sim, g0, g1, fp0, fp1, tmp):
    """r ← Φ r + Γ0 fp0 + Γ1 fp1 over one simulation step (FOH of the PTO force, N)."""
    nb = r.size
    for i in range(nb):
        acc = g0[i] * fp0 + g1[i] * fp1
        for j in range(nb):
            acc += phi_sim[i, j] * r[j]
        tmp[i] = acc
    for i in range(nb):
        r[i] = tmp[i]
        tmp[i] = 0.0


@njit(cache=True)
def update(xh, r, predict, phi_bb, phi_be, phi_ee, gain, fe_row, y_x, y_v, tmp):
    """One observer sample: predict (unless ``predict`` is False: the first sample, whose
    prior is ``xh`` itself), correct with the measured x (m) and v (m/s), reset ``r``.

    Returns the estimated excitation force (N) of the corrected state.
    """
    nb = phi_bb.shape[0]
    ne = phi_be.shape[1]
    blk = phi_ee.shape[1]
    n = nb + ne
    if predict:
        for i in range(nb):
            acc = r[i]
            for j in range(nb):
                acc += phi_bb[i, j] * xh[j]
            for j in range(ne):
                acc += phi_be[i, j] * xh[nb + j]
            tmp[i] = acc
        for b in range(ne // blk):
            o = nb + b * blk
            for i in range(blk):
                acc = 0.0
                for j in range(blk):
                    acc += phi_ee[b, i, j] * xh[o + j]
                tmp[o + i] = acc
    else:
        for i in range(n):
            tmp[i] = xh[i]
    ix = y_x - tmp[0]
    iv = y_v - tmp[1]
    for i in range(n):
        xh[i] = tmp[i] + gain[i, 0] * ix + gain[i, 1] * iv
        tmp[i] = 0.0
    for i in range(nb):
        r[i] = 0.0
    fe = 0.0
    for j in range(ne):
        fe += fe_row[j] * xh[nb + j]
    return fe


@njit(cache=True)
def run(x, v, fp, steps, noise, phi_bb, phi_be, phi_ee, gain, fe_row, phi_sim, g0, g1, out):
    """The observer over a whole simulated trajectory (x, v, fp on the simulation grid);
    ``out[k]`` is the estimate at simulation sample k·steps."""
    nb = phi_bb.shape[0]
    n = nb + phi_be.shape[1]
    xh = np.zeros(n)
    r = np.zeros(nb)
    tmp = np.zeros(n)
    n_sim = x.size
    k = 0
    for j in range(n_sim):
        if j % steps == 0:
            out[k] = update(xh, r, k > 0, phi_bb, phi_be, phi_ee, gain, fe_row,
                            x[j] + noise[k, 0], v[j] + noise[k, 1], tmp)
            k += 1
        if j + 1 < n_sim:
            forced_step(r, phi_sim, g0, g1, fp[j], fp[j + 1], tmp)
    return k


import numpy as np  # noqa: E402  (numba resolves np at compile time)
