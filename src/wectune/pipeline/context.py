"""The body a record is run on: database, radiation state-space, their identity.

:func:`load_context` is the one place a hydrodynamic database is loaded for per-record work
(the CLI, the study and the sweep workers all call it). A process keeps the contexts it has
built, so a sweep worker or a study's pool worker loads its database once.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

from wectune.errors import ParameterError

#: The database shipped with wectune (the paper's cylinder).
SHIPPED_DATABASE = "shipped"
#: Default relative kernel-fit tolerance of the radiation state-space.
DEFAULT_RADIATION_REL_TOL = 0.01


@dataclass(frozen=True, eq=False)
class Context:
    """A body ready for per-record work.

    Attributes
    ----------
    db : HydroDatabase
        Hydrodynamic database of the body.
    rss : RadiationStateSpace
        Radiation state-space fitted to ``db``.
    database : str
        ``"shipped"`` or the database's path, as configured.
    database_hash : str
        ``db.content_hash()``: part of every result's identity.
    radiation_rel_tol : float
        Fit tolerance ``rss`` was built with.
    characteristic_width_m : float
        Width the capture width ratio refers to, m (:func:`characteristic_width`).
    characteristic_width_source : str
        Where that width comes from (said in the CLI's and the study's output).
    """

    db: object
    rss: object
    database: str
    database_hash: str
    radiation_rel_tol: float
    characteristic_width_m: float
    characteristic_width_source: str = ""

    def identity(self) -> dict:
        """What of the context determines a result's numbers (for identity keys)."""
        return {"database_sha256": self.database_hash,
                "radiation_rel_tol": self.radiation_rel_tol,
                "characteristic_width_m": self.characteristic_width_m}


_CONTEXTS: dict = {}


def _key(database: str | os.PathLike | None, rel_tol: float,
         width_m: float | None = None) -> tuple:
    if database is None or str(database) == SHIPPED_DATABASE:
        return (SHIPPED_DATABASE, rel_tol, None, width_m)
    path = Path(database).expanduser()
    try:
        st = path.stat()
        stamp = (st.st_size, st.st_mtime_ns)
    except OSError:
        stamp = None  # load_database reports a missing file
    return (str(path.resolve()), rel_tol, stamp, width_m)


def load_context(database: str | os.PathLike | None = None, *,
                 radiation_rel_tol: float = DEFAULT_RADIATION_REL_TOL,
                 width_m: float | None = None) -> Context:
    """The context of a database (built once per process and database file version).

    Parameters
    ----------
    database : str, path or None
        ``None`` or ``"shipped"`` for the shipped database, else a database netCDF.
    radiation_rel_tol : float
        Relative kernel-fit tolerance of the radiation state-space.
    width_m : float or None
        Characteristic width of the capture width ratio, m, over the database's own
        (:func:`characteristic_width`); None: the database's.

    Raises
    ------
    DataError
        Missing or invalid database file.
    ParameterError
        A width that is not positive and finite.
    """
    key = _key(database, float(radiation_rel_tol), None if width_m is None else float(width_m))
    ctx = _CONTEXTS.get(key)
    if ctx is None:
        from wectune.hydro import load_database

        path = None if key[0] == SHIPPED_DATABASE else key[0]
        db = load_database(path)
        ctx = context_of(db, database=key[0], radiation_rel_tol=float(radiation_rel_tol),
                         rss=fitted_state_space(db, float(radiation_rel_tol)), width_m=width_m)
        _CONTEXTS[key] = ctx
    return ctx


@dataclass(frozen=True, eq=False)
class DatabaseOnly:
    """The part of a context the wave statistics need: the database (no state-space fit)."""

    db: object


def load_database_only(database: str | os.PathLike | None = None) -> DatabaseOnly:
    """The database of a context without fitting its radiation state-space (for statistics
    and forces alone: ``wectune spectrum``)."""
    from wectune.hydro import load_database

    key = _key(database, DEFAULT_RADIATION_REL_TOL)
    return DatabaseOnly(load_database(None if key[0] == SHIPPED_DATABASE else key[0]))


def fitted_state_space(db, rel_tol: float):
    """The radiation state-space of ``db`` at ``rel_tol``, fitted once per database content.

    The fit (a Hankel SVD) costs more than the rest of a short command, so its result is kept
    by :func:`wectune.io.cached_arrays`, keyed by the database's content, the tolerance and
    the source of the fit. A cached fit is bit-identical to a new one; a missing, unreadable
    or foreign file is fitted again.
    """
    import wectune.hydro.kernels as kernels
    import wectune.hydro.statespace as statespace
    from wectune.hydro.statespace import RadiationStateSpace, radiation_state_space
    from wectune.io import cached_arrays

    def fit() -> dict:
        rss = radiation_state_space(db, rel_tol=rel_tol)
        return {n: getattr(rss, n) for n in ("A", "B", "C", "order", "fit_error", "dt_s",
                                             "duration_s")}

    f = cached_arrays("statespace", [Path(statespace.__file__).read_bytes(),
                                     Path(kernels.__file__).read_bytes(), db.content_hash(),
                                     repr(float(rel_tol))], fit)
    return RadiationStateSpace(f["A"], f["B"], f["C"], int(f["order"]), float(f["fit_error"]),
                               float(f["dt_s"]), float(f["duration_s"]))


def characteristic_width(db, width_m: float | None = None) -> tuple[float, str]:
    """The width a capture width ratio refers to, m, and where it comes from.

    ``width_m`` when given (a study's ``characteristic_width_m``); else the database's
    (:meth:`wectune.hydro.HydroDatabase.characteristic_width`: the width it stores, else
    ``2 r`` from its radius, else the diameter of the circle of its waterplane area
    ``S / (ρ g)``).

    Raises
    ------
    ParameterError
        ``width_m`` not positive and finite.
    """
    if width_m is not None:
        w = float(width_m)
        if not (math.isfinite(w) and w > 0):
            raise ParameterError(f"characteristic_width_m must be a positive width in m, got "
                                 f"{width_m!r}")
        return w, "set in the configuration (characteristic_width_m)"
    return db.characteristic_width()


def characteristic_width_m(db, width_m: float | None = None) -> float:
    """The width a capture width ratio refers to, m (:func:`characteristic_width`)."""
    return characteristic_width(db, width_m)[0]


def context_of(db, *, database: str = "", radiation_rel_tol: float = DEFAULT_RADIATION_REL_TOL,
               rss=None, width_m: float | None = None) -> Context:
    """A context around a database object already in memory (e.g. built in a script);
    ``width_m`` overrides the database's characteristic width (m)."""
    if rss is None:
        from wectune.hydro import radiation_state_space

        rss = radiation_state_space(db, rel_tol=radiation_rel_tol)
    width, source = characteristic_width(db, width_m)
    return Context(db=db, rss=rss, database=database or str(getattr(db, "source", "")),
                   database_hash=db.content_hash(), radiation_rel_tol=float(radiation_rel_tol),
                   characteristic_width_m=width, characteristic_width_source=source)


def check_water_depth(water_depth_m: float | None, db) -> None:
    """Refuse a water depth the body does not fit in (at or below its draught, m): the wave
    power at that depth describes no sea this body floats in.

    Raises
    ------
    ParameterError
        Naming the depth and the draught.
    """
    from wectune.errors import ParameterError

    if water_depth_m is None:
        return
    draught = float(getattr(db, "draught_m", float("nan")))
    if math.isfinite(draught) and water_depth_m <= draught:
        raise ParameterError(f"water depth {water_depth_m:g} m is not deeper than the body's "
                             f"draught {draught:g} m")
