"""Certificates of the wheelie (seed 000) over a box of users: mass, stature, shoulder–axle offset.

The phase-2 model (eqs 34/38) is linearised at the balance point in y = (φ, φ̇, θ̇) for each user
of the box; the controller (the paper's gains, the LQR baseline or gains tuned for the nominal user)
is fixed, as it would be on the chair. A common quadratic Lyapunov function certifies the box
(``robustness.lyapunov``); with the motor's torque bound, an invariant ellipsoid certifies the
largest wheelie-angle deviation (rad) from which the saturated loop returns to balance, inside
|φ| < φ0 so that the casters never touch down (φ0: the four-wheel angle, the smallest of the box).
"""

from __future__ import annotations

import numpy as np

from wheeliekit.control.wheelie import reduced_linear_model
from wheeliekit.models import compose
from wheeliekit.params import preset
from wheeliekit.params.wheelie import WheelieParams
from wheeliekit.robustness.invariant_ellipsoid import LoopVertex, RegionCertificate, invariant_ellipsoid
from wheeliekit.robustness.lyapunov import Certificate, box_points, certify_systems, largest_certified_box

# The §5.3 families' ranges (paper Figs. 5–7): kg, m, m
WHEELIE_BOX = {"user.mass": (60.0, 90.0), "user.stature": (1.60, 1.90), "user.offset": (-0.05, 0.10)}


def wheelie_closed_loop(controller, params: WheelieParams) -> np.ndarray:
    """A − B·K of phase 2 linearised at balance, y = (φ, φ̇, θ̇), for τ = −K·y (N·m)."""
    A, B = reduced_linear_model(compose(params))
    return A - B @ np.asarray(controller.K, float)[None, :]


def certify_wheelie_box(controller, box: dict | None = None, base: WheelieParams | None = None,
                        points: int = 4, iterations: int = 10) -> Certificate:
    """Common-Lyapunov certificate over a box of users {"user.mass": (60, 90), ...} (kg, m)."""
    base = base or preset()
    return certify_systems(lambda values: wheelie_closed_loop(controller, base.replace(**values)),
                           box or WHEELIE_BOX, points, iterations=iterations)


def largest_wheelie_box(controller, half_widths: dict[str, float], base: WheelieParams | None = None,
                        scale_max: float = 4.0, tol: float = 0.05, points: int = 3):
    """Largest certified box of users nominal ± s·half_width (bisection on s); (s, certificate)."""
    base = base or preset()
    nominal = {n: float(base.get(n)) for n in half_widths}
    return largest_certified_box(lambda box: certify_wheelie_box(controller, box, base, points, iterations=4),
                                 nominal, half_widths, scale_max, tol)


def wheelie_region(controller, torque_max: float, box: dict | None = None, base: WheelieParams | None = None,
                   points: int = 2) -> RegionCertificate:
    """Invariant ellipsoid under |τ| ≤ torque_max (N·m) for every user of ``box`` (default: the
    nominal user); ``reach`` is the largest certified φ(0) (rad) with φ̇ = θ̇ = 0, and the ellipsoid
    keeps |φ| below every user's four-wheel angle φ0 (no touchdown)."""
    base = base or preset()
    users = [base] if not box else [base.replace(**dict(zip(box, map(float, g)))) for g in box_points(box, points)[1]]
    bodies = [compose(u) for u in users]
    K = np.asarray(controller.K, float)[None, :]
    loops = [LoopVertex(*reduced_linear_model(b), -K) for b in bodies]
    phi = np.array([1.0, 0.0, 0.0])
    return invariant_ellipsoid(loops, torque_max, phi, [(phi, min(b.phi0 for b in bodies))])
