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


_BOUND = {"Ge": "≥", "Gt": ">", "Le": "≤", "Lt": "<"}


def _fields(model, units: bool = False) -> list[list]:
    rows = []
    for name, info in model.model_fields.items():
        kind = getattr(info.annotation, "__name__", None) or str(info.annotation).replace("typing.", "")
        default = "required" if info.is_required() else repr(info.default)
        bounds = [f"{_BOUND[type(m).__name__]} {getattr(m, type(m).__name__.lower())}"
                  for m in info.metadata if type(m).__name__ in _BOUND]
        row = [f"`{name}`", kind, default, info.description or "", ", ".join(bounds)]
        if units:
            row.insert(3, (info.json_schema_extra or {}).get("unit", "") if isinstance(info.json_schema_extra, dict)
                       else "")
        rows.append(row)
    return rows


def options_page() -> str:
    from pydantic import BaseModel

    out = ["# Option and parameter models\n",
           "Every validated set of options and parameters (pydantic models): each field with its type, "
           "default, unit, meaning and bounds. A value outside its bounds is refused with one line "
           "naming the field. Units in brackets inside a meaning are the field's own; parameters carry "
           "theirs in the unit column.\n"]
    for name in _modules():
        module = importlib.import_module(name)
        for attr, value in sorted(vars(module).items()):
            if (isinstance(value, type) and issubclass(value, BaseModel) and value.__module__ == name
                    and not attr.startswith("_") and value.model_fields):
                out.append(f"## `{name}.{attr}`\n")
                out.append(_prose(inspect.getdoc(value)) + "\n")
                out.append(_table(["field", "type", "default", "unit", "meaning", "bounds"], _fields(value, True)))
    return "\n".join(out)


def spec_page() -> str:
    from wheeliekit.sweeps import spec

    models = [spec.StudySpec, spec.Axis, spec.Grid, spec.Sampling, spec.LimitSearch, spec.Report]
    out = ["# Study-spec schema\n",
           "A study is a TOML file: a `[study]` table (the fields of StudySpec), `[[axes]]` or a "
           "`[sampling]` table of points, optionally a `[limit]` search and a `[report]` table (what the "
           "results page and summary.csv show). `wheeliekit studies --show "
           "NAME` prints a shipped one as a template. Generated from the pydantic models "
           "(`wheeliekit.sweeps.spec`).\n"]
    for model in models:
        out.append(f"## {model.__name__}\n")
        out.append(_prose(inspect.getdoc(model)) + "\n")
        out.append(_table(["field", "type", "default", "meaning", "bounds"], _fields(model)))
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
            out.append(_table(["column", "unit", "meaning"], [[f"`{k}`", u, m] for k, (u, m) in value.items()]))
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
