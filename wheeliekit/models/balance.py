"""Self-balancing wheelchair (seed 001 ch. 4), derived by Lagrange in CasADi — not transcribed.

Generalised coordinates q = (φ1, φ2, θ3); the user's lean θ4(t), lateral lean α4(t) and the wheel
heights z1(t), z2(t) are prescribed (with their derivatives). Body velocities are those of eqs
4.1–4.24, energies eqs 4.25–4.30; the Euler–Lagrange equations (eq 4.46) are formed symbolically:
M(q, s)·q̈ = Q − ∂/∂q̇(∂L/∂q̇)… terms, with M = ∂²T/∂q̇². Generalised forces (§4.4): motor torques
(eq 4.34) on the wheels and, reversed, on the chassis (eq 4.44); friction (eq 4.40); rolling
resistance f_R·N/2·r (eq 4.41); slope resistance (eq 4.42); terrain moments F_I (eq 4.43); and a
horizontal force F on the chassis at height h_C, by virtual work.
Then the v/ω coordinates (eqs 4.52–4.57) and the DC motors with inductance (eq 4.39, currents as
states) or without (eq 4.58).
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca

from wheeliekit.params.balance import INERTIA_NAMES, BalanceParams

SCALARS = ("m1", "m2", "m3", "m4", "l3", "l4", "g", "r", "d", "gear", "ke", "km", "R", "L", "f_R",
           "B_m", "B_c")
BALANCE_PARAM_NAMES = SCALARS + tuple(INERTIA_NAMES)
# Prescribed inputs and disturbances w.
W_NAMES = ("theta4", "dtheta4", "ddtheta4", "alpha4", "dalpha4", "ddalpha4",
           "z1", "dz1", "ddz1", "z2", "dz2", "ddz2", "beta", "F_I1", "F_I2", "F", "h_C")
MECH_STATES = ("v", "omega", "dtheta3", "theta3")
SIGN_SMOOTHING = 1e-2  # rad/s


def to_vector(params: BalanceParams) -> list[float]:
    """The balance model's vector of ``params``, in BALANCE_PARAM_NAMES order (SI)."""
    return [float(getattr(params, n)) for n in BALANCE_PARAM_NAMES]


def _unpack(vec, names):
    return {n: vec[i] for i, n in enumerate(names)}


def _energies(P, q, qd, s, sd):
    """T and V of eqs 4.1–4.30 for q = (φ1, φ2, θ3), s = (θ4, α4, z1, z2)."""
    th3 = q[2]
    dphi1, dphi2, dth3 = qd[0], qd[1], qd[2]
    th4, al4, z1, z2 = s[0], s[1], s[2], s[3]
    dth4, dal4, dz1, dz2 = sd[0], sd[1], sd[2], sd[3]
    r, d, l3, l4 = P["r"], P["d"], P["l3"], P["l4"]
    wx = (dz1 - dz2) / (2 * d)  # eqs 4.4, 4.10, 4.16
    wz = r * (dphi1 - dphi2) / (2 * d)  # eqs 4.6, 4.12, 4.18, 4.24
    fwd = r * (dphi1 + dphi2) / 2
    up = (dz1 + dz2) / 2
    a = th3 + th4
    vel = [
        (r * dphi1, 0, dz1),  # eqs 4.1–4.3
        (r * dphi2, 0, dz2),  # eqs 4.7–4.9
        (fwd + l3 * ca.cos(th3) * dth3, 0, up - l3 * ca.sin(th3) * dth3),  # eqs 4.13–4.15
        (fwd + l3 * ca.cos(th3) * dth3 - l4 * ca.sin(al4) * ca.sin(a) * dal4  # eq 4.19
         + l4 * ca.cos(al4) * ca.cos(a) * (dth3 + dth4),
         l4 * ca.cos(al4) * ca.cos(a) * dal4 - l4 * ca.sin(al4) * ca.sin(a) * (dth3 + dth4),  # 4.20
         up - l3 * ca.sin(th3) * dth3 - l4 * ca.sin(al4) * ca.cos(a) * dal4  # eq 4.21
         - l4 * ca.cos(al4) * ca.sin(a) * (dth3 + dth4)),
    ]
    omega = [(wx, dphi1, wz), (wx, dphi2, wz), (wx, dth3, wz), (wx + dal4, dth3 + dth4, wz)]
    T = 0
    for k in range(4):
        m = P[f"m{k + 1}"]
        T += 0.5 * m * sum(c ** 2 for c in vel[k])
        ox, oy, oz = omega[k]
        I = {ax: P[f"I{ax}{k + 1}"] for ax in ("x", "y", "z", "xy", "xz", "yz")}
        T += 0.5 * (I["x"] * ox ** 2 + I["y"] * oy ** 2 + I["z"] * oz ** 2)  # eq 4.25
        T -= I["xy"] * ox * oy + I["xz"] * ox * oz + I["yz"] * oy * oz
    g = P["g"]
    V = (P["m1"] * g * z1 + P["m2"] * g * z2 + P["m3"] * g * ((z1 + z2) / 2 + l3 * ca.cos(th3))
         + P["m4"] * g * ((z1 + z2) / 2 + l3 * ca.cos(th3) + l4 * ca.cos(al4) * ca.cos(a)))  # 4.26–4.30
    return T, V


def _symbols():
    p = ca.SX.sym("p", len(BALANCE_PARAM_NAMES))
    return p, _unpack(p, BALANCE_PARAM_NAMES)


@lru_cache(maxsize=None)
def mechanics() -> ca.Function:
    """(M, rhs) of M·q̈ = rhs for q = (φ1, φ2, θ3), given q̇, wheel torques τ = (τ1, τ2), w."""
    p, P = _symbols()
    q, qd = ca.SX.sym("q", 3), ca.SX.sym("qd", 3)
    tau, w = ca.SX.sym("tau", 2), ca.SX.sym("w", len(W_NAMES))
    W = _unpack(w, W_NAMES)
    s = ca.vertcat(W["theta4"], W["alpha4"], W["z1"], W["z2"])
    sd = ca.vertcat(W["dtheta4"], W["dalpha4"], W["dz1"], W["dz2"])
    sdd = ca.vertcat(W["ddtheta4"], W["ddalpha4"], W["ddz1"], W["ddz2"])
    T, V = _energies(P, q, qd, s, sd)
    L = T - V
    dL_dqd = ca.gradient(L, qd)
    M = ca.jacobian(dL_dqd, qd)
    # d/dt ∂L/∂q̇ = M q̈ + (∂/∂q)·q̇ + (∂/∂s)·ṡ + (∂/∂ṡ)·s̈ ; eq 4.46
    bias = ca.jacobian(dL_dqd, q) @ qd + ca.jacobian(dL_dqd, s) @ sd + ca.jacobian(dL_dqd, sd) @ sdd
    Q = _generalised_forces(P, q, qd, tau, W)
    rhs = Q - bias + ca.gradient(L, q)
    return ca.Function("balance_mechanics", [q, qd, tau, p, w], [M, rhs],
                       ["q", "qd", "tau", "p", "w"], ["M", "rhs"])


def _generalised_forces(P, q, qd, tau, W):
    """§4.4: eqs 4.33–4.45, with the chassis force entered by virtual work."""
    r, th3 = P["r"], q[2]
    weight = (P["m1"] + P["m2"] + P["m3"] + P["m4"]) * P["g"]
    friction = P["B_m"] * P["gear"] + P["B_c"]  # eq 4.40 with R_t = 1/gear
    Q = []
    for k in (0, 1):
        rolling = P["f_R"] * weight * ca.cos(W["beta"]) / 2 * r * ca.tanh(qd[k] / SIGN_SMOOTHING)
        slope = weight / 2 * r * ca.sin(W["beta"])  # eq 4.42, taken with β > 0 uphill
        Q.append(tau[k] - friction * qd[k] - rolling - slope - W[f"F_I{k + 1}"]
                 + W["F"] * r / 2)  # the chassis force also pushes each wheel's contact
    Q.append(-(tau[0] + tau[1]) + W["F"] * W["h_C"] * ca.cos(th3))  # eq 4.44–4.45
    return ca.vertcat(*Q)


def _motor_torque(P, i):
    return P["km"] * P["gear"] * i  # eq 4.34 with R_t = 1/gear


@lru_cache(maxsize=None)
def plant(inductance: bool = False) -> ca.Function:
    """ẋ = f(x, u, p, w): x = (v, ω, θ̇3, θ3[, i1, i2]) (eqs 4.57/4.62), u = (V_a1, V_a2) [V]."""
    p, P = _symbols()
    n = 6 if inductance else 4
    x, u, w = ca.SX.sym("x", n), ca.SX.sym("u", 2), ca.SX.sym("w", len(W_NAMES))
    v, om, dth3, th3 = x[0], x[1], x[2], x[3]
    r, d = P["r"], P["d"]
    dphi = ca.vertcat((v + d * om) / r, (v - d * om) / r)  # eqs 4.54–4.55
    if inductance:
        i = x[4:6]
        di = (-P["R"] * i - P["ke"] * P["gear"] * dphi + u) / P["L"]  # eq 4.39
    else:
        i = (u - P["ke"] * P["gear"] * dphi) / P["R"]  # eq 4.58
    tau = _motor_torque(P, i)
    M, rhs = mechanics()(ca.vertcat(0, 0, th3), ca.vertcat(dphi, dth3), tau, p, w)
    qdd = ca.solve(M, rhs)
    xdot = [r * (qdd[0] + qdd[1]) / 2, r * (qdd[0] - qdd[1]) / (2 * d), qdd[2], dth3]  # 4.52–4.53
    if inductance:
        xdot += [di[0], di[1]]
    return ca.Function("balance_plant_L" if inductance else "balance_plant", [x, u, p, w],
                       [ca.vertcat(*xdot)], ["x", "u", "p", "w"], ["xdot"])


@lru_cache(maxsize=None)
def energy() -> ca.Function:
    """T + V (J) for x = (v, ω, θ̇3, θ3) and w (prescribed motions held)."""
    p, P = _symbols()
    x, w = ca.SX.sym("x", 4), ca.SX.sym("w", len(W_NAMES))
    W = _unpack(w, W_NAMES)
    r, d = P["r"], P["d"]
    qd = ca.vertcat((x[0] + d * x[1]) / r, (x[0] - d * x[1]) / r, x[2])
    s = ca.vertcat(W["theta4"], W["alpha4"], W["z1"], W["z2"])
    sd = ca.vertcat(W["dtheta4"], W["dalpha4"], W["dz1"], W["dz2"])
    T, V = _energies(P, ca.vertcat(0, 0, x[3]), qd, s, sd)
    return ca.Function("balance_energy", [x, p, w], [T + V], ["x", "p", "w"], ["E"])


@lru_cache(maxsize=None)
def mass_matrix() -> ca.Function:
    """M(θ3, w) of the Euler–Lagrange equations in q = (φ1, φ2, θ3)."""
    p = ca.SX.sym("p", len(BALANCE_PARAM_NAMES))
    th3, w = ca.SX.sym("theta3"), ca.SX.sym("w", len(W_NAMES))
    M, _ = mechanics()(ca.vertcat(0, 0, th3), ca.SX.zeros(3), ca.SX.zeros(2), p, w)
    return ca.Function("balance_mass_matrix", [th3, p, w], [M], ["theta3", "p", "w"], ["M"])


@lru_cache(maxsize=None)
def wheel_loads() -> ca.Function:
    """The ground's normal forces on the wheels [N] from the model's vertical force balance.

    Inputs: x = (v, ω, θ̇3, θ3), the pitch acceleration θ̈3 [rad/s²] (the plant's ẋ[2]), p and w. The bodies'
    heights are those of the potential energy (eqs 4.26–4.30), normal to the ground; the normal force is
    N = Σ mᵢ (g cos β + z̈ᵢ), with z̈ from the pitch and the prescribed lean, lateral lean and wheel heights.
    The split between the wheels is quasi-static: the user's lateral offset y4 = l4 sin α4 cos(θ3 + θ4) and the
    centripetal v·ω of every body at its height move load to one wheel, ΔN = M_x / (2d). Outputs ``N`` (both
    wheels) and ``N_min`` (the less loaded wheel, N/2 − |M_x| / (2d)) [N]."""
    p, P = _symbols()
    x, th3dd, w = ca.SX.sym("x", 4), ca.SX.sym("theta3_dd"), ca.SX.sym("w", len(W_NAMES))
    W = _unpack(w, W_NAMES)
    v, om, th3d, th3 = x[0], x[1], x[2], x[3]
    # heights as functions of the pitch, the lean and the lateral lean; time derivatives by the chain rule
    q = ca.SX.sym("q", 3)  # (θ3, θ4, α4)
    qd = ca.vertcat(th3d, W["dtheta4"], W["dalpha4"])
    qdd = ca.vertcat(th3dd, W["ddtheta4"], W["ddalpha4"])
    l3, l4 = P["l3"], P["l4"]
    z3 = l3 * ca.cos(q[0])
    z4 = z3 + l4 * ca.cos(q[2]) * ca.cos(q[0] + q[1])
    at = ca.vertcat(th3, W["theta4"], W["alpha4"])

    def accel(z):
        J = ca.jacobian(z, q)
        H = ca.jacobian(J.T, q)
        return ca.substitute(J @ qdd + qd.T @ H @ qd, q, at)

    base = (W["ddz1"] + W["ddz2"]) / 2
    g_n = P["g"] * ca.cos(W["beta"])
    N = (P["m1"] * (g_n + W["ddz1"]) + P["m2"] * (g_n + W["ddz2"]) + P["m3"] * (g_n + base + accel(z3))
         + P["m4"] * (g_n + base + accel(z4)))
    h3, h4 = P["r"] + l3 * ca.cos(th3), P["r"] + l3 * ca.cos(th3) + l4 * ca.cos(W["alpha4"]) * ca.cos(th3 + W["theta4"])
    y4 = l4 * ca.sin(W["alpha4"]) * ca.cos(th3 + W["theta4"])
    moment = P["m4"] * g_n * y4 + v * om * ((P["m1"] + P["m2"]) * P["r"] + P["m3"] * h3 + P["m4"] * h4)
    N_min = N / 2 - ca.fabs(moment) / (2 * P["d"])
    return ca.Function("balance_wheel_loads", [x, th3dd, p, w], [N, N_min],
                       ["x", "theta3_dd", "p", "w"], ["N", "N_min"])
