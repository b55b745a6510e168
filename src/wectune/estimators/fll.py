"""SOGI-FLL frequency estimator (Rodriguez et al. 2012), as used by Garcia-Rosa et al.

Continuous-time model (the reference paper's matrix row ``[0 1]`` for ν is a typo that makes the
filter unstable; the second-order generalised integrator has dν/dt = ξ)::

    ε = u − ξ,   dξ/dt = κ ω ε − ω² ν,   dν/dt = ξ,   ξ* = ω ν,   dω/dt = −Γ ε ξ*

Discretisation. The SOGI is linear for a frozen ω and is stepped with the bilinear (Tustin)
map *prewarped* at ω: inside the filter ω is replaced by ωp = (2/Ts) tan(ω Ts / 2), so the
discrete band-pass has unit gain and zero phase exactly at ω, and ξ* = ωp ν is exactly in
quadrature with ξ at ω (the trapezoidal integrator's response at ω is 1/(j ωp)). A pure tone is
therefore a fixed point at its true frequency at any sampling rate below Nyquist (forward Euler
is biased by −11 % and plain Tustin by +6 % at 1.28 Hz). The slow frequency loop is integrated
with forward Euler. ω is clamped to [omega_min, omega_max] (default [0.1, 0.9 π/Ts]); clamped
samples are counted.

Gain normalisations (``gain``):

``"lowpass"`` (default, causal, scale-free)
    Γ = γ κ ω / P̄ with P̄ a low-pass of ξ² + ξ*² (time constant ``power_tau_s``; a running mean
    while fewer than power_tau_s/Ts samples have been seen).
``"normalised"`` (the paper's form)
    Γ = γ ω on the input divided by its amplitude. With ``input_scale=None`` the batch call uses
    √2·RMS of the whole record — not causal (flagged ``causal = 0`` in the output); online use
    needs ``input_scale``.
``"instantaneous"`` (Rodriguez's)
    Γ = γ κ ω / (ξ² + ξ*²). It locks to the dominant tone rather than a spectral mean.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
from numba import njit

from wectune.errors import ParameterError
from wectune.estimators._common import (OnlineEstimator, check_dt, check_optional_positive,
                                        check_positive)

_MIN_SAMPLES = 16
GAINS = ("lowpass", "normalised", "instantaneous")
_GAIN_CODE = {name: i for i, name in enumerate(GAINS)}


@dataclasses.dataclass(frozen=True)
class FLLConfig:
    """Parameters of the SOGI-FLL estimator (validated on construction).

    Parameters
    ----------
    kappa : float
        SOGI damping gain κ (-); √2 gives a −3 dB band 0.52ω..1.93ω.
    gamma : float
        FLL integral gain γ (-). Default 0.16.
    gain : str
        Gain normalisation: "lowpass" (default), "normalised", "instantaneous".
    power_tau_s : float
        Time constant of the low-pass of ξ² + ξ*² for ``gain="lowpass"`` (s). Default 100.
    omega0_rad_s : float
        Initial frequency (rad/s). Default 0.7.
    omega_min_rad_s, omega_max_rad_s : float, optional
        Clamp band; default [0.1, 0.9 π/Ts].
    input_scale : float, optional
        Amplitude the input is divided by for ``gain="normalised"`` (input units).
    """

    kappa: float = math.sqrt(2.0)
    gamma: float = 0.16
    gain: str = "lowpass"
    power_tau_s: float = 100.0
    omega0_rad_s: float = 0.7
    omega_min_rad_s: float = 0.1
    omega_max_rad_s: float | None = None
    input_scale: float | None = None

    def __post_init__(self) -> None:
        for name in ("kappa", "gamma", "power_tau_s", "omega0_rad_s", "omega_min_rad_s"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        for name in ("omega_max_rad_s", "input_scale"):
            object.__setattr__(self, name, check_optional_positive(name, getattr(self, name)))
        if self.gain not in GAINS:
            raise ParameterError(f"gain must be one of {list(GAINS)}, got {self.gain!r}")
        if self.omega_max_rad_s is not None and self.omega_max_rad_s <= self.omega_min_rad_s:
            raise ParameterError(f"omega_max_rad_s ({self.omega_max_rad_s}) must exceed "
                                 f"omega_min_rad_s ({self.omega_min_rad_s})")

    def band(self, dt_s: float) -> tuple[float, float]:
        """Clamp band (rad/s) at sampling interval ``dt_s``; must stay below Nyquist."""
        nyq = math.pi / dt_s
        hi = 0.9 * nyq if self.omega_max_rad_s is None else self.omega_max_rad_s
        if hi >= nyq:
            raise ParameterError(f"omega_max_rad_s = {hi:.6g} rad/s must be below the Nyquist "
                                 f"frequency {nyq:.6g} rad/s at dt_s = {dt_s}")
        if hi <= self.omega_min_rad_s:
            raise ParameterError(f"omega_max_rad_s = {hi:.6g} rad/s is not above omega_min_rad_s"
                                 f" = {self.omega_min_rad_s} at dt_s = {dt_s}")
        if not self.omega_min_rad_s <= self.omega0_rad_s <= hi:
            raise ParameterError(f"omega0_rad_s = {self.omega0_rad_s} is outside the band "
                                 f"[{self.omega_min_rad_s}, {hi:.6g}] rad/s")
        return self.omega_min_rad_s, hi


# Layout of the state vector: SOGI states, frequency, previous input, power low-pass,
# samples seen, clamped count.
_XI, _NU, _W, _UPREV, _POW, _COUNT, _NCLAMP = range(7)


@njit(cache=True)
def fll_kernel(u_in, dt, state, kappa, gamma, gain_code, tau, scale, omega_lo, omega_hi,
               out_omega, out_amp, out_phase):
    """Run the SOGI-FLL over ``u_in`` in place on ``state`` (see the module layout).

    Returns the index of the first sample at which the loop diverged (non-finite state), or -1.
    """
    h = 0.5 * dt
    for k in range(u_in.size):
        u = u_in[k] / scale
        w = state[_W]
        wp = math.tan(w * h) / h  # prewarped frequency (2/Ts) tan(ω Ts / 2)
        xi = state[_XI]
        nu = state[_NU]
        # Tustin step: (I - hA) x+ = (I + hA) x + h B (u_prev + u)
        r0 = (1.0 - h * kappa * wp) * xi - h * wp * wp * nu + h * kappa * wp * (state[_UPREV] + u)
        r1 = h * xi + nu
        det = 1.0 + h * kappa * wp + h * h * wp * wp
        xi_n = (r0 - h * wp * wp * r1) / det
        nu_n = (h * r0 + (1.0 + h * kappa * wp) * r1) / det
        xq = wp * nu_n  # ξ*, in quadrature with ξ at ω
        eps = u - xi_n
        p_inst = xi_n * xi_n + xq * xq
        if gain_code == 0:
            state[_COUNT] += 1.0
            alpha = max(1.0 / state[_COUNT], dt / tau)
            state[_POW] += alpha * (p_inst - state[_POW])
            g = gamma * kappa * w / state[_POW] if state[_POW] > 0.0 else 0.0
        elif gain_code == 1:
            g = gamma * w
        else:
            g = gamma * kappa * w / p_inst if p_inst > 0.0 else 0.0
        w = w - dt * g * eps * xq
        if not (math.isfinite(w) and math.isfinite(xi_n) and math.isfinite(nu_n)):
            return k
        if w < omega_lo:
            w = omega_lo
            state[_NCLAMP] += 1.0
        elif w > omega_hi:
            w = omega_hi
            state[_NCLAMP] += 1.0
        state[_XI] = xi_n
        state[_NU] = nu_n
        state[_W] = w
        state[_UPREV] = u
        out_omega[k] = w
        out_amp[k] = scale * math.sqrt(p_inst)
        out_phase[k] = math.atan2(xq, xi_n)
    return -1


class FLLEstimator(OnlineEstimator):
    """Online SOGI-FLL frequency estimator.

    Use :meth:`estimate` for a whole record, or :meth:`reset` then :meth:`update` with chunks
    (state carried between calls; identical output to the whole-record call).
    """

    method = "fll"
    config_class = FLLConfig
    min_samples = _MIN_SAMPLES

    @property
    def causal(self) -> bool:
        """False only for the paper's whole-record input normalisation."""
        return not (self.config.gain == "normalised" and self.config.input_scale is None)

    def reset(self, dt_s: float, first_sample: float, input_scale: float | None = None) -> None:
        """Initialise at sampling interval ``dt_s`` (s) with SOGI states at rest.

        ``first_sample`` is the input before the first update (the trapezoid's left end); it is
        not consumed: feed it again through :meth:`update`. ``input_scale`` overrides the
        configured one (used by the batch call for the paper's whole-record normalisation).
        """
        cfg = self.config
        self._dt = check_dt(dt_s)
        self._lo, self._hi = cfg.band(self._dt)
        scale = cfg.input_scale if input_scale is None else check_positive("input_scale",
                                                                            input_scale)
        if cfg.gain == "normalised":
            if scale is None:
                raise ParameterError("fll: gain='normalised' online needs input_scale (the "
                                     "input's amplitude); the batch estimate() uses the record's")
        else:
            scale = 1.0 if scale is None else scale  # the other gains are scale-free
        self._scale = float(scale)
        y0 = float(first_sample)
        if not math.isfinite(y0):
            raise ParameterError(f"fll: first_sample must be finite, got {first_sample!r}")
        self._state = np.zeros(7)
        self._state[_W] = cfg.omega0_rad_s
        self._state[_UPREV] = y0 / self._scale

    @property
    def n_clamped(self) -> int:
        """Samples clamped to the band since the last reset."""
        return int(self._state[_NCLAMP]) if self._dt is not None else 0

    def _state_arrays(self) -> tuple[np.ndarray, ...]:
        return (self._state,)

    def _run_kernel(self, u, w, a, p) -> int:
        cfg = self.config
        return fll_kernel(u, self._dt, self._state, cfg.kappa, cfg.gamma, _GAIN_CODE[cfg.gain],
                          cfg.power_tau_s, self._scale, self._lo, self._hi, w, a, p)

    def _divergence_hint(self) -> str:
        cfg = self.config
        return (f"gain={cfg.gain!r}, gamma={cfg.gamma}, input_scale={self._scale:.6g}: the "
                "loop gain is too high for this input; with gain='normalised' the input must "
                "be scaled to about unit amplitude")

    def _batch_reset(self, y: np.ndarray, dt_s: float) -> None:
        scale = None
        if self.config.gain == "normalised" and self.config.input_scale is None:
            scale = math.sqrt(2.0) * float(np.sqrt(np.mean(y * y)))  # whole record: non-causal
        self.reset(dt_s, y[0], input_scale=scale)

    def _extra_attrs(self) -> dict:
        return {"input_scale_used": self._scale}
