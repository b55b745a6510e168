"""wectune: tune a wave energy converter's PTO to the estimated wave frequency.

Pipeline (each stage a function of plain data, see ``docs/architecture.md``)::

    hydro      -> HydroDatabase (A, B, A_inf, He, S) and the radiation state-space
    waves      -> SeaRecord (elevation), spectra and statistics, excitation force
    estimators -> estimated frequency omega_hat(t) of the excitation force
    control    -> PTO gains Bp(t), Sp(t) from omega_hat
    sim        -> Cummins time-domain simulation and performance metrics
    study      -> configuration, runner, results, figures, report, sweeps
"""
from __future__ import annotations

__version__ = "0.1.0"
