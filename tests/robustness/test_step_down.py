"""Driving off a step down (robustness.step_down): a 1 mm step is flat ground, the nominal user's 5 and
10 cm steps at 1 m/s, a forward and a backward tip, each verdict checked on the run's own samples, and
bad input refused in one line."""

import math

import numpy as np
import pytest

from wheeliekit.errors import ConfigError
from wheeliekit.models import compose
from wheeliekit.params import preset
from wheeliekit.robustness.step_down import STEP_COLUMNS, step_run


def _at(offset):
    return preset().replace(**{"user.offset": offset})


@pytest.fixture(scope="module")
def runs():
    cases = {"flat": (0.0, 0.001, 1.0, 0.0), "nominal 5 cm": (0.0, 0.05, 1.0, 0.0),
             "forward tip": (0.10, 0.29, 2.0, 15.0), "backward tip": (-0.05, 0.10, 1.0, 0.0)}
    return {k: (_at(o), step_run(_at(o), d, v, s, series=True)) for k, (o, d, v, s) in cases.items()}


def test_a_row_has_the_columns(runs):
    row = runs["flat"][1]
    assert [k for k in row if k != "_series"] == list(STEP_COLUMNS)


def test_a_one_millimetre_step_is_flat_ground(runs):
    _, row = runs["flat"]
    print(f"1 mm: expected score 3, ours {row['score']} ({row['reason']})")
    assert row["score"] == 3 and row["peak_lift"] < 0.002 and row["peak_forward_pitch"] < 0.01
    assert row["final_speed"] == pytest.approx(1.0, abs=0.02)  # coasting on level ground: the speed kept


def test_the_nominal_user_off_5_cm_at_1_m_s_lands_with_a_transient_caster_lift(runs):
    params, row = runs["nominal 5 cm"]
    f = row["_series"]
    print(f"nominal, 5 cm, 1 m/s: expected 2 (transient), ours {row['score']} ({row['reason']})")
    assert row["score"] == 2 and row["verdict"] == "transient"
    assert f["active"].iloc[-1] == "rear_lower+caster_lower" and row["pitch_margin"] > 0
    energy = f["energy"].to_numpy()  # coasting: energy only falls, at the impacts
    assert np.all(np.diff(energy) <= 1e-4)


def test_a_forward_tip_has_the_centre_of_mass_above_the_caster_axle(runs):
    params, row = runs["forward tip"]
    last = row["_series"].iloc[-1]
    body = compose(params)
    print(f"+0.10 m, 29 cm at 2 m/s, 15° down: expected tipped forward, ours {row['verdict']} ({row['reason']})")
    assert row["score"] == 0 and row["verdict"] == "tipped forward"
    assert last["phi"] - body.phi0 == pytest.approx(row["tip_pitch"], abs=1e-6)
    # the whole chair's centre of mass above the caster axle in the gravity frame ("up" is (sin α, cos α))
    mass, alpha = body.Mc + body.Mr, -math.radians(15.0)
    com = np.array([body.Mr * last["x_r"] + body.Mc * (last["x_r"] + body.l * math.sin(last["phi"])),
                    body.Mr * last["y_r"] + body.Mc * (last["y_r"] + body.l * math.cos(last["phi"]))]) / mass
    d = com - np.array([last["caster_x"], last["caster_y"]])
    assert d[0] * math.cos(alpha) - d[1] * math.sin(alpha) == pytest.approx(0.0, abs=1e-6)


def test_a_backward_tip_is_the_fall_pitch_with_the_casters_up(runs):
    _, row = runs["backward tip"]
    last = row["_series"].iloc[-1]
    print(f"−0.05 m, 10 cm at 1 m/s: expected tipped back, ours {row['verdict']} ({row['reason']})")
    assert row["score"] == 0 and last["phi"] == pytest.approx(-0.6, abs=1e-6) and "caster" not in last["active"]


@pytest.mark.parametrize("depth, speed", [(0.0, 1.0), (-0.05, 1.0), (0.35, 1.0), (0.05, 0.0), (0.05, -1.0)])
def test_bad_inputs_are_refused_in_one_line(depth, speed):
    with pytest.raises(ConfigError) as err:
        step_run(preset(), depth, speed)
    assert "\n" not in str(err.value)
