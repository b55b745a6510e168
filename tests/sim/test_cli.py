"""``wectune simulate``: options, JSON keys, errors."""
from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from wectune.cli import main

REQUIRED_KEYS = ("cwr", "energy_absorbed_J", "mean_power_W", "wave_power_W_per_m", "p2a",
                 "max_force_N", "max_excursion_m", "reactive_ratio", "status", "elapsed_s")


@pytest.mark.parametrize("args,match", [
    (["--estimator", "const:wp", "--controller", "passive", "--fmax", "lots"], "--fmax"),
    (["--estimator", "const:wp", "--controller", "passive", "--fmax", "-5"], "--fmax"),
    (["--estimator", "kalman", "--controller", "passive"], "--estimator"),
    (["--estimator", "const:wp", "--controller", "latching"], "--controller"),
    (["--estimator", "const:wp", "--controller", "passive", "--dt", "0"], "--dt"),
])
def test_bad_options_exit_2_with_one_line(capsys, args, match):
    code = main(["simulate", "regular:H=2,T=8", *args])
    err = capsys.readouterr().err
    assert code == 2
    assert match in err and err.count("\n") == 1 and "Traceback" not in err


REGULAR = "regular:H=2,T=8,duration=600"


def test_json_output_and_timeseries(tmp_path, capsys):
    out = tmp_path / "ts.nc"
    code = main(["simulate", REGULAR, "--estimator", "const:0.7854",
                 "--controller", "Reactive", "--fmax", "none", "--json",
                 "--timeseries", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    payload = json.loads(captured.out)
    for key in REQUIRED_KEYS:
        assert key in payload, key
    assert payload["status"] == "ok"
    assert payload["fmax_N"] is None and payload["controller"] == "reactive"
    # elapsed_s is the simulation alone (no compilation, no loading); the bound is loose
    # because the machine is shared — speed itself is measured in benchmarks/.
    assert 0 < payload["elapsed_s"] < 3.0
    # Reactive control at the wave frequency: P̄ → |Fe|²/(8B) (transient from rest included,
    # so only a bound here; the 1 % check is in test_theory). CWR is the pipeline's:
    # mean power over the body's width (2 r = 10 m) times the record's wave power.
    assert payload["cwr"] > 0 and payload["mean_power_W"] > 0
    assert payload["cwr"] == pytest.approx(
        payload["mean_power_W"] / (10.0 * payload["wave_power_W_per_m"]), rel=1e-12)
    with xr.open_dataset(out) as ds:
        assert ds["position_m"].attrs["units"] == "m"
        assert ds["velocity_m_s"].attrs["units"] == "m/s"
        assert ds.attrs["estimator"] == "const:0.7854"
        assert ds.attrs["controller"] == "reactive"


def test_default_fmax_is_500_kN(capsys):
    code = main(["simulate", REGULAR, "--estimator", "const:wp", "--controller", "passive",
                 "--json"])
    payload = json.loads(capsys.readouterr().out)
    assert code == 0
    assert payload["fmax_N"] == 5e5
    assert payload["estimator"] == "const:omega_p"
    assert payload["omega_const_rad_s"] == pytest.approx(2 * np.pi / 8, rel=0.01)
    assert payload["max_force_N"] <= 5e5 * (1 + 1e-9)


def test_tracking_estimator_runs_on_the_force(capsys):
    code = main(["simulate", REGULAR, "--estimator", "EKF", "--controller", "passive",
                 "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    payload = json.loads(captured.out)
    assert payload["estimator"] == "ekf" and payload["status"] == "ok"
    # On a regular wave the EKF settles on its frequency (mean after 60 s within 5 %).
    assert payload["omega_hat_mean_rad_s"] == pytest.approx(2 * np.pi / 8, rel=0.05)
    assert payload["mean_after_s"] == 60.0


def test_estimator_parameters_reach_the_estimator(capsys):
    base = ["simulate", REGULAR, "--estimator", "fll", "--controller", "passive", "--json"]
    assert main(base) == 0
    default = json.loads(capsys.readouterr().out)
    assert main(base + ["--param", "gamma=0.05"]) == 0
    slow = json.loads(capsys.readouterr().out)
    assert slow["omega_hat_mean_rad_s"] != default["omega_hat_mean_rad_s"]
    assert main(base + ["--param", "no_such=1"]) == 2
    err = capsys.readouterr().err
    assert "no_such" in err and err.count("\n") == 1


def test_end_to_end_on_a_builtin_regular_wave(capsys):
    """Through the real sea-record stage: regular wave H = 2 m, T = 8 s, RC at ωp."""
    code = main(["simulate", "regular:H=2,T=8", "--estimator", "const:wp",
                 "--controller", "reactive", "--fmax", "none", "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    p = json.loads(captured.out)
    assert p["status"] == "ok" and p["n_clamped"] == 0
    assert p["omega_const_rad_s"] == pytest.approx(2 * np.pi / 8, rel=0.01)
    assert p["cwr"] == pytest.approx(p["mean_power_W"] / (10.0 * p["wave_power_W_per_m"]),
                                     rel=1e-9)
    # Elapsed is the simulation alone (model set-up reported apart); loose bound, see above.
    assert 0 < p["elapsed_s"] < 3.0 and "model_setup_s" in p
