"""report.html in a real browser: headless Chromium over the DevTools protocol (a pipe, no
port). It must render with no console error and no request leaving the file, every image
must decode and every anchor land, every interactive plot draw, nothing run off the page
(also with the 48 Hebrides records' labels), and the first screen must say where the seas
come from. A screenshot is saved in the test's folder; the load times are measured and
written beside it (the figures go to benchmarks/README.md; no test asserts a time).

Without Chromium the tests are skipped with the reason, except in CI (``CI`` set), where a
missing browser fails: .ci/run installs Debian's ``chromium`` when absent.
"""
from __future__ import annotations

import json
import os
import statistics

import numpy as np
import pytest
import xarray as xr

from tests.study.browser import Browser, find_chromium
from tests.study.synthetic import FORCE_FREQS, SYNTH_TOML, synthetic_record, with_bound
from wectune.study.claims import evaluate_claims
from wectune.study.config import loads_config
from wectune.study.figures import make_figures
from wectune.study.report import render_report
from wectune.study.results import stack_records

CHROMIUM = find_chromium()


@pytest.fixture(scope="module")
def chromium():
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("Chromium is not installed, and CI must run the browser test "
                        "(.ci/run installs Debian's chromium when absent)")
        pytest.skip("Chromium is not installed (apt-get install chromium); CI runs this test")
    return CHROMIUM


def _detail(ds: xr.Dataset) -> xr.Dataset:
    """Time series shaped like a record's detail: ω̂ over 30 min, fe, x and fp."""
    t = np.arange(0, 1800, 0.78125)
    ts = np.arange(0, 1800, 0.1)
    est = [str(e) for e in ds["estimator"].values]
    n = len(est)
    d = xr.Dataset(
        {"omega_hat": (("estimator", "time"),
                       0.6 + 0.05 * np.sin(t)[None, :] * np.arange(1, n + 1)[:, None]),
         "hht_omega": ("time", 0.6 + 0.2 * np.sin(0.3 * t)),
         "hht_amplitude": ("time", 1e5 * (1.5 + np.cos(0.1 * t)), {"units": "N"})},
        coords={"estimator": est, "time": t})
    wave = np.sin(2 * np.pi * ts / 8.0)
    for name, scale in (("excitation_force_N", 4e5), ("position_m", 1.2), ("pto_force_N", 3e5),
                        ("energy_absorbed_cum_J", 1e6), ("energy_reactive_cum_J", 1e4)):
        d[name] = (("estimator", "time_sim"), scale * np.tile(wave, (n, 1)))
    return d.assign_coords(time_sim=ts).assign_attrs(combination="reactive control, 500kN")


def _report(ds: xr.Dataset, folder, details: dict, prov: dict) -> str:
    figs = make_figures(ds, {}, details, folder / "figures", two_wave="two-wave",
                        window_s=(600.0, 120.0))
    path = folder / "report.html"
    path.write_text(render_report(ds, evaluate_claims(ds), figs, prov, details=details),
                    encoding="utf-8")
    return path


_PROV = {"study_name": "Frequency estimation for wave energy control: reference study",
         "wectune_version": "test", "elapsed_s": 1.0, "jobs": 1, "git_commit": "abc",
         "database_sha256": "f" * 64}


@pytest.fixture(scope="module")
def standin_report(tmp_path_factory):
    cfg = loads_config(SYNTH_TOML, origin="synthetic.toml")
    labels = list(FORCE_FREQS)
    ds = with_bound(stack_records([synthetic_record(cfg, s) for s in labels], labels))
    folder = tmp_path_factory.mktemp("standins")
    details = {s: _detail(ds) for s in ("two-wave", "S1", "S2")}
    return _report(ds, folder, details, _PROV)


@pytest.fixture(scope="module")
def hebrides_report(tmp_path_factory, hebrides_dir):
    """The 48 Hebrides records' own labels (numbers from the synthetic study)."""
    from wectune.pipeline.record import default_label

    files = sorted(p for p in hebrides_dir.glob("*.raw"))
    assert len(files) == 48
    cfg = loads_config(SYNTH_TOML, origin="synthetic.toml")
    base = ["S1", "S2", "S3"]
    recs = []
    for i, f in enumerate(files):
        r = synthetic_record(cfg, base[i % 3])
        r["record_source"] = ((), str(f))
        recs.append(r)
    labels = [default_label(str(f)) for f in files]
    ds = with_bound(stack_records(recs, labels))
    folder = tmp_path_factory.mktemp("hebrides")
    details = {labels[0]: _detail(ds), labels[1]: _detail(ds)}
    return _report(ds, folder, details, _PROV)


_CHECKS = """
(() => {
  const imgs = Array.from(document.images);
  const anchors = Array.from(document.querySelectorAll('a[href]'));
  const origin = document.getElementById('origin');
  const r = origin ? origin.getBoundingClientRect() : null;
  return {
    title: document.title,
    n_images: imgs.length,
    broken_images: imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.alt),
    n_anchors: anchors.length,
    dangling_anchors: anchors.map(a => a.getAttribute('href')).filter(h =>
        !h.startsWith('#') || !document.getElementById(decodeURIComponent(h.slice(1)))),
    n_plots: document.querySelectorAll('div.plot').length,
    scroll_width: document.documentElement.scrollWidth,
    inner_width: window.innerWidth,
    origin_text: origin ? origin.textContent : '',
    origin_bottom: r ? r.bottom : 1e9,
    inner_height: window.innerHeight,
    load_ms: performance.getEntriesByType('navigation')[0].loadEventEnd,
  };
})()
"""

_DRAW_ALL = """
(async () => {
  const t0 = performance.now();
  await window.wectuneDrawAll();
  const ms = performance.now() - t0;
  const plots = Array.from(document.querySelectorAll('div.plot'));
  // a drawn plot shows its data: markers or a line with a path, not an empty frame
  const empty = plots.filter(p => !p.querySelector(
      '.scatterlayer path.point, .scatterlayer path.js-line[d]')).map(p => p.id);
  return {drawn: document.querySelectorAll('div.plot.js-plotly-plot').length, empty: empty,
          ms: ms};
})()
"""


def _open_and_check(chromium, path, tmp_path, shot: str) -> dict:
    with Browser(chromium, tmp_path / f"profile-{shot}") as b:
        loads = [b.open(path.as_uri()) for _ in range(4)]  # the first is a cold browser
        info = b.evaluate(_CHECKS)
        b.screenshot(tmp_path / f"{shot}.png")
        drawn = b.evaluate(_DRAW_ALL)
        errors = b.console_errors()
        requests = b.requests()
        b.screenshot(tmp_path / f"{shot}-full.png", full_page=True)
    info.update(drawn=drawn, errors=errors, requests=requests,
                load_wall_s={"cold": loads[0], "warm_median": statistics.median(loads[1:])})
    (tmp_path / f"{shot}-timing.json").write_text(json.dumps(
        {"load_wall_s": info["load_wall_s"], "load_event_ms": info["load_ms"],
         "draw_all_plots_ms": drawn["ms"], "bytes": path.stat().st_size}, indent=1))
    print(f"\n{shot}: {path.stat().st_size / 1e6:.1f} MB, load {info['load_wall_s']}, "
          f"plots drawn in {drawn['ms']:.0f} ms")
    return info


def _assert_renders(info: dict, tmp_path, shot: str) -> None:
    assert info["errors"] == [], info["errors"]
    leaving = [u for u in info["requests"] if not u.startswith(("file:", "data:"))]
    assert leaving == [], leaving
    assert info["n_images"] > 5 and info["broken_images"] == []
    assert info["n_anchors"] > 10 and info["dangling_anchors"] == []
    assert info["n_plots"] >= 3 and info["drawn"]["drawn"] == info["n_plots"]
    assert info["drawn"]["empty"] == []
    # nothing runs off the page: tables scroll inside their own box
    assert info["scroll_width"] <= info["inner_width"]
    png = (tmp_path / f"{shot}.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000


def test_standin_report_renders_in_chromium(chromium, standin_report, tmp_path):
    info = _open_and_check(chromium, standin_report, tmp_path, "standins")
    _assert_renders(info, tmp_path, "standins")
    # the first screen names the seas as synthetic
    assert "synthetic stand-ins" in info["origin_text"]
    assert info["origin_bottom"] < info["inner_height"]
    assert "reference study" in info["title"]


def test_report_of_48_hebrides_records_renders_in_chromium(chromium, hebrides_report,
                                                            tmp_path):
    info = _open_and_check(chromium, hebrides_report, tmp_path, "hebrides")
    _assert_renders(info, tmp_path, "hebrides")
    assert "records given to the study" in info["origin_text"]
    assert info["origin_bottom"] < info["inner_height"]
    # the user's records are not called the reference study
    assert "reference study" not in info["title"] and "48 measured records" in info["title"]
