"""The batch simulator against the single-run LSODA simulator (rtol 1e-7) and its Rosenbrock tables.

The laws run on the fitted chair (``derived-fit``, the plant of the shipped table studies), whose
closed loops are the stiffest (|λ| up to ~1100 1/s linear, ~3600 1/s in the sliding mode's layer).
"""

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from wheeliekit.control.balance_designs import design_balance, plant_params
from wheeliekit.robustness.balance_limits import BalanceCriterion, batch_inputs
from wheeliekit.sim.balance import BalanceOptions, simulate_balance
from wheeliekit.sim.balance_scenarios import BalanceScenario, Profile
from wheeliekit.sim.batch import ROSENBROCK, BatchOptions, rosenbrock_step, simulate_batch

STATES = ("v", "omega", "dtheta3", "theta3")
PARAMS = ("m4", "l4")
CASES = [{"m4": 70.0, "theta3_0": 0.1}, {"m4": 120.0, "theta3_0": 0.05, "theta4": 0.1},
         {"l4": 0.35, "theta3_0": 0.03, "v0": 0.3, "v_ref": 0.3},
         {"theta3_0": 0.06, "v0": 0.5, "v_ref": 0.5, "w0": 0.3, "w_ref": 0.3, "alpha4": 1.0}]
# Released at a tilt just under the Joystick limit (0.2220 rad for the linear laws, 0.2105 rad for
# the sliding mode, bisected on this chair): stable, the hardest recovery; just over it, a fall.
NEAR_LIMIT = {"smc": (0.207, 0.215)}
LINEAR_NEAR_LIMIT = (0.218, 0.226)
LAWS = [("pi", None), ("lqr", None), ("smc", None), ("robust", None), ("scheduled", None),
        pytest.param("pi", 0.02, marks=pytest.mark.slow), ("lqr", 0.02),
        pytest.param("scheduled", 0.02, marks=pytest.mark.slow), ("dsmc", 0.02)]


def _reference(params, law, case, t_final):
    """LSODA run of one case; the state at exactly t_final (a sampled law runs a period longer:
    its frame, sampled at Ts, then ends at t_final) and the run."""
    p = params.model_copy(update={k: v for k, v in case.items() if k in PARAMS})
    if hasattr(law, "at"):  # scheduled: the point's own gains, as the batch takes them
        law = law.at(p.m4)
    Ts = getattr(law, "Ts", None)
    sc = BalanceScenario("case", t_final + (Ts or 0.0),
                         x0=(case.get("v0", 0.0), case.get("w0", 0.0), 0.0, case.get("theta3_0", 0.0)),
                         lean=Profile(level=case.get("theta4", 0.0)), lateral=Profile(level=case.get("alpha4", 0.0)),
                         v_ref=Profile(level=case.get("v_ref", 0.0)), omega_ref=Profile(level=case.get("w_ref", 0.0)))
    run = simulate_balance(p, law, sc, BalanceOptions(sample_dt=Ts) if Ts else None)
    row = run.frame.iloc[-1] if Ts is None else run.frame.iloc[np.argmin(np.abs(run.frame["t"] - t_final))]
    if not run.reason.startswith("fall"):
        assert row["t"] == pytest.approx(t_final)
    return np.array([row[k] for k in STATES]), run


def _compare(plant, controller, Ts, cases, t_final):
    params = plant_params(plant)
    law = design_balance(controller, "joystick", plant, Ts=Ts)
    res = simulate_batch(law, *batch_inputs(params, "joystick", cases), t_final)
    for k, case in enumerate(cases):
        single, run = _reference(params, law, case, t_final)
        fell = run.reason.startswith("fall")
        assert bool(res.fell[k]) == fell, (case, run.reason)
        if fell:
            continue
        diff = np.max(np.abs(single - res.final[:, k]))
        print(f"{controller} Ts={Ts} {case}: final-state difference {diff:.2e} (tolerance 1e-4), "
              f"{res.steps[k]:.0f} steps")
        assert diff < 1e-4
        assert res.max_abs_theta3[k] == pytest.approx(run.max_abs_theta3, abs=1e-3)
        assert res.max_abs_voltage[k] == pytest.approx(run.max_abs_voltage, abs=0.05)


@pytest.mark.parametrize("controller, Ts", LAWS)
def test_batch_matches_the_single_run_simulator(controller, Ts):
    """Same closed loop, constant inputs, 6 s: the batch (Rosenbrock, 20 ms steps) vs LSODA."""
    linear = controller not in NEAR_LIMIT
    stable, falls = LINEAR_NEAR_LIMIT if linear else NEAR_LIMIT[controller]
    cases = CASES + [{"theta3_0": stable}, {"theta3_0": falls}]
    _compare("derived-fit", controller, Ts, cases, 6.0)


@pytest.mark.slow  # 25 s on 2 cores; the derived-fit chair's sampled laws stay in the default run
def test_the_sampled_sliding_mode_matches_on_the_derived_chair():
    """The continuous sliding mode sampled at 20 ms chatters (a 20 ms sample cannot follow its
    boundary layer's ρ·|SB|/ε ≈ 780–900 1/s here, 3,090–3,400 1/s on the fitted chair); on the
    fitted chair chaotically — LSODA at rtol 1e-7 and 1e-10 part by 1e-3 —
    so it is compared on the chair with geometric inertias, in runs whose orbit is regular there
    (LSODA at both tolerances within 2e-8; driven at 0.3 m/s it is chaotic there too)."""
    _compare("derived", "smc", 0.02, [{"m4": 70.0, "theta3_0": 0.1}, {"m4": 120.0, "theta3_0": 0.05},
                                      {"theta3_0": 0.15}], 6.0)


def test_the_sampled_robust_law_matches_where_it_holds():
    """The robust design sampled at 20 ms holds only small tilts on the fitted chair (it falls from
    0.005 rad on): the batch agrees in state below that and in falling above."""
    _compare("derived-fit", "robust", 0.02, [{"theta3_0": 0.002}, {"theta3_0": 0.03}], 6.0)


def test_a_continuous_run_ends_at_t_final():
    """t_final off the step grid: the last step is shortened, the state is LSODA's at t_final."""
    _compare("derived-fit", "lqr", None, [{"theta3_0": 0.1}], 3.33)


def test_criterion_names_each_reason():
    params = plant_params("derived")
    c = design_balance("lqr", "joystick")
    cases = [{"theta3_0": 0.05}, {"theta3_0": 0.45}, {"theta4": 0.7}]
    res = simulate_batch(c, *batch_inputs(params, "joystick", cases), 8.0)
    stable, reason = BalanceCriterion(t_final=8.0).judge(res)
    assert list(stable) == [True, False, False]
    assert reason[0] == "ok" and reason[1] == "fall" and reason[2] in ("fall", "saturation lock")


def _order(method, jacobian_scale=1.0):
    """Observed order of a Rosenbrock table on a smooth non-linear system (halving h)."""
    y = ca.SX.sym("y", 2)

    def F(v):
        return ca.vertcat(-v[1] - 0.5 * v[0] ** 3, v[0] - 2.0 * v[1] + ca.sin(v[0]))
    h = ca.SX.sym("h")
    step = ca.Function("s", [y, h], [rosenbrock_step(F, jacobian_scale * ca.jacobian(F(y), y), y, h, method)[0]])
    exact = solve_ivp(lambda t, v: np.asarray(F(ca.DM(v))).ravel(), (0.0, 1.0), [1.0, 0.5], method="DOP853",
                      rtol=1e-13, atol=1e-13).y[:, -1]
    errors = []
    for n in (40, 80, 160):
        v = np.array([1.0, 0.5])
        for _ in range(n):
            v = np.asarray(step(v, 1.0 / n)).ravel()
        errors.append(np.max(np.abs(v - exact)))
    return np.log2(errors[1] / errors[2])


@pytest.mark.parametrize("name, order", [("ros2", 2), ("ros3", 3), ("ros34pw2", 3), ("rodas3", 3)])
def test_each_rosenbrock_table_has_its_order(name, order):
    assert _order(ROSENBROCK[name]) == pytest.approx(order, abs=0.3)


@pytest.mark.parametrize("name, order", [("ros2", 2), ("ros34pw2", 3), ("ros3", 1), ("rodas3", 1)])
def test_the_w_methods_keep_their_order_with_an_approximate_jacobian(name, order):
    """What lets the sliding mode's boundary layer enter W by its secant slope; the Rosenbrock
    methods proper drop to order 1."""
    assert ROSENBROCK[name].w_method == (order > 1)
    assert _order(ROSENBROCK[name], jacobian_scale=0.5) == pytest.approx(order, abs=0.3)


def test_only_a_w_method_takes_the_secant_layer():
    law = design_balance("smc", "joystick", "derived-fit")
    inputs = batch_inputs(plant_params("derived-fit"), "joystick", [{"theta3_0": 0.1}])
    with pytest.raises(ValueError, match="W-method"):
        simulate_batch(law, *inputs, 1.0, BatchOptions(method="ros3", jacobian="secant"))
