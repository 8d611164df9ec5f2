"""The wheelie with the user's trunk as a second body (seed 000 §5 discussion: a 'trunk backwards
motion just before lift off'), derived once by Lagrange in CasADi.

Bodies: the rear wheels (Mr, JR; eq 34's reading); the *base* — chair frame and the user's lower body,
rigid with the frame; the *HAT* (head, arms and trunk; Winter's 0.678 M, centre of mass 0.626 of the
hip–shoulder segment, radius of gyration 0.496; seed 000 app. 6.1) pivoting at the hip.
Generalised coordinates q = (θ, φ, ψ): wheel angle, the frame's angle — φ is the angle of the whole
upper body's centre of mass from the vertical with the trunk at ψ = 0, exactly eqs 34/38's φ — and
ψ, the trunk relative to the frame (> 0 forward; ψ = 0 the seated posture of app. 6.1).
Inputs: the motor torque τ (wheel against frame, as eqs 34/38) and the user's hip torque τ_h (HAT
against frame). The backrest at ψ_b is a cushion that only pushes: τ_b = pen²·(k_b − c_b·ψ̇),
pen = max(0, ψ_b − ψ) (Hunt–Crossley contact, n = 2). Phase 2 (eqs 34/38 extended):
M(q)·q̈ + b(q, q̇) = Q. Phase 1: the frame rests on the casters
(φ ≡ φ0), the trunk is free, and the φ row gives the casters' normal force N_f (lift-off: N_f = 0,
eqs 41–42 with the trunk's reaction). With ψ held the model is eqs 34/38 (tests, to 1e-12).
Coordinates of points are in the frame, relative to the rear axle with four wheels down, x forward,
y up, in metres; p is ordered as TRUNK_PARAM_NAMES. On a slope α (p["slope"], + up the direction of
travel) x runs along the ground and y normal to it, as in models/wheelie.py: gravity has components
g·cos α along −y and g·sin α along −x, V = g·Σ m·(y·cos α + x·sin α), and rolling resistance acts
on the normal force, g·cos α. With α = 0 every expression evaluates as on level ground.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from functools import lru_cache

import casadi as ca
import numpy as np

from wheeliekit.models.composition import WheelieBody, compose
from wheeliekit.models.wheelie import SIGN_SMOOTHING
from wheeliekit.params import anthropometry as anthro
from wheeliekit.params.anthropometry import seated_user
from wheeliekit.params.trunk import TrunkParams
from wheeliekit.params.wheelie import WheelieParams

TRUNK_PARAM_NAMES = ("Mb", "Jb", "xb", "yb", "mh", "Jh", "xh", "yh", "ch", "R", "Mr", "JR", "g",
                     "f_w", "caster_term", "drag_factor", "L", "phi0", "psi_b", "k_b", "c_b", "slope")
TRUNK_STATES = ("phi", "dphi", "theta", "dtheta", "psi", "dpsi")  # phase 2
TRUNK_PHASE1_STATES = ("theta", "dtheta", "psi", "dpsi")  # φ = φ0, φ̇ = 0 on the casters


@dataclass(frozen=True)
class TrunkBody:
    """Two upper bodies of the trunk model (SI; points relative to the axle, four wheels down).

    ``rigid`` is the one-body WheelieBody the same parameters compose to (trunk at ψ = 0)."""

    Mb: float
    """Base's mass: chair frame + the user's lower body [kg]."""
    Jb: float
    """Base's inertia about its own centre of mass (with its calibrated share)
    [kg·m²]."""
    xb: float
    """Base's centre of mass forward of the axle [m]."""
    yb: float
    """Base's centre of mass above the axle [m]."""
    mh: float
    """HAT's mass (0.678 M) [kg]."""
    Jh: float
    """HAT's inertia about its own centre of mass (with its calibrated share)
    [kg·m²]."""
    xh: float
    """Hip forward of the axle [m]."""
    yh: float
    """Hip above the axle [m]."""
    ch: float
    """Hip to the HAT's centre of mass (0.626 of the hip–shoulder length) [m]."""
    psi_b: float
    """The backrest: the trunk touches it at ψ = ψ_b [rad]."""
    k_b: float
    """Backrest cushion stiffness, τ_b = pen²·(k_b − c_b·ψ̇) [N·m/rad²]."""
    c_b: float
    """Backrest cushion damping (Hunt–Crossley) [N·m·s/rad³]."""
    hat_length: float
    """Hip to shoulder [m]."""
    hat_inertia_share: float
    """Share of the calibrated extra inertia given to the HAT [-]."""
    extra_inertia: float
    """Calibrated Jc minus the Winter composition's (reading.jc_scale) [kg·m²]."""
    rigid: WheelieBody = field(repr=False)
    """The one-body WheelieBody of the same parameters (trunk at ψ = 0)."""
    points: dict = field(repr=False, default_factory=dict)
    """Named drawing points, name → (x, y) [m], and wheel, caster and head radii [m]."""

    def to_vector(self) -> list[float]:
        """The symbolic model's parameter vector, in TRUNK_PARAM_NAMES order."""
        r = self.rigid
        values = {**asdict(self), "R": r.R, "Mr": r.Mr, "JR": r.JR, "g": r.g, "f_w": r.f_w,
                  "caster_term": r.caster_term, "drag_factor": r.drag_factor, "L": r.wheelbase,
                  "phi0": r.phi0, "slope": r.slope}
        return [float(values[name]) for name in TRUNK_PARAM_NAMES]

    def coefficients(self) -> dict:
        """The two bodies' coefficients, named as in TRUNK_PARAM_NAMES (SI)."""
        return dict(zip(TRUNK_PARAM_NAMES, self.to_vector()))

    def to_dict(self) -> dict:
        """Every field but the drawing's points (SI units, as in the fields'
        docstrings), with ``rigid`` as its own dict."""
        out = {k: v for k, v in asdict(self).items() if k not in ("rigid", "points")}
        return {**out, "rigid": self.rigid.to_dict()}

    def hat_com(self, psi: float) -> np.ndarray:
        """HAT centre of mass (x, y) [m], trunk at ``psi`` [rad], four wheels down."""
        return np.array([self.xh + self.ch * np.sin(psi), self.yh + self.ch * np.cos(psi)])

    def rigid_at(self, psi: float) -> WheelieBody:
        """The one-body WheelieBody with the trunk held at ``psi`` ψ [rad] (eqs 34/38,
        42, 62 then apply as they are)."""
        masses = np.array([self.Mb, self.mh])
        coms = np.array([[self.xb, self.yb], self.hat_com(psi)])
        Mc = float(masses.sum())
        q = masses @ coms / Mc
        Jc = float(self.Jb + self.Jh + (masses * ((coms - q) ** 2).sum(axis=1)).sum())
        r = self.rigid
        return replace(r, Mc=Mc, Jc=Jc, l=float(np.hypot(*q)), phi0=float(np.arctan2(q[0], q[1])),
                       dx_cg=float(q[0]), h_cg=float(q[1] + r.R), M_total=Mc + r.Mr)


def compose_trunk(params: WheelieParams, trunk: TrunkParams | None = None) -> TrunkBody:
    """Split the composed upper body (eqs 60–61, app. 6.1) at the hip into base and HAT.

    The calibrated extra inertia Jc·(1 − 1/jc_scale) goes to the HAT's own inertia by
    ``trunk.hat_inertia_share`` and to the base's by the rest, so that the trunk held at ψ = 0 has
    the calibrated Mc, Jc, l, φ0 of compose(params) exactly. The backrest sits at trunk.psi_min."""
    trunk = trunk or TrunkParams()
    hat_inertia_share = trunk.hat_inertia_share
    rigid = compose(params)
    user = seated_user(params.user.stature, params.user.body_mass)
    chair = params.chair
    seg = user.segments
    hat = seg[seg["segment"] == "hat"].iloc[0]
    lower = seg[seg["segment"] != "hat"]
    axle = np.array([user.shoulder[0] - params.user.offset, -(chair.hip_height - rigid.R)])  # hip frame
    # Base: frame + both legs (count 2), about the hip, then relative to the axle.
    masses = np.append(lower["count"] * lower["mass"], chair.frame_mass)
    coms = np.vstack([lower[["com_x", "com_y"]].to_numpy(), [chair.frame_com_x, chair.frame_com_y]])
    own = np.append(lower["count"] * lower["inertia_own"], chair.frame_inertia)
    Mb = float(masses.sum())
    cb = masses @ coms / Mb
    Jb0 = float((own + masses * ((coms - cb) ** 2).sum(axis=1)).sum())
    mh, ch, Jh0 = float(hat["mass"]), float(hat["com_y"]), float(hat["inertia_own"])
    base, hip = cb - axle, -axle
    ch_vec = hip + np.array([0.0, ch])
    q = (Mb * base + mh * ch_vec) / (Mb + mh)
    composed = Jb0 + Jh0 + Mb * float(((base - q) ** 2).sum()) + mh * float(((ch_vec - q) ** 2).sum())
    extra = rigid.Jc - composed
    body = TrunkBody(Mb=Mb, Jb=Jb0 + (1.0 - hat_inertia_share) * extra, xb=float(base[0]), yb=float(base[1]),
                     mh=mh, Jh=Jh0 + hat_inertia_share * extra, xh=float(hip[0]), yh=float(hip[1]), ch=ch,
                     psi_b=trunk.psi_min, k_b=trunk.backrest_stiffness, c_b=trunk.backrest_damping,
                     hat_length=float(hat["length"]), hat_inertia_share=float(hat_inertia_share),
                     extra_inertia=float(extra), rigid=rigid)
    return replace(body, points=_drawing_points(params, -axle, rigid))


def _drawing_points(params: WheelieParams, hip: np.ndarray, rigid: WheelieBody) -> dict:
    """Named points of the chair and the seated user for drawings (app. 6.1 posture; m)."""
    H, chair = params.user.stature, params.chair
    thigh = (anthro.HIP_HEIGHT - anthro.KNEE_HEIGHT) * H
    leg = (anthro.KNEE_HEIGHT - anthro.ANKLE_HEIGHT) * H
    ankle_h = anthro.ANKLE_HEIGHT * H
    foot = anthro.FOOT_FORWARD_FRACTION * anthro.FOOT_LENGTH * H
    hat = (anthro.SHOULDER_HEIGHT - anthro.HIP_HEIGHT) * H
    hx, hy = hip
    R, L, r = rigid.R, chair.wheelbase, chair.caster_radius
    pts = {
        "hip": (hx, hy), "knee": (hx + thigh, hy), "ankle": (hx + thigh, hy - leg),
        "toe": (hx + thigh + foot, hy - leg - ankle_h),
        "shoulder": (hx, hy + hat), "head": (hx, hy + hat + 0.07 * H),
        "caster": (L, r - R), "seat_front": (hx + thigh, hy - 0.02),
        "seat_back": (hx - 0.05, hy - 0.02), "back_top": (hx - 0.08, hy + 0.40),
        "footrest": (hx + thigh + 0.05, hy - leg - ankle_h),
    }
    return {k: (float(x), float(y)) for k, (x, y) in pts.items()} | {
        "wheel_radius": float(R), "caster_radius": float(r), "head_radius": float(0.06 * H)}


# -- the symbolic model ---------------------------------------------------------------------------

def _P(p):
    return {name: p[i] for i, name in enumerate(TRUNK_PARAM_NAMES)}


def _rot(alpha, x, y):
    """A frame point (x, y) after the frame pitches forward by α (clockwise, as φ)."""
    return ca.vertcat(x * ca.cos(alpha) + y * ca.sin(alpha), -x * ca.sin(alpha) + y * ca.cos(alpha))


def _positions(P, q):
    """Centres of mass of the base and the HAT in the world (axle at (Rθ, R)), m."""
    theta, phi, psi = q[0], q[1], q[2]
    alpha = phi - P["phi0"]
    axle = ca.vertcat(P["R"] * theta, P["R"])
    base = axle + _rot(alpha, P["xb"], P["yb"])
    hat = axle + _rot(alpha, P["xh"] + P["ch"] * ca.sin(psi), P["yh"] + P["ch"] * ca.cos(psi))
    return base, hat


@lru_cache(maxsize=None)
def trunk_lagrangian() -> ca.Function:
    """(M, b, E) = f(q, q̇, p): M(q)·q̈ + b(q, q̇) = Q from the Lagrangian T − V; E = T + V (J).

    Velocities by rigid-body kinematics, v = v_axle + ω × r (ω clockwise, as φ̇): the base turns
    with φ̇, the hip with the frame, the HAT about the hip with φ̇ + ψ̇; so T holds |r|² as constants
    rather than sin² + cos² that SX would not simplify."""
    q, qd, p = ca.SX.sym("q", 3), ca.SX.sym("qd", 3), ca.SX.sym("p", len(TRUNK_PARAM_NAMES))
    P = _P(p)
    alpha, psi = q[1] - P["phi0"], q[2]
    dth, dphi, dhat = qd[0], qd[1], qd[1] + qd[2]
    base_y = -P["xb"] * ca.sin(alpha) + P["yb"] * ca.cos(alpha)  # heights above the axle
    hip_y = -P["xh"] * ca.sin(alpha) + P["yh"] * ca.cos(alpha)
    hat_y = P["ch"] * ca.cos(alpha + psi)  # HAT centre of mass above the hip
    hip_dot_hat = P["ch"] * (P["xh"] * ca.sin(psi) + P["yh"] * ca.cos(psi))  # hip · (HAT − hip)
    vx = P["R"] * dth  # axle speed; ω × r adds (ω·r_y, −ω·r_x)
    T = (0.5 * (P["JR"] + (P["Mr"] + P["Mb"] + P["mh"]) * P["R"] ** 2) * dth ** 2
         + vx * (P["Mb"] * dphi * base_y + P["mh"] * (dphi * hip_y + dhat * hat_y))
         + 0.5 * (P["Jb"] + P["Mb"] * (P["xb"] ** 2 + P["yb"] ** 2)
                  + P["mh"] * (P["xh"] ** 2 + P["yh"] ** 2)) * dphi ** 2
         + 0.5 * (P["Jh"] + P["mh"] * P["ch"] ** 2) * dhat ** 2
         + P["mh"] * dphi * dhat * hip_dot_hat)
    base_x = P["xb"] * ca.cos(alpha) + P["yb"] * ca.sin(alpha)  # along the ground from the axle
    hat_x = P["xh"] * ca.cos(alpha) + P["yh"] * ca.sin(alpha) + P["ch"] * ca.sin(alpha + psi)
    slope, travelled = P["slope"], P["R"] * q[0]
    V = (P["g"] * ca.cos(slope) * (P["Mb"] * base_y + P["mh"] * (hip_y + hat_y))
         + P["g"] * ca.sin(slope) * (P["Mb"] * base_x + P["mh"] * hat_x + (P["Mb"] + P["mh"] + P["Mr"]) * travelled))
    M = ca.hessian(T, qd)[0]
    b = ca.jtimes(M @ qd, q, qd) - ca.gradient(T, q) + ca.gradient(V, q)
    return ca.Function("trunk_lagrangian", [q, qd, p], [M, b, T + V], ["q", "qd", "p"], ["M", "b", "E"])


def _backrest(P, psi, dpsi):
    """The backrest's push on the trunk (N·m, forward > 0): zero off the cushion, C¹ at contact."""
    pen = ca.fmax(0, P["psi_b"] - psi)
    return pen ** 2 * (P["k_b"] - P["c_b"] * dpsi)


def _generalised_forces(P, q, qd, u, w):
    """Q of τ (wheel vs frame), τ_h and the backrest (HAT vs frame), rolling resistance (eq 43) and
    w = (F, d): a horizontal force F on the upper body at d from the axle along φ, as phase 2's w."""
    rolling = P["f_w"] * (P["Mb"] + P["mh"] + P["Mr"]) * P["g"] * ca.cos(P["slope"]) * ca.tanh(qd[0] / SIGN_SMOOTHING)
    return ca.vertcat(u[0] - rolling * P["R"] + w[0] * P["R"], -u[0] + w[0] * w[1] * ca.cos(q[1]),
                      u[1] + _backrest(P, q[2], qd[2]))


@lru_cache(maxsize=None)
def trunk_phase2(locked: bool = False) -> ca.Function:
    """(ẋ, τ_h, τ_b) = f(x, u, p, w), x = (φ, φ̇, θ, θ̇, ψ, ψ̇), u = (τ, τ_h): eqs 34/38 with the trunk.

    locked: ψ̈ = 0 and u[1] is ignored; τ_h is then the hip torque that holds the trunk (beyond
    the backrest's τ_b)."""
    x, u, p, w = ca.SX.sym("x", 6), ca.SX.sym("u", 2), ca.SX.sym("p", len(TRUNK_PARAM_NAMES)), ca.SX.sym("w", 2)
    P = _P(p)
    q, qd = ca.vertcat(x[2], x[0], x[4]), ca.vertcat(x[3], x[1], x[5])
    M, b, _ = trunk_lagrangian()(q, qd, p)
    Q = _generalised_forces(P, q, qd, u, w)
    tau_b = _backrest(P, x[4], x[5])
    if locked:
        acc2 = ca.solve(M[:2, :2], Q[:2] - b[:2])
        acc = ca.vertcat(acc2, 0)
        tau_h = M[2, :2] @ acc2 + b[2] - tau_b
    else:
        acc, tau_h = ca.solve(M, Q - b), u[1]
    xdot = ca.vertcat(x[1], acc[1], x[3], acc[0], x[5], acc[2])
    name = "trunk_phase2_locked" if locked else "trunk_phase2"
    return ca.Function(name, [x, u, p, w], [xdot, tau_h, tau_b], ["x", "u", "p", "w"],
                       ["xdot", "tau_h", "tau_b"])


@lru_cache(maxsize=None)
def trunk_phase1(locked: bool = False) -> ca.Function:
    """(ẋ, τ_h, τ_b, N_f) = f(x, u, p, w), x = (θ, θ̇, ψ, ψ̇): the frame on the casters (φ = φ0,
    φ̇ = 0), eq 19 with the trunk free, air drag (eq 44, no wind) and the casters' spin (J_r/r²).

    N_f is the casters' normal force (N; L from the axle): the φ row of M·q̈ + b = Q − (0, N_f·L, 0).
    locked: ψ̈ = 0 and τ_h is the hip torque that holds the trunk (beyond the backrest's τ_b)."""
    x, u, p, w = ca.SX.sym("x", 4), ca.SX.sym("u", 2), ca.SX.sym("p", len(TRUNK_PARAM_NAMES)), ca.SX.sym("w", 2)
    P = _P(p)
    q, qd = ca.vertcat(x[0], P["phi0"], x[2]), ca.vertcat(x[1], 0, x[3])
    M, b, _ = trunk_lagrangian()(q, qd, p)
    Q = _generalised_forces(P, q, qd, u, w)
    v = P["R"] * x[1]
    Q[0] -= P["drag_factor"] * v * ca.fabs(v) * P["R"]
    M[0, 0] += P["caster_term"] * P["R"] ** 2
    free = [0] if locked else [0, 2]
    sub = ca.solve(M[free, free], Q[free] - b[free])
    acc = ca.vertcat(sub[0], 0, 0 if locked else sub[1])
    tau_b = _backrest(P, x[2], x[3])
    tau_h = M[2, :] @ acc + b[2] - tau_b if locked else u[1]
    N_f = (Q[1] - b[1] - M[1, :] @ acc) / P["L"]
    xdot = ca.vertcat(x[1], acc[0], x[3], acc[2])
    name = "trunk_phase1_locked" if locked else "trunk_phase1"
    return ca.Function(name, [x, u, p, w], [xdot, tau_h, tau_b, N_f], ["x", "u", "p", "w"],
                       ["xdot", "tau_h", "tau_b", "N_f"])


@lru_cache(maxsize=None)
def trunk_com() -> ca.Function:
    """(x, y) = f(φ, ψ, p): the upper body's centre of mass (base + HAT) relative to the axle, m;
    x = 0 is balance on the rear wheels (the final condition of the lift-off)."""
    phi, psi, p = ca.SX.sym("phi"), ca.SX.sym("psi"), ca.SX.sym("p", len(TRUNK_PARAM_NAMES))
    P = _P(p)
    base, hat = _positions(P, ca.vertcat(0, phi, psi))
    com = (P["Mb"] * base + P["mh"] * hat) / (P["Mb"] + P["mh"]) - ca.vertcat(0, P["R"])
    return ca.Function("trunk_com", [phi, psi, p], [com[0], com[1]], ["phi", "psi", "p"], ["x", "y"])


@lru_cache(maxsize=None)
def trunk_balance() -> ca.Function:
    """r = f(φ, ψ, p) [m]: zero when the upper body, at rest on the rear wheels, is balanced on the
    slope α by the motor torque that holds the chair still (models.wheelie.slope_balance):
    r = x·cos α − y·sin α − (Mb + mh + Mr)·R·sin α / (Mb + mh), with (x, y) trunk_com's centre of
    mass. Level ground: r = x, the balance of the lift-off's final condition."""
    phi, psi, p = ca.SX.sym("phi"), ca.SX.sym("psi"), ca.SX.sym("p", len(TRUNK_PARAM_NAMES))
    P = _P(p)
    x, y = trunk_com()(phi, psi, p)
    slope, upper = P["slope"], P["Mb"] + P["mh"]
    r = x * ca.cos(slope) - y * ca.sin(slope) - (upper + P["Mr"]) * P["R"] * ca.sin(slope) / upper
    return ca.Function("trunk_balance", [phi, psi, p], [r], ["phi", "psi", "p"], ["r"])


@lru_cache(maxsize=None)
def trunk_rear_contact(phase: int, locked: bool = False) -> ca.Function:
    """(F_t, N) = f(x, u, p): the ground's force on the rear wheels [N] in ``phase`` 1 (x = (θ, θ̇, ψ, ψ̇),
    the frame on the casters) or 2 (x = (φ, φ̇, θ, θ̇, ψ, ψ̇)), u = (τ, τ_h), no push; along the ground
    (forward > 0) and normal to it. F_t from the wheels' own moment balance, J_R·θ̈ = τ − F_t·R −
    rolling·R: F_t = (τ − J_R·θ̈)/R − f_w·M·g·cos α·tanh(θ̇/s) (M = Mb + mh + Mr); N from Newton's law
    normal to the ground for the whole chair, whose axle stays at height R: N = M·g·cos α + Mb·ÿ_b +
    mh·ÿ_h − N_f (N_f the casters', 0 on the rear wheels), ÿ of the base's and the HAT's centres of mass
    from q̈. With ψ held they are models.wheelie's rear_contact_forces (phase 2) and
    rear_contact_forces_phase1 (a test); |F_t|/N ≤ μ is traction."""
    n = 4 if phase == 1 else 6
    x, u, p = ca.SX.sym("x", n), ca.SX.sym("u", 2), ca.SX.sym("p", len(TRUNK_PARAM_NAMES))
    P = _P(p)
    zero_w = ca.DM.zeros(2)
    if phase == 1:
        out = trunk_phase1(locked)(x, u, p, zero_w)
        xdot, n_f = out[0], out[3]
        q, qd = ca.vertcat(x[0], P["phi0"], x[2]), ca.vertcat(x[1], 0, x[3])
        qdd = ca.vertcat(xdot[1], 0, xdot[3])
    else:
        xdot, n_f = trunk_phase2(locked)(x, u, p, zero_w)[0], 0
        q, qd = ca.vertcat(x[2], x[0], x[4]), ca.vertcat(x[3], x[1], x[5])
        qdd = ca.vertcat(xdot[3], xdot[1], xdot[5])
    qs, qds = ca.SX.sym("qs", 3), ca.SX.sym("qds", 3)
    base, hat = _positions(P, qs)
    height = P["Mb"] * base[1] + P["mh"] * hat[1]  # Σ m·y of the moving bodies
    grad = ca.gradient(height, qs)
    accel_fn = ca.Function("height_accel", [qs, qds, p], [ca.jtimes(grad, qs, qds).T @ qds])
    grad_fn = ca.Function("height_grad", [qs, p], [grad])
    vertical = grad_fn(q, p).T @ qdd + accel_fn(q, qd, p)
    mass = P["Mb"] + P["mh"] + P["Mr"]
    cos_a = ca.cos(P["slope"])
    rolling = P["f_w"] * mass * P["g"] * cos_a * ca.tanh(qd[0] / SIGN_SMOOTHING)
    tangential = (u[0] - P["JR"] * qdd[0]) / P["R"] - rolling
    normal = mass * P["g"] * cos_a + vertical - n_f
    return ca.Function(f"trunk_rear_contact_{phase}", [x, u, p], [tangential, normal], ["x", "u", "p"], ["F_t", "N"])
