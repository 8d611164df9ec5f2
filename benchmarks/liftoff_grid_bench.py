"""Benchmark of lift-off grids (registered in run.py as ``liftoff_grid_vs_opti``).

A 100-point lift-off study (user mass 60–110 kg × shoulder offset −0.02…+0.10 m, 10 × 10, every
point converges) run with ``run_study(..., workers=2)`` from a process that has not built the
lift-off NLP yet (the study pays its build), against the plain CasADi Opti script rebuilt per point
(opti_baseline.py) on a sample of the same points, half timed before the study and half after, in
the same run. Every study point's J is checked against a cold solve of the same problem.
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

GRID_STUDY = """
[study]
name = "bench-liftoff-grid"
plant = "wheelie"
task = "liftoff"
controllers = ["paper"]
[[axes]]
name = "user.mass"
grid = { start = 60.0, stop = 110.0, num = 10 }
[[axes]]
name = "user.offset"
grid = { start = -0.02, stop = 0.10, num = 10 }
"""
NAMES = ("user.mass", "user.offset")


def _load() -> float:
    return float(Path("/proc/loadavg").read_text().split()[0])


def liftoff_grid_vs_opti(opti_sample: int = 6) -> dict:
    """Throughput of the 100-point lift-off study on 2 workers against the Opti script per point;
    value = Opti's per-point time × 100 / the study's wall time (the whole run_study call)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from opti_baseline import solve_with_opti

    from wheeliekit.models import compose
    from wheeliekit.ocp import LiftoffProblem
    from wheeliekit.params import preset
    from wheeliekit.reports.stages import cpu_s
    from wheeliekit.sweeps import liftoff_worker, load_spec, run_study
    from wheeliekit.sweeps.points import expand
    from wheeliekit.sweeps.results import results_frame

    loads = [_load()]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "study.toml"
        path.write_text(GRID_STUDY)
        spec = load_spec(path)
        points = [tuple(p.inputs[n] for n in NAMES) for p in expand(spec)]
        bodies = {v: compose(preset().replace(**dict(zip(NAMES, v)))) for v in points}
        picks = [points[k] for k in np.linspace(0, len(points) - 1, opti_sample).astype(int)]
        opti = {v: solve_with_opti(bodies[v]) for v in picks[::2]}  # before the study
        liftoff_worker._PROBLEMS.clear()  # the study builds its NLP, as in a fresh process
        liftoff_worker._SOLVED.clear()
        loads.append(_load())
        cpu0, start = cpu_s(), time.perf_counter()
        summary = run_study(spec, f"{tmp}/grid", workers=2)
        study_s, study_cpu = time.perf_counter() - start, cpu_s() - cpu0
        loads.append(_load())
        opti.update({v: solve_with_opti(bodies[v]) for v in picks[1::2]})  # after it
        frame, _ = results_frame(f"{tmp}/grid")

    # the split, in this process: build, cold solves of every point, then warm restarts in study order
    start = time.perf_counter()
    problem = LiftoffProblem()
    build_s = time.perf_counter() - start
    start = time.perf_counter()
    problem.warm_solver  # noqa: B018
    warm_build_s = time.perf_counter() - start
    cold = {v: problem.solve(bodies[v]) for v in points}
    previous, warm = None, {}
    for v in points:
        warm[v] = problem.solve(bodies[v], warm_start=previous)
        previous = warm[v] if warm[v].success else previous
    loads.append(_load())

    study_J = {tuple(row[n] for n in NAMES): row["J"] for _, row in frame.iterrows()}
    rel = [abs(study_J[v] - cold[v].J) / abs(cold[v].J) for v in points]
    opti_point_s = statistics.mean(o["total_s"] for o in opti.values())
    converged = int(frame["solver_success"].astype(bool).sum())
    return {
        "value": opti_point_s * len(points) / study_s, "unit": "throughput ratio (Opti per point × 100 / study wall)",
        "goal": 20.0, "points": len(points), "converged": converged, "failed": summary.failed,
        "study_s": study_s, "study_wall_s": summary.wall_s, "points_per_s": len(points) / study_s,
        "study_cpu_s": study_cpu, "stages": {k: summary.stages[k] for k in ("warm_up_s", "pool_start_s", "wait_s")
                                             if k in getattr(summary, "stages", {})},
        "opti_per_point_s": opti_point_s, "opti_per_point_min_s": min(o["total_s"] for o in opti.values()),
        "opti_solve_only_s": statistics.mean(o["solve_s"] for o in opti.values()), "opti_points": len(opti),
        "max_rel_J_vs_cold": max(rel),
        "max_rel_J_opti_vs_cold": max(abs(o["J"] - cold[v].J) / cold[v].J for v, o in opti.items()),
        "starts": frame["solver_start"].value_counts().to_dict(),
        "iterations_study_mean": float(frame["solver_iterations"].mean()),
        "iterations_warm_mean": float(np.mean([warm[v].iterations for v in points[1:]])),
        "iterations_cold_mean": float(np.mean([cold[v].iterations for v in points])),
        "build_s": build_s, "warm_solver_build_s": warm_build_s,
        "solve_cold_ms": 1e3 * statistics.median(r.solve_time_s for r in cold.values()),
        "solve_warm_ms": 1e3 * statistics.median(warm[v].solve_time_s for v in points[1:]),
        "load_average": loads,  # at the start, before the study, after it, at the end
    }
