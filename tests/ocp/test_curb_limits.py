"""The highest curb mounted (a bisection of curb OCPs), its study task and the fitting table's column."""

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
    by_motor = frame.set_index("torque_max")["max_curb"]
    assert by_motor[60.0] > 0.1
    assert column_dictionary(frame, spec)["max_curb"][0] == "m"
    table = fitting_table(nominal, [(1.75, 75.0)], 60.0, 0.05, offsets=[0.0], min_curb=0.10)
    row = table.frame.iloc[0]
    assert row["max_curb_m"] == pytest.approx(by_motor[60.0], abs=0.011) and row["curb_ok"]
