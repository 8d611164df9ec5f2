"""A study folder's results read in chunks, so that nothing grows with the study's size.

``stored_rows`` streams the store's points in point_id order as the row dicts ``results_frame``
builds; ``column_plan`` reads them once to fix every column's name, order and dtype as pandas would
infer them for the whole table; ``result_chunks`` gives the same table as DataFrames of at most
``rows`` rows with those dtypes, so their concatenation equals ``results_frame``'s frame. ``Aggregates``
folds the chunks into what the summary needs (per group of controller × mode × condition × the axes:
count, sum, min and max of the summary's metric, at most one row a group), and ``summary_from_aggregates`` gives the same
table ``summary_frame`` gives from the whole frame.

A ``where`` filter ({column: value or (low, high)}) keeps the points whose input (or status) equals
the value, or lies in [low, high]: the subset a re-export writes.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import numpy as np
import pandas as pd

from wheeliekit.errors import ConfigError
from wheeliekit.sweeps.results import RUN_COLUMNS, metric_columns, recorded_metrics
from wheeliekit.sweeps.spec import StudySpec
from wheeliekit.sweeps.store import Store

CHUNK_ROWS = 20_000  # rows per chunk read from the store (about 30 MB as a DataFrame)
FETCH_ROWS = 2_000  # rows per SQLite fetch


def _open(out: Path) -> tuple[Store, StudySpec]:
    if not Store.exists(out):
        raise ConfigError(f"{out}: no study here (no {out / 'study.sqlite'})")
    store = Store(out)
    return store, StudySpec.model_validate_json(store.meta()["spec"])


def study_spec(out: str | Path) -> StudySpec:
    """The StudySpec stored in the study folder ``out`` (ConfigError when it holds no study)."""
    store, spec = _open(Path(out))
    store.close()
    return spec


def _selected(row: dict, where: dict | None) -> bool:
    """Whether ``row`` passes ``where`` ({column: value or (low, high)}, every condition)."""
    for name, wanted in (where or {}).items():
        value = row.get(name)
        if isinstance(wanted, tuple):
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not wanted[0] <= value <= wanted[1]:
                return False
        elif value != wanted and str(value) != str(wanted):
            return False
    return True


def stored_rows(out: str | Path, where: dict | None = None) -> Iterator[dict]:
    """The folder ``out``'s points, one dict each in point_id order, with the columns (and their order)
    of ``results_frame``'s rows before its run columns move last; ``where`` keeps a subset."""
    store, _ = _open(Path(out))
    try:
        cursor = store.rows()
        while batch := cursor.fetchmany(FETCH_ROWS):
            for pid, seq, inputs, status, metrics, error, wall, host, worker, finished in batch:
                inputs = json.loads(inputs)
                row = {"point_id": pid, "seq": seq, **inputs, "status": status, "error": error,
                       **metric_columns(json.loads(metrics), inputs), "run_wall_s": wall,
                       "run_host": host, "run_worker": worker, "run_finished": finished}
                if _selected(row, where):
                    yield row
    finally:
        store.close()


@dataclass(frozen=True)
class ColumnPlan:
    """Every column of a study's results table: ``names`` in the table's order (run columns last),
    ``dtypes`` the dtype pandas infers for each over the whole table, and ``rows`` how many rows it has."""

    names: list
    dtypes: dict
    rows: int
    varies: dict = field(default_factory=dict)
    """Each column whose numbers (true/false as 1/0, text read as a number where it is one) take more
    than one value over the table → True."""

    def arrow_schema(self):
        """The Parquet schema of the table: bool, int64, float64, else text (missing stays null)."""
        import pyarrow as pa

        kinds = {"b": pa.bool_(), "i": pa.int64(), "f": pa.float64()}
        return pa.schema([(c, kinds.get(np.dtype(self.dtypes[c]).kind if _is_numpy(self.dtypes[c]) else "",
                                        pa.string())) for c in self.names])


def _is_numpy(dtype) -> bool:
    return isinstance(dtype, np.dtype)


def column_plan(out: str | Path, where: dict | None = None) -> ColumnPlan:
    """Read the folder ``out``'s points once (``stored_rows``): each column's first appearance fixes its
    place, and one value of each Python type it holds (plus a missing one where a row lacks it) fixes
    the dtype pandas gives the whole column."""
    order, samples, counts, rows, first, varies = {}, {}, {}, 0, {}, {}
    for row in stored_rows(out, where):
        rows += 1
        for name, value in row.items():
            if name not in order:
                order[name] = len(order)
                samples[name] = {}
            kind = type(value).__name__
            if kind not in samples[name]:
                samples[name][kind] = value
            counts[name] = counts.get(name, 0) + 1
            if name not in varies:
                number = _number(value)
                if number == number:  # not NaN
                    if name not in first:
                        first[name] = number
                    elif number != first[name]:
                        varies[name] = True
    names = list(order)
    run = [c for c in RUN_COLUMNS if c in order]
    names = [c for c in names if c not in run] + run
    dtypes = {}
    for name in names:
        values = list(samples[name].values()) + ([np.nan] if counts[name] < rows else [])
        dtypes[name] = pd.DataFrame({name: values})[name].dtype if values else np.dtype(float)
    return ColumnPlan(names, dtypes, rows, varies)


def _number(value) -> float:
    """``value`` as the summary reads it (``_numbers``): true/false 1/0, a number, text that is a
    number; else NaN."""
    if isinstance(value, (bool, int, float)):
        return float(value)
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return float("nan")
    return float("nan")


def result_chunks(out: str | Path, rows: int = CHUNK_ROWS, where: dict | None = None,
                  plan: ColumnPlan | None = None) -> Iterator[pd.DataFrame]:
    """The folder ``out``'s results table as DataFrames of at most ``rows`` rows, in point_id order,
    each with ``plan``'s columns and dtypes (``column_plan``'s when not given): their concatenation is
    ``results_frame``'s frame (of the ``where`` subset)."""
    plan = plan or column_plan(out, where)
    batch = []

    def framed(records: list[dict]) -> pd.DataFrame:
        frame = pd.DataFrame(records, columns=plan.names)
        for name in plan.names:
            if frame[name].dtype != plan.dtypes[name]:
                frame[name] = frame[name].astype(plan.dtypes[name])
        return frame

    for row in stored_rows(out, where):
        batch.append(row)
        if len(batch) == rows:
            yield framed(batch)
            batch = []
    if batch:
        yield framed(batch)


def _numbers(values: pd.Series) -> pd.Series:
    """A metric as numbers: true/false as 1/0, text and failed points NaN (as the summary reads it)."""
    if values.dtype == bool:
        return values.astype(float)
    return pd.to_numeric(values, errors="coerce")


@dataclass
class Aggregates:
    """The summary's ingredients folded chunk by chunk for one ``metric``: for every group of ``keys``
    (controller, mode, condition: those present) × ``axes``, the count, sum, min and max of its numbers
    (``_numbers``: failed points and text excluded), kept as a table of at most one row a group
    (``parts``: the partial tables, merged whenever they outgrow ``MERGE_ROWS`` rows), and the rows
    and done points seen."""

    keys: list
    axes: list
    metric: str | None
    parts: list = field(default_factory=list)
    rows: int = 0
    done: int = 0

    MERGE_ROWS = 200_000

    def add(self, frame: pd.DataFrame) -> None:
        """Fold ``frame``, one chunk of the results table (``result_chunks``'), into the aggregates."""
        self.rows += len(frame)
        self.done += int((frame["status"] == "done").sum())
        if self.metric is None or self.metric not in frame or not len(frame):
            return
        by = [c for c in self.keys + self.axes if c in frame]
        data = frame[by].assign(_v=_numbers(frame[self.metric]).to_numpy())
        if by:
            part = data.groupby(by, sort=False, dropna=False)["_v"].agg(["count", "sum", "min", "max"]).reset_index()
        else:
            v = data["_v"]
            part = pd.DataFrame({"count": [int(v.count())], "sum": [float(v.sum())], "min": [v.min()], "max": [v.max()]})
        self.parts.append(part)
        if sum(len(p) for p in self.parts) > self.MERGE_ROWS:
            self.parts = [self._merged()]

    def _merged(self) -> pd.DataFrame:
        data = pd.concat(self.parts, ignore_index=True)
        by = [c for c in self.keys + self.axes if c in data]
        if not by:
            return pd.DataFrame({"count": [data["count"].sum()], "sum": [data["sum"].sum()],
                                 "min": [data["min"].min()], "max": [data["max"].max()]})
        return data.groupby(by, sort=False, dropna=False).agg(
            count=("count", "sum"), sum=("sum", "sum"), min=("min", "min"), max=("max", "max")).reset_index()

    def frame(self, metric: str | None = None) -> pd.DataFrame:
        """One row per group: its keys and axes, and the metric's mean, min, max and count there (NaN
        where the group holds none of its numbers). ``metric``: the aggregated one (a check)."""
        if metric is not None and metric != self.metric:
            raise ValueError(f"aggregated {self.metric!r}, not {metric!r}")
        names = [c for c in self.keys + self.axes]
        if not self.parts:
            return pd.DataFrame(columns=names + ["mean", "min", "max", "count"])
        merged = self._merged()
        self.parts = [merged]
        counts = merged["count"].astype(int)
        mean = (merged["sum"] / counts).where(counts > 0)
        return merged[[c for c in names if c in merged]].assign(mean=mean, min=merged["min"], max=merged["max"],
                                                                  count=counts)


def aggregates(out: str | Path, spec: StudySpec, plan: ColumnPlan, where: dict | None = None,
               chunks: Iterator[pd.DataFrame] | None = None, metric: str | None = None) -> Aggregates:
    """Aggregates of the summary's metric (``streamed_map_metric`` of ``metric``) for the study ``spec``
    in folder ``out`` whose table ``plan`` describes (``column_plan``'s, of the ``where`` subset), folded
    from ``chunks`` (default ``result_chunks`` of that subset; an empty iterator: fold them later with
    ``add``)."""
    keys = [c for c in ("controller", "mode", "condition") if c in plan.names]
    agg = Aggregates(keys, [a.name for a in spec.axes], streamed_map_metric(plan, spec, metric))
    for chunk in chunks if chunks is not None else result_chunks(out, where=where, plan=plan):
        agg.add(chunk)
    return agg


def streamed_map_metric(plan: ColumnPlan, spec: StudySpec, metric: str | None = None) -> str | None:
    """``results.map_metric`` from the column plan: ``metric``, else the spec's ``[report] map``, else the
    first recorded metric whose numbers vary, else the first recorded metric; None without metrics."""
    chosen = metric or (spec.report.map if spec.report is not None else None)
    names = [chosen] if chosen else recorded_metrics(spec)
    columns = [c for c in (f"metric_{m}" if f"metric_{m}" in plan.names else m for m in names) if c in plan.names]
    if not columns:
        return None
    return next((c for c in columns if plan.varies.get(c)), columns[0])


def summary_from_aggregates(agg: Aggregates, spec: StudySpec, metric: str | None = None) -> pd.DataFrame | None:
    """``results.summary_frame`` of the study ``spec`` computed from the aggregates ``agg`` (the default pivot: rows the keys × all
    axes but the last, columns the last axis, values the metric's mean; without axes its mean, min,
    max and count per key); None when the study records no metric (the caller then needs the frame)."""
    metric = agg.metric
    if metric is None:
        return None
    groups = agg.frame()
    keys, axes = agg.keys, agg.axes
    if not len(groups):
        return pd.DataFrame()
    if axes:
        table = groups.rename(columns={"mean": "_v"}).pivot_table(index=keys + axes[:-1], columns=axes[-1],
                                                                  values="_v", aggfunc="mean")
        table.columns = [f"{axes[-1]}={c:g}" if isinstance(c, float) else f"{axes[-1]}={c}" for c in table.columns]
    else:
        table = groups.set_index(keys)[["mean", "min", "max", "count"]].sort_index()
        table["count"] = table["count"].astype(int)
    table = table.reset_index()
    table.insert(0, "metric", metric)
    return table
