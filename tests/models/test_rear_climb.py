"""The rear wheels' climb of a curb edge (models.rear_climb, sim.rear_climb) checked by physics:
energy kept with no torque, the casters' force at rest equal to phase 1's, the edge impact equal to the
textbook disc's, and the verdict's monotony in the curb's height and the speed."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from wheeliekit.models import compose
from wheeliekit.models.curb_climb import rear_climb_torque_of
from wheeliekit.models.rear_climb import edge_impact, rolling_dynamics, rolling_energy
from wheeliekit.models.wheelie import front_normal_force
from wheeliekit.params.presets import preset
from wheeliekit.sim.rear_climb import climb_vector, rear_climb, top_pitch

PARAMS = preset("agile2009-nominal")
BODY = compose(PARAMS)
R_C = PARAMS.chair.caster_radius


def test_energy_is_kept_on_the_edge_with_no_torque():
    h = 0.06
    p = climb_vector(BODY, R_C, h)
    f, energy = rolling_dynamics("climb"), rolling_energy("climb")
    beta0 = math.asin((BODY.R - h) / BODY.R)
    alpha0 = top_pitch(BODY, R_C, BODY.R, h)
    dq0 = np.asarray(edge_impact()(beta0, alpha0, 1.5, p)[0]).ravel()

    def rhs(t, x):
        return np.concatenate([x[2:], np.asarray(f(x[:2], x[2:], 0.0, p)[0]).ravel()])

    sol = solve_ivp(rhs, (0, 0.3), np.concatenate([[beta0, alpha0], dq0]), method="DOP853", rtol=1e-11, atol=1e-12)
    totals = [float(sum(energy(x[:2], x[2:], p)[:2])) for x in sol.y.T]
    heights = [float(energy(x[:2], x[2:], p)[2]) for x in sol.y.T]
    assert sol.y[0, -1] > beta0 + 0.2  # it moved along the edge
    assert np.ptp(totals) < 1e-7 * abs(totals[0]), np.ptp(totals)
    assert max(abs(np.array(heights))) < 1e-8  # the casters stay on the top (the constraint holds)


@pytest.mark.parametrize("tau", [0.0, 25.0])
def test_casters_force_at_rest_on_the_level_is_phase_one(tau):
    p = climb_vector(BODY, R_C, 0.0)  # a zero curb: the top is the ground, the frame level
    ours = float(rolling_dynamics("approach")([0.0, 0.0], [0.0, 0.0], tau, p)[1])
    phase1 = float(front_normal_force()([0.0, 0.0], tau, BODY.to_vector(), [0.0, 0.0], BODY.phi0, BODY.wheelbase))
    assert ours == pytest.approx(phase1, rel=1e-9)


def test_edge_impact_of_a_lone_wheel_is_the_textbook_disc():
    """A wheel of mass m and inertia I about its axle, rolling at ω into a step h, keeps its angular
    momentum about the edge: ω⁺/ω⁻ = (I + m·R·(R − h)) / (I + m·R²). The upper body is made massless."""
    h, m, I = 0.05, 4.0, 0.12
    values = {**BODY.to_dict(), "Mc": 0.0, "Jc": 1e-12, "Mr": m, "JR": I, "caster_term": 0.0,
              "caster_radius": R_C, "curb_height": h}
    from wheeliekit.models.rear_climb import CLIMB_PARAMS
    p = [float(values[k]) for k in CLIMB_PARAMS]
    beta0 = math.asin((BODY.R - h) / BODY.R)
    alpha = top_pitch(BODY, R_C, BODY.R, h)
    v = 1.0
    dq = np.asarray(edge_impact()(beta0, alpha, v, p)[0]).ravel()
    R = BODY.R
    expected = (I + m * R * (R - h)) / (I + m * R * R)
    assert dq[0] / (v / R) == pytest.approx(expected, rel=1e-9)


def test_the_climb_verdict_is_monotone_and_needs_momentum():
    """From rest 0.3 m short of a 10 cm curb a 60 N·m motor stalls on the edge (its quasi-static
    climb torque is about 206 N·m); a faster start, or a lower curb, gets over."""
    assert rear_climb_torque_of(BODY, 0.10) == pytest.approx(206, abs=1)
    slow = rear_climb(BODY, R_C, 0.10, -0.3, 0.0, 60.0)
    assert not slow.mounted and slow.reason == "stall"
    assert slow.min_caster_force >= -1e-6  # the drive never lifts the casters off the top
    assert rear_climb(BODY, R_C, 0.10, -0.3, 1.0, 100.0).mounted
    assert rear_climb(BODY, R_C, 0.02, -0.3, 0.0, 60.0).mounted
    verdicts = [rear_climb(BODY, R_C, h, -0.3, 0.5, 60.0).mounted for h in (0.02, 0.04, 0.06, 0.08, 0.10)]
    assert verdicts == sorted(verdicts, reverse=True)  # once it fails it fails higher up
    assert not rear_climb(BODY, R_C, 0.07, -0.3, 0.5, 60.0).mounted
    with_hands = rear_climb(BODY, R_C, 0.07, -0.3, 0.5, 60.0, push_torque=80.0)  # the user pushes the rims
    assert with_hands.mounted
    assert 60.0 < with_hands.peak_torque < 140.0  # the casters' force, not the hands, caps the drive
