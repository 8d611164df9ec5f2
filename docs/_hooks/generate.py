"""MkDocs hook: the reference pages generated from the code at every build.

* ``reference/cli.md``: every command and option, from the Typer app's own help;
* ``reference/study-spec.md``: the study TOML's tables and fields, from the pydantic models;
* ``reference/options.md``: every option and parameter model, its fields' units and bounds;
* ``reference/columns.md``: every column dictionary (name → unit, meaning) the package writes;
* ``reference/api.md``: the Python API, one mkdocstrings block per public module;
* ``reproduction.md``: the recorded reproduction table (published, ours, verdict, why);
* ``gallery.md``: the numbered examples with their code, and (after the build) the fast ones run
  into the site with their figures.

Nothing is written into ``docs/``: the pages are added to the build as generated files.
"""

from __future__ import annotations

import csv
import importlib
import inspect
import pkgutil
import re
from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[2]
RECORDED = ROOT / "tests" / "reports" / "data" / "reproduction_recorded.csv"


_CODE_SPAN = re.compile(r"(``.+?``|`[^`\n]+`)")
_MARKDOWN_ACTIVE = str.maketrans({"\\": "\\\\", "[": "\\[", "]": "\\]", "*": "\\*", "_": "\\_", "|": "\\|",
                                  "<": "&lt;", "\n": " "})


def _md(text) -> str:
    """``text`` as Markdown shows it, character for character: outside its code spans, what Markdown
    would read as markup is escaped (``[a][b]`` is a reference link, ``*a*`` emphasis, ``<a>`` HTML,
    ``|`` a table's column); inside them only a table's ``|`` is special, and tables allow it there.
    Newlines become spaces, so that the text can be a table cell."""
    parts = _CODE_SPAN.split(str(text))
    return "".join(part.replace("\n", " ") if k % 2 else part.translate(_MARKDOWN_ACTIVE)
                   for k, part in enumerate(parts))


def _prose(text) -> str:
    """Plain text of paragraphs (a docstring) as Markdown shows it: each paragraph escaped by ``_md``."""
    return "\n\n".join(_md(paragraph) for paragraph in str(text or "").split("\n\n"))


def _table(header: list[str], rows: list[list], cells_are_markdown: bool = False) -> str:
    """A Markdown table: ``rows`` of plain text (escaped by ``_md``), or of Markdown made by this
    hook when ``cells_are_markdown``."""
    cell = (lambda v: str(v).replace("\n", " ")) if cells_are_markdown else _md
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _reference_table(table: str) -> str:
    """A table of the generated reference in the block the site's stylesheet lays out: its
    names, types, defaults and units never break inside a word, and the block scrolls sideways
    when the table is wider than the page (docs/assets/wheeliekit.css)."""
    return f'<div class="wk-fields" markdown="1">\n\n{table}\n</div>\n'


def cli_page() -> str:
    import click
    import typer

    from wheeliekit.cli import app

    root = typer.main.get_command(app)
    out = ["# Every command and option\n",
           "Generated from the command line's own help (`wheeliekit COMMAND --help` prints the same).\n"]

    def walk(command, path, parent):
        ctx = click.Context(command, info_name=" ".join(path), parent=parent)
        if path[1:]:
            out.append(f"## `{' '.join(path)}`\n")
            out.append("```text\n" + command.get_help(ctx) + "\n```\n")
        for name in sorted(getattr(command, "commands", {}) or {}):
            walk(command.commands[name], [*path, name], ctx)

    walk(root, ["wheeliekit"], None)
    return "\n".join(out)


_BOUND = {"Ge": ("≥", "ge"), "Gt": (">", "gt"), "Le": ("≤", "le"), "Lt": ("<", "lt")}
# a unit in brackets where a field's description gives it: "upper bound on tf [s]", "lower bound on
# tf [s] when free", "of one period [s]; default: ..."; not an interval ("in [tf_min, tf_max]") nor
# a TOML table ("[report]: ..."); read for number fields only ("the worst ∫τ² [N²·s]" is a choice's)
_UNIT_IN_TEXT = re.compile(r"(?:^|\s)\[([^\[\],]+)\](?!:)")


def _number(value) -> str:
    return str(int(value)) if isinstance(value, float) and value.is_integer() and abs(value) < 1e15 else repr(value)


def _value(value, toml: bool) -> str:
    """A default as the reader writes it: in a TOML file (``toml``) or in Python."""
    import json

    if isinstance(value, bool):
        return str(value).lower() if toml else str(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, float):
        return _number(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v, toml) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_value(k, toml)}{' = ' if toml else ': '}{_value(v, toml)}"
                               for k, v in value.items()) + "}"
    return repr(value)


def _spelled(annotation) -> str:
    """A type as Python spells it, ``Literal`` and ``Annotated`` read as what they hold."""
    from types import UnionType
    from typing import Annotated, Literal, Union, get_args, get_origin

    origin, args = get_origin(annotation), get_args(annotation)
    if annotation is type(None):
        return "None"
    if origin is Annotated:
        return _spelled(args[0])
    if origin is Literal:
        return " | ".join(dict.fromkeys(type(a).__name__ for a in args))
    if origin in (Union, UnionType):
        return " | ".join(_spelled(a) for a in args)
    if origin is not None:
        return f"{origin.__name__}[{', '.join(_spelled(a) for a in args)}]"
    return getattr(annotation, "__name__", str(annotation))


def _type(annotation, links: dict, toml: bool) -> str:
    """A field's type as Markdown, in short code spans a line may break between: alternatives
    joined by "or", a list's item type, a tuple's members, a mapping's key and value; a documented
    model is a link to its table (``links``: model name → href)."""
    from types import UnionType
    from typing import Annotated, Union, get_args, get_origin

    origin, args = get_origin(annotation), get_args(annotation)
    if origin is Annotated:
        return _type(args[0], links, toml)
    if origin in (Union, UnionType):
        return " or ".join(_type(a, links, toml) for a in args)
    if origin is list and args:
        return f"list of {_type(args[0], links, toml)}"
    if origin is tuple and args:
        return "(" + ", ".join(_type(a, links, toml) for a in args) + ")"
    if origin is dict and args:
        return f"{'table' if toml else 'dict'} {_type(args[0], links, toml)} → {_type(args[1], links, toml)}"
    name = getattr(annotation, "__name__", None)
    if isinstance(annotation, type) and name in links:
        return f"[`{name}`]({links[name]})"
    return f"`{_spelled(annotation)}`"


def _literals(annotation) -> list:
    """The members of the ``Literal`` a type is, holds or may be."""
    from typing import Literal, get_args, get_origin

    if get_origin(annotation) is Literal:
        return list(get_args(annotation))
    return [m for arg in get_args(annotation) for m in _literals(arg)]


def _limits(metadata) -> list[str]:
    """Bounds and lengths from annotated-types metadata (``Field(ge=..., min_length=...)``)."""
    out = []
    for m in metadata:
        kind = type(m).__name__
        if kind in _BOUND:
            sign, attr = _BOUND[kind]
            out.append(f"{sign} {_number(getattr(m, attr))}")
        elif kind == "MinLen":
            out.append(f"at least {m.min_length}")
        elif kind == "MaxLen":
            out.append(f"at most {m.max_length}")
    return out


def _allowed(info, toml: bool) -> str:
    """What a field allows beside its type: a choice's members, its bounds, its length, and the
    bounds of each item of a list."""
    from typing import Annotated, get_args, get_origin

    parts = []
    members = _literals(info.annotation)
    if members:
        parts.append("one of " + ", ".join(f"`{_value(m, toml)}`" for m in members))
    own = _limits(info.metadata)
    bounds = [p for p in own if not p.startswith("at ")]
    if bounds:
        parts.append(", ".join(bounds))
    lengths = [p for p in own if p.startswith("at ")]
    if lengths == ["at least 1"] and info.annotation is str:
        parts.append("not empty")
    elif lengths:
        what = "characters" if info.annotation is str else "items"
        parts.append(", ".join(lengths) + " " + (what[:-1] if lengths[-1].endswith(" 1") else what))
    for arg in get_args(info.annotation):
        if get_origin(arg) is Annotated:
            items = _limits(m for fi in get_args(arg)[1:] for m in getattr(fi, "metadata", [fi]))
            if items:
                parts.append("each " + ", ".join(items))
    return "; ".join(_md(p) if not p.startswith("one of") else p for p in parts)


def _is_number(annotation) -> bool:
    """Whether a type is a number, a number or None, or a list or tuple of numbers."""
    from typing import Annotated, get_args, get_origin

    if get_origin(annotation) is Annotated:
        return _is_number(get_args(annotation)[0])
    args = [a for a in get_args(annotation) if a is not type(None)]
    if annotation in (int, float):
        return True
    return bool(args) and all(a is Ellipsis or _is_number(a) for a in args) and not _literals(annotation)


def _unit_and_meaning(model, info) -> tuple[str, str]:
    """A field's unit and meaning (Markdown): the unit its definition declares (parameters:
    ``json_schema_extra``), else the one in brackets in its description, which the meaning then
    leaves out; a unit that names a field of the model (``[unit]``) is shown as that field."""
    meaning = info.description or ""
    extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
    unit = extra.get("unit", "")
    found = _UNIT_IN_TEXT.search(meaning) if _is_number(info.annotation) else None
    if found and (not unit or found.group(1) == unit):
        unit = found.group(1)
        meaning = (meaning[:found.start()] + meaning[found.end():]).strip()
        meaning = re.sub(r"\s+([.;,])", r"\1", re.sub(r"\s{2,}", " ", meaning))
    shown = f"`{unit}`" if unit in model.model_fields else _md(unit)
    return shown, _md(meaning)


def _default(info, links: dict, toml: bool) -> str:
    from pydantic import BaseModel

    if info.is_required():
        return "required"
    value = info.get_default(call_default_factory=True)
    if isinstance(value, BaseModel) and type(value).__name__ in links:
        return f"[`{type(value).__name__}`]({links[type(value).__name__]})'s defaults"
    if value is None and toml:
        return "not set"
    return f"`{repr(value) if isinstance(value, float) else _value(value, toml)}`"


FIELD_HEADER = ["field", "type", "default", "unit", "allowed", "meaning"]


def _field_row(model, name: str, links: dict, toml: bool) -> list[str]:
    info = model.model_fields[name]
    unit, meaning = _unit_and_meaning(model, info)
    return [f"`{name}`", _type(info.annotation, links, toml), _default(info, links, toml), unit, _allowed(info, toml),
            meaning]


def _model_section(model, links: dict, toml: bool, level: str, shown: list) -> str:
    """A model's heading, docstring and one table of its fields. A field it inherits unchanged from
    a model shown before (in ``shown``) is named under the table, not repeated in it."""
    rows, inherited = [], {}
    for name in model.model_fields:
        row = _field_row(model, name, links, toml)
        base = next((b for b in model.__mro__[1:] if b in shown and name in b.model_fields
                     and _field_row(b, name, links, toml) == row), None)
        if base is None:
            rows.append(row)
        else:
            inherited.setdefault(base.__name__, []).append(name)
    out = [f"{level} {model.__name__}\n", _prose(inspect.getdoc(model)) + "\n",
           _reference_table(_table(FIELD_HEADER, rows, cells_are_markdown=True))]
    for base, names in inherited.items():
        out.append(f"Its other fields are [{base}]({links[base]})'s, unchanged: " + ", ".join(f"`{n}`" for n in names)
                   + ".\n")
    return "\n".join(out)


def _slug(heading: str) -> str:
    """The anchor the table of contents gives a heading (Python-Markdown's default slugify)."""
    from markdown.extensions.toc import slugify

    return slugify(heading, "-")


def _option_models() -> dict[str, list]:
    """The public pydantic models with fields, per module in the layers' walk, in source order;
    the study-spec models are left to their own page."""
    from pydantic import BaseModel

    found = {}
    for name in _modules():
        if name == "wheeliekit.sweeps.spec":
            continue
        module = importlib.import_module(name)
        models = [v for a, v in vars(module).items() if isinstance(v, type) and issubclass(v, BaseModel)
                  and v.__module__ == name and not a.startswith("_") and v.model_fields]
        if models:
            found[name] = models
    return found


def options_page() -> str:
    """Every option and parameter model, one table per model, grouped by module."""
    found = _option_models()
    links = {m.__name__: f"#{_slug(m.__name__)}" for models in found.values() for m in models}
    out = ["# Option and parameter models\n",
           "Every validated set of options and parameters (pydantic models), one table per model: each "
           "field's type, default (as Python writes it), unit, the values it allows (the bounds, the "
           "members of a choice) and its meaning. A value it does not allow is refused with one line "
           "naming the field. A model that extends another lists the fields it adds or changes, and "
           "names those it keeps. The models of a study file are on [Study-spec schema](study-spec.md).\n"]
    shown: list = []
    for module, models in found.items():
        out.append(f"## {module}\n")
        for model in models:
            out.append(_model_section(model, links, toml=False, level="###", shown=shown))
            shown.append(model)
    return "\n".join(out)


def spec_page() -> str:
    """The study file's tables and fields, one table per model."""
    from wheeliekit.sweeps import spec

    models = [spec.StudySpec, spec.Axis, spec.Grid, spec.Sampling, spec.LimitSearch, spec.Report]
    links = {m.__name__: f"#{_slug(m.__name__)}" for m in models}
    out = ["# Study-spec schema\n",
           "A study is a TOML file: a `[study]` table (the fields of StudySpec), `[[axes]]` or a "
           "`[sampling]` table of points, optionally a `[limit]` search and a `[report]` table (what the "
           "results page and summary.csv show). `wheeliekit studies --show "
           "NAME` prints a shipped one as a template. One table per model, generated from the pydantic "
           "models (`wheeliekit.sweeps.spec`): each field's type, default (as TOML writes it; not set: "
           "leave the key out), unit, the values it allows and its meaning.\n"]
    for model in models:
        out.append(_model_section(model, links, toml=True, level="##", shown=[]))
    return "\n".join(out)


def _modules():
    import wheeliekit

    for info in pkgutil.walk_packages(wheeliekit.__path__, "wheeliekit."):
        if not info.name.endswith("__main__"):  # importing it would run the command line
            yield info.name


def columns_page() -> str:
    out = ["# Column dictionaries\n",
           "Every table the package writes has a column dictionary beside it (`NAME.columns.csv`: "
           "name, unit, meaning). These are all of them, generated from the code.\n"]
    seen = set()  # a dictionary imported into another module is listed once, where it is defined
    for name in _modules():
        module = importlib.import_module(name)
        for attr, value in sorted(vars(module).items()):
            if (not attr.endswith("COLUMNS") or not isinstance(value, dict) or not value or id(value) in seen
                    or not all(isinstance(v, tuple) and len(v) == 2 for v in value.values())):
                continue
            seen.add(id(value))
            out.append(f"## `{name}.{attr}`\n")
            out.append(_reference_table(_table(["column", "unit", "meaning"],
                                               [[f"`{k}`", u, m] for k, (u, m) in value.items()])))
    return "\n".join(out)


def api_page() -> str:
    out = ["# Python API\n", "Generated from the docstrings, one section per module, in the order of "
           "the layers (`params → models → control → sim → ocp → robustness → sweeps → reports`).\n"]
    layers = ["params", "models", "control", "sim", "ocp", "robustness", "sweeps", "reports"]
    names = sorted(_modules(), key=lambda n: (layers.index(n.split(".")[1]) if n.split(".")[1] in layers
                                              else len(layers), n))
    for name in names:
        if name.split(".")[1] not in layers:
            continue
        out.append(f"::: {name}\n    options:\n      heading_level: 2\n      show_submodules: false\n")
    return "\n".join(out)


def reproduction_page() -> str:
    with RECORDED.open(encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    counts = {}
    for row in rows:
        counts[row["verdict"]] = counts.get(row["verdict"], 0) + 1
    summary = ", ".join(f"{n} {verdict}" for verdict, n in sorted(counts.items()))
    out = ["# Reproduction\n",
           f"Every published number of the two studies beside ours: {len(rows)} rows ({summary}). "
           "This is the table `wheeliekit reproduce` writes (`reproduction.csv`), as recorded for the "
           "tests; run the command to recompute it on your machine.\n"]
    for seed, title in (("000", "Seed 000: the wheelie"), ("001", "Seed 001: the self-balancing chair")):
        shown = [r for r in rows if r["seed"] == seed]
        out.append(f"## {title}\n")
        out.append(_table(["quantity", "where", "published", "ours", "unit", "verdict", "why"],
                          [[r["quantity"], r["where"], r["published"], r["reproduced"], r["unit"],
                            r["verdict"], r["explanation"] or r["interpretation"]] for r in shown]))
    return "\n".join(out)


EXAMPLES = ROOT / "examples"
# the gallery's fast scripts, run at every build into site/gallery/NAME/, and the figure each writes
FIGURES = {"01_liftoff_for_one_user": "liftoff.html", "03_fitting_table": "fitting.html", "05_curb": "curb.html",
           "06_certificate": "certificate.html", "07_export_c": "sil.html", "08_firmware": "balance.html",
           "09_your_chair_with_error_bars": "fitting.html"}


def gallery_page() -> str:
    import ast

    out = ["# Examples gallery\n",
           "Numbered scripts in `examples/`, each a task a user has; run one as `python examples/NAME.py "
           "[OUT]`. The fast ones run at every build of this site (their figures are linked below), and so "
           "in the tests; the others (a 4,096-user sweep and a robust K, seconds each, and two that take "
           "minutes) run in the tests marked slow (`pytest -m slow tests/test_examples.py`).\n"]
    for script in sorted(EXAMPLES.glob("[0-9][0-9]_*.py")):
        source = script.read_text(encoding="utf-8")
        doc = ast.get_docstring(ast.parse(source)) or ""
        out.append(f"## `{script.name}`\n")
        out.append(doc.split("\n\n")[0] + "\n")
        if script.stem in FIGURES:
            href = f"gallery/{script.stem}/{FIGURES[script.stem]}"
            out.append(f'<p><a href="{href}">Its figure, as this build ran it</a></p>\n')
        out.append("```python\n" + source.rstrip() + "\n```\n")
    return "\n".join(out)


def on_post_build(config):
    """Run the gallery's fast scripts into the built site, so that its figures are there."""
    import subprocess
    import sys

    for name in FIGURES:
        target = Path(config["site_dir"]) / "gallery" / name
        done = subprocess.run([sys.executable, str(EXAMPLES / f"{name}.py"), str(target)], capture_output=True,
                              text=True)
        if done.returncode != 0 or not (target / FIGURES[name]).exists():
            raise RuntimeError(f"examples/{name}.py failed: {done.stderr.strip()[-500:]}")


PAGES = {"gallery.md": gallery_page, "reference/cli.md": cli_page, "reference/options.md": options_page, "reference/study-spec.md": spec_page,
         "reference/columns.md": columns_page, "reference/api.md": api_page,
         "reproduction.md": reproduction_page}


def on_files(files, config):
    """Add the generated pages to the build."""
    for path, make in PAGES.items():
        files.append(File.generated(config, path, content=make()))
    return files
