"""What a study's outputs show: the metric of the heat map and of summary.csv (the spec's [report]
map, ``sweep export --map``, else the first metric that varies), the swept parameters' units from the
parameter dictionary, and what each controller name means."""

import tomllib

import pandas as pd
import pytest
from conftest import visible_text
from pydantic import ValidationError

from wheeliekit.cli import main
from wheeliekit.errors import ConfigError
from wheeliekit.reports.sweep_pages import export_study
from wheeliekit.sweeps import StudySpec, load_spec, run_study
from wheeliekit.sweeps.registry import TASKS, controller_meanings
from wheeliekit.sweeps.results import column_dictionary, map_metric, results_frame

# Four points the LQR holds from the same tilt: stable (1) and the largest tilt (the initial 0.1 rad)
# are the same everywhere, so the map must show the next metric.
STABLE_STUDY = """
[study]
name = "held"
plant = "balance"
task = "scenario"
controllers = ["lqr"]
modes = ["joystick"]
scenario = "initial-tilt"
metrics = ["stable", "max_abs_theta3", "final_theta3"]
[[axes]]
name = "m4"
values = [70.0, 90.0]
[[axes]]
name = "l4"
values = [0.3, 0.35]
"""


def _summary_metric(out):
    return set(pd.read_csv(out / "summary.csv")["metric"])


def test_the_map_is_the_first_metric_that_varies_unless_the_spec_or_map_names_one(tmp_path, capsys):
    spec_file = tmp_path / "held.toml"
    spec_file.write_text(STABLE_STUDY)
    out = tmp_path / "out"
    run_study(load_spec(spec_file), out, workers=1)
    frame, _ = results_frame(out)
    assert frame["stable"].all() and frame["max_abs_theta3"].nunique() == 1  # the study as intended
    assert frame["final_theta3"].nunique() > 1
    export_study(out)
    assert _summary_metric(out) == {"final_theta3"}
    page = visible_text((out / "results.html").read_text(encoding="utf-8"))
    assert "final_theta3 over m4 × l4 (heat map)" in page

    assert main(["sweep", "export", str(out), "--map", "stable"]) == 0
    assert _summary_metric(out) == {"stable"}
    capsys.readouterr()
    before = (out / "summary.csv").read_bytes()
    assert main(["sweep", "export", str(out), "--map", "nope"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0] == ("wheeliekit: error: --map 'nope' is not a metric of study 'held'; "
                                            "expected one of stable, max_abs_theta3, final_theta3")
    assert (out / "summary.csv").read_bytes() == before  # nothing written

    # [report] is not part of the study's identity: the folder resumes, and its exports follow it
    spec_file.write_text(STABLE_STUDY.replace('[[axes]]', '[report]\nmap = "max_abs_theta3"\n[[axes]]', 1))
    spec = load_spec(spec_file)
    assert spec.report.map == "max_abs_theta3" and spec.spec_hash == load_spec(tmp_path / "held.toml").spec_hash
    summary = run_study(spec, out, workers=1, resume=True)
    assert summary.computed == 0 and summary.done == 4
    export_study(out)
    assert _summary_metric(out) == {"max_abs_theta3"}


def test_the_map_falls_back_to_the_first_metric_when_none_varies():
    spec = StudySpec.model_validate({"name": "s", "plant": "balance", "modes": ["joystick"],
                                     "metrics": ["stable", "reason", "max_abs_theta3"],
                                     "axes": [{"name": "m4", "values": [60.0, 80.0]}]})
    frame = pd.DataFrame({"m4": [60.0, 80.0], "stable": [True, True], "reason": ["ok", "fell"],
                          "max_abs_theta3": [0.1, 0.1]})
    assert map_metric(frame, spec) == "stable"  # text (reason) never counts as varying
    assert map_metric(frame.assign(max_abs_theta3=[0.1, 0.2]), spec) == "max_abs_theta3"
    assert map_metric(frame, spec, "reason") == "reason"


def test_an_unknown_report_map_is_refused_by_the_spec(tmp_path):
    with pytest.raises(ValidationError, match="report.map: 'nope' is not a metric this study records; "
                                              "expected one of stable, max_abs_theta3, final_theta3"):
        StudySpec.model_validate({"name": "s", "plant": "balance", "modes": ["joystick"],
                                  "metrics": ["stable", "max_abs_theta3", "final_theta3"],
                                  "axes": [{"name": "m4", "values": [60.0]}], "report": {"map": "nope"}})
    path = tmp_path / "bad.toml"
    path.write_text(STABLE_STUDY + '[report]\nmap = "J_rise"\n')
    with pytest.raises(ConfigError, match=r"bad\.toml: report\.map: 'J_rise' is not a metric"):
        load_spec(path)


@pytest.mark.parametrize("study, expected", [
    ({"plant": "balance", "modes": ["joystick"], "axes": [{"name": "m4", "values": [60.0]},
                                                         {"name": "theta3_0", "values": [0.1]}],
      "base": {"l4": 0.35}},
     {"m4": "kg", "theta3_0": "rad", "l4": "m"}),
    ({"plant": "wheelie", "task": "liftoff-torque", "controllers": ["paper"],
      "axes": [{"name": "user.mass", "values": [60.0]}],
      "sampling": {"method": "lhs", "n": 2, "ranges": {"user.offset": [0.0, 0.1]}}},
     {"user.mass": "kg", "user.offset": "m"}),
    ({"plant": "balance", "modes": ["joystick"], "axes": [{"name": "l4", "values": [0.3]}],
      "limit": {"name": "m4", "low": 60.0, "high": 200.0, "tol": 1.0}},
     {"l4": "m", "limit": "kg"}),
])
def test_swept_parameters_carry_their_units_from_the_parameter_dictionary(study, expected):
    spec = StudySpec.model_validate({"name": "s", **study})
    columns = column_dictionary(pd.DataFrame(columns=list(expected)), spec)
    assert {name: columns[name][0] for name in expected} == expected
    assert all("as the" not in unit for unit, _ in columns.values())
    if "m4" in expected:
        assert columns["m4"][1] == "swept parameter m4: user"
    if "l4" in expected and "base" in study:
        assert columns["l4"][1] == "fixed parameter l4: prototype to user centre of mass"


def test_every_controller_a_task_accepts_is_explained():
    for task in TASKS:
        assert set(task.meanings) == set(task.controllers), (task.plant, task.name)
        assert all(len(meaning) > 20 for meaning in task.meanings.values()), (task.plant, task.name)
    spec = StudySpec.model_validate({"name": "s", "plant": "wheelie", "controllers": ["tuned", "paper"],
                                     "axes": [{"name": "user.mass", "values": [60.0]}]})
    assert list(controller_meanings(spec, only_listed=True)) == ["paper", "tuned"]  # the task's order
    assert "once, for the nominal user" in controller_meanings(spec)["tuned"]


def test_studies_show_appends_the_controllers_as_comments_and_stays_toml(capsys):
    assert main(["studies", "--show", "wheelie_gains"]) == 0
    out = capsys.readouterr().out
    assert tomllib.loads(out)["study"]["controllers"] == ["paper", "tuned"]
    comments = [line for line in out.splitlines() if line.startswith("#   ")]
    assert [line.split()[1] for line in comments] == ["paper", "tuned", "lqr", "robust"]
    assert any("tuned" in line and "nominal user" in line for line in comments)
    assert main(["studies", "--show", "quick"]) == 0
    assert "#   scheduled  LQR gains designed on a user-mass grid" in capsys.readouterr().out


def test_the_results_page_explains_the_studys_controllers(tmp_path):
    spec_file = tmp_path / "held.toml"
    spec_file.write_text(STABLE_STUDY.replace('values = [70.0, 90.0]', 'values = [80.0]')
                         .replace('controllers = ["lqr"]', 'controllers = ["pi", "lqr"]'))
    out = tmp_path / "out"
    run_study(load_spec(spec_file), out, workers=1)
    export_study(out)
    page = visible_text((out / "results.html").read_text(encoding="utf-8"))
    assert "Controllers" in page and "PI state feedback placing" in page and "LQR with integral action" in page
    assert "sliding-mode control" not in page  # smc: not a controller of this study
