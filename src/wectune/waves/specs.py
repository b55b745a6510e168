"""Record specifications as accepted on the command line and in study configurations.

* ``builtin:two-wave``, ``builtin:S1`` … ``builtin:S6`` — embedded records;
* ``regular:H=2,T=8`` (optionally ``,duration=1800,fs=1.28``) — a regular wave, m and s;
* ``path`` or ``path#key=value,...`` — a file; keys: ``block`` (index of a block of
  ``block_s`` seconds, default 1800), ``block_s``, ``fs`` (Hz, for files without a time
  column), ``units`` (m, cm, mm), ``column`` (name or 0-based index of the elevation column).

Every command that takes a record takes every one of these forms; :func:`parse_file_options`
is the one place their options are checked.
"""
from __future__ import annotations

from wectune.errors import ConfigError
from wectune.waves.builtins import builtin
from wectune.waves.record import SeaRecord
from wectune.waves.synthetic import DEFAULT_DURATION_S, DEFAULT_FS_HZ, regular_wave


def _parse_options(text: str, spec: str) -> dict[str, str]:
    out: dict[str, str] = {}
    if not text:
        return out
    for item in text.split(","):
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not key or not value:
            raise ConfigError(f"record {spec!r}: option {item!r} is not of the form key=value")
        out[key] = value
    return out


def _number(options: dict, key: str, spec: str, default=None) -> float:
    if key not in options:
        if default is None:
            raise ConfigError(f"record {spec!r}: missing {key}=...")
        return default
    try:
        return float(options[key])
    except ValueError:
        raise ConfigError(f"record {spec!r}: {key}={options[key]!r} is not a number") from None


def _regular(spec: str) -> SeaRecord:
    options = _parse_options(spec[len("regular:"):], spec)
    unknown = set(options) - {"H", "T", "duration", "fs"}
    if unknown:
        raise ConfigError(f"record {spec!r}: unknown key(s) {', '.join(sorted(unknown))}; "
                          "expected H, T, duration, fs")
    try:
        return regular_wave(_number(options, "H", spec), _number(options, "T", spec),
                            duration_s=_number(options, "duration", spec, DEFAULT_DURATION_S),
                            fs_hz=_number(options, "fs", spec, DEFAULT_FS_HZ))
    except ValueError as exc:  # ParameterError is a ValueError
        raise ConfigError(f"record {spec!r}: {exc}") from None


#: Options of a file spec: name -> what its value must be.
FILE_OPTIONS = {
    "block": "a whole number >= 0 (index of a block of block_s seconds)",
    "block_s": "a positive number of seconds",
    "fs": "a positive sampling rate in Hz",
    "units": "m, cm or mm",
    "column": "a column name or 0-based index",
}
_UNITS = ("m", "cm", "mm")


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
            try:
                number = int(value)
            except ValueError:
                raise bad from None
            if number < 0:
                raise bad
            out[key] = number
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


def is_record_spec(text: str) -> bool:
    """True for a builtin, a regular wave, or a file with ``#options`` (not a folder or glob)."""
    text = str(text).strip()
    if text.startswith(("builtin:", "regular:")):
        return True
    path, sep, _ = text.rpartition("#")
    return bool(sep) and bool(path)


def load_record(spec) -> SeaRecord:
    """Load a record from a specification (see the module docstring).

    Raises
    ------
    ConfigError
        Malformed specification or unknown builtin.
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
    from wectune.waves.readers import load_file

    path, options = parse_file_options(spec)
    return load_file(path, **options)
