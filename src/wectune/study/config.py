"""Study configuration: a TOML file, validated strictly.

A study is the cross product sea state × estimator × controller × constraint. The configuration
lists each axis, the hydrodynamic database, the simulation time step and the outputs. Every key
is checked: an unknown key, a value of the wrong type or an impossible value raises
:class:`~wectune.errors.ConfigError` naming the file and the key (e.g. ``estimators[2].method``).

The shipped default (``wectune study --init`` writes it) reproduces the reference study: the
two-wave case and the S1–S6 stand-ins × {EKF, FLL, HHT, constant at ωe} × {passive, reactive} ×
{unconstrained, 500 kN}.

Relative paths inside a configuration file are resolved against the file's folder.
"""
from __future__ import annotations

import copy
import hashlib
import json
import math
import tomllib
from dataclasses import asdict, dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from wectune.errors import ConfigError, ParameterError
from wectune.control import ALL_CONTROLLERS
from wectune.pipeline.cases import (CONTROLLERS, BoundSpec, CaseError, CaseSet,
                                    ConstraintSpec, EstimatorSpec, estimator_spec,
                                    parse_controller)

SHIPPED_DATABASE = "shipped"
DEFAULT_CONFIG_RESOURCE = "study_default.toml"


@dataclass(frozen=True)
class RecordsSpec:
    """Which sea records the study runs on.

    Attributes
    ----------
    specs : tuple of str
        Record arguments as :func:`wectune.waves.load_record` takes them (``builtin:S1``,
        ``regular:H=2,T=8``, a file path, ``path#block=N``).
    paths : tuple of str
        Files or folders of buoy records; each file is split into blocks of
        ``block_length_s`` and each block is a sea state.
    pattern : str
        File-name pattern (glob) for files inside folders.
    block_length_s : float
        Block length for long files, s.
    max_records : int or None
        Keep at most this many records (in order), None for all.
    """

    specs: tuple[str, ...] = ()
    paths: tuple[str, ...] = ()
    pattern: str = "*"
    block_length_s: float = 1800.0
    max_records: int | None = None


@dataclass(frozen=True)
class OutputsSpec:
    """What the study writes besides ``results.nc``.

    Attributes
    ----------
    tables, figures, report : bool
        Write the CSV tables, the PNG figures, ``report.html``.
    figure_sea_states : tuple of str
        Sea states shown in the per-record figures (estimates, Hilbert spectrum, time series,
        cumulative energy); empty: the first two sea states that are not the two-wave case.
    two_wave : str
        Label of the two-wave sea state for its figure (skipped when absent from the study).
    timeseries_window_s : tuple of float
        (start, length) of the time-series figure window, s.
    """

    tables: bool = True
    figures: bool = True
    report: bool = True
    figure_sea_states: tuple[str, ...] = ()
    two_wave: str = "two-wave"
    timeseries_window_s: tuple[float, float] = (600.0, 120.0)


@dataclass(frozen=True)
class StudyConfig:
    """A validated study configuration (see the module docstring).

    Attributes
    ----------
    name : str
        Study name (report title).
    dt_s : float
        Simulation time step, s.
    database : str
        ``"shipped"`` or the path of a hydrodynamic database (netCDF).
    radiation_rel_tol : float
        Relative kernel-fit tolerance of the radiation state-space.
    mean_after_s : float
        Estimates before this time are left out of the mean estimated frequency, s.
    water_depth_m : float or None
        Water depth for the wave power Pζ (and so the CWR), m; None: deep water.
    observer : ObserverConfig or None
        The ``[observer]`` table: the excitation-force observer of the estimators with
        ``information = "observed"`` (its defaults when absent).
    bound : BoundSpec or None
        The ``[bound]`` table: the constrained optima computed for every record.
    stroke_limit_m : float or None
        Stroke limit of every run's exceedance figure, m; None: the body's draught.
    characteristic_width_m : float or None
        Width the capture width ratio refers to, m; None: the database's (the width it
        stores, else 2 r from its radius, else the diameter of the circle of its waterplane
        area S/(ρg)).
    records, estimators, controllers, constraints, outputs
        The study's axes and outputs.
    source : str
        Where the configuration came from (file path or ``"default"``); not part of the hash.
    tuned_from : dict or None
        When estimators and controllers chosen by a tuning campaign were added
        (:meth:`with_tuned`): the result file and its training and held-out records; not
        part of the hash.
    """

    name: str
    dt_s: float
    database: str
    radiation_rel_tol: float
    mean_after_s: float
    records: RecordsSpec
    estimators: tuple[EstimatorSpec, ...]
    controllers: tuple[str, ...]
    constraints: tuple[ConstraintSpec, ...]
    outputs: OutputsSpec
    source: str = "default"
    water_depth_m: float | None = None
    observer: Any = None
    bound: BoundSpec | None = None
    stroke_limit_m: float | None = None
    characteristic_width_m: float | None = None
    tuned_from: dict | None = None

    def to_dict(self) -> dict:
        """Plain-data form (JSON-able; ``fmax_N`` None for unconstrained)."""
        data = asdict(self)
        data.pop("source")
        return data

    def computation_dict(self) -> dict:
        """The part of the configuration that determines a record's numbers (cache key)."""
        data = self.to_dict()
        data.pop("outputs")
        data.pop("name")
        data.pop("tuned_from")
        data["records"] = {"block_length_s": self.records.block_length_s}
        if data["characteristic_width_m"] is None:
            # the database's width is part of each result's identity (its context's)
            data.pop("characteristic_width_m")
        return data

    def content_hash(self) -> str:
        """sha256 of the configuration (outputs and name excluded: they change no number)."""
        text = json.dumps(self.computation_dict(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()

    @property
    def cases(self) -> CaseSet:
        """The part of the configuration that determines a record's numbers."""
        return CaseSet(self.estimators, self.controllers, self.constraints, dt_s=self.dt_s,
                       mean_after_s=self.mean_after_s, water_depth_m=self.water_depth_m,
                       observer=self.observer, stroke_limit_m=self.stroke_limit_m,
                       bound=self.bound)

    @property
    def context_spec(self):
        """How a worker loads this configuration's body."""
        from wectune.pipeline.tasks import ContextSpec

        return ContextSpec(None if self.database == SHIPPED_DATABASE else self.database,
                           self.radiation_rel_tol, self.characteristic_width_m)

    def with_tuned(self, result: dict, source: str) -> "StudyConfig":
        """Copy of this configuration with the estimators and controllers a tuning campaign
        chose (``result``: the JSON of ``wectune tune --out``) added beside its own.

        Raises
        ------
        ConfigError
            Naming ``source``: not a tuning result, or a chosen entry that is not valid.
        """
        chosen = result.get("chosen") if isinstance(result, dict) else None
        if not isinstance(chosen, list) or not all(isinstance(c, dict) for c in chosen):
            raise ConfigError(f"{source}: not a wectune tune result (no 'chosen' list)")
        estimators = list(self.estimators)
        controllers = list(self.controllers)
        names = {e.name for e in estimators}
        for i, entry in enumerate(chosen):
            where = f"{source}: chosen[{i}]"
            try:
                name, method = str(entry["name"]), str(entry["method"])
                params = dict(entry.get("params") or {})
                controller = parse_controller(str(entry["controller"]), where=where)
                if method == "constant":
                    spec = estimator_spec(method, name=name,
                                          value_rad_s=float(params["value_rad_s"]), where=where)
                else:
                    spec = estimator_spec(method, name=name, params=params, where=where)
            except (KeyError, TypeError, ValueError) as exc:
                raise ConfigError(f"{where}: {getattr(exc, 'problem', exc)}") from None
            if name not in names:
                estimators.append(spec)
                names.add(name)
            if controller not in controllers:
                controllers.append(controller)
        split = result.get("split") or {}
        tuned = {"source": source, "train": list(split.get("train") or []),
                 "test": list(split.get("test") or [])}
        return _replace(self, estimators=tuple(estimators), controllers=tuple(controllers),
                        tuned_from=tuned)

    def with_database(self, database: str) -> "StudyConfig":
        """Copy of this configuration on another hydrodynamic database (a netCDF path)."""
        return _replace(self, database=database)

    def with_records(self, paths: list[str]) -> "StudyConfig":
        """Copy of this configuration running on ``paths`` (record specs, files, folders).

        Builtins, regular waves and files with options (``path#block=1``) are records as
        they stand; files, folders and globs are split into blocks of ``block_length_s``.
        """
        from wectune.waves.specs import is_record_spec

        specs = tuple(p for p in paths if is_record_spec(p))
        files = tuple(p for p in paths if not is_record_spec(p))
        records = RecordsSpec(specs=specs, paths=files, pattern=self.records.pattern,
                              block_length_s=self.records.block_length_s, max_records=None)
        return _replace(self, records=records)


def _replace(cfg: StudyConfig, **changes) -> StudyConfig:
    data = {k: getattr(cfg, k) for k in cfg.__dataclass_fields__}
    data.update(changes)
    return StudyConfig(**data)


# ---------------------------------------------------------------------------------------------
# validation helpers: each names the key and the file


class _Checker:
    """Typed access to a TOML table that names the file and key in every error."""

    def __init__(self, table: dict, where: str, origin: str):
        self.table = table
        self.where = where
        self.origin = origin
        self.used: set[str] = set()

    def key(self, name: str) -> str:
        return f"{self.where}.{name}" if self.where else name

    def error(self, name: str, problem: str) -> ConfigError:
        return ConfigError(f"{self.origin}: key '{self.key(name)}': {problem}")

    def get(self, name: str, kind, default=..., *, allow=None):
        self.used.add(name)
        if name not in self.table:
            if default is ...:
                raise self.error(name, "is required")
            return default
        value = self.table[name]
        if allow is not None and value in allow:
            return value
        if not _is_kind(value, kind):
            raise self.error(name, f"must be {_kind_name(kind)}, got {_describe(value)}")
        return float(value) if kind is float else value

    def positive(self, name: str, default=..., *, upper: float | None = None) -> float:
        value = self.get(name, float, default)
        if not math.isfinite(value) or value <= 0:
            raise self.error(name, f"must be a positive finite number, got {value!r}")
        if upper is not None and value > upper:
            raise self.error(name, f"must be at most {upper:g}, got {value!r}")
        return value

    def strings(self, name: str, default=...) -> tuple[str, ...]:
        value = self.get(name, list, default)
        for i, item in enumerate(value):
            if not isinstance(item, str) or not item.strip():
                raise self.error(f"{name}[{i}]", f"must be a non-empty string, got "
                                                 f"{_describe(item)}")
        return tuple(value)

    def finish(self) -> None:
        unknown = sorted(set(self.table) - self.used)
        if unknown:
            known = ", ".join(sorted(self.used))
            raise self.error(unknown[0], f"unknown key (known keys here: {known})")


def _is_kind(value, kind) -> bool:
    if kind is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if kind is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, kind)


def _kind_name(kind) -> str:
    return {float: "a number", int: "an integer", str: "a string", bool: "true or false",
            list: "an array", dict: "a table"}[kind]


def _describe(value) -> str:
    kind = {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
            list: "an array", dict: "a table"}.get(type(value), type(value).__name__)
    return f"{kind} ({value!r})" if not isinstance(value, (list, dict)) else kind


# ---------------------------------------------------------------------------------------------
# sections


def _parse_study(table: dict, origin: str) -> dict:
    c = _Checker(table, "study", origin)
    out = {
        "name": c.get("name", str, "wectune study"),
        "dt_s": c.positive("dt_s", 0.1, upper=1.0),
        "database": c.get("database", str, SHIPPED_DATABASE),
        "radiation_rel_tol": c.positive("radiation_rel_tol", 0.01, upper=0.5),
        "mean_after_s": c.get("mean_after_s", float, 60.0),
        # absent: deep water (TOML has no null)
        "water_depth_m": c.positive("water_depth_m") if "water_depth_m" in table else None,
        # absent: the body's draught
        "stroke_limit_m": c.positive("stroke_limit_m") if "stroke_limit_m" in table else None,
        # absent: the database's width
        "characteristic_width_m": (c.positive("characteristic_width_m")
                                   if "characteristic_width_m" in table else None),
    }
    if not math.isfinite(out["mean_after_s"]) or out["mean_after_s"] < 0:
        raise c.error("mean_after_s", f"must be >= 0 s, got {out['mean_after_s']!r}")
    c.finish()
    return out


def _parse_records(table: dict, origin: str, base: Path | None) -> RecordsSpec:
    c = _Checker(table, "records", origin)
    specs = c.strings("specs", [])
    paths = c.strings("paths", [])
    pattern = c.get("pattern", str, "*")
    block = c.positive("block_length_s", 1800.0)
    max_records = c.get("max_records", int, None)
    if max_records is not None and max_records < 1:
        raise c.error("max_records", f"must be a positive integer, got {max_records!r}")
    c.finish()
    if not specs and not paths:
        raise c.error("specs", "no records: give at least one entry in 'specs' or 'paths'")
    if base is not None:
        from wectune.waves.specs import with_base

        specs = tuple(with_base(s, base) for s in specs)
        paths = tuple(str((base / p).resolve()) if not Path(p).is_absolute() else p
                      for p in paths)
    return RecordsSpec(specs=specs, paths=paths, pattern=pattern, block_length_s=block,
                       max_records=max_records)


def _parse_estimators(items, origin: str) -> tuple[EstimatorSpec, ...]:
    if not isinstance(items, list) or not all(isinstance(t, dict) for t in items):
        raise ConfigError(f"{origin}: key 'estimators': must be an array of tables "
                          "([[estimators]] entries)")
    if not items:
        raise ConfigError(f"{origin}: key 'estimators': at least one estimator is required")
    out = []
    for i, table in enumerate(items):
        c = _Checker(table, f"estimators[{i}]", origin)
        name = c.get("name", str)
        method = c.get("method", str)
        params = dict(c.get("params", dict, {}))
        at = c.get("at", str, None)
        value = c.get("value_rad_s", float, None)
        information = c.get("information", str, "known")
        c.finish()
        try:
            out.append(estimator_spec(method, name=name, params=params, at=at,
                                      value_rad_s=value, information=information,
                                      where=c.where))
        except CaseError as exc:
            raise ConfigError(f"{origin}: key '{exc.key}': {exc.problem}") from None
    _unique([e.name for e in out], "estimators", "name", origin)
    return tuple(out)


def _parse_control(table: dict, origin: str) -> tuple[str, ...]:
    c = _Checker(table, "control", origin)
    controllers = c.strings("controllers", list(CONTROLLERS))
    c.finish()
    if not controllers:
        raise c.error("controllers", "at least one controller is required")
    names = []
    for i, name in enumerate(controllers):
        try:
            names.append(parse_controller(name, where=f"controllers[{i}]"))
        except ParameterError:
            raise c.error(f"controllers[{i}]", f"must be one of {', '.join(ALL_CONTROLLERS)} "
                                               "(the constraint-aware ones optionally with "
                                               ":amplitude_scale=S), "
                                               f"got {name!r}") from None
    _unique(names, "control.controllers", None, origin)
    return tuple(names)


def _parse_constraints(items, origin: str) -> tuple[ConstraintSpec, ...]:
    if not isinstance(items, list) or not all(isinstance(t, dict) for t in items) or not items:
        raise ConfigError(f"{origin}: key 'constraints': must be a non-empty array of tables "
                          "([[constraints]] entries)")
    out = []
    for i, table in enumerate(items):
        c = _Checker(table, f"constraints[{i}]", origin)
        name = c.get("name", str)
        fmax = c.get("fmax_N", float, allow=("none",))
        c.finish()
        if fmax == "none":
            fmax = None
        elif not (math.isfinite(fmax) and fmax > 0):
            raise c.error("fmax_N", f"must be a positive force in N or \"none\", got {fmax!r}")
        out.append(ConstraintSpec(name=name, fmax_N=fmax))
    _unique([k.name for k in out], "constraints", "name", origin)
    return tuple(out)


def _parse_bound(table: dict | None, origin: str):
    """The ``[bound]`` table: which constrained optima to compute (:class:`BoundSpec`)."""
    if table is None:
        return None
    c = _Checker(table, "bound", origin)
    enabled = c.get("enabled", bool, True)
    sets = c.strings("sets", ["force"])
    xmax = c.get("xmax_m", float, None, allow=("draught",))
    colloc = c.get("collocation_per_sample", int, 4)
    lo = c.get("omega_min_rad_s", float, None)
    hi = c.get("omega_max_rad_s", float, None)
    c.finish()
    if not enabled:
        return None
    try:
        return BoundSpec(sets=tuple(sets), xmax_m=None if xmax == "draught" else xmax,
                         collocation_per_sample=colloc, omega_min_rad_s=lo, omega_max_rad_s=hi)
    except CaseError as exc:
        raise ConfigError(f"{origin}: key '{exc.key}': {exc.problem}") from None


def _parse_observer(table: dict | None, origin: str):
    """The ``[observer]`` table: the fields of :class:`wectune.observer.ObserverConfig`."""
    if table is None:
        return None
    import dataclasses as dc

    from wectune.observer import ObserverConfig

    fields = {f.name for f in dc.fields(ObserverConfig)}
    for key in table:
        if key not in fields:
            raise ConfigError(f"{origin}: key 'observer.{key}': unknown key (known keys here: "
                              f"{', '.join(sorted(fields))})")
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in table.items()}
    try:
        return ObserverConfig(**values)
    except (ParameterError, TypeError, ValueError) as exc:
        message = str(exc).removeprefix("observer: ")
        key = next((k for k in values if k in message), next(iter(values), ""))
        raise ConfigError(f"{origin}: key 'observer.{key}': {message}") from None


def _parse_outputs(table: dict, origin: str) -> OutputsSpec:
    c = _Checker(table, "outputs", origin)
    window = c.get("timeseries_window_s", list, [600.0, 120.0])
    out = OutputsSpec(
        tables=c.get("tables", bool, True),
        figures=c.get("figures", bool, True),
        report=c.get("report", bool, True),
        figure_sea_states=c.strings("figure_sea_states", []),
        two_wave=c.get("two_wave", str, "two-wave"),
        timeseries_window_s=_window(window, c),
    )
    c.finish()
    return out


def _window(window: list, c: _Checker) -> tuple[float, float]:
    if (len(window) != 2 or not all(_is_kind(v, float) for v in window)
            or window[0] < 0 or window[1] <= 0):
        raise c.error("timeseries_window_s", f"must be [start_s >= 0, length_s > 0], "
                                             f"got {window!r}")
    return (float(window[0]), float(window[1]))


def _unique(names: list[str], key: str, sub: str | None, origin: str) -> None:
    seen = set()
    for i, name in enumerate(names):
        if name in seen:
            where = f"{key}[{i}].{sub}" if sub else f"{key}[{i}]"
            raise ConfigError(f"{origin}: key '{where}': duplicate name {name!r}")
        seen.add(name)


# ---------------------------------------------------------------------------------------------
# public API

_TOP_LEVEL = ("study", "records", "estimators", "control", "constraints", "observer",
              "bound", "outputs")


def parse_config(data: dict, origin: str = "configuration",
                 base: Path | None = None) -> StudyConfig:
    """Validate a parsed TOML document and return the :class:`StudyConfig`.

    Parameters
    ----------
    data : dict
        The document as :func:`tomllib.loads` returns it.
    origin : str
        Name used in error messages (the file path).
    base : Path or None
        Folder against which relative record and database paths are resolved.

    Raises
    ------
    ConfigError
        Naming the key and what is wrong with it.
    """
    unknown = sorted(set(data) - set(_TOP_LEVEL))
    if unknown:
        raise ConfigError(f"{origin}: key '{unknown[0]}': unknown section (known: "
                          f"{', '.join(_TOP_LEVEL)})")
    for section in ("study", "records", "control", "observer", "bound", "outputs"):
        if section in data and not isinstance(data[section], dict):
            raise ConfigError(f"{origin}: key '{section}': must be a table ([{section}])")
    for section in ("records", "estimators", "constraints"):
        if section not in data:
            raise ConfigError(f"{origin}: key '{section}': section is required")
    study = _parse_study(data.get("study", {}), origin)
    if base is not None and study["database"] != SHIPPED_DATABASE:
        db_path = Path(study["database"])
        study["database"] = str(db_path if db_path.is_absolute() else (base / db_path).resolve())
    return StudyConfig(
        **study,
        records=_parse_records(data["records"], origin, base),
        estimators=_parse_estimators(data["estimators"], origin),
        controllers=_parse_control(data.get("control", {}), origin),
        constraints=_parse_constraints(data["constraints"], origin),
        outputs=_parse_outputs(data.get("outputs", {}), origin),
        observer=_parse_observer(data.get("observer"), origin),
        bound=_parse_bound(data.get("bound"), origin),
        source=origin,
    )


def loads_config(text: str, origin: str = "configuration",
                 base: Path | None = None) -> StudyConfig:
    """Parse and validate configuration text (TOML)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{origin}: not valid TOML: {exc}") from None
    return parse_config(data, origin, base)


def _read_text(path: Path, what: str) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{path}: {what} file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read {what} file: {exc}") from None


def _read_toml(path: Path, what: str) -> dict:
    try:
        return tomllib.loads(_read_text(path, what))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None


def load_config(path: str | Path) -> StudyConfig:
    """Read and validate a study configuration file.

    Raises
    ------
    ConfigError
        The file is missing, not TOML, or a key is unknown, of the wrong type or impossible.
    """
    path = Path(path)
    return loads_config(_read_text(path, "configuration"), str(path), path.resolve().parent)


def default_config_text() -> str:
    """The shipped default configuration (TOML text, with comments)."""
    resource = resources.files("wectune").joinpath("data", DEFAULT_CONFIG_RESOURCE)
    return resource.read_text(encoding="utf-8")


def default_config() -> StudyConfig:
    """The shipped default configuration: the reference study."""
    return loads_config(default_config_text(), origin="default")


def config_to_json(cfg: StudyConfig) -> str:
    """The resolved configuration as JSON text (for provenance)."""
    return json.dumps(copy.deepcopy(cfg.to_dict()), sort_keys=True, indent=2, default=str)


# ---------------------------------------------------------------------------------------------
# parameter grids of a sweep


def grid_axis(origin, key: str, values) -> list:
    """The values of one parameter of a grid: a non-empty array without repeats.

    Raises
    ------
    ConfigError
        Naming ``origin`` and ``key``.
    """
    if not isinstance(values, list) or not values:
        raise ConfigError(f"{origin}: key '{key}': must be a non-empty array of values")
    if len({json.dumps(v, sort_keys=True) for v in values}) != len(values):
        raise ConfigError(f"{origin}: key '{key}': values repeat ({values!r})")
    return values


def load_param_grid(path: str | Path, cfg: StudyConfig) -> list[dict[str, dict[str, Any]]]:
    """Read a parameter grid (TOML) and return its points, crossed in full.

    The file has one table per estimator of the configuration (by its ``name``), each key a
    parameter of that estimator with an array of values::

        [FLL]
        gamma = [0.08, 0.16, 0.32]
        kappa = [1.0, 1.4142]

        [EKF]
        q_omega = [1e-5, 1e-4]

    gives 3 × 2 × 2 = 12 points. Each point is ``{estimator name: {param: value}}``.

    Raises
    ------
    ConfigError
        Naming the file and the key: unknown estimator, empty or non-array values, a value
        the estimator refuses.
    """
    import itertools

    path = Path(path)
    data = _read_toml(path, "parameter grid")
    by_name = {e.name: e for e in cfg.estimators}
    axes: list[tuple[str, str, list]] = []
    for est_name, table in data.items():
        if est_name not in by_name:
            raise ConfigError(f"{path}: key '{est_name}': no estimator of that name in the "
                              f"configuration (have {', '.join(by_name)})")
        if by_name[est_name].is_constant:
            raise ConfigError(f"{path}: key '{est_name}': a constant-tuned baseline has no "
                              "parameters to sweep")
        if not isinstance(table, dict) or not table:
            raise ConfigError(f"{path}: key '{est_name}': must be a table of parameter = "
                              "[values]")
        for param, values in table.items():
            axes.append((est_name, param, grid_axis(path, f"{est_name}.{param}", values)))
    if not axes:
        raise ConfigError(f"{path}: the parameter grid is empty")
    points = []
    for combo in itertools.product(*(values for _, _, values in axes)):
        point: dict[str, dict[str, Any]] = {}
        for (est_name, param, _), value in zip(axes, combo):
            point.setdefault(est_name, {})[param] = value
        points.append(point)
    for point in points:
        for est_name, params in point.items():
            spec = by_name[est_name]
            try:
                estimator_spec(spec.method, name=spec.name, params={**spec.params, **params},
                               where=est_name)
            except CaseError as exc:
                raise ConfigError(f"{path}: key '{est_name}' with {params}: "
                                  f"{exc.problem}") from None
    return points


def apply_grid_point(cfg: StudyConfig, point: dict[str, dict[str, Any]]) -> StudyConfig:
    """Copy of ``cfg`` whose estimators take the parameters of ``point`` (over their own)."""
    import dataclasses

    estimators = tuple(
        dataclasses.replace(e, params={**e.params, **point[e.name]}) if e.name in point else e
        for e in cfg.estimators)
    return dataclasses.replace(cfg, estimators=estimators)
