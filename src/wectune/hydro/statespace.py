"""State-space realisation of the radiation convolution ∫₀ᵗ K(t − τ) v(τ) dτ.

Method: Kung's Hankel-SVD realisation (the eigensystem realisation algorithm) of the sampled
kernel K(kΔt), k = 0 … 2N. Truncating the SVD of the Hankel matrix to n states gives a discrete
realisation K(kΔt) ≈ C Ad^k B; since the samples are of the impulse response itself (not of a
discretised system), the continuous realisation is A = log(Ad)/Δt with the same B and C, so
that K(t) ≈ C exp(At) B and

    dz/dt = A z + B v,    ∫₀ᵗ K(t − τ) v(τ) dτ ≈ C z.

The order is the smallest n (from 2 upwards) whose kernel-fit error
‖K_fit − K‖₂ / ‖K‖₂ on [0, T] is at most ``rel_tol`` and whose A is Hurwitz; orders whose
discrete poles have no real logarithm (negative real poles) are skipped.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wectune.errors import ParameterError
from wectune.hydro.kernels import radiation_kernel


@dataclass(frozen=True)
class RadiationStateSpace:
    """Continuous-time radiation model: dz/dt = A z + B v, convolution ≈ C z.

    Attributes
    ----------
    A : ndarray (n, n)
        State matrix, 1/s (Hurwitz).
    B : ndarray (n, 1)
        Input matrix (input: velocity, m/s).
    C : ndarray (1, n)
        Output matrix (output: the convolution, N).
    order : int
        Number of states n.
    fit_error : float
        Relative L2 error of the fitted kernel C exp(At) B against K(t) on [0, duration_s].
    dt_s, duration_s : float
        Sampling step and length of the kernel used for the fit, s.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    order: int
    fit_error: float
    dt_s: float
    duration_s: float

    def kernel(self, t_s) -> np.ndarray:
        """The realised kernel C exp(A t) B at times ``t_s`` ≥ 0, N s/m per s."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        lam, vec = np.linalg.eig(self.A)
        left = (self.C @ vec).ravel()
        right = np.linalg.solve(vec, self.B).ravel()
        out = np.real(np.exp(np.outer(t, lam)) @ (left * right))
        return out.reshape(np.shape(t_s)) if np.ndim(t_s) else out[0]

    def frequency_response(self, omega_rad_s) -> np.ndarray:
        """C (iωI − A)⁻¹ B, which approximates B(ω) + iω(A(ω) − A∞) (``exp(+iωt)``)."""
        w = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
        eye = np.eye(self.order)
        out = np.array([(self.C @ np.linalg.solve(1j * x * eye - self.A, self.B))[0, 0]
                        for x in w])
        return out.reshape(np.shape(omega_rad_s)) if np.ndim(omega_rad_s) else out[0]


def _realise(h: np.ndarray, n_rows: int, order: int, U, s, Vt, dt_s: float):
    """Continuous (A, B, C) of order ``order`` from the Hankel SVD, or None if not realisable."""
    Un = U[:, :order] * np.sqrt(s[:order])
    Vn = (np.sqrt(s[:order])[:, None] * Vt[:order, :])
    Ad = np.linalg.lstsq(Un[:-1, :], Un[1:, :], rcond=None)[0]
    lam = np.linalg.eigvals(Ad)
    if np.any(np.abs(lam) >= 1.0) or np.any((np.abs(lam.imag) < 1e-12) & (lam.real <= 0)):
        return None
    import scipy.linalg  # imported here: loading a cached fit needs none of it

    Ac = scipy.linalg.logm(Ad) / dt_s
    if np.max(np.abs(np.imag(Ac))) > 1e-8 * max(np.max(np.abs(Ac)), 1e-300):
        return None
    Ac = np.real(Ac)
    if np.max(np.linalg.eigvals(Ac).real) >= 0:
        return None
    return Ac, Vn[:, :1].copy(), Un[:1, :].copy()


def radiation_state_space(db, rel_tol: float = 0.01, *, dt_s: float = 0.05,
                          duration_s: float = 40.0, max_order: int = 20) -> RadiationStateSpace:
    """Fit a stable state-space model of the radiation convolution of ``db``.

    Parameters
    ----------
    db : HydroDatabase
    rel_tol : float, optional
        Target relative L2 kernel-fit error (default 1 %).
    dt_s : float, optional
        Kernel sampling step for the realisation, s; must resolve ω_max (π/dt_s > ω_max).
    duration_s : float, optional
        Length of kernel fitted, s (K(t) of a heaving cylinder dies out within ~20 s).
    max_order : int, optional
        Largest order tried.

    Returns
    -------
    RadiationStateSpace

    Raises
    ------
    ParameterError
        Bad arguments, or no order up to ``max_order`` meets ``rel_tol``.
    """
    if not (0 < rel_tol < 1):
        raise ParameterError(f"rel_tol must be in (0, 1), got {rel_tol!r}")
    if not (dt_s > 0 and duration_s > 10 * dt_s):
        raise ParameterError(f"need dt_s > 0 and duration_s > 10 dt_s, got {dt_s!r}, "
                             f"{duration_s!r}")
    if not (2 <= max_order):
        raise ParameterError(f"max_order must be at least 2, got {max_order!r}")
    if np.pi / dt_s < db.omega_max:
        raise ParameterError(f"dt_s = {dt_s:g} s does not resolve the database's highest "
                             f"frequency {db.omega_max:g} rad/s (need pi/dt_s above it)")
    n_samples = int(round(duration_s / dt_s)) + 1
    n_rows = n_samples // 2
    t = dt_s * np.arange(n_samples)
    k = radiation_kernel(db, t)
    import scipy.linalg

    hankel = scipy.linalg.hankel(k[:n_rows], k[n_rows - 1:2 * n_rows - 1])
    U, s, Vt = np.linalg.svd(hankel)
    norm = np.linalg.norm(k)
    best = None
    for order in range(2, min(max_order, n_rows - 1) + 1):
        realised = _realise(k, n_rows, order, U, s, Vt, dt_s)
        if realised is None:
            continue
        A, B, C = realised
        model = RadiationStateSpace(A, B, C, order, 0.0, dt_s, duration_s)
        error = float(np.linalg.norm(model.kernel(t) - k) / norm)
        if best is None or error < best[1]:
            best = ((A, B, C, order), error)
        if error <= rel_tol:
            return RadiationStateSpace(A, B, C, order, error, dt_s, duration_s)
    found = "no realisable order" if best is None else f"best {best[1]:.3g} at order {best[0][3]}"
    raise ParameterError(f"radiation_state_space: no stable order up to {max_order} meets "
                         f"rel_tol = {rel_tol:g} ({found})")
