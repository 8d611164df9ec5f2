"""A study folder's results read in chunks, so that nothing grows with the study's size.

``stored_rows`` streams the store's points in point_id order as the row dicts ``results_frame``
builds; ``column_plan`` reads them once to fix every column's name, order and dtype as pandas would
infer them for the whole table; ``result_chunks`` gives the same table as DataFrames of at most
``rows`` rows with those dtypes, so their concatenation equals ``results_frame``'s frame. ``Aggregates``
folds the chunks into what the summary needs (per group of controller × mode × condition × the axes:
count, sum, min and max of every recorded metric), and ``summary_from_aggregates`` gives the same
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
    order, samples, counts, rows = {}, {}, {}, 0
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
    names = list(order)
    run = [c for c in RUN_COLUMNS if c in order]
    names = [c for c in names if c not in run] + run
    dtypes = {}
    for name in names:
        values = list(samples[name].values()) + ([np.nan] if counts[name] < rows else [])
        dtypes[name] = pd.DataFrame({name: values})[name].dtype if values else np.dtype(float)
    return ColumnPlan(names, dtypes, rows)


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
    """The summary's ingredients folded chunk by chunk: for every group of ``keys`` (controller,
    mode, condition: those present) × ``axes`` and every metric column, the count, sum, min and max of
    its numbers (``_numbers``: failed points and text excluded), and whether each metric's numbers vary
    over the study (the default map metric is the first that does)."""

    keys: list
    axes: list
    metrics: list
    groups: dict = field(default_factory=dict)
    first: dict = field(default_factory=dict)
    varies: dict = field(default_factory=dict)
    rows: int = 0
    done: int = 0

    def add(self, frame: pd.DataFrame) -> None:
        """Fold one chunk of the results table into the aggregates."""
        self.rows += len(frame)
        self.done += int((frame["status"] == "done").sum())
        by = [c for c in self.keys + self.axes if c in frame]
        present = [m for m in self.metrics if m in frame]
        if not present or not len(frame):
            return
        numbers = pd.DataFrame({m: _numbers(frame[m]) for m in present})
        for m in present:
            valid = numbers[m].dropna()
            if len(valid):
                self.first.setdefault(m, float(valid.iloc[0]))
                if not self.varies.get(m) and (valid != self.first[m]).any():
                    self.varies[m] = True
        data = pd.concat([frame[by].reset_index(drop=True), numbers.reset_index(drop=True)], axis=1)
        grouped = data.groupby(by, sort=False, dropna=False) if by else [((), data)]
        for key, g in grouped:
            key = key if isinstance(key, tuple) else (key,)
            entry = self.groups.setdefault(key, {m: [0, 0.0, np.inf, -np.inf] for m in self.metrics})
            for m in present:
                v = g[m].dropna()
                if len(v):
                    acc = entry[m]
                    acc[0] += len(v)
                    acc[1] += float(v.sum())
                    acc[2] = min(acc[2], float(v.min()))
                    acc[3] = max(acc[3], float(v.max()))

    def frame(self, metric: str) -> pd.DataFrame:
        """One row per group: its keys and axes, and ``metric``'s mean, min, max and count there (NaN
        where the group holds none of its numbers)."""
        names = [c for c in self.keys + self.axes]
        records = []
        for key, entry in self.groups.items():
            n, total, low, high = entry[metric]
            records.append({**dict(zip(names, key)), "mean": total / n if n else np.nan,
                            "min": low if n else np.nan, "max": high if n else np.nan, "count": n})
        return pd.DataFrame(records, columns=names + ["mean", "min", "max", "count"])


def aggregates(out: str | Path, spec: StudySpec, plan: ColumnPlan, where: dict | None = None,
               chunks: Iterator[pd.DataFrame] | None = None) -> Aggregates:
    """Fold the folder ``out``'s results (``chunks``, else ``result_chunks``) into Aggregates for the
    summary of ``spec``."""
    keys = [c for c in ("controller", "mode", "condition") if c in plan.names]
    metrics = [f"metric_{m}" if f"metric_{m}" in plan.names else m for m in recorded_metrics(spec)]
    agg = Aggregates(keys, [a.name for a in spec.axes], [m for m in metrics if m in plan.names])
    for chunk in chunks if chunks is not None else result_chunks(out, where=where, plan=plan):
        agg.add(chunk)
    return agg


def streamed_map_metric(agg: Aggregates, spec: StudySpec, metric: str | None = None) -> str | None:
    """``results.map_metric`` from the aggregates: ``metric``, else the spec's ``[report] map``, else the
    first recorded metric whose numbers vary, else the first recorded metric; None without metrics."""
    chosen = metric or (spec.report.map if spec.report is not None else None)
    if chosen:
        named = f"metric_{chosen}" if f"metric_{chosen}" in agg.metrics else chosen
        return named if named in agg.metrics else None
    if not agg.metrics:
        return None
    return next((m for m in agg.metrics if agg.varies.get(m)), agg.metrics[0])


def summary_from_aggregates(agg: Aggregates, spec: StudySpec, metric: str | None = None) -> pd.DataFrame | None:
    """``results.summary_frame`` computed from the aggregates (the default pivot: rows the keys × all
    axes but the last, columns the last axis, values the metric's mean; without axes its mean, min,
    max and count per key); None when the study records no metric (the caller then needs the frame)."""
    metric = streamed_map_metric(agg, spec, metric)
    if metric is None:
        return None
    groups = agg.frame(metric)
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
