"""The highest curbs mounted (casters over, and the whole chair: bisections of curb OCPs with the rear
wheels' climb after them), its study task and the fitting table's columns."""

import pytest

from wheeliekit.ocp.curb import CurbOptions, CurbProblem, largest_curb


@pytest.fixture(scope="module")
def problem():
    return CurbProblem(CurbOptions(curb_distance=0.3))


@pytest.mark.slow
def test_the_highest_curb_is_the_edge_between_mounted_and_not(nominal, problem):
    limit = largest_curb(nominal, 60.0, problem=problem, tol=0.01)
    print(limit.to_dict())
    assert not limit.censored and 0.1 < limit.height < 0.25
    assert limit.result.success and limit.result.clearance_min >= 0.02 - 1e-6
    over = problem.variant(curb_height=limit.height + 0.01).solve(nominal, torque_max=60.0)
    assert not over.success  # 1 cm higher is not mounted within 60 N·m
    stronger = largest_curb(nominal, 100.0, problem=problem, tol=0.01, guess=limit.height)
    assert stronger.height > limit.height  # a stronger motor mounts a higher curb


def test_the_largest_curb_ends_where_a_balancing_law_can_catch_the_chair(nominal, problem):
    """With 100 N·m from 0.3 m: ending merely with |φ̇| ≤ 1 rad/s, the bisection reached 0.215 m with the
    chair pitched far back at 1 rad/s — the paper's balancing law within 100 N·m cannot catch it: it
    falls backwards at once. Ending at or before the balance pitch, and checked by that law, the largest
    curb is 0.172 m and the chair comes to rest (at 60 N·m: 0.145 m). θ̇ ≥ 0 holds at every collocation
    point (imposed at the nodes only, the run-up would roll back inside its intervals, and the limits
    would be 0.227 and 0.148 m). The whole chair, the rear wheels following, mounts about half that."""
    from wheeliekit.ocp.curb import curb_limits, curb_recovery, rear_climb_after

    loose = CurbProblem(CurbOptions(curb_distance=0.3, end_before_balance=False))
    old = largest_curb(nominal, 100.0, problem=loose, tol=0.005, recoverable=False)
    fell = curb_recovery(old.result, nominal, 100.0)
    print(f"old end: {old.height:.4f} m, φ(tf) {old.result.to_frame()['phi'].iloc[-1]:+.3f} rad → {fell.reason}")
    assert old.height == pytest.approx(0.2148, abs=0.003) and not fell.recovered and fell.reason == "fall"
    for torque, height, whole in ((100.0, 0.1719, 0.0913), (60.0, 0.1445, 0.0768)):
        both = curb_limits(nominal, torque, problem=problem, tol=0.005)
        limit = both.casters_over
        end = limit.result.to_frame().iloc[-1]
        caught = curb_recovery(limit.result, nominal, torque)
        print(f"{torque:g} N·m: {limit.height:.4f} m, φ(tf) {end['phi']:+.4f} rad, φ̇(tf) {end['dphi']:+.3f} rad/s, "
              f"{caught.reason}, roll-back {caught.rollback:.3f} m")
        assert limit.height == pytest.approx(height, abs=0.003) and end["phi"] >= -1e-8
        assert caught.recovered and caught.rollback <= 0.3 and caught.peak_torque <= torque + 1e-9
        # the closing note's traction these ascents need: 0.329 at 100 N·m, 0.226 at 60 N·m
        assert limit.result.peak_traction_ratio == pytest.approx({100.0: 0.329, 60.0: 0.226}[torque], abs=0.002)
        # the whole chair: the rear wheels follow the casters up only to about half that height
        climb = both.climb
        print(f"  whole chair {both.whole_chair.height:.4f} m: {climb.reason} at {climb.speed_at_edge:.2f} m/s "
              f"at the edge, {climb.final_speed:.2f} m/s over it")
        assert both.whole_chair.height == pytest.approx(whole, abs=0.003) and climb.mounted
        assert both.to_dict()["casters_over_m"] == limit.height and both.to_dict()["max_curb_m"] == both.whole_chair.height
        higher = problem.variant(curb_height=both.whole_chair.height + 0.006).solve(nominal, torque_max=torque)
        assert higher.success and rear_climb_after(higher, nominal, torque).reason == "stall"


def test_a_chair_that_cannot_lift_within_the_motor_mounts_no_curb(nominal, problem):
    far = nominal.replace(**{"user.offset": 0.10})  # τ_nf ≈ 87 N·m
    limit = largest_curb(far, 60.0, problem=problem, tol=0.01)
    assert limit.height == 0.0 and limit.result is None


@pytest.mark.slow
def test_the_curb_study_task_and_the_fitting_column(nominal, tmp_path):
    from wheeliekit.robustness.fitting import fitting_table
    from wheeliekit.sweeps import load_spec, run_study
    from wheeliekit.sweeps.results import column_dictionary, results_frame
    (tmp_path / "s.toml").write_text('[study]\nname = "c"\nplant = "wheelie"\ntask = "curb"\n'
                                     'controllers = ["paper"]\n[base]\ncurb_distance = 0.3\n'
                                     '[[axes]]\nname = "torque_max"\nvalues = [60.0]\n')
    spec = load_spec(tmp_path / "s.toml")
    run_study(spec, tmp_path / "out", workers=1)
    frame, _ = results_frame(tmp_path / "out")
    point = frame.set_index("torque_max").loc[60.0]
    assert point["casters_over"] > 0.1 and 0.05 < point["max_curb"] < point["casters_over"]
    assert column_dictionary(frame, spec)["max_curb"][0] == "m"
    table = fitting_table(nominal, [(1.75, 75.0)], 60.0, 0.05, offsets=[0.0], min_curb=0.10)
    row = table.frame.iloc[0]
    assert row["casters_over_m"] == pytest.approx(point["casters_over"], abs=0.011)
    assert row["max_curb_m"] == pytest.approx(point["max_curb"], abs=0.011)
    assert not row["curb_ok"]  # the casters get over 10 cm, the rear wheels do not
