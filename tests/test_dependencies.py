"""Dependencies by use: the core installs what the study needs, each optional import names an
extra that provides it, and no test-only package is a core dependency."""
from __future__ import annotations

import importlib.metadata
import re
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
PROJECT = PYPROJECT["project"]
EXTRAS = PROJECT["optional-dependencies"]


def _name(requirement: str) -> str:
    """The normalised distribution name of a requirement string (``dask[distributed]>=1``)."""
    return re.sub(r"[-_.]+", "-", re.match(r"[A-Za-z0-9_.-]+", requirement).group(0)).lower()


def _extra_names(extra: str, seen: frozenset = frozenset()) -> set[str]:
    """Every distribution an extra installs, its wectune[...] references followed."""
    out = set()
    for req in EXTRAS[extra]:
        if _name(req) == "wectune":
            for inner in re.search(r"\[(.*)\]", req).group(1).split(","):
                inner = inner.strip()
                if inner not in seen:
                    out |= _extra_names(inner, seen | {extra})
        else:
            out.add(_name(req))
            # an extra of a dependency that is itself a distribution (dask[distributed])
            bracket = re.search(r"\[(.*)\]", req)
            if bracket:
                out |= {_name(x.strip()) for x in bracket.group(1).split(",")}
    return out


def _require_calls() -> list[tuple[str, str, str]]:
    """(file, module, extra) of every ``require("module", "extra", ...)`` in the package."""
    calls = []
    for path in sorted((ROOT / "src" / "wectune").rglob("*.py")):
        for module, extra in re.findall(r'require\(\s*"([\w.]+)",\s*"([\w-]+)"',
                                        path.read_text()):
            calls.append((path.name, module, extra))
    return calls


def test_every_optional_import_names_an_extra_that_installs_it():
    calls = _require_calls()
    assert len(calls) >= 5  # capytaine, distributed, zarr, emd, PyEMD at least
    providers = importlib.metadata.packages_distributions()
    for where, module, extra in calls:
        assert extra in EXTRAS, f"{where}: require({module!r}) names no extra {extra!r}"
        dists = providers.get(module.split(".")[0])
        if not dists:
            continue  # not installed here: nothing to map the module to
        names = {_name(d) for d in dists}
        assert names & _extra_names(extra), (where, module, extra, names)


@pytest.mark.parametrize("package", ["pytest", "hypothesis", "filterpy", "emd-signal",
                                     "psutil", "capytaine", "dask", "zarr", "emd", "mkdocs",
                                     "nbclient", "ipykernel"])
def test_no_test_or_optional_package_is_a_core_dependency(package):
    assert package not in {_name(r) for r in PROJECT["dependencies"]}


def test_the_test_extras_hold_every_optional_path():
    test = _extra_names("test")
    for extra in ("sweep", "bem", "emd", "qp", "bench", "docs"):
        assert _extra_names(extra) <= test, extra
    assert {"pytest", "nbclient", "ipykernel"} <= test
