"""Embedded sea records: the two-wave case and stand-ins for the reference study's S1–S6.

The six Belmullet records of the study are not public. Each stand-in is a 30-minute, 1.28 Hz
realisation of a sum of two JONSWAP spectra whose parameters (below) were fitted once so that
the spectrum carried by the realisation (its Fourier bins from 2π/1800 rad/s to the Nyquist
frequency) has the study's Hs, ωp, ωe and ω1; the tests check the statistics measured by
:func:`wectune.waves.spectra.sea_state_statistics` on the realisations against the study's
table within 3 %. The force-spectrum statistics are *not* fitted: they follow from the body.

Realisations use deterministic bin amplitudes and phases from ``default_rng(seed)``, and are
rounded to 0.1 mm (as a buoy quantises), so they are identical between runs and machines.
"""
from __future__ import annotations

from functools import partial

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

#: Two JONSWAP components per sea state: (Hs_m, omega_p_rad_s, gamma).
STANDIN_COMPONENTS = {
    "S1": ((1.20021, 0.51986, 9.24583), (0.38843, 1.52815, 1.43362)),
    "S2": ((1.26104, 1.21997, 6.62810), (0.68001, 0.44301, 5.86073)),
    "S3": ((0.87898, 0.51980, 5.02205), (0.79523, 1.45872, 1.36164)),
    "S4": ((1.15913, 0.56998, 4.05726), (0.79539, 1.96790, 1.00015)),
    "S5": ((1.25673, 0.74003, 7.87843), (0.66838, 1.66609, 4.99409)),
    "S6": ((1.56966, 0.93024, 2.79539), (0.40832, 0.46779, 6.80071)),
}

#: Phase seeds of the stand-ins. A 30-min Welch estimate of a random-phase realisation still
#: scatters by a few per cent (segments see phase interference between neighbouring bins), so
#: each seed is the first positive integer whose realisation, measured with the default Welch
#: settings, has all four statistics within 1 % of the table. Fixed: changing one changes the
#: record.
STANDIN_SEEDS = {"S1": 2, "S2": 4, "S3": 5, "S4": 7, "S5": 2, "S6": 4}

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


def builtin(name: str) -> SeaRecord:
    """A builtin record by name: "two-wave" or "S1" … "S6"."""
    if name == "two-wave":
        return two_wave()
    if name in STANDIN_COMPONENTS:
        return standin(name)
    raise ConfigError(f"unknown builtin record 'builtin:{name}'; choose one of "
                      + ", ".join(f"builtin:{n}" for n in BUILTIN_NAMES))
