"""Offline HTML pages: sortable (and filterable) tables, charts, every label escaped.

A page loads its scripts from an ``assets/`` folder beside it (or the report folder's one, see
``report_folder``): ``report.js`` always, ``plotly.min.js`` (one copy per folder, ~4.7 MB) only when
the page draws a chart. Its Content-Security-Policy allows scripts from the page's own origin only
(no inline or evaluated script) and no request at all off the folder."""

from __future__ import annotations

import contextlib
import contextvars
import datetime as _dt
import math
import os
import re
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

import jinja2
import pandas as pd
import plotly.io as pio
import plotly.offline

from wheeliekit import files
from wheeliekit.reports.json_text import dumps, json_default  # noqa: F401 — named here for the pages

_VERSION_OF = ("wheeliekit", "casadi", "numpy", "scipy", "pandas", "plotly")


def software_versions() -> dict:
    """The installed versions of the packages a page's results depend on ({name: version or 'not
    installed'})."""
    out = {}
    for name in _VERSION_OF:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


ASSETS = "assets"
_REPORT_ROOT: contextvars.ContextVar = contextvars.ContextVar("report_root", default=None)
_STATIC = Path(__file__).with_name("static")


@contextlib.contextmanager
def report_folder(root: str | Path):
    """Pages written under ``root`` inside this block share ``root/assets`` (one Plotly copy)."""
    token = _REPORT_ROOT.set(Path(root).resolve())
    try:
        yield Path(root) / ASSETS
    finally:
        _REPORT_ROOT.reset(token)


def assets_for(path: Path) -> Path:
    """The assets folder a page at ``path`` uses: the report folder's, else one beside the page."""
    root = _REPORT_ROOT.get()
    path = Path(path).resolve()
    if root is not None and path.is_relative_to(root):
        return root / ASSETS
    return path.parent / ASSETS


def write_assets(folder: str | Path, plotly_js: bool) -> Path:
    """report.js (always) and plotly.min.js (when ``plotly_js``) into ``folder``, each
    once.

    ``folder`` is created if missing; a file already there is rewritten only when it
    differs (report.js by content, plotly.min.js by size). Returns ``folder`` as a
    Path."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    own = (_STATIC / "report.js").read_bytes()
    target = folder / "report.js"
    if not target.exists() or target.read_bytes() != own:
        files.write_bytes(target, own)
    if plotly_js:
        target = folder / "plotly.min.js"
        code = plotly.offline.get_plotlyjs().encode("utf-8")
        if not target.exists() or target.stat().st_size != len(code):
            files.write_bytes(target, code)
    return folder


def _short(value):
    """A value as shown in a parameter table: floats to 6 significant digits, also inside lists."""
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, float) or (hasattr(value, "dtype") and getattr(value, "ndim", 1) == 0):
        v = float(value)
        return f"{v:.6g}" if math.isfinite(v) else str(v)
    if isinstance(value, (list, tuple)) or hasattr(value, "tolist"):
        items = value.tolist() if hasattr(value, "tolist") else value
        if isinstance(items, list):
            return "[" + ", ".join(_short(v) for v in items) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_short(v)}" for k, v in value.items()) + "}"
    return str(value)


def header_unit(unit: str) -> str:
    """The unit a header shows in brackets; '' for none or a placeholder ('-', '(unit)', 'rad, kg or m',
    'as the parameter', 'see unit')."""
    unit = (unit or "").strip()
    if unit in ("", "-") or unit.startswith(("(", "as ", "see ")) or " or " in unit or "," in unit:
        return ""
    return unit


_LONG_FLOAT = re.compile(r'(?<![\w".])-?\d+\.\d{7,}(?:[eE][-+]?\d+)?(?![\w".])')


def _spec(figure) -> str:
    """A figure's JSON, its long numbers to 7 significant digits (what a screen can show; pages
    stay small), and inert inside <script>: no closing tag can end the block early. Plotly's own
    ``json`` engine, never ``auto``: the page's bytes then do not depend on whether orjson happens
    to be installed (that engine writes non-ASCII as ``\\uXXXX`` escapes, which the browser decodes)."""
    spec = pio.to_json(figure, validate=True, engine="json")
    spec = _LONG_FLOAT.sub(lambda m: format(float(m.group(0)), ".7g"), spec)
    return spec.replace("</", "<\\/")


def _cell(value) -> dict:
    if isinstance(value, float):
        if math.isnan(value):
            return {"text": "—", "sort": "", "cls": ""}
        text = f"{value:.4g}" if abs(value) < 1e5 else f"{value:.4e}"
        return {"text": text, "sort": repr(value), "cls": ""}
    if isinstance(value, (int,)) and not isinstance(value, bool):
        return {"text": str(value), "sort": str(value), "cls": ""}
    return {"text": str(value), "sort": str(value), "cls": "text"}


@dataclass
class Page:
    """An HTML report page built from charts and tables, rendered offline-complete."""

    title: str
    """The page's heading and its browser title."""
    subtitle: str = ""
    """A note under the heading ("": none)."""
    sections: list = field(default_factory=list)
    """The sections in page order, one dict each, as the builder methods append them."""

    def chart(self, heading: str, figure, note: str = "") -> "Page":
        """A Plotly figure as a section of its own under ``heading``, with an optional
        ``note``; returns the page."""
        spec = _spec(figure)
        self.sections.append({"kind": "chart", "heading": heading, "note": note,
                              "id": f"chart{len(self.sections)}", "spec": spec})
        return self

    def table(self, heading: str, frame: pd.DataFrame, units: dict | None = None,
              note: str = "", filter_by: str | None = None, row_class: str | None = None,
              one_line: bool = False) -> "Page":
        """A sortable table of ``frame`` under ``heading`` in its own horizontally
        scrolling box; ``units`` maps a column to (unit, meaning) for its header;
        ``note`` is shown above it; ``filter_by`` names a column offered as a filter;
        ``row_class`` a column whose value becomes each row's CSS class (e.g. a
        verdict); ``one_line``: no header or cell wraps (a narrow table whose rows stay one line
        high). Returns the page."""
        units = units or {}
        columns = []
        for name in frame.columns:
            unit, meaning = units.get(name, ("", ""))
            shown_unit = header_unit(unit)
            label = f"{name} [{shown_unit}]" if shown_unit else str(name)
            title = meaning if not unit or unit == "-" or shown_unit or unit.startswith(("(", "see ")) \
                else f"{meaning} [{unit}]"
            columns.append({"name": label, "title": title,
                            "cls": "" if pd.api.types.is_numeric_dtype(frame[name]) else "text"})
        rows = [[_cell(v) for v in row] for row in frame.itertuples(index=False, name=None)]
        classes = [f"row-{v}" for v in frame[row_class]] if row_class in frame else [""] * len(rows)
        filt = None
        if filter_by in frame:
            filt = {"col": list(frame.columns).index(filter_by), "name": filter_by,
                    "values": list(dict.fromkeys(str(v) for v in frame[filter_by]))}
        self.sections.append({"kind": "table", "heading": heading, "note": note, "filter": filt,
                              "id": f"table{len(self.sections)}", "columns": columns, "one_line": one_line,
                              "rows": list(zip(classes, rows))})
        return self

    def links(self, heading: str, links: list[tuple[str, str]]) -> "Page":
        """Relative links to other pages of the same report under ``heading``: ``links``
        as (text, href) pairs; returns the page."""
        self.sections.append({"kind": "links", "heading": heading, "note": "",
                              "links": [{"text": t, "href": h} for t, h in links]})
        return self

    def text(self, heading: str, paragraphs: list[str], note: str = "") -> "Page":
        """``paragraphs`` of plain text under ``heading`` (escaped like every label),
        with an optional ``note``; returns the page."""
        self.sections.append({"kind": "text", "heading": heading, "note": note, "paragraphs": paragraphs})
        return self

    def figures(self, heading: str, panels: list[tuple[str, object]], note: str = "") -> "Page":
        """Charts side by side under ``heading`` (two columns on a wide window, one on a
        narrow one): ``panels`` as (caption, Plotly figure) pairs, an optional ``note``;
        returns the page."""
        items = []
        for caption, figure in panels:
            spec = _spec(figure)
            items.append({"caption": caption, "id": f"chart{len(self.sections)}_{len(items)}", "spec": spec})
        self.sections.append({"kind": "figures", "heading": heading, "note": note, "items": items})
        return self

    @property
    def has_charts(self) -> bool:
        """Whether a section draws a chart (the page then loads plotly.min.js)."""
        return any(s["kind"] in ("chart", "figures") for s in self.sections)

    def parameters(self, heading: str, values: dict, note: str = "") -> "Page":
        """A two-column table (name, value) of ``values`` under ``heading``, floats
        shown to 6 significant digits, with an optional ``note``; returns the page."""
        frame = pd.DataFrame({"name": list(values), "value": [_short(v) for v in values.values()]})
        return self.table(heading, frame, note=note)

    def render(self, assets: str = ASSETS) -> str:
        """The page's HTML; ``assets`` is the relative URL of its assets folder."""
        env = jinja2.Environment(loader=jinja2.PackageLoader("wheeliekit.reports", "templates"),
                                 autoescape=True)
        return env.get_template("page.html").render(
            title=self.title, subtitle=self.subtitle, sections=self.sections, assets=assets,
            plotly=self.has_charts, versions=software_versions(),
            generated=_dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"))

    def write(self, path: str | Path, assets_dir: str | Path | None = None) -> Path:
        """Write the page to ``path`` and its scripts: into ``assets_dir`` if given,
        else the report folder's assets (``report_folder``), else an ``assets/`` folder
        beside the page; returns ``path`` as a Path."""
        path = Path(path)
        folder = write_assets(Path(assets_dir) if assets_dir is not None else assets_for(path), self.has_charts)
        href = os.path.relpath(folder.resolve(), path.parent.resolve()).replace(os.sep, "/")
        files.write_text(path, self.render(href))
        return path


