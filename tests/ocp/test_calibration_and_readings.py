import pytest

from conftest import report
from wheeliekit.ocp.calibration import calibrate_jc_scale
from wheeliekit.ocp.readings import reading_table
from wheeliekit.params.presets import CALIBRATED_JC_SCALE


def test_preset_holds_the_value_calibration_computes():
    cal = calibrate_jc_scale()
    report("jc_scale (preset vs recomputed)", CALIBRATED_JC_SCALE, cal.jc_scale, "±5e-4")
    assert cal.jc_scale == pytest.approx(CALIBRATED_JC_SCALE, abs=5e-4)
    assert cal.J == pytest.approx(964.3, abs=0.05)


def test_reading_table_brackets_the_paper():
    table = reading_table().set_index("reading")
    print(table.drop(columns="meaning").to_string())
    assert (table["status"] == "Solve_Succeeded").all()
    literal = table.loc["table1-literal"]
    report("J literal reconstruction", 964.3, literal.J, "reported, not asserted close")
    assert literal.J < 964.3  # the uncalibrated posture inertia under-predicts the effort
    assert table.loc["one-wheel", "J"] < literal.J < table.loc["both-wheels", "J"]
    assert table.loc["table1-literal", "tau_liftoff"] == pytest.approx(45.1, rel=0.01)
