"""``wectune simulate``: options, JSON keys, errors."""
from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest
import xarray as xr

import wectune.waves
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


@pytest.fixture
def regular_record(monkeypatch):
    """The sea-record stage replaced by a regular wave (H = 2 m, T = 8 s) at 1.28 Hz.

    Keeps these tests on the CLI layer: options, the ω̂ the PTO is tuned to, JSON, files.
    """
    fs = 1.28
    omega = 2 * np.pi / 8
    t = np.arange(int(600 * fs)) / fs
    rec = SimpleNamespace(elevation_m=np.cos(omega * t), fs_hz=fs, dt_s=1 / fs,
                          duration_s=t.size / fs, source="regular:H=2,T=8")

    def excitation_force(rec_, db, dt_s=None):
        he = complex(db.excitation_N_per_m(omega))
        return xr.DataArray(np.real(he * np.exp(1j * omega * t)), coords={"time": t},
                            dims="time", attrs={"units": "N"})

    stats = {"Hs_m": 2.0, "omega_p": omega, "omega_e": omega, "omega_1": omega,
             "wave_power_W_per_m": 1025 * 9.81**2 * 8 * 1.0 / (32 * np.pi)}
    monkeypatch.setattr(wectune.waves, "load_record", lambda spec: rec, raising=False)
    monkeypatch.setattr(wectune.waves, "excitation_force", excitation_force, raising=False)
    monkeypatch.setattr(wectune.waves, "sea_state_statistics", lambda r, db=None: stats,
                        raising=False)
    return stats


def test_json_output_and_timeseries(regular_record, tmp_path, capsys):
    out = tmp_path / "ts.nc"
    code = main(["simulate", "regular:H=2,T=8", "--estimator", "const:0.7854",
                 "--controller", "reactive", "--fmax", "none", "--json",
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
    # so only a bound here; the 1 % check is in test_theory).
    assert payload["cwr"] > 0 and payload["mean_power_W"] > 0
    assert payload["cwr"] == pytest.approx(
        payload["mean_power_W"] / (10.0 * regular_record["wave_power_W_per_m"]), rel=1e-12)
    with xr.open_dataset(out) as ds:
        assert ds["position_m"].attrs["units"] == "m"
        assert ds.attrs["estimator"] == "const:0.7854"


def test_default_fmax_is_500_kN(regular_record, capsys):
    code = main(["simulate", "regular:H=2,T=8", "--estimator", "const:wp",
                 "--controller", "passive", "--json"])
    payload = json.loads(capsys.readouterr().out)
    assert code == 0
    assert payload["fmax_N"] == 5e5
    assert payload["estimator"] == "const:wp"
    assert payload["omega_const_rad_s"] == pytest.approx(2 * np.pi / 8)
    assert payload["max_force_N"] <= 5e5 * (1 + 1e-9)


def test_tracking_estimator_runs_on_the_force(regular_record, capsys):
    code = main(["simulate", "regular:H=2,T=8", "--estimator", "ekf",
                 "--controller", "passive", "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    payload = json.loads(captured.out)
    assert payload["estimator"] == "ekf" and payload["status"] == "ok"
    # On a regular wave the EKF settles on its frequency (mean within 5 %, start-up included).
    assert payload["omega_hat_mean_rad_s"] == pytest.approx(2 * np.pi / 8, rel=0.05)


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
