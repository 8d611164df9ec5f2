"""What runs in a worker process (local pool or Dask): ``evaluate_chunk`` evaluates a chunk of
points with the study's task, and ``warm_up`` prepares the coordinator before the local pool forks.

A design is deterministic, so each controller is designed once per process (the shared design
cache, ``sweeps.designs``, keeps it across chunks, and ``warm_up`` designs them before the fork).
``evaluate_chunk`` never raises: a failing point comes back as failed with its reason. Its first
result carries the chunk's timing under ``chunk`` (setup, designs, whole chunk), which the runner
sums into RunSummary.stages.
"""

from __future__ import annotations

import os
import time

from wheeliekit.sweeps.registry import task_of
from wheeliekit.sweeps.spec import StudySpec
from wheeliekit.sweeps.tasks.base import Context


def warm_up(spec_json: str) -> None:
    """Build the study's models and design its controllers once in this process (``spec_json``: the
    StudySpec as JSON), so forked workers inherit them instead of each rebuilding; a design that
    fails here is left to the points, which record it."""
    spec = StudySpec.model_validate_json(spec_json)
    task = task_of(spec)
    task.warm_up(spec, Context(spec, task, spec_json))


def evaluate_chunk(spec_json: str, points: list[dict]) -> list[dict]:
    """Evaluate ``points`` ({point_id, inputs}) of the study ``spec_json`` (StudySpec as JSON).

    Returns one record per point (point_id, status, metrics, error, wall_s [s], host, worker,
    finished [UNIX s]); the first also carries ``chunk``: {setup_s (spec, context), design_s,
    wall_s and cpu_s (the whole chunk) [s], started, worker, points}."""
    started, start, cpu = time.time(), time.perf_counter(), time.process_time()
    spec = StudySpec.model_validate_json(spec_json)
    task = task_of(spec)
    ctx = Context(spec, task, spec_json)
    keep = spec.metrics or task.metric_names(spec)
    setup = time.perf_counter() - start
    out = task.evaluate(ctx, points, keep)
    if out:
        out[0]["chunk"] = {"setup_s": setup, "design_s": ctx.design_s, "wall_s": time.perf_counter() - start,
                           "cpu_s": time.process_time() - cpu, "started": started, "worker": str(os.getpid()),
                           "points": len(points)}
    return out
