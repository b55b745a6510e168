"""Excitation-force observer: recovery of fe on irregular seas, graceful degradation with
noise and model mismatch, the steady-state gain, the compiled update against a plain
reference, determinism and validation."""
from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from scipy.linalg import expm

from wectune.errors import ParameterError
from wectune.observer import ObserverConfig, build_observer, goodness_of_fit, observe
from wectune.observer.model import measurement_noise

FACTOR = 8  # simulation steps per 1.28 Hz record sample at dt ≈ 0.098 s


@pytest.fixture(scope="module")
def body():
    from wectune.hydro import load_database, radiation_state_space

    db = load_database()
    return db, radiation_state_space(db)


def _trajectory(db, rss, spec, controller="reactive", omega=0.8, fmax=5e5):
    import wectune.waves as waves
    from wectune.control import pto_gains
    from wectune.sim import simulate

    rec = waves.load_record(spec) if isinstance(spec, str) else spec
    fe = waves.excitation_force(rec, db)
    return simulate(fe, db, schedule=pto_gains(controller, omega, db), fmax_N=fmax, rss=rss,
                    timeseries=True).timeseries


@pytest.fixture(scope="module")
def s2(body):
    db, rss = body
    return _trajectory(db, rss, "builtin:S2")


@pytest.fixture(scope="module")
def hebrides(body, hebrides_dir):
    import wectune.waves as waves

    db, rss = body
    files = sorted(p for p in hebrides_dir.iterdir() if p.suffix == ".raw")
    return _trajectory(db, rss, waves.load_record(str(files[5])))


@pytest.mark.parametrize("kw", [{}, {"rate": "controller"},
                                {"model": "random-walk", "rate": "controller"}])
def test_perfect_model_no_noise_recovers_fe(body, s2, hebrides, kw):
    """Goodness of fit (1 − ‖f̂ − f‖/‖f − f̄‖) ≥ 0.95 after the transient, on a synthetic
    bimodal sea and on a measured Hebrides sea."""
    db, rss = body
    for traj in (s2, hebrides):
        out = observe(traj, db, rss, ObserverConfig(**kw), factor=FACTOR)
        assert out.attrs["goodness_of_fit"] >= 0.95, (kw, out.attrs["goodness_of_fit"])


def test_random_walk_at_the_buoy_rate_is_reported(body, hebrides):
    """The random walk sampled at 1.28 Hz lags the force (a finding, not a target): it stays
    a usable estimate (≥ 0.9) but below the harmonic model."""
    db, rss = body
    rw = observe(hebrides, db, rss, ObserverConfig(model="random-walk"), factor=FACTOR)
    ho = observe(hebrides, db, rss, ObserverConfig(), factor=FACTOR)
    print(f"\nGoF at 1.28 Hz: harmonic {ho.attrs['goodness_of_fit']:.4f}, random walk "
          f"{rw.attrs['goodness_of_fit']:.4f}")
    assert 0.9 <= rw.attrs["goodness_of_fit"] < ho.attrs["goodness_of_fit"]


def test_noise_degrades_gracefully(body, hebrides):
    """The fit falls monotonically with the sensor noise and does not collapse: at 5 cm and
    5 cm/s (about a tenth of the motion's standard deviation) it is still above 0.7."""
    db, rss = body
    gofs = []
    for std in (0.0, 0.002, 0.005, 0.01, 0.02, 0.05):
        cfg = ObserverConfig(x_noise_std_m=std, v_noise_std_m=std, seed=1)
        gofs.append(observe(hebrides, db, rss, cfg, factor=FACTOR).attrs["goodness_of_fit"])
    print("\nGoF vs noise std 0, 2, 5, 10, 20, 50 mm:", np.round(gofs, 4).tolist())
    assert all(a >= b for a, b in zip(gofs, gofs[1:]))
    assert gofs[-1] > 0.7


def test_model_mismatch_degrades_the_fit(body, hebrides):
    db, rss = body
    perfect = observe(hebrides, db, rss, ObserverConfig(), factor=FACTOR).attrs[
        "goodness_of_fit"]
    rows = {}
    for kw in ({"added_mass_scale": 1.2}, {"added_mass_scale": 0.8}, {"damping_scale": 1.2},
               {"damping_scale": 0.8}):
        g = observe(hebrides, db, rss, ObserverConfig(**kw), factor=FACTOR).attrs[
            "goodness_of_fit"]
        rows[str(kw)] = round(g, 4)
        assert 0.5 < g < perfect
    print("\nGoF with mismatch:", rows, "perfect", round(perfect, 4))


def test_error_does_not_depend_on_the_pto_with_a_perfect_model(body):
    """With a perfect model and the PTO force known, the estimation error of a linear observer
    does not depend on the PTO (it cancels from the error dynamics)."""
    db, rss = body
    a = observe(_trajectory(db, rss, "builtin:S1", "passive", 0.7), db, rss, factor=FACTOR)
    b = observe(_trajectory(db, rss, "builtin:S1", "reactive", 0.9, None), db, rss,
                factor=FACTOR)
    ea = a.excitation_force_estimate_N - a.excitation_force_N
    eb = b.excitation_force_estimate_N - b.excitation_force_N
    scale = float(np.abs(a.excitation_force_N).max())
    assert float(np.abs(ea - eb).max()) < 1e-6 * scale
    assert float(np.abs(ea).max()) > 1e-3 * scale  # the error itself is not zero


def test_steady_state_gain_is_the_limit_of_the_kalman_recursion(body):
    db, rss = body
    m = build_observer(ObserverConfig(n_components=6), db, rss, 0.78125 / FACTOR, FACTOR)
    nb, n = m.n_body, m.n_states
    phi = np.zeros((n, n))
    phi[:nb, :nb] = m.phi_bb
    phi[:nb, nb:] = m.phi_be
    for j in range(m.phi_ee.shape[0]):
        sl = slice(nb + 2 * j, nb + 2 * j + 2)
        phi[sl, sl] = m.phi_ee[j]
    qd = m.p_steady - phi @ (m.p_steady - m.p_steady @ _h(n).T @ np.linalg.solve(
        _h(n) @ m.p_steady @ _h(n).T + m.r_matrix, _h(n) @ m.p_steady)) @ phi.T
    p = np.eye(n) * 1e12
    for _ in range(3000):
        k = p @ _h(n).T @ np.linalg.inv(_h(n) @ p @ _h(n).T + m.r_matrix)
        p = phi @ (p - k @ _h(n) @ p) @ phi.T + qd
    k = p @ _h(n).T @ np.linalg.inv(_h(n) @ p @ _h(n).T + m.r_matrix)
    np.testing.assert_allclose(k, m.gain, rtol=1e-6, atol=1e-9 * np.abs(m.gain).max())


def _h(n):
    h = np.zeros((2, n))
    h[0, 0] = h[1, 1] = 1.0
    return h


def test_compiled_observer_matches_a_plain_kalman_filter(body, s2):
    """The structured compiled update against dense matrix algebra (Φ from one matrix
    exponential of the augmented system, the PTO response stepped at the simulation rate)."""
    db, rss = body
    from wectune.sim.discretise import continuous_matrices, discretise

    cfg = ObserverConfig(n_components=5, x_noise_std_m=0.01, v_noise_std_m=0.01, seed=4)
    traj = s2.isel(time=slice(0, 4001))
    out = observe(traj, db, rss, cfg, factor=FACTOR)
    dt = float(traj.time[1] - traj.time[0])
    m = build_observer(cfg, db, rss, dt, FACTOR)
    a_b, b_b, _ = continuous_matrices(db.mass_kg + db.added_mass_inf_kg,
                                      db.hydrostatic_stiffness_N_per_m, rss)
    from wectune.observer.model import excitation_model

    a_e, row, _, _, _, _ = excitation_model(cfg, db)
    nb, ne = a_b.shape[0], a_e.shape[0]
    a = np.zeros((nb + ne, nb + ne))
    a[:nb, :nb], a[:nb, nb:], a[nb:, nb:] = a_b, np.outer(b_b, row), a_e
    phi = expm(a * dt * FACTOR)
    sim = discretise(db.mass_kg + db.added_mass_inf_kg, db.hydrostatic_stiffness_N_per_m, rss,
                     dt)
    x, v, fp = (traj[k].values for k in ("position_m", "velocity_m_s", "pto_force_N"))
    noise = measurement_noise(cfg, out.sizes["time"])
    xh = np.zeros(nb + ne)
    r = np.zeros(nb)
    ref = []
    for k in range(out.sizes["time"]):
        j = k * FACTOR
        if k:
            xh = phi @ xh
            xh[:nb] += r
        y = np.array([x[j], v[j]]) + noise[k]
        xh = xh + m.gain @ (y - xh[:2])
        ref.append(row @ xh[nb:])
        r = np.zeros(nb)
        for i in range(FACTOR):
            if j + i + 1 < x.size:
                r = sim.phi @ r + sim.g0 * fp[j + i] + sim.g1 * fp[j + i + 1]
    np.testing.assert_allclose(out.excitation_force_estimate_N.values, ref, rtol=0,
                               atol=1e-7 * np.abs(ref).max())


def test_deterministic_for_a_seed(body, s2):
    db, rss = body
    traj = s2.isel(time=slice(0, 3001))
    cfg = ObserverConfig(x_noise_std_m=0.01, v_noise_std_m=0.02, seed=7)
    a = observe(traj, db, rss, cfg, factor=FACTOR).excitation_force_estimate_N.values
    b = observe(traj, db, rss, cfg, factor=FACTOR).excitation_force_estimate_N.values
    c = observe(traj, db, rss, ObserverConfig(x_noise_std_m=0.01, v_noise_std_m=0.02, seed=8),
                factor=FACTOR).excitation_force_estimate_N.values
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    noise = measurement_noise(cfg, 20000)
    np.testing.assert_allclose(noise.std(axis=0), [0.01, 0.02], rtol=0.03)


def test_goodness_of_fit_definition():
    f = np.sin(np.linspace(0, 20, 500))
    assert goodness_of_fit(f, f) == 1.0
    assert goodness_of_fit(np.full_like(f, f.mean()), f) == pytest.approx(0.0)
    assert goodness_of_fit(f + 0.1 * f.std(), f) == pytest.approx(1 - 0.1 * f.std() /
                                                                    f.std(), rel=1e-12)


@pytest.mark.parametrize("kw,match", [({"model": "ar"}, "model"), ({"rate": "fast"}, "rate"),
                                      ({"n_components": 0}, "n_components"),
                                      ({"band_rad_s": (1.0, 0.5)}, "band_rad_s"),
                                      ({"band_rad_s": "x"}, "band_rad_s"),
                                      ({"x_noise_std_m": -1}, "x_noise_std_m"),
                                      ({"seed": -1}, "seed"),
                                      ({"added_mass_scale": 0}, "added_mass_scale"),
                                      ({"prior_hs_m": float("nan")}, "prior_hs_m")])
def test_bad_configuration(kw, match):
    with pytest.raises(ParameterError, match=match):
        ObserverConfig(**kw)


def test_band_must_be_below_the_observers_nyquist(body):
    db, rss = body
    with pytest.raises(ParameterError, match="Nyquist"):
        build_observer(ObserverConfig(band_rad_s=(0.3, 4.5)), db, rss, 0.78125 / 8, 8)


def test_observe_needs_the_measurements(body):
    db, rss = body
    ds = xr.Dataset({"position_m": ("time", np.zeros(10))}, coords={"time": np.arange(10.0)})
    with pytest.raises(ParameterError, match="velocity_m_s"):
        observe(ds, db, rss)
