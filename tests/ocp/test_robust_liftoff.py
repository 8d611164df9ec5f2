"""One open-loop pattern for many users: exact for one user, and the measured price of
sharing it between two (open-loop instability: no continuous limit)."""

import json

import pytest

from wheeliekit.cli import main

from wheeliekit.ocp.robust_liftoff import robust_liftoff


def test_one_user_is_the_single_lift_off_relaxed_to_the_terminal_neighbourhood():
    """S = 1: the relaxed terminal set (|φ| ≤ 0.01 rad, |φ̇| ≤ 0.02, |θ̇| ≤ 0.1 rad/s) can only lower J:
    −5 % ≤ regret ≤ 0 (−1.7 % measured at N = 30...50)."""
    r = robust_liftoff({"user.mass": (75.0, 75.0 + 1e-9)}, 1, nodes=30)
    assert r.success and r.scenarios["own_success"].all()
    assert -5.0 <= r.regret_max <= 1e-6, r.regret_max
    assert r.peak_torque < 120.0


@pytest.mark.slow  # about 25 s idle, 65 s on a loaded machine
def test_two_identical_users_cost_one_and_two_close_users_cost_hundreds_of_times_more():
    """Identical users: J within 0.1 % of the single-user relaxed J. Users 0.02 kg apart: one pattern
    must steer the unstable difference between them, whose response to τ is as small as the
    difference itself, so J does not shrink with the difference: measured 425 × J_own at N = 50;
    asserted > 50 × at N = 50 (IPOPT fails at N = 30), and within 20 % of the 30 kg pair's J."""
    one = robust_liftoff({"user.mass": (75.0, 75.0 + 1e-9)}, 1, nodes=30)
    same = robust_liftoff({"user.mass": (75.0, 75.0 + 1e-9)}, 2, nodes=30)
    close = robust_liftoff({"user.mass": (75.0, 75.02)}, 2, nodes=50)
    far = robust_liftoff({"user.mass": (60.0, 90.0)}, 2, nodes=50)
    assert same.success and same.J == pytest.approx(one.J, rel=1e-3)
    assert close.success and far.success
    assert close.J > 50 * close.scenarios["J_own"].max()
    assert close.J == pytest.approx(far.J, rel=0.2)


def test_liftoff_users_writes_the_pattern_and_rejects_bad_input(capsys, tmp_path):
    code = main(["liftoff", "--users", "user.mass=75:75.000000001", "--scenarios", "1", "--nodes", "30",
                 "--out", str(tmp_path / "new" / "folder"), "--json"])
    payload = json.loads(capsys.readouterr().out)
    assert code == 0 and payload["success"] and payload["J_mean"] == payload["J_worst"] == payload["J"]
    assert (tmp_path / "new" / "folder" / "pattern.csv").exists()
    assert (tmp_path / "new" / "folder" / "scenarios.csv").exists()
    for args, message in ((["--users", "user.mass=90:60"], "LOW must be below HIGH"),
                          (["--users", "user.mass=60:90", "--objective", "peak"], "--objective effort"),
                          (["--users", "user.mass=60:90", "--scenarios", "0"], "--scenarios = 0")):
        code = main(["liftoff", *args, "--out", str(tmp_path / "never")])
        err = capsys.readouterr().err
        assert code == 2 and message in err and err.count("\n") == 1 and not (tmp_path / "never").exists()
