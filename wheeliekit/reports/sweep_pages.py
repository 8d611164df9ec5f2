"""Exports of a study folder: results.csv + results.parquet (with a column dictionary), summary.csv
and a self-contained results.html."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from wheeliekit.files import replacing
from wheeliekit.reports.html import Page
from wheeliekit.reports.tables import write_table
from wheeliekit.sweeps.registry import controller_meanings
from wheeliekit.sweeps.results import check_map, column_dictionary, results_frame, summary_frame
from wheeliekit.sweeps.spec import StudySpec

MAX_ROWS_IN_PAGE = 2000
SEARCH_RANGE_COLUMNS = {
    "searched": ("-", "the parameter or initial condition searched"),
    "simulated_from": ("rad, kg or m", "bottom of the simulated bisection"),
    "simulated_to": ("rad, kg or m", "top of the simulated bisection"),
    "simulated_tol": ("rad, kg or m", "its tolerance"),
    "certified_from": ("rad, kg or m", "bottom of the certified search (the nominal value)"),
    "certified_to": ("rad, kg or m", "top of the certified search"),
    "certified_tol": ("rad, kg or m", "its tolerance (1 % of the nominal value)"),
    "allowed_from": ("rad, kg or m", "the parameter's allowed range (BalanceParams), or the fall angle"),
    "allowed_to": ("rad, kg or m", "the parameter's allowed range (BalanceParams), or the fall angle"),
}


def sweep_page(spec: StudySpec, frame: pd.DataFrame, summary: pd.DataFrame, columns: dict) -> Page:
    """A study's page: its summary table, and maps or curves of its metric over the swept axes.

    ``spec``: the study; ``frame``: its points (results_frame's); ``summary``:
    summary_frame's table (for a limits study, laid out beside the thesis); ``columns``:
    each column → (unit, meaning) for the headers."""
    n_done = int((frame["status"] == "done").sum()) if len(frame) else 0
    page = Page(f"Study {spec.name}", f"{spec.plant} / {spec.task}; {len(frame)} points stored, "
                                      f"{n_done} done, {len(frame) - n_done} failed. {spec.description}")
    if len(summary):
        title = "Beside the thesis (rows controller × quantity, columns mode-condition)" \
            if spec.task == "limits" else "Summary"
        if spec.task == "limits":
            from wheeliekit.reports.thesis_tables import printed_bounds, thesis_order, with_units
            page.table(title, with_units(printed_bounds(thesis_order(summary), spec.table)), note="Each value in the row's unit; '≥ x (search bound)': "
                       "still stable at the top of the search, a bound and not a limit. Columns are "
                       "mode-condition: see the legend below.")
        else:
            page.table(title, summary)
    if spec.task == "limits":
        from wheeliekit.reports.thesis_tables import legend
        for heading, legend_table in legend(spec.table):
            page.table(heading, legend_table)
        _limit_sections(page, spec)
    meanings = controller_meanings(spec, only_listed=True)
    page.table("Controllers", pd.DataFrame({"controller": list(meanings), "meaning": list(meanings.values())}),
               note="What each controller of the study is; `wheeliekit studies --show NAME` lists every "
                    "controller a study of this task may name.")
    metric = summary["metric"].iloc[0] if len(summary) and "metric" in summary else None
    if metric and spec.axes and metric in frame:
        from wheeliekit.reports.html import header_unit
        from wheeliekit.reports.sweep_charts import metric_chart
        page.chart(*metric_chart(spec, frame, metric, header_unit(columns.get(metric, ("", ""))[0])))
    shown = frame.head(MAX_ROWS_IN_PAGE)
    if spec.task == "limits":  # a censored value is shown as its bound, never as a number; thesis order
        from wheeliekit.reports.thesis_tables import thesis_order
        from wheeliekit.robustness.balance_limits import shown as bounds_shown
        shown = bounds_shown(thesis_order(frame).head(MAX_ROWS_IN_PAGE))
    note = f"first {MAX_ROWS_IN_PAGE} of {len(frame)} rows; all are in results.csv" if len(frame) > MAX_ROWS_IN_PAGE else ""
    page.table("Results", shown.drop(columns=[c for c in shown if c.startswith("run_")]), columns, note)
    page.parameters("Specification", {k: v for k, v in spec.model_dump().items() if v not in (None, [], {})})
    return page


def _limit_sections(page: Page, spec: StudySpec) -> None:
    """Beside a limits table: each quantity's search ranges, and the legend of certified_by."""
    from wheeliekit.control.balance_designs import plant_params
    from wheeliekit.robustness.balance_limits import SEARCH_RANGE_NOTE, search_ranges
    from wheeliekit.robustness.certified_limits import CERTIFIED_BY

    page.table("Search ranges", search_ranges(spec.table, plant_params(spec.model)), SEARCH_RANGE_COLUMNS,
               SEARCH_RANGE_NOTE)
    page.table("certified_by: the codes", pd.DataFrame({"code": list(CERTIFIED_BY), "meaning": list(CERTIFIED_BY.values())}),
               note="L…: a certificate for the chair linearised at upright (no rolling resistance); N…: for the "
                    "nonlinear chair without rolling resistance. The simulated limit is the nonlinear chair's "
                    "with rolling resistance.")


def _columns(frame: pd.DataFrame, spec: StudySpec) -> dict:
    columns = column_dictionary(frame, spec)
    if spec.task == "limits":
        from wheeliekit.robustness.balance_limits import LIMIT_COLUMNS
        columns.update({k: v for k, v in LIMIT_COLUMNS.items() if k in frame})
    return columns


def export_study(out: str | Path, metric: str | None = None) -> dict:
    """Write results.csv, results.parquet, summary.csv and results.html into the study folder
    ``out``; ``metric`` (``--map``) is what the heat map and summary.csv show instead of the spec's
    ``[report] map`` or the first metric that varies (a metric the study does not record is refused
    with ConfigError before anything is written)."""
    out = Path(out)
    frame, spec = results_frame(out)
    check_map(spec, metric)
    columns = _columns(frame, spec)
    csv = write_table(frame, out / "results.csv", columns)
    with replacing(out / "results.parquet") as partial:
        frame.to_parquet(partial, index=False)
    summary = summary_frame(frame, spec, metric)
    with replacing(out / "summary.csv") as partial:
        summary.to_csv(partial, index=False)
    html = sweep_page(spec, frame, summary, columns).write(out / "results.html")
    return {"results_csv": str(csv), "results_parquet": str(out / "results.parquet"),
            "summary_csv": str(out / "summary.csv"), "html": str(html)}
