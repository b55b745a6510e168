"""Benchmark of the hydrodynamics stage; prints JSON.

1. BEM solve time of wectune's rotation-symmetric cylinder mesh (hull + lid) against the same
   panels as a plain mesh, which is what a user meshing the cylinder by hand would solve.
2. Radiation force over a 400 s history at dt = 0.05 s: the state-space recursion against the
   direct convolution sum over a 60 s kernel at every step (the baseline without a
   state-space model), both compiled with numba.

Medians of repeated runs, ratios measured in the same run.
"""
from __future__ import annotations

import json
import statistics
import time

import numpy as np
import scipy.linalg
from numba import njit


def _median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bench_bem(panel_size_m=0.5, omegas=(0.5, 1.0, 1.5, 2.5), repeat=3):
    import capytaine as cpt

    from wectune.hydro.bem import CylinderSpec, make_body

    body = make_body(CylinderSpec(panel_size_m=panel_size_m))
    plain = cpt.FloatingBody(mesh=body.mesh.merged(), lid_mesh=body.lid_mesh.merged(),
                             dofs=cpt.rigid_body_dofs(only=["Heave"]))
    solver = cpt.BEMSolver()

    def run(b):
        for w in omegas:
            solver.solve(cpt.RadiationProblem(body=b, radiating_dof="Heave", omega=w,
                                              rho=1025.0, water_depth=np.inf),
                         keep_details=False)

    run(body)  # tabulation and compilation warm-up
    t_sym = _median_time(lambda: run(body), repeat)
    t_plain = _median_time(lambda: run(plain), repeat)
    return {"panels": int(body.mesh_including_lid.nb_faces), "n_solves": len(omegas),
            "symmetric_s": t_sym, "plain_s": t_plain, "speedup": t_plain / t_sym}


@njit(cache=True)
def _direct_nb(k, v, dt):
    n, m = v.size, k.size
    out = np.empty(n)
    for i in range(n):
        acc = 0.0
        for j in range(min(i + 1, m)):
            acc += k[j] * v[i - j]
        out[i] = dt * acc
    return out


@njit(cache=True)
def _state_space_nb(phi, gam, c, v):
    n, order = v.size, gam.size
    z = np.zeros(order)
    znew = np.zeros(order)
    out = np.empty(n)
    for i in range(n):
        for r in range(order):
            acc = gam[r] * v[i]
            for q in range(order):
                acc += phi[r, q] * z[q]
            znew[r] = acc
        z[:] = znew
        acc = 0.0
        for r in range(order):
            acc += c[r] * z[r]
        out[i] = acc
    return out


def bench_radiation_force(repeat=5):
    from wectune.hydro import load_database, radiation_kernel, radiation_state_space

    db = load_database()
    rss = radiation_state_space(db, rel_tol=0.01)
    dt, n = 0.05, 8000
    t = dt * np.arange(n)
    v = np.sin(0.9 * t) + 0.5 * np.sin(1.3 * t + 1.0)
    k = radiation_kernel(db, np.arange(0.0, 60.0, dt))
    m = k.size

    phi = scipy.linalg.expm(rss.A * dt)
    gam = np.linalg.solve(rss.A, (phi - np.eye(rss.order)) @ rss.B).ravel()
    c = rss.C.ravel()
    _direct_nb(k, v, dt)          # compile outside the timing
    _state_space_nb(phi, gam, c, v)

    def direct():
        return _direct_nb(k, v, dt)

    def state_space():
        return _state_space_nb(phi, gam, c, v)

    t_direct = _median_time(direct, repeat)
    t_ss = _median_time(state_space, repeat)
    return {"n_steps": n, "kernel_samples": m, "order": rss.order, "direct_s": t_direct,
            "state_space_s": t_ss, "speedup": t_direct / t_ss}


if __name__ == "__main__":
    print(json.dumps({"bem": bench_bem(), "radiation_force": bench_radiation_force()},
                     indent=2))
