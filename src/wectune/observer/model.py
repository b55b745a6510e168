"""Kalman observer of the excitation force from the measured heave motion.

The observer's model is the Cummins state-space of the simulator (:mod:`wectune.sim.discretise`)
with the radiation states, augmented with a model of the excitation force:

    ẋ = v,   (m + A∞) v̇ = fe + fp − S x − C z,   ż = A_r z + B_r v,   fe = h·e,   ė = A_e e + w

* ``"harmonic"``: N damped oscillators at ω_j evenly spaced over the band, e_j = [a_j, b_j],
  ȧ_j = −λ a_j − ω_j b_j, ḃ_j = ω_j a_j − λ b_j, fe = Σ a_j, with white noise of intensity
  q_j = 2λσ_j² on a_j and b_j (so each oscillator is a stationary process of variance σ_j²
  and bandwidth ~2λ; λ defaults to half the spacing, so the oscillators tile the band);
* ``"random-walk"``: ḟe = w with intensity q = Σ ω² σ²(ω) (the prior's mean-square rate of
  change of the force).

The prior force spectrum is |He(ω)|² S_ζ(ω) with a flat elevation spectrum over the band whose
significant wave height is ``prior_hs_m``: σ_j² = |He(ω_j)|² (Hs/4)² Δω / (ω_hi − ω_lo). This
is where He enters the observer (its scaling by ``excitation_scale`` misjudges the force level
only; the observer never uses He otherwise). The measurements are x and v with noise of
standard deviations σx, σv; the filter assumes max(σ, floor) so that a noise-free run still
has a well-posed Riccati equation.

Discretisation, at the observer's sampling interval Δ (the buoy's, or the simulation step):
the augmented linear system is discretised exactly (matrix exponential; Q by Van Loan's
method). The PTO force is not modelled as noise: the controller knows it at every simulation
sample, and its response over an observer interval is accumulated at the simulation rate with
the same first-order-hold discretisation as the simulator (with the observer's, possibly
mismatched, model). The gain is the steady-state Kalman gain (discrete algebraic Riccati
equation), so one update costs a few hundred multiply-adds: the augmented transition matrix is
block triangular (the excitation model does not depend on the body) and its excitation block
is block diagonal, and the kernel multiplies by the blocks only.

Model mismatch: ``added_mass_scale`` multiplies A∞ (the only place A(ω) enters the time-domain
model; its memory part A(ω) − A∞ follows from B by Kramers–Kronig), ``damping_scale``
multiplies the radiation kernel (B(ω) and with it the memory part: C_r scaled), and
``excitation_scale`` multiplies He in the prior.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.linalg import expm, solve_discrete_are

from wectune.errors import ParameterError

MODELS = ("harmonic", "random-walk")
RATES = ("buoy", "controller")


def _positive(name: str, value, allow_zero: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"observer: {name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ParameterError(f"observer: {name} must be a finite number "
                             f"{'>= 0' if allow_zero else '> 0'}, got {value!r}")
    return v


@dataclasses.dataclass(frozen=True)
class ObserverConfig:
    """Settings of the excitation-force observer (validated on construction).

    Parameters
    ----------
    model : {"harmonic", "random-walk"}
        Excitation-force model. Default "harmonic".
    n_components : int
        Number of oscillators of the harmonic model. Default 16.
    band_rad_s : (float, float)
        Band of the oscillators and of the prior force spectrum, rad/s. Default (0.3, 2.0).
    damping_1_s : float, optional
        Damping λ of each oscillator, 1/s; default half the spacing of their frequencies.
    prior_hs_m : float
        Significant wave height of the prior's flat elevation spectrum, m. Default 2.
    x_noise_std_m, v_noise_std_m : float
        Standard deviations of the (Gaussian, white) noise on the measured position (m) and
        velocity (m/s). Default 0.
    min_x_std_m, min_v_std_m_s : float
        Smallest noise the filter assumes, m and m/s. Default 1e-3.
    seed : int
        Seed of the measurement noise (``numpy.random.default_rng``). Default 0.
    added_mass_scale, damping_scale, excitation_scale : float
        Model mismatch: factors on A∞, on the radiation kernel (B) and on He of the observer's
        model. Default 1 (perfect model).
    rate : {"buoy", "controller"}
        Sampling of the observer: the record's interval (1.28 Hz for a Waverider) or every
        simulation step (the rate at which the controller applies its force). Default "buoy".
    """

    model: str = "harmonic"
    n_components: int = 16
    band_rad_s: tuple = (0.3, 2.0)
    damping_1_s: float | None = None
    prior_hs_m: float = 2.0
    x_noise_std_m: float = 0.0
    v_noise_std_m: float = 0.0
    min_x_std_m: float = 1e-3
    min_v_std_m_s: float = 1e-3
    seed: int = 0
    added_mass_scale: float = 1.0
    damping_scale: float = 1.0
    excitation_scale: float = 1.0
    rate: str = "buoy"

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ParameterError(f"observer: model must be one of {list(MODELS)}, got "
                                 f"{self.model!r}")
        if self.rate not in RATES:
            raise ParameterError(f"observer: rate must be one of {list(RATES)}, got "
                                 f"{self.rate!r}")
        n = self.n_components
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= 200:
            raise ParameterError(f"observer: n_components must be an integer in [1, 200], got "
                                 f"{n!r}")
        object.__setattr__(self, "n_components", int(n))
        try:
            lo, hi = (float(b) for b in self.band_rad_s)
        except (TypeError, ValueError):
            raise ParameterError(f"observer: band_rad_s must be two frequencies (rad/s), got "
                                 f"{self.band_rad_s!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
            raise ParameterError(f"observer: band_rad_s must satisfy 0 < low < high, got "
                                 f"{self.band_rad_s!r}")
        object.__setattr__(self, "band_rad_s", (lo, hi))
        if self.damping_1_s is not None:
            object.__setattr__(self, "damping_1_s", _positive("damping_1_s", self.damping_1_s))
        for name in ("prior_hs_m", "min_x_std_m", "min_v_std_m_s", "added_mass_scale",
                     "damping_scale", "excitation_scale"):
            object.__setattr__(self, name, _positive(name, getattr(self, name)))
        for name in ("x_noise_std_m", "v_noise_std_m"):
            object.__setattr__(self, name, _positive(name, getattr(self, name), allow_zero=True))
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) \
                or self.seed < 0:
            raise ParameterError(f"observer: seed must be a non-negative integer, got "
                                 f"{self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))

    @property
    def assumed_std(self) -> tuple[float, float]:
        """Noise standard deviations the filter assumes: max(noise, floor) for x (m), v (m/s)."""
        return (max(self.x_noise_std_m, self.min_x_std_m),
                max(self.v_noise_std_m, self.min_v_std_m_s))

    def to_attrs(self) -> dict:
        """The settings as netCDF-friendly attributes (``observer_<name>``)."""
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if v is None:
                continue
            out[f"observer_{f.name}"] = list(v) if isinstance(v, tuple) else v
        return out


@dataclasses.dataclass(frozen=True)
class ObserverModel:
    """The discretised observer for one configuration, body and sampling (see the module
    docstring). Arrays are read by the compiled kernels.

    Attributes
    ----------
    config : ObserverConfig
    dt_s : float
        Observer sampling interval, s.
    steps : int
        Simulation steps per observer sample.
    n_body : int
        Body and radiation states (x, v, z).
    n_exc : int
        Excitation-model states.
    block : int
        Size of the diagonal blocks of the excitation model (2 harmonic, 1 random walk).
    phi_bb, phi_be, phi_ee : ndarray
        Blocks of the transition matrix over one observer interval: body→body (nb×nb),
        excitation→body (nb×ne), and the excitation model's diagonal blocks (ne/block, block,
        block).
    phi_sim, g0_sim, g1_sim : ndarray
        The observer model's body over one simulation step (FOH, as the simulator), for the
        response to the known PTO force.
    gain : ndarray
        (n, 2) steady-state Kalman gain (on the prior's innovation in x, v).
    fe_row : ndarray
        (ne,) fe = fe_row · e.
    omega_rad_s : ndarray
        Frequencies of the oscillators (empty for the random walk), rad/s.
    prior_std_N : ndarray
        σ_j of each oscillator (harmonic) or the prior force std over the band (random walk), N.
    q_continuous : ndarray
        Noise intensities of the excitation states.
    r_matrix : ndarray
        (2, 2) measurement covariance assumed.
    p_steady : ndarray
        Steady-state prior covariance.
    time_constant_s : float
        Slowest time constant of the error dynamics (I − K H) Φ, s.
    """

    config: ObserverConfig
    dt_s: float
    steps: int
    n_body: int
    n_exc: int
    block: int
    phi_bb: np.ndarray
    phi_be: np.ndarray
    phi_ee: np.ndarray
    phi_sim: np.ndarray
    g0_sim: np.ndarray
    g1_sim: np.ndarray
    gain: np.ndarray
    fe_row: np.ndarray
    omega_rad_s: np.ndarray
    prior_std_N: np.ndarray
    q_continuous: np.ndarray
    r_matrix: np.ndarray
    p_steady: np.ndarray
    time_constant_s: float

    @property
    def n_states(self) -> int:
        """All states of the augmented model."""
        return self.n_body + self.n_exc

    @property
    def transient_s(self) -> float:
        """Time after which the error from the initial state has decayed below 1 %:
        5 × the slowest time constant (and at least 60 s), s."""
        return max(60.0, 5.0 * self.time_constant_s)


def _he_abs(db, omega: np.ndarray) -> np.ndarray:
    from wectune.waves.force import excitation_on_fft_grid

    return np.abs(excitation_on_fft_grid(db, np.asarray(omega, dtype=float)))


def excitation_model(cfg: ObserverConfig, db) -> tuple:
    """Continuous excitation model: (A_e, fe_row, q (per state), ω_j, σ_j, block)."""
    lo, hi = cfg.band_rad_s
    s_zeta = (cfg.prior_hs_m / 4.0) ** 2 / (hi - lo)    # flat elevation spectrum, m² s/rad
    if cfg.model == "harmonic":
        n = cfg.n_components
        if n == 1:
            omega = np.array([0.5 * (lo + hi)])
            spacing = hi - lo
        else:
            omega = np.linspace(lo, hi, n)
            spacing = (hi - lo) / (n - 1)
        lam = 0.5 * spacing if cfg.damping_1_s is None else cfg.damping_1_s
        sigma2 = (cfg.excitation_scale * _he_abs(db, omega)) ** 2 * s_zeta * spacing
        a_e = np.zeros((2 * n, 2 * n))
        fe_row = np.zeros(2 * n)
        q = np.zeros(2 * n)
        for j in range(n):
            a_e[2 * j:2 * j + 2, 2 * j:2 * j + 2] = [[-lam, -omega[j]], [omega[j], -lam]]
            fe_row[2 * j] = 1.0
            q[2 * j] = q[2 * j + 1] = 2.0 * lam * sigma2[j]
        return a_e, fe_row, q, omega, np.sqrt(sigma2), 2
    grid = np.linspace(lo, hi, 257)
    dens = (cfg.excitation_scale * _he_abs(db, grid)) ** 2 * s_zeta   # N² s/rad
    var = np.trapezoid(dens, grid)
    rate2 = np.trapezoid(grid ** 2 * dens, grid)                    # E[ḟe²], N²/s²
    return (np.zeros((1, 1)), np.ones(1), np.array([rate2]), np.zeros(0),
            np.array([math.sqrt(var)]), 1)


def build_observer(cfg: ObserverConfig, db, rss, dt_sim_s: float, factor: int) -> ObserverModel:
    """Discretise the observer for a body, a simulation step and the record's interval.

    Parameters
    ----------
    cfg : ObserverConfig
    db : HydroDatabase
        The body (the observer's model is this body with the mismatch scalings applied).
    rss : RadiationStateSpace
        Radiation state-space of ``db``.
    dt_sim_s : float
        Simulation step, s.
    factor : int
        Simulation steps per record sample.

    Returns
    -------
    ObserverModel

    Raises
    ------
    ParameterError
        The band reaches the observer's Nyquist frequency, or the Riccati equation has no
        stabilising solution.
    """
    from wectune.sim.discretise import continuous_matrices, discretise

    steps = int(factor) if cfg.rate == "buoy" else 1
    dt_obs = dt_sim_s * steps
    nyquist = math.pi / dt_obs
    if cfg.band_rad_s[1] >= nyquist:
        raise ParameterError(f"observer: band_rad_s upper edge {cfg.band_rad_s[1]} rad/s is not "
                             f"below the observer's Nyquist frequency {nyquist:.4g} rad/s")
    inertia = db.mass_kg + cfg.added_mass_scale * db.added_mass_inf_kg
    stiffness = db.hydrostatic_stiffness_N_per_m
    scaled = dataclasses.replace(rss, C=cfg.damping_scale * np.asarray(rss.C, dtype=float))
    a_b, b_b, _ = continuous_matrices(inertia, stiffness, scaled)
    nb = a_b.shape[0]
    a_e, fe_row, q, omega, sigma, block = excitation_model(cfg, db)
    ne = a_e.shape[0]
    n = nb + ne
    a = np.zeros((n, n))
    a[:nb, :nb] = a_b
    a[:nb, nb:] = np.outer(b_b, fe_row)
    a[nb:, nb:] = a_e
    qc = np.zeros((n, n))
    qc[nb:, nb:] = np.diag(q)
    # Van Loan: exp([[-A, Qc], [0, Aᵀ]] Δ) = [[·, Φ⁻¹Qd], [0, Φᵀ]]
    vl = np.zeros((2 * n, 2 * n))
    vl[:n, :n] = -a * dt_obs
    vl[:n, n:] = qc * dt_obs
    vl[n:, n:] = a.T * dt_obs
    e = expm(vl)
    phi = e[n:, n:].T
    qd = phi @ e[:n, n:]
    qd = 0.5 * (qd + qd.T)
    h = np.zeros((2, n))
    h[0, 0] = h[1, 1] = 1.0
    sx, sv = cfg.assumed_std
    r = np.diag([sx * sx, sv * sv])
    try:
        p = solve_discrete_are(phi.T, h.T, qd, r)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ParameterError(f"observer: no steady-state Kalman gain for these settings "
                             f"({exc})") from None
    gain = p @ h.T @ np.linalg.inv(h @ p @ h.T + r)
    closed = (np.eye(n) - gain @ h) @ phi
    rho = float(np.max(np.abs(np.linalg.eigvals(closed))))
    if not rho < 1.0:
        raise ParameterError("observer: the error dynamics are not stable for these settings")
    tau = -dt_obs / math.log(rho) if rho > 0 else 0.0
    nblk = ne // block
    phi_ee = np.zeros((nblk, block, block))
    for j in range(nblk):
        sl = slice(nb + j * block, nb + (j + 1) * block)
        phi_ee[j] = phi[sl, sl]
    sim = discretise(inertia, stiffness, scaled, dt_sim_s)

    def c(x):
        return np.ascontiguousarray(x, dtype=float)

    return ObserverModel(cfg, float(dt_obs), steps, nb, ne, block, c(phi[:nb, :nb]),
                         c(phi[:nb, nb:]), c(phi_ee), c(sim.phi), c(sim.g0), c(sim.g1),
                         c(gain), c(fe_row), c(omega), c(sigma), c(q), r, p, tau)


def measurement_noise(cfg: ObserverConfig, n_samples: int) -> np.ndarray:
    """The (n_samples, 2) noise on x (m) and v (m/s) at the observer's samples (seeded)."""
    rng = np.random.default_rng(cfg.seed)
    return rng.standard_normal((n_samples, 2)) * np.array([cfg.x_noise_std_m,
                                                           cfg.v_noise_std_m])


def goodness_of_fit(estimate, truth) -> float:
    """Normalised-RMSE fit 1 − ‖f̂ − f‖₂ / ‖f − mean(f)‖₂ (1 is perfect, 0 is the mean)."""
    est = np.asarray(estimate, dtype=float)
    ref = np.asarray(truth, dtype=float)
    den = float(np.linalg.norm(ref - ref.mean()))
    if den == 0.0:
        return math.nan
    return 1.0 - float(np.linalg.norm(est - ref)) / den
