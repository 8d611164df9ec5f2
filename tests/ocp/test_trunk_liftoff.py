"""The two-phase lift-off with the trunk (ocp/trunk_liftoff.py): locked it is today's problem; free,
the trunk only helps the motor, within the user's limits."""

import numpy as np
import pytest
from scipy.integrate import simpson

from conftest import report
from wheeliekit.errors import ParameterError
from wheeliekit.models.trunk import compose_trunk, trunk_lagrangian
from wheeliekit.ocp.liftoff import solve_liftoff
from wheeliekit.ocp.trunk_liftoff import (SOLUTION_FIELDS, TrunkLiftoffOptions, TrunkLiftoffProblem,
                                          solve_trunk_liftoff)
from wheeliekit.params.trunk import TrunkParams
from wheeliekit.sim.trunk_replay import replay_trunk_liftoff, trunk_path_excess

PUBLISHED_J = 964.3  # N²·s, seed 000 paper §5.2
COARSE = {"nodes": 40, "nodes_phase1": 15}


@pytest.fixture(scope="module")
def locked(nominal):
    return solve_trunk_liftoff(nominal, options={"locked": True})


@pytest.fixture(scope="module")
def locked_coarse(nominal):
    return solve_trunk_liftoff(nominal, options={"locked": True, **COARSE})


@pytest.fixture(scope="module")
def free_problem():
    return TrunkLiftoffProblem(TrunkLiftoffOptions(**COARSE))


@pytest.fixture(scope="module")
def helped(nominal, free_problem, locked_coarse):
    return free_problem.solve(nominal, {"hip_torque_max": 50.0}, warm_start=locked_coarse)


def test_locked_trunk_reproduces_the_paper_J(locked, nominal_liftoff):
    report("J, trunk locked (two-phase problem)", PUBLISHED_J, locked.J, "±0.1 %")
    assert locked.success and locked.J == pytest.approx(PUBLISHED_J, rel=1e-3)
    assert locked.J == pytest.approx(nominal_liftoff.J, rel=1e-6)  # today's one-phase problem
    assert locked.peak_torque == pytest.approx(nominal_liftoff.peak_torque, rel=1e-5)
    assert locked.rise_time == pytest.approx(nominal_liftoff.rise_time, rel=1e-5)
    assert locked.J_phase1 == 0.0 and locked.psi_range_used == pytest.approx((0.0, 0.0), abs=1e-15)
    assert np.isnan(locked.trunk_start_s) and locked.model == "locked"
    assert 40.0 < locked.peak_hip_torque < 50.0  # the hip (or backrest) holds ≈ 47 N·m


def test_no_hip_torque_the_backrest_alone_is_no_worse(nominal, free_problem, locked_coarse):
    """Backrest at today's posture, no hip torque: the trunk rests on the backrest; J ≤ locked."""
    r = free_problem.solve(nominal, {"hip_torque_max": 0.0}, warm_start=locked_coarse)
    report("J, no hip torque, backrest at ψ = 0", f"locked {locked_coarse.J:.1f}", r.J, "≤ locked")
    assert r.success and r.J <= locked_coarse.J * (1 + 1e-6)
    assert r.peak_hip_torque == pytest.approx(0.0, abs=1e-6)
    assert r.trajectory["tau_backrest"].max() > 40.0


def test_trunk_motion_lowers_effort_and_peak(helped, locked_coarse):
    r = helped
    report("J with a 50 N·m hip", f"locked {locked_coarse.J:.1f}", r.J, "< 0.5 × locked")
    assert r.success and r.J < 0.5 * locked_coarse.J and r.peak_torque < 0.6 * locked_coarse.peak_torque
    assert r.peak_hip_torque <= 50.0 + 1e-6
    assert 0.2 < r.trunk_start_s <= r.lead_time  # the trunk moves before lift-off
    assert r.psi_range_used[1] > 0.1  # it leans forward first, then swings back onto the backrest


def test_constraints_hold_along_the_solution(helped):
    t = helped.trajectory
    one, two = t[t.phase == 1], t[t.phase == 2]
    assert (one.N_f >= -1e-6).all() and (one.tau.abs() < 1e-9).all()  # casters down, motor off
    assert (one.phi == helped.phi0).all() and (two.phi <= helped.phi0 + 1e-9).all()
    assert one.iloc[0][["theta", "dtheta", "psi", "dpsi"]].tolist() == pytest.approx([0, 0, 0, 0], abs=1e-9)
    end = two.iloc[-1]
    assert abs(end.com_x) < 1e-8 and [end.dphi, end.dtheta, end.dpsi] == pytest.approx([0, 0, 0], abs=1e-8)
    assert -0.1 - 1e-9 <= t.psi.min() and t.psi.max() <= 0.52 + 1e-9
    # continuity at lift-off: the last phase-1 state is the first phase-2 state
    assert one.iloc[-1][["theta", "dtheta", "psi", "dpsi"]].tolist() == pytest.approx(
        two.iloc[0][["theta", "dtheta", "psi", "dpsi"]].tolist(), abs=1e-9)


def test_more_hip_torque_never_costs_more(nominal, free_problem, helped, locked_coarse):
    strong = free_problem.solve(nominal, {"hip_torque_max": 100.0}, warm_start=locked_coarse)
    assert strong.success and strong.J <= helped.J


def test_rate_bound_and_range_are_respected(nominal, free_problem, helped):
    r = free_problem.solve(nominal, {"hip_torque_max": 50.0, "psi_max": 0.2, "psi_rate_max": 1.0},
                           warm_start=helped)
    assert r.success and r.trajectory["dpsi"].abs().max() <= 1.0 + 1e-6
    assert r.psi_range_used[1] <= 0.2 + 1e-6 and r.J >= helped.J


def test_failed_solve_reports_no_solution(nominal):
    r = solve_trunk_liftoff(nominal, {"hip_torque_max": 50.0},
                            {"torque_max": 1.0, "max_iter": 30, "nodes": 20, "nodes_phase1": 8})
    assert not r.success
    d = r.to_dict()
    assert all(d[k] is None for k in SOLUTION_FIELDS) and d["last_iterate"]["J"] == pytest.approx(r.J)


def test_bad_options_and_limits_are_refused(nominal):
    with pytest.raises(ParameterError, match="lead_min"):
        solve_trunk_liftoff(nominal, options={"lead_min": 2.0, "lead_max": 1.0})
    with pytest.raises(ParameterError, match=r"trunk range \[0.1, 0.52\]"):
        solve_trunk_liftoff(nominal, {"psi_min": 0.1})
    with pytest.raises(ParameterError, match="hip_rate_max = 0"):
        solve_trunk_liftoff(nominal, {"hip_rate_max": 0})
    with pytest.raises(ParameterError, match="hip_torque_max = -1"):
        solve_trunk_liftoff(nominal, {"hip_torque_max": -1})
    with pytest.raises(ParameterError, match="psi_final"):
        solve_trunk_liftoff(nominal, {"psi_max": 0.2}, {"psi_final": 0.4})
    with pytest.raises(ParameterError, match="locked trunk"):
        solve_trunk_liftoff(nominal, options={"locked": True, "psi_final": 0.1})


def test_a_range_of_one_angle_locks_the_trunk(nominal, free_problem, locked_coarse):
    """psi_min = psi_max = A holds the trunk at A: at 0 it is the locked solve (the rigid body's J);
    at A = −10° it is the rigid lift-off of the body with the trunk held leaned (eqs 34/38)."""
    at_zero = free_problem.solve(nominal, {"psi_min": 0.0, "psi_max": 0.0})
    report("J, trunk range 0:0", f"locked {locked_coarse.J:.2f}", at_zero.J, "±1e-6")
    assert at_zero.success and at_zero.model == "locked"
    assert at_zero.J == pytest.approx(locked_coarse.J, rel=1e-6)
    assert at_zero.psi_range_used == pytest.approx((0.0, 0.0), abs=1e-12)
    lean = -0.1745
    leaned = free_problem.solve(nominal, {"psi_min": lean, "psi_max": lean})
    rigid = solve_liftoff(compose_trunk(nominal).rigid_at(lean), {"nodes": COARSE["nodes"]})
    report("J, trunk held at −10°", f"rigid body leaned {rigid.J:.2f}", leaned.J, "±1e-4")
    assert leaned.success and leaned.J == pytest.approx(rigid.J, rel=1e-4) and leaned.J < 0.8 * at_zero.J
    assert leaned.psi_range_used == pytest.approx((lean, lean), abs=1e-12)


def test_hip_rate_bound_is_respected_and_the_torque_continuous(helped):
    """The default user builds hip torque at most at 250 N·m/s, without a step at lift-off, from
    the torque that holds the trunk at rest (0 with the HAT upright)."""
    bound = TrunkParams().hip_rate_max
    r, t = helped, helped.trajectory
    report("peak hip torque rate", f"≤ {bound:g} N·m/s", r.peak_hip_rate, "bound + 1e-6")
    assert r.limits["hip_rate_max"] == bound and r.peak_hip_rate <= bound * (1 + 1e-6)
    assert r.hip_jump_at_liftoff == pytest.approx(0.0, abs=1e-6)
    assert t.tau_h.iloc[0] == pytest.approx(0.0, abs=1e-6)
    assert r.J_hip > 0 and r.hip_work > 0  # the user works: J_hip and hip_work reported beside J


def test_free_hip_rate_is_the_idealised_user(nominal, free_problem, helped):
    """Without the rate bound the optimum steps the hip torque faster than any muscle and saves at
    most a little more effort than with it."""
    free = free_problem.solve(nominal, {"hip_torque_max": 50.0, "hip_rate_max": None}, warm_start=helped)
    report("J, hip rate free vs ≤ 250 N·m/s", f"bounded {helped.J:.1f}", free.J, "free ≤ bounded")
    assert free.success and free.peak_hip_rate > TrunkParams().hip_rate_max
    assert free.J <= helped.J * (1 + 1e-3)


def test_energy_balance_along_the_optimum(nominal):
    """Motor + hip + backrest work equals the change of T + V along the optimum (within 1 %), each
    work recomputed here by Simpson's rule on the trajectory and E from the Lagrangian."""
    fine = {"nodes": 200, "nodes_phase1": 60}
    locked = solve_trunk_liftoff(nominal, options={"locked": True, **fine})
    r = solve_trunk_liftoff(nominal, {"hip_torque_max": 50.0}, fine, warm_start=locked)
    assert r.success
    t = r.trajectory
    work = 0.0
    for _, part in t.groupby("phase"):
        power = (part.tau * (part.dtheta - part.dphi) + (part.tau_h + part.tau_backrest) * part.dpsi)
        work += simpson(power.to_numpy(), x=part.t.to_numpy())
    body = compose_trunk(nominal)

    def energy(row):
        return float(trunk_lagrangian()([row.theta, row.phi, row.psi], [row.dtheta, row.dphi, row.dpsi],
                                        body.to_vector())[2])

    delta = energy(t.iloc[-1]) - energy(t.iloc[0])
    report("energy balance: Σ work vs ΔE [J]", f"ΔE {delta:.4f}", work, "±1 %")
    assert work == pytest.approx(delta, rel=0.01)
    assert r.energy["residual"] == pytest.approx(0.0, abs=0.01 * abs(delta))
    assert r.energy["hip_work"] == pytest.approx(r.hip_work) and r.energy["backrest_work"] < 0  # the cushion absorbs


def test_exact_simulator_replays_the_optimum_to_balance(nominal, locked):
    """The optimum's torques (default mesh), with light feedback, drive the exact hybrid model
    (adaptive steps, located lift-off) to balance on the rear wheels, close to the optimum."""
    r = solve_trunk_liftoff(nominal, {"hip_torque_max": 50.0}, warm_start=locked)
    replay = replay_trunk_liftoff(r, compose_trunk(nominal), hold_s=0.5)
    report("replay: feedback / feedforward (RMS)", "light", replay.feedback_share, "< 5 %")
    assert replay.balanced() and abs(replay.liftoff_time) < 0.02
    assert replay.feedback_share < 0.05
    assert replay.max_phi_error < 0.01 and replay.max_psi_error < 0.02
    # its path bounds between the nodes: the motor, the hip, the trunk's range, no touchdown
    excess, failed = trunk_path_excess(replay, r)
    report("replay: worst excess over the hip bound [N·m]", "≤ 5 % of 50", excess["hip_torque"], "")
    assert failed == [], excess


def test_traction_is_reported_and_bounded(nominal, locked, helped):
    """The locked lift-off needs the rigid one's traction (0.303: the same motion); the trunk's help
    lowers it to 0.134; μ = 0.25 bounds the locked solve (J 964.3 → 971.5 N²·s) and μ = 0.1 the helped one."""
    from wheeliekit.ocp import solve_liftoff

    rigid = solve_liftoff(nominal)
    report("peak traction, trunk locked vs rigid", rigid.peak_traction_ratio, locked.peak_traction_ratio, "1e-3")
    assert locked.peak_traction_ratio == pytest.approx(rigid.peak_traction_ratio, abs=1e-3)
    assert helped.peak_traction_ratio < 0.6 * locked.peak_traction_ratio
    assert "traction" in locked.trajectory and locked.to_dict()["peak_traction_ratio"] == locked.peak_traction_ratio
    bounded = solve_trunk_liftoff(nominal, options={"locked": True, "friction": 0.25}, warm_start=locked)
    assert bounded.success and bounded.peak_traction_ratio == pytest.approx(0.25, abs=1e-4)
    assert bounded.J == pytest.approx(971.5, abs=0.5)
    grip = TrunkLiftoffProblem(TrunkLiftoffOptions(**COARSE, friction=0.1)).solve(
        nominal, {"hip_torque_max": 50.0}, warm_start=helped)
    assert grip.success and grip.peak_traction_ratio == pytest.approx(0.1, abs=1e-4)
