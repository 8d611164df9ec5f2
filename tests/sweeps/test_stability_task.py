"""The sweep task wheelie/stability: a 3-point study of the static tipping angles."""

import pytest

from wheeliekit.errors import ConfigError
from wheeliekit.models.stability import static_stability
from wheeliekit.params import preset
from wheeliekit.sweeps import load_spec, run_study
from wheeliekit.sweeps.registry import task_names
from wheeliekit.sweeps.results import column_dictionary, results_frame

STUDY = """
[study]
name = "stability-offsets"
plant = "wheelie"
task = "stability"
controllers = ["paper"]
[base]
trunk_lean = {lean}
[[axes]]
name = "user.offset"
values = [-0.05, 0.0, 0.05]
"""


def test_stability_study_of_three_offsets(tmp_path):
    (tmp_path / "s.toml").write_text(STUDY.format(lean=0.3))
    spec = load_spec(tmp_path / "s.toml")
    summary = run_study(spec, tmp_path / "out", workers=1)
    frame, _ = results_frame(tmp_path / "out")
    assert "stability" in task_names("wheelie") and summary.computed == 3
    assert list(frame["status"]) == ["done"] * 3
    frame = frame.sort_values("user.offset")
    for _, row in frame.iterrows():
        ours = static_stability(preset().replace(**{"user.offset": row["user.offset"]}), 0.3)
        for name in ("rear_tip_deg", "forward_tip_deg", "com_x", "com_y"):
            assert row[name] == pytest.approx(getattr(ours, name), rel=1e-12), name
    assert frame["rear_tip_deg"].is_monotonic_increasing
    columns = column_dictionary(frame, spec)
    assert columns["rear_tip_deg"][0] == "°" and columns["com_y"][0] == "m"


def test_a_trunk_lean_the_model_refuses_is_refused_before_the_run(tmp_path):
    (tmp_path / "s.toml").write_text(STUDY.format(lean=1.5))
    with pytest.raises(ConfigError, match="trunk_lean = 1.5 is not allowed"):
        load_spec(tmp_path / "s.toml")
