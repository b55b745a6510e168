"""Signals shared by the estimator tests: the paper's two-wave excitation force, pure tones."""
from __future__ import annotations

import numpy as np
import pytest

DT_BUOY_S = 1.0 / 1.28
OMEGA_A = 2.0 * np.pi / 6.0
OMEGA_B = 2.0 * np.pi / 8.0


def two_wave_force(dt_s: float = DT_BUOY_S, duration_s: float = 1800.0):
    """fe(t) = Re{He(ωa)·2·e^{iωa t} + He(ωb)·1·e^{iωb t}} with He from the shipped database."""
    from wectune.hydro import load_database

    db = load_database()
    t = np.arange(0.0, duration_s, dt_s)
    he_a = complex(np.asarray(db.excitation_N_per_m(OMEGA_A)).reshape(-1)[0])
    he_b = complex(np.asarray(db.excitation_N_per_m(OMEGA_B)).reshape(-1)[0])
    fe = np.real(he_a * 2.0 * np.exp(1j * OMEGA_A * t) + he_b * 1.0 * np.exp(1j * OMEGA_B * t))
    return t, fe, abs(he_a) * 2.0, abs(he_b) * 1.0


@pytest.fixture(scope="session")
def two_wave():
    return two_wave_force()


def tone(omega_rad_s: float, dt_s: float, duration_s: float = 1800.0, amp: float = 3.0e5,
         phase: float = 0.3):
    t = np.arange(0.0, duration_s, dt_s)
    return t, amp * np.cos(omega_rad_s * t + phase)
