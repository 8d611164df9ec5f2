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


def summary_frame(frame: pd.DataFrame, spec: StudySpec) -> pd.DataFrame:
    """The summary of ``frame`` (results_frame's) for ``spec``. Rows: controller (× mode ×
    condition) × all axes but the last; columns: the last axis; values: the first recorded metric
    (mean over samples); a task with its own layout (the limit tables) gives it instead."""
    if frame.empty:
        return frame
    own = task_of(spec).summary(frame)
    if own is not None:
        return own
    metric = next((m for m in (spec.metrics or []) if m in frame), None)
    metric = metric or next(c for c in frame.columns if c not in FIXED_COLUMNS and c not in RUN_COLUMNS
                            and c not in spec.parameter_names() and c != "reason")
    keys = [c for c in ("controller", "mode", "condition") if c in frame]
    axes = [a.name for a in spec.axes]
    values = pd.to_numeric(frame[metric], errors="coerce") if frame[metric].dtype != bool else frame[metric].astype(float)
    data = frame.assign(_v=values)
    if axes:
        table = data.pivot_table(index=keys + axes[:-1], columns=axes[-1], values="_v", aggfunc="mean")
        table.columns = [f"{axes[-1]}={c:g}" if isinstance(c, float) else f"{axes[-1]}={c}" for c in table.columns]
    else:
        table = data.groupby(keys)["_v"].agg(["mean", "min", "max", "count"])
    table = table.reset_index()
    table.insert(0, "metric", metric)
    return table


def column_dictionary(frame: pd.DataFrame, spec: StudySpec) -> dict:
    """Each column of ``frame`` (results_frame's) → (unit, meaning) for the study ``spec``: the fixed
    and run columns, the verdict columns every scenario shares (wheelie_families.SUMMARY_COLUMNS),
    the study's task's own columns, then the swept parameters."""
    from wheeliekit.robustness.wheelie_families import SUMMARY_COLUMNS

    known = {**SUMMARY_COLUMNS, **task_of(spec).columns(spec)}
    out = {**FIXED_COLUMNS, **RUN_COLUMNS}
    for c in frame.columns:
        if c not in out:
            out[c] = known.get(c, ("as the parameter" if c in spec.parameter_names() else "-",
                                   f"the swept parameter {c}" if c in spec.parameter_names() else f"{c} (see the study's task)"))
    return out
