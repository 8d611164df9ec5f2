"""The ground's force on the rear wheels in the wheelie (models.wheelie.rear_contact_forces): Newton's
law for the whole chair agrees with the wheel's own moment balance, and at rest on a slope the chair
needs exactly tan α of friction."""

import math

import numpy as np
import pytest

from wheeliekit.models import compose
from wheeliekit.models.wheelie import SIGN_SMOOTHING, phase2, rear_contact_forces, slope_balance

RNG = np.random.default_rng(7)


@pytest.mark.parametrize("slope", [0.0, 0.0831, -0.2])
def test_newtons_friction_force_is_the_wheels_moment_balance(nominal, slope):
    """J_R·θ̈ = τ − R·F_t − R·f_w·(Mc + Mr)·g·cos α·tanh(θ̇/s): the wheel, turned by the motor, is held back by
    the friction it needs and by the rolling resistance. F_t from the whole chair's momentum must meet it
    at random states, torques and pushes (rolling resistance on, so that its sign counts too)."""
    body = compose(nominal.replace(**{"slope": slope, "chair.rolling_resistance": 0.02}))
    p = body.to_vector()
    f, contact = phase2(), rear_contact_forces()
    worst = 0.0
    for _ in range(50):
        x = [RNG.uniform(-0.3, 0.3), RNG.uniform(-2, 2), RNG.uniform(-5, 5), RNG.uniform(-4, 4)]
        tau, push = RNG.uniform(-100, 100), [RNG.uniform(-50, 50), RNG.uniform(0.2, 1.0)]
        ddtheta = float(f(x, tau, p, push)[3])
        F_t, N = (float(v) for v in contact(x, tau, p, push))
        rolling = body.f_w * (body.Mc + body.Mr) * body.g * math.cos(slope) * math.tanh(x[3] / SIGN_SMOOTHING)
        wheel = (tau - body.JR * ddtheta) / body.R - rolling
        worst = max(worst, abs(F_t - wheel))
        assert N > 0
    print(f"slope {slope:+.4f}: |F_t(Newton) − F_t(wheel)| ≤ {worst:.2e} N")
    assert worst < 1e-9


@pytest.mark.parametrize("slope", [0.0831, -0.15])
def test_at_rest_on_a_slope_the_wheels_need_tan_alpha_of_friction(nominal, slope):
    body = compose(nominal.replace(slope=slope))
    phi, tau = slope_balance(body)
    F_t, N = (float(v) for v in rear_contact_forces()([phi, 0.0, 0.0, 0.0], tau, body.to_vector(), [0.0, 0.0]))
    weight = (body.Mc + body.Mr) * body.g
    print(f"slope {slope:+.4f}: F_t/N {F_t / N:+.6f}, tan α {math.tan(slope):+.6f}")
    assert F_t == pytest.approx(weight * math.sin(slope), rel=1e-9)
    assert N == pytest.approx(weight * math.cos(slope), rel=1e-9)


@pytest.mark.parametrize("slope", [0.0, 0.0831])
def test_on_four_wheels_the_rear_forces_meet_the_wheelies_at_lift_off(nominal, slope):
    """At the torque where the casters' normal force reaches 0 (at rest), the four-wheel forces on the rear
    wheels and the wheelie's at φ = φ0, φ̇ = 0 are the same forces: nothing jumps at lift-off."""
    from scipy.optimize import brentq

    from wheeliekit.models.wheelie import front_normal_force, rear_contact_forces_phase1

    body = compose(nominal.replace(slope=slope))
    p, zero = body.to_vector(), [0.0, 0.0]
    tau = brentq(lambda u: float(front_normal_force()([0.0, 0.0], u, p, zero, body.phi0, body.wheelbase)), 0, 300)
    four = [float(v) for v in rear_contact_forces_phase1()([0.0, 0.0], tau, p, zero, body.phi0, body.wheelbase)]
    two = [float(v) for v in rear_contact_forces()([body.phi0, 0.0, 0.0, 0.0], tau, p, zero)]
    print(f"slope {slope:+.4f}: lift-off at τ = {tau:.3f} N·m, four wheels {four}, rear wheels {two}")
    assert four == pytest.approx(two, rel=1e-12)
    assert four[1] == pytest.approx((body.Mc + body.Mr) * body.g * math.cos(slope), rel=1e-12)
