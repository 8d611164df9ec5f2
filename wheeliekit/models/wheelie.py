"""The wheelie models of seed 000, written once as CasADi functions f(x, u, p, w).

Phase 1 (four wheels down, 1 DOF): eq 19 with rolling resistance (eq 43) and air drag (eq 44).
Phase 2 (rear wheels only, 2 DOF): eqs 34 and 38. Lift-off: eqs 42 and 62. Touchdown: a plastic
caster impact that keeps the wheel row of the generalised momentum.
Signs: θ > 0 rolls forward; φ > 0 leans the upper body forward of the axle; τ > 0 drives forward
and, by reaction, pitches the upper body back (eq 38).  p is ordered as composition.PARAM_NAMES.

The ground may slope: α = ``p["slope"]`` [rad], + up the direction of travel. Every angle and position
is in the chair's frame (x along the ground, y normal to it; φ from the ground's normal), so φ0, the
casters' contact and the mass matrix are those of level ground, and gravity, turned into that
frame, has components g·cos α normal to the ground and g·sin α down it. From the potential
V = (Mc + Mr)·g·R·θ·sin α + Mc·g·l·cos(φ − α): the θ row gains −(Mc + Mr)·g·R·sin α, the φ row's
Mc·g·l·sin φ becomes Mc·g·l·sin(φ − α), and the normal forces — and with them rolling resistance
(eq 43) — carry cos α. With α = 0 every expression evaluates exactly as on level ground (cos 0 = 1,
sin 0 = 0 multiply and add exactly).

A ramp: the slope changes by Δα = p["ramp_change"] once the axle has travelled s = R·θ = p["ramp_at"].
The change is rounded — the axle follows a circular arc of radius R over R·|Δα| of travel, which is
exactly what it does when the wheel rolls over a convex edge (level to downhill), and an idealisation
without impact for a concave one (level to uphill). Angles stay measured from the ground's normal at
the start, so φ is continuous (it is the body's angle in a fixed frame); the ground there has turned
by β(s) = sign(Δα)·clip((s − ramp_at)/R, 0, |Δα|), the local slope is α(s) = α + β(s), the casters
touch down at φ + β = φ0, and on the arc the axle's path curves (β' = ±1/R): Lagrange's equations with
m12 = Mc·R·l·cos(φ + β) gain the curvature term Mc·R·l·sin(φ + β)·β'·R·θ̇² in the φ row. Without a
ramp (Δα = 0), β ≡ β' ≡ 0 exactly and nothing changes.
"""

from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca
import numpy as np

from wheeliekit.models.composition import PARAM_NAMES, by_name

PHASE2_STATES = ("phi", "dphi", "theta", "dtheta")
PHASE1_STATES = ("theta", "dtheta")
SIGN_SMOOTHING = 1e-2  # rad/s: width of the tanh that stands for sign(θ̇) in resistances


def _ground(P, theta, ramp: bool = True):
    """(α(s), β(s), β'(s)) at the axle's travel s = R·θ: the local slope [rad], the ground's turn
    since the start [rad] and its rate along the path [rad/m] (module docstring); with ``ramp``
    False, the constant slope (α, 0, 0): the expressions are then those of a constant slope, term
    for term."""
    if not ramp:
        return P["slope"], 0, 0
    change = P["ramp_change"]
    turn = ca.sign(change)
    arc = (P["R"] * theta - P["ramp_at"]) / P["R"]  # the arc's angle travelled so far [rad]
    beta = turn * ca.fmin(ca.fmax(arc, 0), ca.fabs(change))
    rate = ca.if_else(ca.logic_and(arc > 0, arc < ca.fabs(change)), turn / P["R"], 0)
    return P["slope"] + beta, beta, rate


def _height(P, theta, ramp: bool = True):
    """The axle's rise [m] along the ground from the start, ∫ sin α(s) ds over s = 0 … R·θ."""
    if not ramp:
        return P["R"] * theta * ca.sin(P["slope"])
    change, R, at = P["ramp_change"], P["R"], P["ramp_at"]
    turn = ca.sign(change)
    s = R * theta
    arc = ca.fmin(ca.fmax(s - at, 0), R * ca.fabs(change))  # path length on the arc
    on_arc = -(R / ca.if_else(turn == 0, 1, turn)) * (ca.cos(P["slope"] + turn * arc / R) - ca.cos(P["slope"]))
    after = ca.fmax(s - at - R * ca.fabs(change), 0) * ca.sin(P["slope"] + change)
    return ca.fmin(s, at) * ca.sin(P["slope"]) + on_arc + after


@lru_cache(maxsize=None)
def ground_turn() -> ca.Function:
    """β = f(θ, p): how far the ground has turned [rad] since the start at wheel angle θ [rad]."""
    theta, p = ca.SX.sym("theta"), ca.SX.sym("p", len(PARAM_NAMES))
    return ca.Function("ground_turn", [theta, p], [_ground(by_name(p), theta)[1]], ["theta", "p"], ["beta"])


def _mass_matrix(P, phi):
    """Eqs 34/38 left-hand side: M(φ) for q = (θ, φ); on a ramp φ is φ + β, the angle to the local
    ground's normal."""
    m11 = P["JR"] + (P["Mr"] + P["Mc"]) * P["R"] ** 2
    m12 = P["Mc"] * P["R"] * P["l"] * ca.cos(phi)
    m22 = P["Jc"] + P["Mc"] * P["l"] ** 2
    return ca.blockcat([[m11, m12], [m12, m22]])


@lru_cache(maxsize=None)
def phase2(ramp: bool = False) -> ca.Function:
    """ẋ = f(x, τ, p, w), x = (φ, φ̇, θ, θ̇), w = (F, d): horizontal force F on the upper body
    at distance d from the axle along its axis, as generalised forces (F·R, F·d·cos φ)."""
    x, u, p, w = ca.SX.sym("x", 4), ca.SX.sym("tau"), ca.SX.sym("p", len(PARAM_NAMES)), ca.SX.sym("w", 2)
    P = by_name(p)
    phi, dphi, dtheta = x[0], x[1], x[3]
    F, d = w[0], w[1]
    slope, (local, beta, rate) = P["slope"], _ground(P, x[2], ramp)
    rolling = P["f_w"] * (P["Mc"] + P["Mr"]) * P["g"] * ca.cos(local) * ca.tanh(dtheta / SIGN_SMOOTHING)
    rhs = ca.vertcat(
        u - rolling * P["R"] + P["Mc"] * P["R"] * P["l"] * dphi ** 2 * ca.sin(phi + beta) + F * P["R"]
        - (P["Mc"] + P["Mr"]) * P["g"] * P["R"] * ca.sin(local),
        -u + P["Mc"] * P["g"] * P["l"] * ca.sin(phi - slope) + F * d * ca.cos(phi)
        + P["Mc"] * P["R"] * P["l"] * ca.sin(phi + beta) * rate * P["R"] * dtheta ** 2,
    )
    acc = ca.solve(_mass_matrix(P, phi + beta), rhs)
    xdot = ca.vertcat(dphi, acc[1], dtheta, acc[0])
    return ca.Function("wheelie_phase2" + ("_ramp" if ramp else ""), [x, u, p, w], [xdot], ["x", "tau", "p", "w"], ["xdot"])


@lru_cache(maxsize=None)
def rear_contact_forces() -> ca.Function:
    """(F_t, N) = f(x, τ, p, w): the ground's force on the rear wheels in phase 2 on a constant slope α
    (N; x = (φ, φ̇, θ, θ̇), w = (F, d) as in ``phase2``), in the chair's frame: F_t along the ground,
    forward > 0, and N normal to it. Newton's law for the whole chair (upper body at
    (R·θ + l·sin φ, l·cos φ) from the axle's start, wheels at the axle), the accelerations from
    ``phase2``:

        F_t = (Mc + Mr)·R·θ̈ + Mc·l·(φ̈·cos φ − φ̇²·sin φ) + (Mc + Mr)·g·sin α − F
        N   = (Mc + Mr)·g·cos α − Mc·l·(φ̈·sin φ + φ̇²·cos φ)

    F_t is the friction the wheels need (the wheel's own moment balance gives the same,
    (τ − J_R·θ̈)/R minus the rolling resistance: a test); |F_t|/N ≤ μ is traction."""
    x, u, p, w = ca.SX.sym("x", 4), ca.SX.sym("tau"), ca.SX.sym("p", len(PARAM_NAMES)), ca.SX.sym("w", 2)
    P = by_name(p)
    xdot = phase2()(x, u, p, w)
    phi, dphi, ddphi, ddtheta = x[0], x[1], xdot[1], xdot[3]
    mass, slope = P["Mc"] + P["Mr"], P["slope"]
    tangential = (mass * P["R"] * ddtheta + P["Mc"] * P["l"] * (ddphi * ca.cos(phi) - dphi ** 2 * ca.sin(phi))
                  + mass * P["g"] * ca.sin(slope) - w[0])
    normal = mass * P["g"] * ca.cos(slope) - P["Mc"] * P["l"] * (ddphi * ca.sin(phi) + dphi ** 2 * ca.cos(phi))
    return ca.Function("wheelie_rear_contact", [x, u, p, w], [tangential, normal], ["x", "tau", "p", "w"],
                       ["F_t", "N"])


def rear_traction(states, torques, p) -> np.ndarray:
    """F_t/N at the rear wheels (``rear_contact_forces``, no push) at many phase-2 samples in one mapped
    call: ``states`` (n, 4) rows of (φ, φ̇, θ, θ̇) [rad, rad/s], ``torques`` (n,) τ [N·m], ``p`` the
    body's parameter vector. Returns the n ratios [-]."""
    states, torques = np.atleast_2d(np.asarray(states, float)), np.asarray(torques, float).ravel()
    if not torques.size:
        return np.array([])
    F_t, N = (np.asarray(v).ravel() for v in rear_contact_forces().map(torques.size)(
        states.T, torques[None, :], p, [0.0, 0.0]))
    return F_t / N


@lru_cache(maxsize=None)
def rear_contact_forces_phase1() -> ca.Function:
    """(F_t, N_r) = f(x, τ, p, w, phi0, L): the ground's force on the rear wheels with four wheels down
    (phase 1, x = (θ, θ̇), w = (F, d) as in ``front_normal_force``) on a constant slope α (N): the
    normal force is the weight's normal component less what the casters carry,
    N_r = (Mc + Mr)·g·cos α − N_f, and the tangential force the wheel's own moment balance,
    F_t = (τ − J_R·θ̈)/R − f_w·(Mc + Mr)·g·cos α·tanh(θ̇/s) (the rolling resistance counted at the rear
    wheels; the casters roll free). At lift-off (N_f = 0) both equal ``rear_contact_forces`` at φ = φ0,
    φ̇ = 0 (a test)."""
    x, u, p, w = ca.SX.sym("x", 2), ca.SX.sym("tau"), ca.SX.sym("p", len(PARAM_NAMES)), ca.SX.sym("w", 2)
    phi0, L = ca.SX.sym("phi0"), ca.SX.sym("L")
    P = by_name(p)
    mass, slope = P["Mc"] + P["Mr"], P["slope"]
    ddtheta = phase1()(x, u, p, ca.vertcat(0, w[0]))[1]
    rolling = P["f_w"] * mass * P["g"] * ca.cos(slope) * ca.tanh(x[1] / SIGN_SMOOTHING)
    tangential = (u - P["JR"] * ddtheta) / P["R"] - rolling
    normal = mass * P["g"] * ca.cos(slope) - front_normal_force()(x, u, p, w, phi0, L)
    return ca.Function("wheelie_rear_contact_phase1", [x, u, p, w, phi0, L], [tangential, normal],
                       ["x", "tau", "p", "w", "phi0", "L"], ["F_t", "N"])


@lru_cache(maxsize=None)
def caster_impact(ramp: bool = False) -> ca.Function:
    """x⁺ = f(x, p, phi0): touchdown as a plastic caster impact at φ = φ0 (x = (φ, φ̇, θ, θ̇)).

    φ̇⁺ = 0 and the θ row of the generalised momentum M(φ0)·q̇ (eqs 34/38) is kept:
    θ̇⁺ = θ̇⁻ + M12/M11·φ̇⁻. On a ramp the casters land at φ0 from the local ground: φ⁺ = φ0 − β.
    """
    x, p, phi0 = ca.SX.sym("x", 4), ca.SX.sym("p", len(PARAM_NAMES)), ca.SX.sym("phi0")
    P = by_name(p)
    M = _mass_matrix(P, phi0)
    after = ca.vertcat(phi0 - _ground(P, x[2], ramp)[1], 0, x[2], x[3] + M[0, 1] / M[0, 0] * x[1])
    return ca.Function("wheelie_caster_impact" + ("_ramp" if ramp else ""), [x, p, phi0], [after], ["x", "p", "phi0"], ["x_plus"])


@lru_cache(maxsize=None)
def phase2_energy(ramp: bool = False) -> ca.Function:
    """Kinetic + potential energy of phase 2 (J): conserved when τ = F = f_w = 0. The potential is
    measured from the axle's start along the ground: (Mc + Mr)·g·h(s) + Mc·g·l·cos(φ − α), h the
    axle's rise (R·θ·sin α on a constant slope)."""
    x, p = ca.SX.sym("x", 4), ca.SX.sym("p", len(PARAM_NAMES))
    P = by_name(p)
    qdot = ca.vertcat(x[3], x[1])
    slope, beta = P["slope"], _ground(P, x[2], ramp)[1]
    energy = (0.5 * ca.dot(qdot, _mass_matrix(P, x[0] + beta) @ qdot)
              + P["Mc"] * P["g"] * P["l"] * ca.cos(x[0] - slope)
              + (P["Mc"] + P["Mr"]) * P["g"] * _height(P, x[2], ramp))
    return ca.Function("wheelie_phase2_energy" + ("_ramp" if ramp else ""), [x, p], [energy], ["x", "p"], ["E"])


@lru_cache(maxsize=None)
def phase1(ramp: bool = False) -> ca.Function:
    """ẋ = f(x, τ, p, w), x = (θ, θ̇), w = (wind speed, push F along the ground): eqs 19, 43 and 44,
    on a slope α: rolling resistance on the normal force M·g·cos α and the weight's component
    M·g·sin α down the slope."""
    x, u, p, w = ca.SX.sym("x", 2), ca.SX.sym("tau"), ca.SX.sym("p", len(PARAM_NAMES)), ca.SX.sym("w", 2)
    P = by_name(p)
    v = P["R"] * x[1]
    local = _ground(P, x[0], ramp)[0]  # the slope under the rear wheels
    inertia = P["M_total"] + P["JR"] / P["R"] ** 2 + P["caster_term"]  # eq 19
    rolling = P["f_w"] * P["M_total"] * P["g"] * ca.cos(local) * ca.tanh(x[1] / SIGN_SMOOTHING)  # F_R + F_r
    drag = P["drag_factor"] * (v - w[0]) * ca.fabs(v - w[0])  # eq 44, signed
    vdot = (u / P["R"] + w[1] - rolling - drag - P["M_total"] * P["g"] * ca.sin(local)) / inertia
    return ca.Function("wheelie_phase1" + ("_ramp" if ramp else ""), [x, u, p, w], [ca.vertcat(x[1], vdot / P["R"])],
                       ["x", "tau", "p", "w"], ["xdot"])


@lru_cache(maxsize=None)
def liftoff() -> ca.Function:
    """(a_nf, τ_nf) = f(p, dx_cg, h_cg): eq 42 and eq 62 with F_R + F_r = f_w·M·g (eq 43).

    On a slope α (dx_cg, h_cg in the chair's frame) the casters unload when the moment of the
    weight's normal component about the rear contact, M·g·cos α·dx, is met by that of the inertial
    force and the weight's component down the slope, M·(a + g·sin α)·h: a_nf = g·cos α·dx/h − g·sin α;
    the torque adds the rolling resistance on g·cos α and the weight's pull down the slope."""
    p, dx, h = ca.SX.sym("p", len(PARAM_NAMES)), ca.SX.sym("dx_cg"), ca.SX.sym("h_cg")
    P = by_name(p)
    slope = P["slope"]
    accel = P["g"] * ca.cos(slope) * dx / h - P["g"] * ca.sin(slope)
    inertia = P["M_total"] + P["JR"] / P["R"] ** 2 + P["caster_term"]
    torque = P["R"] * (inertia * accel + P["f_w"] * P["M_total"] * P["g"] * ca.cos(slope)
                       + P["M_total"] * P["g"] * ca.sin(slope))
    return ca.Function("wheelie_liftoff", [p, dx, h], [accel, torque],
                       ["p", "dx_cg", "h_cg"], ["accel", "tau"])


@lru_cache(maxsize=None)
def front_normal_force(ramp: bool = False) -> ca.Function:
    """N_f = f(x, τ, p, w, phi0, L): caster normal force in phase 1 (N, both casters).

    w = (F, d) as in phase 2. Phase 1 is phase 2 held at φ = φ0, φ̇ = 0 by the casters (at
    horizontal distance L from the axle): eq 38 with φ̈ = 0 and θ̈ from eq 19 gives the constraint
    force. N_f = 0 is lift-off; unlike eqs 41–42 this keeps the wheels' spin inertia and puts
    their weight on the axle. On a slope the weight's moment is Mc·g·l·sin(φ0 − α) (module docstring).
    """
    x, u, p, w = ca.SX.sym("x", 2), ca.SX.sym("tau"), ca.SX.sym("p", len(PARAM_NAMES)), ca.SX.sym("w", 2)
    phi0, L = ca.SX.sym("phi0"), ca.SX.sym("L")
    P = by_name(p)
    theta_ddot = phase1(ramp)(x, u, p, ca.vertcat(0, w[0]))[1]  # eq 19, no wind
    m12 = _mass_matrix(P, phi0)[0, 1]
    local = _ground(P, x[0], ramp)[0]  # the slope under the rear wheels
    moment = (-u + P["Mc"] * P["g"] * P["l"] * ca.sin(phi0 - local) + w[0] * w[1] * ca.cos(phi0)
              - m12 * theta_ddot)
    return ca.Function("wheelie_front_normal" + ("_ramp" if ramp else ""), [x, u, p, w, phi0, L], [moment / L],
                       ["x", "tau", "p", "w", "phi0", "L"], ["N_f"])


def slope_balance(body) -> tuple[float, float]:
    """(φ*, τ*): the frame angle [rad, from the ground's normal] and the motor torque [N·m] that hold
    the chair still on its rear wheels on the slope α = body.slope.

    At rest the θ row needs τ* = (Mc + Mr)·g·R·sin α (the weight's pull down the slope) and the φ row
    τ* = Mc·g·l·sin(φ* − α): φ* = α + asin((Mc + Mr)·R·sin α / (Mc·l)) — the upper body a little
    forward of the vertical above the axle, so that its weight's moment balances the motor's
    reaction. Level ground: (0, 0) exactly. NaN when the motor's reaction cannot be balanced."""
    a = float(body.slope)
    tau = (body.Mc + body.Mr) * body.g * body.R * math.sin(a)
    ratio = tau / (body.Mc * body.g * body.l)
    phi = a + math.asin(ratio) if abs(ratio) <= 1.0 else float("nan")
    return phi, tau


def four_wheel_holding_torque(body) -> float:
    """The motor torque [N·m] that holds the chair ``body`` still with four wheels down
    on the slope α = body.slope (eq 19 at rest): M_total·g·R·sin α (rolling resistance
    does not act at rest)."""
    return body.M_total * body.g * body.R * math.sin(float(body.slope))
