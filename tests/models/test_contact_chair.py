"""The chair in free coordinates with unilateral contacts (models.contact_chair) against the phase models
derived on their own: phase 1 (eq 19) and its caster load, phase 2 (eqs 34/38), the forward-tipping phase
3, the casters' touchdown impact; and its energy, conserved with τ = 0 in every set of contacts."""

import math
from dataclasses import replace

import numpy as np
import pytest

from wheeliekit.models import compose
from wheeliekit.models.contact_chair import CONTACTS, ContactChair, four_wheels_state
from wheeliekit.models.forward_tip import forward_tip
from wheeliekit.models.wheelie import caster_impact, front_normal_force, phase1, phase2
from wheeliekit.params import preset

R_C = preset().chair.caster_radius


@pytest.fixture(scope="module")
def body():
    # no rolling resistance, drag or caster inertia: the contact model has none
    return replace(compose(preset()), f_w=0.0, caster_term=0.0, drag_factor=0.0, slope=math.radians(-6.0))


def _chair(body, x_edge=3.0, h=0.03):
    return ContactChair(body.to_vector(), [body.phi0, body.wheelbase, R_C, x_edge, h])


def test_four_wheels_down_is_phase1_and_its_caster_load(body):
    chair, y, tau = _chair(body), four_wheels_state(body, 0.3, 1.2), 20.0
    zdd, lam = chair.solve(y, ("rear", "caster_ground"), tau)
    x1 = [y[3], y[7]]
    assert zdd[3] == pytest.approx(float(phase1()(x1, tau, body.to_vector(), [0, 0])[1]), rel=1e-10)
    N_f = float(front_normal_force()(x1, tau, body.to_vector(), [0, 0], body.phi0, body.wheelbase))
    assert lam[2] == pytest.approx(N_f, rel=1e-10)  # rows: rear normal, rolling, caster normal
    assert np.allclose(zdd[[1, 2]], 0.0, atol=1e-10)


def test_rear_wheels_only_is_phase2(body):
    chair, y, tau = _chair(body), four_wheels_state(body, 0.3, 1.2), 20.0
    y[2], y[6] = body.phi0 - 0.2, -0.5
    zdd, _ = chair.solve(y, ("rear",), tau)
    xdot = np.asarray(phase2()([y[2], y[6], y[3], y[7]], tau, body.to_vector(), [0, 0])).ravel()
    assert zdd[2] == pytest.approx(xdot[1], rel=1e-10) and zdd[3] == pytest.approx(xdot[3], rel=1e-10)


def test_casters_only_is_the_forward_tipping_phase(body):
    chair, tau = _chair(body), -15.0
    s, ds, gamma, dgamma, theta, dtheta = 0.2, 1.1, 0.08, 0.4, 0.5, 3.0
    x3 = [s, ds, gamma, dgamma, theta, dtheta]
    # the same configuration in free coordinates: the caster axle at (L + s, r_c), the frame at φ0 + γ
    pts = _chair(body).evaluate([0, body.R, body.phi0 + gamma, 0, 0, 0, 0, 0]).points
    x_r = body.wheelbase + s - pts[2][0]
    y_r = R_C - (pts[2][1] - body.R)
    # rates: the caster axle moves at (ṡ, 0); the rear axle's velocity by the rigid frame
    eps = 1e-7
    ahead = _chair(body).evaluate([0, body.R, body.phi0 + gamma + eps, 0, 0, 0, 0, 0]).points[2]
    dc = (ahead - pts[2]) / eps * dgamma  # the caster axle's velocity from the pitch alone
    y = np.array([x_r, y_r + body.R - body.R, body.phi0 + gamma, theta, ds - dc[0], -dc[1], dgamma, dtheta])
    y[1] = y_r
    zdd, lam = chair.solve(y, ("caster_ground",), tau)
    xdot = np.asarray(forward_tip()(x3, tau, body.to_vector(), [body.phi0, body.wheelbase, R_C], [0, 0])).ravel()
    assert zdd[2] == pytest.approx(xdot[3], rel=1e-6) and zdd[3] == pytest.approx(xdot[5], rel=1e-6)


def test_casters_landing_from_a_wheelie_is_the_touchdown_impact(body):
    chair, y = _chair(body), four_wheels_state(body, 0.3, 1.0)
    y[6] = 0.7  # the frame pitching forward onto the casters
    after, P = chair.impact(y, ("rear", "caster_ground"))
    expected = np.asarray(caster_impact()([body.phi0, 0.7, y[3], y[7]], body.to_vector(), body.phi0)).ravel()
    assert after[3] == pytest.approx(expected[3], rel=1e-10) and after[2] == pytest.approx(0.0, abs=1e-12)
    assert P[2] > 0.0  # the ground pushes the casters up; P[0], the rear wheels', is < 0 for this chair:
    # held down, as caster_impact holds them, they would be pulled down (the seated user's inertia)
    E = lambda yy: chair.evaluate(yy).energy
    assert E(np.concatenate([y[:4], after])) < E(y)  # a plastic impact loses energy


@pytest.mark.parametrize("active", [("rear", "caster_ground"), ("rear",), ("caster_ground",), ("rear", "caster_edge"),
                                    ("caster_edge",), ()])
def test_energy_is_conserved_with_no_torque_in_every_set_of_contacts(body, active):
    from scipy.integrate import solve_ivp
    h = 0.03
    reach = math.sqrt(R_C ** 2 - (R_C - h) ** 2)
    chair = ContactChair(body.to_vector(), [body.phi0, body.wheelbase, R_C, body.wheelbase + reach, h])
    y0 = four_wheels_state(body, 0.0, 0.8)
    if "caster_edge" in active:  # on the edge: both contacts touch; move on the constraint manifold
        y0[4:] = chair.impact(y0, active)[0]
    elif active == ("rear",):
        y0[6] = -0.6
    elif active == ("caster_ground",):
        y0[6] = 0.5
        y0[4:] = chair.impact(y0, active)[0]
    elif not active:
        y0[5] = 1.0

    def rhs(t, y):
        return np.concatenate([y[4:], chair.solve(y, active)[0]])

    sol = solve_ivp(rhs, (0, 0.15), y0, method="DOP853", rtol=1e-12, atol=1e-13)
    energy = [chair.evaluate(y).energy for y in sol.y.T]
    assert max(energy) - min(energy) <= 1e-9 * abs(energy[0]), (active, max(energy) - min(energy))
    gaps = chair.evaluate(sol.y[:, -1]).gaps
    for name in active:
        assert abs(gaps[CONTACTS.index(name)]) < 1e-9


# --- other terrains: the rear wheels rolling about a point, the step down's corner ---

from wheeliekit.models.contact_chair import Contact, Terrain, step_terrain  # noqa: E402


def test_rolling_on_a_point_below_the_axle_is_rolling_on_the_ground(body):
    y = four_wheels_state(body, 0.4, 1.1)
    terrain = Terrain((Contact("line", "rear", "line", rolling=True),
                       Contact("point", "rear", "point", y[0], 0.0, rolling=True)))
    s = ContactChair(body.to_vector(), [body.phi0, body.wheelbase, R_C], terrain=terrain).evaluate(y)
    # rows: the two normal rows, then the two rolling rows
    assert np.allclose(s.J[0], s.J[1], atol=1e-12) and np.allclose(s.J[2], s.J[3], atol=1e-12)
    assert np.allclose(s.J[2], [1.0, 0.0, 0.0, -body.R], atol=1e-12)
    assert s.gaps == pytest.approx([0.0, 0.0], abs=1e-12)


def test_the_rolling_row_is_the_material_points_tangential_velocity(body):
    # the rear wheels' material point at P = r + R·n moves at ṙ + θ̇·R·(n_y, −n_x); the row is its part along
    # the tangent t = (−n_y, n_x), for any edge position about the axle
    x_S, psi = 0.5, 0.7
    y = np.array([x_S + body.R * math.sin(psi), body.R * math.cos(psi), body.phi0, 0.0, 0.9, -0.3, 0.2, 2.5])
    chair = ContactChair(body.to_vector(), [body.phi0, body.wheelbase, R_C], terrain=step_terrain(x_S, 0.05))
    s = chair.evaluate(y)
    n = np.array([-math.sin(psi), -math.cos(psi)])
    v_P = y[4:6] + y[7] * body.R * np.array([n[1], -n[0]])
    assert s.gaps[0] == pytest.approx(0.0, abs=1e-12)
    assert s.J[len(chair.contacts)] @ y[4:] == pytest.approx(np.array([-n[1], n[0]]) @ v_P, abs=1e-12)


def _on_edge(body, active, depth=0.05, psi=0.25):
    """A chair with its rear wheels ψ about the step's edge (and with caster_lower its casters on the lower
    ground), moving on the contacts' manifold."""
    from scipy.optimize import brentq
    x_S = 1.0
    chair = ContactChair(body.to_vector(), [body.phi0, body.wheelbase, R_C], terrain=step_terrain(x_S, depth))
    y = four_wheels_state(body, x_S + body.R * math.sin(psi), 1.0)
    y[1] = body.R * math.cos(psi)
    if "caster_lower" in active:
        k = chair.contacts.index("caster_lower")
        y[2] = brentq(lambda phi: chair.evaluate(np.r_[y[:2], phi, y[3:]]).gaps[k], body.phi0 - 0.3, body.phi0 + 0.6)
    y[4:] = chair.impact(y, active)[0]
    return chair, y


@pytest.mark.parametrize("active", [("rear_upper",), ("rear_upper", "caster_lower")])
def test_energy_is_conserved_rolling_about_the_step_edge(body, active):
    from scipy.integrate import solve_ivp
    chair, y0 = _on_edge(body, active)
    assert np.linalg.norm(y0[4:]) > 0.5  # it moves

    def rhs(t, y):
        return np.concatenate([y[4:], chair.solve(y, active)[0]])

    sol = solve_ivp(rhs, (0, 0.1), y0, method="DOP853", rtol=1e-12, atol=1e-13)
    energy = [chair.evaluate(y).energy for y in sol.y.T]
    print(f"{active}: energy drift {max(energy) - min(energy):.2e} J of {abs(energy[0]):.0f}")
    assert max(energy) - min(energy) <= 1e-9 * abs(energy[0])
    end = chair.evaluate(sol.y[:, -1])
    assert end.points[0][0] > 1.0 and all(abs(end.gaps[chair.contacts.index(n)]) < 1e-9 for n in active)
    assert abs(np.hypot(end.points[0][0] - 1.0, end.points[0][1]) - body.R) < 1e-9  # the axle about the edge
