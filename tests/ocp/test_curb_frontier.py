"""The curb limits found from the feasibility frontier (one OCP with the curb height a decision variable)
against the plain bisections they replace, and the frontier itself as a bound: just below it an ascent
exists, just above it none does."""

import numpy as np
import pytest

from wheeliekit.control.wheelie import paper_gains
from wheeliekit.ocp.curb import INFEASIBLE, CurbOptions, CurbProblem, curb_limits, feasibility_frontier
from wheeliekit.models import compose
from wheeliekit.sim.recovery import recover

TOL = 0.01  # m: the fitting table's search tolerance; the two searches may differ by less than it


@pytest.fixture(scope="module")
def problem():
    return CurbProblem(CurbOptions(curb_distance=0.3))


def _limits(params, users, offsets, problem, frontier):
    """Each user × offset's (casters over, whole chair) [m], chained along the offsets as the table is."""
    out = []
    for stature, mass in users:
        guess, start = None, None
        for d in offsets:
            p = params.replace(**{"user.stature": stature, "user.mass": mass, "user.offset": float(d)})
            limits = curb_limits(p, 60.0, problem=problem, tol=TOL, guess=guess, frontier=frontier,
                                 frontier_start=start)
            start = limits.frontier
            guess = limits.casters_over.height if limits.casters_over.height > 0 else None
            out.append((limits.casters_over.height, limits.whole_chair.height))
    return np.array(out)


def test_the_frontier_search_gives_the_bisections_limits(nominal, problem):
    """Two of the clinic's users, the light one where the rear climb and the recovery bind and the heavy
    one whose casters cannot be lifted past a zero offset (each of those a proved-infeasible frontier)."""
    users, offsets = [(1.55, 50.0), (1.75, 110.0)], [-0.03, 0.03, 0.06, 0.09]
    ours = _limits(nominal, users, offsets, problem, frontier=True)
    bisection = _limits(nominal, users, offsets, problem, frontier=False)
    print("frontier search:", ours.round(4).tolist(), "\nbisections:    ", bisection.round(4).tolist())
    assert np.abs(ours - bisection).max() <= TOL
    assert (ours > 0).any() and (ours == 0).any()  # both kinds of offset are in the grid


def test_the_frontier_is_the_edge_of_feasibility(nominal, problem):
    p = nominal.replace(**{"user.stature": 1.55, "user.mass": 50.0, "user.offset": 0.05})
    edge = feasibility_frontier(p, 60.0, problem)
    print("frontier:", edge.status, edge.curb_height)
    assert edge.success and 0.02 < edge.curb_height < 0.25
    assert edge.clearance_min >= edge.clearance - 1e-6  # the casters clear h + clearance over the face
    below = problem.variant(curb_height=edge.curb_height - 0.005).solve(p, torque_max=60.0)
    above = problem.variant(curb_height=edge.curb_height + 0.005).solve(p, torque_max=60.0)
    assert below.success and not above.success
    heavy = nominal.replace(**{"user.stature": 1.75, "user.mass": 110.0, "user.offset": 0.09})
    assert feasibility_frontier(heavy, 60.0, problem).status == INFEASIBLE
    assert not problem.variant(curb_height=0.0).solve(heavy, torque_max=60.0).success


def test_the_compiled_closed_loop_recovers_as_the_law_called_step_by_step(nominal):
    body = compose(nominal)
    law = paper_gains(60.0)
    x0 = [0.05, 0.4, 3.0, 2.0]
    compiled = recover(body, x0, law, horizon=3.0)
    stepwise = recover(body, x0, lambda t, x, r: law(t, x, r), horizon=3.0)  # no expression: called in turn
    assert compiled.outcome == stepwise.outcome
    assert compiled.t_end == pytest.approx(stepwise.t_end, abs=1e-9)
    assert np.abs(compiled.frame[["phi", "theta", "tau"]].to_numpy()
                  - stepwise.frame[["phi", "theta", "tau"]].to_numpy()).max() < 1e-8
