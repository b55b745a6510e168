"""Exceptions for user mistakes.

Anything derived from :class:`WectuneError` is a problem with the user's input (a file, a key,
a value) and is reported by the CLI as one clear message on stderr with exit code 2 and no
traceback. Every message names the file, key or value and says what is wrong with it.
"""
from __future__ import annotations


class WectuneError(Exception):
    """Base class of errors caused by user input."""


class DataError(WectuneError):
    """A data file (hydrodynamic database, sea record) is missing, malformed or refused."""


class ConfigError(WectuneError):
    """A configuration value or option is invalid."""


class ParameterError(WectuneError, ValueError):
    """A parameter of an estimator, controller or simulation is out of its valid range."""
