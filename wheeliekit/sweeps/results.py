"""A study folder's results as tables: one row per point sorted by point_id (run_ columns last),
the summary pivoted like the seeds' tables, and the column dictionary."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from wheeliekit.errors import ConfigError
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
    """A point's metrics as columns; one named like a fixed, run or input column (a store written
    when lift-off metrics included IPOPT's "status") becomes metric_<name>, never overwriting it."""
    taken = {*FIXED_COLUMNS, *RUN_COLUMNS, *inputs}
    return {(f"metric_{k}" if k in taken else k): v for k, v in metrics.items()}


def results_frame(out: str | Path) -> tuple[pd.DataFrame, StudySpec]:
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
    """Rows: controller (× mode × condition) × all axes but the last; columns: the last axis;
    values: the first recorded metric (mean over samples)."""
    if frame.empty:
        return frame
    if spec.task == "limits":  # rows controller × quantity, columns mode-condition, as the thesis
        from wheeliekit.robustness.balance_limits import thesis_layout
        return thesis_layout(frame[frame["status"] == "done"])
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
    from wheeliekit.robustness.wheelie_families import SUMMARY_COLUMNS
    from wheeliekit.sim.balance import BALANCE_COLUMNS
    from wheeliekit.robustness.sensor_error import COLUMNS as SENSOR_COLUMNS
    from wheeliekit.sweeps.robust_tasks import INPUT_COLUMNS, ROBUST_TUNE_COLUMNS, SENSOR_SCENARIO
    from wheeliekit.sweeps.tasks import LIFTOFF_COLUMNS

    robust_columns = {**INPUT_COLUMNS, **(ROBUST_TUNE_COLUMNS if spec.task == "robust-tune" else {}),
               **(SENSOR_COLUMNS if spec.scenario == SENSOR_SCENARIO else {})}
    known = {**SUMMARY_COLUMNS, **robust_columns, **(LIFTOFF_COLUMNS if spec.task == "liftoff" else {}), "limit": ("as the searched quantity", f"largest stable {spec.limit.name}" if spec.limit else ""),
             "limit_evaluations": ("-", "simulations the bisection used"),
             "limit_censored": ("-", "upper: stable at the search's high end (the limit is at least that); "
                                "lower: unstable at its low end (at most that); empty: a result"),
             "table": ("-", "the thesis table the cell belongs to (6.1–6.4)"),
             "max_abs_theta3": ("rad", "largest |θ3|"), "max_abs_voltage": ("V", "largest |V|"),
             **{f"final_{k}": (BALANCE_COLUMNS[k][0], f"{BALANCE_COLUMNS[k][1]} at the end") for k in ("v", "omega", "dtheta3", "theta3")}}
    out = {**FIXED_COLUMNS, **RUN_COLUMNS}
    for c in frame.columns:
        if c not in out:
            out[c] = known.get(c, ("as the parameter" if c in spec.parameter_names() else "-",
                                   f"the swept parameter {c}" if c in spec.parameter_names() else f"{c} (see the study's task)"))
    return out
