"""Hilbert-Huang transform frequency estimator (offline, as in the reference study).

Steps:

1. EMD of the whole record: the sift of the ``emd`` library (cubic-spline envelopes through
   extrema refined by parabolic interpolation, two extrema mirrored at each end, sift stopped by
   the SD criterion, library defaults otherwise), capped at N = ⌊log₂ Ns⌋ − 1 IMFs (a cap: the
   sift may stop earlier). The default backend (``library="compiled"``,
   :mod:`wectune.estimators._sift`) is that same sift compiled with numba: it gives emd's IMFs
   to ~1e-13 (tested) at a fraction of the cost (benchmarks/README.md), which matters for
   year-long sweeps. ``library="emd"`` runs emd 0.8.1 itself; PyEMD (``library="pyemd"``) is kept for
   cross-checking — the tests compare them. PyEMD's stopping rules differ, so IMF counts differ
   on broadband seas; the dominant IMF is what matters here.
2. Dominant IMF c_d = argmax of IMF energy (the residue is not a candidate).
3. Analytic signal by the FFT Hilbert transform. End effects: before the transform c_d is
   continued at both ends for ``pad_s`` seconds (default 60 s, several wave periods) by AR(8)
   linear prediction fitted to c_d, faded to zero by a half-Hann taper, and the extension is cut
   afterwards; the circular FFT then does not wrap the last wave onto the first, and a sinusoid
   is continued exactly (an even mirror about the end sample reverses the phase and leaves
   ~0.7 % frequency errors 30 s into the record at 1.28 Hz). An unstable AR fit falls back to
   the mirror (counted: ``n_end_fallback``). The AR fit is a compiled Householder least-squares
   solve, not LAPACK's, whose thread pool would make that one call cost more than the rest of
   the estimator on a busy machine. The EMD's own end effects remain: the first and
   last ``end_effect_s`` seconds (default 60 s) are less reliable; they are reported in the
   attributes, not removed.
4. Phase φ = unwrap(atan2(H[c_d], c_d)) and ω = dφ/dt by second-order central differences.
5. Negative or spiky instantaneous frequency (where the IMF's amplitude nearly vanishes or two
   modes ride together) is clipped to [omega_min, omega_max] (default [0.1, 0.9 π/Ts]) and
   counted (``n_clamped``; ``n_negative`` for samples with ω < 0 before clipping).

Mode mixing (one IMF carrying several scales, or one scale split over IMFs, the paper's stated
future work) is mitigated by ``sift``: ``"mask"`` (masked sift, Deering & Kaiser 2005: each
IMF the mean over ``mask_phases`` phases of the first IMF of the signal plus a sinusoidal mask
of amplitude ``mask_amp`` × std, the mask frequency from the zero crossings of the plain first
IMF and halved for each further IMF), ``"ensemble"`` (EEMD, Wu & Huang 2009: the mean IMFs of
``ensemble_size`` sifts of the signal plus white noise of ``ensemble_noise`` × std) or
``"ceemdan"`` (complete ensemble EMD with adaptive noise, Torres et al. 2011). The masked sift
is compiled (:func:`wectune.estimators._sift.mask_sift`, emd's ``mask_sift`` step for step, to
~1e-14, tested; the online HHT runs it too); ``library="emd"`` runs
:func:`emd.sift.mask_sift` itself with the same first mask frequency (the zero-crossing rate
of the first IMF sifted with parabolic extrema; emd's own ``"zc"`` rule sifts that IMF without
them). The ensembles run ``emd``'s implementations (:func:`emd.sift.ensemble_sift`,
:func:`emd.sift.complete_ensemble_sift`) with the same extrema options as the plain sift; their
noise is drawn from ``seed`` (NumPy's global generator, which emd uses, is restored after).

:func:`hilbert_spectrum` gives the time × frequency amplitude distribution of chosen IMFs.
"""
from __future__ import annotations

import dataclasses
import math
import warnings
from typing import Any

import numpy as np
import xarray as xr
from scipy.signal import hilbert, lfilter, lfiltic

from wectune.errors import DataError, ParameterError
from wectune.estimators import _sift
from wectune.estimators._common import (as_signal, check_optional_positive, check_positive,
                                        make_dataset)

LIBRARIES = ("compiled", "emd", "pyemd")
#: Sifts of the decomposition: the plain EMD, and three mitigations of mode mixing.
SIFTS = ("plain", "mask", "ensemble", "ceemdan")
_MIN_SAMPLES = 64
_MIN_EXTREMA = 4  # the sift needs maxima and minima to build both envelopes


@dataclasses.dataclass(frozen=True)
class HHTConfig:
    """Parameters of the HHT estimator (validated on construction).

    Parameters
    ----------
    library : str, optional
        EMD implementation: "compiled" (emd's sift with parabolic extrema, compiled), "emd" or
        "pyemd". Default: "compiled" with ``parabolic_extrema``, else "emd" (without parabolic
        refinement emd pads the extrema by Rilling's rule, which the compiled sift does not
        implement).
    max_imfs : int, optional
        Upper bound on the number of IMFs; never above ⌊log₂ Ns⌋ − 1.
    parabolic_extrema : bool
        Refine extrema by parabolic interpolation ("compiled" and "emd"; default True), see
        :func:`sift`.
    pad_s : float
        Mirror padding at each end before the Hilbert transform (s). Default 60.
    end_effect_s : float
        Length at each end documented as affected by end effects (s). Default 60.
    omega_min_rad_s, omega_max_rad_s : float, optional
        Clip band of the instantaneous frequency; default [0.1, 0.9 π/Ts].
    sift : str
        ``"plain"`` (default), ``"mask"``, ``"ensemble"`` or ``"ceemdan"`` (module docstring);
        the masked sift runs compiled or with ``library="emd"``, the ensembles need
        ``library="emd"`` (their default).
    ensemble_size : int
        Noise realisations of ``ensemble`` / ``ceemdan``. Default 8.
    ensemble_noise : float
        Their noise standard deviation over the signal's. Default 0.2 (emd's).
    mask_amp : float
        Mask amplitude over the signal's standard deviation (``mask``). Default 1 (emd's).
    mask_phases : int
        Mask phases per IMF (``mask``). Default 4 (emd's).
    seed : int
        Seed of the ensemble's noise. Default 0.
    """

    library: str | None = None
    max_imfs: int | None = None
    parabolic_extrema: bool = True
    pad_s: float = 60.0
    end_effect_s: float = 60.0
    omega_min_rad_s: float = 0.1
    omega_max_rad_s: float | None = None
    sift: str = "plain"
    ensemble_size: int = 8
    ensemble_noise: float = 0.2
    mask_amp: float = 1.0
    mask_phases: int = 4
    seed: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.parabolic_extrema, bool):
            raise ParameterError(f"parabolic_extrema must be true or false, got "
                                 f"{self.parabolic_extrema!r}")
        if self.sift not in SIFTS:
            raise ParameterError(f"sift must be one of {list(SIFTS)}, got {self.sift!r}")
        for name, low in (("ensemble_size", 1), ("mask_phases", 1), ("seed", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
                raise ParameterError(f"{name} must be an integer >= {low}, got {v!r}")
            object.__setattr__(self, name, int(v))
        for name in ("ensemble_noise", "mask_amp"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        if self.library is None:
            object.__setattr__(self, "library", "compiled" if (
                self.parabolic_extrema and self.sift in ("plain", "mask")) else "emd")
        if self.sift in ("ensemble", "ceemdan") and self.library != "emd":
            raise ParameterError(f"sift={self.sift!r} runs emd's implementation: it needs "
                                 f"library='emd', got library={self.library!r}")
        if self.sift == "mask" and self.library == "pyemd":
            raise ParameterError("sift='mask' runs compiled or with library='emd', not "
                                 "library='pyemd'")
        if self.library not in LIBRARIES:
            raise ParameterError(f"library must be one of {list(LIBRARIES)}, got "
                                 f"{self.library!r}")
        if self.library == "compiled" and not self.parabolic_extrema:
            raise ParameterError("library='compiled' implements emd's sift with parabolic "
                                 "extrema; for parabolic_extrema=false use library='emd'")
        if self.max_imfs is not None:
            try:
                m = int(self.max_imfs)
            except (TypeError, ValueError):
                raise ParameterError(f"max_imfs must be a positive integer, got "
                                     f"{self.max_imfs!r}") from None
            if m < 1 or m != float(self.max_imfs):
                raise ParameterError(f"max_imfs must be a positive integer, got "
                                     f"{self.max_imfs!r}")
            object.__setattr__(self, "max_imfs", m)
        for name in ("pad_s", "end_effect_s"):
            v = float(getattr(self, name))
            if not math.isfinite(v) or v < 0:
                raise ParameterError(f"{name} must be >= 0, got {getattr(self, name)!r}")
            object.__setattr__(self, name, v)
        object.__setattr__(self, "omega_min_rad_s",
                           check_positive("omega_min_rad_s", self.omega_min_rad_s))
        object.__setattr__(self, "omega_max_rad_s",
                           check_optional_positive("omega_max_rad_s", self.omega_max_rad_s))

    def band(self, dt_s: float) -> tuple[float, float]:
        """Clip band (rad/s) at sampling interval ``dt_s``."""
        hi = 0.9 * math.pi / dt_s if self.omega_max_rad_s is None else self.omega_max_rad_s
        if hi <= self.omega_min_rad_s:
            raise ParameterError(f"omega_max_rad_s = {hi:.6g} rad/s is not above omega_min_rad_s"
                                 f" = {self.omega_min_rad_s} at dt_s = {dt_s}")
        return self.omega_min_rad_s, hi


def imf_cap(n_samples: int) -> int:
    """Largest number of IMFs allowed for a record of ``n_samples``: ⌊log₂ Ns⌋ − 1."""
    return max(1, int(math.floor(math.log2(n_samples))) - 1)


def _count_extrema(x: np.ndarray) -> int:
    d = np.diff(x)
    d = d[d != 0.0]
    return int(np.count_nonzero(np.sign(d[1:]) != np.sign(d[:-1])))


def mitigated_sift(x: np.ndarray, max_imfs: int, config: "HHTConfig"
                   ) -> tuple[np.ndarray, np.ndarray]:
    """EMD of ``x`` by the mode-mixing mitigation ``config.sift`` (emd's implementations):
    (imfs (n_imf, n), residue (n,)), highest frequency first.

    Raises
    ------
    DataError
        If ``x`` has too few extrema to sift, or emd's sift fails on it.
    """
    n_ext = _count_extrema(x)
    if n_ext < _MIN_EXTREMA:
        raise DataError(f"hht: signal has {n_ext} extrema; EMD needs at least {_MIN_EXTREMA}")
    if config.sift == "mask" and config.library == "compiled":
        imfs, residual, status, _ = _sift.mask_sift(x, max_imfs, config.parabolic_extrema,
                                                    config.mask_amp, config.mask_phases)
        if status == _sift.NOT_CONVERGED:
            raise DataError(f"hht: the masked sift of IMF {imfs.shape[0] + 1} did not "
                            f"converge in {_sift.MAX_ITERS} iterations")
        return imfs, residual
    from wectune._optional import require

    emd = require("emd", "emd", f"the HHT with sift={config.sift!r}")
    extrema_opts = ({"parabolic_extrema": True, "method": "numpypad"}
                    if config.parabolic_extrema else None)
    state = np.random.get_state()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            if config.sift == "mask":
                first, _ = emd.sift.get_next_imf(x, extrema_opts=extrema_opts)
                z = float(np.count_nonzero(np.diff(np.sign(first[:, 0])))) / x.size / 2
                out = emd.sift.mask_sift(x, max_imfs=max_imfs, mask_amp=config.mask_amp,
                                         mask_amp_mode="ratio_sig", mask_freqs=z,
                                         nphases=config.mask_phases,
                                         extrema_opts=extrema_opts)
            elif config.sift == "ensemble":
                out = emd.sift.ensemble_sift(x, nensembles=config.ensemble_size,
                                             ensemble_noise=config.ensemble_noise,
                                             noise_seed=config.seed, max_imfs=max_imfs,
                                             extrema_opts=extrema_opts)
            else:
                out = emd.sift.complete_ensemble_sift(x, nensembles=config.ensemble_size,
                                                      ensemble_noise=config.ensemble_noise,
                                                      noise_seed=config.seed,
                                                      max_imfs=max_imfs,
                                                      extrema_opts=extrema_opts)
            if isinstance(out, tuple):  # (imfs, noise) when emd returns the noise too
                out = out[0]
    except (ValueError, np.linalg.LinAlgError, emd.sift.EMDSiftCovergeError) as exc:
        raise DataError(f"hht: the {config.sift} sift failed: {exc}") from None
    finally:
        np.random.set_state(state)
    imfs = np.ascontiguousarray(np.asarray(out, dtype=float).T)
    return imfs, x - imfs.sum(axis=0)


def sift(x: np.ndarray, max_imfs: int, library: str = "compiled",
         parabolic_extrema: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """EMD of ``x``: return (imfs (n_imf, n), residue (n,)), highest frequency first.

    ``library`` is "compiled" (:func:`wectune.estimators._sift.sift`, the same algorithm as
    "emd"), "emd" or "pyemd". With ``parabolic_extrema`` ("compiled" and "emd") each extremum is moved to the vertex of the
    parabola through it and its neighbours before the envelopes are drawn; at 1.28 Hz a wave has
    only 6-10 samples and sample-located extrema modulate the envelopes (a 0.6 rad/s tone then
    comes out with 0.8 % IF ripple instead of 0.03 %).

    Raises
    ------
    DataError
        If ``x`` has too few extrema to sift, or the sift of an IMF does not converge.
    """
    n_ext = _count_extrema(x)
    if n_ext < _MIN_EXTREMA:
        raise DataError(f"hht: signal has {n_ext} extrema; EMD needs at least {_MIN_EXTREMA}")
    if library == "compiled":
        if not parabolic_extrema:
            raise ParameterError("library='compiled' implements emd's sift with parabolic "
                                 "extrema; for parabolic_extrema=false use library='emd'")
        imfs, residual, status, _ = _sift.sift(x, max_imfs, True)
        if status == _sift.TOO_FEW_EXTREMA:
            raise DataError("hht: signal has fewer than two strict maxima or minima (flat "
                            "peaks do not count); EMD cannot sift it")
        if status == _sift.NOT_CONVERGED:
            raise DataError(f"hht: the sift of IMF {imfs.shape[0] + 1} did not converge in "
                            f"{_sift.MAX_ITERS} iterations")
        return imfs, residual
    if library == "emd":
        from wectune._optional import require

        emd = require("emd", "emd", "the HHT with library='emd'")

        with warnings.catch_warnings():
            # emd's residual-energy test calls np.log10(where=...) without out=; harmless here
            warnings.simplefilter("ignore", UserWarning)
            extrema_opts = ({"parabolic_extrema": True, "method": "numpypad"}
                            if parabolic_extrema else None)
            out = emd.sift.sift(x, max_imfs=max_imfs, extrema_opts=extrema_opts)
        # emd appends the final residue as the last column whenever it is not exactly zero
        residual = x - out.sum(axis=1) if out.shape[1] == 1 else out[:, -1]
        imfs = out.T if out.shape[1] == 1 else out[:, :-1].T
    else:
        from wectune._optional import require

        EMD = require("PyEMD", "bench", "the HHT with library='pyemd'").EMD

        decomposer = EMD()
        decomposer.emd(x, max_imf=max_imfs)
        imfs, residual = decomposer.get_imfs_and_residue()
        imfs = np.atleast_2d(imfs)
    return np.ascontiguousarray(imfs), np.ascontiguousarray(residual)


def _ar_extend(c: np.ndarray, order: int, n: int) -> np.ndarray:
    """Continue ``c`` by ``n`` samples with a least-squares AR(order) linear predictor."""
    X = np.column_stack([c[order - 1 - i:c.size - 1 - i] for i in range(order)])
    coef = _sift.ar_lstsq(X, c[order:])
    den = np.r_[1.0, -coef]
    zi = lfiltic([1.0], den, y=c[-order:][::-1])
    return lfilter([1.0], den, np.zeros(n), zi=zi)[0]


def analytic_signal(c: np.ndarray, pad_n: int, ar_order: int = 8) -> tuple[np.ndarray, int]:
    """Analytic signal of ``c`` with end extensions of ``pad_n`` samples (then cut).

    Each end is continued by AR(``ar_order``) linear prediction fitted to the whole of ``c``
    (exact for a sinusoid) and faded to zero with a half-Hann taper, so the FFT's circular
    wrap meets zeros instead of a jump. If a prediction grows beyond 3× max|c| (an unstable
    fit), that end falls back to an even mirror reflection. Returns (z, ends that fell back).
    """
    pad_n = min(pad_n, c.size - 1)
    if pad_n <= 0:
        return hilbert(c), 0
    limit = 3.0 * float(np.max(np.abs(c)))
    taper = 0.5 * (1.0 + np.cos(np.linspace(0.0, np.pi, pad_n)))
    n_fallback = 0
    ends = []
    for seq in (c[::-1], c):
        ext = _ar_extend(seq, ar_order, pad_n) if c.size > 4 * ar_order else None
        if ext is None or not np.all(np.isfinite(ext)) or np.max(np.abs(ext)) > limit:
            ext = seq[-2:-pad_n - 2:-1]  # even mirror about the end sample
            ext = np.pad(ext, (0, pad_n - ext.size))
            n_fallback += 1
        ends.append(ext * taper)
    z = hilbert(np.concatenate([ends[0][::-1], c, ends[1]]))
    return z[pad_n:pad_n + c.size], n_fallback


def instantaneous_frequency(z: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Unwrapped atan2 phase (rad) and its central-difference derivative ω (rad/s)."""
    phase = np.unwrap(np.arctan2(z.imag, z.real))
    return phase, np.gradient(phase, dt_s)


class HHTEstimator:
    """Offline HHT estimator: instantaneous frequency of the dominant IMF."""

    method = "hht"
    causal = False
    config_class = HHTConfig

    def __init__(self, config: HHTConfig | None = None, **params: Any) -> None:
        if config is not None and params:
            raise ParameterError("give either an HHTConfig or keyword parameters, not both")
        self.config = config if config is not None else HHTConfig(**params)

    def n_imfs_cap(self, n_samples: int) -> int:
        """IMF cap for a record: min(⌊log₂ Ns⌋ − 1, max_imfs)."""
        cap = imf_cap(n_samples)
        return cap if self.config.max_imfs is None else min(cap, self.config.max_imfs)

    def _sift(self, y: np.ndarray, cap: int) -> tuple[np.ndarray, np.ndarray]:
        if self.config.sift == "plain":
            return sift(y, cap, self.config.library, self.config.parabolic_extrema)
        # the mitigations sift the signal scaled to unit standard deviation (their mask and
        # noise amplitudes are relative to it anyway), then scale the IMFs back
        scale = float(np.std(y))
        imfs, residual = mitigated_sift(y / scale, cap, self.config)
        return imfs * scale, residual * scale

    def decompose(self, signal: Any, dt_s: float | None = None) -> xr.Dataset:
        """EMD of a record: Dataset with ``imfs`` (imf, time), ``residue`` and energy fractions."""
        y, time_s, dt = as_signal(signal, dt_s, method=self.method, min_samples=_MIN_SAMPLES)
        imfs, residual = self._sift(y, self.n_imfs_cap(y.size))
        energy = np.sum(imfs * imfs, axis=1) / np.sum(y * y)
        return xr.Dataset(
            {"imfs": (("imf", "time"), imfs, {"units": "", "long_name": "intrinsic mode function"}),
             "residue": ("time", residual, {"units": ""}),
             "energy_fraction": ("imf", energy, {"units": "1",
                                                 "long_name": "E_ci / E_fe"})},
            coords={"time": ("time", time_s, {"units": "s"}),
                    "imf": ("imf", np.arange(1, imfs.shape[0] + 1))},
            attrs={"library": self.config.library, "dt_s": dt,
                   "max_imfs": self.n_imfs_cap(y.size)})

    def estimate(self, signal: Any, dt_s: float | None = None) -> xr.Dataset:
        """Instantaneous frequency, amplitude and phase of the dominant IMF of a record."""
        y, time_s, dt = as_signal(signal, dt_s, method=self.method, min_samples=_MIN_SAMPLES)
        cap = self.n_imfs_cap(y.size)
        imfs, _ = self._sift(y, cap)
        energy = np.sum(imfs * imfs, axis=1) / np.sum(y * y)
        d = int(np.argmax(energy))
        z, n_fallback = analytic_signal(imfs[d], int(round(self.config.pad_s / dt)))
        phase, omega = instantaneous_frequency(z, dt)
        lo, hi = self.config.band(dt)
        n_negative = int(np.count_nonzero(omega < 0.0))
        n_clamped = int(np.count_nonzero((omega < lo) | (omega > hi)))
        omega = np.clip(omega, lo, hi)
        units = signal.attrs.get("units", "") if isinstance(signal, xr.DataArray) else ""
        return make_dataset(
            time_s, omega, method=self.method, config=self.config, n_clamped=n_clamped,
            causal=False, amplitude=np.abs(z), amplitude_units=units,
            phase=np.angle(np.exp(1j * phase)),
            extra_attrs={"n_imfs": int(imfs.shape[0]), "imf_cap": cap, "dominant_imf": d + 1,
                         "dominant_energy_fraction": float(energy[d]),
                         "n_negative": n_negative, "n_end_fallback": n_fallback,
                         "omega_min_rad_s": lo,
                         "omega_max_rad_s": hi, "end_effect_s": self.config.end_effect_s})


def hilbert_spectrum(signal: Any, dt_s: float | None = None, *, imfs: Any = None,
                     omega_edges_rad_s: Any = None, config: HHTConfig | None = None,
                     time_bin_s: float | None = None) -> xr.DataArray:
    """Hilbert spectrum: instantaneous amplitude binned by time and instantaneous frequency.

    Parameters
    ----------
    signal : array-like or xarray.DataArray
        The record (e.g. excitation force, N).
    dt_s : float, optional
        Sampling interval (s); taken from the time coordinate when None.
    imfs : sequence of int, optional
        1-based IMF numbers to include; default: the dominant IMF only.
    omega_edges_rad_s : array-like, optional
        Frequency bin edges (rad/s); default 120 bins over 0..min(3, 0.9π/Ts) rad/s.
    config : HHTConfig, optional
        EMD and end-padding settings.
    time_bin_s : float, optional
        Time bin width (s); default one sample. Amplitudes are averaged over a bin.

    Returns
    -------
    xarray.DataArray
        ``hilbert_spectrum`` (time, omega) of amplitude in the signal's units, with bin-centre
        coordinates ``time`` (s) and ``omega`` (rad/s); samples outside the edges are dropped.
    """
    cfg = config if config is not None else HHTConfig()
    est = HHTEstimator(cfg)
    dec = est.decompose(signal, dt_s)
    dt = float(dec.attrs["dt_s"])
    time_s = dec["time"].values
    n_imf = dec.sizes["imf"]
    chosen = [int(np.argmax(dec["energy_fraction"].values)) + 1] if imfs is None else list(imfs)
    for i in chosen:
        if not 1 <= int(i) <= n_imf:
            raise ParameterError(f"imfs: IMF {i} does not exist (the sift gave {n_imf})")
    if omega_edges_rad_s is None:
        edges = np.linspace(0.0, min(3.0, 0.9 * math.pi / dt), 121)
    else:
        edges = np.asarray(omega_edges_rad_s, dtype=np.float64)
        if edges.ndim != 1 or edges.size < 2 or np.any(np.diff(edges) <= 0):
            raise ParameterError("omega_edges_rad_s must be an increasing 1-D array of >= 2 "
                                 "edges")
    step = 1 if time_bin_s is None else max(1, int(round(check_positive("time_bin_s",
                                                                         time_bin_s) / dt)))
    n_t = -(-time_s.size // step)
    spec = np.zeros((n_t, edges.size - 1))
    t_idx = np.arange(time_s.size) // step
    pad_n = int(round(cfg.pad_s / dt))
    for i in chosen:
        z, _ = analytic_signal(dec["imfs"].values[int(i) - 1], pad_n)
        _, omega = instantaneous_frequency(z, dt)
        f_idx = np.searchsorted(edges, omega, side="right") - 1
        ok = (f_idx >= 0) & (f_idx < edges.size - 1)
        np.add.at(spec, (t_idx[ok], f_idx[ok]), np.abs(z)[ok])
    counts = np.bincount(t_idx, minlength=n_t)
    spec /= counts[:, None]
    t_centres = np.bincount(t_idx, weights=time_s, minlength=n_t) / counts
    units = signal.attrs.get("units", "") if isinstance(signal, xr.DataArray) else ""
    return xr.DataArray(
        spec, dims=("time", "omega"),
        coords={"time": ("time", t_centres, {"units": "s"}),
                "omega": ("omega", 0.5 * (edges[1:] + edges[:-1]), {"units": "rad/s"})},
        name="hilbert_spectrum",
        attrs={"units": units, "long_name": "Hilbert amplitude spectrum",
               "imfs": np.asarray(chosen, dtype=np.int64), "library": cfg.library,
               "omega_edges_rad_s": edges})
