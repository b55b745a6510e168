"""Online (causal) HHT: the dominant IMF's instantaneous frequency at the end of a sliding window.

At every update the window of the last ``window_s`` seconds that ends at the current sample is
decomposed, and the instantaneous frequency of its dominant IMF at the window's right end is
the estimate, held until the next update (every ``update_every`` samples). Before
``min_window_s`` of input has arrived the estimate is ``omega0_rad_s``; until ``window_s`` has
arrived the window is all the input so far.

One update, step by step (the offline HHT's steps, :mod:`wectune.estimators.hht`, applied to
the window, with an end treatment for the right end, where the estimate is read):

1. End treatment of the signal: the window is continued by ``extension_s`` seconds of AR
   (``ar_order``) linear prediction fitted to its last ``ar_fit_s`` seconds, so that the EMD's own end effects
   (envelopes through mirrored extrema) fall on the prediction rather than on the current
   sample. An unstable prediction (beyond 3× the window's peak) is dropped (counted in
   ``n_end_fallback``).
2. EMD of the extended window: emd's sift with parabolic extrema, compiled
   (:mod:`wectune.estimators._sift`), capped at ⌊log₂ n⌋ − 1 IMFs (or ``max_imfs``).
3. Dominant IMF: the largest energy over the window.
4. Analytic signal: the IMF over the window (its part over the prediction, which carries the
   sift's end effects, is dropped) continued at both ends by ``pad_s`` seconds of AR
   prediction, faded to zero (half-Hann), as the offline estimator does; the FFT Hilbert transform of that
   padded IMF is evaluated only at the three samples around the current one, by its circular
   kernel (which costs three dot products instead of an FFT).
5. ω at the current sample: central difference of the unwrapped phase, whose forward sample
   lies in the prediction — the estimate is that of the current sample (no half-sample delay),
   at the price of relying on the prediction. Clipped to [omega_min, omega_max] and counted.

Everything uses only the window, which ends at the current sample: the estimator is causal
(``causal = 1``). The whole step is compiled (numba), which is what lets the closed-loop
simulation call it inside its own compiled loop; a 5-minute window updated at every sample of a
30-minute 1.28 Hz record is measured in benchmarks/README.md.

Latency: the estimate is of the current sample (no algorithmic delay), held for up to
``update_every − 1`` samples; a window-based estimate still responds to a change of frequency
only as the new waves fill the window's right end — the response to a frequency step is
measured in benchmarks/README.md (``bench_observer.py``) and docs/physics.md.
"""
from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np
import xarray as xr

from wectune.errors import ParameterError
from wectune.estimators import _hht_online as _k
from wectune.estimators._common import (as_chunk, as_signal, check_dt, check_optional_positive,
                                        check_positive, make_dataset)

_MIN_SAMPLES = 64


#: Sifts the online HHT can run (the ensembles are too costly per update).
ONLINE_SIFTS = ("plain", "mask")


@dataclasses.dataclass(frozen=True)
class HHTOnlineConfig:
    """Parameters of the online HHT (validated on construction).

    Parameters
    ----------
    window_s : float
        Length of the sliding window, s. Default 300 (5 minutes).
    update_every : int
        Samples between updates (1: every sample). Default 1.
    min_window_s : float
        Input needed before the first update, s. Default 60.
    extension_s : float
        AR continuation of the window before the EMD, s (0: none). Default 10.
    pad_s : float
        AR continuation of the dominant IMF at both ends before the Hilbert transform, s.
        Default 60 (as the offline HHT).
    ar_order : int
        Order of the AR predictors. Default 8.
    ar_fit_s : float
        The AR predictors are fitted to the last (or, for the left end of the IMF, the first)
        ``ar_fit_s`` seconds. Default 100.
    max_imfs : int, optional
        Upper bound on the IMFs (never above ⌊log₂ n⌋ − 1 of the decomposed length).
    omega0_rad_s : float
        Estimate before the first update, rad/s. Default 0.7.
    omega_min_rad_s, omega_max_rad_s : float, optional
        Clip band; default [0.1, 0.9 π/Ts].
    sift : str
        ``"plain"`` (default) or ``"mask"``: the window's EMD by the compiled masked sift
        (mode-mixing mitigation, :func:`wectune.estimators._sift.mask_sift`, as the offline
        HHT's ``sift="mask"``).
    mask_amp : float
        Mask amplitude over the window's standard deviation. Default 1.
    mask_phases : int
        Mask phases per IMF. Default 4.
    """

    window_s: float = 300.0
    update_every: int = 1
    min_window_s: float = 60.0
    extension_s: float = 10.0
    pad_s: float = 60.0
    ar_order: int = 8
    ar_fit_s: float = 100.0
    max_imfs: int | None = None
    omega0_rad_s: float = 0.7
    omega_min_rad_s: float = 0.1
    omega_max_rad_s: float | None = None
    sift: str = "plain"
    mask_amp: float = 1.0
    mask_phases: int = 4

    def __post_init__(self) -> None:
        if self.sift not in ONLINE_SIFTS:
            raise ParameterError(f"sift must be one of {list(ONLINE_SIFTS)}, got "
                                 f"{self.sift!r} (the ensembles are offline only)")
        for name in ("window_s", "mask_amp", "min_window_s", "omega0_rad_s", "omega_min_rad_s", "ar_fit_s"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        for name in ("extension_s", "pad_s"):
            try:
                v = float(getattr(self, name))
            except (TypeError, ValueError):
                raise ParameterError(f"{name} must be a number >= 0, got "
                                     f"{getattr(self, name)!r}") from None
            if not math.isfinite(v) or v < 0:
                raise ParameterError(f"{name} must be >= 0, got {getattr(self, name)!r}")
            object.__setattr__(self, name, v)
        object.__setattr__(self, "omega_max_rad_s",
                           check_optional_positive("omega_max_rad_s", self.omega_max_rad_s))
        for name, lo in (("update_every", 1), ("ar_order", 1), ("max_imfs", 1),
                         ("mask_phases", 1)):
            v = getattr(self, name)
            if v is None and name == "max_imfs":
                continue
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
                raise ParameterError(f"{name} must be an integer >= {lo}, got {v!r}")
            object.__setattr__(self, name, int(v))
        if self.min_window_s > self.window_s:
            raise ParameterError(f"min_window_s ({self.min_window_s}) must not exceed window_s "
                                 f"({self.window_s})")

    def band(self, dt_s: float) -> tuple[float, float]:
        """Clip band (rad/s) at sampling interval ``dt_s``."""
        hi = 0.9 * math.pi / dt_s if self.omega_max_rad_s is None else self.omega_max_rad_s
        if hi <= self.omega_min_rad_s:
            raise ParameterError(f"omega_max_rad_s = {hi:.6g} rad/s is not above omega_min_rad_s"
                                 f" = {self.omega_min_rad_s} at dt_s = {dt_s}")
        if not self.omega_min_rad_s <= self.omega0_rad_s <= hi:
            raise ParameterError(f"omega0_rad_s = {self.omega0_rad_s} is outside the band "
                                 f"[{self.omega_min_rad_s}, {hi:.6g}] rad/s")
        return self.omega_min_rad_s, hi

    def integer_parameters(self, dt_s: float) -> np.ndarray:
        """The kernel's integer parameters at ``dt_s`` (see :mod:`._hht_online`)."""
        window_n = int(round(self.window_s / dt_s))
        min_n = int(round(self.min_window_s / dt_s))
        floor = max(_MIN_SAMPLES, 4 * self.ar_order + 2)
        if min_n < floor:
            raise ParameterError(f"hht-online: min_window_s = {self.min_window_s} s is "
                                 f"{min_n} samples at dt_s = {dt_s}; at least {floor} are "
                                 "needed")
        ip = np.zeros(_k.N_IP, dtype=np.int64)
        ip[_k.IP_WINDOW] = window_n
        ip[_k.IP_MIN] = min_n
        ip[_k.IP_EVERY] = self.update_every
        ip[_k.IP_EXT] = int(round(self.extension_s / dt_s))
        ip[_k.IP_PAD] = int(round(self.pad_s / dt_s))
        ip[_k.IP_ORDER] = self.ar_order
        ip[_k.IP_MAX_IMFS] = 0 if self.max_imfs is None else self.max_imfs
        fit_n = int(round(self.ar_fit_s / dt_s))
        if fit_n < 4 * self.ar_order + 2:
            raise ParameterError(f"hht-online: ar_fit_s = {self.ar_fit_s} s is {fit_n} samples "
                                 f"at dt_s = {dt_s}; at least {4 * self.ar_order + 2} are needed "
                                 f"for an AR({self.ar_order}) fit")
        ip[_k.IP_FIT] = fit_n
        ip[_k.IP_SIFT] = ONLINE_SIFTS.index(self.sift)
        ip[_k.IP_PHASES] = self.mask_phases
        return ip


class HHTOnlineEstimator:
    """Causal sliding-window HHT: :meth:`estimate` for a record, or :meth:`reset` then
    :meth:`update` with chunks (state carried; identical output to the whole-record call)."""

    method = "hht-online"
    causal = True
    config_class = HHTOnlineConfig

    def __init__(self, config: HHTOnlineConfig | None = None, **params: Any) -> None:
        if config is not None and params:
            raise ParameterError("give either an HHTOnlineConfig or keyword parameters, not "
                                 "both")
        self.config = config if config is not None else HHTOnlineConfig(**params)
        self._dt: float | None = None

    def reset(self, dt_s: float, first_sample: float = 0.0) -> None:
        """Initialise at sampling interval ``dt_s`` (s) with an empty window.

        ``first_sample`` is not consumed (the interface of the online estimators): feed it
        through :meth:`update`.
        """
        self._dt = check_dt(dt_s)
        cfg = self.config
        self._lo, self._hi = cfg.band(self._dt)
        self._ip = cfg.integer_parameters(self._dt)
        self._fp = np.array([self._dt, self._lo, self._hi, cfg.omega0_rad_s, cfg.mask_amp])
        self._hist = np.zeros(int(self._ip[_k.IP_WINDOW]))
        self._ist = np.zeros(_k.N_IST, dtype=np.int64)
        self._fst = np.array([cfg.omega0_rad_s, 0.0])
        n_max = int(self._ip[_k.IP_WINDOW] + 2 * self._ip[_k.IP_PAD])
        self._kh = np.zeros(n_max)
        self._elapsed = 0.0

    def kernel_state(self) -> tuple[np.ndarray, ...]:
        """The arrays the compiled step reads and updates: (hist, ip, fp, ist, fst, kh)."""
        if self._dt is None:
            raise ParameterError("hht-online: call reset(dt_s) first")
        return self._hist, self._ip, self._fp, self._ist, self._fst, self._kh

    def update(self, chunk: Any) -> np.ndarray:
        """Process a chunk of samples; return ω̂ (rad/s) for each."""
        return self.update_full(chunk)[0]

    def update_full(self, chunk: Any) -> tuple[np.ndarray, np.ndarray]:
        """Process a chunk; return (ω̂ in rad/s, the dominant IMF's amplitude in the input's
        units, 0 before the first update) for each sample, each held until the next update."""
        if self._dt is None:
            raise ParameterError("hht-online: call reset(dt_s) before update()")
        y = as_chunk(chunk, self.method)
        out = np.empty_like(y)
        amp = np.empty_like(y)
        start = time.perf_counter()
        _k.run(y, self._hist, self._ip, self._fp, self._ist, self._fst, self._kh, out, amp)
        self._elapsed += time.perf_counter() - start
        return out, amp

    @property
    def n_clamped(self) -> int:
        """Updates clipped to the band since the last reset."""
        return int(self._ist[_k.IS_CLAMPED]) if self._dt is not None else 0

    def counters(self) -> dict[str, int]:
        """Updates, failed sifts, clipped, negative and end-fallback counts since the reset."""
        ist = self._ist
        return {"n_updates": int(ist[_k.IS_UPDATES]), "n_failed": int(ist[_k.IS_FAILED]),
                "n_clamped": int(ist[_k.IS_CLAMPED]), "n_negative": int(ist[_k.IS_NEGATIVE]),
                "n_end_fallback": int(ist[_k.IS_FALLBACK])}

    def estimate(self, signal: Any, dt_s: float | None = None) -> xr.Dataset:
        """ω̂(t) of a whole record, each sample from the window that ends there."""
        y, time_s, dt = as_signal(signal, dt_s, method=self.method, min_samples=_MIN_SAMPLES)
        self.reset(dt, y[0])
        omega, amp = self.update_full(y)
        c = self.counters()
        cfg = self.config
        units = signal.attrs.get("units", "") if isinstance(signal, xr.DataArray) else ""
        return make_dataset(
            time_s, omega, method=self.method, config=cfg, n_clamped=c["n_clamped"],
            causal=True, amplitude=amp, amplitude_units=units,
            extra_attrs={**c, "omega_min_rad_s": self._lo, "omega_max_rad_s": self._hi,
                         "algorithmic_delay_s": 0.0,
                         "hold_s": (cfg.update_every - 1) * dt,
                         "first_update_s": float(time_s[0] + (self._ip[_k.IP_MIN] - 1) * dt),
                         "update_cost_s": self._elapsed / max(c["n_updates"], 1)})
