import numpy as np
import pytest

from wheeliekit.control.balance_designs import design_balance, plant_params
from wheeliekit.robustness.balance_limits import BalanceCriterion, batch_inputs
from wheeliekit.sim.balance import simulate_balance
from wheeliekit.sim.balance_scenarios import BalanceScenario, Profile
from wheeliekit.sim.batch import simulate_batch


@pytest.mark.parametrize("controller, Ts", [("lqr", None), ("smc", None), ("pi", 0.02), ("lqr", 0.02)])
def test_batch_matches_the_single_run_simulator(controller, Ts):
    """Same closed loop, constant inputs: RK4 at 2 ms in compiled batch vs LSODA at rtol 1e-7."""
    params = plant_params("derived")
    c = design_balance(controller, "joystick", Ts=Ts)
    cases = [{"m4": 70.0, "theta3_0": 0.1}, {"m4": 120.0, "theta3_0": 0.05, "theta4": 0.1},
             {"l4": 0.45, "theta3_0": 0.03, "v0": 0.3, "v_ref": 0.3}]
    res = simulate_batch(c, *batch_inputs(params, "joystick", cases), 6.0)
    for k, case in enumerate(cases):
        p = params.model_copy(update={n: v for n, v in case.items() if n in ("m4", "l4")})
        sc = BalanceScenario("case", 6.0, x0=(case.get("v0", 0.0), 0.0, 0.0, case["theta3_0"]),
                             lean=Profile(level=case.get("theta4", 0.0)),
                             v_ref=Profile(level=case.get("v_ref", 0.0)))
        run = simulate_balance(p, c, sc)
        assert not run.reason.startswith("fall") and not res.fell[k]
        single = np.array(list(run.final_state().values()))
        diff = np.max(np.abs(single - res.final[:, k]))
        print(f"{controller} Ts={Ts} case {k}: final-state difference {diff:.2e} (tolerance 1e-4)")
        assert diff < 1e-4
        assert res.max_abs_theta3[k] == pytest.approx(run.max_abs_theta3, abs=1e-3)
        assert res.max_abs_voltage[k] == pytest.approx(run.max_abs_voltage, abs=0.05)


def test_criterion_names_each_reason():
    params = plant_params("derived")
    c = design_balance("lqr", "joystick")
    cases = [{"theta3_0": 0.05}, {"theta3_0": 0.45}, {"theta4": 0.7}]
    res = simulate_batch(c, *batch_inputs(params, "joystick", cases), 8.0)
    stable, reason = BalanceCriterion(t_final=8.0).judge(res)
    assert list(stable) == [True, False, False]
    assert reason[0] == "ok" and reason[1] == "fall" and reason[2] in ("fall", "saturation lock")
