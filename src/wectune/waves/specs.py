"""Record specifications as accepted on the command line and in study configurations.

* ``builtin:two-wave``, ``builtin:S1`` … ``builtin:S6`` — embedded records;
* ``regular:H=2,T=8`` (optionally ``,duration=1800,fs=1.28``) — a regular wave, m and s;
* ``jonswap:Hs=2,Tp=8`` (optionally ``,gamma=3.3,seed=1,duration=1800,fs=1.28``) — a
  JONSWAP sea, Hs in m, Tp in s (ωp = 2π/Tp), peak enhancement γ ≥ 1;
* ``pm:Hs=2,Tp=8`` (same options but ``gamma``) — a Pierson–Moskowitz sea;
* ``spectrum:FILE,units=hz`` or ``spectrum:FILE,units=rad_s`` (optionally
  ``,seed=1,duration=1800,fs=1.28``) — a sea from a one-sided spectrum in a two-column text
  file: frequency and density, f in Hz with S in m²/Hz (``units=hz``) or ω in rad/s with S in
  m²·s/rad (``units=rad_s``); the units must be given. The density is interpolated linearly
  between the file's frequencies and is zero outside them;
* ``path`` or ``path#key=value,...`` — a file; keys: ``block`` (index of a block of
  ``block_s`` seconds, default 1800), ``block_s``, ``fs`` (Hz, for files without a time
  column), ``units`` (m, cm, mm), ``column`` (name or 0-based index of the elevation column).

Parametric and spectrum-file seas are realised by :func:`wectune.waves.synthetic.realise`
(deterministic bin amplitudes on the record's Fourier grid, phases from
``numpy.random.default_rng(seed)``, default seed 1, 30 min at 1.28 Hz, rounded to 0.1 mm as
the builtins), so the same spec gives a bit-identical record.

Every command that takes a record takes every one of these forms; this module is the one
parser (:func:`load_record`, :func:`check_spec`, :func:`parse_file_options`).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from wectune.errors import ConfigError, DataError, ParameterError
from wectune.waves.builtins import builtin
from wectune.waves.record import SeaRecord
from wectune.waves.synthetic import (DEFAULT_DURATION_S, DEFAULT_FS_HZ, jonswap_density,
                                     pierson_moskowitz_density, realise, regular_wave)

#: Prefixes of records that are not files (generated or embedded).
GENERATED_PREFIXES = ("builtin:", "regular:", "jonswap:", "pm:", "spectrum:")

#: Elevation quantum of generated irregular seas, m (as the builtins: machine-independent).
QUANTUM_M = 1e-4

#: Largest number of samples a generated record may have (about 9 days at 1.28 Hz): a
#: duration or rate beyond it is a mistake, not a sea.
MAX_GENERATED_SAMPLES = 1_000_000


def _parse_options(text: str, spec: str, error=ConfigError) -> dict[str, str]:
    out: dict[str, str] = {}
    if not text:
        return out
    for item in text.split(","):
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not key or not value:
            raise error(f"record {spec!r}: option {item!r} is not of the form key=value")
        if key in out:
            raise error(f"record {spec!r}: key {key!r} given twice")
        out[key] = value
    return out


def _number(options: dict, key: str, spec: str, default=None, error=ConfigError) -> float:
    if key not in options:
        if default is None:
            raise error(f"record {spec!r}: missing {key}=...")
        return default
    try:
        value = float(options[key])
    except ValueError:
        raise error(f"record {spec!r}: {key}={options[key]!r} is not a number") from None
    if not math.isfinite(value):
        raise error(f"record {spec!r}: {key}={options[key]!r} is not a finite number")
    return value


def _regular(spec: str) -> SeaRecord:
    options = _parse_options(spec[len("regular:"):], spec)
    unknown = set(options) - {"H", "T", "duration", "fs"}
    if unknown:
        raise ConfigError(f"record {spec!r}: unknown key(s) {', '.join(sorted(unknown))}; "
                          "expected H, T, duration, fs")
    duration = _number(options, "duration", spec, DEFAULT_DURATION_S)
    fs = _number(options, "fs", spec, DEFAULT_FS_HZ)
    n = duration * fs
    if not 16 <= n <= MAX_GENERATED_SAMPLES:
        raise ConfigError(f"record {spec!r}: duration={duration:g} s at fs={fs:g} Hz gives "
                          f"{n:.0f} samples; must be 16 … {MAX_GENERATED_SAMPLES}")
    try:
        return regular_wave(_number(options, "H", spec), _number(options, "T", spec),
                            duration_s=duration, fs_hz=fs)
    except ValueError as exc:  # ParameterError is a ValueError
        raise ConfigError(f"record {spec!r}: {exc}") from None


# ----------------------------------------------------------------------------- parametric seas
#: Keys of each generated sea: key -> what its value must be.
SEA_KEYS = {
    "jonswap": {"Hs": "significant wave height > 0, m", "Tp": "peak period > 0, s",
                "gamma": "peak enhancement >= 1 (default 3.3)",
                "seed": "a whole number >= 0 (default 1)",
                "duration": "record length > 0, s (default 1800)",
                "fs": "sampling rate > 0, Hz (default 1.28)"},
    "pm": {"Hs": "significant wave height > 0, m", "Tp": "peak period > 0, s",
           "seed": "a whole number >= 0 (default 1)",
           "duration": "record length > 0, s (default 1800)",
           "fs": "sampling rate > 0, Hz (default 1.28)"},
    "spectrum": {"units": "hz (f in Hz, S in m^2/Hz) or rad_s (omega in rad/s, S in "
                          "m^2 s/rad); required",
                 "seed": "a whole number >= 0 (default 1)",
                 "duration": "record length > 0, s (default 1800)",
                 "fs": "sampling rate > 0, Hz (default 1.28)"},
}
_REQUIRED = {"jonswap": ("Hs", "Tp"), "pm": ("Hs", "Tp"), "spectrum": ("units",)}
_SPECTRUM_UNITS = ("hz", "rad_s")


def _sea_options(kind: str, text: str, spec: str) -> dict:
    """Checked, typed options of a ``jonswap:``/``pm:``/``spectrum:`` spec (ParameterError
    naming the spec, the key and what it must be)."""
    options = _parse_options(text, spec, ParameterError)
    keys = SEA_KEYS[kind]
    unknown = [k for k in options if k not in keys]
    if unknown:
        raise ParameterError(f"record {spec!r}: unknown key(s) {', '.join(unknown)} "
                             f"(accepted: {', '.join(keys)})")
    for key in _REQUIRED[kind]:
        if key not in options:
            raise ParameterError(f"record {spec!r}: missing {key}=... ({keys[key]})")
    out: dict = {}
    for key, value in options.items():
        bad = ParameterError(f"record {spec!r}: {key}={value!r}: must be {keys[key]}")
        if key == "units":
            if value.lower() not in _SPECTRUM_UNITS:
                raise bad
            out[key] = value.lower()
        elif key == "seed":
            out[key] = _whole_number(value, bad)
        else:
            number = _number(options, key, spec, error=ParameterError)
            if not number > 0 or (key == "gamma" and number < 1):
                raise bad
            out[key] = number
    out.setdefault("seed", 1)
    out.setdefault("duration", DEFAULT_DURATION_S)
    out.setdefault("fs", DEFAULT_FS_HZ)
    n = out["duration"] * out["fs"]
    if not 16 <= n <= MAX_GENERATED_SAMPLES:
        raise ParameterError(f"record {spec!r}: duration={out['duration']:g} s at fs="
                             f"{out['fs']:g} Hz gives {n:.0f} samples; must be 16 … "
                             f"{MAX_GENERATED_SAMPLES}")
    return out


def _split_spectrum_spec(spec: str) -> tuple[str, str]:
    """``spectrum:FILE,k=v,...`` -> (FILE, "k=v,..."): the file is the text before the first
    ``,key=`` (a path may hold commas that are not followed by an option)."""
    body = spec[len("spectrum:"):]
    parts = body.split(",")
    for i in range(1, len(parts)):
        key = parts[i].partition("=")[0].strip()
        if "=" in parts[i] and key.isidentifier():
            return ",".join(parts[:i]).strip(), ",".join(parts[i:])
    return body.strip(), ""


def read_spectrum_file(path, units: str) -> tuple[np.ndarray, np.ndarray]:
    """A two-column one-sided spectrum file as (ω in rad/s, S(ω) in m²·s/rad).

    Lines: frequency and density separated by spaces, tabs, commas or semicolons; ``#`` or
    ``%`` comments and one header line allowed. ``units="hz"``: f in Hz, S in m²/Hz
    (converted: ω = 2πf, S(ω) = S(f)/2π); ``units="rad_s"``: ω in rad/s, S in m²·s/rad.

    Raises
    ------
    DataError
        Naming the file and the line: unreadable, not two numeric columns, frequencies not
        finite, negative or not increasing, densities not finite or negative, no energy.
    """
    from wectune.waves.readers import _lines, _read_text, _split, _delimiter_of, _to_float

    path = Path(path)
    rows = _lines(_read_text(path), path)
    delimiter = _delimiter_of(rows[0][1])
    first = _split(rows[0][1], delimiter)
    try:
        [float(c) for c in first]
    except ValueError:
        rows = rows[1:]  # a header line
    if len(rows) < 2:
        raise DataError(f"{path}: a spectrum file needs at least 2 lines of frequency, density")
    values = np.empty((len(rows), 2))
    for r, (lineno, line) in enumerate(rows):
        cells = _split(line, delimiter)
        if len(cells) != 2:
            raise DataError(f"{path}: line {lineno} has {len(cells)} column(s); a spectrum "
                            "file has two: frequency, density")
        values[r] = [_to_float(cells[0], path, lineno, 0), _to_float(cells[1], path, lineno, 1)]
    freq, dens = values[:, 0], values[:, 1]
    line_of = [lineno for lineno, _ in rows]
    for name, col in (("frequency", freq), ("density", dens)):
        bad = ~np.isfinite(col) | (col < 0)
        if np.any(bad):
            k = int(np.flatnonzero(bad)[0])
            raise DataError(f"{path}: line {line_of[k]}: {name} {float(col[k])!r} is not a "
                            "finite number >= 0")
    if np.any(np.diff(freq) <= 0):
        k = int(np.flatnonzero(np.diff(freq) <= 0)[0]) + 1
        raise DataError(f"{path}: line {line_of[k]}: frequency {float(freq[k])!r} does not "
                        "increase")
    if not np.any(dens > 0):
        raise DataError(f"{path}: every density is 0: no sea to realise")
    if units == "hz":
        return 2.0 * np.pi * freq, dens / (2.0 * np.pi)
    return freq, dens


def _generated_sea(spec: str) -> SeaRecord:
    kind, _, rest = spec.partition(":")
    if kind == "spectrum":
        file, rest = _split_spectrum_spec(spec)
        if not file:
            raise ParameterError(f"record {spec!r}: no file: spectrum:FILE,units=hz|rad_s")
    opts = _sea_options(kind, rest, spec)
    if kind == "jonswap":
        hs, wp, gamma = opts["Hs"], 2.0 * math.pi / opts["Tp"], opts.get("gamma", 3.3)

        def density(w):
            return jonswap_density(w, hs, wp, gamma)
    elif kind == "pm":
        hs, wp = opts["Hs"], 2.0 * math.pi / opts["Tp"]

        def density(w):
            return pierson_moskowitz_density(w, hs, wp)
    else:
        omega_f, dens_f = read_spectrum_file(file, opts["units"])

        def density(w):
            return np.interp(w, omega_f, dens_f, left=0.0, right=0.0)
    return realise(density, seed=opts["seed"], duration_s=opts["duration"], fs_hz=opts["fs"],
                   source=spec, quantum_m=QUANTUM_M)


#: Options of a file spec: name -> what its value must be.
FILE_OPTIONS = {
    "block": "a whole number >= 0 (index of a block of block_s seconds)",
    "block_s": "a positive number of seconds",
    "fs": "a positive sampling rate in Hz",
    "units": "m, cm or mm",
    "column": "a column name or 0-based index",
}
_UNITS = ("m", "cm", "mm")


def _whole_number(value: str, bad: Exception) -> int:
    """``value`` as an integer >= 0, else ``bad`` raised."""
    try:
        number = int(value)
    except ValueError:
        raise bad from None
    if number < 0:
        raise bad
    return number


def split_spec(spec: str) -> tuple[str, dict[str, str]]:
    """Split ``path#k=v,...`` into the path and its options (no ``#``: no options)."""
    path, sep, frag = spec.rpartition("#")
    if not sep:
        return spec, {}
    return path, _parse_options(frag, spec)


def parse_file_options(spec: str) -> tuple[str, dict]:
    """The path and the checked, typed options of a file spec.

    Raises
    ------
    ConfigError
        One line naming the spec, the option and the accepted ones: an unknown option, a
        malformed item, or a value of the wrong kind.
    """
    path, raw = split_spec(spec)
    out: dict = {}
    for key, value in raw.items():
        if key not in FILE_OPTIONS:
            raise ConfigError(f"record {spec!r}: unknown option {key!r} (accepted: "
                              f"{', '.join(FILE_OPTIONS)})")
        bad = ConfigError(f"record {spec!r}: {key}={value!r}: must be {FILE_OPTIONS[key]}")
        if key == "block":
            out[key] = _whole_number(value, bad)
        elif key in ("block_s", "fs"):
            try:
                number = float(value)
            except ValueError:
                raise bad from None
            if not (number > 0 and number != float("inf")):
                raise bad
            out[key] = number
        elif key == "units":
            if value.lower() not in _UNITS:
                raise bad
            out[key] = value.lower()
        else:
            out[key] = value
    if "block_s" in out and "block" not in out:
        raise ConfigError(f"record {spec!r}: block_s given without block=N")
    return path, out


def is_generated_spec(text: str) -> bool:
    """True for a record that is not a file path: builtin, regular, jonswap, pm, spectrum."""
    return str(text).strip().startswith(GENERATED_PREFIXES)


def is_record_spec(text: str) -> bool:
    """True for a generated record (:func:`is_generated_spec`) or a file with ``#options``
    (not a folder or glob)."""
    text = str(text).strip()
    if is_generated_spec(text):
        return True
    path, sep, _ = text.rpartition("#")
    return bool(sep) and bool(path)


def load_record(spec) -> SeaRecord:
    """Load a record from a specification (see the module docstring).

    Raises
    ------
    ConfigError
        Malformed specification or unknown builtin.
    ParameterError
        A bad key or value of a ``jonswap:``, ``pm:`` or ``spectrum:`` spec.
    DataError
        Missing, malformed or refused file.
    """
    if isinstance(spec, SeaRecord):
        return spec
    spec = str(spec).strip()
    if spec.startswith("builtin:"):
        return builtin(spec[len("builtin:"):])
    if spec.startswith("regular:"):
        return _regular(spec)
    if spec.startswith(("jonswap:", "pm:", "spectrum:")):
        return _generated_sea(spec)
    from wectune.waves.readers import load_file

    path, options = parse_file_options(spec)
    return load_file(path, **options)


def check_spec(spec: str) -> None:
    """Check a record spec without realising or reading the record (a study checks every spec
    before any work): the options of a generated sea, the file of ``spectrum:``, the options
    of a file spec and that its file exists. Builtins and regular waves are checked when
    loaded."""
    spec = str(spec).strip()
    if spec.startswith(("builtin:", "regular:")):
        return
    if spec.startswith(("jonswap:", "pm:")):
        kind, _, rest = spec.partition(":")
        _sea_options(kind, rest, spec)
    elif spec.startswith("spectrum:"):
        file, rest = _split_spectrum_spec(spec)
        opts = _sea_options("spectrum", rest, spec)
        read_spectrum_file(file, opts["units"])
    else:
        path, _ = parse_file_options(spec)
        if not Path(path).is_file():
            raise ConfigError(f"records: {spec}: no such file {path}")


def with_base(spec: str, base: Path) -> str:
    """The spec with a relative file path made relative to ``base`` (a configuration's
    folder): the file of a file spec or of ``spectrum:``; other specs unchanged."""
    spec = str(spec)
    if spec.startswith("spectrum:"):
        file, rest = _split_spectrum_spec(spec)
        if file and not Path(file).is_absolute():
            file = str((Path(base) / file).resolve())
        return f"spectrum:{file}" + (f",{rest}" if rest else "")
    if is_generated_spec(spec):
        return spec
    path, sep, rest = spec.partition("#")
    if not Path(path).is_absolute():
        path = str((Path(base) / path).resolve())
    return path + sep + rest
