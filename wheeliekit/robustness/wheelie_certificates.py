"""Certificates of the wheelie (seed 000) over a box of users: mass, stature, shoulder–axle offset.

The phase-2 model (eqs 34/38) is linearised at the balance point in y = (φ, φ̇, θ̇) for each user
of the box; the controller (the paper's gains, the LQR baseline or gains tuned for the nominal user)
is fixed, as it would be on the chair. A common quadratic Lyapunov function certifies the box
(``robustness.lyapunov``); with the motor's torque bound, an invariant ellipsoid certifies the
largest wheelie-angle deviation (rad) from which the saturated loop returns to balance, inside
|φ| < φ0 so that the casters never touch down (φ0: the four-wheel angle, the smallest of the box):
for the linearised phase 2 (``wheelie_region``), and for the nonlinear one without rolling
resistance (``wheelie_nonlinear_region``: the convex hull of its Jacobians over |φ| ≤ φ0, |φ̇| ≤ ω̄
and |τ| ≤ τ_max — they depend on φ, and affinely on φ̇ and τ — re-checked on a finer φ grid).
"""

from __future__ import annotations

import itertools
from functools import lru_cache

import casadi as ca
import numpy as np

from wheeliekit.control.wheelie import reduced_linear_model
from wheeliekit.models import compose
from wheeliekit.models.composition import PARAM_NAMES
from wheeliekit.models.wheelie import phase2
from wheeliekit.params import preset
from wheeliekit.params.wheelie import WheelieParams
from wheeliekit.robustness.invariant_ellipsoid import LoopVertex, RegionCertificate, best_ellipsoid, invariant_ellipsoid
from wheeliekit.robustness.lyapunov import Certificate, box_points, certify_systems, largest_certified_box

# The §5.3 families' ranges (paper Figs. 5–7): kg, m, m
WHEELIE_BOX = {"user.mass": (60.0, 90.0), "user.stature": (1.60, 1.90), "user.offset": (-0.05, 0.10)}
KEEP = [0, 1, 3]  # y = (φ, φ̇, θ̇) of x = (φ, φ̇, θ, θ̇)
RATE_BOUNDS = (1.0, 2.0, 3.0)  # rad/s: |φ̇| bounds tried by wheelie_nonlinear_region
PHI_GRID, CHECK_GRID = 5, 21  # φ grid of the Jacobians in the LMIs and in the NumPy re-check


def wheelie_closed_loop(controller, params: WheelieParams) -> np.ndarray:
    """A − B·K of phase 2 linearised at balance, y = (φ, φ̇, θ̇), for τ = −K·y (N·m): K the gains of
    ``controller``, the user and chair ``params``."""
    A, B = reduced_linear_model(compose(params))
    return A - B @ np.asarray(controller.K, float)[None, :]


def certify_wheelie_box(controller, box: dict | None = None, base: WheelieParams | None = None,
                        points: int = 4, iterations: int = 10) -> Certificate:
    """Common-Lyapunov certificate over a ``box`` of users {"user.mass": (60, 90), ...} (kg, m; default
    WHEELIE_BOX) of ``controller``'s gains, the other parameters those of ``base`` (default the preset);
    ``points``: grid values per parameter; ``iterations``: decay-rate bisections. Returns a Certificate."""
    base = base or preset()
    return certify_systems(lambda values: wheelie_closed_loop(controller, base.replace(**values)),
                           box or WHEELIE_BOX, points, iterations=iterations)


def largest_wheelie_box(controller, half_widths: dict[str, float], base: WheelieParams | None = None,
                        scale_max: float = 4.0, tol: float = 0.05, points: int = 3):
    """Largest certified box of users nominal ± s·half_width (bisection on s); (s, certificate).

    ``controller``'s gains; ``half_widths``: {dotted parameter: half-width} (kg, m) about their values
    in ``base`` (default the preset); ``scale_max``: the largest s tried [-]; ``tol``: the bisection's
    tolerance on s [-]; ``points``: grid values per parameter (4 decay-rate bisections)."""
    base = base or preset()
    nominal = {n: float(base.get(n)) for n in half_widths}
    return largest_certified_box(lambda box: certify_wheelie_box(controller, box, base, points, iterations=4),
                                 nominal, half_widths, scale_max, tol)


def wheelie_region(controller, torque_max: float, box: dict | None = None, base: WheelieParams | None = None,
                   points: int = 2) -> RegionCertificate:
    """Invariant ellipsoid of ``controller``'s gains under |τ| ≤ torque_max (N·m) for every user of
    ``box`` ({dotted parameter: (low, high)} about ``base``, default the preset, on a grid of
    ``points`` values per parameter; default: the nominal user); ``reach`` is the largest certified
    φ(0) (rad) with φ̇ = θ̇ = 0, and the ellipsoid keeps |φ| below every user's four-wheel angle φ0
    (no touchdown). Returns a RegionCertificate."""
    base = base or preset()
    users = [base] if not box else [base.replace(**dict(zip(box, map(float, g)))) for g in box_points(box, points)[1]]
    bodies = [compose(u) for u in users]
    K = np.asarray(controller.K, float)[None, :]
    loops = [LoopVertex(*reduced_linear_model(b), -K) for b in bodies]
    phi = np.array([1.0, 0.0, 0.0])
    return invariant_ellipsoid(loops, torque_max, phi, [(phi, min(b.phi0 for b in bodies))])


@lru_cache(maxsize=None)
def _phase2_jacobian() -> ca.Function:
    x, u, p = ca.SX.sym("x", 4), ca.SX.sym("tau"), ca.SX.sym("p", len(PARAM_NAMES))
    f = phase2()(x, u, p, ca.DM.zeros(2))
    return ca.Function("phase2_jacobians", [x, u, p], [ca.jacobian(f, x), ca.jacobian(f, u)])


def _phase2_loops(K, p, phi_max: float, rate: float, torque_max: float, points: int):
    jac, loops = _phase2_jacobian(), []
    for phi, dphi, tau in itertools.product(np.linspace(-phi_max, phi_max, points), (-rate, rate),
                                            (-torque_max, torque_max)):
        A, B = (np.asarray(m) for m in jac(np.array([phi, dphi, 0.0, 0.0]), tau, p))
        loops.append(LoopVertex(A[np.ix_(KEEP, KEEP)], B[KEEP, :], -K))
    return loops


def wheelie_nonlinear_region(controller, torque_max: float, base: WheelieParams | None = None) -> RegionCertificate:
    """Nonlinear phase 2 without rolling resistance under |τ| ≤ torque_max (N·m), nominal user:
    ``reach`` is the largest certified φ(0) (rad) with φ̇ = θ̇ = 0, no touchdown on the way. The gains
    of ``controller``; the user and chair ``base`` (default the preset); the best ellipsoid over the
    |φ̇| bounds RATE_BOUNDS [rad/s]. Returns a RegionCertificate."""
    body = compose(base or preset())
    p = np.array(body.to_vector(), float)
    p[PARAM_NAMES.index("f_w")] = 0.0
    K = np.asarray(controller.K, float)[None, :]
    e = np.eye(3)
    candidates = ((_phase2_loops(K, p, body.phi0, rate, torque_max, PHI_GRID), [(e[0], body.phi0), (e[1], rate)],
                   _phase2_loops(K, p, body.phi0, rate, torque_max, CHECK_GRID)) for rate in RATE_BOUNDS)
    return best_ellipsoid(candidates, torque_max, e[0])

