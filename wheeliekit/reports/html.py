"""Self-contained HTML pages: Plotly's JavaScript embedded, sortable tables, every label escaped."""

from __future__ import annotations

import datetime as _dt
import json
import math
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

import jinja2
import pandas as pd
import plotly.io as pio
import plotly.offline

_VERSION_OF = ("wheeliekit", "casadi", "numpy", "scipy", "pandas", "plotly")


def software_versions() -> dict:
    out = {}
    for name in _VERSION_OF:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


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
    subtitle: str = ""
    sections: list = field(default_factory=list)

    def chart(self, heading: str, figure, note: str = "") -> "Page":
        spec = pio.to_json(figure, validate=True)
        # Keep the JSON inert inside <script>: no closing tag can end the block early.
        spec = spec.replace("</", "<\\/")
        self.sections.append({"kind": "chart", "heading": heading, "note": note,
                              "id": f"chart{len(self.sections)}", "spec": spec})
        return self

    def table(self, heading: str, frame: pd.DataFrame, units: dict | None = None,
              note: str = "") -> "Page":
        """A sortable table; ``units`` maps a column to (unit, meaning) for its header."""
        units = units or {}
        columns = []
        for name in frame.columns:
            unit, meaning = units.get(name, ("", ""))
            label = f"{name} [{unit}]" if unit and unit != "-" else str(name)
            columns.append({"name": label, "title": meaning,
                            "cls": "" if pd.api.types.is_numeric_dtype(frame[name]) else "text"})
        rows = [[_cell(v) for v in row] for row in frame.itertuples(index=False, name=None)]
        self.sections.append({"kind": "table", "heading": heading, "note": note,
                              "columns": columns, "rows": rows})
        return self

    def links(self, heading: str, links: list[tuple[str, str]]) -> "Page":
        """Relative links to other pages of the same report (text, href)."""
        self.sections.append({"kind": "links", "heading": heading, "note": "",
                              "links": [{"text": t, "href": h} for t, h in links]})
        return self

    def text(self, heading: str, paragraphs: list[str]) -> "Page":
        self.sections.append({"kind": "text", "heading": heading, "note": "", "paragraphs": paragraphs})
        return self

    def parameters(self, heading: str, values: dict, note: str = "") -> "Page":
        frame = pd.DataFrame({"name": list(values), "value": [str(v) for v in values.values()]})
        return self.table(heading, frame, note=note)

    def render(self) -> str:
        env = jinja2.Environment(loader=jinja2.PackageLoader("wheeliekit.reports", "templates"),
                                 autoescape=True)
        return env.get_template("page.html").render(
            title=self.title, subtitle=self.subtitle, sections=self.sections,
            plotly_js=plotly.offline.get_plotlyjs().replace("</script", "<\\/script"),
            versions=software_versions(),
            generated=_dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"))

    def write(self, path: str | Path) -> Path:
        path = Path(path)
        path.write_text(self.render(), encoding="utf-8")
        return path


def json_default(value):
    """json.dumps default for NumPy scalars."""
    if hasattr(value, "item"):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def dumps(obj) -> str:
    """JSON text with NaN/Inf as null (strict JSON)."""
    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        if hasattr(v, "item") and not isinstance(v, (str, bytes)):
            return clean(v.item())
        return v
    return json.dumps(clean(obj), default=json_default)
