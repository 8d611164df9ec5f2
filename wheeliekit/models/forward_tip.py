"""The forward-tipping phase of the seed-000 chair ("phase 3"): the rear wheels off the ground, the chair
pivoting forward about its casters, written once as CasADi functions.

Model. Two bodies, as in phases 1 and 2: the upper body with the frame (mass Mc, inertia Jc about its
centre of mass, the centre of mass l from the rear axle at φ from the ground's normal) and the rear
wheels (mass Mr and inertia JR about their axle, radius R, absolute angle θ, θ > 0 rolling forward).
The casters are points of a circle of radius r_c on the frame: massless, rolling free and without
slip, their swivel ignored, so their axle stays r_c above the ground and the ground's force on them is
a normal force N_c (and, optionally, a rolling resistance f_w·N_c along the ground). The motor torque
τ acts between the frame and the wheels, which spin free (+τ on θ, −τ on φ). Rigid tyres; the ground
is a constant slope α (``p["slope"]``, + uphill; a ramp's change of slope is not modelled here).

Coordinates (the chair's frame: x along the ground from the rear axle's start, y normal to it; gravity
−g·(sin α, cos α)): q = (s, γ, θ) with s [m] the caster axle's travel, γ = φ − φ0 ≥ 0 [rad] the frame's
forward pitch about the caster axle (0: four wheels down), θ [rad] the wheels' absolute angle. The
state is x = (s, ṡ, γ, γ̇, θ, θ̇). Positions, with the frame pitched nose up by a = −γ in
``caster_position`` (the rear axle from the caster axle by the rigid frame):

    caster axle  (x_c, y_c) = (L + s, r_c)
    rear axle    (x_r, y_r) = (x_c − L·cos γ − (r_c − R)·sin γ,  r_c + L·sin γ − (r_c − R)·cos γ)
    upper body   (x_u, y_u) = (x_r + l·sin φ, y_r + l·cos φ),   φ = φ0 + γ

so at γ = 0 the rear axle is at (s, R): phase 1's (R·θ, R) when s = R·θ. Energies:

    T = ½·Mr·(ẋ_r² + ẏ_r²) + ½·JR·θ̇² + ½·Mc·(ẋ_u² + ẏ_u²) + ½·Jc·γ̇²
    V = g·cos α·(Mr·y_r + Mc·y_u) + g·sin α·(Mr·x_r + Mc·x_u)

Lagrange's equations d/dt ∂T/∂q̇ − ∂T/∂q + ∂V/∂q = Q, i.e. M(q)·q̈ = Q − ∂V/∂q + ∂T/∂q − (∂(∂T/∂q̇)/∂q)·q̇,
with the generalised forces Q = (−f_w·N_c·tanh(ṡ/σ) + F_x, −τ + F_x·∂ẋ_p/∂γ̇ + F_y·∂ẏ_p/∂γ̇, τ − F_x·R):
the motor's τ·δ(θ − φ), the casters' rolling resistance at their axle (σ = SIGN_SMOOTHING stands for
sign(ṡ)), and an optional force w = (F_x, F_y) on the rear wheels at their lowest point p, whose
velocity is (ẋ_r − R·θ̇, ẏ_r) (zero in phase 3; the ground's force there in phase 1 makes this phase 1,
a test). N_c is Newton's law normal to the ground for the whole chair,

    N_c = (Mc + Mr)·g·cos α − F_y + Mr·ÿ_r + Mc·ÿ_u,

linear in q̈; with f_w ≠ 0 the two are solved together. The along-ground force at the casters follows
in the same way, F_c = Mr·ẍ_r + Mc·ẍ_u + (Mc + Mr)·g·sin α − F_x, and must be the rolling resistance
(zero with f_w = 0).

Switches. Phase 1 → 3 when phase 1's rear normal force N_r (``rear_contact_forces_phase1``) reaches
zero: γ = γ̇ = 0, s = R·θ, ṡ = R·θ̇ (``tip_start``); the wheels leave the ground with the traction F_t
of phase 1 there, which then vanishes, so q̈ jumps by −M⁻¹·Q(F_t) and N_c − N_f = (Mc + Mr)·ȳ'(0)·γ̈
(ȳ the centre of mass's height); N_c = N_f when F_t = 0 there. Phase 3 → 1 at γ = 0 with γ̇ < 0:
``rear_landing``, a plastic impact of the rear wheels (no bounce, no slip after it).
"""

from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca

from wheeliekit.models.caster_geometry import caster_position
from wheeliekit.models.composition import PARAM_NAMES, by_name
from wheeliekit.models.wheelie import SIGN_SMOOTHING

TIP_STATES = ("s", "ds", "gamma", "dgamma", "theta", "dtheta")
"""The phase-3 state x, in order: s [m], ṡ [m/s], γ [rad], γ̇ [rad/s], θ [rad], θ̇ [rad/s]."""
CASTER_ARGS = ("phi0", "L", "r_c")
"""The ``caster`` argument of the phase-3 functions, in order: φ0 [rad], the wheelbase L [m] (rear axle to
caster axle, along the ground at rest) and the caster radius r_c [m]."""


def _positions(P, q, caster):
    """(x_r, y_r), (x_u, y_u), (x_c, y_c) [m]: the rear axle, the upper body's centre of mass and the
    caster axle at q = (s, γ, θ)."""
    phi0, L, r_c = caster[0], caster[1], caster[2]
    s, gamma = q[0], q[1]
    phi = phi0 + gamma
    # caster_position puts the caster axle at (R·θ, R) + offset; with θ = 0 the offset is that minus (0, R)
    dx, dy = caster_position(phi, ca.SX(0), phi0, P["R"], L, r_c)
    xc, yc = L + s, r_c
    xr, yr = xc - dx, yc - (dy - P["R"])
    xu, yu = xr + P["l"] * ca.sin(phi), yr + P["l"] * ca.cos(phi)
    return (xr, yr), (xu, yu), (xc, yc)


@lru_cache(maxsize=None)
def _lagrange():
    """The symbols and expressions of the phase-3 model (module docstring), shared by its functions."""
    x, u = ca.SX.sym("x", 6), ca.SX.sym("tau")
    p, caster, w = ca.SX.sym("p", len(PARAM_NAMES)), ca.SX.sym("caster", 3), ca.SX.sym("w", 2)
    P = by_name(p)
    q, qd = x[0::2], x[1::2]
    (xr, yr), (xu, yu), _ = _positions(P, q, caster)
    vr, vu = ca.jtimes(ca.vertcat(xr, yr), q, qd), ca.jtimes(ca.vertcat(xu, yu), q, qd)
    T = (0.5 * P["Mr"] * ca.dot(vr, vr) + 0.5 * P["JR"] * qd[2] ** 2 + 0.5 * P["Mc"] * ca.dot(vu, vu)
         + 0.5 * P["Jc"] * qd[1] ** 2)
    slope, g, mass = P["slope"], P["g"], P["Mc"] + P["Mr"]
    V = g * ca.cos(slope) * (P["Mr"] * yr + P["Mc"] * yu) + g * ca.sin(slope) * (P["Mr"] * xr + P["Mc"] * xu)
    dT = ca.gradient(T, qd)
    M = ca.jacobian(dT, qd)
    # the rear wheels' lowest point: velocity (ẋ_r − R·θ̇, ẏ_r)
    contact = ca.vertcat(vr[0] - P["R"] * qd[2], vr[1])
    Jp = ca.jacobian(contact, qd)
    Q = ca.vertcat(0, -u, u) + Jp.T @ w
    rhs = Q - ca.gradient(V, q) + ca.gradient(T, q) - ca.jacobian(dT, q) @ qd
    # the centre of mass of the whole chair: its acceleration = A·q̈ + a0
    com = ca.vertcat(P["Mr"] * xr + P["Mc"] * xu, P["Mr"] * yr + P["Mc"] * yu) / mass
    A = ca.jacobian(com, q)
    a0 = ca.jtimes(A @ qd, q, qd)
    # N_c = n0 + n·q̈ (Newton normal to the ground); the rolling resistance −f_w·N_c·tanh(ṡ/σ) on s
    n0 = mass * g * ca.cos(slope) - w[1] + mass * a0[1]
    n = mass * A[1, :]
    resist = P["f_w"] * ca.tanh(qd[0] / SIGN_SMOOTHING)
    e_s = ca.DM([1.0, 0.0, 0.0])
    qdd = ca.solve(M + resist * e_s @ n, rhs - resist * n0 * e_s)
    normal = n0 + n @ qdd
    along = mass * (A[0, :] @ qdd + a0[0]) + mass * g * ca.sin(slope) - w[0]
    return {"x": x, "u": u, "p": p, "caster": caster, "w": w, "P": P, "q": q, "qd": qd, "T": T, "V": V,
            "M": M, "qdd": qdd, "normal": normal, "along": along, "contact": contact, "Jp": Jp,
            "com": com, "vr": vr, "vu": vu}


@lru_cache(maxsize=None)
def forward_tip() -> ca.Function:
    """ẋ = f(x, τ, p, caster, w): the forward-tipping phase's equations of motion (module docstring).

    x = (s, ṡ, γ, γ̇, θ, θ̇) [m, m/s, rad, rad/s, rad, rad/s] (TIP_STATES), τ [N·m] the motor torque
    (+ on θ, − on φ), p the body's parameter vector (PARAM_NAMES), caster = (φ0 [rad], L [m],
    r_c [m]) (CASTER_ARGS), w = (F_x, F_y) [N] a force on the rear wheels at their lowest point,
    along and normal to the ground (zero in phase 3). M(q)·q̈ = Q − ∂V/∂q + ∂T/∂q − (∂(∂T/∂q̇)/∂q)·q̇ by
    Lagrange, with the casters' rolling resistance f_w·N_c solved together with N_c."""
    e = _lagrange()
    qd, qdd = e["qd"], e["qdd"]
    xdot = ca.vertcat(qd[0], qdd[0], qd[1], qdd[1], qd[2], qdd[2])
    return ca.Function("forward_tip", [e["x"], e["u"], e["p"], e["caster"], e["w"]], [xdot],
                       ["x", "tau", "p", "caster", "w"], ["xdot"])


@lru_cache(maxsize=None)
def forward_tip_energy() -> ca.Function:
    """E = f(x, p, caster): the phase-3 kinetic + potential energy T + V [J] (module docstring), the
    potential measured from the rear axle's start along the slope α and from the ground normal to it:
    conserved when τ = f_w = 0 and w = 0; otherwise dE/dt = τ·(θ̇ − γ̇) − f_w·N_c·tanh(ṡ/σ)·ṡ."""
    e = _lagrange()
    return ca.Function("forward_tip_energy", [e["x"], e["p"], e["caster"]], [e["T"] + e["V"]],
                       ["x", "p", "caster"], ["E"])


@lru_cache(maxsize=None)
def forward_tip_momentum() -> ca.Function:
    """(p_x, p_y) = f(x, p, caster): the whole chair's linear momentum [kg·m/s] along and normal to the
    ground, Mr·v_r + Mc·v_u (the wheels' centre at their axle)."""
    e = _lagrange()
    P = e["P"]
    momentum = P["Mr"] * e["vr"] + P["Mc"] * e["vu"]
    return ca.Function("forward_tip_momentum", [e["x"], e["p"], e["caster"]], [momentum[0], momentum[1]],
                       ["x", "p", "caster"], ["p_x", "p_y"])


@lru_cache(maxsize=None)
def caster_normal_force_tip() -> ca.Function:
    """(N_c, F_c) = f(x, τ, p, caster, w): the ground's force on the casters in phase 3 [N], from Newton's
    law for the whole chair with the accelerations of ``forward_tip`` (arguments as there):

        N_c = (Mc + Mr)·(g·cos α + ÿ_G) − F_y,   F_c = (Mc + Mr)·(ẍ_G + g·sin α) − F_x

    (x_G, y_G) the whole chair's centre of mass. F_c is the along-ground force the casters need; free
    casters can only give their rolling resistance, −f_w·N_c·tanh(ṡ/σ), which it equals (zero with
    f_w = 0: a test). N_c ≤ 0: the casters leave the ground."""
    e = _lagrange()
    return ca.Function("forward_tip_caster_force", [e["x"], e["u"], e["p"], e["caster"], e["w"]],
                       [e["normal"], e["along"]], ["x", "tau", "p", "caster", "w"], ["N_c", "F_c"])


def tip_start(R: float, theta: float, dtheta: float) -> list[float]:
    """The phase-3 state (s, ṡ, γ, γ̇, θ, θ̇) at the switch from phase 1, four wheels down at wheel angle
    ``theta`` θ [rad] and rate ``dtheta`` θ̇ [rad/s] on wheels of radius ``R`` [m]: the frame at
    γ = γ̇ = 0 and the wheels rolling as they leave the ground, s = R·θ, ṡ = R·θ̇."""
    return [float(R) * float(theta), float(R) * float(dtheta), 0.0, 0.0, float(theta), float(dtheta)]


@lru_cache(maxsize=None)
def rear_landing() -> ca.Function:
    """(x⁺, P) = f(x, p, caster): the rear wheels' landing at γ = 0, a plastic impact (no bounce, no slip
    after it); x = x⁻ the phase-3 state there, p and caster as in ``forward_tip``.

    Impulse–momentum in q = (s, γ, θ): M(q)·(q̇⁺ − q̇⁻) = J_pᵀ·(P_t, P_n), with J_p the Jacobian of the
    rear wheels' lowest point's velocity (ẋ_r − R·θ̇, ẏ_r) and (P_t, P_n) [N·s] the impulse there,
    along and normal to the ground; the casters keep their contact (their normal impulse P_c is the
    constraint's, implied by the coordinates). After it the chair rolls on four wheels: γ̇⁺ = 0,
    ṡ⁺ = R·θ̇⁺ — three equations for θ̇⁺, P_t and P_n. The momentum kept is the generalised momentum of
    the rolling motion δq = (R, 0, 1), which the impulses at both contacts do no work on:
    R·p_x + JR·θ̇ (the chair's along-ground momentum p_x changes by P_t, the wheels' spin J_R·θ̇ about
    their axle by −R·P_t). The chair's momentum normal to the ground goes to zero:
    P_c = −(Mc + Mr)·ẏ_G⁻ − P_n, and its angular momentum about the rear contact changes by L·P_c only
    (kept when P_c = 0). P = (P_t, P_n, P_c); the kinetic energy does not increase (a test)."""
    e = _lagrange()
    x, p, caster, P, qd = e["x"], e["p"], e["caster"], e["P"], e["qd"]
    M, Jp = e["M"], e["Jp"]
    rolling = ca.vertcat(P["R"], 0, 1)
    system = ca.horzcat(M @ rolling, -Jp.T)
    sol = ca.solve(system, M @ qd)
    omega, impulse = sol[0], sol[1:]
    after = rolling * omega
    mass = P["Mc"] + P["Mr"]
    A = ca.jacobian(e["com"], e["q"])
    caster_impulse = mass * (A[1, :] @ (after - qd)) - impulse[1]
    x_plus = ca.vertcat(x[0], after[0], x[2], after[1], x[4], after[2])
    return ca.Function("forward_tip_rear_landing", [x, p, caster], [x_plus, ca.vertcat(impulse, caster_impulse)],
                       ["x", "p", "caster"], ["x_plus", "P"])


@lru_cache(maxsize=None)
def rear_landing_rocking() -> ca.Function:
    """(x2⁺, P) = f(x, p, caster): the rear wheels' landing at γ = 0 with the impulse at the rear contact
    only (P_c = 0), the casters free to lift; x = x⁻ the phase-3 state there, p and caster as in
    ``forward_tip``.

    In the free coordinates z = (x_r, y_r, φ, θ) (rear axle, frame angle, wheels' angle) with mass matrix
    M_z: M_z·(ż⁺ − ż⁻) = J_pᵀ·(P_t, P_n) and, plastic and without slip, J_p·ż⁺ = 0 (the rear wheels'
    lowest point stops): six equations for ż⁺ and (P_t, P_n) [N·s]. Kept: the whole chair's angular
    momentum about the rear contact point, and R·p_x + JR·θ̇ (p_x the along-ground momentum, changed by
    P_t; the wheels' spin about their axle by −R·P_t). After it the chair turns about the rear axle:
    the phase-2 state x2⁺ = (φ0, φ̇⁺, s/R, θ̇⁺) [rad, rad/s, rad, rad/s] (phase 2's θ places the axle at
    R·θ). Consistent when φ̇⁺ ≤ 0 (the casters lift: the chair rocks onto its rear wheels), which is
    when ``rear_landing``'s caster impulse P_c < 0; otherwise the casters take an impulse too and
    ``rear_landing`` is the landing. P = (P_t, P_n)."""
    e = _lagrange()
    x, p, caster, P = e["x"], e["p"], e["caster"], e["P"]
    z, zd = ca.SX.sym("z", 4), ca.SX.sym("zd", 4)
    upper = ca.vertcat(z[0] + P["l"] * ca.sin(z[2]), z[1] + P["l"] * ca.cos(z[2]))
    vu = ca.jtimes(upper, z, zd)
    T = (0.5 * P["Mr"] * (zd[0] ** 2 + zd[1] ** 2) + 0.5 * P["JR"] * zd[3] ** 2 + 0.5 * P["Mc"] * ca.dot(vu, vu)
         + 0.5 * P["Jc"] * zd[2] ** 2)
    Mz = ca.jacobian(ca.gradient(T, zd), zd)
    Jp = ca.vertcat(ca.horzcat(1, 0, 0, -P["R"]), ca.horzcat(0, 1, 0, 0))
    before = ca.vertcat(e["vr"], x[3], x[5])
    phi = caster[0] + x[2]
    Mz = ca.substitute(Mz, z[2], phi)
    system = ca.blockcat([[Mz, -Jp.T], [Jp, ca.SX.zeros(2, 2)]])
    sol = ca.solve(system, ca.vertcat(Mz @ before, 0, 0))
    after, impulse = sol[:4], sol[4:]
    x2 = ca.vertcat(phi, after[2], x[0] / P["R"], after[3])
    return ca.Function("forward_tip_rear_landing_rocking", [x, p, caster], [x2, impulse],
                       ["x", "p", "caster"], ["x2_plus", "P"])


def centre_of_mass_at_rest(body, r_c: float) -> tuple[float, float]:
    """(x_0, y_0) [m]: the whole chair's centre of mass (upper body + rear wheels) from the caster axle at
    γ = 0, along and normal to the ground, for ``body`` (a WheelieBody: φ0, l, R, Mc, Mr, wheelbase L)
    and casters of radius ``r_c`` [m]: the rear axle is at (−L, R − r_c), the upper body at
    (−L + l·sin φ0, R − r_c + l·cos φ0)."""
    mass = body.Mc + body.Mr
    x0 = -body.wheelbase + body.Mc * body.l * math.sin(body.phi0) / mass
    y0 = body.R - float(r_c) + body.Mc * body.l * math.cos(body.phi0) / mass
    return x0, y0


def tipping_pitch(body, r_c: float, free_casters: bool = False) -> float:
    """The forward pitch γ [rad] at which the whole chair's centre of mass (upper body + rear wheels) is
    vertically above the caster axle in the gravity frame, on the slope α = ``body.slope``: a static
    forward tip about the casters of radius ``r_c`` [m] (casters held, as on a tilted platform).
    Pitching forward by γ turns the centre of mass (x_0, y_0) (``centre_of_mass_at_rest``) clockwise
    about the caster axle, and "up" is (sin α, cos α) in the chair's frame, so

        γ_tip = α + atan2(−x_0, y_0).

    There the potential energy at a fixed caster position is largest (a test). γ_tip = 0 on the slope
    α = −atan2(−x_0, y_0): with r_c = 0 that is −``stability_of(body, body.Mr).forward_tip_rad``, the
    platform slope at which the rear wheels lift about the caster's contact (a test); with r_c > 0 the
    pivot is the caster axle, r_c higher.

    ``free_casters``: the pitch of no return of the chair on free casters instead, atan2(−x_0, y_0),
    whatever the slope. Free casters take no force along the ground, so the centre of mass accelerates
    down the slope at g·sin α and, in its frame, gravity is g·cos α along the ground's normal: the chair
    at rest on its casters pitches back below that pitch even where the gravity-frame γ_tip is smaller
    (a downhill; a test)."""
    x0, y0 = centre_of_mass_at_rest(body, r_c)
    return math.atan2(-x0, y0) + (0.0 if free_casters else float(body.slope))
