import pytest
from scipy.optimize import brentq

from wheeliekit.models.wheelie import front_normal_force
from wheeliekit.sim import Scenario, simulate_wheelie


def constant(tau, until=None):
    return lambda t, x, r: tau if until is None or t < until else 0.0


def exact_liftoff_torque(body):
    fn = front_normal_force()
    return brentq(lambda tau: float(fn([0, 0], tau, body.to_vector(), [0, 0], body.phi0,
                                        body.wheelbase)), 0.0, 500.0)


def test_too_little_torque_stays_in_phase_1(nominal_body):
    tau = 0.8 * exact_liftoff_torque(nominal_body)
    run = simulate_wheelie(nominal_body, constant(tau), Scenario("push", 2.0, 2.0))
    assert run.events.empty and (run.frame["phase"] == 1).all()
    assert (run.frame["phi"] == nominal_body.phi0).all()
    assert (run.frame["front_normal"] > 0).all()
    assert run.frame["dtheta"].iloc[-1] > 0  # it rolls forward on four wheels


def test_too_much_torque_falls_and_is_reported(nominal_body):
    run = simulate_wheelie(nominal_body, constant(200.0), Scenario("shove", 5.0, 5.0))
    assert run.outcome == "fall"
    assert list(run.events["kind"]) == ["liftoff", "fall"]
    assert run.frame["phi"].iloc[-1] == pytest.approx(-0.6, abs=1e-6)  # stopped at the event


def test_liftoff_switches_at_the_event_not_the_next_step(nominal_body):
    rate = 100.0  # N·m/s ramp
    run = simulate_wheelie(nominal_body, lambda t, x, r: rate * t, Scenario("ramp", 1.0, 1.0))
    t_lift = run.events.loc[run.events["kind"] == "liftoff", "t"].iloc[0]
    # Before lift-off the chair rolls; the exact switching torque is N_f(θ̇, τ) = 0 with θ̇ ≠ 0
    # unaffecting N_f (no φ̇), so τ(t_lift) equals the static lift-off torque.
    assert rate * t_lift == pytest.approx(exact_liftoff_torque(nominal_body), rel=1e-6)


def test_eq_62_against_the_exact_lift_off(nominal_body):
    """Eq 62 puts the wheels' weight at the centre of mass and omits their spin: 45.1 vs 43.6."""
    from wheeliekit.models.liftoff_torque import liftoff_torque_of
    exact, seed = exact_liftoff_torque(nominal_body), liftoff_torque_of(nominal_body).tau_liftoff
    print(f"lift-off torque: eq 62 {seed:.2f} N·m, constrained phase 2 {exact:.2f} N·m")
    assert 0.9 < exact / seed < 1.0


def test_front_wheels_never_below_ground_through_touchdowns(nominal_body):
    run = simulate_wheelie(nominal_body, constant(60.0, until=0.25), Scenario("hop", 3.0, 3.0))
    kinds = list(run.events["kind"])
    assert kinds[:2] == ["liftoff", "touchdown"]
    assert (run.frame["phi"] <= nominal_body.phi0 + 1e-9).all()
    down = run.frame[run.frame["phase"] == 1]
    assert (down["phi"] == nominal_body.phi0).all() and (down["dphi"] == 0).all()
    t_td = run.events.loc[run.events["kind"] == "touchdown", "t"].iloc[0]
    assert run.frame.loc[run.frame["t"] > t_td + 0.01, "phase"].iloc[0] == 1


def test_effort_is_the_integral_of_tau_squared(nominal_body):
    run = simulate_wheelie(nominal_body, constant(30.0), Scenario("c", 1.0, 1.0))
    assert run.effort(0, 1.0) == pytest.approx(900.0, rel=1e-6)


def test_a_law_that_switches_faster_than_the_integrator_ends_as_stalled(nominal_body):
    """A bang-bang on φ (lift at the casters' angle, drive down above it) leaves DOP853 stepping ever
    smaller at the switch: the run ends as "stalled" after max_evaluations right-hand-side calls (it
    ran without end before), the wheelie verdict says so, and a run of the paper's gains is untouched."""
    import numpy as np

    from wheeliekit.control.state_feedback import StateFeedback
    from wheeliekit.control.wheelie import PAPER_K
    from wheeliekit.robustness.wheelie_families import StabilityCriterion, judge
    from wheeliekit.sim import HybridOptions, seed000_scenario

    body = nominal_body

    def bang_bang(t, x, reference):
        return 200.0 if x[0] >= body.phi0 - 1e-12 else -200.0

    options = HybridOptions(max_evaluations=10_000)
    run = simulate_wheelie(body, bang_bang, seed000_scenario(), options)
    assert run.outcome == "stalled" and list(run.events["kind"])[-1] == "stalled"
    stable, reason = judge(run, seed000_scenario(), StabilityCriterion())
    assert not stable and reason.startswith("integration stalled")
    paper = simulate_wheelie(body, StateFeedback(np.asarray(PAPER_K, float), torque_max=60.0), seed000_scenario(),
                             options)
    assert paper.outcome == "completed" and paper.t_end == pytest.approx(seed000_scenario().t_final)
