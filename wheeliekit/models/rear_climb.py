"""The rear wheels climbing a square curb edge with the casters on the curb's top: a dynamic model,
derived by Lagrange with the casters' contact as a constraint, and the impact of the wheels on the
edge.

Geometry (x forward from the curb face, y up from the lower ground; the curb is h high, h < R). The
chair frame and the seated user move as one rigid upper body (the user does not lean), pitched nose
up by α from its four-wheels-down attitude, so the upper body's angle is φ = φ0 − α. Its centre of
mass is l from the rear axle A at φ from the vertical, B = A + l·(sin φ, cos φ); the caster axle is

    C = A + (L·cos α − (r_c − R)·sin α,  L·sin α + (r_c − R)·cos α)        (as in ocp.curb)

and its lowest point, C_y − r_c, stays on the curb's top: g(q) = C_y − r_c − h = 0 (the casters'
normal force N ≥ 0 is its multiplier). Two stages, each with coordinates q = (s, α):

- *approach* (the rear wheels on the lower ground, short of the edge): A = (s, R), the wheel's
  angle w = s/R (rolling without slip); with the casters on the top the pitch is the constant
  α_h that g = 0 gives;
- *climb* (the rear wheels pivoting on the edge point E = (0, h), no slip there): A = E +
  R·(−cos β, sin β) with s = β, the wheel turning with the axle about E, w = β. It starts at
  sin β0 = (R − h)/R (the wheel touching the edge with the axle at height R) and the wheels are up
  when β = π/2 (the axle over the edge, at the upper level's rolling height h + R).

Kinetic energy T = ½·Mc·|Ḃ|² + ½·Jc·α̇² + ½·Mr·|Ȧ|² + ½·JR·ẇ² + ½·Σ(J_r/r²)·Ċ_x² (the casters
roll on the top; on level ground with α = 0 this is phase 1's, eq 19, and on the rear wheels
phase 2's, eqs 34/38); potential V = g·(Mc·B_y + Mr·A_y). The motor torque τ (and the user's push
on the hand rims) acts between the upper body and the wheels: its generalised force is
τ·∂(w − φ)/∂q = τ·(∂w/∂s, 1). With M(q) the mass matrix, h(q, q̇) = Ṁq̇ − ∂T/∂q and G = ∂g/∂q,

    M·q̈ + h + ∂V/∂q = Q_τ + Gᵀ·N,      G·q̈ + q̇ᵀ·(∂²g/∂q²)·q̇ = 0,

solved for (q̈, N) together (N ≥ 0: the casters pressed on the top). Neither rolling resistance nor
the casters' swivel is modelled.

The wheels' impact on the edge is plastic: the edge's impulse acts at E, fixed in the climb's
motion, the lower ground's vanishes as the wheels leave it, and the casters' (Λ, vertical at their
contact) does no work along the top, so the generalised momentum of the climb's coordinates is kept:
M(q)·q̇⁺ = p⁻ + Gᵀ·Λ with G·q̇⁺ = 0, where p⁻ = Σ m·v⁻·∂(position)/∂q + I·ω⁻·∂(angle)/∂q is the
approach's momentum projected on them.
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca

ROLLING_STAGES = ("approach", "climb")
# Parameters of the functions, in this order: Mc, Jc, l, R, Mr, JR, g, phi0, wheelbase L,
# caster_term Σ J_r/r², caster radius r_c, curb height h.
CLIMB_PARAMS = ("Mc", "Jc", "l", "R", "Mr", "JR", "g", "phi0", "wheelbase", "caster_term", "caster_radius",
                "curb_height")


def _positions(stage: str, q, P):
    """(A, w, B, C, φ) for the coordinates q = (s, α) of ``stage``: the rear axle, the wheel's angle,
    the upper body's centre of mass, the caster axle and the upper body's angle (module docstring)."""
    s, alpha = q[0], q[1]
    R, h = P["R"], P["curb_height"]
    if stage == "approach":
        axle, wheel = ca.vertcat(s, R), s / R
    else:
        axle, wheel = ca.vertcat(-R * ca.cos(s), h + R * ca.sin(s)), s
    phi = P["phi0"] - alpha
    body = axle + P["l"] * ca.vertcat(ca.sin(phi), ca.cos(phi))
    r_c, L = P["caster_radius"], P["wheelbase"]
    caster = axle + ca.vertcat(L * ca.cos(alpha) - (r_c - R) * ca.sin(alpha),
                               L * ca.sin(alpha) + (r_c - R) * ca.cos(alpha))
    return axle, wheel, body, caster, phi


def _symbols():
    q, dq = ca.SX.sym("q", 2), ca.SX.sym("dq", 2)
    p = ca.SX.sym("p", len(CLIMB_PARAMS))
    return q, dq, p, {name: p[i] for i, name in enumerate(CLIMB_PARAMS)}


def _energy(stage, q, dq, P):
    axle, wheel, body, caster, phi = _positions(stage, q, P)

    def rate(expr):
        return ca.jtimes(expr, q, dq)

    T = 0.5 * (P["Mc"] * ca.sumsqr(rate(body)) + P["Jc"] * rate(phi) ** 2 + P["Mr"] * ca.sumsqr(rate(axle))
               + P["JR"] * rate(wheel) ** 2 + P["caster_term"] * rate(caster[0]) ** 2)
    V = P["g"] * (P["Mc"] * body[1] + P["Mr"] * axle[1])
    return T, V, caster[1] - P["caster_radius"] - P["curb_height"]


@lru_cache(maxsize=None)
def rolling_dynamics(stage: str) -> ca.Function:
    """(q̈ [m/s² or rad/s², rad/s²], N [N], ∂N/∂τ [1/m]) = f(q, q̇, τ, p) for ``stage`` ("approach" or
    "climb"):
    the constrained Lagrange equations of the module docstring, q = (s, α) (s the axle's x [m] in the
    approach, β [rad] in the climb), τ [N·m] the torque between the upper body and the rear wheels
    (both together), p ordered as CLIMB_PARAMS. N is the casters' normal force (≥ 0: pressed on the
    curb's top), affine in τ with slope ∂N/∂τ."""
    q, dq, p, P = _symbols()
    tau = ca.SX.sym("tau")
    T, V, g = _energy(stage, q, dq, P)
    M = ca.hessian(T, dq)[0]
    h = ca.jtimes(ca.gradient(T, dq), q, dq) - ca.gradient(T, q)
    G = ca.jacobian(g, q)
    curvature = ca.jtimes(ca.jtimes(g, q, dq), q, dq)
    wheel = _positions(stage, q, P)[1]
    Q = tau * ca.vertcat(ca.jacobian(wheel, q)[0], 1)
    K = ca.blockcat([[M, -G.T], [G, ca.SX.zeros(1, 1)]])
    rhs = ca.vertcat(Q - h - ca.gradient(V, q), -curvature)
    sol = ca.solve(K, rhs)
    return ca.Function(f"rear_climb_{stage}", [q, dq, tau, p], [sol[:2], sol[2], ca.jacobian(sol[2], tau)],
                       ["q", "dq", "tau", "p"], ["ddq", "N", "dN_dtau"])


@lru_cache(maxsize=None)
def rolling_energy(stage: str) -> ca.Function:
    """(T [J], V [J], g [m]) = f(q, q̇, p) for ``stage``: the kinetic and potential energy and the
    casters' height above the curb's top (the constraint, 0 when they are on it)."""
    q, dq, p, P = _symbols()
    T, V, g = _energy(stage, q, dq, P)
    return ca.Function(f"rear_climb_energy_{stage}", [q, dq, p], [T, V, g], ["q", "dq", "p"], ["T", "V", "g"])


@lru_cache(maxsize=None)
def edge_impact() -> ca.Function:
    """(q̇⁺ [rad/s, rad/s], Λ [N·s]) = f(β0, α, v, p): the climb's coordinate rates just after the
    rear wheels, rolling at ``v`` [m/s] with the frame at pitch α [rad] (α̇ = 0), strike the edge at
    β0 [rad], and the casters' vertical impulse Λ (module docstring: generalised momentum kept)."""
    _, _, p, P = _symbols()
    beta0, alpha, v = ca.SX.sym("beta0"), ca.SX.sym("alpha"), ca.SX.sym("v")
    q = ca.vertcat(beta0, alpha)
    axle, wheel, body, caster, phi = _positions("climb", q, P)
    J = {name: ca.jacobian(expr, q) for name, expr in
         (("axle", axle), ("wheel", wheel), ("body", body), ("caster", caster[0]), ("phi", phi))}
    ahead = ca.vertcat(v, 0)  # every point of the frame moves at (v, 0); the wheel spins at v/R
    momentum = (P["Mc"] * J["body"].T @ ahead + P["Mr"] * J["axle"].T @ ahead
                + P["JR"] * (v / P["R"]) * J["wheel"].T + P["caster_term"] * v * J["caster"].T)
    dq = ca.SX.sym("dq", 2)
    T, _, g = _energy("climb", q, dq, P)
    M = ca.hessian(T, dq)[0]
    G = ca.jacobian(g, q)
    K = ca.blockcat([[M, -G.T], [G, ca.SX.zeros(1, 1)]])
    sol = ca.solve(K, ca.vertcat(momentum, 0))
    return ca.Function("rear_climb_edge_impact", [beta0, alpha, v, p], [sol[:2], sol[2]],
                       ["beta0", "alpha", "v", "p"], ["dq", "impulse"])
