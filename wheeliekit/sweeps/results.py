"""A study folder's results as tables: one row per point sorted by point_id (run_ columns last),
the summary pivoted like the seeds' tables, and the column dictionary."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from wheeliekit.errors import ConfigError
from wheeliekit.sweeps.registry import task_of
from wheeliekit.sweeps.spec import StudySpec
from wheeliekit.sweeps.store import Store

RUN_COLUMNS = {"run_wall_s": ("s", "wall-clock time of the point"), "run_host": ("-", "host"),
               "run_worker": ("-", "worker process"), "run_finished": ("s", "UNIX time it finished")}
FIXED_COLUMNS = {"point_id": ("-", "stable id: hash of the point's inputs"),
                 "seq": ("-", "position in the study's expansion order"),
                 "controller": ("-", "controller"), "mode": ("-", "operating mode"),
                 "condition": ("-", "speed condition (§6.1): still, vmax, wmax, both"),
                 "scenario": ("-", "scenario"), "status": ("-", "done or failed"),
                 "error": ("-", "why a point failed")}


def metric_columns(metrics: dict, inputs: dict) -> dict:
    """A point's ``metrics`` (name → value) as columns; one named like a fixed, run or input column
    (of ``inputs``), such as a stored "status" metric, becomes metric_<name>, never overwriting it."""
    taken = {*FIXED_COLUMNS, *RUN_COLUMNS, *inputs}
    return {(f"metric_{k}" if k in taken else k): v for k, v in metrics.items()}


def results_frame(out: str | Path) -> tuple[pd.DataFrame, StudySpec]:
    """The study folder ``out``'s points as a frame (one row per point, sorted by point_id, run_
    columns last) and its StudySpec; ConfigError when the folder holds no study."""
    out = Path(out)
    if not Store.exists(out):
        raise ConfigError(f"{out}: no study here (no {out / 'study.sqlite'})")
    store = Store(out)
    try:
        spec = StudySpec.model_validate_json(store.meta()["spec"])
        rows = []
        for pid, seq, inputs, status, metrics, error, wall, host, worker, finished in store.rows():
            inputs = json.loads(inputs)
            rows.append({"point_id": pid, "seq": seq, **inputs, "status": status, "error": error,
                         **metric_columns(json.loads(metrics), inputs), "run_wall_s": wall,
                         "run_host": host, "run_worker": worker, "run_finished": finished})
    finally:
        store.close()
    frame = pd.DataFrame(rows)
    if frame.empty:
        return frame, spec
    run_cols = [c for c in RUN_COLUMNS if c in frame]
    frame = frame[[c for c in frame.columns if c not in run_cols] + run_cols]
    return frame.sort_values("point_id", kind="mergesort").reset_index(drop=True), spec


def recorded_metrics(spec: StudySpec) -> list[str]:
    """The metric names each point of ``spec`` records: its ``metrics``, else all its task's."""
    return list(spec.metrics or task_of(spec).metric_names(spec))


def _numbers(values: pd.Series) -> pd.Series:
    """A metric as numbers: true/false as 1/0, text and failed points NaN."""
    if values.dtype == bool:
        return values.astype(float)
    return pd.to_numeric(values, errors="coerce")


def map_metric(frame: pd.DataFrame, spec: StudySpec, metric: str | None = None) -> str | None:
    """The metric column of ``frame`` the heat map and the summary pivot show: ``metric`` (e.g.
    ``--map``), else the spec's ``[report] map``, else the first recorded metric whose values vary
    over the points, else the first recorded metric; None when ``frame`` holds none. A metric
    stored under another column's name is its metric_<name> column (metric_columns)."""
    chosen = metric or (spec.report.map if spec.report is not None else None)
    names = [chosen] if chosen else recorded_metrics(spec)
    columns = [f"metric_{m}" if f"metric_{m}" in frame else m for m in names]
    columns = [c for c in columns if c in frame]
    if not columns:
        return None
    varying = (c for c in columns if _numbers(frame[c]).dropna().nunique() > 1)
    return next(varying, columns[0])


def check_map(spec: StudySpec, metric: str | None) -> None:
    """Refuse a ``metric`` (``--map``) that ``spec`` does not record: ConfigError in one line."""
    recorded = recorded_metrics(spec)
    if metric is not None and metric not in recorded:
        raise ConfigError(f"--map {metric!r} is not a metric of study {spec.name!r}; expected one of "
                          f"{', '.join(recorded)}")


def summary_frame(frame: pd.DataFrame, spec: StudySpec, metric: str | None = None) -> pd.DataFrame:
    """The summary of ``frame`` (results_frame's) for ``spec``. Rows: controller (× mode ×
    condition) × all axes but the last; columns: the last axis; values: the mapped metric (map_metric of ``metric``; mean over samples); a task with its own
    layout (the limit tables) gives it instead."""
    if frame.empty:
        return frame
    own = task_of(spec).summary(frame)
    if own is not None:
        return own
    metric = map_metric(frame, spec, metric)
    metric = metric or next(c for c in frame.columns if c not in FIXED_COLUMNS and c not in RUN_COLUMNS
                            and c not in spec.parameter_names() and c != "reason")
    keys = [c for c in ("controller", "mode", "condition") if c in frame]
    axes = [a.name for a in spec.axes]
    data = frame.assign(_v=_numbers(frame[metric]))
    if axes:
        table = data.pivot_table(index=keys + axes[:-1], columns=axes[-1], values="_v", aggfunc="mean")
        table.columns = [f"{axes[-1]}={c:g}" if isinstance(c, float) else f"{axes[-1]}={c}" for c in table.columns]
    else:
        table = data.groupby(keys)["_v"].agg(["mean", "min", "max", "count"])
    table = table.reset_index()
    table.insert(0, "metric", metric)
    return table


def parameter_columns(spec: StudySpec) -> dict:
    """Each parameter or input ``spec`` sets (axes, sampling ranges, base) → (unit, meaning): the
    task's own inputs, else the parameter dictionary (the units and descriptions of the plant's
    parameter models, wheeliekit.params); a limit search's ``limit`` in its quantity's unit."""
    task = task_of(spec)
    inputs = task.inputs(spec)
    described = task.base_params(spec).describe().set_index("name")
    swept = {a.name for a in spec.axes} | set(spec.sampling.ranges if spec.sampling else {})

    def entry(name: str) -> tuple[str, str]:
        if name in inputs:
            return inputs[name].unit, inputs[name].meaning
        if name in described.index:
            return str(described.at[name, "unit"]), str(described.at[name, "meaning"])
        return "-", ""

    out = {}
    for name in spec.parameter_names():
        unit, meaning = entry(name)
        out[name] = (unit, f"{'swept' if name in swept else 'fixed'} parameter {name}" + (f": {meaning}" if meaning else ""))
    if spec.limit is not None and entry(spec.limit.name)[0] != "-":
        out["limit"] = (entry(spec.limit.name)[0], f"largest stable {spec.limit.name}")
    return out


def column_dictionary(frame: pd.DataFrame, spec: StudySpec) -> dict:
    """Each column of ``frame`` → (unit, meaning) for the study ``spec``: the fixed and run columns, the verdict columns
    every scenario shares (wheelie_families.SUMMARY_COLUMNS), the study's task's own columns, then
    the parameters it sets (parameter_columns: units from the parameter dictionary)."""
    from wheeliekit.robustness.wheelie_families import SUMMARY_COLUMNS

    parameters = parameter_columns(spec)
    known = {**SUMMARY_COLUMNS, **task_of(spec).columns(spec), **parameters}
    out = {**FIXED_COLUMNS, **RUN_COLUMNS}
    for c in frame.columns:
        if c not in out:
            out[c] = known.get(c, ("-", f"{c} (see the study's task)"))
    return out
