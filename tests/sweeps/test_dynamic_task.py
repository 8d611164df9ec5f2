"""The sweep task wheelie/dynamic-stability: a small study of the battery on one slope with no assist and
the paper's gains, its numbers against the battery run directly, its columns, what it refuses before the
run, and the shipped study's points. Each check prints expected, ours and the tolerance."""

import pytest

from wheeliekit.control.wheelie import PAPER_K
from wheeliekit.errors import ConfigError
from wheeliekit.params import preset
from wheeliekit.robustness.dynamic_stability import FORWARD, MANOEUVRES, dynamic_battery
from wheeliekit.sweeps import expand, load_spec, run_study
from wheeliekit.sweeps.registry import controller_meanings, task_names, task_of
from wheeliekit.sweeps.results import column_dictionary, results_frame
from wheeliekit.sweeps.shipped import load_shipped
from wheeliekit.sweeps.tasks.wheelie_dynamic import DYNAMIC_METRICS, MANOEUVRE_NAMES

STUDY = """
[study]
name = "dynamic-two"
plant = "wheelie"
task = "dynamic-stability"
controllers = {controllers}
base = {{ "torque_max" = {torque}, "slope_deg" = {slope} }}
[[axes]]
name = "user.offset"
values = [-0.05]
"""


def _spec(tmp_path, controllers='["none", "paper"]', torque=60.0, slope=10.0, extra=""):
    (tmp_path / "s.toml").write_text(STUDY.format(controllers=controllers, torque=torque, slope=slope) + extra)
    return load_spec(tmp_path / "s.toml")


def test_a_study_of_no_assist_and_the_paper_gains_records_the_battery(tmp_path):
    spec = _spec(tmp_path)
    summary = run_study(spec, tmp_path / "out", workers=1)
    frame, _ = results_frame(tmp_path / "out")
    print(f"points: expected 2 done, ours {summary.computed} ({frame['status'].tolist()})")
    assert "dynamic-stability" in task_names("wheelie") and summary.computed == 2
    assert list(frame["status"]) == ["done"] * 2 and MANOEUVRE_NAMES == MANOEUVRES
    params = preset().replace(**{"user.offset": -0.05})
    for controller, gains in (("none", None), ("paper", PAPER_K)):
        row = frame[frame["controller"] == controller].iloc[0]
        ours = dynamic_battery(params, 60.0, [10.0], {controller: gains}).set_index("manoeuvre")
        print(f"{controller}: expected scores {ours['score'].tolist()}, ours "
              f"{[row[f'{m}_score'] for m in MANOEUVRES]}; margins to 1e-12")
        for m in MANOEUVRES:
            assert row[f"{m}_score"] == ours.loc[m, "score"] and row[f"{m}_verdict"] == ours.loc[m, "verdict"]
            assert row[f"{m}_pitch_margin"] == pytest.approx(ours.loc[m, "pitch_margin"], abs=1e-12)
        assert row["dynamic_rear_score"] == min(ours.loc[m, "score"] for m in ("start", "stop_reverse"))
        assert row["dynamic_forward_score"] == min(ours.loc[m, "score"] for m in FORWARD)
    none, paper = (frame[frame["controller"] == c].iloc[0] for c in ("none", "paper"))
    print(f"−0.05 m, 10°: expected the start tipped back without assist and caught with it, ours "
          f"{none['start_verdict']!r}, {paper['start_verdict']!r}")
    assert none["start_score"] == 0 and paper["start_score"] >= 1
    columns, inputs = column_dictionary(frame, spec), task_of(spec).columns(spec)
    assert inputs["slope_deg"][0] == "°" and inputs["torque_max"][0] == "N·m"
    assert columns["start_pitch_margin"][0] == "rad" and all(m in columns for m in DYNAMIC_METRICS)
    assert "no balance assist" in controller_meanings(spec, only_listed=True)["none"]


@pytest.mark.parametrize("kwargs, words", [
    ({"slope": 25.0}, "slope_deg = 25.0 is not allowed"), ({"torque": 0.0}, "torque_max = 0.0 is not allowed"),
    ({"controllers": '["pid"]'}, "'pid' is not allowed"),
    ({"extra": "[limit]\nname = \"slope_deg\"\nlow = 0.0\nhigh = 10.0\ntol = 1.0\n"}, "no limit search")])
def test_what_the_task_refuses_before_the_run(tmp_path, kwargs, words):
    with pytest.raises((ConfigError, ValueError), match=words) as caught:
        _spec(tmp_path, **kwargs)
    print(f"{kwargs}: expected {words!r}, ours {str(caught.value).splitlines()[0]!r}")


def test_the_shipped_study_is_offset_by_slope_with_the_paper_gains():
    spec = load_shipped("dynamic_stability")
    points = list(expand(spec))
    print(f"shipped dynamic_stability: expected 16 points, paper, 60 N·m; ours {len(points)}, "
          f"{spec.controllers}, {spec.base}")
    assert len(points) == 16 and spec.controllers == ["paper"] and spec.base == {"torque_max": 60.0}
    assert {a.name for a in spec.axes} == {"user.offset", "slope_deg"}
