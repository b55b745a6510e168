"""Putting the excitation force on the simulation grid: step choice and band-limited upsampling."""
from __future__ import annotations

import math

from wectune.errors import ParameterError
from wectune.series import upsample_band_limited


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


__all__ = ["simulation_step", "upsample_band_limited"]
