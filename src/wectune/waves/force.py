"""Excitation force from the wave record (a linear convolution), and band-limited resampling.

fe = he ∗ ζ with the excitation kernel he(t), the inverse Fourier transform of He(ω). The
kernel is non-causal (he(t) ≠ 0 for t < 0) but short: it is sampled on the record's grid
(the inverse real FFT of He on a long frequency grid, He → 0 above the database's grid and at
and above the record's Nyquist frequency), truncated at ±span, and convolved with the record
zero-padded outside its ends:

    fe[m] = Σ_{|d| ≤ p} h[d] ζ[m − d],     ζ[k] = 0 for k < 0 or k ≥ n,     p = span / Δt.

So fe(t) depends on ζ only within ±span of t: the force near t = 0 no longer depends on the
record's last seconds, as the circular FFT product over the whole record (the reference
study's method) made it. The sum is evaluated lag by lag in a fixed order, so each fe[m] is a
function of ζ[m − p … m + p] alone, bit for bit (this is what makes a closed loop driven by
it causal to the last bit). Away from the ends (farther than the span) the force equals the
circular one up to the truncated tail of the kernel (see :func:`kernel_span_s`).

The span is the shortest one whose kernel tail beyond it carries at most ``KERNEL_TAIL_TOL``
of the kernel's ℓ2 norm (‖h(|t| > span)‖₂ ≤ 1e-4 ‖h‖₂), capped at ``MAX_KERNEL_SPAN_S``. For
the shipped database at 1.28 Hz it is about 18 s (the tail is the 1/t ringing of He's cut-off
at 4 rad/s, ~2e-5 of the kernel's peak).

On a finer grid (``dt_s`` an integer fraction of the record's interval) the same convolution is
evaluated at the fine times, with the kernel sampled there (polyphase): for a band-limited
record (no content above its Nyquist frequency) fe(t) = Δt Σ_k he(t − t_k) ζ_k exactly, so
this is both local and exact. Other output steps use band-limited (Fourier) interpolation of
the linear force over the record extended by the span at both ends (where the force decays to
zero), which is not local.

Phase convention: a component ζ = Re(a e^{iωt}) gives fe = Re(He(ω) a e^{iωt}) — numpy's
inverse FFT synthesises e^{+iωt}, so He multiplies the FFT coefficients directly.

Resampling (:func:`resample`) is band-limited (Fourier interpolation of the periodic record):
up-sampling adds no content above the original Nyquist frequency; down-sampling discards the
content above the new Nyquist frequency. Both are exact for a trigonometric polynomial below
the lower Nyquist limit.
"""
from __future__ import annotations

import math
import weakref

import numpy as np
import xarray as xr

from wectune.errors import ParameterError
from wectune.series import _fourier_sum, resample  # noqa: F401 (resample: part of waves API)
from wectune.waves.record import SeaRecord

#: Relative ℓ2 norm of the excitation kernel allowed beyond its span.
KERNEL_TAIL_TOL = 1e-4

#: Largest span of the excitation kernel, s (a He with a large jump has a slowly decaying tail).
MAX_KERNEL_SPAN_S = 600.0


def excitation_on_fft_grid(db, omega_rad_s: np.ndarray) -> np.ndarray:
    """He(ω) on a full FFT grid, N/m.

    An FFT grid runs from 0 to the Nyquist frequency, beyond any BEM grid at both ends by
    construction; the database's documented behaviour there (He held at its lowest-frequency
    value below, 0 above) is what the excitation force needs, so its out-of-grid warning is
    not repeated for every record.
    """
    import warnings

    with warnings.catch_warnings():
        try:
            from wectune.hydro import OutOfGridWarning
        except ImportError:  # a database object from elsewhere: nothing to silence
            OutOfGridWarning = None
        if OutOfGridWarning is not None:
            warnings.simplefilter("ignore", OutOfGridWarning)
        return np.asarray(db.excitation_N_per_m(omega_rad_s), dtype=complex)


class ExcitationKernel:
    """The excitation kernel sampled for a record's grid, truncated at its span.

    Attributes
    ----------
    dt_s : float
        The record's sampling interval, s.
    factor : int
        Output samples per record sample (1: the record's own grid).
    span_n : int
        Span in record samples, p.
    taps : ndarray
        (factor, 2 p + 1): ``taps[r, d + p]`` multiplies ζ[q − d] in fe at output sample
        q·factor + r (N per m).
    """

    def __init__(self, dt_s: float, factor: int, span_n: int, taps: np.ndarray) -> None:
        self.dt_s = dt_s
        self.factor = factor
        self.span_n = span_n
        self.taps = taps
        self.taps.setflags(write=False)

    @property
    def span_s(self) -> float:
        """Span of the kernel, s: fe(t) depends on ζ within ±span_s of t only."""
        return self.span_n * self.dt_s


_KERNELS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _sampled_kernel(db, dt_s: float, factor: int) -> tuple[np.ndarray, int]:
    """Kernel on the fine grid (dt_s / factor) for lags 0 … L−1 (circular), and L."""
    max_n = int(math.ceil(MAX_KERNEL_SPAN_S / dt_s))
    n_coarse = 1 << int(math.ceil(math.log2(max(4 * max_n, 1024))))
    n_fine = n_coarse * factor
    dt_fine = dt_s / factor
    omega = 2.0 * np.pi * np.fft.rfftfreq(n_fine, d=dt_fine)
    he = excitation_on_fft_grid(db, omega)
    # ζ has no content at or above its own Nyquist frequency: the kernel must not either
    he = np.where(omega < np.pi / dt_s * (1.0 - 1e-12), he, 0.0)
    return factor * np.fft.irfft(he, n_fine), n_fine


def excitation_kernel_for(db, dt_s: float, factor: int = 1) -> ExcitationKernel:
    """The truncated excitation kernel of ``db`` for a record sampled at ``dt_s`` (cached).

    Parameters
    ----------
    db : HydroDatabase
        Provides ``excitation_N_per_m(omega)``.
    dt_s : float
        The record's sampling interval, s.
    factor : int
        Output samples per record sample.

    Returns
    -------
    ExcitationKernel
    """
    key = (float(dt_s), int(factor))
    try:
        per_db = _KERNELS.setdefault(db, {})
    except TypeError:  # an object that cannot be weakly referenced: no cache
        per_db = {}
    hit = per_db.get(key)
    if hit is not None:
        return hit
    span_n = _span_samples(db, float(dt_s), per_db)
    g, n_fine = _sampled_kernel(db, float(dt_s), int(factor))
    f = int(factor)
    taps = np.zeros((f, 2 * span_n + 1))
    for r in range(f):
        for d in range(-span_n, span_n + 1):
            lag = d * f + r
            if abs(lag) <= span_n * f:
                taps[r, d + span_n] = g[lag % n_fine]
    kernel = ExcitationKernel(float(dt_s), f, span_n, taps)
    per_db[key] = kernel
    return kernel


def _span_samples(db, dt_s: float, per_db: dict) -> int:
    key = ("span", dt_s)
    if key in per_db:
        return per_db[key]
    g, n = _sampled_kernel(db, dt_s, 1)
    half = n // 2
    max_n = min(int(math.ceil(MAX_KERNEL_SPAN_S / dt_s)), half - 1)
    lag_energy = g[1:half] ** 2 + g[n - 1:n - half:-1] ** 2   # lags ±1 … ±(half − 1)
    total = g[0] ** 2 + float(np.sum(lag_energy)) + g[half] ** 2
    if total == 0.0:
        per_db[key] = 0
        return 0
    # tail[p] = energy at lags |d| > p, for p = 0 … half − 1
    tail = np.concatenate([np.cumsum(lag_energy[::-1])[::-1], [0.0]]) + g[half] ** 2
    ok = np.flatnonzero(np.sqrt(tail / total) <= KERNEL_TAIL_TOL)
    span = int(ok[0]) if ok.size else max_n
    span = min(span, max_n)
    per_db[key] = span
    return span


def kernel_span_s(db, dt_s: float) -> float:
    """Span of the excitation kernel for a record sampled at ``dt_s``, s.

    fe(t) computed by :func:`excitation_force` depends on the elevation within ±span of t only.
    """
    return excitation_kernel_for(db, dt_s).span_s


def _convolve(elevation_m: np.ndarray, taps: np.ndarray, span_n: int, n_out: int,
              offset: int = 0) -> np.ndarray:
    """Σ_d taps[d + p] ζ[q − d] for q = offset … offset + n_out − 1, ζ zero outside [0, n)."""
    n = elevation_m.size
    lo = min(0, offset - span_n)
    hi = max(n, offset + n_out + span_n)
    padded = np.zeros(hi - lo)
    padded[-lo:n - lo] = elevation_m
    out = np.zeros(n_out)
    # lag by lag in a fixed order: out[q] is a function of ζ[q − p … q + p] only, bit for bit
    for d in range(-span_n, span_n + 1):
        c = taps[d + span_n]
        if c != 0.0:
            start = offset - d - lo
            out += c * padded[start:start + n_out]
    return out


def excitation_force_array(elevation_m: np.ndarray, fs_hz: float, db) -> np.ndarray:
    """fe(t) in N from ζ(t) in m: the linear convolution with the truncated kernel (see the
    module docstring), on the record's grid."""
    x = np.asarray(elevation_m, dtype=np.float64)
    kernel = excitation_kernel_for(db, 1.0 / fs_hz)
    return _convolve(x, kernel.taps[0], kernel.span_n, x.size)


def _fine_force(x: np.ndarray, kernel: ExcitationKernel, n_out: int) -> np.ndarray:
    f = kernel.factor
    n_q = -(-n_out // f)
    out = np.empty(n_q * f)
    for r in range(f):
        out[r::f] = _convolve(x, kernel.taps[r], kernel.span_n, n_q)
    return out[:n_out]


def excitation_force(rec: SeaRecord, db, dt_s: float | None = None) -> xr.DataArray:
    """Excitation force of a record on the database's body.

    Parameters
    ----------
    rec : SeaRecord
    db : HydroDatabase
        Provides ``excitation_N_per_m(omega)`` (complex, N/m; 0 above its grid).
    dt_s : float, optional
        Time step of the output, s. ``None`` keeps the record's grid. An integer fraction of
        the record's interval evaluates the convolution at the fine times (local and exact for a
        band-limited record); another step interpolates the force band-limited (see the
        module docstring).

    Returns
    -------
    xarray.DataArray
        ``excitation_force`` (time,) in N, coordinate ``time`` in s from the record start,
        samples at t = k·dt for 0 ≤ t < duration + one record interval (as many as the
        record has when ``dt_s`` is None). Attribute ``kernel_span_s``: fe(t) depends on the
        elevation within ±kernel_span_s of t.
    """
    x = np.asarray(rec.elevation_m, dtype=np.float64)
    dt_in = rec.dt_s
    kernel = excitation_kernel_for(db, dt_in)
    method = ("linear convolution of the zero-padded elevation with the excitation kernel "
              "truncated at +-kernel_span_s")
    if dt_s is None or abs(float(dt_s) * rec.fs_hz - 1.0) < 1e-12:
        fe = _convolve(x, kernel.taps[0], kernel.span_n, x.size)
        step = dt_in
    else:
        step = float(dt_s)
        if not (math.isfinite(step) and step > 0):
            raise ParameterError(f"dt_s must be a finite number > 0, got {dt_s}")
        ratio = dt_in / step
        factor = int(round(ratio))
        n_out = int(np.floor(x.size * ratio - 1e-9)) + 1
        if factor >= 2 and abs(ratio - factor) < 1e-9 * ratio:
            fe = _fine_force(x, excitation_kernel_for(db, dt_in, factor), x.size * factor)
            method += ", evaluated on the fine grid"
        else:
            p = kernel.span_n
            full = _convolve(x, kernel.taps[0], p, x.size + 2 * p, offset=-p)
            spec = np.fft.rfft(full)
            if full.size % 2 == 0:
                spec[-1] *= 0.5
            t = p * dt_in + step * np.arange(n_out)
            fe = _fourier_sum(spec, full.size, full.size * dt_in, t, 0.5 / step)
            method += ", band-limited interpolation onto dt_s"
    time = np.arange(fe.size) * step
    return xr.DataArray(
        fe, dims=("time",), name="excitation_force",
        coords={"time": ("time", time, {"units": "s"})},
        attrs={"units": "N", "source": rec.source, "record_hash": rec.content_hash(),
               "method": method, "kernel_span_s": kernel.span_s,
               "resampled": int(dt_s is not None)},
    )
