"""The seed-000 chair in free planar coordinates with unilateral contacts: the rear wheels and the casters
each touching the ground or an edge, written once as CasADi functions, for manoeuvres whose contacts
change in ways the phase models (``models.wheelie`` phases 1 and 2, ``models.forward_tip`` phase 3) do
not chain, such as the casters meeting a block.

Model. The same two bodies as phases 1–3: the upper body with the frame (mass Mc, inertia Jc about its
centre of mass, l from the rear axle at φ from the ground's normal, φ > 0 forward) and the rear wheels
(mass Mr, inertia JR about their axle, radius R, absolute angle θ, θ > 0 rolling forward); massless
free casters of radius r_c whose axle is rigid on the frame (``caster_position``). The motor torque τ
acts between frame and wheels (+τ on θ, −τ on φ). Rigid tyres; no rolling resistance or drag (f_w and
the drag factor are not used: every contact force is workless, so the energy is conserved with τ = 0,
a test). The ground's frame: x along the slope α (+ uphill ahead), y normal to it; gravity
−g·(sin α, cos α).

Coordinates z = (x_r, y_r, φ, θ) [m, m, rad, rad]: the rear axle, the frame angle, the wheels' angle;
the state is (z, ż). Positions, with the frame pitched nose up by a = φ0 − φ:

    upper body   u = (x_r + l·sin φ, y_r + l·cos φ)
    caster axle  c = (x_r + L·cos a − (r_c − R)·sin a,  y_r + L·sin a + (r_c − R)·cos a)

    T = ½·Mr·|ṙ|² + ½·JR·θ̇² + ½·Mc·|u̇|² + ½·Jc·φ̇²,   V = g·cos α·(Mr·y_r + Mc·u_y) + g·sin α·(Mr·x_r + Mc·u_x)

and Lagrange's equations M(z)·z̈ = F(z, ż, τ) + Jᵀ·λ, F = Q − ∂V/∂z + ∂T/∂z − (∂(∂T/∂ż)/∂z)·ż,
Q = (0, 0, −τ, τ).

Contacts (CONTACTS), each a gap g_k(z) ≥ 0 and, while touching, a normal force λ_k ≥ 0 along ∂g_k/∂z:

- ``rear``: the rear wheels on the ground, g = y_r − R, rolling without slip: the lowest point's
  velocity along the ground ẋ_r − R·θ̇ = 0 (a second, tangential row; its force, the traction, has any
  sign);
- ``caster_ground``: the casters on the ground before the block, g = c_y − r_c;
- ``caster_edge``: the casters on the block's edge E = (x_E, h), g = |c − E| − r_c (the edge pushes
  along E → c: a free caster takes no force along its rim, so it rolls about the edge — the pivot at the
  block's edge);
- ``caster_top``: the casters on the block's top, g = c_y − (h + r_c), once c_x ≥ x_E;
- ``rear_edge``: the rear wheels reaching the block's edge, g = |r − E| − R (a gap only: the runs
  that use this model end there).

With the active set S, z̈ and λ solve M·z̈ − J_Sᵀ·λ = F, J_S·z̈ = −J̇_S·ż (``ContactChair.solve`` adds a
Baumgarte term for the drift of a long integration). An impact at a closing gap is plastic: M·Δż = J_Sᵀ·P,
J_S·ż⁺ = 0 (``ContactChair.impact``). With S = {rear, caster_ground} this is phase 1 (eq 19), with
{rear} phase 2 (eqs 34/38), with {caster_ground} the forward-tipping phase 3, and the impact of phase 2's
casters on the ground is ``caster_impact``: all tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from wheeliekit.models.caster_geometry import caster_position
from wheeliekit.models.composition import PARAM_NAMES
from wheeliekit.models.wheelie import _params

FREE_STATES = ("x_r", "y_r", "phi", "theta", "dx_r", "dy_r", "dphi", "dtheta")
"""The state (z, ż) in order: x_r [m], y_r [m], φ [rad], θ [rad] and their rates [m/s, m/s, rad/s, rad/s]."""
CONTACTS = ("rear", "caster_ground", "caster_edge", "caster_top", "rear_edge")
"""The contacts, in the order of the gap and force vectors (module docstring)."""
ROLLING = ("rear",)
"""The contacts that roll without slip (a tangential row besides the normal one)."""
GEOMETRY_ARGS = ("phi0", "L", "r_c", "x_E", "h")
"""The ``geometry`` argument, in order: φ0 [rad], the wheelbase L [m], the caster radius r_c [m], the
block's edge x_E [m] along the ground (from the rear axle's start) and its height h [m]."""


def _points(P, z, geometry):
    """(rear axle, upper body, caster axle) [m] at z; each a 2-vector along and normal to the ground."""
    phi0, L, r_c = geometry[0], geometry[1], geometry[2]
    xr, yr, phi = z[0], z[1], z[2]
    dx, dy = caster_position(phi, ca.SX(0), phi0, P["R"], L, r_c)  # from the axle at (0, R)
    rear = ca.vertcat(xr, yr)
    upper = ca.vertcat(xr + P["l"] * ca.sin(phi), yr + P["l"] * ca.cos(phi))
    caster = ca.vertcat(xr + dx, yr + dy - P["R"])
    return rear, upper, caster


@lru_cache(maxsize=None)
def contact_model() -> ca.Function:
    """(M, F, gaps, J, drift, E, points) = f(z, ż, τ, p, geometry): everything the contact simulator needs
    at one state (module docstring).

    z, ż as in FREE_STATES; τ [N·m]; p the body's parameter vector (PARAM_NAMES); geometry as in
    GEOMETRY_ARGS. Outputs: M (4×4) the mass matrix [kg, kg·m, kg·m²]; F (4) the generalised forces and
    velocity terms; gaps (5) the gaps g_k [m] in CONTACTS order; J (6×4) the normal rows ∂g_k/∂z of the
    five contacts, then the rear wheels' rolling row; drift (6) J̇·ż, so that a row's acceleration is
    J·z̈ + drift; E the energy T + V [J]; points (6): the rear axle, the upper body's centre of mass and
    the caster axle [m]."""
    z, zd = ca.SX.sym("z", 4), ca.SX.sym("zd", 4)
    u, p, geometry = ca.SX.sym("tau"), ca.SX.sym("p", len(PARAM_NAMES)), ca.SX.sym("geometry", 5)
    P = _params(p)
    rear, upper, caster = _points(P, z, geometry)
    r_c, edge = geometry[2], ca.vertcat(geometry[3], geometry[4])
    vr, vu = ca.jtimes(rear, z, zd), ca.jtimes(upper, z, zd)
    T = (0.5 * P["Mr"] * ca.dot(vr, vr) + 0.5 * P["JR"] * zd[3] ** 2 + 0.5 * P["Mc"] * ca.dot(vu, vu)
         + 0.5 * P["Jc"] * zd[2] ** 2)
    slope, g = P["slope"], P["g"]
    V = (g * ca.cos(slope) * (P["Mr"] * rear[1] + P["Mc"] * upper[1])
         + g * ca.sin(slope) * (P["Mr"] * rear[0] + P["Mc"] * upper[0]))
    dT = ca.gradient(T, zd)
    M = ca.jacobian(dT, zd)
    Q = ca.vertcat(0, 0, -u, u)
    F = Q - ca.gradient(V, z) + ca.gradient(T, z) - ca.jacobian(dT, z) @ zd
    gaps = ca.vertcat(rear[1] - P["R"], caster[1] - r_c, ca.norm_2(caster - edge) - r_c,
                      caster[1] - (geometry[4] + r_c), ca.norm_2(rear - edge) - P["R"])
    J_normal = ca.jacobian(gaps, z)
    rolling = ca.horzcat(1, 0, 0, -P["R"])  # ẋ_r − R·θ̇ = 0 while the rear wheels touch the ground
    J = ca.vertcat(J_normal, rolling)
    drift = ca.vertcat(ca.jtimes(J_normal @ zd, z, zd), 0)
    points = ca.vertcat(rear, upper, caster)
    return ca.Function("contact_chair", [z, zd, u, p, geometry], [M, F, gaps, J, drift, T + V, points],
                       ["z", "zd", "tau", "p", "geometry"], ["M", "F", "gaps", "J", "drift", "E", "points"])


def _rows(active) -> list[int]:
    """The rows of J (contact_model) of the contacts ``active``: each one's normal row, and the rolling
    row after the rear wheels'."""
    rows = []
    for name in active:
        rows.append(CONTACTS.index(name))
        if name in ROLLING:
            rows.append(len(CONTACTS))
    return rows


@dataclass(frozen=True)
class ContactState:
    """The contact model evaluated at one state (SI; ``ContactChair.evaluate``)."""

    M: np.ndarray
    """Mass matrix (4×4)."""
    F: np.ndarray
    """Generalised forces and velocity terms (4)."""
    gaps: np.ndarray
    """g_k [m] in CONTACTS order."""
    J: np.ndarray
    """Normal rows (5) and the rolling row (6×4)."""
    drift: np.ndarray
    """J̇·ż (6)."""
    energy: float
    """T + V [J]."""
    points: np.ndarray
    """Rear axle, upper body's centre of mass, caster axle [m] (3×2)."""


class ContactChair:
    """One chair on one block: ``contact_model`` with its parameters bound, and the solves of the
    constrained dynamics and of plastic impacts for a set of active contacts.

    ``p``: the body's parameter vector (PARAM_NAMES); ``geometry``: GEOMETRY_ARGS; ``baumgarte`` [1/s]:
    the rate at which a drift of an active gap is pulled back (J·z̈ + drift = −2β·ġ − β²·g; 0: none)."""

    def __init__(self, p, geometry, baumgarte: float = 20.0):
        self.p, self.geometry = list(p), [float(v) for v in geometry]
        self.beta = float(baumgarte)
        self.model = contact_model()

    def evaluate(self, y, tau: float = 0.0) -> ContactState:
        """The model at the state ``y`` = (z, ż) (FREE_STATES) with the motor torque ``tau`` [N·m]."""
        y = np.asarray(y, float)
        out = self.model(y[:4], y[4:], tau, self.p, self.geometry)
        M, F, gaps, J, drift, E, pts = (np.asarray(v, float) for v in out)
        return ContactState(M, F.ravel(), gaps.ravel(), J, drift.ravel(), float(E.ravel()[0]), pts.reshape(3, 2))

    def solve(self, y, active, tau: float = 0.0, state: ContactState | None = None):
        """(z̈, λ): the accelerations [m/s², rad/s²] and the active rows' forces [N] (normal forces, and
        the rear wheels' traction along the ground after their normal force) with the contacts ``active``
        (names from CONTACTS) held, at the state ``y`` under ``tau`` [N·m]."""
        s = state or self.evaluate(y, tau)
        rows = _rows(active)
        if not rows:
            return np.linalg.solve(s.M, s.F), np.zeros(0)
        J = s.J[rows]
        zd = np.asarray(y, float)[4:]
        rate = J @ zd
        target = -s.drift[rows] - 2.0 * self.beta * rate
        normal = [i for i, r in enumerate(rows) if r < len(CONTACTS)]
        target[normal] -= self.beta ** 2 * s.gaps[[rows[i] for i in normal]]
        n = len(rows)
        kkt = np.block([[s.M, -J.T], [J, np.zeros((n, n))]])
        sol = np.linalg.solve(kkt, np.concatenate([s.F, target]))
        return sol[:4], sol[4:]

    def impact(self, y, active, state: ContactState | None = None):
        """(ż⁺, P): a plastic impact at the state ``y`` that stops the contacts ``active`` (their normal and
        rolling rows): M·(ż⁺ − ż⁻) = J_Sᵀ·P, J_S·ż⁺ = 0; P [N·s] the rows' impulses (normal ≥ 0 for a
        consistent impact)."""
        s = state or self.evaluate(y)
        rows = _rows(active)
        zd = np.asarray(y, float)[4:]
        if not rows:
            return zd.copy(), np.zeros(0)
        J = s.J[rows]
        n = len(rows)
        kkt = np.block([[s.M, -J.T], [J, np.zeros((n, n))]])
        sol = np.linalg.solve(kkt, np.concatenate([s.M @ zd, np.zeros(n)]))
        return sol[:4], sol[4:]


def normal_indices(active) -> list[int]:
    """The positions, in the force vector of ``ContactChair.solve``/``impact`` for ``active``, of the normal
    forces (the rolling rows left out), in the order of ``active``."""
    out, k = [], 0
    for name in active:
        out.append(k)
        k += 2 if name in ROLLING else 1
    return out


def four_wheels_state(body, x_r: float, speed: float) -> np.ndarray:
    """(z, ż) of the chair ``body`` (a WheelieBody) on four wheels, rolling at ``speed`` [m/s] with its rear
    axle at ``x_r`` [m] along the ground: y_r = R, φ = φ0, θ = x_r/R, ẋ_r = speed, θ̇ = speed/R (the casters
    on the ground by the frame's geometry)."""
    R = body.R
    return np.array([x_r, R, body.phi0, x_r / R, speed, 0.0, 0.0, speed / R], float)
