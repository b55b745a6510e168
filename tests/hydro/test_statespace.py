"""Radiation state-space model against the direct convolution."""
from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from wectune.errors import ParameterError
from wectune.hydro import radiation_kernel, radiation_state_space


@pytest.fixture(scope="module")
def rss(shipped_db):
    return radiation_state_space(shipped_db, rel_tol=0.01)


def test_stable_low_order_meeting_tolerance(rss):
    assert np.max(np.linalg.eigvals(rss.A).real) < 0
    assert 2 <= rss.order <= 8
    assert rss.fit_error <= 0.01


def test_tighter_tolerance_raises_order(shipped_db, rss):
    tight = radiation_state_space(shipped_db, rel_tol=0.002)
    assert tight.fit_error <= 0.002 and tight.order >= rss.order


def test_frequency_response_matches_database(shipped_db, rss):
    # K̂(w) = B(w) + i w (A(w) - A_inf); within 3 % of max |K̂| over the wave band
    w = np.linspace(0.3, 3.0, 28)
    target = shipped_db.radiation_damping_N_s_per_m(w) + 1j * w * (
        shipped_db.added_mass_kg(w) - shipped_db.added_mass_inf_kg)
    assert np.max(np.abs(rss.frequency_response(w) - target)) < 0.03 * np.max(np.abs(target))


def _velocity_history(dt_s, n):
    """Heave velocity of a body in an irregular sea: a JONSWAP-like sum with a ramp."""
    rng = np.random.default_rng(7)
    t = dt_s * np.arange(n)
    w = np.linspace(0.3, 2.5, 80)
    amp = (w / 0.8) ** -5 * np.exp(-1.25 * (w / 0.8) ** -4) * 0.4
    phase = rng.uniform(0, 2 * np.pi, w.size)
    ramp = np.minimum(t / 30.0, 1.0)
    return t, ramp * np.sum(amp[:, None] * np.cos(np.outer(w, t) + phase[:, None]), axis=0)


def test_response_matches_direct_convolution(shipped_db, rss):
    dt = 0.05
    t, v = _velocity_history(dt, 8000)            # 400 s
    k = radiation_kernel(shipped_db, np.arange(0.0, 60.0, dt))
    direct = np.convolve(v, k)[: v.size] * dt
    direct -= 0.5 * dt * k[0] * v                  # trapezoid end correction at τ = t
    # state-space with a first-order hold on v (exact for piecewise-linear input)
    n = rss.order
    big = np.zeros((n + 2, n + 2))
    big[:n, :n] = rss.A * dt
    big[:n, n:n + 1] = rss.B * dt
    big[n, n + 1] = 1.0
    e = scipy.linalg.expm(big)
    phi, g0, g1 = e[:n, :n], e[:n, n:n + 1], e[:n, n + 1:n + 2]
    z = np.zeros((n, 1))
    out = np.empty_like(v)
    out[0] = 0.0
    for i in range(1, v.size):
        z = phi @ z + g0 * v[i - 1] + g1 * (v[i] - v[i - 1])
        out[i] = (rss.C @ z)[0, 0]
    err = np.linalg.norm(out - direct) / np.linalg.norm(direct)
    assert err < 0.005


def test_bad_tolerance_is_refused(shipped_db):
    with pytest.raises(ParameterError):
        radiation_state_space(shipped_db, rel_tol=0.0)
    with pytest.raises(ParameterError, match="no stable order"):
        radiation_state_space(shipped_db, rel_tol=1e-9, max_order=3)


def test_sampling_step_must_resolve_the_grid(shipped_db):
    with pytest.raises(ParameterError, match="does not resolve"):
        radiation_state_space(shipped_db, dt_s=1.0)
