"""The reproduction table's rows (published kind, tolerance, verdict) and the index page that
opens with their summary."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from wheeliekit.reports.html import Page
from wheeliekit.reports.verdicts import VERDICTS, Tolerance, verdict

SECTION_ORDER = ("000 Table 1", "000 lift-off", "000 closed loop", "001 designs", "001 poles", "001 tables")
_CONTROLLERS = ("pi", "lqr", "smc", "dsmc", "robust", "scheduled")
_MODES = ("freerun", "indoor", "joystick")


def row(category: str, quantity: str, seed: str, where: str, published: float, reproduced: float, unit: str,
        interpretation: str, kind: str = "value", tol: Tolerance | None = None, explanation: str = "",
        within: bool | None = None, order: tuple = ()) -> dict:
    """One row of reproduction.csv; the verdict is computed here from the values and ``tol``.

    ``category``: the section (as SECTION_ORDER names them); ``quantity``, ``seed``
    (``"000"`` or ``"001"``), ``where`` (where the seed prints it), ``published`` and
    ``reproduced`` (both in ``unit``), ``interpretation`` (the preset or plant and the
    reading), ``kind`` (one of verdicts.KINDS), ``explanation`` (why the row may be
    outside ``tol``), ``within`` (a verdict given, overriding the check) and ``order``
    (the sort key inside its section, as table_order; () keeps the computed order). The
    row's ``rel_diff`` is reproduced / published − 1 (NaN for a zero or missing
    published or a non-finite reproduced value)."""
    finite = reproduced is not None and isinstance(reproduced, (int, float)) and math.isfinite(reproduced)
    rel = (reproduced / published - 1.0) if published not in (0, None) and finite else np.nan
    return {"category": category, "quantity": quantity, "seed": seed, "where": where,
            "published": published, "published_kind": kind, "reproduced": reproduced, "unit": unit,
            "rel_diff": rel, "tolerance": tol.text(unit) if tol is not None else "none (reported)",
            "verdict": verdict(published, reproduced, kind, tol, explanation, within),
            "explanation": explanation, "interpretation": interpretation, "_order": order}


def table_order(table: str, controller: str, quantity: str, mode: str, condition: str, quantities) -> tuple:
    """Thesis order of a Table 6.x cell: table, controller, quantity as printed, mode, condition.

    ``table`` (``"6.1"``), ``controller``, ``quantity``, ``mode`` and ``condition`` name
    the cell; ``quantities`` lists the quantities in printed order. A name not known
    sorts last."""
    q = list(quantities).index(quantity) if quantity in quantities else len(quantities)
    c = _CONTROLLERS.index(controller) if controller in _CONTROLLERS else len(_CONTROLLERS)
    m = _MODES.index(mode) if mode in _MODES else len(_MODES)
    return (table, c, q, m, str(condition))


def ordered(rows: list[dict]) -> pd.DataFrame:
    """The rows grouped by section in the seeds' order; inside a section as computed, except the
    Table 6.x cells, which follow the thesis (table, controller, quantity, mode, condition)."""
    def section(c):
        return SECTION_ORDER.index(c) if c in SECTION_ORDER else len(SECTION_ORDER)
    keys = sorted(range(len(rows)), key=lambda i: (section(rows[i]["category"]), rows[i]["_order"] or (i,)))
    return pd.DataFrame([rows[i] for i in keys]).drop(columns="_order").reset_index(drop=True)


def summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per seed and section: rows, within, explained, differs.

    ``table``: the reproduction rows (columns ``seed``, ``category``, ``verdict``); the
    result has columns ``seed``, ``section``, ``rows`` and one per verdict, and a last
    row for all sections."""
    counts = (table.groupby(["seed", "category"], sort=False)["verdict"].value_counts().unstack(fill_value=0)
              .reindex(columns=list(VERDICTS), fill_value=0).reset_index())
    counts.insert(2, "rows", counts[list(VERDICTS)].sum(axis=1))
    total = {"seed": "all", "category": "all sections", "rows": int(counts["rows"].sum()),
             **{v: int(counts[v].sum()) for v in VERDICTS}}
    return pd.concat([counts, pd.DataFrame([total])], ignore_index=True).rename(columns={"category": "section"})


def largest_differences(table: pd.DataFrame, explanations: dict, n: int = 5) -> pd.DataFrame:
    """The ``n`` rows with the largest |relative difference|, each with its one-line explanation.

    ``table``: the reproduction rows; ``explanations``: {section: text}, the ``why`` of
    a row that has no explanation of its own. Columns ``quantity``, ``published``,
    ``reproduced``, ``unit``, ``difference_pct`` [%], ``verdict`` and ``why``."""
    g = table.dropna(subset=["rel_diff"])
    g = g.loc[g["rel_diff"].abs().sort_values(ascending=False).index[:n]]
    return pd.DataFrame({
        "quantity": g["quantity"], "published": g["published"], "reproduced": g["reproduced"], "unit": g["unit"],
        "difference_pct": 100 * g["rel_diff"], "verdict": g["verdict"],
        "why": [e if e else explanations.get(c, "") for e, c in zip(g["explanation"], g["category"])]})


SHOWN_COLUMNS = {
    "section": ("-", "part of the seed"), "quantity": ("-", "what is compared"),
    "seed": ("-", "000 (wheelie) or 001 (self-balancing)"), "where": ("-", "where the seed prints it"),
    "published": ("-", "printed value, in the row's unit"),
    "published_kind": ("-", "value, lower-bound ('+2000'), upper-bound ('less than a second'), approximate ('about'), derived"),
    "reproduced": ("-", "computed by wheeliekit, in the row's unit"), "unit": ("-", "unit of published and reproduced"),
    "difference_pct": ("%", "reproduced / published − 1, in per cent"), "tolerance": ("-", "the tolerance the tests use"),
    "verdict": ("-", "within: the tolerance holds (judged by kind); explained: outside it for the stated reason; differs"),
    "explanation": ("-", "why a row outside its tolerance is explained"), "interpretation": ("-", "reading or plant used"),
}


def index_page(table: pd.DataFrame, pages, explanations: dict) -> Page:
    """Summary first (counts, the largest differences, links to every page), then the full table.

    ``table``: the reproduction rows, ordered; ``pages``: (text, relative href) of every
    other page; ``explanations``: {section: what its differences come from}."""
    counts = summary(table)
    total = counts.iloc[-1]
    page = Page("wheeliekit: both studies reproduced",
                f"{len(table)} published numbers recomputed: {total['within']} within tolerance, "
                f"{total['explained']} explained, {total['differs']} differ. Every value in 'reproduced' "
                "is computed; the only published values that enter a computation are listed in the documentation "
                "(docs/explanations/architecture.md, 'Published numbers are data').")
    page.links("The pages of this report", pages)
    page.table("Summary: rows per seed and section", counts,
               {"rows": ("-", "rows of the reproduction table"), "within": ("-", "tolerance holds"),
                "explained": ("-", "outside it for a stated reason"), "differs": ("-", "outside it")})
    page.table("The five largest differences", largest_differences(table, explanations), SHOWN_COLUMNS)
    page.text("What each section's differences come from", [f"{k}: {v}" for k, v in explanations.items()])
    shown = table.rename(columns={"category": "section"}).assign(difference_pct=100 * table["rel_diff"])
    shown = shown[[c for c in SHOWN_COLUMNS if c in shown]]
    page.table("Reproduction table (grouped by seed and section)", shown, SHOWN_COLUMNS,
               note="Filter by verdict with the menu; click a header to sort. reproduction.csv has the same "
                    "rows with rel_diff as a fraction.", filter_by="verdict", row_class="verdict")
    return page
