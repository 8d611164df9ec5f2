"""The plant-independent certificate core: shared equilibria, the largest certified box."""

import numpy as np

from wheeliekit.control.balance_designs import design_balance, plant_params
from wheeliekit.robustness.certificates import certify_box, largest_box
from wheeliekit.robustness.lyapunov import certify_systems, shared_equilibria

BASE = plant_params("derived-fit")


def test_freerun_is_certified_modulo_free_rolling():
    """Freerun leaves v uncontrolled: every closed loop has the same line of equilibria (steady
    rolling); the certificate is for the quotient, i.e. convergence to that line."""
    cert = certify_box(design_balance("lqr", "freerun", "derived-fit"), BASE, {"m4": (60.0, 120.0)},
                       points=3, iterations=6)
    assert cert.shared_equilibria == 1 and cert.certified and cert.verify() and cert.alpha > 0.3
    assert cert.systems[0].shape == (5, 5)  # 6 states less the equilibrium line


def test_shared_equilibria_only_when_common():
    A1, A2 = np.diag([0.0, -1.0]), np.array([[0.0, 1.0], [0.0, -2.0]])  # kernels e1 and e1: common
    assert shared_equilibria([A1, A2]).shape[1] == 1
    assert shared_equilibria([A1, np.array([[-1.0, 0.0], [1.0, 0.0]])]).shape[1] == 0  # e1 vs e2


def test_destabilising_interval_is_never_certified():
    # ẋ = (p − 1)·x: stable for p < 1 only
    cert = certify_systems(lambda v: np.array([[v["p"] - 1.0]]), {"p": (0.0, 2.0)}, points=5)
    assert not cert.certified and cert.destabilising_point == {"p": 2.0}


def test_largest_certified_box_is_certified_and_maximal():
    """LQR in Joystick: bisection on the box nominal ± s·(20 kg, 0.05 m) in m4 × l3."""
    controller = design_balance("lqr", "joystick", "derived-fit")
    half = {"m4": 20.0, "l3": 0.05}
    s, cert = largest_box(controller, BASE, half, scale_max=8.0, tol=0.1, points=3)
    print(f"largest certified box: s = {s:.2f} → {cert.box}, α = {cert.alpha:.3f} 1/s")
    assert s > 0.5 and cert.certified and cert.verify()
    bigger = {n: (getattr(BASE, n) - (s + 0.2) * w, getattr(BASE, n) + (s + 0.2) * w) for n, w in half.items()}
    assert not certify_box(controller, BASE, bigger, points=3, iterations=1).certified
