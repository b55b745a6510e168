"""Impulse-response kernels of a hydrodynamic database.

Radiation kernel (the seed's ``cos(ωt − τ)`` corrected):

    K(t) = (2/π) ∫₀^∞ B(ω) cos(ωt) dω

Excitation kernel, the inverse Fourier transform of He (``exp(+iωt)`` convention, so that
fe(t) = ∫ he(τ) ζ(t − τ) dτ), non-causal:

    he(t) = (1/π) Re ∫₀^∞ He(ω) exp(iωt) dω

Both integrals are evaluated exactly for the piecewise-linear interpolant of the database on
[0, ω_max], zero above ω_max (the database's documented behaviour). Between ω = 0 and the first
grid point, B falls linearly to B(0) = 0 (radiation vanishes for infinitely long waves) and He
is held at its first value (the database's clamp; He → S as ω → 0, so a ramp to zero would
put a spurious slowly decaying tail into he(t)). Exact integration avoids the aliasing that a plain trapezoid rule has at
long times.
"""
from __future__ import annotations

import numpy as np

from wectune.errors import ParameterError


# Times per block: bounds the (n_times × n_omega) work arrays to a few MB.
_BLOCK = 2048


def _segment_integral(omega: np.ndarray, values: np.ndarray, t_s: np.ndarray) -> np.ndarray:
    """∫ f(ω) exp(iωt) dω for piecewise-linear f, evaluated in blocks of times."""
    t = np.asarray(t_s, dtype=float)
    return np.concatenate([_segment_integral_block(omega, values, t[i:i + _BLOCK])
                           for i in range(0, t.size, _BLOCK)] or [np.zeros(0, complex)])


def _segment_integral_block(omega: np.ndarray, values: np.ndarray, t_s: np.ndarray
                            ) -> np.ndarray:
    """∫ f(ω) exp(iωt) dω for piecewise-linear f on the nodes ``omega`` (complex result).

    On a segment [a, b] with f = fa + s (ω − a):
    ∫ f e^{iωt} dω = [f e^{iωt}/(it)]_a^b − s [e^{iωt}/(it)²]_a^b  (t ≠ 0).
    """
    t = np.asarray(t_s, dtype=float)[:, None]
    a, b = omega[:-1][None, :], omega[1:][None, :]
    fa, fb = values[:-1][None, :], values[1:][None, :]
    slope = (fb - fa) / (b - a)
    small = np.abs(t) * (b - a) < 1e-3
    ts = np.where(small, 1.0, t)
    ea, eb = np.exp(1j * a * ts), np.exp(1j * b * ts)
    exact = (fb * eb - fa * ea) / (1j * ts) + slope * (eb - ea) / ts ** 2
    # For |t| Δω ≪ 1 the closed form cancels badly; a trapezoid of the integrand is exact to
    # O((tΔω)²) relative there.
    trap = 0.5 * (b - a) * (fa * np.exp(1j * a * t) + fb * np.exp(1j * b * t))
    return np.sum(np.where(small, trap, exact), axis=1)


def _with_origin(omega: np.ndarray, values: np.ndarray, origin_value):
    if omega[0] > 0:
        omega = np.concatenate([[0.0], omega])
        values = np.concatenate([[origin_value], values])
    return omega, values


def radiation_kernel(db, t_s) -> np.ndarray:
    """Radiation impulse response K(t) = (2/π) ∫ B(ω) cos(ωt) dω, N/m (per m/s per s).

    Parameters
    ----------
    db : HydroDatabase
    t_s : array
        Times, s.

    Returns
    -------
    ndarray
        K at ``t_s`` (even in t).
    """
    t = np.atleast_1d(np.asarray(t_s, dtype=float))
    if not np.all(np.isfinite(t)):
        raise ParameterError("radiation_kernel: times must be finite")
    omega, damping = _with_origin(db.omega_rad_s,
                                  db.radiation_damping_N_s_per_m(db.omega_rad_s), 0.0)
    k = (2.0 / np.pi) * _segment_integral(omega, damping.astype(complex), t).real
    return k.reshape(np.shape(t_s)) if np.ndim(t_s) else k[0]


def excitation_kernel(db, t_s) -> np.ndarray:
    """Excitation impulse response he(t) = (1/π) Re ∫ He(ω) e^{iωt} dω, N/m per s.

    Non-causal: he(t) ≠ 0 for t < 0. Convolved with the elevation ζ(t) in metres it gives the
    excitation force in newtons.
    """
    t = np.atleast_1d(np.asarray(t_s, dtype=float))
    if not np.all(np.isfinite(t)):
        raise ParameterError("excitation_kernel: times must be finite")
    force = db.excitation_N_per_m(db.omega_rad_s)
    omega, force = _with_origin(db.omega_rad_s, force, force[0])
    h = (1.0 / np.pi) * _segment_integral(omega, force, t).real
    return h.reshape(np.shape(t_s)) if np.ndim(t_s) else h[0]
