"""The collocation core (ocp/core.py): one options base, one IPOPT call that never raises, one
failure-aware result, shared by the rigid and the trunk lift-off, gain tuning and the robust problems."""

import casadi as ca
import numpy as np
import pytest

from wheeliekit.ocp.core import CollocationOptions, OcpResult, call_ipopt, ipopt_options, ipopt_solver, json_safe
from wheeliekit.ocp.gain_tuning import GainTuningProblem, TuningOptions, TuningResult
from wheeliekit.ocp.liftoff import LiftoffOptions, LiftoffResult
from wheeliekit.ocp.robust_liftoff import RobustLiftoffResult
from wheeliekit.ocp.robust_tuning import RobustTuningResult
from wheeliekit.ocp.trunk_liftoff import TrunkLiftoffOptions, TrunkLiftoffResult


def test_both_liftoffs_share_the_options_and_the_result():
    shared = set(CollocationOptions.model_fields)
    assert shared <= set(LiftoffOptions.model_fields) and shared <= set(TrunkLiftoffOptions.model_fields)
    assert issubclass(LiftoffResult, OcpResult) and issubclass(TrunkLiftoffResult, OcpResult)
    for result in (TuningResult, RobustTuningResult, RobustLiftoffResult):
        assert issubclass(result, OcpResult) and result.SOLUTION_FIELDS
    with pytest.raises(ValueError, match="tf_min"):
        TrunkLiftoffOptions(tf_min=3.0, tf_max=2.0)  # the base's check holds for both


def test_call_ipopt_solves_and_an_evaluation_error_comes_back_as_a_status():
    x, p = ca.SX.sym("x"), ca.SX.sym("p")
    solver = ipopt_solver("quadratic", {"x": x, "f": (x - p) ** 2, "g": x, "p": p}, ipopt_options())
    run = call_ipopt(solver, [0.0], -10, 10, -10, 10, [3.0])
    assert run.success and run.w[0] == pytest.approx(3.0) and run.iterations >= 1 and run.solution is not None
    bad = ipopt_solver("log_of_negative", {"x": x, "f": ca.log(x - p), "g": x, "p": p}, ipopt_options())
    run = call_ipopt(bad, [0.0], -10, 10, -10, 10, [3.0])
    assert not run.success and run.w[0] == 0.0


def test_failed_result_gives_its_numbers_only_as_the_last_iterate():
    class Tiny(OcpResult):
        pass

    r = Tiny(status="Maximum_Iterations_Exceeded", success=False, message="m", method="trapezoidal", nodes=4,
             solve_time_s=0.1, iterations=3, options={}, trajectory=None)
    object.__setattr__(r, "J", 12.5)
    out = r.solution_dict(("J", "status"), ("J",))
    assert out["J"] is None and out["last_iterate"] == {"J": 12.5} and out["status"] == r.status
    assert json_safe((1.0, float("nan"))) == [1.0, None] and json_safe(np.inf) is None


def test_a_tuning_stopped_by_its_iteration_limit_reports_its_gains_only_as_the_last_iterate():
    from wheeliekit.models import compose
    from wheeliekit.params import preset
    body = compose(preset())
    stopped = GainTuningProblem(TuningOptions(nodes=20, max_iter=2)).solve(body, J_open=900.0)
    out = stopped.to_dict()
    assert not stopped.success and stopped.status == "Maximum_Iterations_Exceeded" and stopped.iterations == 2
    assert out["K"] is None and out["J"] is None and len(out["last_iterate"]["K"]) == 3
    frame = stopped.to_frame()
    assert list(frame.columns) == ["t", "phi", "dphi", "theta", "dtheta", "tau"] and len(frame) == 21
