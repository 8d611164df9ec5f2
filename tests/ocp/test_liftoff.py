import numpy as np
import pytest

from conftest import report, visible_text
from wheeliekit.ocp import LiftoffProblem, solve_liftoff
from wheeliekit.ocp.convergence import mesh_convergence
from wheeliekit.reports.verdicts import TOLERANCES  # the reproduction table's, too

PUBLISHED_J = 964.3  # N²·s, seed 000 paper §5.2


def test_nominal_J_within_3_percent_of_paper(nominal_liftoff):
    r = nominal_liftoff
    report("J (calibrated preset)", PUBLISHED_J, r.J, TOLERANCES["J"].text())
    assert r.success and r.J == pytest.approx(PUBLISHED_J, rel=TOLERANCES["J"].rel)


def test_peak_torque_at_start_about_90(nominal_liftoff):
    r = nominal_liftoff
    report("peak torque", 90.0, r.peak_torque, "±10 %, at t = 0")
    assert r.peak_torque_time == 0.0
    assert r.peak_torque == pytest.approx(90.0, rel=TOLERANCES["peak_torque"].rel)


def test_rise_takes_about_a_second_and_wheel_nearly_one_turn(nominal_liftoff):
    r = nominal_liftoff
    report("rise time (|φ| ≤ 5 % φ0)", "'less than a second'", r.rise_time, "0.4–1.2 s")
    assert TOLERANCES["rise_time"].low < r.rise_time < TOLERANCES["rise_time"].high
    report("wheel angle at tf", "'nearly one full turn' (2π)", r.wheel_angle_final, "0.6–1.0 turn")
    assert 0.6 * 2 * np.pi < r.wheel_angle_final < 1.0 * 2 * np.pi
    assert r.t_final == pytest.approx(5.0, abs=1e-6)  # free tf ends at its bound, as the paper's


def test_boundary_conditions_and_front_wheels_never_pushed_down(nominal_liftoff):
    t = nominal_liftoff.trajectory
    first, last = t.iloc[0], t.iloc[-1]
    assert (first.phi, first.dphi, first.theta, first.dtheta) == pytest.approx(
        (nominal_liftoff.phi0, 0, 0, 0), abs=1e-9)
    assert (last.phi, last.dphi, last.dtheta) == pytest.approx((0, 0, 0), abs=1e-7)
    assert (t.phi <= nominal_liftoff.phi0 + 1e-9).all()


def test_transcriptions_agree_at_convergence(nominal_body):
    table = mesh_convergence(nominal_body, nodes=60, methods=("hermite-simpson", "radau"))
    print(table.to_string())
    fine = table[table.nodes == 120].set_index("method")["J"]
    assert abs(fine["hermite-simpson"] / fine["radau"] - 1) < 1e-4
    assert (table.dropna()["rel_change"].abs() < 1e-3).all()


def test_trapezoidal_converges_to_the_same_J(nominal_body, nominal_liftoff):
    r = solve_liftoff(nominal_body, {"method": "trapezoidal", "nodes": 400})
    assert r.J == pytest.approx(nominal_liftoff.J, rel=3e-3)


def test_torque_bound_is_respected_and_costs_effort(nominal, nominal_liftoff):
    r = solve_liftoff(nominal, {"torque_max": 70.0})
    assert r.success and r.peak_torque <= 70.0 + 1e-6
    assert r.J > nominal_liftoff.J


def test_phi_ddot_bound_is_respected(nominal, nominal_liftoff):
    r = solve_liftoff(nominal, {"phi_ddot_max": 3.0})
    assert r.success and r.trajectory["ddphi"].abs().max() <= 3.0 + 1e-6
    assert nominal_liftoff.trajectory["ddphi"].abs().max() > 3.0  # the bound was active
    assert r.J > nominal_liftoff.J


def test_the_traction_it_needs_is_reported_and_a_friction_bound_holds(nominal, nominal_liftoff):
    """The nominal lift-off needs |F_t|/N = 0.303 at the rear wheels (at its start, where τ peaks);
    μ = 0.6 leaves it as it is, μ = 0.25 bounds it at every sample and costs effort."""
    print(f"nominal peak traction ratio: ours {nominal_liftoff.peak_traction_ratio:.4f}")
    assert nominal_liftoff.peak_traction_ratio == pytest.approx(0.3033, abs=5e-4)
    assert nominal_liftoff.trajectory["traction"][0] == pytest.approx(nominal_liftoff.peak_traction_ratio)
    loose = solve_liftoff(nominal, {"friction": 0.6})
    assert loose.J == pytest.approx(nominal_liftoff.J, rel=1e-9)
    tight = solve_liftoff(nominal, {"friction": 0.25})
    print(f"μ = 0.25: J {tight.J:.2f} N²·s (free {nominal_liftoff.J:.2f}), peak torque {tight.peak_torque:.1f} N·m")
    assert tight.success and np.max(np.abs(tight.trajectory["traction"])) <= 0.25 + 1e-6
    assert tight.peak_traction_ratio == pytest.approx(0.25, abs=1e-6) and tight.J > nominal_liftoff.J + 5
    assert tight.J == pytest.approx(971.5, abs=0.05) and tight.peak_torque == pytest.approx(73.8, abs=0.05)  # how-to
    assert tight.to_dict()["peak_traction_ratio"] == tight.peak_traction_ratio


def test_free_tf_within_bounds_and_fixed_tf(nominal):
    short = solve_liftoff(nominal, {"tf_max": 2.0})
    assert short.success and short.t_final <= 2.0 + 1e-9
    fixed = solve_liftoff(nominal, {"tf_max": 3.0, "free_tf": False})
    assert fixed.t_final == 3.0


def test_warm_start_converges_in_fewer_iterations(nominal, nominal_liftoff):
    problem = LiftoffProblem()
    heavier = nominal.replace(**{"user.mass": 80.0})
    cold = problem.solve(heavier)
    warm = problem.solve(heavier, warm_start=nominal_liftoff)
    assert warm.J == pytest.approx(cold.J, rel=1e-6)
    assert warm.iterations <= cold.iterations


def test_infeasible_bound_returns_status_not_traceback(nominal):
    r = solve_liftoff(nominal, {"torque_max": 5.0, "max_iter": 200})
    assert not r.success
    assert r.status != "Solve_Succeeded" and r.message.startswith("IPOPT ")
    assert r.to_dict()["status"] == r.status


def test_a_body_with_no_four_wheel_rest_is_not_solved(nominal):
    """φ0 ≤ 0 (centre of mass behind the axle): IPOPT used to "succeed" here with J ≈ 1.3e9 N²·s."""
    body = nominal.replace(**{"user.offset": -0.12})
    r = solve_liftoff(body, {"nodes": 20})
    assert r.phi0 < 0 and not r.success and r.status == "No_Four_Wheel_Rest" and r.iterations == 0
    assert "behind the rear axle" in r.message and r.to_dict()["J"] is None


def test_bad_options_are_refused():
    from wheeliekit.errors import ParameterError
    with pytest.raises(ParameterError, match="nodes = 1"):
        solve_liftoff(None, {"nodes": 1})
    with pytest.raises(ParameterError, match="tf_min"):
        solve_liftoff(None, {"tf_min": 4.0, "tf_max": 2.0})


def test_failed_solve_reports_no_solution_but_keeps_the_last_iterate(nominal, tmp_path):
    """A 20 N·m bound is below the ≈ 45 N·m lift-off torque: no J, rise time or peak torque."""
    from wheeliekit.ocp.liftoff import SOLUTION_FIELDS
    from wheeliekit.reports.writers import write_liftoff
    r = solve_liftoff(nominal, {"torque_max": 20.0})
    assert not r.success and np.isfinite(r.J)  # the attributes keep the raw last iterate
    d = r.to_dict()
    assert all(d[k] is None for k in SOLUTION_FIELDS)
    assert d["last_iterate"]["J"] == r.J and d["status"] == r.status and d["success"] is False
    (tmp_path / "trajectory.csv").write_text("stale\n")  # an earlier run's solution
    files = write_liftoff(r, tmp_path)
    assert set(files) == {"last_iterate_csv", "html"} and not (tmp_path / "trajectory.csv").exists()
    text = visible_text((tmp_path / "liftoff.html").read_text(encoding="utf-8"))
    assert "the solve failed" in text and "last iterate" in text and "Beside the paper" not in text


def test_time_at_bound_counts_the_intervals_on_the_bound():
    from wheeliekit.ocp.liftoff import time_at_bound

    t = np.linspace(0.0, 1.0, 11)
    tau = np.array([70, 70, -70, 69.99999, 50, 0, 0, 0, 0, 0, 70.0])
    assert time_at_bound(t, tau, 70.0) == pytest.approx(0.3)
    assert time_at_bound(t, tau, 70.0, rtol=0.0) == pytest.approx(0.2)
    assert time_at_bound(t, np.zeros(11), 70.0) == 0.0


def test_liftoff_limits_of_a_bounded_liftoff(nominal):
    from wheeliekit.ocp.liftoff import LIMIT_FIELDS, liftoff_limits

    me = nominal.replace(**{"user.mass": 82.0, "user.stature": 1.83, "user.offset": 0.03})
    r = solve_liftoff(me, {"torque_max": 70.0, "nodes": 40})
    limits = liftoff_limits(r, me)
    assert set(limits) == set(LIMIT_FIELDS)
    assert limits["torque_headroom"] == pytest.approx(70.0 - limits["tau_liftoff"]) and limits["tf_at_bound"]
    assert limits["time_at_torque_bound_s"] > 0.2 and limits["travel_m"] == pytest.approx(0.305 * r.wheel_angle_final)
    free = liftoff_limits(solve_liftoff(nominal, {"nodes": 40, "tf_max": 10.0}), nominal)
    assert free["torque_max"] is None and free["time_at_torque_bound_s"] is None
