"""Sweep machinery that needs no real pipeline: parameter grids, configuration groups, the
bounded window, lost tasks, CLI errors.

The unit of work here is a small deterministic function defined in this file, run on an
in-process dask cluster (quick); the real pipeline on real processes is in test_sweep.py.
"""
from __future__ import annotations

import functools
import json

import numpy as np
import pytest
import xarray as xr
from distributed import Client, LocalCluster

from wectune.cli import main
from wectune.errors import ConfigError, DataError
from wectune.pipeline.executors import DaskExecutor
from wectune.pipeline.record import RecordResult, with_record_identity
from wectune.pipeline.tasks import execute
from wectune.study.config import default_config
from wectune.study.sweep import (apply_grid_point, load_param_grid, open_sweep, run_sweep,
                                 summarize_store)
from wectune.waves.record import SeaRecord

DIMS = ("estimator", "controller", "constraint")


def fake_load(spec: str) -> SeaRecord:
    """``fake:N`` -> a deterministic record; ``fake:unreadable`` -> DataError;
    ``fake:buggy`` -> an unexpected error (a reader bug)."""
    if spec == "fake:unreadable":
        raise DataError(f"{spec}: not a record file")
    if spec == "fake:buggy":
        raise ValueError("day is out of range for month")
    seed = int(spec.split(":")[1].split("~")[0])  # fake:3~copy: the same content as fake:3
    z = np.random.default_rng(seed).standard_normal(256)
    return SeaRecord(z, 1.28, source=spec)


def fake_run(record, cases, context, *, label=None, detail=False):
    """Energy of the record × a factor per estimator parameter (so grid points differ)."""
    if record.source == "fake:13":
        raise DataError("fake:13: 60 % of the samples are flagged")
    energy = float(np.sum(record.elevation_m ** 2))
    names = [e.name for e in cases.estimators]
    factor = np.array([1.0 + sum(v for v in e.params.values() if isinstance(v, float))
                       for e in cases.estimators])
    base = energy * factor[:, None, None] * np.ones((1, len(cases.controllers),
                                                     len(cases.constraints)))
    ds = xr.Dataset(
        {"cwr": (DIMS, base / 1e3), "energy_absorbed_J": (DIMS, base), "p2a": (DIMS, base / 10),
         "status": (DIMS, np.full(base.shape, "ok")), "Hs_m": ((), 4 * record.elevation_m.std())},
        coords={"estimator": names, "controller": list(cases.controllers),
                "constraint": [k.name for k in cases.constraints]})
    ds = with_record_identity(ds, record, label=record.source, mean_after_s=60.0 + cases.dt_s)
    return RecordResult(record.source, ds)


#: The real per-record task, reading and running with the fakes above.
fake_task = functools.partial(execute, load=fake_load, run=fake_run)


@pytest.fixture(scope="module")
def client():
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster, Client(cluster) as c:
        yield c


def _sweep(cfg, store, specs, client, *, window=None, records_per_task=4, retries=2,
           task_fn=fake_task, load_fn=fake_load, **kw):
    executor = DaskExecutor(client=client, window=window, records_per_task=records_per_task,
                            retries=retries, task_fn=task_fn)
    return run_sweep(cfg, store, specs, executor=executor, load_fn=load_fn, **kw)


@pytest.mark.parametrize("records_per_task", [1, 3])
@pytest.mark.parametrize("load_on", ["worker", "client"])
def test_failures_are_stored_and_rerun_skips_everything(tmp_path, client, load_on,
                                                        records_per_task):
    cfg = default_config()
    store = tmp_path / "s.zarr"
    # fake:3 listed twice, and once more under another name with the same content; with 3
    # records per task the failing fake:13 shares its task with fake:12 and fake:14
    specs = [f"fake:{i}" for i in range(20)] + ["fake:unreadable", "fake:3", "fake:3~copy",
                                                "fake:buggy"]
    rep = _sweep(cfg, store, specs, client, window=3 * records_per_task, flush_records=4,
                 load_on=load_on, records_per_task=records_per_task)
    assert (rep.n_done, rep.n_failed, rep.n_skipped, rep.n_lost) == (19, 3, 2, 0)
    ds = open_sweep(store)
    assert ds.sizes["record"] == 22
    reasons = dict(zip(ds["record_source"].values, ds["record_reason"].values))
    assert reasons["fake:13"] == "DataError: fake:13: 60 % of the samples are flagged"
    assert reasons["fake:unreadable"] == "DataError: fake:unreadable: not a record file"
    assert reasons["fake:buggy"] == "ValueError: day is out of range for month"
    expected = float(np.sum(fake_load("fake:7").elevation_m ** 2))
    got = ds.isel(record=list(ds["record_source"].values).index("fake:7"))
    np.testing.assert_array_equal(got["energy_absorbed_J"].values, expected)
    again = _sweep(cfg, store, specs, client, load_on=load_on)
    assert (again.n_skipped, again.n_done, again.n_failed) == (24, 0, 0)
    assert open_sweep(store).sizes["record"] == 22


@pytest.mark.parametrize("records_per_task", [1, 2])
def test_records_in_flight_stay_within_the_window(tmp_path, client, records_per_task):
    """Memory stays flat: the client reads a record only when fewer than ``window`` are out.

    With the client reading the records, a read happens just before its task is submitted;
    with a commit after every result, committed = results back. So at each read,
    reads so far − committed ≤ window.
    """
    from wectune.study.sweep_store import SweepStore

    cfg = default_config()
    store = tmp_path / "s.zarr"
    window = 6
    reads: list[int] = []
    in_flight: list[int] = []

    def counting_load(spec):
        reads.append(1)
        committed = 0
        if store.exists():
            committed = sum(g.n_committed for g in SweepStore(store, read_only=True).groups())
        in_flight.append(len(reads) - committed)
        return fake_load(spec)

    specs = [f"fake:{i}" for i in range(30) if i != 13]
    rep = _sweep(cfg, store, specs, client, load_fn=counting_load, window=window,
                 flush_records=1, load_on="client", records_per_task=records_per_task)
    assert rep.n_done == len(specs) and len(reads) == len(specs)
    assert max(in_flight) <= window
    assert max(in_flight) >= window - records_per_task  # the window is used, not starved


def test_changed_configuration_goes_to_its_own_group(tmp_path, client):
    import dataclasses

    cfg = default_config()
    store = tmp_path / "s.zarr"
    specs = [f"fake:{i}" for i in range(6)]
    _sweep(cfg, store, specs[:4], client)
    other = dataclasses.replace(cfg, dt_s=0.05)
    rep = _sweep(other, store, specs, client)
    assert len(rep.new_groups) == 1 and rep.groups_before != rep.groups
    summary = summarize_store(store)
    counts = sorted(g["records_done"] for g in summary["groups"])
    assert counts == [4, 6]                        # never mixed into one group
    # the first configuration again: only its two missing records are run
    rep = _sweep(cfg, store, specs, client)
    assert (rep.n_skipped, rep.n_done, rep.new_groups) == (4, 2, [])


def test_param_grid_crosses_parameters_with_records(tmp_path, client):
    cfg = default_config()
    grid_file = tmp_path / "grid.toml"
    grid_file.write_text("[FLL]\ngamma = [0.08, 0.32]\n[EKF]\nq_omega = [1e-5, 1e-4]\n")
    grid = load_param_grid(grid_file, cfg)
    assert len(grid) == 4
    assert {"FLL": {"gamma": 0.08}, "EKF": {"q_omega": 1e-4}} in grid
    store = tmp_path / "s.zarr"
    rep = _sweep(cfg, store, ["fake:1", "fake:2"], client, grid=grid)
    assert rep.n_done == 8 and len(rep.groups) == 4
    summary = summarize_store(store)
    by_params = {json.dumps(g["parameters"], sort_keys=True): g for g in summary["groups"]}
    g = by_params[json.dumps({"EKF": {"q_omega": 1e-4}, "FLL": {"gamma": 0.32}},
                             sort_keys=True)]
    fll = next(c for c in g["combinations"] if c["estimator"] == "FLL")
    energy = np.mean([np.sum(fake_load(s).elevation_m ** 2) for s in ("fake:1", "fake:2")])
    assert fll["energy_absorbed_J_mean"] == pytest.approx(energy * 1.32, rel=1e-12)


def test_param_grid_is_one_dataset_along_param(tmp_path, client):
    """``open_sweep`` stacks a grid's groups along ``param``, records matched by content;
    each point's values are its group's."""
    cfg = default_config()
    grid_file = tmp_path / "grid.toml"
    grid_file.write_text("[FLL]\ngamma = [0.08, 0.32, 0.5]\n")
    grid = load_param_grid(grid_file, cfg)
    store = tmp_path / "s.zarr"
    _sweep(cfg, store, ["fake:1", "fake:2", "fake:3"], client, grid=grid)
    ds = open_sweep(store)
    assert ds.sizes["param"] == 3 and ds.sizes["record"] == 3
    assert sorted(ds["FLL.gamma"].values.tolist()) == [0.08, 0.32, 0.5]
    assert ds["record_key"].dims == ("record",) and ds["start_time"].dims == ("record",)
    for name in ds["param"].values:
        one = open_sweep(store, group=str(name))
        for label in one["record"].values:
            np.testing.assert_array_equal(ds["energy_absorbed_J"].sel(param=name,
                                                                      record=label).values,
                                          one["energy_absorbed_J"].sel(record=label).values)
    assert open_sweep(store, group=str(ds["param"].values[0])).sizes.get("param") is None
    with pytest.raises(ConfigError, match="several configurations"):
        open_sweep(store, combine=False)


def test_a_grid_over_the_limit_is_refused_unless_asked(tmp_path, capsys):
    from wectune.study.sweep import MAX_GRID_POINTS, check_grid_size

    grid = tmp_path / "big.toml"
    # 17 x 17 = 289 points > 256
    values = ", ".join(f"{0.01 * (i + 1):.2f}" for i in range(17))
    grid.write_text(f"[FLL]\ngamma = [{values}]\n[EKF]\nq_omega = [{values}]\n")
    assert len(load_param_grid(grid, default_config())) == 289 > MAX_GRID_POINTS
    store = tmp_path / "s.zarr"
    assert main(["sweep", "builtin:S1", "--store", str(store), "--param-grid", str(grid)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "289 points" in err and "--allow-large-grid" in err
    assert not store.exists()                       # refused before anything was written
    check_grid_size([{}] * 289, allow_large_grid=True)   # asked for: accepted
    check_grid_size([{}] * MAX_GRID_POINTS)


def test_apply_grid_point_overrides_only_named_estimators():
    cfg = default_config()
    new = apply_grid_point(cfg, {"FLL": {"gamma": 0.5}})
    fll = next(e for e in new.estimators if e.name == "FLL")
    assert fll.params["gamma"] == 0.5
    assert new.content_hash() != cfg.content_hash()
    assert [e for e in new.estimators if e.name != "FLL"] == \
        [e for e in cfg.estimators if e.name != "FLL"]


@pytest.mark.parametrize("text, match", [
    ("[NOPE]\ngamma = [1.0]\n", "'NOPE': no estimator"),
    ("[FLL]\ngamma = 0.1\n", "'FLL.gamma': must be a non-empty array"),
    ("[FLL]\ngamma = []\n", "'FLL.gamma': must be a non-empty array"),
    ("[FLL]\ngamma = [0.1, 0.1]\n", "'FLL.gamma': values repeat"),
    ("[const-we]\nat = ['omega_p']\n", "constant-tuned baseline"),
    ("", "empty"),
    ("[FLL\n", "not valid TOML"),
])
def test_param_grid_errors_name_the_key(tmp_path, text, match):
    path = tmp_path / "grid.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=match) as info:
        load_param_grid(path, default_config())
    assert str(path) in str(info.value)


def test_param_grid_value_refused_by_estimator(tmp_path):
    path = tmp_path / "grid.toml"
    path.write_text("[FLL]\nno_such_parameter = [1.0]\n")
    with pytest.raises(ConfigError, match="FLL"):
        load_param_grid(path, default_config())


def test_cli_errors_are_one_line_exit_2(tmp_path, capsys):
    assert main(["sweep", "builtin:S1"]) == 2
    assert "--store" in capsys.readouterr().err
    assert main(["sweep", "--summary", str(tmp_path / "missing.zarr")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no such sweep store" in err
    grid = tmp_path / "g.toml"
    grid.write_text("[NOPE]\nx = [1]\n")
    assert main(["sweep", "builtin:S1", "--store", str(tmp_path / "s.zarr"),
                 "--param-grid", str(grid)]) == 2
    assert "NOPE" in capsys.readouterr().err
    assert main(["sweep", "builtin:S1", "--store", str(tmp_path / "s.zarr"),
                 "--window", "0"]) == 2
    assert main(["sweep", "builtin:S1", "--store", str(tmp_path / "s.zarr"),
                 "--records-per-task", "0"]) == 2
    assert "--records-per-task" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="records_per_task"):
        DaskExecutor(records_per_task=0)
    with pytest.raises(ConfigError, match="load_on"):
        run_sweep(default_config(), tmp_path / "t.zarr", ["fake:1"], load_on="nowhere")
    assert not (tmp_path / "t.zarr").exists()  # refused before anything was written


def test_cli_summary_table_and_json(tmp_path, client, capsys):
    store = tmp_path / "s.zarr"
    _sweep(default_config(), store, ["fake:1", "fake:13"], client)
    assert main(["sweep", "--summary", str(store), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert (data["records_done"], data["records_failed"]) == (1, 1)
    assert data["groups"][0]["failures"][0]["reason"].startswith("DataError: fake:13")
    assert main(["sweep", "--summary", str(store)]) == 0
    out = capsys.readouterr().out
    assert "records_done 1" in out and "mean CWR" in out and "fake:13" in out


def broken_task(task, cases, context, **kw):
    raise OSError("database volume not mounted on this worker")


def test_task_lost_by_the_cluster_is_not_stored_and_rerun_does_it(tmp_path, client):
    cfg = default_config()
    store = tmp_path / "s.zarr"
    rep = _sweep(cfg, store, ["fake:1", "fake:2"], client, task_fn=broken_task, retries=0)
    assert (rep.n_lost, rep.n_done, rep.n_failed) == (2, 0, 0)
    assert "database volume not mounted" in rep.lost[0]
    # groups are created by their first commit: nothing computed, no group
    from wectune.study.sweep_store import SweepStore

    assert SweepStore(store, create=False, read_only=True).groups() == []
    assert [p.name for p in store.iterdir()] == ["zarr.json"]
    assert summarize_store(store)["records_done"] == 0
    rep = _sweep(cfg, store, ["fake:1", "fake:2"], client)
    assert (rep.n_done, rep.n_skipped) == (2, 0)


def test_local_cluster_does_not_want_port_8787():
    """Another Dask (a notebook's dashboard, say) often holds 8787: ours takes a free port
    and stays quiet about it."""
    import socket
    import warnings

    from wectune.pipeline.executors import dask_client

    held = socket.socket()
    try:
        held.bind(("", 8787))
        held.listen()
    except OSError:
        pass  # already taken by someone else: the same situation
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", UserWarning)
            with dask_client(None, 1) as c:
                port = c.scheduler_info()["services"].get("dashboard")
                assert c.submit(sum, [1, 2]).result() == 3
    finally:
        held.close()
    assert port != 8787
