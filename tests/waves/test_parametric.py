"""Parametric and spectrum-file seas as record specs (``jonswap:``, ``pm:``, ``spectrum:``)."""
from __future__ import annotations

import numpy as np
import pytest

from wectune.cli import main
from wectune.errors import DataError, ParameterError
from wectune.waves import jonswap_density, load_record, pierson_moskowitz_density
from wectune.waves.spectra import DEFAULT_WELCH, segment_starts, sea_state_statistics


def _welch_hm0_sigma(density, n, fs_hz):
    """Standard deviation of Hm0/(4σ) of the default Welch estimate on a record of n samples
    of a sea with the given spectrum (relative): how far the Welch level may wander from the
    record's own variance.

    The Welch m0 is Σᵢ wᵢ zᵢ² with wᵢ = (1/K) Σₛ h²(i − aₛ)/Σh² (Parseval per segment, Hann
    window h, segments aₛ of the default layout), the variance Σᵢ uᵢ zᵢ² with uᵢ = 1/n; with
    fixed bin amplitudes the variance does not depend on the phases, the difference does.
    For Gaussian elevations Var(Σ (wᵢ − uᵢ) zᵢ²) = 2 (w − u)ᵀ P (w − u) m0², P = ρ(i − j)²
    with ρ the autocorrelation of the spectrum; Hm0 ∝ √m0 halves the relative deviation.
    It shrinks as the record grows (the end segments, which the Hann windows weight less,
    are a smaller part of it).
    """
    nperseg = DEFAULT_WELCH.segment_length(fs_hz, n)
    starts = segment_starts(n, nperseg, nperseg // 2, "cover")
    h2 = (0.5 - 0.5 * np.cos(2 * np.pi * np.arange(nperseg) / nperseg)) ** 2
    w = np.zeros(n)
    for a in starts:
        w[a:a + nperseg] += h2 / h2.sum()
    w = w / starts.size - 1.0 / n
    d_omega = 2 * np.pi * fs_hz / n
    omega = np.arange(1, n // 2) * d_omega
    s = density(omega)
    lags = np.arange(n) / fs_hz
    rho = (np.cos(np.outer(lags, omega)) @ (s * d_omega)) / np.sum(s * d_omega)
    lag = np.abs(np.arange(n)[:, None] - np.arange(n)[None, :])
    return 0.5 * np.sqrt(2.0 * w @ (rho[lag] ** 2) @ w)


CASES = [("jonswap:Hs=2,Tp=8", lambda w: jonswap_density(w, 2.0, 2 * np.pi / 8, 3.3), 2.0, 1800),
         ("jonswap:Hs=1.5,Tp=11,gamma=1,seed=4,duration=3600",
          lambda w: jonswap_density(w, 1.5, 2 * np.pi / 11, 1.0), 1.5, 3600),
         ("pm:Hs=3,Tp=9,seed=2", lambda w: pierson_moskowitz_density(w, 3.0, 2 * np.pi / 9),
          3.0, 1800)]


@pytest.mark.parametrize("spec, density, hs, duration", CASES)
def test_realised_hm0_matches_the_requested_hs(spec, density, hs, duration):
    """Two checks. (1) The record's own variance is Σ S(ωₖ)Δω over its Fourier bins (fixed
    amplitudes), so 4σ is Hs less the part of the spectrum above the Nyquist frequency
    (1.25 (ωp/ωN)⁴ of m0 for a PM tail: 0.2 % at Tp = 8 s) and the rounding to 0.1 mm:
    within 0.2 %. (2) The Welch Hm0 (the statistics) differs from 4σ by the Hann weighting
    of the samples, which depends on the phases: within 4 of its standard deviations for
    that spectrum and that record length (:func:`_welch_hm0_sigma`)."""
    rec = load_record(spec)
    assert rec.n_samples == round(duration * 1.28) and rec.fs_hz == 1.28
    assert rec.source == spec
    std4 = 4 * rec.elevation_m.std()
    assert std4 == pytest.approx(hs, rel=0.002)
    sigma = _welch_hm0_sigma(density, rec.n_samples, rec.fs_hz)
    assert sigma > 0
    hm0 = sea_state_statistics(rec)["Hm0_m"]
    assert abs(hm0 / std4 - 1) <= 4 * sigma, (hm0, std4, sigma)


def test_same_seed_bit_identical_other_seed_not():
    a = load_record("jonswap:Hs=2,Tp=8,seed=7")
    b = load_record("jonswap:Hs=2,Tp=8,seed=7")
    c = load_record("jonswap:Hs=2,Tp=8,seed=8")
    assert np.array_equal(a.elevation_m, b.elevation_m)
    assert a.content_hash() == b.content_hash() != c.content_hash()
    assert load_record("jonswap:Hs=2,Tp=8").content_hash() == load_record(
        "jonswap:Hs=2,Tp=8,seed=1").content_hash()  # the default seed is 1


@pytest.fixture(scope="module")
def spectrum_files(tmp_path_factory):
    """The same JONSWAP spectrum written in Hz (m²/Hz) and in rad/s (m²·s/rad)."""
    folder = tmp_path_factory.mktemp("spectra")
    f = np.linspace(0.01, 0.64, 400)
    s_w = jonswap_density(2 * np.pi * f, 2.0, 2 * np.pi / 8, 3.3)
    hz = folder / "sea_hz.txt"
    hz.write_text("# frequency (Hz), density (m^2/Hz)\nf_hz, S_m2_per_hz\n"
                  + "".join(f"{float(a)!r}, {float(b)!r}\n" for a, b in zip(f, 2 * np.pi * s_w)))
    rad = folder / "sea_rad.txt"
    rad.write_text("".join(f"{float(a)!r} {float(b)!r}\n" for a, b in zip(2 * np.pi * f, s_w)))
    return hz, rad


def test_spectrum_file_in_either_unit_gives_the_same_sea(spectrum_files):
    hz, rad = spectrum_files
    a = load_record(f"spectrum:{hz},units=hz,seed=3")
    b = load_record(f"spectrum:{rad},units=rad_s,seed=3")
    # the same density up to the round-off of the unit conversion: equal to one 0.1-mm step
    assert np.max(np.abs(a.elevation_m - b.elevation_m)) <= 1e-4 + 1e-12
    direct = load_record("jonswap:Hs=2,Tp=8,seed=3")
    # linear interpolation between 400 file points (Δf = 1.6 mHz) against the formula
    assert 4 * a.elevation_m.std() == pytest.approx(4 * direct.elevation_m.std(), rel=0.005)


@pytest.mark.parametrize("spec, words", [
    ("jonswap:Hs=2", "missing Tp="),
    ("jonswap:Hs=2,Tp=8,foo=1", "unknown key(s) foo"),
    ("jonswap:Hs=0,Tp=8", "Hs='0': must be"),
    ("jonswap:Hs=2,Tp=abc", "Tp='abc'"),
    ("jonswap:Hs=2,Tp=8,gamma=0.5", "gamma='0.5': must be peak enhancement >= 1"),
    ("jonswap:Hs=2,Tp=8,seed=-1", "seed='-1'"),
    ("jonswap:Hs=2,Tp=8,seed=1.5", "seed='1.5'"),
    ("jonswap:Hs=2,Tp=8,Tp=9", "key 'Tp' given twice"),
    ("jonswap:Hs=2,Tp=8,duration=1e9", "samples; must be 16"),
    ("jonswap:Hs=2,Tp=nan", "not a finite number"),
    ("pm:Hs=2,Tp=8,gamma=3", "unknown key(s) gamma"),
    ("spectrum:x.txt", "missing units="),
    ("spectrum:x.txt,units=m", "units='m': must be hz"),
    ("spectrum:,units=hz", "no file"),
])
def test_bad_keys_and_values_are_parameter_errors(spec, words):
    with pytest.raises(ParameterError) as info:
        load_record(spec)
    assert words in str(info.value) and repr(spec) in str(info.value)


@pytest.mark.parametrize("content, words", [
    ("0.1 1\n", "at least 2 lines"), ("0.1 1 2\n0.2 1 2\n", "has 3 column(s)"),
    ("0.1 1\n0.1 2\n", "does not increase"), ("0.1 1\n0.2 -1\n", "density -1.0"),
    ("0.1 0\n0.2 0\n", "every density is 0"), ("0.1 1\n0.2 x\n", "is not a number"),
    ("0.1 1\nnan 2\n", "frequency nan"),
])
def test_bad_spectrum_files_are_data_errors(tmp_path, content, words):
    path = tmp_path / "s.txt"
    path.write_text(content)
    with pytest.raises(DataError) as info:
        load_record(f"spectrum:{path},units=hz")
    assert words in str(info.value) and str(path) in str(info.value)


@pytest.mark.parametrize("spec", ["jonswap:Hs=2,Tp=8,foo=1", "pm:Hs=2",
                                  "spectrum:/no/such.txt,units=hz"])
def test_cli_one_line_exit_2(spec, capsys):
    assert main(["spectrum", spec]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_accepted_wherever_a_record_spec_is(spectrum_files, tmp_path):
    """The study configuration takes them as specs (a relative spectrum file is relative to
    the configuration's folder) and checks them before any work; the CLI record commands
    load them through the same parser."""
    from wectune.study.config import load_config
    from wectune.study.study import resolve_records
    from wectune.waves.specs import is_record_spec

    hz, _ = spectrum_files
    (tmp_path / "sea.txt").write_text(hz.read_text())
    toml = tmp_path / "c.toml"
    toml.write_text('[records]\nspecs = ["jonswap:Hs=2,Tp=8", "pm:Hs=1,Tp=6", '
                    '"spectrum:sea.txt,units=hz"]\n[[estimators]]\nname = "c"\n'
                    'method = "constant"\nat = "omega_e"\n[control]\ncontrollers = ["passive"]\n'
                    '[[constraints]]\nname = "500kN"\nfmax_N = 5e5\n')
    cfg = load_config(toml)
    specs = resolve_records(cfg)
    assert specs == ["jonswap:Hs=2,Tp=8", "pm:Hs=1,Tp=6",
                     f"spectrum:{(tmp_path / 'sea.txt').resolve()},units=hz"]
    assert all(is_record_spec(s) for s in specs)
    bad = cfg.with_records(["jonswap:Hs=2,Tp=8,foo=1"])
    with pytest.raises(ParameterError, match="foo"):
        resolve_records(bad)
    assert main(["estimate", "pm:Hs=2,Tp=8", "--json"]) == 0
