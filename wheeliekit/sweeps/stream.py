"""A study folder's results read in chunks, so that nothing grows with the study's size.

``stored_rows`` streams the store's points in point_id order as the row dicts ``results_frame``
builds; ``column_plan`` reads them once to fix every column's name, order and dtype as pandas would
infer them for the whole table; ``result_chunks`` gives the same table as DataFrames of at most
``rows`` rows with those dtypes, so their concatenation equals ``results_frame``'s frame. ``Aggregates``
folds the chunks into what the summary needs (per group of controller × mode × condition × the axes:
rows seen, count and sum of the summary's metric, as dense arrays over the coded values), and ``summary_from_aggregates`` gives the same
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
from wheeliekit.sweeps.results import RUN_COLUMNS, _numbers, metric_columns, recorded_metrics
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


class _Codes:
    """The distinct values of one column in the order first seen, each with its code 0, 1, …"""

    def __init__(self):
        self.values, self.code = [], {}

    def encode(self, column: pd.Series) -> np.ndarray:
        """The codes of ``column``'s values (new values get the next codes)."""
        for value in pd.unique(column):
            if value not in self.code:
                self.code[value] = len(self.values)
                self.values.append(value)
        return column.map(self.code).to_numpy(dtype=np.int64)

    def ordered(self) -> list:
        """The codes in the order of their values (as a sort of the values would put them)."""
        return sorted(range(len(self.values)), key=lambda c: self.values[c])


@dataclass
class Aggregates:
    """The summary's ingredients folded chunk by chunk for one ``metric``: for every group of ``keys``
    (controller, mode, condition: those present) × ``axes``, the rows seen and the count and sum (and,
    without axes, the min and max) of the metric's numbers (``_numbers``: failed points and text excluded). Each column's values
    are coded as they come (``_Codes``); the groups are dense arrays over the key combinations × the
    axes' codes (``sizes``: each axis's number of values, grown when more come): 16 bytes a group with
    axes (rows, count, sum; the summary's pivot shows the mean), 32 without (min and max too), so a
    million groups take 16 MB and no Python object each; and the rows and done points seen."""

    keys: list
    axes: list
    metric: str | None
    sizes: list = field(default_factory=list)
    rows: int = 0
    done: int = 0

    def __post_init__(self):
        self._key_codes = _Codes()
        self._axis_codes = [_Codes() for _ in self.axes]
        self.sizes = list(self.sizes) if self.sizes else [1] * len(self.axes)
        self._arrays = None  # (seen, count, sum, min, max), each (key combinations, prod(sizes))

    def _cells(self) -> int:
        return int(np.prod(self.sizes)) if self.sizes else 1

    def _grow(self, combos: int, sizes: list) -> None:
        """Make room for ``combos`` key combinations and axes of ``sizes`` values, keeping what is held."""
        old, old_sizes = self._arrays, self.sizes
        if old is not None and combos <= old[0].shape[0] and all(n <= m for n, m in zip(sizes, old_sizes)):
            return
        combos = max(combos, old[0].shape[0] if old is not None else 0)
        sizes = [max(n, m) for n, m in zip(sizes, old_sizes)] if old is not None else sizes
        shape = (combos, int(np.prod(sizes)) if sizes else 1)
        extremes = shape if not self.axes else (0, 0)  # min and max: only the summary without axes shows them
        fresh = (np.zeros(shape, np.int32), np.zeros(shape, np.int32), np.zeros(shape),
                 np.full(extremes, np.inf), np.full(extremes, -np.inf))
        if old is not None:
            held = old[0].shape
            index = np.arange(held[1])
            if self.axes:  # re-address the held cells in the larger axes
                digits = np.unravel_index(index, old_sizes)
                index = np.ravel_multi_index(digits, sizes)
            for new, was in zip(fresh, old):
                if was.size:
                    new[:held[0], index] = was
        self._arrays, self.sizes = fresh, list(sizes)

    def add(self, frame: pd.DataFrame) -> None:
        """Fold ``frame``, one chunk of the results table (``result_chunks``'), into the aggregates."""
        self.rows += len(frame)
        self.done += int((frame["status"] == "done").sum())
        if self.metric is None or self.metric not in frame or not len(frame):
            return
        keys = [c for c in self.keys if c in frame]
        combo = self._key_codes.encode(pd.Series(list(zip(*(frame[c] for c in keys))) if keys else [()] * len(frame),
                                                 index=frame.index))
        codes = [axis.encode(frame[name]) for axis, name in zip(self._axis_codes, self.axes)]
        self._grow(len(self._key_codes.values), [max(len(a.values), n) for a, n in zip(self._axis_codes, self.sizes)])
        cell = np.ravel_multi_index(codes, self.sizes) if self.axes else np.zeros(len(frame), np.int64)
        flat = combo * self._arrays[0].shape[1] + cell
        values = _numbers(frame[self.metric]).to_numpy(dtype=float)
        valid = ~np.isnan(values)
        seen, count, total, low, high = (a.reshape(-1) for a in self._arrays)
        np.add.at(seen, flat, 1)
        np.add.at(count, flat[valid], 1)
        np.add.at(total, flat[valid], values[valid])
        if low.size:
            np.minimum.at(low, flat[valid], values[valid])
            np.maximum.at(high, flat[valid], values[valid])

    def cells(self) -> int:
        """How many groups hold at least one row."""
        return 0 if self._arrays is None else int((self._arrays[0] > 0).sum())

    def frame(self, metric: str | None = None) -> pd.DataFrame:
        """One row per group that holds a row: its keys and axes, and the metric's mean, min, max and
        count there (NaN where the group holds none of its numbers). ``metric``: the aggregated one (a
        check)."""
        if metric is not None and metric != self.metric:
            raise ValueError(f"aggregated {self.metric!r}, not {metric!r}")
        names = list(self.keys) + list(self.axes)
        if self._arrays is None:
            return pd.DataFrame(columns=names + ["mean", "min", "max", "count"])
        seen, count, total, low, high = self._arrays
        combo, cell = np.nonzero(seen)
        n = count[combo, cell]
        records = {}
        key_values = [self._key_codes.values[c] for c in combo]
        for k, name in enumerate(self.keys):
            records[name] = [v[k] for v in key_values]
        if self.axes:
            digits = np.unravel_index(cell, self.sizes)
            for axis, name, d in zip(self._axis_codes, self.axes, digits):
                records[name] = [axis.values[c] for c in d]
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.where(n > 0, total[combo, cell] / np.maximum(n, 1), np.nan)
        extremes = (low[combo, cell], high[combo, cell]) if low.size else (np.full(len(n), np.nan),) * 2
        records.update(mean=mean, min=np.where(n > 0, extremes[0], np.nan), max=np.where(n > 0, extremes[1], np.nan),
                       count=n.astype(np.int64))
        return pd.DataFrame(records, columns=names + ["mean", "min", "max", "count"])

    def pivot(self) -> pd.DataFrame:
        """The summary's pivot without a table of the groups: rows the key combinations × every axis
        but the last (in the order of their values), columns the last axis's values, cells the mean;
        rows and columns without a number are left out (as ``DataFrame.pivot_table`` does)."""
        _, count, total, _, _ = self._arrays
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.where(count > 0, total / np.maximum(count, 1), np.nan)
        last = self._axis_codes[-1]
        inner = self.axes[:-1]
        lead_sizes, n_last = self.sizes[:-1], self.sizes[-1]
        cube = mean.reshape(mean.shape[0], int(np.prod(lead_sizes)) if lead_sizes else 1, n_last)
        lead_orders = [a.ordered() for a in self._axis_codes[:-1]]
        rows, index = [], []
        for combo in self._key_codes.ordered():
            key = self._key_codes.values[combo]
            for digits in (np.array(np.meshgrid(*lead_orders, indexing="ij")).reshape(len(lead_orders), -1).T
                           if lead_orders else [()]):
                position = int(np.ravel_multi_index(tuple(int(d) for d in digits), lead_sizes)) if lead_sizes else 0
                rows.append(cube[combo, position])
                index.append((*key, *(a.values[int(d)] for a, d in zip(self._axis_codes[:-1], digits))))
        order = last.ordered()
        table = np.array(rows)[:, order] if rows else np.empty((0, len(order)))
        keep_rows = ~np.all(np.isnan(table), axis=1)
        keep_columns = ~np.all(np.isnan(table), axis=0)
        table = table[keep_rows][:, keep_columns]
        labels = [last.values[c] for c, kept in zip(order, keep_columns) if kept]
        frame = pd.DataFrame(table, columns=[f"{self.axes[-1]}={c:g}" if isinstance(c, float) else f"{self.axes[-1]}={c}"
                                              for c in labels])
        index = [i for i, kept in zip(index, keep_rows) if kept]
        names = list(self.keys) + list(inner)
        lead = pd.DataFrame(index, columns=names) if index else pd.DataFrame(columns=names)
        return pd.concat([lead, frame], axis=1)


def aggregates(out: str | Path, spec: StudySpec, plan: ColumnPlan, where: dict | None = None,
               chunks: Iterator[pd.DataFrame] | None = None, metric: str | None = None) -> Aggregates:
    """Aggregates of the summary's metric (``streamed_map_metric`` of ``metric``) for the study ``spec``
    in folder ``out`` whose table ``plan`` describes (``column_plan``'s, of the ``where`` subset), folded
    from ``chunks`` (default ``result_chunks`` of that subset; an empty iterator: fold them later with
    ``add``)."""
    keys = [c for c in ("controller", "mode", "condition") if c in plan.names]
    agg = Aggregates(keys, [a.name for a in spec.axes], streamed_map_metric(plan, spec, metric),
                     [len(a.points()) for a in spec.axes])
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
    if not agg.cells():
        return pd.DataFrame()
    if agg.axes:
        table = agg.pivot()
    else:
        groups = agg.frame()
        table = groups.set_index(agg.keys)[["mean", "min", "max", "count"]].sort_index()
        table["count"] = table["count"].astype(int)
        table = table.reset_index()
    table.insert(0, "metric", metric)
    return table
