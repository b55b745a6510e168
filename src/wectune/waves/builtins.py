"""Embedded sea records: the two-wave case and stand-ins for the reference study's S1–S6.

The six Belmullet records of the study are not public. Each stand-in is a 30-minute, 1.28 Hz
realisation of a sum of two JONSWAP spectra whose six parameters (below) were fitted jointly,
by :func:`fit_standin`, so that the realisation *as the study measures it* has the paper's
Table I (Hs, ωp, ωe, ω1 of the waves) and Table II (ωe,fe and ω1,fe of the excitation force
spectrum |He|²S with the shipped body): the residuals are those of
:func:`wectune.waves.spectra.sea_state_statistics` on the realised record, so the fit follows
that function's definitions; Hs is fitted both with the variance-preserving Welch level and
with the plain Welch level (IEC Hm0 = 4√m0 of the Welch estimate), so that the stand-ins hold
under either definition. The tests hold every statistic within 2 %. Where the fit stops
(``python -m wectune.waves.builtins`` prints it): S1 0.4 %, S2 1.6 %, S3 1.1 %, S4 0.1 %,
S5 0.1 %, S6 0.7 % as the largest relative error of the six statistics. S2 is the hardest: its
wave ωe (0.94) and ω1 (1.18) ask for energy at high frequency, its force ωe,fe (0.66) for
energy at low frequency where the body's |He| is large; two JONSWAP components reach the six
numbers only to within 1.6 % (ωe high, ω1 and ωe,fe low), whatever the seed.

Realisations use deterministic bin amplitudes and phases from ``default_rng(seed)``, and are
rounded to 0.1 mm (as a buoy quantises), so they are identical between runs and machines.
"""
from __future__ import annotations

import dataclasses
from functools import partial

import numpy as np

from wectune.errors import ConfigError
from wectune.waves.record import SeaRecord
from wectune.waves.synthetic import bimodal_density, realise, two_wave

#: The reference study's Tables I and II: Hs (m), ωp, ωe, ω1 (rad/s); force ωe,fe, ω1,fe
#: (rad/s).
PAPER_TABLE = {
    "S1": {"Hs_m": 1.26, "omega_p": 0.52, "omega_e": 0.59, "omega_1": 0.70,
           "force_omega_e": 0.54, "force_omega_1": 0.55},
    "S2": {"Hs_m": 1.43, "omega_p": 1.22, "omega_e": 0.94, "omega_1": 1.18,
           "force_omega_e": 0.66, "force_omega_1": 0.73},
    "S3": {"Hs_m": 1.18, "omega_p": 0.52, "omega_e": 0.80, "omega_1": 1.13,
           "force_omega_e": 0.59, "force_omega_1": 0.63},
    "S4": {"Hs_m": 1.39, "omega_p": 0.57, "omega_e": 0.80, "omega_1": 1.18,
           "force_omega_e": 0.56, "force_omega_1": 0.59},
    "S5": {"Hs_m": 1.42, "omega_p": 0.74, "omega_e": 0.90, "omega_1": 1.06,
           "force_omega_e": 0.72, "force_omega_1": 0.76},
    "S6": {"Hs_m": 1.62, "omega_p": 0.93, "omega_e": 0.97, "omega_1": 1.08,
           "force_omega_e": 0.82, "force_omega_1": 0.87},
}

#: Two JONSWAP components per sea state: (Hs_m, omega_p_rad_s, gamma), from
#: :func:`fit_standin` with the shipped body (rounded to 5 digits).
STANDIN_COMPONENTS = {
    "S1": ((1.21359, 0.52749, 8.38235), (0.33731, 1.86061, 1.13041)),
    "S2": ((1.19103, 1.20871, 3.62920), (0.80319, 0.56196, 6.42087)),
    "S3": ((0.97849, 0.56320, 1.00344), (0.66085, 1.76899, 1.00539)),
    "S4": ((1.10594, 0.53795, 2.71059), (0.86129, 1.74876, 1.03077)),
    "S5": ((1.27330, 0.70017, 1.22412), (0.63699, 1.39776, 1.30287)),
    "S6": ((1.51499, 0.94177, 3.24494), (0.60143, 0.61486, 1.85013)),
}

#: Phase seeds of the stand-ins: for each, the seed among 1–30 tried by :func:`fit_standin`
#: whose fitted realisation has the smallest largest error. Fixed: changing one changes the
#: record.
STANDIN_SEEDS = {"S1": 2, "S2": 15, "S3": 22, "S4": 2, "S5": 2, "S6": 4}

STANDIN_FS_HZ = 1.28
STANDIN_DURATION_S = 1800.0
STANDIN_QUANTUM_M = 1e-4

BUILTIN_NAMES = ("two-wave",) + tuple(STANDIN_COMPONENTS)


def standin(name: str) -> SeaRecord:
    """The stand-in for the study's sea state ``name`` ("S1" … "S6")."""
    if name not in STANDIN_COMPONENTS:
        raise ConfigError(f"unknown sea state {name!r}; choose one of {', '.join(STANDIN_COMPONENTS)}")
    rec = realise(partial(bimodal_density, components=STANDIN_COMPONENTS[name]),
                  seed=STANDIN_SEEDS[name], duration_s=STANDIN_DURATION_S, fs_hz=STANDIN_FS_HZ,
                  source=f"builtin:{name}", quantum_m=STANDIN_QUANTUM_M)
    rec.station = f"stand-in for the reference study's {name} (two-component JONSWAP)"
    return rec


#: The statistics the stand-ins are fitted to, in :data:`PAPER_TABLE`'s keys.
FIT_KEYS = ("Hs_m", "omega_p", "omega_e", "omega_1", "force_omega_e", "force_omega_1")


def standin_residuals(components, seed: int, target: dict, db) -> np.ndarray:
    """Relative errors of a candidate stand-in's statistics against ``target``.

    The :data:`FIT_KEYS` of :func:`~wectune.waves.spectra.sea_state_statistics` with the
    default Welch settings, then Hs with the plain Welch level (no variance rescaling).

    Parameters
    ----------
    components : sequence of (Hs_m, omega_p_rad_s, gamma)
        The JONSWAP components.
    seed : int
        Phase seed of the realisation.
    target : dict
        The paper's statistics (:data:`PAPER_TABLE` row).
    db : HydroDatabase
        The body whose excitation force spectrum is fitted.
    """
    from wectune.waves.spectra import DEFAULT_WELCH, sea_state_statistics

    rec = realise(partial(bimodal_density, components=components), seed=seed,
                  duration_s=STANDIN_DURATION_S, fs_hz=STANDIN_FS_HZ,
                  quantum_m=STANDIN_QUANTUM_M)
    st = sea_state_statistics(rec, db)
    plain = sea_state_statistics(rec, settings=dataclasses.replace(DEFAULT_WELCH,
                                                                   preserve_variance=False))
    values = [st[k] for k in FIT_KEYS] + [plain["Hs_m"]]
    wanted = [target[k] for k in FIT_KEYS] + [target["Hs_m"]]
    return np.asarray(values) / np.asarray(wanted) - 1.0


def fit_standin(name: str, db, seeds=range(1, 31), start=None, stop_rel: float = 0.01,
                max_nfev: int = 300) -> dict:
    """Fit the two JONSWAP components of stand-in ``name`` to the paper's Tables I and II.

    Bounded nonlinear least squares (``scipy.optimize.least_squares``, trust-region
    reflective) over (Hs₁, ωp₁, ln γ₁, Hs₂, ωp₂, ln γ₂) of the relative errors of
    :func:`standin_residuals`, for each phase seed in turn from ``start`` (default: the
    shipped components) until the largest error is below ``stop_rel``; the best seed wins.
    A seed matters because a 30-min Welch estimate of one realisation scatters by a few per
    cent (segments see the interference of neighbouring bins).

    Returns
    -------
    dict
        ``components`` (tuple of (Hs_m, omega_p_rad_s, gamma)), ``seed``, ``max_rel_err`` and
        ``rel_err`` (per statistic, the last being Hs with the plain Welch level).
    """
    from scipy.optimize import least_squares

    target = PAPER_TABLE[name]
    comps = start if start is not None else STANDIN_COMPONENTS[name]
    x0 = np.array([comps[0][0], comps[0][1], np.log(comps[0][2]),
                   comps[1][0], comps[1][1], np.log(comps[1][2])])
    lower = np.array([0.05, 0.2, 0.0, 0.05, 0.2, 0.0])
    upper = np.array([3.0, 3.0, np.log(20.0), 3.0, 3.0, np.log(20.0)])

    def unpack(x):
        return ((x[0], x[1], float(np.exp(x[2]))), (x[3], x[4], float(np.exp(x[5]))))

    best = None
    for seed in seeds:
        fit = least_squares(lambda x: standin_residuals(unpack(x), seed, target, db),
                            np.clip(x0, lower, upper), bounds=(lower, upper), diff_step=1e-3,
                            x_scale="jac", max_nfev=max_nfev)
        err = float(np.max(np.abs(fit.fun)))
        if best is None or err < best["max_rel_err"]:
            best = {"components": tuple(tuple(round(float(v), 5) for v in c)
                                        for c in unpack(fit.x)),
                    "seed": int(seed), "max_rel_err": err, "rel_err": fit.fun.tolist()}
        if err < stop_rel:
            break
    return best


def builtin(name: str) -> SeaRecord:
    """A builtin record by name: "two-wave" or "S1" … "S6"."""
    if name == "two-wave":
        return two_wave()
    if name in STANDIN_COMPONENTS:
        return standin(name)
    raise ConfigError(f"unknown builtin record 'builtin:{name}'; choose one of "
                      + ", ".join(f"builtin:{n}" for n in BUILTIN_NAMES))


if __name__ == "__main__":  # python -m wectune.waves.builtins [S1 ...]: refit and print
    import sys

    from wectune.hydro import load_database

    _db = load_database()
    for _name in sys.argv[1:] or list(STANDIN_COMPONENTS):
        _fit = fit_standin(_name, _db, seeds=[STANDIN_SEEDS[_name]] + [
            s for s in range(1, 31) if s != STANDIN_SEEDS[_name]])
        print(f'    "{_name}": {_fit["components"]},  # seed {_fit["seed"]}, largest error '
              f'{100 * _fit["max_rel_err"]:.2f} %', flush=True)
