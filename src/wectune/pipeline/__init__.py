"""The per-record pipeline: one composition of the work done for a record, shared by every
command.

::

    record ──spectrum──▶ statistics ──He(ω)──▶ excitation force ──estimators──▶ ω̂(t)
        ──PTO law──▶ gains ──simulator──▶ metrics ──▶ per-record dataset (with units)

- :mod:`~wectune.pipeline.cases`: the vocabulary of a case (estimator spec, controller,
  force limit) and its parsers, for the CLI, the TOML configuration and the sweep grids;
- :mod:`~wectune.pipeline.context`: the body (database, radiation state-space, identity),
  loaded in one place;
- :mod:`~wectune.pipeline.record`: :func:`run_record`, the only composition of the stages;
- :mod:`~wectune.pipeline.schema`: every variable of the per-record dataset and its units;
- :mod:`~wectune.pipeline.identity`: the identity key of a result (record, cases, body, code);
- :mod:`~wectune.pipeline.tasks` and :mod:`~wectune.pipeline.executors`: one record's task,
  and the two backends that run many (a local process pool, a Dask cluster).

The drivers (``wectune simulate``, ``estimate``, ``study``, ``sweep``) build a
:class:`CaseSet` and call :func:`run_record` directly or through an executor.
"""
import importlib

#: Public name -> module: imported on first use, so that a command that needs only the
#: vocabulary (option parsing) does not import xarray, numba and scipy.
_EXPORTS = {
    "CONSTANT_TARGETS": "cases", "ESTIMATION_METHODS": "cases", "CaseSet": "cases",
    "ConstraintSpec": "cases", "EstimatorSpec": "cases", "estimator_spec": "cases",
    "parse_controller": "cases", "parse_estimator": "cases", "parse_fmax": "cases",
    "parse_param": "cases",
    "Context": "context", "context_of": "context", "load_context": "context",
    "code_hash": "identity", "configuration_key": "identity", "result_key": "identity",
    "RecordResult": "record", "capture_width_ratio": "record", "default_label": "record",
    "run_record": "record",
}

__all__ = list(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"wectune.pipeline.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module 'wectune.pipeline' has no attribute {name!r}")
