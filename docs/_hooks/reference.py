"""MkDocs hook: the reference pages, generated at build time from wectune's own definitions.

Nothing here lists a key, an estimator, a parameter or a controller by hand:

* the configuration reference traces the study configuration's own parsers
  (``wectune.study.config._parse_<section>`` for every section of ``_TOP_LEVEL``): each key a
  parser reads, its type, default and bounds are recorded as the parser asks for them, and its
  description comes from the numpydoc ``Attributes`` of the dataclass the section fills;
* the estimator reference walks :data:`wectune.estimators.ESTIMATOR_NAMES` and each
  estimator's ``config_class`` (dataclass fields, defaults, numpydoc ``Parameters``), and the
  constant tuning's targets from :mod:`wectune.pipeline.cases`;
* the controller reference lists the controller names :mod:`wectune.control` exports, with
  the module's own description of the laws;
* the command-line reference is each command's ``--help``;
* the API reference is one mkdocstrings page per subpackage of ``wectune``.

A definition that cannot be traced fails the build (and so ``tests/test_docs.py``).
"""
from __future__ import annotations

import dataclasses
import importlib
import inspect
import math
import pkgutil
import re
import typing
from unittest import mock

from mkdocs.structure.files import File

# ---------------------------------------------------------------------------------------------
# numpydoc sections and units

_UNIT_SUFFIXES = (
    ("_1_s", "1/s"), ("_rad_s", "rad/s"), ("_N_s_per_m", "N s/m"), ("_N_per_m", "N/m"), ("_W_per_m", "W/m"),
    ("_kg_m3", "kg/m³"), ("_m_s2", "m/s²"), ("_m_s", "m/s"), ("_m2", "m²"), ("_kg", "kg"),
    ("_hz", "Hz"), ("_deg", "°"), ("_rad", "rad"), ("_N", "N"), ("_W", "W"), ("_J", "J"),
    ("_m", "m"), ("_s", "s"),
)


_UNIT_TOKEN = re.compile(r"(?<![\w])(s|m|N|W|J|kg|rad|Hz|-)(?![\w])")


def units_of(name: str, description: str = "") -> str:
    """The unit of a parameter: the one its name carries in its suffix (``omega_min_rad_s``
    -> rad/s), else the first parenthesised unit of its description (``(1/s)``, ``(-)``),
    else ""."""
    for suffix, unit in _UNIT_SUFFIXES:
        if name.endswith(suffix):
            return unit
    for group in _parenthesised(description):
        if (len(group) <= 16 and re.fullmatch(r"[-\w/()²³·*^ π]+", group)
                and _UNIT_TOKEN.search(group)):
            return "–" if group.strip() == "-" else group
    return ""


def _parenthesised(text: str) -> list[str]:
    """The contents of the outermost balanced parentheses of ``text``, in order."""
    out, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        if ch == "(":
            if depth == 0:
                start = i + 1
            depth += 1
        elif ch == ")" and depth:
            depth -= 1
            if depth == 0:
                out.append(text[start:i])
    return out


def rst_to_md(text: str) -> str:
    """Inline reStructuredText of a docstring as Markdown (literals and roles)."""
    text = re.sub(r":(?:func|class|data|meth|mod|attr|obj):`~?([^`]+)`",
                  lambda m: f"`{m.group(1)}`", text)
    return text.replace("``", "`")


def numpydoc_section(doc: str | None, *titles: str) -> dict[str, tuple[str, str, int]]:
    """``name -> (type, description, n)`` of a numpydoc section (``Parameters``,
    ``Attributes``), ``n`` the number of fields the entry names (``a, b : float`` gives each of
    them the same text and n = 2)."""
    text = inspect.cleandoc(doc or "")
    lines = text.splitlines()
    out: dict[str, tuple[str, str, int]] = {}
    i = 0
    while i < len(lines) - 1:
        if lines[i].strip() in titles and set(lines[i + 1].strip()) == {"-"}:
            i += 2
            current: list[str] | None = None
            names: list[str] = []
            kind = ""
            while i < len(lines):
                line = lines[i]
                if i + 1 < len(lines) and line.strip() and set(lines[i + 1].strip()) == {"-"}:
                    break  # the next section
                if line and not line[0].isspace():
                    if current is not None:
                        for n in names:
                            out[n] = (kind, " ".join(current).strip(), len(names))
                    head, _, kind = line.partition(" : ")
                    names = [n.strip() for n in head.split(",") if n.strip()]
                    kind = kind.strip()
                    current = []
                elif current is not None:
                    current.append(line.strip())
                i += 1
            if current is not None:
                for n in names:
                    out[n] = (kind, " ".join(current).strip(), len(names))
            continue
        i += 1
    return out


def _md_cell(text: str) -> str:
    return rst_to_md(str(text)).replace("|", "\\|").replace("\n", " ")


def _value(value) -> str:
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isinf(value):
            return "inf"
        return f"{value:g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) if not isinstance(v, str) else f'"{v}"'
                               for v in value) + "]"
    if isinstance(value, str):
        return f'"{value}"'
    return repr(value)


# ---------------------------------------------------------------------------------------------
# the configuration: traced from its parsers


class _EveryKey(dict):
    """A TOML table that claims to have every key (so conditional keys are read too)."""

    def __contains__(self, key) -> bool:
        return True


_KIND = {float: "number", int: "integer", str: "string", bool: "true/false", list: "array",
         dict: "table"}
_SAMPLE = {float: 1.0, int: 1, str: "x", bool: True, list: [], dict: {}}


def _trace_section(config, section: str, table) -> dict[str, dict]:
    """Run one section parser on ``table``, recording every key it reads."""
    seen: dict[str, dict] = {}
    checker = config._Checker
    real_get, real_positive, real_strings = checker.get, checker.positive, checker.strings

    def get(self, name, kind, default=..., *, allow=None):
        entry = seen.setdefault(name, {"kind": kind, "default": default, "allow": allow})
        entry.update(kind=kind, default=default, allow=allow)
        self.used.add(name)
        if default is not ... and default is not None:
            return default
        return _SAMPLE[kind]

    def positive(self, name, default=..., *, upper=None):
        value = get(self, name, float, default)
        seen[name]["positive"] = True
        seen[name]["upper"] = upper
        return value if isinstance(value, float) and value > 0 else 1.0

    def strings(self, name, default=...):
        value = get(self, name, list, default)
        seen[name]["strings"] = True
        return tuple(value)

    parser = getattr(config, f"_parse_{section}")
    first = next(iter(inspect.signature(parser).parameters))
    args = [table if first == "table" else [table], "configuration"]
    if "base" in inspect.signature(parser).parameters:
        args.append(None)
    with mock.patch.object(checker, "get", get), \
            mock.patch.object(checker, "positive", positive), \
            mock.patch.object(checker, "strings", strings):
        try:
            parser(*args)
        except Exception:  # noqa: BLE001 - the probe's values need not make a valid study
            pass
    assert (checker.get, checker.positive, checker.strings) == (real_get, real_positive,
                                                                 real_strings)
    return seen


def _section_class(config, section: str):
    """The dataclass whose fields a section fills (for the keys' descriptions)."""
    parser = getattr(config, f"_parse_{section}")
    match = re.search(r":class:`~?([\w.]+)`", parser.__doc__ or "")
    if match:
        path = match.group(1)
        if "." in path:
            module, _, name = path.rpartition(".")
            return getattr(importlib.import_module(module), name)
        return getattr(config, path)
    hints = typing.get_type_hints(config.StudyConfig)
    if section in hints:
        for arg in (hints[section], *typing.get_args(hints[section])):
            if dataclasses.is_dataclass(arg):
                return arg
            for inner in typing.get_args(arg):
                if dataclasses.is_dataclass(inner):
                    return inner
    return config.StudyConfig if section == "study" else None


def configuration_reference() -> str:
    from wectune.study import config

    out = [
        "# Configuration reference",
        "",
        "Every key a study configuration (TOML) may hold, as `wectune.study.config` reads it: "
        "this page is generated from the parsers themselves at build time, so it cannot "
        "disagree with them. An unknown key, a value of the wrong type or an impossible "
        "value is refused with the file and the key named (`wectune: error: ...`, exit 2). "
        "Relative paths are resolved against the configuration file's folder. "
        "`wectune study --init my_study.toml` writes the shipped default, with comments.",
        "",
        "Units are SI and are carried by the key's name (`dt_s` in s, `fmax_N` in N, "
        "`omega_min_rad_s` in rad/s).",
        "",
    ]
    default_doc = config.default_config_text()
    for section in config._TOP_LEVEL:
        parser = getattr(config, f"_parse_{section}", None)
        if parser is None:
            raise RuntimeError(f"no parser _parse_{section} for the configuration section "
                               f"[{section}]")
        array = next(iter(inspect.signature(parser).parameters)) != "table"
        cls = _section_class(config, section)
        descriptions = {}
        if cls is not None:
            descriptions = numpydoc_section(cls.__doc__, "Attributes", "Parameters")
        title = f"[[{section}]]" if array else f"[{section}]"
        out += [f"## `{title}`", ""]
        if parser.__doc__:
            out += [rst_to_md(inspect.cleandoc(parser.__doc__).split("\n\n")[0]), ""]
        if cls is not None and cls.__doc__ and section != "study":
            out += [rst_to_md(inspect.cleandoc(cls.__doc__).split("\n\n")[0]
                              .replace("\n", " ")), ""]
        note = toml_comments(default_doc).get(section, {})
        if note.get(""):
            out += ["From the shipped default configuration:", "",
                    "> " + rst_to_md(note[""]), ""]
        if array:
            out += [f"An array of tables: repeat `[[{section}]]` once per entry.", ""]
        if not f"[{section}]" in default_doc and not f"[[{section}]]" in default_doc:
            out += ["Optional: the shipped default has no such section.", ""]
        full = _trace_section(config, section, _EveryKey())
        if full:
            plain = _trace_section(config, section, {})
            for key, comment in note.items():
                if key and key not in descriptions:
                    descriptions[key] = ("", comment, 1)
            if section == "control":
                descriptions.setdefault("controllers", ("", "The PTO laws of the study, some of "
                                        + ", ".join(f"`{c}`" for c in _controllers()) + ".", 1))
            rows = [_key_row(name, entry, name in plain, descriptions)
                    for name, entry in full.items()]
        elif cls is not None:
            # a section that is a dataclass's own fields (the observer's configuration)
            rows = _dataclass_rows(cls)
        else:
            raise RuntimeError(f"[{section}]: its parser reads no key and fills no dataclass")
        out += ["| key | type | default | units | meaning |", "|---|---|---|---|---|"]
        out += rows
        out.append("")
        if section == "estimators":
            out += ["`method` is one of " + ", ".join(
                f"`{m}`" for m in _estimation_methods()) + ". Each estimator's `params` are "
                "listed in [Estimators and controllers](estimators.md).", ""]
        if section == "control":
            out += ["The controllers are listed in "
                    "[Estimators and controllers](estimators.md#controllers).", ""]
    return "\n".join(out) + "\n"


def _controllers() -> tuple[str, ...]:
    from wectune import control

    return tuple(getattr(control, "ALL_CONTROLLERS", None) or control.CONTROLLERS)


def toml_comments(text: str) -> dict[str, dict[str, str]]:
    """Comments of a TOML text: ``section -> {"": the comment block above its header, key: the
    comment after the key's value}``."""
    out: dict[str, dict[str, str]] = {}
    block: list[str] = []
    section = ""
    for raw in text.splitlines():
        line = raw.strip()
        header = re.fullmatch(r"\[\[?([\w-]+)\]?\](\s*#.*)?", line)
        if header:
            section = header.group(1)
            entry = out.setdefault(section, {})
            if block and "" not in entry:
                entry[""] = " ".join(block)
            block = []
        elif line.startswith("#"):
            block.append(line.lstrip("#").strip())
        elif "=" in line and section:
            key = line.split("=", 1)[0].strip()
            if "#" in line:
                out.setdefault(section, {}).setdefault(key, line.split("#", 1)[1].strip())
            block = []
        else:
            block = []
    return out


def _estimation_methods():
    from wectune.pipeline.cases import ESTIMATION_METHODS

    return ESTIMATION_METHODS


def _key_row(name: str, entry: dict, always_read: bool, descriptions: dict) -> str:
    kind = _KIND[entry["kind"]]
    if entry.get("strings"):
        kind = "array of strings"
    if entry.get("positive"):
        kind = "number > 0" + (f", ≤ {entry['upper']:g}" if entry.get("upper") else "")
    if entry.get("allow"):
        kind += " or " + " or ".join(f'"{a}"' for a in entry["allow"])
    default = entry["default"]
    if default is ...:
        shown = "required" if always_read else "absent: see meaning"
    elif default is None:
        shown = "absent: see meaning"
    else:
        shown = f"`{_value(default)}`"
    _, text, shared = descriptions.get(name, ("", "", 1))
    if not text and name in ("enabled",):
        text = "Compute the section's results at all (false: as if the section were absent)."
    unit = units_of(name, text if shared == 1 else "")
    return f"| `{name}` | {kind} | {shown} | {unit} | {_md_cell(text)} |"


def _dataclass_rows(cls) -> list[str]:
    """Key rows of a section that is a dataclass's fields (the observer's configuration)."""
    docs = numpydoc_section(cls.__doc__, "Attributes", "Parameters")
    rows = []
    for f in dataclasses.fields(cls):
        if f.default is not dataclasses.MISSING:
            default = f"`{_value(f.default)}`"
        elif f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
            default = f"`{_value(f.default_factory())}`"  # type: ignore[misc]
        else:
            default = "required"
        kind, text, shared = docs.get(f.name, (str(f.type), "", 1))
        rows.append(f"| `{f.name}` | {_md_cell(kind or f.type)} | {default} | "
                    f"{units_of(f.name, text if shared == 1 else '')} | {_md_cell(text)} |")
    return rows


# ---------------------------------------------------------------------------------------------
# estimators and controllers


def estimators_reference() -> str:
    from wectune import estimators
    from wectune.pipeline import cases

    out = [
        "# Estimators and controllers",
        "",
        "Generated at build time from the estimators' configuration classes and the control "
        "module. An estimator's parameters are given as `--param k=v` on the command line "
        "(`wectune simulate ... --estimator fll --param gamma=0.2`), as `params = {...}` in a "
        "study's `[[estimators]]` table, or as a table of arrays in a sweep's parameter grid. "
        "An unknown parameter or an invalid value is refused with the valid ones named.",
        "",
        "## Estimators",
        "",
    ]
    for name in estimators.ESTIMATOR_NAMES:
        cls = estimators.estimator_class(name)
        config_class = cls.config_class
        summary = inspect.cleandoc(cls.__doc__ or "").split("\n\n")[0].replace("\n", " ")
        causal = getattr(cls, "causal", None)
        out += [f"### `{name}`", "", rst_to_md(summary), ""]
        if causal is not None:
            out += [f"Causal (can run with `information = \"observed\"`): "
                    f"{'yes' if name in cases.CAUSAL_METHODS else 'no'}.", ""]
        out += [f"Parameters (`{config_class.__module__}.{config_class.__name__}`):", ""]
        docs = numpydoc_section(config_class.__doc__, "Parameters", "Attributes")
        out += ["| parameter | type | default | units | meaning |", "|---|---|---|---|---|"]
        for f in dataclasses.fields(config_class):
            default = f.default if f.default is not dataclasses.MISSING else None
            kind, text, shared = docs.get(f.name, ("", "", 1))
            if not text:
                raise RuntimeError(f"{config_class.__name__}.{f.name} has no description in "
                                   "the class docstring's Parameters section")
            out.append(f"| `{f.name}` | {_md_cell(kind or str(f.type))} | "
                       f"`{_value(default)}` | {units_of(f.name, text if shared == 1 else '')} "
                       f"| {_md_cell(text)} |")
        out.append("")
    out += [
        f"### `{cases.CONSTANT_METHOD}`",
        "",
        "No estimator: the PTO is tuned to one frequency of the record for the whole run, "
        "either a statistic of the record (`at`) or a fixed `value_rad_s` (rad/s). On the "
        "command line: `--estimator const:<target>` or `const:<rad/s>`.",
        "",
        "| `at` | short form |", "|---|---|",
    ]
    aliases = {v: k for k, v in cases.CONSTANT_ALIASES.items()}
    for target in cases.CONSTANT_TARGETS:
        short = aliases.get(target)
        out.append(f"| `{target}` | {f'`const:{short}`' if short else ''} |")
    out += ["", "## Controllers", ""]
    from wectune import control

    names = _controllers()
    saturation = getattr(control, "SATURATION", {})
    out += ["A study's `[control] controllers` and the command line's `--controller` take "
            "these names (any case). A controller's limits are the case's: the force limit "
            "`fmax_N` of its `[[constraints]]` entry (`--fmax`) and, where a law uses one, "
            "the stroke limit.", ""]
    head = "| controller | in the default study |" + (" force saturation |" if saturation else "")
    out += [head, "|---|---|" + ("---|" if saturation else "")]
    for name in names:
        default = "yes" if name in control.CONTROLLERS else "no"
        out.append(f"| `{name}` | {default} |" + (f" {saturation.get(name, '')} |"
                                                  if saturation else ""))
    out += ["", "The laws, as `wectune.control.pto` defines them:", ""]
    out += [rst_to_md(inspect.cleandoc(importlib.import_module("wectune.control.pto").__doc__
                                       or "")), ""]
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------------------------------------
# command line and API


def cli_reference() -> str:
    import click
    import typer

    from wectune.cli import app

    command = typer.main.get_command(app)
    ctx = click.Context(command, info_name="wectune")
    out = ["# Command line", "",
           "Each command's `--help`, generated at build time. User mistakes give one line on "
           "stderr and exit code 2.", ""]
    for name in command.list_commands(ctx):
        sub = command.get_command(ctx, name)
        # plain click help (typer's rich help prints to the terminal instead of returning)
        with mock.patch.object(typer.core, "HAS_RICH", False), \
                click.Context(sub, info_name=name, parent=ctx, terminal_width=100,
                              max_content_width=100) as sub_ctx:
            text = sub.get_help(sub_ctx)
        text = re.sub(r"\x1b\[[0-9;]*m", "", text)
        out += [f"## `wectune {name}`", "", "```text", text.rstrip(), "```", ""]
    return "\n".join(out) + "\n"


def api_pages() -> dict[str, str]:
    import wectune

    pages = {}
    index = ["# API reference", "",
             "Generated from the docstrings (numpydoc, units in the names) of every subpackage "
             "of `wectune`.", ""]
    for info in sorted(pkgutil.iter_modules(wectune.__path__), key=lambda m: m.name):
        if info.name.startswith("_") or info.name in ("cli", "data"):
            continue
        name = f"wectune.{info.name}"
        pages[f"api/{info.name}.md"] = (f"# `{name}`\n\n::: {name}\n    options:\n"
                                        "      show_submodules: true\n")
        index.append(f"- [`{name}`]({info.name}.md)")
    pages["api/index.md"] = "\n".join(index) + "\n"
    return pages


def generated_pages() -> dict[str, str]:
    pages = {"reference/configuration.md": configuration_reference(),
             "reference/estimators.md": estimators_reference(),
             "reference/cli.md": cli_reference()}
    pages.update(api_pages())
    return pages


def on_config(config):
    """The API section of the navigation lists every generated API page (one per subpackage,
    so a new subpackage appears without editing mkdocs.yml)."""
    pages = sorted(p for p in api_pages() if p != "api/index.md")
    for entry in config["nav"] or []:
        if isinstance(entry, dict) and "API reference" in entry:
            entry["API reference"] = ["api/index.md", *pages]
    return config


def on_files(files, config):
    for path, text in generated_pages().items():
        files.append(File.generated(config, path, content=text))
    return files
