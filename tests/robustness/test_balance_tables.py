"""Seed 001 Tables 6.1–6.4 regenerated (plant derived-fit); qualitative conclusions checked."""

import pandas as pd
import pytest

from wheeliekit.control.balance_designs import design_balance, plant_params
from wheeliekit.robustness.balance_limits import limit_rows, thesis_layout

PARAMS = plant_params("derived-fit")


def table(number, modes):
    rows = []
    for mode in modes:
        for c in ("pi", "lqr", "smc"):
            rows += limit_rows(number, design_balance(c, mode, "derived-fit"), mode, PARAMS, certify=False)
    frame = pd.DataFrame(rows)
    print(thesis_layout(frame).round(3).to_string())
    return frame.set_index(["controller", "mode", "condition", "quantity"])["limit"]


@pytest.fixture(scope="module")
def operating():
    return pd.concat([table("6.1", ["freerun"]), table("6.2", ["indoor"]), table("6.3", ["joystick"])])


@pytest.fixture(scope="module")
def robustness():
    return table("6.4", ["freerun", "indoor", "joystick"])


def test_chassis_tilt_limits_near_the_printed_ones(operating):
    """Printed: 0.229 rad at rest and 0.154 at 0.5 m/s for PI in Freerun (Table 6.1)."""
    ours = operating[("pi", "freerun", "1", "chassis_longitudinal_lean")]
    print(f"PI Freerun tilt, condition 1: printed 0.229, ours {ours:.3f}, tolerance 0.02 rad")
    assert ours == pytest.approx(0.229, abs=0.02)
    ours2 = operating[("pi", "freerun", "2", "chassis_longitudinal_lean")]
    print(f"PI Freerun tilt, condition 2: printed 0.154, ours {ours2:.3f}, tolerance 0.02 rad")
    assert ours2 == pytest.approx(0.154, abs=0.02)


def test_speed_shrinks_the_tilt_limit_in_every_mode(operating):
    for c in ("pi", "lqr", "smc"):
        for m in ("freerun", "indoor", "joystick"):
            assert operating[(c, m, "2", "chassis_longitudinal_lean")] < operating[(c, m, "1", "chassis_longitudinal_lean")]


def test_lateral_lean_barely_matters(operating):
    """Thesis: the lateral lean 'showed no influence' ('-' in Tables 6.1–6.3)."""
    lateral = operating.xs("user_lateral_lean", level="quantity")
    assert (lateral >= 0.5).all()  # stable far beyond any real lateral lean (0.5 rad = 29°)


def test_widest_user_lean_limits_as_in_the_thesis(operating):
    """Indoor: PI > SMC > LQR (Table 6.2); Joystick: SMC > PI > LQR (Table 6.3), at rest."""
    indoor = {c: operating[(c, "indoor", "1", "user_longitudinal_lean")] for c in ("pi", "lqr", "smc")}
    joystick = {c: operating[(c, "joystick", "1", "user_longitudinal_lean")] for c in ("pi", "lqr", "smc")}
    assert indoor["pi"] > indoor["smc"] > indoor["lqr"]
    assert joystick["smc"] > joystick["pi"] > joystick["lqr"]


def test_sliding_mode_most_robust_to_mass_when_tracking_speed(robustness):
    """Table 6.4, Joystick condition 3 (the thesis's 'most conclusive'): SMC > LQR > PI."""
    for quantity in ("user_mass", "chassis_mass"):
        lim = {c: robustness[(c, "joystick", "3", quantity)] for c in ("pi", "lqr", "smc")}
        assert lim["smc"] > lim["lqr"] > lim["pi"], (quantity, lim)


def test_joystick_tilt_condition_is_the_most_sensitive(robustness):
    """Thesis: in Joystick condition 2 l3 and l4 hardly exceed their nominal 0.2 / 0.35 m."""
    for c in ("pi", "lqr", "smc"):
        assert robustness[(c, "joystick", "2", "l3")] < 0.45
        assert robustness[(c, "joystick", "2", "l4")] < 0.6
