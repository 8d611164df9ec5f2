"""The curb limits found from the feasibility frontier (one OCP with the curb height a decision variable)
against the plain bisections they replace, and the frontier itself as a bound: just below it an ascent
exists, just above it none does."""

import numpy as np
import pytest

from wheeliekit.control.wheelie import paper_gains
from wheeliekit.ocp.curb import (INFEASIBLE, CurbOptions, CurbProblem, caster_position, curb_limits,
                                 feasibility_frontier)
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


@pytest.mark.slow  # the table-level check (tests/robustness/test_fitting_workers.py) runs in the suite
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


@pytest.mark.parametrize("height, outcome", [(0.03, "landed"), (0.06, "moving")])
def test_the_compiled_recovery_matches_dop853_with_located_events(nominal, problem, height, outcome):
    """The curb recovery's two integrators from a real ascent's end (1.55 m / 50 kg, +0.03 m, 60 N·m):
    CVODES on the compiled closed loop, an event located on substeps, against DOP853 with events and
    the law called in turn (the path of any other law). Same outcome; ends within 1 µs, states within
    1e-5 (both are run at rtol 1e-8)."""
    p = nominal.replace(**{"user.stature": 1.55, "user.mass": 50.0, "user.offset": 0.03})
    body = compose(p)
    run = problem.variant(curb_height=height).solve(p, torque_max=60.0)
    end = run.to_frame().iloc[-1]

    def landed(x):
        xc, yc = caster_position(x[0], x[2], body.phi0, body.R, body.wheelbase, run.caster_radius)
        return yc - run.caster_radius - (height if xc + run.caster_radius >= run.face_x else 0.0)

    law = paper_gains(60.0)
    x0 = [end["phi"], end["dphi"], end["theta"], end["dtheta"]]
    compiled = recover(body, x0, law, landed=landed)
    stepwise = recover(body, x0, lambda t, x, r: law(t, x, r), landed=landed)  # no expression: DOP853
    assert compiled.outcome == stepwise.outcome == outcome
    assert compiled.t_end == pytest.approx(stepwise.t_end, abs=1e-6)
    assert compiled.rollback == pytest.approx(stepwise.rollback, abs=1e-6)
    n = min(len(compiled.frame), len(stepwise.frame)) - 1
    columns = ["phi", "dphi", "theta", "dtheta"]
    assert np.abs(compiled.frame[columns].to_numpy()[:n] - stepwise.frame[columns].to_numpy()[:n]).max() < 1e-5
