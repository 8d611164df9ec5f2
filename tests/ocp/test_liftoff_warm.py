"""Primal–dual warm starts of the lift-off NLP: the same optimum as a cold solve, fewer iterations."""

from dataclasses import replace

import numpy as np
import pytest

from wheeliekit.ocp import LiftoffProblem
from wheeliekit.params import preset

GRID = [(m, o) for m in (60.0, 85.0, 110.0) for o in (-0.02, 0.04, 0.10)]


@pytest.fixture(scope="module")
def problem():
    return LiftoffProblem()


@pytest.fixture(scope="module")
def cold(problem):
    return {g: problem.solve(preset().replace(**{"user.mass": g[0], "user.offset": g[1]})) for g in GRID}


def test_warm_restarts_over_a_grid_equal_cold_solves(problem, cold):
    previous, warm = None, {}
    for g in GRID:  # row-major: each point restarts from the one before
        warm[g] = problem.solve(preset().replace(**{"user.mass": g[0], "user.offset": g[1]}), warm_start=previous)
        previous = warm[g]
    assert all(r.success for r in cold.values()) and all(r.success for r in warm.values())
    assert [warm[g].start for g in GRID] == ["cold"] + ["warm"] * (len(GRID) - 1)
    for g in GRID:
        assert warm[g].J == pytest.approx(cold[g].J, rel=1e-6)
        assert warm[g].t_final == pytest.approx(cold[g].t_final, rel=1e-4)
    assert np.mean([warm[g].iterations for g in GRID[1:]]) < np.mean([cold[g].iterations for g in GRID[1:]])


def test_a_failed_restart_falls_back_to_the_trajectory_guess(problem, cold):
    source = cold[GRID[0]]
    broken = replace(source, nlp_solution={**source.nlp_solution,
                                           "lam_g": np.full_like(source.nlp_solution["lam_g"], np.nan)})
    target = GRID[4]
    r = problem.solve(preset().replace(**{"user.mass": target[0], "user.offset": target[1]}), warm_start=broken)
    assert r.success and r.start == "guess"
    assert r.J == pytest.approx(cold[target].J, rel=1e-6)


def test_results_of_other_options_or_without_duals_start_from_their_trajectory(problem, cold):
    body = preset().replace(**{"user.mass": 85.0, "user.offset": 0.04})
    assert problem.solve(body, warm_start=cold[GRID[0]], duals=False).start == "guess"
    other = replace(cold[GRID[0]], options={**cold[GRID[0]].options, "nodes": 50})
    r = problem.solve(body, warm_start=other)
    assert r.start == "guess" and r.J == pytest.approx(cold[(85.0, 0.04)].J, rel=1e-6)
    assert "nlp_solution" not in r.to_dict()


def test_a_restart_of_an_infeasible_point_gives_up_early_and_solves_cold(problem, cold):
    from wheeliekit.ocp.core import WARM_MAX_ITER
    heavy = preset().replace(**{"user.offset": -0.1, "user.mass": 200.0})  # φ0 < 0: no lift-off
    alone = problem.solve(heavy)
    r = problem.solve(heavy, warm_start=cold[GRID[0]], fallback="cold")
    assert not alone.success and not r.success and r.start == "cold" and r.status == alone.status
    assert r.iterations <= alone.iterations + WARM_MAX_ITER
