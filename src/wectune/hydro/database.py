"""The hydrodynamic database of a heaving body: load, validate, save, interpolate.

The database is an :class:`xarray.Dataset` in Capytaine's own layout (dimensions ``omega``,
``influenced_dof``, ``radiating_dof``, ``wave_direction``; complex variables split along a
``complex`` dimension ``re``/``im`` on disk), restricted to heave, with three extra variables in
Capytaine's naming: ``added_mass_inf`` (the ω = ∞ solve), ``hydrostatic_stiffness`` and
``inertia_matrix``. Geometry and solver settings are attributes.

Complex-amplitude convention
----------------------------
Capytaine writes complex amplitudes with the time factor ``exp(-iωt)``. The public API of
:class:`HydroDatabase` uses the engineering convention ``x(t) = Re(X exp(+iωt))`` (as WAMIT and
numpy's FFT synthesis do), so that the excitation force of a wave record is
``rfft(fe) = He(ω) · rfft(ζ)``. The conversion (complex conjugate) is done once here; the
``dataset`` keeps Capytaine's convention so that Capytaine itself can read the file.
"""
from __future__ import annotations

import hashlib
import math
import os
import warnings
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import xarray as xr

from wectune.constants import GRAVITY_M_S2, RHO_SEAWATER_KG_M3
from wectune.errors import DataError, ParameterError
from wectune.io import atomic_path

#: Name of the shipped database of the paper's body inside ``wectune/data``.
SHIPPED_DATABASE = "hydro_paper_cylinder.nc"

DOF = "Heave"

_FREQ_VARS = ("added_mass", "radiation_damping")
_FORCE_VARS = ("excitation_force",)
_OPTIONAL_FORCE_VARS = ("Froude_Krylov_force", "diffraction_force")
_MATRIX_VARS = ("added_mass_inf", "hydrostatic_stiffness", "inertia_matrix")
_UNITS = {
    "added_mass": "kg",
    "radiation_damping": "N s/m",
    "excitation_force": "N/m",
    "Froude_Krylov_force": "N/m",
    "diffraction_force": "N/m",
    "added_mass_inf": "kg",
    "hydrostatic_stiffness": "N/m",
    "inertia_matrix": "kg",
}
# A database is refused when B dips below zero by more than this fraction of max B: such dips
# are irregular-frequency artefacts (no lid) or a sign error, not rounding.
_NEGATIVE_DAMPING_REL_TOL = 1e-3


class OutOfGridWarning(UserWarning):
    """A database was evaluated at frequencies outside its computed grid."""


def _source_name(source: str | os.PathLike | None) -> str:
    return str(source) if source is not None else "<in-memory database>"


# --------------------------------------------------------------------------------------------
# Complex values on disk (Capytaine's re/im split)
# --------------------------------------------------------------------------------------------

def _separate_complex(ds: xr.Dataset) -> xr.Dataset:
    out = ds.copy()
    for name in list(out.data_vars):
        da = out[name]
        if np.iscomplexobj(da.values):
            split = xr.concat([da.real, da.imag], dim="complex").transpose(*da.dims, "complex")
            split.attrs = da.attrs
            out[name] = split
    if "complex" in out.dims:
        out = out.assign_coords(complex=["re", "im"])
    return out


def _merge_complex(ds: xr.Dataset) -> xr.Dataset:
    if "complex" not in ds.dims:
        return ds
    out = ds.copy()
    for name in list(out.data_vars):
        da = out[name]
        if "complex" in da.dims:
            merged = da.sel(complex="re") + 1j * da.sel(complex="im")
            merged.attrs = da.attrs
            out[name] = merged.drop_vars("complex", errors="ignore")
    return out.drop_vars("complex", errors="ignore")


# --------------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------------

def _heave_only(ds: xr.Dataset, source: str) -> xr.Dataset:
    """Select heave (and the first wave direction), checking that they exist."""
    for dim in ("influenced_dof", "radiating_dof"):
        if dim in ds.dims:
            names = [str(v) for v in ds[dim].values]
            if DOF not in names:
                raise DataError(f"{source}: coordinate {dim!r} has no {DOF!r} entry (found {names})")
            ds = ds.isel({dim: names.index(DOF)})
    if "wave_direction" in ds.dims:
        ds = ds.isel(wave_direction=0)
    return ds


def _check_variable(ds: xr.Dataset, name: str, dims: tuple[str, ...], source: str) -> np.ndarray:
    if name not in ds.variables:
        raise DataError(f"{source}: variable {name!r} is missing")
    da = ds[name]
    if tuple(da.dims) != dims:
        raise DataError(f"{source}: variable {name!r} has dimensions {tuple(da.dims)}, "
                        f"expected {dims} (after selecting heave)")
    values = np.asarray(da.values)
    if not np.all(np.isfinite(values)):
        bad = int(np.count_nonzero(~np.isfinite(values)))
        raise DataError(f"{source}: variable {name!r} has {bad} non-finite value(s)")
    return values


def _check_omega(ds: xr.Dataset, source: str) -> np.ndarray:
    if "omega" not in ds.variables:
        raise DataError(f"{source}: coordinate 'omega' (rad/s) is missing")
    omega = np.asarray(ds["omega"].values, dtype=float)
    if omega.ndim != 1 or omega.size < 2:
        raise DataError(f"{source}: 'omega' must be a 1-D grid of at least 2 frequencies, "
                        f"got shape {omega.shape}")
    if not np.all(np.isfinite(omega)):
        raise DataError(f"{source}: 'omega' has non-finite values (store the ω = ∞ solve as "
                        "'added_mass_inf', not on the grid)")
    if omega[0] <= 0:
        raise DataError(f"{source}: 'omega' must be positive, first value is {omega[0]:g} rad/s")
    steps = np.diff(omega)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        raise DataError(f"{source}: 'omega' is not strictly increasing "
                        f"(omega[{i}] = {omega[i]:g}, omega[{i + 1}] = {omega[i + 1]:g} rad/s)")
    return omega


def _scalar(ds: xr.Dataset, name: str, default: float, source: str) -> float:
    if name not in ds.variables and name not in ds.attrs:
        return default
    raw = ds[name].values if name in ds.variables else ds.attrs[name]
    arr = np.asarray(raw, dtype=float)
    if arr.size != 1 or not (np.isfinite(arr.ravel()[0]) or (name == "water_depth"
                                                           and arr.ravel()[0] == np.inf)):
        raise DataError(f"{source}: {name!r} must be one finite number, got {raw!r}")
    return float(arr.ravel()[0])


def _stored_width(attrs: dict, source: str) -> float:
    """The ``characteristic_width_m`` attribute as a positive finite width, m."""
    raw = attrs["characteristic_width_m"]
    try:
        value = float(np.asarray(raw, dtype=float).ravel()[0])
    except (TypeError, ValueError, IndexError):
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise DataError(f"{source}: attribute 'characteristic_width_m' must be a positive "
                        f"width in m, got {raw!r}")
    return value


def _split_infinite_frequency(ds: xr.Dataset, source: str) -> xr.Dataset:
    """Move a plain Capytaine run's ω = ∞ entry (if any) off the grid into ``added_mass_inf``."""
    if "omega" not in ds.dims or "added_mass" not in ds:
        return ds
    omega = np.asarray(ds["omega"].values, dtype=float)
    infinite = np.isinf(omega)
    if not np.any(infinite):
        return ds
    if "added_mass_inf" in ds:
        raise DataError(f"{source}: has both an omega = inf entry and 'added_mass_inf'")
    a_inf = ds["added_mass"].isel(omega=int(np.flatnonzero(infinite)[0])).drop_vars(
        [c for c in ds["added_mass"].coords if c not in ("influenced_dof", "radiating_dof")],
        errors="ignore")
    out = ds.isel(omega=np.flatnonzero(~infinite))
    out["added_mass_inf"] = a_inf.assign_attrs(units="kg")
    return out


def validate_dataset(ds: xr.Dataset, source: str | os.PathLike | None = None) -> xr.Dataset:
    """Check a database in Capytaine's layout and return its heave-only, complex-merged form.

    Parameters
    ----------
    ds : xarray.Dataset
        Database as read from disk (complex values split or merged).
    source : str or path, optional
        File name used in error messages.

    Returns
    -------
    xarray.Dataset
        The dataset with complex variables merged (all its dofs kept; wectune uses heave).

    Raises
    ------
    DataError
        Missing variables, wrong dimensions, non-finite values, a grid that is not increasing,
        non-positive mass or stiffness, or negative radiation damping; the message names the
        file and the problem.
    """
    src = _source_name(source)
    full = _split_infinite_frequency(_merge_complex(ds), src)
    ds = _heave_only(full, src)
    omega = _check_omega(ds, src)
    if "omega" not in ds.dims:
        raise DataError(f"{src}: 'omega' is not a dimension of the database")
    for name in _FREQ_VARS + _FORCE_VARS:
        _check_variable(ds, name, ("omega",), src)
    for name in _OPTIONAL_FORCE_VARS:
        if name in ds.variables:
            _check_variable(ds, name, ("omega",), src)
    for name in _MATRIX_VARS:
        _check_variable(ds, name, (), src)
    mass = float(ds["inertia_matrix"].values)
    stiffness = float(ds["hydrostatic_stiffness"].values)
    if mass <= 0:
        raise DataError(f"{src}: 'inertia_matrix' (heave mass) must be positive, got {mass:g} kg")
    if stiffness <= 0:
        raise DataError(f"{src}: 'hydrostatic_stiffness' must be positive, got {stiffness:g} N/m")
    damping = np.asarray(ds["radiation_damping"].values, dtype=float)
    floor = -_NEGATIVE_DAMPING_REL_TOL * max(float(np.max(np.abs(damping))), 1e-300)
    if np.any(damping < floor):
        i = int(np.argmin(damping))
        raise DataError(f"{src}: 'radiation_damping' is negative ({damping[i]:g} N s/m at "
                        f"omega = {omega[i]:g} rad/s); irregular frequencies not removed?")
    if "characteristic_width_m" in full.attrs:
        _stored_width(full.attrs, src)
    if not np.iscomplexobj(ds["excitation_force"].values):
        raise DataError(f"{src}: 'excitation_force' must be complex (re/im along 'complex')")
    return full


# --------------------------------------------------------------------------------------------
# The database object
# --------------------------------------------------------------------------------------------

def _interp_clamped(x: np.ndarray, xp: np.ndarray, fp: np.ndarray, above: float | complex):
    """Linear interpolation, clamped below the grid, constant ``above`` beyond its top."""
    if np.iscomplexobj(fp):
        out = np.interp(x, xp, fp.real) + 1j * np.interp(x, xp, fp.imag)
    else:
        out = np.interp(x, xp, fp)
    return np.where(x > xp[-1], above, out)


@dataclass(frozen=True, eq=False)
class HydroDatabase:
    """Hydrodynamic database of a body in heave (frequency-domain coefficients).

    Build it with :func:`load_database`, :meth:`from_dataset` or :meth:`from_arrays`.

    Interpolation is linear in ω on the computed grid. Outside the grid the values are: below
    ``omega_min`` the value at ``omega_min`` (clamp); above ``omega_max`` A → A∞, B → 0 and
    He → 0. Leaving the grid emits one :class:`OutOfGridWarning` per call.
    """

    dataset: xr.Dataset
    source: str = "<in-memory database>"
    _omega: np.ndarray = field(init=False, repr=False)
    _A: np.ndarray = field(init=False, repr=False)
    _B: np.ndarray = field(init=False, repr=False)
    _He: np.ndarray = field(init=False, repr=False)
    _heave: xr.Dataset = field(init=False, repr=False)

    def __post_init__(self) -> None:
        ds = _heave_only(self.dataset, self.source)
        object.__setattr__(self, "_heave", ds)
        object.__setattr__(self, "_omega", np.asarray(ds["omega"].values, dtype=float))
        object.__setattr__(self, "_A", np.asarray(ds["added_mass"].values, dtype=float))
        object.__setattr__(self, "_B", np.maximum(
            np.asarray(ds["radiation_damping"].values, dtype=float), 0.0))
        # Capytaine's exp(-iωt) convention -> the exp(+iωt) convention of the public API.
        object.__setattr__(self, "_He", np.conj(np.asarray(ds["excitation_force"].values,
                                                           dtype=complex)))

    def __repr__(self) -> str:
        return (f"HydroDatabase(source={self.source!r}, omega {self.omega_min:g}.."
                f"{self.omega_max:g} rad/s x {self._omega.size}, r = {self.radius_m:g} m, "
                f"d = {self.draught_m:g} m, m = {self.mass_kg:g} kg)")

    # ---- construction -----------------------------------------------------------------------

    @classmethod
    def from_dataset(cls, ds: xr.Dataset, source: str | os.PathLike | None = None
                     ) -> "HydroDatabase":
        """Validate a Capytaine-layout dataset and wrap it (see :func:`validate_dataset`)."""
        return cls(validate_dataset(ds, source), _source_name(source))

    @classmethod
    def from_arrays(cls, omega_rad_s, added_mass_kg, radiation_damping_N_s_per_m,
                    excitation_N_per_m, added_mass_inf_kg, mass_kg,
                    hydrostatic_stiffness_N_per_m, radius_m, draught_m, *,
                    rho_kg_m3: float = RHO_SEAWATER_KG_M3, g_m_s2: float = GRAVITY_M_S2,
                    water_depth_m: float = math.inf, froude_krylov_N_per_m=None,
                    diffraction_N_per_m=None, attrs: dict | None = None,
                    source: str = "<in-memory database>") -> "HydroDatabase":
        """Build a database from arrays.

        Parameters
        ----------
        omega_rad_s : array (n,)
            Strictly increasing frequency grid, rad/s.
        added_mass_kg, radiation_damping_N_s_per_m : array (n,)
            A(ω) in kg, B(ω) in N s/m.
        excitation_N_per_m : complex array (n,)
            He(ω) in N per metre of wave amplitude, ``exp(+iωt)`` convention.
        added_mass_inf_kg, mass_kg, hydrostatic_stiffness_N_per_m : float
            A∞ (kg), body mass (kg), heave hydrostatic stiffness S (N/m).
        radius_m, draught_m : float
            Geometry of the body (m).
        rho_kg_m3, g_m_s2, water_depth_m : float, optional
            Water density, gravity, depth (``inf`` for deep water).
        froude_krylov_N_per_m, diffraction_N_per_m : complex array (n,), optional
            The two parts of He, same convention.
        attrs : dict, optional
            Extra metadata attributes.
        """
        ds = build_dataset(omega_rad_s, added_mass_kg, radiation_damping_N_s_per_m,
                           excitation_N_per_m, added_mass_inf_kg, mass_kg,
                           hydrostatic_stiffness_N_per_m, radius_m, draught_m,
                           rho_kg_m3=rho_kg_m3, g_m_s2=g_m_s2, water_depth_m=water_depth_m,
                           froude_krylov_N_per_m=froude_krylov_N_per_m,
                           diffraction_N_per_m=diffraction_N_per_m, attrs=attrs)
        return cls.from_dataset(ds, source)

    # ---- scalar properties -------------------------------------------------------------------

    @property
    def omega_rad_s(self) -> np.ndarray:
        """Frequency grid, rad/s (strictly increasing)."""
        return self._omega.copy()

    @property
    def omega_min(self) -> float:
        """Lowest computed frequency, rad/s."""
        return float(self._omega[0])

    @property
    def omega_max(self) -> float:
        """Highest computed frequency, rad/s."""
        return float(self._omega[-1])

    @property
    def mass_kg(self) -> float:
        """Body mass, kg."""
        return float(self._heave["inertia_matrix"].values)

    @property
    def hydrostatic_stiffness_N_per_m(self) -> float:
        """Heave hydrostatic stiffness S, N/m."""
        return float(self._heave["hydrostatic_stiffness"].values)

    @property
    def added_mass_inf_kg(self) -> float:
        """Infinite-frequency added mass A∞, kg."""
        return float(self._heave["added_mass_inf"].values)

    def _attr(self, name: str, default: float) -> float:
        return _scalar(self._heave, name, default, self.source)

    @property
    def radius_m(self) -> float:
        """Body radius, m (NaN if the file does not say)."""
        return self._attr("radius_m", math.nan)

    @property
    def draught_m(self) -> float:
        """Body draught, m (NaN if the file does not say)."""
        return self._attr("draught_m", math.nan)

    @property
    def waterplane_area_m2(self) -> float:
        """Waterplane area of the body from its heave hydrostatic stiffness, S / (ρ g), m²."""
        return self.hydrostatic_stiffness_N_per_m / (self.rho_kg_m3 * self.g_m_s2)

    @property
    def characteristic_width_m(self) -> float:
        """Width the capture width ratio refers to, m (see :meth:`characteristic_width`)."""
        return self.characteristic_width()[0]

    def characteristic_width(self) -> tuple[float, str]:
        """The width a capture width ratio refers to, m, and where it comes from.

        In order: the database's ``characteristic_width_m`` attribute (``wectune hydro``
        stores one in every database it writes); else the diameter ``2 r`` when the database
        gives a radius ``radius_m``; else the diameter of the circle whose area is the
        body's waterplane area ``S / (ρ g)``, ``2 sqrt(S / (ρ g π))`` (a plain Capytaine
        dataset).

        Returns
        -------
        width_m : float
            Positive and finite.
        source : str
            One sentence saying which rule gave the width.

        Raises
        ------
        DataError
            A stored ``characteristic_width_m`` that is not a positive finite number.
        """
        if "characteristic_width_m" in self._heave.attrs:
            stored = _stored_width(self._heave.attrs, self.source)
            how = self._heave.attrs.get("characteristic_width_source")
            return stored, ("stored in the database" + (f": {how}" if how else ""))
        radius = self.radius_m
        if math.isfinite(radius) and radius > 0:
            return 2.0 * radius, f"2 x radius_m of the database (r = {radius:g} m)"
        area = self.waterplane_area_m2
        return (waterplane_width_m(area),
                f"diameter of the circle of the waterplane area S/(rho g) = {area:.4g} m^2 "
                "(the database stores no width)")

    @property
    def rho_kg_m3(self) -> float:
        """Water density, kg/m³."""
        return self._attr("rho", RHO_SEAWATER_KG_M3)

    @property
    def g_m_s2(self) -> float:
        """Gravity, m/s²."""
        return self._attr("g", GRAVITY_M_S2)

    @property
    def water_depth_m(self) -> float:
        """Water depth, m (``inf`` for deep water)."""
        return self._attr("water_depth", math.inf)

    # ---- interpolation -----------------------------------------------------------------------

    def _prepare(self, omega, what: str) -> np.ndarray:
        w = np.asarray(omega, dtype=float)
        if not np.all(np.isfinite(w)):
            raise ParameterError(f"{what}: omega must be finite, got non-finite value(s)")
        if np.any(w < 0):
            raise ParameterError(f"{what}: omega must be non-negative, got min {w.min():g} rad/s")
        outside = (w < self._omega[0]) | (w > self._omega[-1])
        if np.any(outside):
            warnings.warn(
                f"{what}: {int(np.count_nonzero(outside))} frequency value(s) outside the "
                f"database grid [{self.omega_min:g}, {self.omega_max:g}] rad/s of "
                f"{self.source}; clamped below, A -> A_inf, B -> 0, He -> 0 above",
                OutOfGridWarning, stacklevel=3)
        return w

    @staticmethod
    def _shape(w: np.ndarray, out: np.ndarray):
        return out.reshape(w.shape)[()] if w.ndim == 0 else out.reshape(w.shape)

    def added_mass_kg(self, omega) -> np.ndarray | float:
        """Added mass A(ω) in kg at ``omega`` (rad/s); A∞ above the grid, clamped below."""
        w = self._prepare(omega, "added_mass_kg")
        out = _interp_clamped(w.ravel(), self._omega, self._A, self.added_mass_inf_kg)
        return self._shape(w, out)

    def radiation_damping_N_s_per_m(self, omega) -> np.ndarray | float:
        """Radiation damping B(ω) ≥ 0 in N s/m at ``omega`` (rad/s); 0 above, clamped below."""
        w = self._prepare(omega, "radiation_damping_N_s_per_m")
        out = _interp_clamped(w.ravel(), self._omega, self._B, 0.0)
        return self._shape(w, out)

    def excitation_N_per_m(self, omega) -> np.ndarray | complex:
        """Complex excitation force He(ω) in N/m (``exp(+iωt)`` convention); 0 above the grid."""
        w = self._prepare(omega, "excitation_N_per_m")
        out = _interp_clamped(w.ravel(), self._omega, self._He, 0.0 + 0.0j)
        return self._shape(w, out)

    # ---- derived quantities ------------------------------------------------------------------

    def natural_frequency_rad_s(self) -> float:
        """Heave natural frequency: the root of ω² (m + A(ω)) − S = 0 on the grid, rad/s.

        Raises
        ------
        DataError
            If the root is not inside the database grid.
        """
        m, S = self.mass_kg, self.hydrostatic_stiffness_N_per_m

        def residual(w: float) -> float:
            return w * w * (m + float(np.interp(w, self._omega, self._A))) - S

        lo, hi = self.omega_min, self.omega_max
        if residual(lo) > 0 or residual(hi) < 0:
            raise DataError(f"{self.source}: the natural frequency sqrt(S/(m + A)) lies outside "
                            f"the grid [{lo:g}, {hi:g}] rad/s")
        from scipy.optimize import brentq  # imported here: scipy.optimize is slow to import

        return float(brentq(residual, lo, hi, xtol=1e-12, rtol=1e-12))

    def content_hash(self) -> str:
        """SHA-256 of the numeric content (grid, A, B, He, A∞, S, m), hex string."""
        h = hashlib.sha256()
        for arr in (self._omega, self._A, self._B, self._He.real, self._He.imag,
                    np.array([self.added_mass_inf_kg, self.hydrostatic_stiffness_N_per_m,
                              self.mass_kg])):
            h.update(np.ascontiguousarray(arr, dtype=np.float64).tobytes())
        return h.hexdigest()

    def summary(self) -> dict:
        """Key figures of the database as a plain dict (SI units, names with units)."""
        width, width_source = self.characteristic_width()
        return {
            "source": self.source,
            "natural_frequency_rad_s": self.natural_frequency_rad_s(),
            "hydrostatic_stiffness_N_per_m": self.hydrostatic_stiffness_N_per_m,
            "added_mass_inf_kg": self.added_mass_inf_kg,
            "mass_kg": self.mass_kg,
            "radius_m": self.radius_m,
            "characteristic_width_m": width,
            "characteristic_width_source": width_source,
            "waterplane_area_m2": self.waterplane_area_m2,
            "draught_m": self.draught_m,
            "water_depth_m": self.water_depth_m,
            "deep_water": bool(math.isinf(self.water_depth_m)),
            "rho_kg_m3": self.rho_kg_m3,
            "g_m_s2": self.g_m_s2,
            "omega_min": self.omega_min,
            "omega_max": self.omega_max,
            "n_omega": int(self._omega.size),
            "capytaine_version": self.dataset.attrs.get("capytaine_version"),
            "content_hash": self.content_hash(),
        }

    def save(self, path: str | os.PathLike) -> None:
        """Write the database to netCDF in Capytaine's layout, atomically."""
        save_dataset(self.dataset, path)


# --------------------------------------------------------------------------------------------
# Dataset construction and file I/O
# --------------------------------------------------------------------------------------------

def waterplane_width_m(area_m2: float) -> float:
    """Diameter of the circle of area ``area_m2`` (m²): ``2 sqrt(area / π)``, m."""
    return 2.0 * math.sqrt(area_m2 / math.pi)


def _matrix(value: float, name: str) -> xr.DataArray:
    return xr.DataArray(np.array([[float(value)]]), dims=("influenced_dof", "radiating_dof"),
                        attrs={"units": _UNITS[name]})


def build_dataset(omega_rad_s, added_mass_kg, radiation_damping_N_s_per_m, excitation_N_per_m,
                  added_mass_inf_kg, mass_kg, hydrostatic_stiffness_N_per_m, radius_m,
                  draught_m, *, rho_kg_m3=RHO_SEAWATER_KG_M3, g_m_s2=GRAVITY_M_S2,
                  water_depth_m=math.inf, froude_krylov_N_per_m=None, diffraction_N_per_m=None,
                  attrs: dict | None = None) -> xr.Dataset:
    """Assemble heave arrays (``exp(+iωt)`` convention) into a Capytaine-layout dataset."""
    omega = np.asarray(omega_rad_s, dtype=float)
    n = omega.size

    def freq_matrix(values, name):
        arr = np.asarray(values, dtype=float).reshape(n, 1, 1)
        return xr.DataArray(arr, dims=("omega", "influenced_dof", "radiating_dof"),
                            attrs={"units": _UNITS[name]})

    def force(values, name):
        # to Capytaine's exp(-iωt) convention
        arr = np.conj(np.asarray(values, dtype=complex)).reshape(n, 1, 1)
        return xr.DataArray(arr, dims=("omega", "wave_direction", "influenced_dof"),
                            attrs={"units": _UNITS[name]})

    data = {
        "added_mass": freq_matrix(added_mass_kg, "added_mass"),
        "radiation_damping": freq_matrix(radiation_damping_N_s_per_m, "radiation_damping"),
        "excitation_force": force(excitation_N_per_m, "excitation_force"),
        "added_mass_inf": _matrix(added_mass_inf_kg, "added_mass_inf"),
        "hydrostatic_stiffness": _matrix(hydrostatic_stiffness_N_per_m, "hydrostatic_stiffness"),
        "inertia_matrix": _matrix(mass_kg, "inertia_matrix"),
    }
    if froude_krylov_N_per_m is not None:
        data["Froude_Krylov_force"] = force(froude_krylov_N_per_m, "Froude_Krylov_force")
    if diffraction_N_per_m is not None:
        data["diffraction_force"] = force(diffraction_N_per_m, "diffraction_force")
    ds = xr.Dataset(data, coords={
        "omega": ("omega", omega, {"units": "rad/s"}),
        "period": ("omega", 2 * np.pi / omega, {"units": "s"}),
        "influenced_dof": [DOF], "radiating_dof": [DOF], "wave_direction": ("wave_direction",
                                                                        [0.0], {"units": "rad"}),
        "rho": float(rho_kg_m3), "g": float(g_m_s2), "water_depth": float(water_depth_m),
    })
    # Geometry is metadata: unknown (NaN) values are left out rather than stored as NaN.
    ds.attrs.update({k: float(v) for k, v in (("radius_m", radius_m), ("draught_m", draught_m))
                     if math.isfinite(float(v))})
    ds.attrs["complex_convention"] = "exp(-i omega t) (Capytaine)"
    if attrs:
        ds.attrs.update({k: v for k, v in attrs.items() if v is not None})
    return ds


def save_dataset(ds: xr.Dataset, path: str | os.PathLike) -> None:
    """Write a database dataset to netCDF (Capytaine's layout: complex split re/im), atomically."""
    out = _separate_complex(ds)
    for dim in ("influenced_dof", "radiating_dof"):
        if dim in out.coords:
            out[dim] = out[dim].astype(str)
    encoding = {dim: {"dtype": "U"} for dim in ("influenced_dof", "radiating_dof")
                if dim in out.coords}
    with atomic_path(path) as tmp:
        out.to_netcdf(tmp, engine="netcdf4", encoding=encoding)
        # mkstemp creates 0600 files; a database is meant to be shared.
        os.chmod(tmp, 0o644)


def shipped_database_path() -> Path:
    """Path of the shipped database of the paper's body."""
    return Path(str(resources.files("wectune") / "data" / SHIPPED_DATABASE))


def load_database(path: str | os.PathLike | None = None) -> HydroDatabase:
    """Load and validate a hydrodynamic database.

    Parameters
    ----------
    path : str or path, optional
        A netCDF file in Capytaine's layout; ``None`` loads the shipped database of the paper's
        body (r = 5 m, d = 4 m, m = 3.2e5 kg, deep water).

    Returns
    -------
    HydroDatabase

    Raises
    ------
    DataError
        If the file is missing, not netCDF, or fails validation (see :func:`validate_dataset`).
    """
    target = shipped_database_path() if path is None else Path(path)
    if not target.is_file():
        raise DataError(f"{target}: hydrodynamic database not found")
    try:
        with xr.open_dataset(target, engine="netcdf4") as raw:
            ds = raw.load()
    except (OSError, ValueError, RuntimeError, KeyError) as exc:
        raise DataError(f"{target}: cannot be read as a netCDF database ({exc})") from None
    return HydroDatabase.from_dataset(ds, target)
