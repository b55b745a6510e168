"""Figures, the self-contained report, and the run-folder policy."""
from __future__ import annotations

import os
import re

import numpy as np
import pytest
import xarray as xr

from wectune.errors import ConfigError
from wectune.study import outputs
from wectune.study.claims import evaluate_claims
from wectune.study.figures import FIGURE_FILES, make_figures
from wectune.study.report import render_report


def _detail(ds):
    t = np.arange(0, 300, 0.78125)
    ts = np.arange(0, 300, 0.1)
    est = [str(e) for e in ds["estimator"].values]
    d = xr.Dataset(
        {"omega_hat": (("estimator", "time"), 0.6 + 0.05 * np.sin(t)[None, :].repeat(4, 0)),
         "hht_omega": ("time", 0.6 + 0.2 * np.sin(0.3 * t)),
         "hht_amplitude": ("time", 1e5 * (1.5 + np.cos(0.1 * t)), {"units": "N"})},
        coords={"estimator": est, "time": t})
    for name in ("excitation_force_N", "position_m", "pto_force_N", "energy_absorbed_cum_J",
                 "energy_reactive_cum_J"):
        d[name] = (("estimator", "time_sim"), np.cumsum(np.ones((4, ts.size)), axis=1))
    return d.assign_coords(time_sim=ts).assign_attrs(combination="reactive control, 500kN")


def test_every_figure_is_drawn_and_the_report_embeds_them(synth_study, tmp_path):
    from tests.study.synthetic import with_bound

    ds = with_bound(synth_study)
    details = {"two-wave": _detail(ds), "S1": _detail(ds), "S2": _detail(ds)}
    figs = make_figures(ds, {}, details, tmp_path / "figures", two_wave="two-wave",
                        window_s=(100.0, 60.0))
    assert set(figs) == set(FIGURE_FILES)
    for path in figs.values():
        with open(path, "rb") as fh:
            assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
        assert os.path.getsize(path) > 5000
    claims = evaluate_claims(ds)
    html = render_report(ds, claims, figs, {"study_name": "synthetic", "elapsed_s": 12.34,
                                            "wectune_version": "x", "jobs": 2})
    # self-contained: every image is inline, nothing is fetched
    srcs = re.findall(r"src='([^']*)'", html)
    assert len(srcs) == len(FIGURE_FILES) and all(s.startswith("data:image/png;base64,")
                                                  for s in srcs)
    # no external resource: no link element, no src or href leaving the file (outside the
    # inlined plotly.js, whose own strings the browser test covers: it sees no request)
    # plotly.js inline (run after the load event) and the drawing code
    assert html.count("<script type='text/plain' id='plotly-js'>") == 1
    assert html.count("<script>") == 1
    markup = re.sub(r"<script[^>]*>.*?</script>", "", html, flags=re.S)
    assert "<link" not in markup.lower()
    assert not re.search(r"""(src|href)\s*=\s*['"]?\s*(https?:|//|file:)""", markup, re.I)
    hrefs = re.findall(r"href='([^']*)'", markup)
    assert hrefs and all(h.startswith("#") for h in hrefs)
    ids = set(re.findall(r"id='([^']*)'", html))
    assert {h[1:] for h in hrefs} <= ids  # every anchor lands
    assert "id='claims'" in html and "12.3 s" in html
    for c in claims:
        assert f"id='claim-{c.key}'" in html
    assert "Table I" in html and "Beside the paper" in html
    # the constrained optimum: the section, with each method's mean fraction of it
    assert "id='bound'" in html and "|fp| ≤ 1000 kN" in html and "0.500" in html
    from wectune.study.results import table_bound

    rows = table_bound(ds)
    assert len(rows) == 1 + 4 * 2 * 2 and rows[0][-1] == "fraction_of_bound[const-we]"


def test_report_names_failed_runs(synth_cfg, tmp_path):
    from tests.study.synthetic import FORCE_FREQS, synthetic_record
    from wectune.study.results import stack_records

    labels = list(FORCE_FREQS)
    ds = stack_records([synthetic_record(synth_cfg, s, diverge=("HHT", "reactive",
                                                                   "unconstrained"))
                          for s in labels], labels)
    html = render_report(ds, evaluate_claims(ds), {}, {})
    assert "S2 × HHT × reactive × unconstrained: diverged" in html


def test_fresh_folder_is_used_directly(tmp_path):
    run = outputs.plan_run_folder(tmp_path / "out")
    assert run.final == tmp_path / "out" and run.staging.name.startswith(".out.partial-")
    (run.staging / "results.nc").write_text("x")
    assert outputs.commit_run_folder(run) == tmp_path / "out"
    assert (tmp_path / "out" / "results.nc").read_text() == "x"
    assert not run.staging.exists()


def test_rerun_never_mixes_results(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / outputs.MARKER).write_text("{}")
    (out / "results.nc").write_text("old")
    run = outputs.plan_run_folder(out)
    assert run.final != out and run.final.name.startswith("out-")
    assert "already holds results" in run.note
    (run.staging / "results.nc").write_text("new")
    outputs.commit_run_folder(run)
    assert (out / "results.nc").read_text() == "old"
    assert (run.final / "results.nc").read_text() == "new"


def test_overwrite_replaces_only_a_wectune_run(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    with pytest.raises(ConfigError, match="not a wectune study run"):
        outputs.plan_run_folder(out, overwrite=True)
    (out / "thesis.tex").unlink()
    (out / outputs.MARKER).write_text("{}")
    (out / "stale.csv").write_text("old")
    run = outputs.plan_run_folder(out, overwrite=True)
    (run.staging / outputs.MARKER).write_text("{}")
    outputs.commit_run_folder(run)
    assert not (out / "stale.csv").exists() and (out / outputs.MARKER).exists()


def test_abandoned_and_stale_staging_folders_are_removed(tmp_path):
    """Only the holder of ``out``'s lock cleans up, only wectune's staging folders of that
    ``out`` whose process is gone from this host; anything else beside it is kept."""
    import json
    import socket

    from wectune import locking

    run = outputs.plan_run_folder(tmp_path / "out")
    assert (run.staging / outputs.STAGING_MARKER).is_file()
    (run.staging / "half.nc").write_text("x")
    outputs.abandon_run_folder(run)
    assert not run.staging.exists() and not (tmp_path / "out").exists()
    dead = 2 ** 22 + 12345

    def staging(name, marker=True, host=None):
        path = tmp_path / name
        path.mkdir()
        if marker:
            (path / outputs.STAGING_MARKER).write_text(
                json.dumps({"host": host or socket.gethostname(), "pid": dead}))
        return path

    stale = staging(f".out.partial-{dead}")
    stale_new = staging(f".out-20260101-120000-2.partial-{dead}")
    unmarked = staging(f".out.partial-{dead + 1}", marker=False)    # not proven wectune's
    elsewhere = staging(f".out.partial-{dead + 2}", host="another-host")
    other_out = staging(f".other.partial-{dead}")                  # another --out's
    users = tmp_path / f".out.partial-{dead + 3}"                  # a user's file
    users.write_text("mine")
    outputs.plan_run_folder(tmp_path / "out")                      # no lock: nothing removed
    assert stale.exists() and stale_new.exists()
    with locking.held(tmp_path / "other", "test") as lock:         # another out's lock
        outputs.plan_run_folder(tmp_path / "out", lock=lock)
    assert stale.exists()
    with locking.held(tmp_path / "out", "test") as lock:
        run = outputs.plan_run_folder(tmp_path / "out", lock=lock)
    assert not stale.exists() and not stale_new.exists()
    assert "removed" in run.note and stale.name in run.note
    assert unmarked.exists() and elsewhere.exists() and other_out.exists()
    assert users.read_text() == "mine"


def _hebrides_like(synth_cfg, n=48):
    """A study of ``n`` records with the Hebrides files' label form (numbers synthetic)."""
    from tests.study.synthetic import synthetic_record
    from wectune.study.results import stack_records

    labels = [f"buoy}}2005-07-{1 + i // 48:02d}T{(i % 48) // 2:02d}h{30 * (i % 2):02d}Z"
              for i in range(n)]
    recs = [synthetic_record(synth_cfg, ("S1", "S2", "S3")[i % 3]) for i in range(n)]
    for r, label in zip(recs, labels):
        r["record_source"] = ((), f"/data/{label}.raw")
    return stack_records(recs, labels), labels


def test_record_labels_do_not_overlap_with_48_records(synth_cfg):
    """The record axis of the bar charts: 48 labels, none overlapping its neighbour."""
    from wectune.study import figures

    ds, labels = _hebrides_like(synth_cfg)
    fig, ax = figures._figure(size=(figures._width_in(len(labels)), 4.5))
    figures._bars(ax[0, 0], ds, "cwr", labels, "CWR (–)", controller="passive",
                  constraint="500kN")
    renderer = fig.canvas.get_renderer()
    fig.canvas.draw()
    boxes = [t.get_window_extent(renderer) for t in ax[0, 0].get_xticklabels()]
    assert len(boxes) == 48
    for a, b in zip(boxes, boxes[1:]):
        assert a.x1 <= b.x0 + 0.5, (a, b)       # apart along the axis
    fig_box = fig.bbox
    assert all(b.y0 >= fig_box.y0 - 0.5 for b in boxes)  # inside the figure
    # and the report's tables carry the records as rows (no table grows with them sideways)
    html = render_report(ds, evaluate_claims(ds), {}, {"study_name": "x"})
    assert "Its seas are <b>the records given to the study</b>" in html


def test_deploy_section_names_the_best_causal_method_that_keeps_the_stroke(synth_study):
    """Constructed: FLL reactive absorbs most but leaves the stroke on one record; the
    offline HHT is not causal; so the verdict is EKF reactive, with its energy ratio to the
    offline HHT under reactive control over the same records."""
    from wectune.study.report import _View

    ds = synth_study.copy(deep=True)
    ds["stroke_exceedance_fraction"][:] = 0.0
    sel = dict(controller="reactive", constraint="500kN")
    for name in ("energy_absorbed_J", "cwr"):
        ds[name].loc[dict(estimator="FLL", **sel)] *= 3.0
        ds[name].loc[dict(estimator="EKF", **sel)] *= 1.5
    first = str(ds["record"].values[1])
    ds["stroke_exceedance_fraction"].loc[dict(estimator="FLL", record=first, **sel)] = 0.1
    assert list(ds["estimator_uses"].values) == ["past", "past", "whole record",
                                                 "whole record"]
    html = render_report(ds, evaluate_claims(ds), {}, {"study_name": "synthetic"})
    assert "id='deploy'" in html
    verdict = re.search(r"At 500kN: the best causal method that keeps the stroke on every "
                        r"record is <b>(\S+) with (\S+)</b>, mean CWR [\d.]+, ([\d.]+) ×", html)
    assert verdict and verdict.group(1, 2) == ("EKF", "reactive")
    seas = _View(ds, "two-wave").seas
    e = ds["energy_absorbed_J"].sel(record=seas, **sel)
    expected = float(e.sel(estimator="EKF").sum() / e.sel(estimator="HHT").sum())
    assert float(verdict.group(3)) == pytest.approx(expected, abs=5e-3)  # 3 significant digits
