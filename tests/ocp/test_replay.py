"""Every lift-off optimum the command solves, replayed by the exact hybrid simulator on 1 ms samples,
keeps its promises between the nodes: no touchdown, the torque, |φ̈| and traction bounds, the balance
at the end, with light feedback; an optimum on a mesh too coarse for its dynamics does not."""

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
