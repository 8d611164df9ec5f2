"""Rolling down a slope into a block (robustness.downhill_block): each of the published study's four
outcomes happens, and each verdict holds on the run's own samples (the states that define it)."""

import math

import numpy as np
import pytest

from wheeliekit.errors import ConfigError
from wheeliekit.models import compose
from wheeliekit.models.contact_chair import CONTACTS, ContactChair
from wheeliekit.params import preset
from wheeliekit.robustness.downhill_block import OUTCOMES, block_grid, block_run, block_score, outcome_counts

# (offset [m], slope [°], speed [m/s], block [m]) → outcome, from a coarse grid of the nominal user
CASES = {
    "stopped": (-0.05, 0.0, 0.5, 0.04),
    "rolled over": (-0.05, 0.0, 0.5, 0.01),
    "backward tip": (-0.05, 0.0, 5.5, 0.01),
    "forward tip": (0.10, 0.0, 5.5, 0.04),
}


@pytest.fixture(scope="module")
def runs():
    out = {}
    for outcome, (offset, slope, speed, h) in CASES.items():
        params = preset().replace(**{"user.offset": offset})
        out[outcome] = (params, block_run(params, slope, speed, h, series=True))
    return out


@pytest.mark.parametrize("outcome", OUTCOMES)
def test_each_outcome_happens(runs, outcome):
    assert runs[outcome][1]["outcome"] == outcome, runs[outcome][1]["reason"]


def test_a_forward_tip_has_the_rear_wheels_up_and_the_centre_of_mass_past_the_casters(runs):
    params, row = runs["forward tip"]
    last = row["_series"].iloc[-1]
    assert "rear" not in last["active"]
    body = compose(params)
    assert last["phi"] - body.phi0 == pytest.approx(row["tip_pitch"], abs=1e-6)
    # the whole chair's centre of mass above the caster axle in the gravity frame (level ground here)
    mass = body.Mc + body.Mr
    x_com = (body.Mr * last["x_r"] + body.Mc * (last["x_r"] + body.l * math.sin(last["phi"]))) / mass
    assert x_com == pytest.approx(last["caster_x"], abs=1e-6)


def test_a_backward_tip_is_the_fall_with_the_casters_up(runs):
    _, row = runs["backward tip"]
    last = row["_series"].iloc[-1]
    assert last["phi"] == pytest.approx(-0.6, abs=1e-6) and last["active"] in ("rear", "")


def test_stopped_is_at_rest_before_the_edge_and_rolled_over_is_past_it(runs):
    params, stopped = runs["stopped"]
    f = stopped["_series"]
    # at rest or rolling back (a rear wheels' landing may reverse the chair at once), on the rear wheels
    assert f["dx_r"].iloc[-1] <= 1e-6 and "rear" in f["active"].iloc[-1] and math.isnan(stopped["casters_over_s"])
    assert (f["caster_x"] < compose(params).wheelbase + 0.1).all()
    _, over = runs["rolled over"]
    g = over["_series"]
    r_c = params.chair.caster_radius
    reach = math.sqrt(r_c ** 2 - (r_c - 0.01) ** 2)
    edge = compose(params).wheelbase + reach + 0.005
    assert g["caster_x"].iloc[-1] > edge and over["casters_over_s"] < over["t_outcome"]
    assert (g["phi"] > -0.6).all() and over["final_speed"] > 0


# the caster lands in the corner of the ground and the edge, and later the rear wheels and the casters
# land together: cases where contacts touch at a gap of 0 when a stretch starts
CORNERS = [(0.05, 0.0, 2.0, 0.04), (0.10, 15.0, 0.5, 0.01)]


@pytest.mark.parametrize("case", [*CASES.values(), *CORNERS])
def test_the_casters_never_go_through_the_block_nor_the_wheels_through_the_ground(runs, case):
    offset, slope, speed, h = case
    found = [v for k, v in runs.items() if CASES[k] == case]
    if found:
        params, row = found[0]
    else:
        params = preset().replace(**{"user.offset": offset})
        row = block_run(params, slope, speed, h, series=True)
    f = row["_series"]
    body, r_c = compose(params), params.chair.caster_radius
    edge = body.wheelbase + math.sqrt(r_c ** 2 - (r_c - h) ** 2) + 0.005
    chair = ContactChair(body.to_vector(), [body.phi0, body.wheelbase, r_c, edge, h])
    states = f[["x_r", "y_r", "phi", "theta", "dx_r", "dy_r", "dphi", "dtheta"]].to_numpy()
    for y in states[:: max(1, len(states) // 200)]:
        s = chair.evaluate(y)
        assert s.gaps[CONTACTS.index("rear")] > -1e-6
        if s.points[2][0] < edge:
            assert s.gaps[CONTACTS.index("caster_edge")] > -1e-6 and s.gaps[CONTACTS.index("caster_ground")] > -1e-6
        else:
            assert s.gaps[CONTACTS.index("caster_top")] > -1e-6


def test_energy_only_falls_at_the_impacts(runs):
    _, row = runs["rolled over"]
    f = row["_series"]
    energy = f["energy"].to_numpy()
    assert np.all(np.diff(energy) <= 1e-6 * abs(energy[0]))


def test_a_grid_counts_its_outcomes():
    frame = block_grid(preset(), [0.0], [0.5], [0.01, 0.04])
    assert list(frame["outcome"]) == ["rolled over", "stopped"]
    assert outcome_counts(frame) == {"forward tip": 0, "backward tip": 0, "rolled over": 1, "stopped": 1,
                                     "undecided": 0}


@pytest.mark.parametrize("slope, speed, h", [(25.0, 1.0, 0.02), (5.0, 0.0, 0.02), (5.0, 1.0, 0.2), (5.0, 1.0, 0.0)])
def test_bad_inputs_are_refused_in_one_line(slope, speed, h):
    with pytest.raises(ConfigError) as err:
        block_run(preset(), slope, speed, h)
    assert "\n" not in str(err.value)


def test_a_hop_of_the_rear_wheels_counts_from_a_tyres_deflection_on():
    slow = block_run(preset(), 0.0, 0.5, 0.01)  # the plastic impacts rock the rear wheels by about 1 mm
    threshold = block_run(preset(), 0.0, 1.5, 0.02)  # a door threshold at a brisk push: they hop
    print(f"rear rise: expected < 5 mm and ≥ 5 mm, ours {slow['peak_rear_lift'] * 1e3:.2f} mm, "
          f"{threshold['peak_rear_lift'] * 1e3:.1f} mm")
    assert slow["outcome"] == threshold["outcome"] == "rolled over"
    assert slow["peak_rear_lift"] < 0.005 <= threshold["peak_rear_lift"]
    assert block_score(slow) == (3, "forward") and block_score(threshold) == (2, "forward")
    assert block_score({"outcome": "backward tip", "rear_lifted": False}) == (0, "rear")
