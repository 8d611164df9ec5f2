"""Static stability (tipping angles of the occupied chair on a tilted platform, ISO 7176-1 style)."""

import json
import math

import numpy as np
import pytest

from wheeliekit.cli import main
from wheeliekit.errors import ParameterError
from wheeliekit.models.stability import (STABILITY_COLUMNS, StaticStability, stability_along_offsets,
                                         static_stability)
from wheeliekit.models.trunk import compose_trunk
from wheeliekit.params.anthropometry import seated_user


def _by_hand(params):
    """The occupied chair's centre of mass from its pieces, relative to the rear contact (m, kg).

    User and frame are given relative to the hip; the rear axle is at (shoulder x − offset) and
    hip_height − R below the hip; the ground is hip_height below it; both rear wheels at the axle."""
    user = seated_user(params.user.stature, params.user.body_mass)
    chair = params.chair
    contact = np.array([user.shoulder[0] - params.user.offset, -chair.hip_height])
    pieces = [(user.mass, np.array(user.com)),
              (chair.frame_mass, np.array([chair.frame_com_x, chair.frame_com_y])),
              (2 * chair.wheel_mass, contact + np.array([0.0, chair.wheel_radius]))]
    mass = sum(m for m, _ in pieces)
    com = sum(m * (r - contact) for m, r in pieces) / mass
    return com, mass


@pytest.mark.parametrize("changes", [{}, {"user.offset": 0.08, "user.stature": 1.62, "user.mass": 58.0},
                                     {"user.offset": -0.04, "chair.wheelbase": 0.55, "chair.wheel_mass": 4.0}])
def test_angles_are_the_closed_form_of_the_composed_centre_of_mass(nominal, changes):
    params = nominal.replace(**changes) if changes else nominal
    s = static_stability(params)
    (x, y), mass = _by_hand(params)
    L = params.chair.wheelbase
    assert (s.com_x, s.com_y, s.mass) == (pytest.approx(x, abs=1e-12), pytest.approx(y, abs=1e-12),
                                          pytest.approx(mass, rel=1e-12))
    assert s.rear_tip_rad == pytest.approx(math.atan(x / y), abs=1e-12)
    assert s.forward_tip_rad == pytest.approx(math.atan((L - x) / y), abs=1e-12)
    assert s.rear_tip_deg == pytest.approx(math.atan(x / y) * 180 / math.pi, abs=1e-10)
    assert s.forward_tip_deg == pytest.approx(math.atan((L - x) / y) * 180 / math.pi, abs=1e-10)


def test_the_reading_of_the_wheel_mass_does_not_change_the_physical_chair(nominal):
    """Both rear wheels count, whatever reading.wheel_mass_count gives the dynamic model."""
    one = static_stability(nominal.replace(**{"reading.wheel_mass_count": 1}))
    assert one == static_stability(nominal)
    assert one.mass == pytest.approx(75.0 + 12.7 + 2 * 2.54)


def test_default_user_numbers(nominal):
    """The numbers the README prints for the default user (to their printed digits)."""
    s = static_stability(nominal)
    assert (round(s.rear_tip_deg, 1), round(s.forward_tip_deg, 1)) == (8.9, 40.3)
    assert (round(s.com_x, 3), round(s.com_y, 3)) == (0.101, 0.647)


def test_axle_further_back_is_more_stable_rearward_and_less_forward(nominal):
    """axle x = shoulder x − offset: a larger offset puts the axle further behind the user."""
    frame = stability_along_offsets(nominal, np.linspace(-0.1, 0.2, 7))
    assert list(frame.columns) == list(STABILITY_COLUMNS)
    assert np.all(np.diff(frame["rear_tip_deg"]) > 0) and np.all(np.diff(frame["forward_tip_deg"]) < 0)
    assert np.allclose(np.diff(frame["com_x"]), 0.05 * (75.0 + 12.7) / frame["mass"].iloc[0])
    assert np.ptp(frame["com_y"]) == 0.0
    row = frame.iloc[3]  # offset 0.05
    assert row["offset"] == pytest.approx(0.05)
    assert row["rear_tip_deg"] == static_stability(nominal.replace(**{"user.offset": 0.05})).rear_tip_deg


def test_leaning_the_trunk_forward_moves_the_centre_of_mass_as_the_trunk_model_says(nominal):
    """ψ > 0 is forward in the trunk model: the HAT's centre of mass swings about the hip."""
    trunk = compose_trunk(nominal)
    upright = static_stability(nominal)
    for psi in (-0.3, 0.3, 1.0):
        leaned = static_stability(nominal, psi)
        shift = trunk.mh * trunk.ch * np.array([np.sin(psi), np.cos(psi) - 1.0]) / upright.mass
        assert leaned.com_x - upright.com_x == pytest.approx(shift[0], abs=1e-12)
        assert leaned.com_y - upright.com_y == pytest.approx(shift[1], abs=1e-12)
        assert leaned.trunk_lean == psi and leaned.mass == pytest.approx(upright.mass, rel=1e-12)
    forward, back = static_stability(nominal, 0.3), static_stability(nominal, -0.3)
    assert back.rear_tip_deg < upright.rear_tip_deg < forward.rear_tip_deg
    assert back.forward_tip_deg > upright.forward_tip_deg > forward.forward_tip_deg


@pytest.mark.parametrize("psi", [float("nan"), float("inf"), 1.21, -1.3])
def test_trunk_lean_out_of_range_is_refused(nominal, psi):
    with pytest.raises(ParameterError, match="trunk_lean"):
        static_stability(nominal, psi)


def _rotate(points, angle):
    """Points (rows x, y) turned counter-clockwise by ``angle`` [rad]: the chair's front rising."""
    c, s = math.cos(angle), math.sin(angle)
    return points @ np.array([[c, s], [-s, c]])


@pytest.mark.parametrize("offset, psi", [(0.0, 0.0), (0.1, 0.0), (-0.05, -0.3), (0.0, 0.3)])
def test_on_the_tipping_slope_the_centre_of_mass_is_above_the_contact(nominal, offset, psi):
    """Tilt the chair with the platform by the computed angle and look where the centre of mass is:
    exactly above the contact it tips about, ahead of it on a gentler slope, beyond it on a steeper."""
    params = nominal.replace(**{"user.offset": offset})
    s = static_stability(params, psi)
    L = params.chair.wheelbase
    rear, caster, com = np.array([0.0, 0.0]), np.array([L, 0.0]), np.array([s.com_x, s.com_y])
    points = np.vstack([rear, caster, com])
    # Facing up-slope: the platform lifts the front by the rearward angle.
    for angle, side in ((s.rear_tip_rad, 0.0), (s.rear_tip_rad - 1e-3, 1.0), (s.rear_tip_rad + 1e-3, -1.0)):
        r, c, g = _rotate(points, angle)
        assert c[1] > r[1] and np.sign(round(g[0] - r[0], 12)) == side
    # Facing down-slope: the platform lifts the rear by the forward angle.
    for angle, side in ((s.forward_tip_rad, 0.0), (s.forward_tip_rad - 1e-3, -1.0),
                        (s.forward_tip_rad + 1e-3, 1.0)):
        r, c, g = _rotate(points, -angle)
        assert r[1] > c[1] and np.sign(round(g[0] - c[0], 12)) == side


def test_result_as_dict_and_frame(nominal):
    s = static_stability(nominal)
    assert isinstance(s, StaticStability)
    d = s.to_dict()
    assert set(d) == set(STABILITY_COLUMNS) and d["rear_tip_deg"] == s.rear_tip_deg
    frame = s.to_frame()
    assert list(frame.columns) == list(STABILITY_COLUMNS) and len(frame) == 1
    with pytest.raises(AttributeError):
        s.com_x = 0.0  # frozen


def run(capsys, *args):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_json_equals_the_python_api(nominal, capsys):
    code, out, err = run(capsys, "stability", "--json", "--trunk-lean", "0.3", "--offset", "0.02")
    payload = json.loads(out)
    ours = static_stability(nominal.replace(**{"user.offset": 0.02}), 0.3)
    assert code == 0 and err == ""
    for key in ("rear_tip_deg", "forward_tip_deg", "com_x", "com_y", "mass", "trunk_lean"):
        assert payload[key] == getattr(ours, key), key
    assert "rows" not in payload


def test_cli_offsets_give_one_row_each(nominal, capsys):
    code, out, _ = run(capsys, "stability", "--json", "--offsets", "-0.05:0.15:5")
    rows = json.loads(out)["rows"]
    frame = stability_along_offsets(nominal, [-0.05, 0.0, 0.05, 0.1, 0.15])
    assert code == 0 and [r["offset"] for r in rows] == pytest.approx(frame["offset"].tolist())
    assert [r["rear_tip_deg"] for r in rows] == frame["rear_tip_deg"].tolist()
    code, out, _ = run(capsys, "stability", "--offsets", "0:0.1:3")
    assert code == 0 and "rear_tip_deg [°]" in out and "offset [m]" in out and "12.9" in out


@pytest.mark.parametrize("args, message", [
    (["--trunk-lean", "nan"], "--trunk-lean = nan"),
    (["--trunk-lean", "1.25"], "--trunk-lean = 1.25 is not allowed"),
    (["--trunk-lean", "-2"], "--trunk-lean = -2.0 is not allowed"),
    (["--preset", "nosuch"], "unknown preset 'nosuch'"),
    (["--offsets", "0:0.5:3"], "--offsets '0:0.5:3'"),
    (["--offset", "0.4"], "user.offset = 0.4"),
    (["--mass", "nan"], "--mass = nan"),
])
def test_cli_bad_input_exits_2_with_one_line(tmp_path, monkeypatch, capsys, args, message):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "stability", "--json", *args)
    assert code == 2 and out == "" and message in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []
