"""Curb ascent by the casters (ocp/curb.py) and the rear wheels' quasi-static climb (models/curb_climb.py)."""

import json
import math

import numpy as np
import pytest

from wheeliekit.cli import main
from wheeliekit.errors import ParameterError
from wheeliekit.models.curb_climb import rear_climb_torque, rear_climb_torque_of
from wheeliekit.models.wheelie import phase2_energy
from wheeliekit.ocp.curb import CURB_TRAJECTORY_COLUMNS, CurbOptions, CurbProblem
from wheeliekit.sim import Scenario, simulate_wheelie

H, D = 0.10, 0.5  # m, the curb of the README's example


@pytest.fixture(scope="module")
def problem():
    return CurbProblem(CurbOptions(curb_height=H, curb_distance=D, nodes=40, nodes_phase1=30))


@pytest.fixture(scope="module")
def optimum(problem, nominal):
    result = problem.variant(torque_max=100.0).solve(nominal)
    assert result.success, result.message
    return result


def caster_bottom(traj, body, r_c):
    """The casters' lowest point [m], from φ and θ alone: the caster axle (L, r_c − R) from the rear
    axle at φ0, the frame pitched nose up by φ0 − φ, the rear axle at height R."""
    a = body.phi0 - traj["phi"].to_numpy()
    return body.R + body.wheelbase * np.sin(a) + (r_c - body.R) * np.cos(a) - r_c


def caster_axle_x(traj, body, r_c):
    a = body.phi0 - traj["phi"].to_numpy()
    return body.R * traj["theta"].to_numpy() + body.wheelbase * np.cos(a) - (r_c - body.R) * np.sin(a)


# -- (e) the quasi-static rear-wheel climb ------------------------------------------------------
def test_rear_climb_torque_is_the_pivot_about_the_edge(nominal_body):
    W = nominal_body.M_total * nominal_body.g
    R = nominal_body.R
    for h in (0.05, 0.10):
        assert rear_climb_torque_of(nominal_body, h) == pytest.approx(W * math.sqrt(2 * R * h - h * h), rel=1e-12)
    assert rear_climb_torque(0.3, 0.0, 900.0) == 0.0
    assert rear_climb_torque(0.3, 0.3 - 1e-9, 900.0) == pytest.approx(900.0 * 0.3, rel=1e-4)  # lever → R
    for bad in (R, R + 0.01, -0.01, float("nan")):
        with pytest.raises(ParameterError):
            rear_climb_torque_of(nominal_body, bad)


# -- (a) the effort's trends ----------------------------------------------------------------------
def test_effort_rises_with_the_curb_height(problem, nominal):
    J = [problem.variant(curb_height=h).solve(nominal) for h in (0.04, 0.08, 0.12)]
    assert all(r.success for r in J), [r.message for r in J]
    print("J at h = 0.04, 0.08, 0.12 m:", [round(r.J, 2) for r in J])
    assert J[0].J < J[1].J < J[2].J


def test_effort_rises_when_the_curb_is_closer_than_the_lift_needs(problem, nominal):
    """From rest, without rolling back, the lift itself carries the casters about 0.3 m: a closer
    curb must be cleared by a quicker, costlier lift. Beyond it a farther curb costs more too (the
    wheelie is held longer), so J(d) has its least value near 0.3 m."""
    runs = {d: problem.variant(curb_distance=d).solve(nominal) for d in (0.2, 0.3, 0.5)}
    assert all(r.success for r in runs.values())
    print("J at d = 0.2, 0.3, 0.5 m:", {d: round(r.J, 2) for d, r in runs.items()})
    assert runs[0.2].J > 1.1 * runs[0.3].J
    assert runs[0.5].J > runs[0.3].J
    assert runs[0.2].peak_torque > runs[0.3].peak_torque


# -- (b) the casters clear the face ---------------------------------------------------------------
def test_the_casters_clear_the_face(optimum, nominal, nominal_body):
    traj = optimum.to_frame()
    assert set(CURB_TRAJECTORY_COLUMNS) == set(traj.columns)
    r_c = nominal.chair.caster_radius
    bottom = caster_bottom(traj, nominal_body, r_c)
    assert np.allclose(bottom, traj["caster_bottom"], atol=1e-12)
    face = nominal_body.wheelbase + r_c + D
    x = caster_axle_x(traj, nominal_body, r_c)
    over = (x + r_c >= face - 1e-9) & (x - r_c <= face + 1e-9)  # any part of the caster over the curb
    assert over.sum() > 20
    assert bottom[over].min() >= H + optimum.clearance - 1e-6
    assert optimum.clearance_min == pytest.approx(bottom[traj["phase"].to_numpy() == 3].min() - H, abs=1e-9)
    assert x[-1] >= face + r_c - 1e-7  # the whole caster past the face at the end
    ahead = traj["phase"].to_numpy() < 3
    assert (x[ahead] + r_c <= face + 1e-7).all()  # short of the face before it
    assert (bottom[ahead] >= -1e-7).all()  # never below the lower ground
    at_face = np.interp(optimum.time_at_face, traj["t"], x + r_c)
    assert at_face == pytest.approx(face, abs=1e-6)
    assert optimum.peak_torque <= 100.0 + 1e-6
    assert abs(optimum.phi_dot_final) <= CurbOptions().phi_dot_final_max + 1e-9


# -- (d) energy: the motor's work is the change of T + V ------------------------------------------
def test_energy_balance_along_the_optimum(optimum, nominal, nominal_body):
    """τ acts on θ with +τ and on φ with −τ (eq 38), so its power is τ·(θ̇ − φ̇); the preset has no
    rolling resistance, drag or caster spin, so that work is the change of phase2_energy (trapezoidal
    over the samples, phase by phase: the collocation and quadrature error only)."""
    assert nominal_body.f_w == 0.0 and nominal_body.drag_factor == 0.0 and nominal_body.caster_term == 0.0
    traj = optimum.to_frame()
    work = 0.0
    for _, one in traj.groupby("phase"):
        power = one["tau"] * (one["dtheta"] - one["dphi"])
        work += np.trapezoid(power.to_numpy(), one["t"].to_numpy())
    E = phase2_energy()
    pv = nominal_body.to_vector()
    first, last = traj.iloc[0], traj.iloc[-1]
    dE = (float(E([last.phi, last.dphi, last.theta, last.dtheta], pv))
          - float(E([first.phi, first.dphi, first.theta, first.dtheta], pv)))
    print(f"ΔE = {dE:.4f} J, motor work = {work:.4f} J")
    assert dE > 10.0
    assert work == pytest.approx(dE, rel=5e-3)
    assert optimum.energy["residual"] == pytest.approx(0.0, abs=1e-3 * dE)


# -- (c) the optimum replayed in the exact hybrid simulator ---------------------------------------
K_PHI, K_DPHI = 150.0, 15.0  # N·m/rad, N·m·s/rad: light feedback on the frame angle about the optimum
RAMP = 2e-3  # s over which the feed-forward passes from the run-up's last torque to the wheelie's


def test_replay_in_the_hybrid_simulator_clears_the_curb(optimum, nominal, nominal_body):
    """τ = τ*(t) + K_φ·(φ − φ*(t)) + K_φ̇·(φ̇ − φ̇*(t)) (a frame too far forward gets more torque,
    which pitches it back) through lift-off at the simulator's own N_f = 0 event; the casters stay
    above the curb top over its face and pass it. τ* steps at lift-off; the feed-forward ramps that
    step over 2 ms, so the simulator's N_f event falls inside the ramp, where the torque rises
    through the lift-off torque (an exact step puts the event on the discontinuity and the
    simulator switches phases there back and forth). Feedback of only 50 N·m/rad lets φ drift 31 mrad
    and the casters 1 mm below the curb top: the optimum has no margin beyond its clearance."""
    traj = optimum.to_frame()
    t, phi, dphi = traj["t"].to_numpy(), traj["phi"].to_numpy(), traj["dphi"].to_numpy()
    one, two = traj[traj["phase"] == 1], traj[traj["phase"] > 1]
    t_ramp = optimum.liftoff_time + RAMP
    later = two["t"].to_numpy() > t_ramp
    ff_t = np.concatenate([one["t"], [t_ramp], two["t"].to_numpy()[later]])
    ff_tau = np.concatenate([one["tau"], [np.interp(t_ramp, two["t"], two["tau"])], two["tau"].to_numpy()[later]])

    def controller(tt, x, _ref):
        return float(np.interp(tt, ff_t, ff_tau) + K_PHI * (x[0] - np.interp(tt, t, phi))
                     + K_DPHI * (x[1] - np.interp(tt, t, dphi)))

    run = simulate_wheelie(nominal_body, controller, Scenario("curb", optimum.t_final, optimum.t_final))
    assert run.outcome == "completed"
    assert list(run.events["kind"]) == ["liftoff"]
    sim = run.to_frame()
    r_c = nominal.chair.caster_radius
    face = nominal_body.wheelbase + r_c + D
    x, bottom = caster_axle_x(sim, nominal_body, r_c), caster_bottom(sim, nominal_body, r_c)
    over = (x + r_c >= face) & (x - r_c <= face)
    assert over.sum() > 10
    print(f"replay: least caster height over the face {bottom[over].min() - H:+.4f} m above the curb, "
          f"φ error ≤ {np.max(np.abs(sim['phi'] - np.interp(sim['t'], t, phi))):.4f} rad")
    assert bottom[over].min() > H
    assert x[-1] - r_c > face - 0.05  # it gets (nearly) past the face in the optimum's time
    fb = sim["tau"] - np.interp(sim["t"], ff_t, ff_tau)
    rms = np.sqrt(np.mean(fb ** 2)) / np.sqrt(np.mean(traj["tau"] ** 2))
    print(f"feedback RMS {100 * rms:.1f} % of the optimum's")
    assert rms < 0.05  # the feedback stays light


# -- (f) the command line ------------------------------------------------------------------------
def run(capsys, *args):
    code = main(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_cli_curb_json(tmp_path, capsys):
    code, out, err = run(capsys, "liftoff", "--curb-height", "0.1", "--curb-distance", "0.5", "--torque-max", "100",
                         "--json", "--out", str(tmp_path / "o"))
    assert code == 0, err
    payload = json.loads(out)
    keys = {"J", "peak_torque", "t_final", "curb_height", "curb_distance", "clearance_min", "time_at_face",
            "status", "message", "success", "rear_climb_torque", "torque_max", "peak_traction_ratio", "recovery",
            "rear_climb", "whole_chair_mounted"}
    assert keys <= payload.keys()
    assert payload["success"] and payload["torque_max"] == 100.0 and payload["curb_height"] == 0.1
    assert payload["solved_for"].startswith("agile2009-nominal: 75 kg, 1.75 m")  # who, not only the preset
    assert 0.25 < payload["peak_traction_ratio"] < 0.35 and payload["recovery"]["recovered"]  # 0.29 at 100 N·m
    assert payload["clearance_min"] == pytest.approx(0.02, abs=1e-6)
    # casters over a 10 cm curb, but the rear wheels stall on its edge at 100 N·m from 0.5 m
    assert payload["rear_climb"]["reason"] == "stall" and payload["whole_chair_mounted"] is False
    assert (tmp_path / "o" / "curb_trajectory.csv").exists() and (tmp_path / "o" / "curb_rear_climb.csv").exists()


def test_cli_curb_bounds_traction_and_counts_the_users_push(tmp_path, capsys):
    """With μ = 0.18 the 8 cm ascent at 60 N·m needs exactly that (0.207 unbounded) and costs more; the
    user's 40 N·m on the rims gets the rear wheels up the step the motor alone cannot climb."""
    args = ["liftoff", "--curb-height", "0.08", "--curb-distance", "0.3", "--torque-max", "60", "--json"]
    code, out, err = run(capsys, *args)
    free = json.loads(out)
    assert code == 0 and free["peak_traction_ratio"] == pytest.approx(0.207, abs=0.003)
    assert free["rear_climb"]["reason"] == "stall" and not free["whole_chair_mounted"]
    code, out, err = run(capsys, *args, "--friction", "0.18", "--push-torque", "40")
    bounded = json.loads(out)
    assert code == 0 and bounded["peak_traction_ratio"] == pytest.approx(0.18, abs=1e-4)
    assert bounded["J"] > free["J"] + 50
    assert bounded["rear_climb"]["mounted"] and bounded["whole_chair_mounted"]
    assert bounded["rear_climb"]["push_torque"] == 40.0 and bounded["rear_climb"]["peak_torque"] > 60.0


@pytest.mark.parametrize("args", [
    ["--curb-height", "0.1"], ["--curb-distance", "0.5"], ["--clearance", "0.01"],
    ["--curb-height", "-0.1", "--curb-distance", "0.5"], ["--curb-height", "0.1", "--curb-distance", "-1"],
    ["--curb-height", "nan", "--curb-distance", "0.5"], ["--curb-height", "0.1", "--curb-distance", "nan"],
    ["--curb-height", "0.1", "--curb-distance", "0.5", "--approach-speed", "-1"],
    ["--curb-height", "0.1", "--curb-distance", "0.5", "--clearance", "-0.01"],
    ["--curb-height", "0.1", "--curb-distance", "0.5", "--clearance", "nan"],
    ["--curb-height", "0.31", "--curb-distance", "0.5"],  # at or above the rear axle: no climb
    ["--curb-height", "0.1", "--curb-distance", "0.5", "--model", "trunk"],
    ["--curb-height", "0.1", "--curb-distance", "0.5", "--push-torque", "-5"],
    ["--curb-height", "0.1", "--curb-distance", "0.5", "--push-torque", "nan"],
    ["--push-torque", "20"],  # without a curb
    ["--curb-height", "0.1", "--curb-distance", "0.5", "--friction", "0"],
])
def test_cli_curb_bad_input_exits_2_with_one_line(tmp_path, capsys, args):
    out_dir = tmp_path / "never"
    code, out, err = run(capsys, "liftoff", *args, "--json", "--out", str(out_dir))
    assert code == 2, err
    assert out == "" and err.count("\n") == 1 and err.startswith("wheeliekit: error:")
    assert not out_dir.exists()


@pytest.mark.slow
def test_cli_curb_too_close_for_the_motor_exits_1_with_the_smallest_bound(tmp_path, capsys, nominal):
    """At 60 N·m from rest the casters cannot clear a 10 cm curb 0.2 m ahead; the bisection finds the
    bound that can, beside the minimum-peak solve's own peak (which it must not undercut by more than its
    tolerance)."""
    code, out, err = run(capsys, "liftoff", "--curb-height", "0.1", "--curb-distance", "0.2", "--torque-max", "60",
                         "--json", "--out", str(tmp_path / "o"))
    assert code == 1
    assert err.count("\n") == 1 and "Traceback" not in err and "smallest bound" in err
    payload = json.loads(out)
    assert payload["success"] is False and payload["J"] is None
    bound = payload["smallest_torque_max"]
    peak = CurbProblem(CurbOptions(curb_height=0.1, curb_distance=0.2, objective="peak")).solve(
        nominal).peak_torque
    print(f"smallest bound {bound} N·m; minimum-peak solve {peak:.2f} N·m")
    assert 60.0 < bound and peak - 0.05 <= bound <= peak + 0.5 + 0.05
    assert f"{bound:.1f} N·m" in err



def test_the_traction_a_10_cm_curb_needs_from_0_3_m(nominal):
    """The how-to's figures: F_t/N at the rear wheels peaks at 0.21 with 60 N·m and 0.29 with 100 N·m (the
    torque steps at lift-off, so the ratio may too; at equal torque the two phases' forces meet:
    tests/models/test_contact_forces.py)."""
    from wheeliekit.ocp.curb import CurbOptions, CurbProblem

    problem = CurbProblem(CurbOptions(curb_height=0.10, curb_distance=0.3))
    for torque, published in ((60.0, 0.21), (100.0, 0.29)):
        result = problem.solve(nominal, torque_max=torque)
        print(f"{torque:g} N·m: published (how-to) {published}, ours {result.peak_traction_ratio:.4f}, tolerance 0.005")
        assert result.success and result.peak_traction_ratio == pytest.approx(published, abs=0.005)
