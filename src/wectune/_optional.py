"""Optional dependencies: a clear message naming the extra to install when one is missing."""
from __future__ import annotations

import importlib
from types import ModuleType

from wectune.errors import ConfigError


def require(module: str, extra: str, what: str) -> ModuleType:
    """Import ``module``, or raise a user error naming the extra that provides it.

    Parameters
    ----------
    module : str
        The module to import (``"distributed"``).
    extra : str
        wectune's extra that installs it (``"sweep"``).
    what : str
        What needs it (``"wectune sweep"``).

    Raises
    ------
    ConfigError
        ``<what> needs <module>: pip install 'wectune[<extra>]'``.
    """
    try:
        return importlib.import_module(module)
    except ImportError:
        raise ConfigError(f"{what} needs the optional package {module!r}, which is not "
                          f"installed: pip install 'wectune[{extra}]'") from None
