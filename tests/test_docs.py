"""The documentation site: it builds in strict mode, and its generated reference pages say
what the code does (keys, defaults, estimators, parameters, controllers)."""
from __future__ import annotations

import dataclasses
import importlib.util
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HOOK = ROOT / "docs" / "_hooks" / "reference.py"


@pytest.fixture(scope="module")
def reference():
    pytest.importorskip("mkdocs", reason="the docs extra is not installed")
    spec = importlib.util.spec_from_file_location("wectune_docs_reference", HOOK)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _table_keys(page: str, section: str) -> dict[str, list[str]]:
    """Rows of the key table under a section heading: key -> its cells."""
    start = re.search(rf"^#+ `{re.escape(section)}`$", page, re.M).end()
    following = re.search(r"^#", page[start:], re.M)
    rows = {}
    for line in page[start:start + following.start() if following else None].splitlines():
        m = re.match(r"\| `([\w-]+)` \|", line)
        if m:
            rows[m.group(1)] = [c.strip() for c in line.strip("|").split(" | ")]
    return rows


def test_strict_build(tmp_path):
    pytest.importorskip("mkdocs", reason="the docs extra is not installed")
    pytest.importorskip("mkdocstrings")
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src") + os.pathsep
               + os.environ.get("PYTHONPATH", ""), NO_MKDOCS_2_WARNING="1")
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f",
                           str(ROOT / "mkdocs.yml"), "-d", str(tmp_path / "site")],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "WARNING" not in proc.stderr
    site = tmp_path / "site"
    for page in ("index.html", "user-guide/index.html", "physics/index.html",
                 "reference/configuration/index.html", "reference/estimators/index.html",
                 "reference/cli/index.html", "api/hydro/index.html"):
        assert (site / page).is_file(), page
    # the API reference is rendered from the docstrings, not left as a directive
    api = (site / "api" / "hydro" / "index.html").read_text()
    assert "load_database" in api and ":::" not in api


def test_every_key_of_the_default_configuration_is_documented(reference):
    from wectune.study.config import default_config_text

    page = reference.configuration_reference()
    text = default_config_text()
    data = tomllib.loads(text)
    # the commented-out keys of the shipped file are keys too (``# water_depth_m = 50.0``)
    commented = {}
    section = None
    for line in text.splitlines():
        header = re.match(r"^#?\s*\[\[?([\w-]+)\]?\]", line)
        if header:
            section = header.group(1)
        key = re.match(r"^#\s*([a-z_]+)\s*=", line)
        if key and section:
            try:  # a commented-out key = value line, not prose
                tomllib.loads(line.lstrip("#").split("#")[0])
            except tomllib.TOMLDecodeError:
                continue
            commented.setdefault(section, set()).add(key.group(1))
    for name, value in data.items():
        tables = value if isinstance(value, list) else [value]
        title = f"[[{name}]]" if isinstance(value, list) else f"[{name}]"
        documented = _table_keys(page, title)
        for table in tables:
            assert set(table) <= set(documented), (name, set(table) - set(documented))
    for name, keys in commented.items():
        title = f"[[{name}]]" if isinstance(data.get(name), list) else f"[{name}]"
        assert keys <= set(_table_keys(page, title)), (name, keys)


def test_documented_defaults_are_the_parsers(reference):
    """A configuration that leaves a key out gets the default the page shows."""
    from wectune.study.config import loads_config

    page = reference.configuration_reference()
    study = _table_keys(page, "[study]")
    cfg = loads_config('[records]\nspecs = ["builtin:S1"]\n[[estimators]]\nname = "E"\n'
                       'method = "ekf"\n[[constraints]]\nname = "u"\nfmax_N = "none"\n')
    for key in ("dt_s", "radiation_rel_tol", "mean_after_s", "database", "name"):
        shown = study[key][2].strip("`")
        expected = getattr(cfg, key)
        if isinstance(expected, str):
            assert shown == f'"{expected}"', key
        else:
            assert float(shown) == expected, key
    assert "absent" in study["characteristic_width_m"][2]
    assert study["characteristic_width_m"][3] == "m"


def test_every_estimator_parameter_is_documented_with_its_default(reference):
    from wectune.estimators import ESTIMATOR_NAMES, estimator_class

    page = reference.estimators_reference()
    for name in ESTIMATOR_NAMES:
        rows = _table_keys(page, name)
        config_class = estimator_class(name).config_class
        fields = dataclasses.fields(config_class)
        assert {f.name for f in fields} == set(rows), name
        for f in fields:
            shown = rows[f.name][2].strip("`")
            if f.default is None:
                assert shown == "none"
            elif isinstance(f.default, bool):
                assert shown == str(f.default).lower()
            elif isinstance(f.default, (int, float)):
                assert float(shown) == pytest.approx(f.default, rel=1e-5), (name, f.name)
            else:
                assert shown == f'"{f.default}"', (name, f.name)
            assert rows[f.name][4], f"{name}.{f.name} has no description"
    # units come from the names
    assert _table_keys(page, "fll")["omega0_rad_s"][3] == "rad/s"
    assert _table_keys(page, "hht")["pad_s"][3] == "s"


def test_every_controller_is_listed(reference):
    from wectune import control

    page = reference.estimators_reference()
    names = getattr(control, "ALL_CONTROLLERS", control.CONTROLLERS)
    section = page[page.index("## Controllers"):]
    for name in names:
        assert f"| `{name}` |" in section, name


def test_units_of_names_and_descriptions(reference):
    assert reference.units_of("omega_min_rad_s") == "rad/s"
    assert reference.units_of("damping_1_s") == "1/s"
    assert reference.units_of("fmax_N") == "N"
    assert reference.units_of("q_omega", "Process noise density of ω ((rad/s)²/s).") \
        == "(rad/s)²/s"
    assert reference.units_of("kappa", "SOGI damping gain κ (-); √2 gives") == "–"
    assert reference.units_of("r", "Measurement variance R (unit-amplitude input).") == ""
