"""Putting the excitation force on the simulation grid: step choice and band-limited upsampling."""
from __future__ import annotations

import math

import numpy as np

from wectune.errors import ParameterError


def simulation_step(dt_in_s: float, dt_max_s: float) -> tuple[float, int]:
    """Largest step ≤ ``dt_max_s`` that divides the input's sampling interval.

    An integer ratio makes the band-limited resampling exact (zero-padding of the spectrum)
    and puts every estimate on a simulation sample, so the zero-order hold is exact.

    Returns
    -------
    dt_s : float
        Simulation step, s.
    factor : int
        ``dt_in_s / dt_s`` (1 if the input is already at least as fine as ``dt_max_s``).
    """
    if not (math.isfinite(dt_max_s) and dt_max_s > 0):
        raise ParameterError(f"dt_s must be positive and finite, got {dt_max_s!r}")
    if dt_in_s <= dt_max_s * (1 + 1e-9):
        return float(dt_in_s), 1
    factor = math.ceil(dt_in_s / dt_max_s - 1e-9)
    return dt_in_s / factor, factor


def upsample_band_limited(values: np.ndarray, factor: int) -> np.ndarray:
    """Trigonometric interpolation by an integer factor (spectrum zero-padded).

    The signal is treated as one period of a periodic signal, as in the FFT computation of
    the excitation force; the interpolated points past the last sample (which would wrap to
    the first) are dropped, so the output has ``(n − 1) factor + 1`` samples and passes
    through every input sample.
    """
    x = np.asarray(values, dtype=float)
    if factor == 1:
        return x.copy()
    n = x.size
    spec = np.fft.rfft(x)
    if n % 2 == 0:
        # The Nyquist bin stands for a cosine shared by ±fs/2: split it so the
        # interpolation stays real and passes through the samples.
        spec[-1] *= 0.5
    fine = np.fft.irfft(spec, n * factor) * factor
    return fine[: (n - 1) * factor + 1]
