"""Every shipped optimum, replayed by the exact hybrid simulator on 1 ms samples, keeps its promises
between the nodes: the lift-off (no touchdown, the torque, |φ̈| and traction bounds, the balance at the
end, with light feedback), the curb ascent (no roll-back, the clearance over the face, its bounds) and
the tuned gains (settled, within the bound); an optimum on a mesh too coarse for its dynamics does not.
The trunk's lift-off is replayed by its own simulator (tests/ocp/test_trunk_liftoff.py)."""

import pytest

from wheeliekit.ocp import solve_liftoff
from wheeliekit.ocp.replay import replay_liftoff

VARIANTS = {
    "paper's problem": ({}, 0.0),
    "60 N·m motor": ({"torque_max": 60.0}, 0.0),
    "friction 0.25": ({"friction": 0.25}, 0.0),
    "|φ̈| ≤ 3 rad/s²": ({"phi_ddot_max": 3.0}, 0.0),
    "uphill 1:12": ({}, 0.0831),
    "downhill 1:12, 100 N·m": ({"torque_max": 100.0}, -0.0831),
}


@pytest.mark.parametrize("name", list(VARIANTS))
def test_the_optimum_holds_in_the_exact_simulator(nominal, name):
    options, slope = VARIANTS[name]
    params = nominal.replace(slope=slope)
    result = solve_liftoff(params, options)
    replay = replay_liftoff(result, params)
    print(name, replay.to_dict())
    assert result.success and replay.ok, replay.to_dict()
    assert replay.worst["tracking"] < 5e-3 and replay.worst["feedback_rms"] < 0.05
    if name == "paper's problem":  # the tutorial's figure
        assert replay.worst["tracking"] == pytest.approx(0.0005, abs=1e-4)


def test_an_optimum_on_too_coarse_a_mesh_fails_its_replay(nominal):
    """Ten intervals meet |φ̈| ≤ 3 at their samples, but the dynamics between them are not the
    model's: the replay ends 0.1 rad off the balance and the feedback does most of the work."""
    result = solve_liftoff(nominal, {"phi_ddot_max": 3.0, "nodes": 10})
    replay = replay_liftoff(result, nominal)
    print(replay.to_dict())
    assert result.success and not replay.ok
    assert replay.excess["final_phi"] > 0.05 and replay.worst["feedback_rms"] > 0.3


def test_the_liftoff_command_reports_the_replay(capsys):
    import json

    from wheeliekit.cli import main

    assert main(["liftoff", "--torque-max", "70", "--replay", "--json"]) == 0
    replay = json.loads(capsys.readouterr().out)["replay"]
    assert replay["ok"] and replay["failed"] == [] and replay["events"] == ["liftoff"]
    assert replay["worst"]["torque"] <= 70.0 + 1e-9 and replay["excess"]["torque"] <= 1e-9 * 70


# -- the curb ascent ---------------------------------------------------------------------------------
CURB_VARIANTS = {
    "10 cm from 0.5 m, 60 N·m": {"curb_height": 0.10, "curb_distance": 0.5, "torque_max": 60.0},
    "10 cm from 0.3 m, 100 N·m": {"curb_height": 0.10, "curb_distance": 0.3, "torque_max": 100.0},
    "near the casters' limit at 60 N·m": {"curb_height": 0.14, "curb_distance": 0.3, "torque_max": 60.0},
    "near the casters' limit at 100 N·m": {"curb_height": 0.17, "curb_distance": 0.3, "torque_max": 100.0},
    "friction 0.18": {"curb_height": 0.08, "curb_distance": 0.3, "torque_max": 60.0, "friction": 0.18},
    "|φ̈| ≤ 8 rad/s², from 0.5 m/s": {"curb_height": 0.10, "curb_distance": 0.5, "torque_max": 100.0,
                                     "phi_ddot_max": 8.0, "approach_speed": 0.5},
}


@pytest.mark.parametrize("name", list(CURB_VARIANTS))
def test_the_curb_ascent_holds_in_the_exact_simulator(nominal, name):
    """No touchdown, no roll-back (≤ 1 mm), the casters at least h + clearance − 1 mm over the face, the
    torque, |φ̈| and traction bounds, and the casters past the face at the end (within 2 cm)."""
    from wheeliekit.ocp.curb import solve_curb
    from wheeliekit.ocp.replay import replay_curb

    result = solve_curb(nominal, CURB_VARIANTS[name])
    replay = replay_curb(result, nominal)
    print(name, replay.to_dict())
    assert result.success and replay.ok, replay.to_dict()
    assert replay.worst["clearance_shortfall"] < 1e-3 and replay.worst["feedback_rms"] < 0.05


def test_a_coarse_curb_ascent_fails_its_replay(nominal):
    """Four intervals a phase (two on the run-up) satisfy the clearance at their few collocation points
    only: replayed, the casters pass the face 1.7 mm lower than the 2 cm the optimum promised."""
    from wheeliekit.ocp.curb import solve_curb
    from wheeliekit.ocp.replay import replay_curb

    result = solve_curb(nominal, {"curb_height": 0.14, "curb_distance": 0.3, "torque_max": 60.0,
                                  "nodes": 4, "nodes_phase1": 2})
    replay = replay_curb(result, nominal)
    print(replay.to_dict())
    assert result.success and replay.failed == ["clearance"]
    assert replay.worst["clearance_shortfall"] == pytest.approx(0.0017, abs=3e-4)


# -- the tuned gains ---------------------------------------------------------------------------------
@pytest.mark.parametrize("options", [{}, {"torque_max": 60.0}], ids=["unbounded", "60 N·m"])
def test_tuned_gains_settle_in_the_exact_simulator(nominal, options):
    """The tuned loop, simulated from rest, lifts once, stays within the torque bound and, from the
    settling time on, inside the tuning's neighbourhood (|φ| ≤ 0.01 rad, |φ̇| ≤ 0.02 rad/s, |θ̇| ≤ 0.1
    rad/s) to 5 %."""
    from wheeliekit.models import compose
    from wheeliekit.ocp.gain_tuning import TuningOptions, tune_gains
    from wheeliekit.ocp.replay import replay_tuning

    result = tune_gains(compose(nominal), TuningOptions(**options))
    replay = replay_tuning(result, nominal)
    print(replay.to_dict())
    assert result.success and replay.ok, replay.to_dict()


def test_gains_tuned_on_a_coarse_mesh_fail_their_replay(nominal):
    """Twelve intervals over 5 s: the collocated loop settles, the exact one does not (|θ̇| 0.12 rad/s
    after the settling time, beside the 0.1 promised)."""
    from wheeliekit.models import compose
    from wheeliekit.ocp.gain_tuning import TuningOptions, tune_gains
    from wheeliekit.ocp.replay import replay_tuning

    result = tune_gains(compose(nominal), TuningOptions(nodes=12))
    replay = replay_tuning(result, nominal)
    assert result.success and replay.failed == ["dtheta"], replay.to_dict()
    assert replay.worst["dtheta_after_settle"] == pytest.approx(0.12, abs=0.005)


def test_the_curb_and_tune_commands_report_the_replay(capsys):
    import json

    from wheeliekit.cli import main

    assert main(["liftoff", "--curb-height", "0.1", "--curb-distance", "0.5", "--torque-max", "60", "--replay",
                 "--json"]) == 0
    replay = json.loads(capsys.readouterr().out)["replay"]
    assert replay["ok"] and replay["events"] == ["liftoff"] and replay["worst"]["torque"] <= 60.0 + 1e-9
    assert main(["tune", "--replay", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["replay"]["ok"]
