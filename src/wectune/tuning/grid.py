"""The candidates of a tuning campaign: estimator methods and their parameter grids.

A tuning grid is a TOML file with one table per estimation method (``ekf``, ``fll``,
``hht-online``, ``hht``, ``constant``), each key a parameter with an array of values; the
values of one method are crossed in full, and the methods are *not* crossed with each other
(each candidate runs one estimator)::

    [fll]
    gamma = [0.04, 0.08, 0.16]
    kappa = [1.0, 1.4142]

    [constant]
    value_rad_s = [0.6, 0.7, 0.8]

gives 3 × 2 + 3 = 9 candidates. ``constant`` takes only ``value_rad_s``: a PTO tuned once to a
fixed frequency (chosen on the training records), which is causal and the simplest baseline a
deployment would compare an adaptive controller with.

:data:`DEFAULT_GRID` is the grid used without ``--grid``: 20 candidates around the paper's
parameter values (each estimator's defaults are among them).
"""
from __future__ import annotations

import itertools
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from wectune.errors import ConfigError
from wectune.pipeline.cases import (CAUSAL_METHODS, CONSTANT_METHOD, ESTIMATION_METHODS,
                                    CaseError, EstimatorSpec, estimator_spec)
from wectune.study.config import grid_axis

#: Candidates tried without ``--grid`` (method -> parameter -> values): each estimator's
#: defaults and values a factor of 2-10 either side on its most sensitive parameters, and
#: fixed tunings over the band where the Hebrides and S1-S6 energy frequencies lie.
DEFAULT_GRID: dict[str, dict[str, list]] = {
    "ekf": {"q_omega": [1e-5, 1e-4, 1e-3], "q_psi": [0.1, 0.5]},
    "fll": {"gamma": [0.04, 0.08, 0.16], "kappa": [1.0, 1.4142135623730951]},
    "hht-online": {"window_s": [150.0, 300.0, 600.0]},
    "constant": {"value_rad_s": [0.5, 0.6, 0.7, 0.8, 0.9]},
}

#: Largest number of candidates a grid may hold: each runs on every training record and has
#: a group of its own in the campaign's store (the sweep's own grid limit).
MAX_CANDIDATES = 256


@dataclass(frozen=True)
class Candidate:
    """One estimator setting to try.

    Attributes
    ----------
    method : str
        Estimation method (:data:`wectune.pipeline.cases.ESTIMATION_METHODS`).
    params : dict
        Its parameters (for ``constant``: ``{"value_rad_s": w}``).
    """

    method: str
    params: dict = field(default_factory=dict)

    @property
    def causal(self) -> bool:
        """True when the estimate at time t uses only the past (a fixed tuning is causal)."""
        return self.method in CAUSAL_METHODS or self.method == CONSTANT_METHOD

    @property
    def key(self) -> str:
        """A stable text identity (method and sorted parameters)."""
        return f"{self.method}:{json.dumps(self.params, sort_keys=True)}"

    def spec(self, name: str) -> EstimatorSpec:
        """The estimator spec of this candidate, labelled ``name``."""
        if self.method == CONSTANT_METHOD:
            return estimator_spec(CONSTANT_METHOD, name=name,
                                  value_rad_s=float(self.params["value_rad_s"]))
        return estimator_spec(self.method, name=name, params=dict(self.params))

    def command_line(self) -> dict:
        """How ``wectune simulate`` takes it: ``{"estimator": ..., "params": {...}}``."""
        if self.method == CONSTANT_METHOD:
            return {"estimator": f"const:{float(self.params['value_rad_s']):g}", "params": {}}
        return {"estimator": self.method, "params": dict(self.params)}


def candidates_from_grid(grid: dict[str, dict[str, list]], origin: str = "grid"
                         ) -> list[Candidate]:
    """Every candidate of a grid (see the module docstring), validated.

    Raises
    ------
    ConfigError
        Naming ``origin`` and the key: unknown method, empty or repeated values, a value the
        estimator refuses, more than :data:`MAX_CANDIDATES` candidates.
    """
    if not isinstance(grid, dict) or not grid:
        raise ConfigError(f"{origin}: the tuning grid is empty")
    out: list[Candidate] = []
    for method_name, table in grid.items():
        method = str(method_name).strip().lower()
        if method not in ESTIMATION_METHODS:
            raise ConfigError(f"{origin}: key '{method_name}': not an estimation method (one "
                              f"of {', '.join(ESTIMATION_METHODS)})")
        if not isinstance(table, dict) or not table:
            raise ConfigError(f"{origin}: key '{method_name}': must be a table of parameter "
                              "= [values]")
        if method == CONSTANT_METHOD and set(table) != {"value_rad_s"}:
            raise ConfigError(f"{origin}: key '{method_name}': a fixed tuning takes only "
                              f"value_rad_s = [rad/s, ...], got {', '.join(table)}")
        axes = []
        for param, values in table.items():
            axes.append((param, grid_axis(origin, f"{method_name}.{param}", values)))
        for combo in itertools.product(*(v for _, v in axes)):
            params = {p: value for (p, _), value in zip(axes, combo)}
            candidate = Candidate(method, params)
            try:
                candidate.spec("candidate")
            except (CaseError, TypeError, ValueError, KeyError) as exc:
                problem = getattr(exc, "problem", str(exc))
                raise ConfigError(f"{origin}: key '{method_name}' with {params}: "
                                  f"{problem}") from None
            out.append(candidate)
            if len(out) > MAX_CANDIDATES:
                raise ConfigError(f"{origin}: the grid has more than {MAX_CANDIDATES} "
                                  "candidates; each runs on every training record")
    return out


def load_grid(path: str | Path) -> list[Candidate]:
    """The candidates of a tuning grid file (TOML, see the module docstring).

    Raises
    ------
    ConfigError
        Unreadable file, TOML syntax error, or a bad key (named).
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such tuning grid file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read the tuning grid ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML ({exc})") from None
    return candidates_from_grid(data, origin=str(path))


def default_candidates() -> list[Candidate]:
    """The candidates of :data:`DEFAULT_GRID`."""
    return candidates_from_grid(DEFAULT_GRID, origin="default tuning grid")
