"""CLI command of the simulation area: ``wectune simulate`` (one case of the pipeline)."""
from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from wectune.cli._common import (ESTIMATOR_HELP, MEAN_AFTER_HELP, PARAM_HELP, RECORD_HELP,
                                 check_output_file, check_positive, fail, print_json)

#: Keys printed first in the JSON output (then every other metric).
_JSON_KEYS = ("cwr", "energy_absorbed_J", "mean_power_W", "wave_power_W_per_m", "p2a",
              "max_force_N", "max_excursion_m", "reactive_ratio", "status", "elapsed_s")


def _observer(spec, sensor_noise: str | None, seed: int):
    """The observer of ``--force-source observed`` (None for known)."""
    from wectune.errors import ParameterError

    if not spec.observed:
        if sensor_noise is not None:
            raise ParameterError("--sensor-noise needs --force-source observed")
        return None
    from wectune.observer import ObserverConfig

    x_std, v_std = 0.0, 0.0
    if sensor_noise is not None:
        parts = sensor_noise.split(",")
        try:
            x_std, v_std = (float(p) for p in parts)
        except ValueError:
            raise ParameterError(f"--sensor-noise must be 'x_m,v_m_s' (two numbers), got "
                                 f"{sensor_noise!r}") from None
    try:
        return ObserverConfig(x_noise_std_m=x_std, v_noise_std_m=v_std, seed=seed)
    except ParameterError as exc:
        raise ParameterError(f"--sensor-noise/--seed: {exc}") from None


def case_payload(ds, spec) -> dict:
    """The JSON of one case of a per-record dataset (estimator × controller × constraint of
    size one): every metric, the estimate statistics, the record's statistics."""
    from wectune.pipeline.schema import RECORD_VARS, SEA_STATE_STATS, run_metrics

    one = ds.isel(estimator=0, controller=0, constraint=0)
    metrics = {name: one[name].item() for name in run_metrics() if name in one}
    payload = {k: metrics.get(k) for k in _JSON_KEYS if k in metrics}
    payload["wave_power_W_per_m"] = one["wave_power_W_per_m"].item()
    payload["status"] = str(one["status"].item())
    payload.update({
        "estimator": spec.label,
        "controller": str(one["controller"].item()),
        "fmax_N": None if one["fmax_N"].isnull().item() else one["fmax_N"].item(),
        "omega_hat_mean_rad_s": one["omega_hat_mean"].item(),
        "omega_hat_p05_rad_s": one["omega_hat_p05"].item(),
        "omega_hat_p95_rad_s": one["omega_hat_p95"].item(),
        "estimator_n_clamped": int(one["n_clamped_estimate"].item()),
        "mean_after_s": one["record_mean_after_s"].item(),
        "force_source": spec.information,
    })
    if spec.is_constant:
        payload["omega_const_rad_s"] = one["omega_hat_mean"].item()
    for k, v in metrics.items():
        if k not in payload:
            # counts are stored as floats (NaN when a run has none): whole numbers here
            payload[k] = int(v) if k.startswith("n_") and v == v else v
    payload["sea_state"] = {k: one[k].item() for k in SEA_STATE_STATS}
    payload["record"] = {k.removeprefix("record_"): one[k].item() for k in RECORD_VARS
                         if k in one and k != "record_quality"}
    return payload


def _simulate(
    record: str = typer.Argument(..., help=RECORD_HELP),
    estimator: str = typer.Option(..., "--estimator", "--method", help=ESTIMATOR_HELP),
    controller: str = typer.Option(..., "--controller", help="PTO law: passive, reactive (the paper's), passive-opt, reactive-opt (power-optimal "
         "within the force and stroke limits; :amplitude_scale=S designs for S x the "
         "estimated amplitude), reactive-total, reactive-soft (the paper's gains, total force "
         "clipped or tanh-limited); any case."),
    param: Optional[List[str]] = typer.Option(None, "--param", help=PARAM_HELP),
    fmax: str = typer.Option("5e5", "--fmax",
                             help="PTO force limit, N (each term for reactive), or 'none'."),
    dt: float = typer.Option(0.1, "--dt", help="Largest simulation step, s."),
    mean_after_s: float = typer.Option(60.0, "--mean-after-s", "--transient-s",
                                       help=MEAN_AFTER_HELP),
    water_depth: Optional[float] = typer.Option(
        None, "--water-depth", help="Water depth for the wave power (and the CWR), m "
                                    "(default: deep water)."),
    force_source: str = typer.Option(
        "known", "--force-source", help="known: the estimator sees the excitation force of "
        "the whole record (the reference study); observed: a Kalman observer estimates it "
        "causally from the measured heave motion and the PTO force, in a closed loop."),
    sensor_noise: Optional[str] = typer.Option(
        None, "--sensor-noise", help="Observed: standard deviations of the measured position "
                                     "and velocity, 'x_m,v_m_s' (default 0,0)."),
    seed: int = typer.Option(0, "--seed", help="Observed: seed of the sensor noise."),
    hydro: Optional[Path] = typer.Option(None, "--hydro",
                                         help="Database netCDF (default: the shipped one)."),
    json_out: bool = typer.Option(False, "--json", help="Print the metrics as JSON."),
    timeseries: Optional[Path] = typer.Option(None, "--timeseries",
                                              help="Write the time series to this netCDF."),
) -> None:
    """Simulate the body under a PTO tuned to an estimated (or constant) wave frequency.

    Runs one case of the per-record pipeline, exactly as a study or a sweep runs it: the
    same record and case give the same numbers. CWR = mean absorbed power / (width ×
    wave power), with the database's characteristic width (the output says which); the
    wave power uses deep water unless --water-depth is given.
    """
    from wectune.pipeline import (CaseSet, load_context, parse_controller, parse_estimator,
                                  parse_fmax, parse_param, run_record)

    params = dict(parse_param(p) for p in (param or []))
    spec = parse_estimator(estimator, params, information=force_source,
                           where="--estimator/--force-source")
    ctrl = parse_controller(controller)
    fmax_N = parse_fmax(fmax)
    check_positive("--dt", dt)
    check_output_file("--timeseries", timeseries)
    check_positive("--water-depth", water_depth)
    observer = _observer(spec, sensor_noise, seed)
    cases = CaseSet.single(spec, ctrl, fmax_N, dt_s=dt, mean_after_s=mean_after_s,
                           water_depth_m=water_depth, observer=observer)
    from wectune.waves import load_record

    rec = load_record(record)
    ctx = load_context(hydro)
    result = run_record(rec, cases, ctx, timeseries=timeseries is not None)
    payload = case_payload(result.dataset, spec)
    payload["record_argument"] = record
    payload["characteristic_width_m"] = ctx.characteristic_width_m
    payload["characteristic_width_source"] = ctx.characteristic_width_source
    if timeseries is not None:
        from wectune.io import write_netcdf_atomic

        ts = (result.series or {}).get(spec.name)
        if ts is None:
            fail(f"{record}: no time series: {payload['status']}")
        ts.attrs.update({"record": record, "estimator": spec.label, "controller": ctrl,
                         "fmax_N": "none" if fmax_N is None else fmax_N,
                         "status": payload["status"], "force_source": spec.information})
        if not spec.observed:
            ts.attrs["excitation_force_seen_by_the_estimator"] = (
                "the true force of the whole record (excitation_force_N), as in the reference "
                "study")
        write_netcdf_atomic(ts, timeseries)
    if json_out:
        print_json(payload)
        return
    m = payload
    lines = [
        f"record      {record}  ({rec.duration_s:.0f} s)",
        f"estimator   {spec.label}   controller {ctrl}   fmax "
        f"{'none' if fmax_N is None else f'{fmax_N:g} N'}",
        f"status      {m['status']}",
        f"CWR         {m['cwr']:.4f}   (width {ctx.characteristic_width_m:.4g} m: "
        f"{ctx.characteristic_width_source})",
        f"mean power  {m['mean_power_W'] / 1e3:.2f} kW   (wave power "
        f"{m['wave_power_W_per_m'] / 1e3:.2f} kW/m)",
        f"P2A         {m['p2a']:.2f}   max force {m['max_force_N'] / 1e3:.1f} kN   "
        f"max excursion {m['max_excursion_m']:.2f} m",
        f"reactive    {m['reactive_ratio']:.3f} (net/absorbed)",
        f"mean ω̂      {m['omega_hat_mean_rad_s']:.4f} rad/s (after {m['mean_after_s']:g} s)",
        f"elapsed     {m['elapsed_s'] * 1e3:.1f} ms",
    ]
    typer.echo("\n".join(lines))


def register(app: typer.Typer) -> None:
    """Add ``wectune simulate`` to the app."""
    app.command("simulate")(_simulate)
