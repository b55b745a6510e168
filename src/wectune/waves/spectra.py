"""One-sided wave spectra and the sea-state statistics (README, "Wave statistics").

Conventions: every spectrum is **one-sided** and on **angular frequency** ω (rad/s), in
u²·s/rad (m²·s/rad for elevation), S(ω) = S(f)/(2π) on ω = 2πf; a Hz spectrum (u²/Hz, the
IEC / MHKiT convention) has the same moments of order 0 and the same periods. Sea-water
density ρ = 1025 kg/m³ and g = 9.81 m/s² (:mod:`wectune.constants`, the values of the
hydrodynamic database, so that wave power and absorbed power share one g); both are
parameters of the functions that use them. MHKiT's default g is 9.80665 m/s², which moves J
by −0.07 %.

Spectrum estimate (defaults, all configurable through :class:`WelchSettings`):

* Welch's method (Hann window, 50 % overlap, constant detrend of each segment, density
  scaling, mean of the segments), written with numpy so that a command that needs a spectrum
  does not import ``scipy.signal`` (its import costs more than the whole statistics,
  benchmarks/README.md); the tests hold it to ``scipy.signal.welch`` to 1e-12;
* segment length: the power of two nearest to ``segment_s`` = 400 s of samples (512 samples
  at 1.28 Hz, Δω = 2π·fs/512 = 0.0157 rad/s; 1024 at 2.5 Hz), never longer than the record;
* layout ``cover`` (default): the segments are spread evenly from the first to the last
  sample, as many as the nominal overlap needs and at least that overlap, so no sample of the
  record is left out (scipy's layout, ``layout="scipy"``, drops a tail of up to one segment
  step: up to 200 s of a 30-min record at 1.28 Hz). When ``n − nperseg`` is a multiple of the
  step the two layouts are the same segments;
* moments mₙ = Σ ωⁿ S(ω) Δω (rectangle rule on the Welch grid, IEC TS 62600-101 eq. 8, as
  MHKiT's ``frequency_moment``) over the band (``omega_min``, ``omega_max``] (default: every
  bin above 0 up to the Nyquist frequency);
* ωp: the bin of maximum S (IEC, MHKiT: Tp = 1/fp on the spectrum's grid).

Statistics (IEC TS 62600-101): Hm0 = 4√m0, Te = m₋₁/m0 (as a period: 2π·m₋₁/m0 on ω, the
same number as m₋₁/m0 on Hz), Tp = 2π/ωp, Tm01 = m0/m1 period (2π·m0/m1 on ω), spectral
width ε0 = √(m0·m₋₂/m₋₁² − 1), omnidirectional wave power J = ρ g Σ cg(ω) S(ω) Δω with the
linear-wave group velocity at the water depth; in deep water cg = g/(2ω) and J = ρg²m₋₁/2
(= ρg²Hm0²Te/(64π), IEC TS 62600-100). The frequencies ωe = m0/m₋₁ = 2π/Te and
ω1 = m1/m0 = 2π/Tm01 are the ones the study tunes controllers to.

Options, off by default (they are not the standard definitions):

* ``preserve_variance``: scale the density so that its integral over (0, π fs] equals the
  variance of the record (Hs then is the record's own 4σ). A Hann-windowed Welch estimate
  under-weights the first and last half segment, so on a 30-min swell record the plain m0
  differs from the variance by up to ±4 %;
* ``refine_peak``: ωp refined by a parabola through the top bin and its two neighbours (the
  grid alone quantises ωp by Δω, 3 % of 0.52 rad/s with 512-sample segments).
"""
from __future__ import annotations

import dataclasses

import numpy as np
import xarray as xr

from wectune.constants import GRAVITY_M_S2, RHO_SEAWATER_KG_M3
from wectune.errors import DataError, ParameterError
from wectune.waves.record import SeaRecord
from wectune.waves.force import excitation_on_fft_grid


#: Segment layouts of the Welch estimate (module docstring).
LAYOUTS = ("cover", "scipy")


@dataclasses.dataclass(frozen=True)
class WelchSettings:
    """Settings of the Welch spectrum estimate and of the statistics drawn from it.

    Attributes
    ----------
    segment_s : float
        Target segment duration, s; the segment length is the power of two nearest to
        ``segment_s·fs`` samples (capped at the record length). Ignored if ``nperseg`` given.
    nperseg : int or None
        Explicit segment length in samples.
    overlap : float
        Fraction of overlap between segments, in [0, 1) (the least overlap with the ``cover``
        layout).
    window : str
        Window name understood by scipy.signal.get_window (``hann`` needs no scipy).
    omega_min, omega_max : float
        Band of the moments, rad/s (exclusive lower limit, inclusive upper; ``None`` upper
        limit means the Nyquist frequency).
    preserve_variance : bool
        Scale the density so that its integral equals the record's variance (not the IEC
        definition; off by default).
    refine_peak : bool
        Refine ωp by a parabola through the top three bins (off by default: IEC Tp is the
        grid's peak).
    layout : str
        ``cover`` (segments spread over the whole record, default) or ``scipy`` (scipy's
        layout, which drops the tail that does not fill a step).
    """

    segment_s: float = 400.0
    nperseg: int | None = None
    overlap: float = 0.5
    window: str = "hann"
    omega_min: float = 0.0
    omega_max: float | None = None
    preserve_variance: bool = False
    refine_peak: bool = False
    layout: str = "cover"

    def segment_length(self, fs_hz: float, n_samples: int) -> int:
        """Segment length in samples for a record of ``n_samples`` at ``fs_hz``."""
        if self.nperseg is not None:
            n = int(self.nperseg)
        else:
            if not (self.segment_s > 0 and np.isfinite(self.segment_s)):
                raise ParameterError(f"Welch segment_s must be a finite number > 0 s, got "
                                     f"{self.segment_s}")
            n = int(2 ** round(np.log2(self.segment_s * fs_hz)))
        if n < 8:
            raise ParameterError(f"Welch segment of {n} samples is too short (need >= 8)")
        return min(n, n_samples)

    def describe(self) -> dict:
        """The settings as plain data (for attributes and JSON)."""
        return dataclasses.asdict(self)


DEFAULT_WELCH = WelchSettings()


def segment_starts(n: int, nperseg: int, noverlap: int, layout: str = "cover") -> np.ndarray:
    """First sample of each Welch segment.

    ``scipy``: every ``nperseg − noverlap`` samples from 0 while a whole segment fits (the
    tail that does not fill a step is left out). ``cover``: as many segments as that step
    needs to reach the last sample, spread evenly between 0 and ``n − nperseg`` (rounded to
    samples), so that every sample is in a segment and consecutive segments overlap by at
    least ``noverlap``.
    """
    step = nperseg - noverlap
    if step < 1:
        raise ParameterError(f"Welch overlap of {noverlap} samples leaves no step in a segment "
                             f"of {nperseg}")
    if n < nperseg:
        raise ParameterError(f"Welch: {n} samples are fewer than one segment of {nperseg}")
    if layout == "scipy":
        return step * np.arange((n - noverlap) // step)
    if layout != "cover":
        raise ParameterError(f"Welch layout {layout!r}: expected one of {', '.join(LAYOUTS)}")
    n_seg = 1 + -(-(n - nperseg) // step)  # ceil
    if n_seg == 1:
        return np.zeros(1, dtype=np.int64)
    return np.round(np.linspace(0.0, n - nperseg, n_seg)).astype(np.int64)


def welch_spectrum(x: np.ndarray, fs_hz: float, settings: WelchSettings = DEFAULT_WELCH
                   ) -> tuple[np.ndarray, np.ndarray]:
    """One-sided spectral density of ``x`` on angular frequency.

    Parameters
    ----------
    x : numpy.ndarray
        Uniformly sampled signal (unit u).
    fs_hz : float
        Sampling rate, Hz.
    settings : WelchSettings

    Returns
    -------
    omega_rad_s : numpy.ndarray
        Frequencies 0 … π·fs, rad/s.
    density : numpy.ndarray
        S(ω), u²·s/rad (one-sided: ∫ S dω over (0, π fs] ≈ variance of x).
    """
    x = np.asarray(x, dtype=np.float64)
    if not 0.0 <= settings.overlap < 1.0:
        raise ParameterError(f"Welch overlap must be in [0, 1), got {settings.overlap}")
    nperseg = settings.segment_length(fs_hz, x.size)
    noverlap = int(round(settings.overlap * nperseg))
    if settings.window == "hann":
        window = None
    else:
        import scipy.signal

        try:
            window = scipy.signal.get_window(settings.window, nperseg)
        except ValueError as exc:
            raise ParameterError(f"Welch window {settings.window!r}: {exc}") from None
    f_hz, s_f = welch_density(x, fs_hz, nperseg, noverlap, settings.layout, window)
    omega = 2.0 * np.pi * f_hz
    density = s_f / (2.0 * np.pi)
    if settings.preserve_variance:
        total = float(np.sum(density[1:]) * (omega[1] - omega[0]))
        if total > 0.0:
            density = density * (float(np.var(x)) / total)
    return omega, density


def welch_density(x: np.ndarray, fs_hz: float, nperseg: int, noverlap: int,
                  layout: str = "cover", window: np.ndarray | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Welch's one-sided density on Hz: constant detrend of each segment, density scaling,
    mean over the segments of :func:`segment_starts` (``layout="scipy"`` is
    ``scipy.signal.welch(x, fs, window, nperseg, noverlap, detrend="constant")``).

    Parameters
    ----------
    window : numpy.ndarray, optional
        Window of ``nperseg`` samples (default: the periodic Hann window, scipy's default for
        spectral analysis).

    Returns
    -------
    f_hz : numpy.ndarray
        0 … fs/2, Hz.
    density : numpy.ndarray
        u²/Hz.
    """
    starts = segment_starts(x.size, nperseg, noverlap, layout)
    if window is None:
        window = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(nperseg) / nperseg)
    idx = np.arange(nperseg)[None, :] + starts[:, None]
    segments = x[idx]
    segments = segments - segments.mean(axis=1, keepdims=True)
    spec = np.fft.rfft(segments * window, n=nperseg, axis=1)
    power = (spec.real ** 2 + spec.imag ** 2) / (fs_hz * np.sum(window * window))
    if nperseg % 2:
        power[:, 1:] *= 2.0
    else:
        power[:, 1:-1] *= 2.0  # the Nyquist bin is not doubled
    return np.fft.rfftfreq(nperseg, 1.0 / fs_hz), power.mean(axis=0)


def welch_hann(x: np.ndarray, fs_hz: float, nperseg: int, noverlap: int
               ) -> tuple[np.ndarray, np.ndarray]:
    """``scipy.signal.welch(x, fs, "hann", nperseg, noverlap, detrend="constant",
    scaling="density")`` (scipy's layout): one-sided density on Hz."""
    return welch_density(x, fs_hz, nperseg, noverlap, "scipy")


def _band_mask(omega: np.ndarray, settings: WelchSettings) -> np.ndarray:
    hi = np.inf if settings.omega_max is None else settings.omega_max
    return (omega > max(settings.omega_min, 0.0)) & (omega <= hi)


def spectral_moment(omega_rad_s: np.ndarray, density: np.ndarray, n: float) -> float:
    """mₙ = Σ ωⁿ S(ω) Δω over the given (uniform, positive) grid.

    Parameters
    ----------
    omega_rad_s : numpy.ndarray
        Uniform grid, rad/s, all > 0.
    density : numpy.ndarray
        S(ω) on the grid, u²·s/rad.
    n : float
        Order of the moment.
    """
    if omega_rad_s.size < 2:
        raise DataError("spectrum has fewer than 2 frequencies in the band")
    d_omega = omega_rad_s[1] - omega_rad_s[0]
    return float(np.sum(omega_rad_s ** n * density) * d_omega)


def peak_frequency(omega_rad_s: np.ndarray, density: np.ndarray, refine: bool = False) -> float:
    """Frequency of the spectral maximum, rad/s: the grid's bin (IEC), or with ``refine`` the
    vertex of a parabola through the top three bins."""
    k = int(np.argmax(density))
    if not refine or k == 0 or k == density.size - 1:
        return float(omega_rad_s[k])
    y0, y1, y2 = density[k - 1], density[k], density[k + 1]
    denom = y0 - 2.0 * y1 + y2
    if denom >= 0.0:  # flat top: no curvature to refine with
        return float(omega_rad_s[k])
    shift = 0.5 * (y0 - y2) / denom  # in bins, within [-0.5, 0.5] for a true maximum
    return float(omega_rad_s[k] + shift * (omega_rad_s[1] - omega_rad_s[0]))


def wavenumber_rad_m(omega_rad_s, water_depth_m: float = np.inf,
                     g_m_s2: float = GRAVITY_M_S2) -> np.ndarray:
    """Wavenumber k of linear waves from the dispersion relation ω² = g k tanh(k h), rad/m.

    Deep water (``water_depth_m = inf``): k = ω²/g. Finite depth: Newton iterations on
    f(k) = g k tanh(kh) − ω², started from the larger of the deep- and shallow-water values,
    which is never below the root since tanh(kh) ≤ min(1, kh). The residual is checked.
    """
    w = np.asarray(omega_rad_s, dtype=float)
    if np.any(w <= 0.0):
        raise ParameterError("wavenumber needs frequencies > 0 rad/s")
    deep = w * w / g_m_s2
    if np.isinf(water_depth_m):
        return deep
    h = _check_depth(water_depth_m)
    k = np.maximum(deep, w / np.sqrt(g_m_s2 * h))
    for _ in range(50):
        th = np.tanh(k * h)
        f = g_m_s2 * k * th - w * w
        df = g_m_s2 * (th + k * h * (1.0 - th * th))
        step = f / df
        k = k - step
        if np.all(np.abs(step) <= 1e-14 * k):
            break
    residual = np.abs(g_m_s2 * k * np.tanh(k * h) - w * w) / (w * w)
    if not np.all(residual < 1e-9):
        raise ParameterError(f"dispersion relation did not converge for water depth {h} m "
                             f"(relative residual {float(np.max(residual)):.1e})")
    return k


def group_velocity_m_s(omega_rad_s, water_depth_m: float = np.inf,
                       g_m_s2: float = GRAVITY_M_S2) -> np.ndarray:
    """Group velocity of linear waves, m/s: g/(2ω) in deep water, otherwise
    cg = (ω/k)·½·(1 + 2kh / sinh 2kh)."""
    w = np.asarray(omega_rad_s, dtype=float)
    k = wavenumber_rad_m(w, water_depth_m, g_m_s2)
    if np.isinf(water_depth_m):
        return g_m_s2 / (2.0 * w)
    two_kh = 2.0 * k * water_depth_m
    # 2kh/sinh(2kh) underflows gracefully to 0 for deep components
    ratio = np.where(two_kh < 700.0, two_kh / np.sinh(np.minimum(two_kh, 700.0)), 0.0)
    return 0.5 * (w / k) * (1.0 + ratio)


def _check_depth(water_depth_m: float) -> float:
    h = float(water_depth_m)
    if not (h > 0.0):
        raise ParameterError(f"water_depth_m must be > 0 m (or inf for deep water), got "
                             f"{water_depth_m!r}")
    return h


def wave_power_from_density(omega_rad_s: np.ndarray, density: np.ndarray,
                            water_depth_m: float = np.inf,
                            rho_kg_m3: float = RHO_SEAWATER_KG_M3,
                            g_m_s2: float = GRAVITY_M_S2) -> float:
    """Wave power per metre of crest P = ρ g ∫ cg(ω) S(ω) dω, W/m.

    In deep water cg = g/(2ω) and this is ρg²m₋₁/2 (the reference study's formula, with the
    g it drops restored).
    """
    if np.isinf(water_depth_m):
        return 0.5 * rho_kg_m3 * g_m_s2 ** 2 * spectral_moment(omega_rad_s, density, -1)
    cg = group_velocity_m_s(omega_rad_s, water_depth_m, g_m_s2)
    d_omega = omega_rad_s[1] - omega_rad_s[0]
    return float(rho_kg_m3 * g_m_s2 * np.sum(cg * density) * d_omega)


def statistics_from_density(omega_rad_s: np.ndarray, density: np.ndarray,
                            settings: WelchSettings = DEFAULT_WELCH,
                            rho_kg_m3: float = RHO_SEAWATER_KG_M3,
                            g_m_s2: float = GRAVITY_M_S2,
                            water_depth_m: float = np.inf) -> dict:
    """Sea-state statistics of a one-sided spectrum S(ω) (m²·s/rad), IEC TS 62600-101.

    ``water_depth_m`` (m, default deep water) sets the group velocity of the wave power;
    ``settings`` the band of the moments and whether ωp is refined.

    Returns
    -------
    dict
        ``Hs_m`` (= ``Hm0_m`` = 4√m0, m); ``Te_s`` (m₋₁/m0 period), ``Tp_s``, ``Tm01_s``
        (m0/m1 period), s; ``omega_p``, ``omega_e`` (= 2π/Te), ``omega_1`` (= 2π/Tm01),
        rad/s; ``spectral_width`` ε0 = √(m0 m₋₂/m₋₁² − 1); ``wave_power_W_per_m`` (= ``J_W_per_m``,
        W/m); the moments on ω ``m0_m2``, ``m_minus1``, ``m1``, ``m_minus2``; ``rho_kg_m3``,
        ``g_m_s2`` used.
    """
    if not np.isinf(water_depth_m):
        _check_depth(water_depth_m)
    for name, value in (("rho_kg_m3", rho_kg_m3), ("g_m_s2", g_m_s2)):
        if not (np.isfinite(value) and value > 0):
            raise ParameterError(f"{name} must be a finite number > 0, got {value!r}")
    mask = _band_mask(omega_rad_s, settings)
    w, s = omega_rad_s[mask], density[mask]
    m0 = spectral_moment(w, s, 0)
    if not m0 > 0.0:
        raise DataError("spectrum has no energy in the band (m0 = 0): a constant record?")
    m_1 = spectral_moment(w, s, -1)
    m_2 = spectral_moment(w, s, -2)
    m1 = spectral_moment(w, s, 1)
    omega_p = peak_frequency(w, s, settings.refine_peak)
    power = (0.5 * rho_kg_m3 * g_m_s2 ** 2 * m_1 if np.isinf(water_depth_m)
             else wave_power_from_density(w, s, water_depth_m, rho_kg_m3, g_m_s2))
    hm0 = 4.0 * np.sqrt(m0)
    return {
        "Hs_m": hm0,
        "Hm0_m": hm0,
        "Te_s": 2.0 * np.pi * m_1 / m0,
        "Tp_s": 2.0 * np.pi / omega_p,
        "Tm01_s": 2.0 * np.pi * m0 / m1,
        "omega_p": omega_p,
        "omega_e": m0 / m_1,
        "omega_1": m1 / m0,
        "spectral_width": float(np.sqrt(max(m0 * m_2 / (m_1 * m_1) - 1.0, 0.0))),
        "wave_power_W_per_m": power,
        "J_W_per_m": power,
        "m0_m2": m0,
        "m_minus1": m_1,
        "m_minus2": m_2,
        "m1": m1,
        "rho_kg_m3": float(rho_kg_m3),
        "g_m_s2": float(g_m_s2),
    }


#: Keys of the wave statistics of :func:`sea_state_statistics` (the moments left out).
WAVE_STAT_KEYS = ("Hs_m", "Hm0_m", "Te_s", "Tp_s", "Tm01_s", "omega_p", "omega_e", "omega_1",
                  "spectral_width", "wave_power_W_per_m", "J_W_per_m")


def force_density(omega_rad_s: np.ndarray, wave_density: np.ndarray, db) -> np.ndarray:
    """Excitation-force spectrum |He(ω)|² S(ω), N²·s/rad (He → 0 above the database grid)."""
    he = np.asarray(excitation_on_fft_grid(db, omega_rad_s), dtype=complex)
    return np.abs(he) ** 2 * wave_density


def spectrum(rec: SeaRecord, db=None, settings: WelchSettings = DEFAULT_WELCH) -> xr.Dataset:
    """One-sided Welch spectrum of a record as an xarray Dataset.

    Parameters
    ----------
    rec : SeaRecord
    db : HydroDatabase, optional
        When given, the excitation-force spectrum |He|²S is added as ``force_density``.
    settings : WelchSettings

    Returns
    -------
    xarray.Dataset
        Coordinate ``omega`` (rad/s); ``wave_density`` (m²·s/rad); optionally
        ``force_density`` (N²·s/rad). Attributes: the Welch settings, source, fs.
    """
    omega, s = welch_spectrum(rec.elevation_m, rec.fs_hz, settings)
    nperseg = settings.segment_length(rec.fs_hz, rec.n_samples)
    ds = xr.Dataset(
        {"wave_density": ("omega", s, {"units": "m^2 s/rad",
                                       "long_name": "one-sided wave elevation spectrum"})},
        coords={"omega": ("omega", omega, {"units": "rad/s", "long_name": "angular frequency"})},
        attrs={"source": rec.source, "fs_hz": rec.fs_hz, "method": "welch",
               "window": settings.window, "nperseg": nperseg,
               "noverlap": int(round(settings.overlap * nperseg)), "detrend": "constant",
               "layout": settings.layout, "preserve_variance": int(settings.preserve_variance),
               "one_sided": 1},
    )
    if db is not None:
        ds["force_density"] = ("omega", force_density(omega, s, db),
                               {"units": "N^2 s/rad",
                                "long_name": "one-sided excitation force spectrum"})
    return ds


def _statistics(omega: np.ndarray, wave: np.ndarray, force: np.ndarray | None,
                settings: WelchSettings, water_depth_m: float = np.inf,
                rho_kg_m3: float = RHO_SEAWATER_KG_M3, g_m_s2: float = GRAVITY_M_S2) -> dict:
    stats = statistics_from_density(omega, wave, settings, rho_kg_m3, g_m_s2, water_depth_m)
    out = {k: stats[k] for k in WAVE_STAT_KEYS + ("rho_kg_m3", "g_m_s2")}
    if force is not None:
        fs = statistics_from_density(omega, force, settings)
        out["force_omega_e"] = fs["omega_e"]
        out["force_omega_1"] = fs["omega_1"]
    return out


def sea_state_statistics(rec: SeaRecord, db=None, settings: WelchSettings = DEFAULT_WELCH,
                         water_depth_m: float = np.inf, rho_kg_m3: float = RHO_SEAWATER_KG_M3,
                         g_m_s2: float = GRAVITY_M_S2) -> dict:
    """Spectral statistics of a record, and of its excitation force if ``db``.

    ``water_depth_m`` (m) is the depth for the wave power's group velocity (default deep
    water, as in the reference study); ``rho_kg_m3`` and ``g_m_s2`` those of the wave power.

    Returns
    -------
    dict
        The keys of :data:`WAVE_STAT_KEYS` (:func:`statistics_from_density`); with a
        database also ``force_omega_e`` and ``force_omega_1`` (rad/s) of |He|²S.
    """
    omega, s = welch_spectrum(rec.elevation_m, rec.fs_hz, settings)
    return _statistics(omega, s, None if db is None else force_density(omega, s, db), settings,
                       water_depth_m, rho_kg_m3, g_m_s2)


def spectrum_statistics(sp: xr.Dataset, settings: WelchSettings = DEFAULT_WELCH,
                        water_depth_m: float = np.inf, rho_kg_m3: float = RHO_SEAWATER_KG_M3,
                        g_m_s2: float = GRAVITY_M_S2) -> dict:
    """The statistics of :func:`sea_state_statistics` from a :func:`spectrum` Dataset.

    For callers that need both the spectrum and its statistics: the Welch estimate is then
    made once. ``settings`` must be those the spectrum was made with (they set the band of
    the moments); the force statistics are given when the spectrum has ``force_density``.
    """
    force = sp["force_density"].values if "force_density" in sp else None
    return _statistics(sp["omega"].values, sp["wave_density"].values, force, settings,
                       water_depth_m, rho_kg_m3, g_m_s2)
