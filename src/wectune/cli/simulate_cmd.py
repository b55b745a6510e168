"""CLI command of the simulation area: ``wectune simulate``."""
from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Optional

import numpy as np
import typer

from wectune.cli._common import fail, print_json

#: Estimators that run on the excitation force (the others are ``const:...``).
TRACKING_ESTIMATORS = ("ekf", "fll", "hht")

#: Keys printed first in the JSON output (then every other metric).
_JSON_KEYS = ("cwr", "energy_absorbed_J", "mean_power_W", "wave_power_W_per_m", "p2a",
              "max_force_N", "max_excursion_m", "reactive_ratio", "status", "elapsed_s")


def parse_fmax(text: str) -> float | None:
    """``--fmax`` value: a positive force in N, or ``none`` for no saturation."""
    if text.strip().lower() in ("none", "inf", "off"):
        return None
    try:
        value = float(text)
    except ValueError:
        fail(f"--fmax must be a force in N or 'none', got {text!r}")
    if not (math.isfinite(value) and value > 0):
        fail(f"--fmax must be positive and finite (or 'none'), got {text!r}")
    return value


def parse_estimator(text: str) -> tuple[str, str | None]:
    """``--estimator`` value: ``ekf``/``fll``/``hht`` or ``const:wp|we|w1|<rad/s>``."""
    name = text.strip().lower()
    if name in TRACKING_ESTIMATORS:
        return name, None
    if name.startswith("const:") and len(name) > len("const:"):
        return "const", name[len("const:"):]
    fail(f"--estimator must be one of {', '.join(TRACKING_ESTIMATORS)}, const:wp, const:we, "
         f"const:w1 or const:<rad/s>, got {text!r}")
    raise AssertionError  # fail() exits


def omega_estimate(kind: str, const: str | None, fe, rec, stats: dict):
    """The frequency series (or constant) the PTO is tuned to, and the estimator's summary."""
    from wectune.control import constant_tuning_frequency

    if kind == "const":
        value = constant_tuning_frequency(const, stats)
        return value, {"estimator": f"const:{const}", "omega_const_rad_s": value}
    from wectune.estimators import make_estimator

    out = make_estimator(kind).estimate(np.asarray(fe.values, dtype=float), rec.dt_s)
    omega = np.asarray(out["omega_rad_s"].values, dtype=float)
    info = {"estimator": kind, "omega_hat_mean_rad_s": float(np.nanmean(omega)),
            "estimator_n_clamped": int(out.attrs.get("n_clamped", 0))}
    return omega, info


def _simulate(
    record: str = typer.Argument(..., help="Record: a file path, builtin:S1..S6, "
                                 "builtin:two-wave, regular:H=2,T=8."),
    estimator: str = typer.Option(..., "--estimator",
                                  help="ekf, fll, hht, const:wp, const:we, const:w1 or "
                                       "const:<rad/s>."),
    controller: str = typer.Option(..., "--controller", help="passive or reactive."),
    fmax: str = typer.Option("5e5", "--fmax",
                             help="PTO force limit, N (each term for reactive), or 'none'."),
    dt: float = typer.Option(0.1, "--dt", help="Largest simulation step, s."),
    hydro: Optional[Path] = typer.Option(None, "--hydro",
                                         help="Database netCDF (default: the shipped one)."),
    json_out: bool = typer.Option(False, "--json", help="Print the metrics as JSON."),
    timeseries: Optional[Path] = typer.Option(None, "--timeseries",
                                              help="Write the time series to this netCDF."),
) -> None:
    """Simulate the body under a PTO tuned to an estimated (or constant) wave frequency."""
    from wectune.control import CONTROLLERS
    from wectune.hydro import OutOfGridWarning, load_database
    from wectune.io import write_netcdf_atomic
    from wectune.sim import simulate

    if controller not in CONTROLLERS:
        fail(f"--controller must be one of {', '.join(CONTROLLERS)}, got {controller!r}")
    if not (math.isfinite(dt) and dt > 0):
        fail(f"--dt must be positive, got {dt!r}")
    fmax_N = parse_fmax(fmax)
    kind, const = parse_estimator(estimator)
    from wectune.waves import excitation_force, load_record, sea_state_statistics

    db = load_database(hydro)
    rec = load_record(record)
    with warnings.catch_warnings():
        # A record's FFT grid runs from 0 to Nyquist, past the database grid by construction;
        # the database's documented out-of-grid rule is intended there.
        warnings.filterwarnings("ignore", category=OutOfGridWarning)
        stats = sea_state_statistics(rec, db)
        fe = excitation_force(rec, db)
    omega_hat, est_info = omega_estimate(kind, const, fe, rec, stats)
    res = simulate(fe, db, controller, omega_hat=omega_hat, fmax_N=fmax_N, dt_s=dt,
                   wave_power_W_per_m=stats["wave_power_W_per_m"],
                   timeseries=timeseries is not None)
    m = res.metrics
    payload = {k: m[k] for k in _JSON_KEYS}
    payload.update({"record": record, "source": rec.source, **est_info})
    payload.update({k: v for k, v in m.items() if k not in payload})
    payload["sea_state"] = {k: stats[k] for k in ("Hs_m", "omega_p", "omega_e", "omega_1")
                            if k in stats}

    if timeseries is not None:
        ds = res.timeseries
        ds.attrs.update({"record": record, "estimator": est_info["estimator"],
                         "controller": controller,
                         "fmax_N": "none" if fmax_N is None else fmax_N,
                         "status": m["status"]})
        write_netcdf_atomic(ds, timeseries)
    if json_out:
        print_json(payload)
        return
    lines = [
        f"record      {record}  ({rec.duration_s:.0f} s)",
        f"estimator   {est_info['estimator']}   controller {controller}   fmax "
        f"{'none' if fmax_N is None else f'{fmax_N:g} N'}",
        f"status      {m['status']}",
        f"CWR         {m['cwr']:.4f}",
        f"mean power  {m['mean_power_W'] / 1e3:.2f} kW   (wave power "
        f"{m['wave_power_W_per_m'] / 1e3:.2f} kW/m)",
        f"P2A         {m['p2a']:.2f}   max force {m['max_force_N'] / 1e3:.1f} kN   "
        f"max excursion {m['max_excursion_m']:.2f} m",
        f"reactive    {m['reactive_ratio']:.3f} (net/absorbed)",
        f"elapsed     {m['elapsed_s'] * 1e3:.1f} ms",
    ]
    typer.echo("\n".join(lines))


def register(app: typer.Typer) -> None:
    """Add ``wectune simulate`` to the app."""
    app.command("simulate")(_simulate)
