"""Identity of a result: which record, which cases, which body, which code.

A per-record result is determined by four things, and its identity key is made of exactly
those: the record's content hash (:meth:`SeaRecord.content_hash`, elevation and rate), the
case set (:meth:`CaseSet.content_hash`), the body (:meth:`Context.identity`: database content,
state-space tolerance, characteristic width) and the code (:func:`code_hash`: wectune's source
files and the versions of the numerical libraries). The study's local cache and the sweep
store both key results this way: a sweep group holds one (cases, body, code) identity, and
its records are keyed by their content hash inside it. Any change of code gives new keys, so
no result outlives the code that computed it and no store mixes results of two versions.
"""
from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

_CODE_HASH: str | None = None


def code_hash() -> str:
    """sha256 over wectune's source files and the numerical libraries' versions."""
    global _CODE_HASH
    if _CODE_HASH is None:
        import wectune

        h = hashlib.sha256()
        root = Path(wectune.__file__).parent
        for path in sorted(root.rglob("*.py")):
            h.update(str(path.relative_to(root)).encode())
            h.update(path.read_bytes())
        for name in ("numpy", "scipy", "xarray", "numba", "emd"):
            try:
                module = sys.modules.get(name) or __import__(name)
                version = getattr(module, "__version__", "?")
            except ImportError:  # an optional library (emd): no result used it
                version = "not installed"
            h.update(f"{name}={version}".encode())
        _CODE_HASH = h.hexdigest()
    return _CODE_HASH


def configuration_key(cases, context, code: str | None = None) -> str:
    """Key of everything but the record: cases, body and code (a sweep group's name)."""
    text = json.dumps({"cases": cases.content_hash(), "body": context.identity(),
                       "code": code if code is not None else code_hash()}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def result_key(record_hash: str, configuration: str, *, label: str = "",
               detail: bool = False) -> str:
    """Key of one record's result under a configuration key (the local cache's file name).

    The label and whether the figures' time series are included change what is stored with
    the numbers (not the numbers), so they are part of a cached result's key.
    """
    text = "|".join([record_hash, configuration, label, str(bool(detail))])
    return hashlib.sha256(text.encode()).hexdigest()
