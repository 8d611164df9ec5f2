"""Benchmark of the robust gain tuning (registered in run.py).

``robust_tuning_s27``: one K for the 27 users of the 3×3×3 grid of the README's box (mass 60–90 kg,
stature 1.60–1.90 m, offset −0.05…+0.10 m; default tuning options, N = 100), built and solved by
``RobustTuningProblem`` for the mean and for the worst objective, against the plain CasADi Opti
script of the same mean problem (robust_tuning_baseline.py) in the same run, from the same start
(each user's states simulated with the paper's K). value = Opti build + solve / ours build + solve
(mean objective); the two K and J_mean are compared. Opti's solve() also sets its solver up
(derivatives), which our build does, so ratio_build and ratio_solve split differently; the
ratio of the totals is the comparison.
"""

from __future__ import annotations

import os
import statistics
import time

import numpy as np

BOX = {"user.mass": (60.0, 90.0), "user.stature": (1.6, 1.9), "user.offset": (-0.05, 0.10)}


def _ours(objective, params, repeat):
    from wheeliekit.ocp.robust_tuning import RobustTuningProblem

    runs = []
    for _ in range(repeat):
        load = os.getloadavg()[0]
        start = time.perf_counter()
        problem = RobustTuningProblem(len(params), objective)
        build = time.perf_counter() - start
        frame, K, outcome = problem.solve(params, own=False)
        runs.append({"build_s": build, "solve_s": outcome.elapsed_s, "K": K, "J": frame["J_robust"].to_numpy(),
                     "iterations": outcome.iterations, "success": outcome.success, "load": load})
    return runs, problem


def robust_tuning_s27(repeat: int = 2) -> dict:
    """Ours (mean and worst, ``repeat`` builds and solves each, medians) against one Opti run."""
    from robust_tuning_baseline import solve_with_opti

    from wheeliekit.control.wheelie import PAPER_K
    from wheeliekit.models import compose
    from wheeliekit.ocp.robust_tuning import scenario_params, scenario_points
    from wheeliekit.params import preset

    params = scenario_params(preset(), scenario_points(BOX, 27))
    out, loads = {}, []
    for objective in ("mean", "worst"):
        runs, problem = _ours(objective, params, repeat)
        loads += [r["load"] for r in runs]
        build, solve = (statistics.median(r[k] for r in runs) for k in ("build_s", "solve_s"))
        last = runs[-1]
        out[objective] = {"build_s": build, "solve_s": solve, "total_s": build + solve,
                          "build_range_s": [min(r["build_s"] for r in runs), max(r["build_s"] for r in runs)],
                          "solve_range_s": [min(r["solve_s"] for r in runs), max(r["solve_s"] for r in runs)],
                          "iterations": last["iterations"], "success": last["success"],
                          "K": [float(k) for k in last["K"]], "J_mean": float(last["J"].mean()),
                          "J_worst": float(last["J"].max())}
    bodies = [compose(q) for q in params]
    starts = [problem.single._states(b, PAPER_K) for b in bodies]
    loads.append(os.getloadavg()[0])
    opti = solve_with_opti(bodies, PAPER_K, starts, N=problem.options.nodes, horizon=problem.options.horizon,
                           settle_time=problem.options.settle_time)
    loads.append(os.getloadavg()[0])
    mean = out["mean"]
    K = np.array(mean["K"])
    return {"value": opti["total_s"] / mean["total_s"], "unit": "Opti build+solve / ours build+solve (mean)",
            "scenarios": 27, "nodes": problem.options.nodes,
            "mean_build_s": mean["build_s"], "mean_solve_s": mean["solve_s"],
            "mean_build_range_s": mean["build_range_s"], "mean_solve_range_s": mean["solve_range_s"],
            "mean_iterations": mean["iterations"], "mean_success": mean["success"],
            "worst_build_s": out["worst"]["build_s"], "worst_solve_s": out["worst"]["solve_s"],
            "worst_build_range_s": out["worst"]["build_range_s"],
            "worst_solve_range_s": out["worst"]["solve_range_s"],
            "worst_iterations": out["worst"]["iterations"], "worst_success": out["worst"]["success"],
            "opti_build_s": opti["build_s"], "opti_solve_s": opti["solve_s"], "opti_total_s": opti["total_s"],
            "opti_iterations": opti["iterations"],
            "ratio_build": opti["build_s"] / mean["build_s"], "ratio_solve": opti["solve_s"] / mean["solve_s"],
            "K_mean": mean["K"], "K_opti": [float(k) for k in opti["K"]],
            "K_max_rel_difference": float(np.max(np.abs(K - opti["K"]) / np.abs(K))),
            "J_mean": mean["J_mean"], "J_mean_opti": opti["J_mean"],
            "J_mean_rel_difference": abs(mean["J_mean"] / opti["J_mean"] - 1.0),
            "J_worst_of_mean_K": mean["J_worst"], "K_worst": out["worst"]["K"],
            "J_mean_of_worst_K": out["worst"]["J_mean"], "J_worst": out["worst"]["J_worst"],
            "repeat": repeat, "load_average_range": [min(loads), max(loads)]}
