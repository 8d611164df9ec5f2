"""Regions of attraction of the self-balancing chair under ±24 V: invariant ellipsoids (LMIs).

Two models of the chair:

* ``region_of_attraction``: the plant linearised at upright (eq 4.63's form) for every chair of a
  parameter box, with the real saturation and the back-calculation anti-windup.
* ``nonlinear_region``: the nonlinear chair (seed 001 §4, rolling resistance off as in §4.8), as a
  linear differential inclusion. With f(0) = 0, the mean-value theorem gives f(x, u) = Ā·x + B̄·u
  with (Ā, B̄) the Jacobians averaged along the segment from 0 to (x, u) — inside the convex hull of
  the Jacobians over any box holding that segment. The Jacobians depend on θ3 (through the mass
  matrix), and multi-affinely on θ̇3, v and the common voltage; they are taken on a grid of θ3 and
  the vertices of the rest, over |θ3| ≤ θ̄, |θ̇3| ≤ ω̄, |v| ≤ v̄, and the ellipsoid is kept inside
  that box. The answer is re-checked in NumPy on a four times finer θ3 grid.

Both report the largest initial chassis tilt (rad, everything else at zero) the ellipsoid holds.
Not covered, and said so: Freerun (a line of equilibria — free rolling — so no bounded invariant
ellipsoid), the sliding mode (its boundary layer is a second nonlinearity) and discrete-time laws.
"""

from __future__ import annotations

import itertools
from dataclasses import replace
from functools import lru_cache

import casadi as ca
import numpy as np

from wheeliekit.models.balance import W_NAMES, plant, to_vector
from wheeliekit.params.balance import BalanceParams
from wheeliekit.robustness.certificates import controller_gains, integrator_output_matrix, law_for, upright_model
from wheeliekit.robustness.invariant_ellipsoid import (LoopVertex, RegionCertificate, best_ellipsoid,
                                                        invariant_ellipsoid)
from wheeliekit.robustness.lyapunov import box_points, shared_equilibria

THETA3, DTHETA3, V = 3, 2, 0  # indices in x = (v, ω, θ̇3, θ3, ξ…)
FALL = 0.5  # rad: the simulators' fall angle (BalanceOptions.theta3_limit); the ellipsoid stays inside
# (θ̄ rad, ω̄ rad/s, v̄ m/s) boxes tried by nonlinear_region; the best reach is reported
LDI_BOXES = ((0.15, 2.0, 1.0), (0.2, 2.0, 1.0), (0.2, 3.0, 1.5))
LDI_TILTS = 5  # θ3 grid of the Jacobians in the LMIs
CHECK_TILTS = 21  # θ3 grid of the NumPy re-check
LDI_BISECTIONS = 4  # reach bisections per box when the direct maximisation fails its check
AT_BOUND = 0.999  # a reach this close to its state box's tilt is censored (the box was a choice)


def _anti_windup_matrix(controller) -> np.ndarray:
    """E with ξ̇ ∋ E·(u − sat u): the back-calculation's integrator correction per volt of excess."""
    nz, r = controller.n_integrators, np.zeros(len(controller.mode.outputs))
    zero = np.zeros(nz)
    return np.column_stack([controller.integrator_rate(np.zeros(4), r, zero, np.zeros(2), e) for e in np.eye(2)])


def _closing(controller):
    """(A, B) ↦ the saturated loop around that plant: integrators, law G = ∂u/∂(x, ξ) and the
    anti-windup E, computed once per law."""
    Cz = integrator_output_matrix(controller)
    nz = Cz.shape[0]
    G = np.hstack(controller_gains(controller))
    E = np.vstack([np.zeros((4, 2)), _anti_windup_matrix(controller)])

    def close(A: np.ndarray, B: np.ndarray) -> LoopVertex:
        return LoopVertex(np.block([[A, np.zeros((4, nz))], [-Cz, np.zeros((nz, nz))]]),
                          np.vstack([B, np.zeros((nz, 2))]), G, E)
    return close


def _linear_loops(controller, chairs) -> list[LoopVertex]:
    fixed = None if hasattr(controller, "at") else _closing(controller)  # a scheduled law: per chair
    return [(fixed or _closing(law_for(controller, p)))(*upright_model(p)) for p in chairs]


DISCRETE = "not covered: the ellipsoid is certified for continuous-time laws"
FREE_ROLLING = "a line of equilibria (free rolling, v not controlled): no bounded invariant ellipsoid"
SLIDING_MODE = ("not covered: the sliding mode's boundary layer is a second nonlinearity (slope ρ/ε = "
                "2400 V per unit σ); its sector LMIs were too ill-conditioned to pass the NumPy check")


SAMPLED = "not covered: no region of attraction for sampled laws"  # (robust certify --discrete)
REGION_CODES = {DISCRETE: "sampled", SAMPLED: "sampled", FREE_ROLLING: "FR", SLIDING_MODE: "SM"}  # legend:
# certified_limits.CERTIFIED_BY


def region_code(status: str) -> str:
    """The short code of why a region is missing, from a RegionCertificate's ``status`` (FR, SM,
    sampled; anything else: failed)."""
    return REGION_CODES.get(status, "failed")


def _refusal(controller, loops) -> RegionCertificate | None:
    """Why no ellipsoid can be certified for this controller (its linear ``loops``), or None."""
    if controller.Ts is not None:
        return RegionCertificate.refused(DISCRETE)
    if shared_equilibria([lp.A + lp.B @ lp.G for lp in loops]).shape[1]:
        return RegionCertificate.refused(FREE_ROLLING)
    if hasattr(controller, "S"):
        return RegionCertificate.refused(SLIDING_MODE)
    return None


def region_of_attraction(controller, base: BalanceParams, box: dict | None = None, points: int = 3,
                         at_least: float | None = None) -> RegionCertificate:
    """Linearised chair: invariant ellipsoid under ±u_max (V) of the law ``controller`` for every chair
    of ``box`` ({name: (low, high)} of BalanceParams fields about the chair ``base``, on a grid of
    ``points`` values per parameter; default: ``base`` alone), keeping |θ3| ≤ FALL; ``reach`` is the
    largest certified initial tilt (rad). With ``at_least`` (rad), only whether that tilt is
    certified (one LMI solve). Returns a RegionCertificate (a refusal for the laws not covered)."""
    names = list(box or {})
    grid = box_points(box, points)[1] if box else [()]
    loops = _linear_loops(controller, [base.model_copy(update=dict(zip(names, map(float, g)))) for g in grid])
    refused = _refusal(controller, loops)
    if refused is not None:
        return refused
    direction = np.eye(loops[0].A.shape[0])[THETA3]
    return invariant_ellipsoid(loops, controller.u_max, direction, [(direction, FALL)], at_least=at_least)


@lru_cache(maxsize=None)
def _plant_jacobian() -> ca.Function:
    x, u, p, w = ca.SX.sym("x", 4), ca.SX.sym("u", 2), ca.SX.sym("p", plant().size1_in(2)), \
        ca.SX.sym("w", len(W_NAMES))
    f = plant()(x, u, p, w)
    return ca.Function("balance_jacobians", [x, u, p, w], [ca.jacobian(f, x), ca.jacobian(f, u)])


def _ldi_loops(controller, params: BalanceParams, tilt: float, rate: float, speed: float, tilts: int):
    """Loops at the Jacobians over |θ3| ≤ tilt (a grid), θ̇3 = ±rate, v = ±speed, common V = ±u_max."""
    jac, p, w, close = _plant_jacobian(), to_vector(params), np.zeros(len(W_NAMES)), _closing(controller)
    loops = []
    for th, dth, v, volt in itertools.product(np.linspace(-tilt, tilt, tilts), (-rate, rate), (-speed, speed),
                                              (-controller.u_max, controller.u_max)):
        A, B = jac(np.array([v, 0.0, dth, th]), np.array([volt, volt]), p, w)
        loops.append(close(np.asarray(A), np.asarray(B)))
    return loops


def nonlinear_region(controller, params: BalanceParams, at_least: float | None = None) -> RegionCertificate:
    """Nonlinear chair ``params`` without rolling resistance under ``controller``: the best invariant
    ellipsoid over LDI_BOXES; its ``reach`` is the largest certified initial tilt (rad), censored
    "upper" when within AT_BOUND of its state box's tilt. With ``at_least`` (rad), the first box whose
    ellipsoid holds that tilt. Returns a RegionCertificate (a refusal for the laws not covered)."""
    quiet = params.model_copy(update={"f_R": 0.0})
    refused = _refusal(controller, _linear_loops(controller, [quiet]))
    if refused is not None:
        return refused
    law = law_for(controller, quiet)
    e = np.eye(4 + law.n_integrators)

    def candidates():
        for tilt, rate, speed in LDI_BOXES:
            yield (_ldi_loops(law, quiet, tilt, rate, speed, LDI_TILTS),
                   [(e[THETA3], tilt), (e[DTHETA3], rate), (e[V], speed)],
                   _ldi_loops(law, quiet, tilt, rate, speed, CHECK_TILTS))
    cert = best_ellipsoid(candidates(), law.u_max, e[THETA3], LDI_BISECTIONS, at_least)
    tilt_box = next((b for c, b in cert.bounds if c[THETA3]), None)
    if cert.certified and cert.reach >= AT_BOUND * tilt_box:  # the tilt box tried, not the chair, stopped it
        return replace(cert, censored="upper")
    return cert
