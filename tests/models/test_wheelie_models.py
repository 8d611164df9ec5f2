import casadi as ca
import numpy as np
import pytest

from wheeliekit.models.wheelie import phase1, phase2


def test_upright_is_an_equilibrium(nominal_body):
    xdot = np.asarray(phase2()([0, 0, 0, 0], 0, nominal_body.to_vector(), [0, 0])).ravel()
    assert np.allclose(xdot, 0)


def test_linearisation_matches_eqs_34_38_with_the_tau_sign_corrected(nominal_body):
    """The printed linear system after eq 38 has +τ in the second equation; eq 38 has −τ."""
    b = nominal_body
    x, u = ca.SX.sym("x", 4), ca.SX.sym("u")
    f = phase2()(x, u, b.to_vector(), [0, 0])
    A = np.asarray(ca.Function("A", [x, u], [ca.jacobian(f, x)])([0, 0, 0, 0], 0))
    B = np.asarray(ca.Function("B", [x, u], [ca.jacobian(f, u)])([0, 0, 0, 0], 0)).ravel()
    M = np.array([[b.JR + (b.Mr + b.Mc) * b.R ** 2, b.Mc * b.R * b.l],
                  [b.Mc * b.R * b.l, b.Jc + b.Mc * b.l ** 2]])
    acc_tau = np.linalg.solve(M, [1.0, -1.0])  # (θ̈, φ̈) per unit τ
    acc_phi = np.linalg.solve(M, [0.0, b.Mc * b.g * b.l])  # per unit φ
    assert B[[3, 1]] == pytest.approx(acc_tau)
    assert A[[3, 1], 0] == pytest.approx(acc_phi)
    assert B[1] < 0  # a forward torque pitches the upper body back


def test_phase1_matches_eq_19_without_resistances(nominal_body):
    b = nominal_body
    xdot = np.asarray(phase1()([0, 0], 10.0, b.to_vector(), [0, 0])).ravel()
    assert xdot[1] * b.R == pytest.approx((10.0 / b.R) / (b.M_total + b.JR / b.R ** 2))


def test_phase1_drag_and_rolling_oppose_motion(nominal):
    from wheeliekit.models import compose
    b = compose(nominal.replace(**{"chair.frontal_area": 0.6, "chair.rolling_resistance": 0.01}))
    coast = np.asarray(phase1()([0, 5.0], 0.0, b.to_vector(), [0, 0])).ravel()[1]
    expected = -(0.01 * b.M_total * b.g + 0.5 * 1.23 * 0.6 * 1.40 * (5.0 * b.R) ** 2)
    assert coast * b.R * (b.M_total + b.JR / b.R ** 2) == pytest.approx(expected, rel=1e-6)
