"""The per-record dataset: every variable, its dimensions and its units, in one table.

:func:`wectune.pipeline.run_record` makes one such dataset per record; ``results.nc`` (the
study) and the sweep store hold the same variables stacked along ``sea_state``. The units of
each variable come from here (the simulator's own quantities from
:data:`wectune.sim.METRICS`), never from its name.

Per record:

- over ``estimator`` × ``controller`` × ``constraint``: the simulator's metrics
  (:data:`wectune.sim.METRICS`), the capture width ratio ``cwr`` and the run ``status``;
- over ``estimator``: statistics of the estimated frequency after ``mean_after_s``
  (:data:`ESTIMATE_STATS`) and ``n_clamped_estimate``;
- scalars: the record's statistics (:data:`SEA_STATE_STATS`);
- over ``omega``: the wave and force spectra on :data:`SPECTRUM_OMEGA_RAD_S`;
- the record's identity and provenance (:data:`RECORD_VARS`): ``record_key`` (content hash),
  ``record_source``, ``record_label``, ``record_status`` ...
"""
from __future__ import annotations

import numpy as np

#: Capture width ratio: formed by the pipeline, not the simulator.
CWR = ("1", "capture width ratio: mean absorbed power / (characteristic width x wave power)")

#: Per-sea-state statistics carried by every record's dataset (name -> units, description).
SEA_STATE_STATS = {
    "Hs_m": ("m", "significant wave height Hs = Hm0 = 4 sqrt(m0) (IEC TS 62600-101)"),
    "Hm0_m": ("m", "spectral significant wave height 4 sqrt(m0) (IEC TS 62600-101)"),
    "Te_s": ("s", "energy period m-1/m0 (IEC TS 62600-101)"),
    "Tp_s": ("s", "peak period 1/fp of the largest spectral bin"),
    "Tm01_s": ("s", "mean period m0/m1"),
    "spectral_width": ("1", "spectral width sqrt(m0 m-2 / m-1^2 - 1)"),
    "omega_p": ("rad/s", "peak frequency of the wave spectrum"),
    "omega_e": ("rad/s", "energy frequency m0/m-1 of the wave spectrum"),
    "omega_1": ("rad/s", "mean centroid frequency m1/m0 of the wave spectrum"),
    "force_omega_e": ("rad/s", "energy frequency of the excitation force spectrum"),
    "force_omega_1": ("rad/s", "mean centroid frequency of the excitation force spectrum"),
    "wave_power_W_per_m": ("W/m", "wave power per metre of crest"),
}

#: Statistics of the estimated frequency (over estimator), rad/s.
ESTIMATE_STATS = {
    "omega_hat_mean": ("rad/s", "mean of the estimated frequency after mean_after_s"),
    "omega_hat_p05": ("rad/s", "5th percentile of the estimated frequency after mean_after_s"),
    "omega_hat_p95": ("rad/s", "95th percentile of the estimated frequency after "
                               "mean_after_s"),
}
N_CLAMPED_ESTIMATE = ("1", "estimate samples clamped to the physical band")

#: Common frequency grid of the spectra stored with each record, rad/s.
SPECTRUM_OMEGA_RAD_S = np.round(np.arange(0.01, 4.0 + 1e-9, 0.01), 6)

#: The record's identity and provenance, one value per record (name -> units, description).
RECORD_VARS = {
    "record_key": ("", "content hash of the record (sha256 of its elevation and rate)"),
    "record_status": ("", "'ok' or 'failed'"),
    "record_reason": ("", "why the record failed ('' when ok)"),
    "record_source": ("", "where the record came from (file, block, builtin)"),
    "record_label": ("", "short label of the record"),
    "record_station": ("", "buoy station"),
    "record_start_time": ("", "UTC start of the record (ISO 8601; '' when unknown)"),
    "record_quality": ("", "quality-control log (JSON)"),
    "record_fs_hz": ("Hz", "sampling rate"),
    "record_n_samples": ("1", "samples"),
    "record_duration_s": ("s", "duration"),
    "record_mean_after_s": ("s", "estimates before this time left out of their statistics"),
}

#: The constrained optimum each case is compared with (controller × constraint × bound_set):
#: name -> (units, description, variable of :func:`wectune.bound.constrained_optimum`).
BOUND_VARS = {
    "bound_mean_power_W": ("W", "mean absorbed power of the constrained optimum",
                           "mean_power_W"),
    "bound_fmax_N": ("N", "force limit of the optimum (passive: Fmax; reactive: 2 Fmax; NaN: "
                          "none)", "fmax_N"),
    "bound_xmax_m": ("m", "stroke limit of the optimum (NaN: none)", "xmax_m"),
    "bound_max_force_N": ("N", "largest |PTO force| of the optimum", "max_force_N"),
    "bound_max_excursion_m": ("m", "largest |heave position| of the optimum",
                              "max_excursion_m"),
    "bound_duality_gap_rel": ("1", "relative duality gap of the solve", "duality_gap_rel"),
    "bound_max_violation_rel": ("1", "worst violation of the limits between collocation "
                                     "points, fraction of the limit", "max_violation_rel"),
    "bound_unconstrained_power_W": ("W", "unconstrained optimum sum |Fe|^2/(8B) on the band",
                                    "unconstrained_power_W"),
    "bound_band_lo_rad_s": ("rad/s", "lowest frequency of the optimal force",
                            "band_lo_rad_s"),
    "bound_band_hi_rad_s": ("rad/s", "highest frequency of the optimal force",
                            "band_hi_rad_s"),
    "bound_n_frequencies": ("1", "frequencies of the optimal force", "n_frequencies"),
    "bound_solve_s": ("s", "wall-clock time of the solve (varies from run to run)", "solve_s"),
    "bound_status": ("", "solver status ('optimal' or why there is no number)", "status"),
}

#: Metrics whose values vary from run to run (wall-clock timings): comparisons of results
#: (determinism, resumed sweeps, identical drivers) leave them out.
TIMING_METRICS = ("elapsed_s", "model_setup_s", "bound_solve_s")
#: Variables that are NaN by definition in a run that went well (the observer's figures of a
#: run with the known force).
NAN_WHEN_OK = {"diverged_at_s", "observer_goodness_of_fit", "observer_rms_error_N"}
#: Metrics the summaries and the tables show first.
KEY_METRICS = ("cwr", "energy_absorbed_J", "mean_power_W", "p2a", "max_force_N",
               "max_excursion_m", "reactive_ratio")


#: Metrics of an observed run (NaN for the known-force runs).
OBSERVER_METRICS = {
    "observer_goodness_of_fit": ("1", "observer: 1 - ||fe_hat - fe|| / ||fe - mean(fe)|| after "
                                      "its transient"),
    "observer_rms_error_N": ("N", "observer: RMS error of the estimated excitation force"),
}


def run_metrics() -> dict[str, tuple[str, str]]:
    """Every metric of a run (estimator × controller × constraint): name -> (units, text)."""
    from wectune.sim import METRICS

    return {"cwr": CWR, **METRICS, **OBSERVER_METRICS}


def variable_units() -> dict[str, str]:
    """Units of every numeric variable of the per-record dataset (``"1"``: dimensionless)."""
    table = {name: u for name, (u, _) in run_metrics().items()}
    table.update({name: u for name, (u, _) in SEA_STATE_STATS.items()})
    table.update({name: u for name, (u, _) in ESTIMATE_STATS.items()})
    table["n_clamped_estimate"] = N_CLAMPED_ESTIMATE[0]
    table.update({name: u for name, (u, _, _) in BOUND_VARS.items() if u})
    table.update({"bound_cwr": "1", "fraction_of_bound": "1"})
    table.update({name: u for name, (u, _) in RECORD_VARS.items() if u})
    return table


def stack_records(datasets: list, labels: list[str], attrs: dict | None = None):
    """Per-record datasets stacked along ``record`` (the layout of results.nc and of a sweep
    group read with :meth:`SweepGroup.to_dataset`).

    Parameters
    ----------
    datasets : list of xr.Dataset
        Per-record datasets (:func:`wectune.pipeline.run_record`), same case set.
    labels : list of str
        The ``record`` coordinate (unique).
    attrs : dict, optional
        Attributes of the result (provenance).
    """
    import xarray as xr

    if len(set(labels)) != len(labels):
        raise ValueError(f"record labels are not unique: {labels}")
    parts = [ds.drop_attrs(deep=False).expand_dims(record=[label])
             for ds, label in zip(datasets, labels)]
    out = xr.concat(parts, dim="record", join="outer", combine_attrs="drop_conflicts",
                    data_vars="all", coords="minimal", compat="override")
    out["record"].attrs["long_name"] = "record label"
    if attrs:
        out.attrs.update(attrs)
    return out


def make_unique(labels: list[str]) -> list[str]:
    """The labels in order, repeats made unique by a numeric suffix (``S1``, ``S1~2``, ...)."""
    out, seen = [], {}
    for label in labels:
        if label in seen:
            seen[label] += 1
            label = f"{label}~{seen[label]}"
        else:
            seen[label] = 1
        out.append(label)
    return out
