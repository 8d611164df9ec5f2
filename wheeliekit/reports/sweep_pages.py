"""Exports of a study folder: results.csv, the Parquet dataset results.parquet/ (with a column
dictionary), summary.csv and a self-contained results.html.

The store is read in chunks (wheeliekit.sweeps.stream), so an export's memory does not grow with the
study: results.csv is appended chunk by chunk, results.parquet/ is a folder of Parquet files, one per
chunk (``part-00000.parquet``, … in point_id order) or partitioned by a column (hive layout,
``controller=lqr/part-0.parquet``), readable whole or in parts by pandas, pyarrow, DuckDB or Dask. A
study of more than FULL_PAGE_MAX points gets its summary and its page's chart from streamed
aggregates (the mean over each cell's points) and its page shows the first MAX_ROWS_IN_PAGE rows;
above CSV_MAX_POINTS points results.csv is written only when asked (the Parquet dataset holds every
row). Each file or folder is written whole under a temporary name and renamed into place."""

from __future__ import annotations

import contextlib
import os
import shutil
from pathlib import Path

import pandas as pd

from wheeliekit.errors import ConfigError
from wheeliekit.files import partial_path, replacing
from wheeliekit.reports.html import Page
from wheeliekit.reports.tables import write_dictionary
from wheeliekit.sweeps.registry import controller_meanings, task_of
from wheeliekit.sweeps.results import check_map, column_dictionary, summary_frame
from wheeliekit.sweeps.spec import StudySpec

MAX_ROWS_IN_PAGE = 2000
MAX_SUMMARY_CELLS_IN_PAGE = 20_000  # a larger summary is shown in part (summary.csv holds it)
MAX_SUMMARY_COLUMNS_IN_PAGE = 40
MAX_CHART_CELLS = 100_000  # groups: a larger chart is left out of the page (summary.csv holds it)
FULL_PAGE_MAX = 20_000  # points: up to this many the summary and the page come from the whole table
CSV_MAX_POINTS = 200_000  # points: above this results.csv is written only when asked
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


def sweep_page(spec: StudySpec, frame: pd.DataFrame, summary: pd.DataFrame, columns: dict,
               streamed=None, files_note: str = "") -> Page:
    """A study's page: its summary table, and maps or curves of its metric over the swept axes.

    ``spec``: the study; ``frame``: its points (results_frame's), or with ``streamed`` only its first
    rows; ``summary``: summary_frame's table (for a limits study, laid out beside the thesis);
    ``columns``: each column → (unit, meaning) for the headers; ``streamed``: the study's
    ``stream.Aggregates`` when it is too large to draw from the whole table (the counts and the chart
    come from them: each cell the mean over its points); ``files_note``: a sentence on the files
    written (e.g. that results.csv was left out)."""
    stored = streamed.rows if streamed is not None else len(frame)
    n_done = streamed.done if streamed is not None else (int((frame["status"] == "done").sum()) if len(frame) else 0)
    page = Page(f"Study {spec.name}", f"{spec.plant} / {spec.task}; {stored} points stored, "
                                      f"{n_done} done, {stored - n_done} failed. {spec.description}"
                                      + (f" {files_note}" if files_note else ""))
    if len(summary):
        title = "Beside the thesis (rows controller × quantity, columns mode-condition)" \
            if spec.task == "limits" else "Summary"
        if spec.task == "limits":
            from wheeliekit.reports.thesis_tables import printed_bounds, thesis_order, with_units
            page.table(title, with_units(printed_bounds(thesis_order(summary), spec.table)), note="Each value in the row's unit; '≥ x (search bound)': "
                       "still stable at the top of the search, a bound and not a limit. Columns are "
                       "mode-condition: see the legend below.")
        elif summary.size > MAX_SUMMARY_CELLS_IN_PAGE:
            columns_shown = list(summary.columns[:MAX_SUMMARY_COLUMNS_IN_PAGE])
            rows_shown = max(1, min(MAX_ROWS_IN_PAGE, MAX_SUMMARY_CELLS_IN_PAGE // len(columns_shown)))
            page.table(title, summary[columns_shown].head(rows_shown),
                       note=f"the first {rows_shown} of {len(summary)} rows and {len(columns_shown)} of "
                            f"{len(summary.columns)} columns; all are in summary.csv")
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
    outcome = task_of(spec).outcome_map(spec)
    if outcome and spec.axes and outcome[0] in frame and len(frame) <= MAX_CHART_CELLS:
        from wheeliekit.reports.sweep_charts import outcome_chart
        page.chart(*outcome_chart(spec, frame, *outcome, units={k: v[0] for k, v in columns.items()}))
    metric = summary["metric"].iloc[0] if len(summary) and "metric" in summary else None
    if metric and spec.axes and (metric in frame or streamed is not None):
        from wheeliekit.reports.html import header_unit
        from wheeliekit.reports.sweep_charts import metric_chart
        drawn = frame if streamed is None else streamed.frame().rename(columns={"mean": metric})
        if len(drawn) <= MAX_CHART_CELLS:
            heading, figure = metric_chart(spec, drawn, metric, header_unit(columns.get(metric, ("", ""))[0]))
            page.chart(heading + ("" if streamed is None else ", each cell the mean over its points"), figure)
        else:
            page.text("Chart", [f"{metric} over the axes is not drawn: {len(drawn):,} cells, more than "
                                f"{MAX_CHART_CELLS:,} (summary.csv holds every one)."])
    shown = frame.head(MAX_ROWS_IN_PAGE)
    if spec.task == "limits":  # a censored value is shown as its bound, never as a number; thesis order
        from wheeliekit.reports.thesis_tables import thesis_order
        from wheeliekit.robustness.balance_limits import shown as bounds_shown
        shown = bounds_shown(thesis_order(frame).head(MAX_ROWS_IN_PAGE))
    note = (f"first {len(shown)} of {stored} rows; all are in results.parquet/"
            + ("" if files_note else " and results.csv")) if stored > len(shown) else ""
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


def export_study(out: str | Path, metric: str | None = None, where: dict | None = None,
                 to: str | Path | None = None, csv: bool | None = None, partition_by: str | None = None) -> dict:
    """Write results.csv, the Parquet dataset results.parquet/, summary.csv and results.html of the
    study folder ``out`` (module docstring); returns the written paths.

    ``metric`` (``--map``): what the heat map and summary.csv show instead of the spec's ``[report]
    map`` or the first metric that varies (a metric the study does not record is refused with
    ConfigError before anything is written); ``where`` ({column: value or (low, high)}): export only
    those points, into ``to`` (default ``out``); ``csv``: write results.csv (None: when the export
    holds at most CSV_MAX_POINTS points); ``partition_by``: a column to partition the Parquet dataset
    by (None: one file per chunk)."""
    from wheeliekit.sweeps.stream import (aggregates, column_plan, result_chunks, study_spec,
                                          summary_from_aggregates)

    out, dest = Path(out), Path(to) if to is not None else Path(out)
    spec = study_spec(out)
    check_map(spec, metric)
    plan = column_plan(out, where)
    if partition_by is not None and partition_by not in plan.names:
        raise ConfigError(f"--partition-by {partition_by!r} is not a column of study {spec.name!r}; expected "
                          f"one of {', '.join(c for c in plan.names if c not in ('point_id', 'error'))}")
    if where and not plan.rows:
        raise ConfigError(f"--where {_where_text(where)}: no point of study {spec.name!r} matches")
    dest.mkdir(parents=True, exist_ok=True)
    columns = _columns(pd.DataFrame(columns=plan.names), spec)
    write_csv = plan.rows <= CSV_MAX_POINTS if csv is None else csv
    whole = plan.rows <= FULL_PAGE_MAX
    agg = None if whole else aggregates(out, spec, plan, where, chunks=iter(()), metric=metric)
    kept, first = [], None
    files = {}

    def chunks():
        nonlocal first
        for chunk in result_chunks(out, where=where, plan=plan):
            if whole:
                kept.append(chunk)
            else:
                agg.add(chunk)
                first = chunk if first is None else first
            yield chunk

    csv_path = dest / "results.csv"
    with _dataset(dest / "results.parquet") as folder, \
            (replacing(csv_path) if write_csv else contextlib.nullcontext()) as partial_csv:
        handle = open(partial_csv, "w", newline="", encoding="utf-8") if write_csv else None
        try:
            _write_parquet(chunks(), plan, folder, partition_by, handle)
        finally:
            if handle is not None:
                handle.close()
    if write_csv:
        files["results_csv"] = str(csv_path)
    files["results_parquet"] = str(dest / "results.parquet")
    write_dictionary(plan.names, dest / "results.columns.csv", columns)
    frame = pd.concat(kept, ignore_index=True) if kept else pd.DataFrame(columns=plan.names)
    summary = summary_frame(frame, spec, metric) if whole else summary_from_aggregates(agg, spec, metric)
    if summary is None:
        raise ConfigError(f"study {spec.name!r} records no metric to summarise over {plan.rows} points")
    with replacing(dest / "summary.csv") as partial:
        summary.to_csv(partial, index=False)
    note = "" if write_csv else (f"results.csv is not written above {CSV_MAX_POINTS:,} points (sweep export "
                                 "--csv writes it); the Parquet dataset results.parquet/ holds every row.")
    shown = frame if whole else (first if first is not None else frame)
    html = sweep_page(spec, shown, summary, columns, streamed=agg, files_note=note).write(dest / "results.html")
    return {**files, "summary_csv": str(dest / "summary.csv"), "html": str(html)}


def _where_text(where: dict) -> str:
    return " ".join(f"{k}={v[0]}:{v[1]}" if isinstance(v, tuple) else f"{k}={v}" for k, v in where.items())


class _dataset:
    """A Parquet dataset folder written whole or not at all: the block writes into a hidden temporary
    folder beside ``path``, which replaces ``path`` (a folder or an older single file) when the block
    ends without an error; on an error it is removed and ``path`` is left as it was."""

    def __init__(self, path: Path):
        self.path, self.partial = path, partial_path(path)

    def __enter__(self) -> Path:
        shutil.rmtree(self.partial, ignore_errors=True)
        self.partial.mkdir(parents=True)
        return self.partial

    def __exit__(self, kind, *exc):
        if kind is not None:
            shutil.rmtree(self.partial, ignore_errors=True)
            return False
        old = self.path.with_name(f".{self.path.name}.{os.getpid()}.old")
        if self.path.exists() or self.path.is_symlink():
            os.replace(self.path, old)
        os.replace(self.partial, self.path)
        if old.is_dir():
            shutil.rmtree(old)
        else:
            old.unlink(missing_ok=True)
        return False


def _parquet_ready(chunk: pd.DataFrame, plan) -> pd.DataFrame:
    """``chunk`` with every text or mixed column as strings (missing stays missing), the types of
    ``plan.arrow_schema``."""
    import numpy as np

    out = chunk.copy()
    for name in plan.names:
        dtype = plan.dtypes[name]
        if not (isinstance(dtype, np.dtype) and dtype.kind in "bif"):
            out[name] = [None if v is None or (isinstance(v, float) and v != v) else str(v) for v in out[name]]
    return out


def _write_parquet(chunks, plan, folder: Path, partition_by: str | None, csv_handle=None) -> None:
    """Write ``chunks`` (the results table's, ``plan``'s columns) into the dataset ``folder``: one file per
    chunk, or partitioned by the column ``partition_by``; each chunk also appended to ``csv_handle``
    (header once) when given."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    schema = plan.arrow_schema()
    batches = []
    for k, chunk in enumerate(chunks):
        if csv_handle is not None:
            chunk.to_csv(csv_handle, index=False, header=k == 0)
        table = pa.Table.from_pandas(_parquet_ready(chunk, plan), schema=schema, preserve_index=False)
        if partition_by is None:
            pq.write_table(table, folder / f"part-{k:05d}.parquet")
        else:
            batches.append(table)
            if sum(t.num_rows for t in batches) >= 100_000:
                _write_partitioned(batches, schema, folder, partition_by, len(list(folder.rglob("*.parquet"))))
                batches = []
    if partition_by is not None and batches:
        _write_partitioned(batches, schema, folder, partition_by, len(list(folder.rglob("*.parquet"))))
    if partition_by is None and not any(folder.iterdir()):  # an empty study: one empty file keeps the schema
        pq.write_table(schema.empty_table(), folder / "part-00000.parquet")
    if csv_handle is not None and not plan.rows:
        pd.DataFrame(columns=plan.names).to_csv(csv_handle, index=False)


def _write_partitioned(tables: list, schema, folder: Path, column: str, offset: int) -> None:
    """Append ``tables`` to the hive-partitioned dataset ``folder`` (by ``column``), new files numbered
    from ``offset``."""
    import pyarrow as pa
    import pyarrow.dataset as ds

    part = ds.partitioning(pa.schema([schema.field(column)]), flavor="hive")
    ds.write_dataset(pa.concat_tables(tables), folder, format="parquet", partitioning=part,
                     basename_template=f"part-{offset}-{{i}}.parquet", existing_data_behavior="overwrite_or_ignore")
