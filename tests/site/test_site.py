"""``wectune site``: matrices, means, annual energy, coverage and rating against values formed
independently here from the same per-record numbers, on synthetic stores written through the
store's API; the CLI's JSON, page and errors; and a sweep of the 48 Hebrides records (slow).

Tolerances: sums of the same float64 numbers in another order: rel 1e-12; counts exact.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr

from tests.site.synthetic import CONSTRAINTS, CONTROLLERS, ESTIMATORS, record, write_store
from wectune.cli import main
from wectune.site.assessment import HOURS_PER_YEAR, assess, read_site_records, site_assessment

REL = 1e-12


def _records(n=120, seed=0):
    out = []
    for i in range(n):
        hs = 0.25 + 0.05 * ((7 * i) % 61)          # 0.25 .. 3.25 m
        te = 4.0 + 0.13 * ((11 * i) % 53)          # 4 .. 10.76 s
        month = 1 + (i % 6)                        # January to June only
        out.append(record(i, hs_m=hs, te_s=te, start=f"2024-{month:02d}-{1 + i % 28:02d}T"
                                                     f"{i % 24:02d}:00:00Z", seed=seed,
                          diverged=(1, 0, 1) if i % 17 == 3 else None))
    return out


@pytest.fixture
def store(tmp_path):
    outcomes = _records()
    from wectune.errors import DataError
    from wectune.pipeline.outcome import RecordOutcome

    bad = RecordOutcome.failure("bad", DataError("x.raw: flagged"), {"record_source": "x.raw"})
    nostart = record(999, hs_m=1.1, te_s=6.3, start="")
    path = tmp_path / "s.zarr"
    write_store(path, outcomes[:50] + [bad] + outcomes[50:] + [nostart], flush=37)
    return path, outcomes + [nostart]


def test_matrices_means_and_rating_are_those_of_the_records(store):
    path, outcomes = store
    result = site_assessment(path)
    n = len(outcomes)
    assert result["n_records"] == n and result["n_failed"] == 1
    he, te = np.array(result["hm0_edges_m"]), np.array(result["te_edges_s"])
    np.testing.assert_allclose(np.diff(he), 0.5, rtol=0, atol=1e-12)   # defaults 0.5 m x 1 s
    np.testing.assert_allclose(np.diff(te), 1.0, rtol=0, atol=1e-12)
    hs = np.array([float(o.variables["Hs_m"][1]) for o in outcomes])
    tes = np.array([2 * math.pi / float(o.variables["omega_e"][1]) for o in outcomes])
    J = np.array([float(o.variables["wave_power_W_per_m"][1]) for o in outcomes])
    occ = np.array(result["occurrence"])
    assert occ.sum() == n                                   # every record in one bin
    ih = np.floor(hs / 0.5 + 1e-12).astype(int)
    it = np.floor(tes / 1.0 + 1e-12).astype(int)
    expected_occ = np.zeros_like(occ)
    np.add.at(expected_occ, (ih, it), 1)
    np.testing.assert_array_equal(occ, expected_occ)
    assert len(result["combinations"]) == len(ESTIMATORS) * len(CONTROLLERS) * len(CONSTRAINTS)
    for c in result["combinations"]:
        idx = (ESTIMATORS.index(c["estimator"]), CONTROLLERS.index(c["controller"]),
               CONSTRAINTS.index(c["constraint"]))
        p = np.array([o.variables["mean_power_W"][1][idx] for o in outcomes])
        ok = np.array([o.variables["status"][1][idx] == "ok" for o in outcomes])
        assert c["n_runs_ok"] == ok.sum() and c["n_runs_not_ok"] == (~ok).sum()
        if idx == (1, 0, 1):
            assert (~ok).sum() == sum(1 for i in range(120) if i % 17 == 3) > 0
        assert c["mean_power_W"] == pytest.approx(p[ok].mean(), rel=REL)
        assert c["annual_energy_MWh"] == pytest.approx(p[ok].mean() * 8766 / 1e6, rel=REL)
        # occurrence-weighted power matrix = the mean power (all records inside the bins)
        pm = np.array(c["power_matrix_W"], dtype=float)
        cnt = np.array(c["occurrence"])
        assert cnt.sum() == ok.sum()
        assert np.nansum(pm * cnt) / cnt.sum() == pytest.approx(p[ok].mean(), rel=1e-10)
        # one bin by hand: the mean of its records
        i, j = np.unravel_index(np.argmax(cnt), cnt.shape)
        in_bin = ok & (ih == i) & (it == j)
        assert pm[i, j] == pytest.approx(p[in_bin].mean(), rel=REL)
        clm = np.array(c["capture_length_matrix_m"], dtype=float)
        assert clm[i, j] == pytest.approx((p / J)[in_bin].mean(), rel=REL)
        assert np.isnan(pm[cnt == 0]).all()
        f = np.array([o.variables["max_force_N"][1][idx] for o in outcomes])[ok]
        pw = np.array([o.variables["max_power_W"][1][idx] for o in outcomes])[ok]
        for q in (50, 90, 99):
            assert c["rating"]["max_force_N"][f"P{q}"] == pytest.approx(np.percentile(f, q),
                                                                        rel=REL)
            assert c["rating"]["max_power_W"][f"P{q}"] == pytest.approx(np.percentile(pw, q),
                                                                        rel=REL)


def test_coverage_of_the_year(store):
    path, outcomes = store
    cov = site_assessment(path)["coverage"]
    # 120 half-hour records at distinct hours of distinct days, and one without a start
    assert cov["record_hours"] == pytest.approx(121 * 0.5, rel=REL)
    assert cov["fraction_of_year"] == pytest.approx(60.5 / HOURS_PER_YEAR, rel=REL)
    assert [cov["months"][m] for m in range(1, 13)] == [20] * 6 + [0] * 6
    assert cov["n_months_covered"] == 6 and cov["n_unknown_start"] == 1
    notes = " ".join(site_assessment(path)["notes"])
    assert "6 of 12 calendar months" in notes and "no start time" in notes


def test_overlapping_records_count_once_in_the_coverage():
    from wectune.site.assessment import coverage

    st = np.array(["2024-01-01T00:00", "2024-01-01T00:15", "2024-01-01T02:00", "NaT"],
                  dtype="datetime64[ns]")
    cov = coverage(st, np.array([1800.0, 1800.0, 1800.0, 3600.0]))
    assert cov["record_hours"] == pytest.approx(0.75 + 0.5 + 1.0, rel=REL)
    assert cov["first_start"] == "2024-01-01T00:00:00Z"
    assert cov["last_end"] == "2024-01-01T02:30:00Z"


def test_given_bin_edges_and_records_outside_them(store):
    path, outcomes = store
    res = site_assessment(path, hm0_edges_m=[0.5, 1.0, 2.0], te_edges_s=[5, 7, 9])
    hs = np.array([float(o.variables["Hs_m"][1]) for o in outcomes])
    tes = np.array([2 * math.pi / float(o.variables["omega_e"][1]) for o in outcomes])
    inside = (hs >= 0.5) & (hs <= 2.0) & (tes >= 5) & (tes <= 9)
    assert np.sum(res["occurrence"]) == inside.sum()
    assert res["n_outside_bins"] == (~inside).sum() > 0
    assert res["hm0_edges_m"] == [0.5, 1.0, 2.0] and res["te_edges_s"] == [5.0, 7.0, 9.0]
    assert any("outside the bin edges" in n for n in res["notes"])


def test_cli_json_page_and_plain_xarray(store, tmp_path, capsys):
    path, outcomes = store
    assert main(["site", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["n_records"] == len(outcomes)
    c = data["combinations"][0]
    for key in ("estimator", "controller", "constraint", "mean_power_W", "annual_energy_MWh",
                "occurrence", "hm0_edges_m", "te_edges_s"):
        assert key in c, key
    assert isinstance(c["occurrence"][0], list)
    out = tmp_path / "site"
    assert main(["site", str(path), "--out", str(out), "--te-bin", "2"]) == 0
    page = (out / "site.html").read_text()
    assert "Site assessment" in page and "data:image/png;base64," in page
    assert json.loads((out / "site.json").read_text())["te_edges_s"][1] == 2.0
    assert (out / "figures" / "occurrence.png").stat().st_size > 1000
    assert not list(out.rglob("*.tmp"))
    # plain xarray: exactly the committed records (the failed one too), datetime64 start
    ds = xr.open_zarr(path, group=data["group"])
    assert ds.sizes["record"] == len(outcomes) + 1
    assert ds["start_time"].dtype.kind == "M" and "start_time" in ds.coords
    assert int(np.isnat(ds["start_time"].values).sum()) == 2   # the failed one, no-start one


def test_cli_errors_are_one_line_exit_2(tmp_path, capsys):
    def err(args):
        assert main(args) == 2
        text = capsys.readouterr().err
        assert text.count("\n") == 1 and "Traceback" not in text, text
        return text

    assert "no such sweep store" in err(["site", str(tmp_path / "missing.zarr")])
    (tmp_path / "plain").mkdir()
    assert "not a wectune sweep store" in err(["site", str(tmp_path / "plain")])
    path = tmp_path / "two.zarr"
    write_store(path, _records(5), config_hash="11" * 32)
    write_store(path, _records(5, seed=1), config_hash="22" * 32)
    assert "several configurations" in err(["site", str(path)])
    assert "no group 'nope'" in err(["site", str(path), "--group", "nope"])
    assert main(["site", str(path), "--group", "2222", "--json"]) == 0
    capsys.readouterr()
    assert "bin width" in err(["site", str(path), "--group", "2222", "--hm0-bin", "0"])
    assert "increasing" in err(["site", str(path), "--group", "2222", "--te-edges", "5,4"])
    assert "comma-separated" in err(["site", str(path), "--group", "2222", "--te-edges", "a"])
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert "--out" in err(["site", str(path), "--group", "2222", "--out", str(afile)])
    assert "--out" in err(["site", str(path), "--group", "2222", "--out", str(afile / "sub")])
    empty = tmp_path / "empty.zarr"
    from wectune.study.sweep_store import SweepStore

    SweepStore(empty)
    assert "no results yet" in err(["site", str(empty)])


def test_statistics_are_read_by_name_not_recomputed(tmp_path):
    """A store whose records carry ``Hm0_m`` and ``Te_s`` is binned on those (never on
    values derived from the spectra)."""
    path = tmp_path / "s.zarr"
    outs = _records(20)
    for o in outs:
        o.variables["Hm0_m"] = ((), np.float64(2.2), {"units": "m"})
        o.variables["Te_s"] = ((), np.float64(7.5), {"units": "s"})
    write_store(path, outs)
    recs, _ = read_site_records(path)
    assert recs.hm0_name == "Hm0_m" and recs.te_name == "Te_s"
    res = assess(recs)
    occ = np.array(res["occurrence"])
    assert occ[4, 7] == 20 and occ.sum() == 20


# ---------------------------------------------------------------------------------------------
# the 48 Hebrides records


@pytest.mark.slow
def test_site_on_the_hebrides_sweep(tmp_path, hebrides_dir, capsys):
    from wectune.pipeline.executors import DaskExecutor
    from wectune.study.config import default_config
    from wectune.study.study import resolve_records
    from wectune.study.sweep import open_sweep, run_sweep, summarize_store

    cfg = default_config()
    specs = resolve_records(cfg.with_records([str(hebrides_dir)]))
    assert len(specs) == 48
    store = tmp_path / "heb.zarr"
    rep = run_sweep(cfg, store, specs, executor=DaskExecutor(n_workers=2))
    assert rep.n_lost == 0
    done = summarize_store(store)["records_done"]
    assert done == rep.n_done
    assert main(["site", str(store), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["n_records"] + data["n_no_statistics"] == done
    ds = open_sweep(store, only_ok=True)
    for c in data["combinations"]:
        assert sum(map(sum, c["occurrence"])) == c["n_runs_ok"]
        sel = dict(estimator=c["estimator"], controller=c["controller"],
                   constraint=c["constraint"])
        p = ds["mean_power_W"].sel(sel).values
        ok = (ds["status"].sel(sel).values.astype(object) == "ok") & np.isfinite(p)
        assert c["n_runs_ok"] == ok.sum()
        assert c["mean_power_W"] == pytest.approx(float(np.mean(p[ok])), rel=REL)
    assert sum(map(sum, data["occurrence"])) == data["n_records"] == done
    # plain xarray sees exactly the committed records, with datetime64 start times
    plain = xr.open_zarr(store, group=data["group"])
    assert plain.sizes["record"] == rep.n_done + rep.n_failed
    assert plain["start_time"].dtype.kind == "M"
    assert not np.isnat(plain["start_time"].values).any()   # Hebrides files carry their start
