"""The waves commands of the CLI."""
import json

from wectune.cli import main


def test_spectrum_json(capsys):
    assert main(["spectrum", "builtin:two-wave", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("Hs_m", "omega_p", "omega_e", "omega_1", "wave_power_W_per_m", "force_omega_e",
                "force_omega_1", "fs_hz", "duration_s", "n_samples", "quality"):
        assert key in out
    assert abs(out["force_omega_e"] - 0.94) <= 0.01


def test_records_json_and_errors(capsys, hebrides_dir):
    assert main(["records", str(hebrides_dir), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["records"]
    assert len(rows) == 48 and all(r["usable"] for r in rows)
    assert main(["spectrum", "/no/such/file.raw"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("wectune: error: /no/such/file.raw") and "Traceback" not in err


def test_spectrum_water_depth_option(capsys):
    assert main(["spectrum", "builtin:S1", "--json"]) == 0
    deep = json.loads(capsys.readouterr().out)
    assert main(["spectrum", "builtin:S1", "--json", "--water-depth", "20"]) == 0
    shallow = json.loads(capsys.readouterr().out)
    assert deep["water_depth_m"] is None and shallow["water_depth_m"] == 20.0
    assert shallow["wave_power_W_per_m"] > deep["wave_power_W_per_m"]
    assert shallow["Hs_m"] == deep["Hs_m"]
    assert main(["spectrum", "builtin:S1", "--water-depth", "0"]) == 2
    err = capsys.readouterr().err
    assert "--water-depth" in err and "Traceback" not in err and err.count("\n") == 1


def test_spectrum_standard_keys_and_variants(capsys):
    """The JSON gives the IEC statistics with ρ, g and the Welch layout; --preserve-variance
    makes Hs the record's 4σ (to 1e-9) and --refine-peak moves ωp off the grid only."""
    import numpy as np

    from wectune.waves import load_record

    assert main(["spectrum", "builtin:S1", "--json"]) == 0
    std = json.loads(capsys.readouterr().out)
    for key in ("Hm0_m", "Te_s", "Tp_s", "Tm01_s", "J_W_per_m", "spectral_width"):
        assert key in std
    assert (std["rho_kg_m3"], std["g_m_s2"]) == (1025.0, 9.81)
    assert std["welch"]["layout"] == "cover" and not std["welch"]["preserve_variance"]
    assert abs(std["Te_s"] - 2 * np.pi / std["omega_e"]) < 1e-9 * std["Te_s"]
    assert main(["spectrum", "builtin:S1", "--json", "--preserve-variance",
                 "--refine-peak"]) == 0
    alt = json.loads(capsys.readouterr().out)
    z = load_record("builtin:S1").elevation_m
    assert abs(alt["Hs_m"] / (4 * z.std()) - 1) < 1e-9
    assert abs(alt["Te_s"] / std["Te_s"] - 1) < 1e-12 and alt["omega_p"] != std["omega_p"]
    d_omega = 2 * np.pi * 1.28 / 512
    assert abs(alt["omega_p"] - std["omega_p"]) <= 0.5 * d_omega + 1e-12


def test_spectrum_help_states_the_conventions(capsys):
    assert main(["spectrum", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    for words in ("one-sided", "rad/s", "1025", "9.81", "IEC TS 62600-101", "Hz"):
        assert words in text, words
