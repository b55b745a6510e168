"""Extended Kalman filter frequency estimator (Fusco & Ringwood 2010, Harvey's cyclical model).

State x = [ψ, ψ*, ω]. With c = cos(ω Ts), s = sin(ω Ts) the transition is a rotation by ω·Ts
(not ω·Ts·k as the reference paper prints: with k the filter diverges)::

    ψ⁺ = c ψ + s ψ*,   ψ*⁺ = −s ψ + c ψ*,   ω⁺ = ω,   y = ψ + η

with Jacobian J_f = [[c, s, Ts ψ*⁺], [−s, c, −Ts ψ⁺], [0, 0, 1]] and J_h = [1, 0, 0].
Q (3×3) is the process covariance, R the measurement variance (the paper's text swaps the
letters). The covariance update is in Joseph form, which keeps P symmetric positive definite.
Amplitude A = √(ψ² + ψ*²) (returned in the input's units), phase θ = atan2(−ψ*, ψ).
After each update ω is clamped to [omega_min, omega_max] (default [0.1, 0.95π/Ts]) and every
clamped sample is counted.

Input scaling. Q and R are set for a unit-amplitude input, and the ratio qψ/R decides which
frequency the filter follows (a loose ψ model tracks the amplitude²-weighted frequency, ω1 of the
force spectrum). Two ways to get unit amplitude:

* ``input_scale`` given (in the input's units): y / input_scale, a fixed scale — causal.
* ``input_scale=None`` (default): a causal running normaliser y / √(2 P̄) with P̄ the mean of y²
  over the samples seen so far (from the first non-zero one) while fewer than ``scale_tau_s / Ts`` have arrived, and an
  exponential low-pass with time constant ``scale_tau_s`` afterwards. For a sinusoid of amplitude
  a, √(2 P̄) → a. Nothing uses future samples, so the whole filter stays causal and chunked
  processing gives the same output as whole-record processing, bit for bit.

The per-sample loop is a numba kernel over state arrays that persist between calls.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
from numba import njit

from wectune.errors import ParameterError
from wectune.estimators._common import (OnlineEstimator, check_covariance, check_dt, check_optional_positive,
                                        check_positive)

_MIN_SAMPLES = 16  # fewer than this cannot show a single wave at the buoy's rate


@dataclasses.dataclass(frozen=True)
class EKFConfig:
    """Parameters of the EKF estimator (validated on construction).

    Parameters
    ----------
    r : float
        Measurement variance R (unit-amplitude input). Default 1e-2.
    q_psi : float
        Process noise density of ψ, ψ* (1/s); Q = Ts·diag(q_psi, q_psi, q_omega). Default 0.5.
    q_omega : float
        Process noise density of ω ((rad/s)²/s). Default 1e-4.
    omega0_rad_s : float
        Initial frequency (rad/s). Default 0.7.
    p0_psi, p0_omega : float
        Initial variances of ψ, ψ* (-) and ω ((rad/s)²). Defaults 1 and 0.25.
    q_matrix, p0_matrix : array-like, optional
        Full 3×3 Q (per sample, not scaled by Ts) or P0, overriding the diagonal forms; must be
        symmetric positive definite.
    omega_min_rad_s, omega_max_rad_s : float, optional
        Clamp band; default [0.1, 0.95 π/Ts].
    input_scale : float, optional
        Fixed amplitude the input is divided by (input units). None: causal running normaliser.
    scale_tau_s : float
        Time constant of the running normaliser (s). Default 60.
    """

    r: float = 1e-2
    q_psi: float = 0.5
    q_omega: float = 1e-4
    omega0_rad_s: float = 0.7
    p0_psi: float = 1.0
    p0_omega: float = 0.25
    q_matrix: Any = None
    p0_matrix: Any = None
    omega_min_rad_s: float = 0.1
    omega_max_rad_s: float | None = None
    input_scale: float | None = None
    scale_tau_s: float = 60.0

    def __post_init__(self) -> None:
        for name in ("r", "q_psi", "q_omega", "omega0_rad_s", "p0_psi", "p0_omega",
                     "omega_min_rad_s", "scale_tau_s"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        for name in ("omega_max_rad_s", "input_scale"):
            object.__setattr__(self, name, check_optional_positive(name, getattr(self, name)))
        for name in ("q_matrix", "p0_matrix"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, check_covariance(name, getattr(self, name), 3))
        if self.omega_max_rad_s is not None and self.omega_max_rad_s <= self.omega_min_rad_s:
            raise ParameterError(f"omega_max_rad_s ({self.omega_max_rad_s}) must exceed "
                                 f"omega_min_rad_s ({self.omega_min_rad_s})")

    def band(self, dt_s: float) -> tuple[float, float]:
        """Clamp band (rad/s) at sampling interval ``dt_s``."""
        hi = 0.95 * math.pi / dt_s if self.omega_max_rad_s is None else self.omega_max_rad_s
        if hi <= self.omega_min_rad_s:
            raise ParameterError(f"omega_max_rad_s = {hi:.6g} rad/s is not above omega_min_rad_s"
                                 f" = {self.omega_min_rad_s} at dt_s = {dt_s}")
        if not self.omega_min_rad_s <= self.omega0_rad_s <= hi:
            raise ParameterError(f"omega0_rad_s = {self.omega0_rad_s} is outside the band "
                                 f"[{self.omega_min_rad_s}, {hi:.6g}] rad/s")
        return self.omega_min_rad_s, hi

    def q(self, dt_s: float) -> np.ndarray:
        """Per-sample process covariance Q."""
        if self.q_matrix is not None:
            return np.array(self.q_matrix, dtype=np.float64)
        return dt_s * np.diag([self.q_psi, self.q_psi, self.q_omega])

    def p0(self) -> np.ndarray:
        """Initial state covariance P0."""
        if self.p0_matrix is not None:
            return np.array(self.p0_matrix, dtype=np.float64)
        return np.diag([self.p0_psi, self.p0_psi, self.p0_omega])


# Layout of the scalar state vector `aux` shared by the Python wrapper and the kernel.
_POW, _COUNT, _NCLAMP = 0, 1, 2


@njit(cache=True)
def _congruence(T, P, M):  # pragma: no cover - compiled
    """P ← T P Tᵀ for 3×3 arrays (M is scratch); the order of the sums is fixed."""
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for m in range(3):
                acc += T[i, m] * P[m, j]
            M[i, j] = acc
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for m in range(3):
                acc += M[i, m] * T[j, m]
            P[i, j] = acc


@njit(cache=True)
def _normalise(y, dt, scale, tau, aux):
    """Unit-amplitude sample: fixed scale, or causal running √(2·mean y²). Returns (yn, amp)."""
    if scale > 0.0:
        return y / scale, scale
    if aux[_COUNT] == 0.0 and y == 0.0:
        # leading zeros (before the first wave) would dilute the mean and blow up y/√(2P̄)
        return 0.0, 0.0
    aux[_COUNT] += 1.0
    alpha = max(1.0 / aux[_COUNT], dt / tau)
    aux[_POW] += alpha * (y * y - aux[_POW])
    amp = math.sqrt(2.0 * aux[_POW])
    if amp > 0.0:
        return y / amp, amp
    return 0.0, 0.0  # nothing but zeros so far: no information, no update of ψ


@njit(cache=True)
def ekf_step(yk, dt, x, P, Q, R, omega_lo, omega_hi, scale, tau, aux, T, M, K, out):
    """One EKF sample in place on x, P, aux (T, M, K are 3×3, 3×3, 3 scratch arrays).

    Writes ω̂, amplitude and phase into ``out[0:3]``; returns False if the state became
    non-finite (x is then left as it was after the innovation).
    """
    yn, amp = _normalise(yk, dt, scale, tau, aux)
    # --- innovation (J_h = [1, 0, 0]) ---
    S = P[0, 0] + R
    for i in range(3):
        K[i] = P[i, 0] / S
    innov = yn - x[0]
    for i in range(3):
        x[i] += K[i] * innov
    # Joseph form: P = (I - K H) P (I - K H)^T + K R K^T
    for i in range(3):
        for j in range(3):
            T[i, j] = (1.0 if i == j else 0.0) - (K[i] if j == 0 else 0.0)
    _congruence(T, P, M)
    for i in range(3):
        for j in range(3):
            P[i, j] += K[i] * R * K[j]
    if not (math.isfinite(x[0]) and math.isfinite(x[1]) and math.isfinite(x[2])):
        return False
    if x[2] < omega_lo:
        x[2] = omega_lo
        aux[_NCLAMP] += 1.0
    elif x[2] > omega_hi:
        x[2] = omega_hi
        aux[_NCLAMP] += 1.0
    out[0] = x[2]
    out[1] = amp * math.sqrt(x[0] * x[0] + x[1] * x[1])
    out[2] = math.atan2(-x[1], x[0])
    # --- prediction: rotation by ω·Ts ---
    c = math.cos(x[2] * dt)
    s = math.sin(x[2] * dt)
    p0 = c * x[0] + s * x[1]
    p1 = -s * x[0] + c * x[1]
    x[0] = p0
    x[1] = p1
    T[0, 0] = c
    T[0, 1] = s
    T[0, 2] = dt * p1
    T[1, 0] = -s
    T[1, 1] = c
    T[1, 2] = -dt * p0
    T[2, 0] = 0.0
    T[2, 1] = 0.0
    T[2, 2] = 1.0
    _congruence(T, P, M)
    for i in range(3):
        for j in range(3):
            P[i, j] += Q[i, j]
    # keep P exactly symmetric against round-off
    for i in range(3):
        for j in range(i + 1, 3):
            v = 0.5 * (P[i, j] + P[j, i])
            P[i, j] = v
            P[j, i] = v
    return True


@njit(cache=True)
def ekf_kernel(y, dt, x, P, Q, R, omega_lo, omega_hi, scale, tau, aux,
               out_omega, out_amp, out_phase):
    """Run the EKF over ``y`` in place; x, P hold the prior for the next sample.

    ``aux`` = [running power, samples seen, clamped count]; all state arrays are updated so the
    next call continues exactly where this one stopped. Returns the index of the first sample
    at which the state became non-finite, or -1.
    """
    T = np.empty((3, 3))
    M = np.empty((3, 3))
    K = np.empty(3)
    out = np.empty(3)
    for k in range(y.size):
        if not ekf_step(y[k], dt, x, P, Q, R, omega_lo, omega_hi, scale, tau, aux, T, M, K,
                        out):
            return k
        out_omega[k] = out[0]
        out_amp[k] = out[1]
        out_phase[k] = out[2]
    return -1


class EKFEstimator(OnlineEstimator):
    """Online EKF frequency estimator.

    Use :meth:`estimate` for a whole record, or :meth:`reset` then :meth:`update` with chunks
    (state carried between calls; identical output to the whole-record call).
    """

    method = "ekf"
    causal = True
    config_class = EKFConfig
    min_samples = _MIN_SAMPLES

    def reset(self, dt_s: float, first_sample: float) -> None:
        """Initialise at sampling interval ``dt_s`` (s); ``first_sample`` sets ψ0 only.

        The first sample is not consumed: feed it again through :meth:`update`.
        """
        cfg = self.config
        self._dt = check_dt(dt_s)
        self._lo, self._hi = cfg.band(self._dt)
        y0 = float(first_sample)
        if not math.isfinite(y0):
            raise ParameterError(f"ekf: first_sample must be finite, got {first_sample!r}")
        self._scale = 0.0 if cfg.input_scale is None else cfg.input_scale
        if self._scale > 0.0:
            psi0 = y0 / self._scale
        else:  # what the running normaliser makes of the first sample: ±1/√2
            psi0 = math.copysign(1.0 / math.sqrt(2.0), y0) if y0 != 0.0 else 0.0
        self._x = np.array([psi0, 0.0, cfg.omega0_rad_s])
        self._P = cfg.p0()
        self._Q = cfg.q(self._dt)
        self._aux = np.zeros(3)

    @property
    def n_clamped(self) -> int:
        """Samples clamped to the band since the last reset."""
        return int(self._aux[_NCLAMP]) if self._dt is not None else 0

    def _state_arrays(self) -> tuple[np.ndarray, ...]:
        return self._x, self._P, self._aux

    def _run_kernel(self, y, w, a, p) -> int:
        return ekf_kernel(y, self._dt, self._x, self._P, self._Q, self.config.r, self._lo,
                          self._hi, self._scale, self.config.scale_tau_s, self._aux, w, a, p)

    def _divergence_hint(self) -> str:
        return "check input_scale, r and the covariances"
