"""The study end to end: records -> per-record runs -> results.nc, tables, figures, report.

:func:`run_study` is what ``wectune study`` calls. Output folder layout::

    <out>/
      report.html             self-contained report (figures embedded, claims vs this run)
      results.nc              record × estimator × controller × constraint (+ statistics)
      tables/table1_sea_states.csv, table2_frequencies.csv, metrics.csv
      figures/fig01_wave_spectra.png ... fig10_cumulative_energy.png
      provenance.json         version, database hash, record hashes, configuration, date
      study.toml              the configuration file as given (the resolved configuration,
                              with --records applied, is in provenance.json)
      summary.json            the --json summary

The folder appears complete or not at all (:mod:`wectune.study.outputs`).
"""
from __future__ import annotations

import datetime as _dt
import glob
import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

from wectune import locking
from wectune.errors import ConfigError, DataError
from wectune.io import write_text_atomic
from wectune.pipeline.executors import Job, LocalExecutor, Progress
from wectune.pipeline.outcome import RecordOutcome
from wectune.pipeline.record import default_label
from wectune.pipeline.schema import make_unique
from wectune.pipeline.tasks import RecordTask, ResultCache
from wectune.study import outputs as run_folders
from wectune.study.config import StudyConfig, config_to_json


@dataclass
class StudyOutput:
    """What a study run wrote and measured."""

    folder: Path
    paths: dict
    summary: dict
    claims: list
    skipped: list = field(default_factory=list)
    elapsed_s: float = 0.0
    note: str = ""


# ---------------------------------------------------------------------------------------------
# records


def _expand_path(path: str, pattern: str, block_length_s: float) -> list[str]:
    """Record specs in a file or folder: one per block of each file."""
    p = Path(path)
    if any(ch in path for ch in "*?[") and not p.exists():
        files = [Path(f) for f in sorted(glob.glob(path))]
        if not files:
            raise ConfigError(f"records: pattern {path!r} matches no file")
        return [s for f in files for s in _file_blocks(f, block_length_s)]
    if p.is_dir():
        files = sorted(f for f in p.glob(pattern) if f.is_file() and not f.name.startswith("."))
        files = [f for f in files if _looks_like_record(f)]
        if not files:
            raise ConfigError(f"records: folder {p} holds no record file matching {pattern!r}")
        return [s for f in files for s in _file_blocks(f, block_length_s)]
    if p.is_file():
        return _file_blocks(p, block_length_s)
    raise ConfigError(f"records: {path} does not exist")


def _looks_like_record(path: Path) -> bool:
    """The waves stage's one rule of which files are records (:func:`wectune.waves.readers.
    is_record_file`): the summary and documentation files beside buoy records are not."""
    from wectune.waves.readers import is_record_file

    return is_record_file(path)


def _file_blocks(path: Path, block_length_s: float) -> list[str]:
    """Specs of the blocks of one file (``path#block=N``), as the waves stage lists them.

    Blocks that quality control refuses are kept: loading them fails with the reason, and the
    study reports them as skipped instead of leaving them out silently. A trailing piece
    shorter than a block has no spec and is not a record.
    """
    from wectune.waves.readers import block_specs

    return [spec for spec, _ in block_specs(str(path), block_s=block_length_s)]


def resolve_records(cfg: StudyConfig) -> list[str]:
    """Every record spec of the study, in order (specs first, then paths)."""
    from wectune.waves.specs import check_spec

    specs = list(cfg.records.specs)
    for spec in specs:
        check_spec(spec)  # a bad option or a missing file fails before any work starts
    for path in cfg.records.paths:
        specs.extend(_expand_path(path, cfg.records.pattern, cfg.records.block_length_s))
    if cfg.records.max_records is not None:
        specs = specs[: cfg.records.max_records]
    if not specs:
        raise ConfigError(f"{cfg.source}: the study has no records")
    return specs


def unique_labels(specs: list[str]) -> list[str]:
    """Sea-state labels of the specs, made unique by a numeric suffix."""
    return make_unique([default_label(spec) for spec in specs])


def _detail_labels(cfg: StudyConfig, labels: list[str]) -> set[str]:
    wanted = list(cfg.outputs.figure_sea_states)
    if not wanted:
        wanted = [s for s in labels if s != cfg.outputs.two_wave][:2]
    chosen = {s for s in wanted if s in labels}
    if cfg.outputs.two_wave in labels:
        chosen.add(cfg.outputs.two_wave)
    return chosen


# ---------------------------------------------------------------------------------------------
# provenance


def _git_commit() -> str | None:
    """The git commit of wectune's source tree, when it is a checkout (else None)."""
    import subprocess

    import wectune

    root = Path(wectune.__file__).resolve().parent
    try:
        out = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=5, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def _provenance(cfg: StudyConfig, ctx, jobs: list[Job], outcomes: dict, n_jobs: int,
                elapsed_s: float, started: str, configuration_key: str) -> dict:
    from wectune import __version__
    from wectune.pipeline.identity import code_hash

    records = []
    for job in jobs:
        o = outcomes.get(id(job))
        if o is None or not o.ok:
            continue
        records.append({"label": job.task.label, "spec": job.task.spec,
                        "source": o.info.get("record_source"), "sha256": o.key,
                        "duration_s": o.info.get("record_duration_s"),
                        "fs_hz": o.info.get("record_fs_hz"), "cached": o.cached})
    from wectune.study.report import package_versions

    packages = package_versions()
    return {
        "study_name": cfg.name,
        "wectune_version": __version__,
        "git_commit": _git_commit(),
        "code_sha256": code_hash(),
        "date_utc": started,
        "elapsed_s": elapsed_s,
        "jobs": n_jobs,
        "configuration_source": cfg.source,
        "configuration_sha256": cfg.content_hash(),
        "result_configuration_key": configuration_key,
        "configuration": json.loads(config_to_json(cfg)),
        "database": cfg.database,
        "database_sha256": ctx.database_hash,
        "characteristic_width_m": ctx.characteristic_width_m,
        "characteristic_width_source": ctx.characteristic_width_source,
        "radiation_state_space": {"order": int(ctx.rss.order),
                                  "fit_error": float(ctx.rss.fit_error)},
        "records": records,
        "python_packages": packages,
    }


def _results_attrs(prov: dict) -> dict:
    return {
        "title": prov["study_name"],
        "wectune_version": prov["wectune_version"],
        "date_utc": prov["date_utc"],
        "database_sha256": prov["database_sha256"],
        "characteristic_width_m": prov["characteristic_width_m"],
        "characteristic_width_source": prov["characteristic_width_source"],
        "configuration_sha256": prov["configuration_sha256"],
        "code_sha256": prov["code_sha256"],
        "git_commit": prov["git_commit"] or "",
        "configuration": json.dumps(prov["configuration"], sort_keys=True),
        "record_hashes": json.dumps({r["label"]: r["sha256"] for r in prov["records"]}),
        "conventions": "absorbed energy = integral of -f_damping * velocity dt; CWR = P/(w "
                       "P_wave) with w = characteristic_width_m; p2a = max|p|/P; "
                       "reactive_ratio = net reactive / absorbed",
    }


# ---------------------------------------------------------------------------------------------
# the study


def default_jobs() -> int:
    """Worker processes by default: every core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


def run_study(cfg: StudyConfig, out: str | os.PathLike, *, jobs: int | None = None,
              use_cache: bool = True, overwrite: bool = False, progress: bool = True,
              config_text: str | None = None) -> StudyOutput:
    """Run a study and write its outputs (see the module docstring).

    Parameters
    ----------
    cfg : StudyConfig
    out : path
        Output folder. If it already holds results, a new folder beside it is used unless
        ``overwrite``.
    jobs : int, optional
        Worker processes (default: all cores).
    use_cache : bool
        Reuse per-record results cached by earlier runs with identical inputs and code.
    overwrite : bool
        Replace the previous run in ``out`` (after this one is complete).
    progress : bool
        Show a progress bar on stderr.
    config_text : str, optional
        The configuration's source text, copied to ``study.toml``.

    Raises
    ------
    ConfigError, DataError
        Bad configuration, no usable record, unreadable database.
    """
    from wectune.pipeline.identity import configuration_key

    start = time.perf_counter()
    started = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    jobs = default_jobs() if jobs is None else jobs
    if jobs < 1:
        raise ConfigError(f"--jobs must be >= 1, got {jobs}")
    specs = resolve_records(cfg)
    labels = unique_labels(specs)
    detail = _detail_labels(cfg, labels)
    # Loaded here, before the workers fork, so that they inherit it.
    ctx_spec = cfg.context_spec
    ctx = ctx_spec.load()
    cases = cfg.cases
    from wectune.pipeline.context import check_water_depth

    check_water_depth(cases.water_depth_m, ctx.db)
    ckey = configuration_key(cases, ctx)
    work = [Job(RecordTask(spec=s, label=l, detail=l in detail), cases, ctx_spec, ckey)
            for s, l in zip(specs, labels)]

    import wectune.study.figures  # noqa: F401  (imported before the workers fork)

    # One run at a time into ``out``: a second study refuses, naming this one.
    lock = locking.acquire(out, "wectune study", what=f"--out {out}")
    try:
        run = run_folders.plan_run_folder(out, overwrite=overwrite, lock=lock)
    except BaseException:
        lock.release()
        raise
    # more processes than cores or records only adds start-up and memory
    executor = LocalExecutor(min(jobs, default_jobs(), max(len(work), 1)),
                             cache=ResultCache() if use_cache else None)
    try:
        executor.start()
        outcomes: dict[int, RecordOutcome] = {}
        n_cases = len(cases.estimators) * len(cases.controllers) * len(cases.constraints)
        with Progress(progress, len(work),
                      f"study ({n_cases} cases per record, {jobs} processes)") as bar:
            def done(job: Job, outcome: RecordOutcome) -> None:
                outcomes[id(job)] = outcome
                bar.advance(not outcome.ok)

            executor.run(work, done)
        result = _write_outputs(cfg, ctx, work, outcomes, run.staging, jobs, start, started,
                                config_text, ckey, executor)
        executor.stop()
        final = run_folders.commit_run_folder(run)
    except BaseException:
        executor.stop(abort=True)
        run_folders.abandon_run_folder(run)
        raise
    finally:
        lock.release()
    result.paths = {k: _rebase(v, run.staging, final) for k, v in result.paths.items()}
    result.folder = final
    result.note = run.note
    return result


def _rebase(value, old: Path, new: Path):
    if isinstance(value, dict):
        return {k: _rebase(v, old, new) for k, v in value.items()}
    return str(new / Path(value).relative_to(old))


def _write_outputs(cfg, ctx, work: list[Job], outcomes: dict, folder: Path, jobs, start,
                   started, config_text, ckey, executor=None) -> StudyOutput:
    from wectune.study.claims import evaluate_claims
    from wectune.study.figures import make_figures
    from wectune.study.report import write_report
    from wectune.study.results import (check_results, stack_records, summary, write_results,
                                       write_tables)

    ordered = [(job, outcomes[id(job)]) for job in work]
    ok = [(job, o) for job, o in ordered if o.ok]
    skipped = [{"record": job.task.spec, "reason": o.reason} for job, o in ordered if not o.ok]
    if not ok:
        reasons = "; ".join(f"{s['record']}: {s['reason']}" for s in skipped[:3])
        raise DataError(f"no record of the study could be run ({reasons})")
    ds = stack_records([o.to_dataset() for _, o in ok], [job.task.label for job, _ in ok])
    problems = check_results(ds)
    if problems:  # a finite-or-flagged metric is the contract of results.nc
        raise RuntimeError("inconsistent study results: " + "; ".join(problems))
    claims = evaluate_claims(ds, two_wave=cfg.outputs.two_wave)
    paths: dict = {}
    figures: dict = {}
    details = {job.task.label: o.detail for job, o in ok if o.detail is not None}
    if cfg.outputs.figures:
        figures = make_figures(ds, {}, details, folder / "figures",
                               two_wave=cfg.outputs.two_wave,
                               window_s=cfg.outputs.timeseries_window_s, executor=executor)
        paths["figures"] = figures
    if cfg.outputs.tables:
        paths["tables"] = write_tables(ds, folder / "tables")
    summ = summary(ds)
    elapsed = time.perf_counter() - start
    prov = _provenance(cfg, ctx, work, outcomes, jobs, elapsed, started, ckey)
    prov["skipped_records"] = skipped
    ds.attrs.update(_results_attrs(prov))
    write_results(ds, folder / "results.nc")
    paths["results"] = str(folder / "results.nc")
    text = config_text if config_text is not None else None
    if text is None:
        from wectune.study.config import default_config_text
        text = default_config_text() if cfg.source == "default" else None
    if text is not None:
        write_text_atomic(folder / "study.toml", text)
        paths["configuration"] = str(folder / "study.toml")
    claims_data = [c.as_dict() for c in claims]
    write_text_atomic(folder / "summary.json", _dumps(
        {"sea_states": summ, "claims": claims_data}))
    paths["summary"] = str(folder / "summary.json")
    if cfg.outputs.report:
        # the report's run time covers everything up to the report itself
        prov["elapsed_s"] = time.perf_counter() - start
        paths["report"] = write_report(folder / "report.html", ds, claims, figures, prov,
                                       skipped, details=details,
                                       two_wave=cfg.outputs.two_wave,
                                       window_s=cfg.outputs.timeseries_window_s)
    prov["elapsed_s"] = time.perf_counter() - start
    # provenance.json last: its presence marks the folder as a complete run
    write_text_atomic(folder / run_folders.MARKER,
                      _dumps(prov))
    paths["provenance"] = str(folder / run_folders.MARKER)
    return StudyOutput(folder=folder, paths=paths, summary=summ, claims=claims_data,
                       skipped=skipped, elapsed_s=prov["elapsed_s"])


def _clean(value):
    """JSON-safe copy: numpy scalars to Python, NaN/inf to None (JSON has no NaN)."""
    import math

    import numpy as np

    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    return str(value)


def _dumps(value) -> str:
    return json.dumps(_clean(value), indent=2) + "\n"
