"""Batch closed-loop simulation of the self-balancing chair: many parameter points and initial
conditions integrated together in compiled CasADi code.

The closed loop — plant (eq 4.61) and law, saturation, back-calculation anti-windup, the sliding
mode's boundary layer — is built from the same CasADi expressions as the rest of the toolkit and
integrated by a linearly implicit Rosenbrock–W method (ROS34PW2, L-stable, order 3) at 20 ms steps:
W = I/(hγ) − J with the closed loop's Jacobian by CasADi, one QR factorisation per step shared by
the stages, so the fastest modes of the fitted chair (|λ| ≈ 770 1/s open loop, 1100 closed, 3600
in the boundary layer), which bound explicit steps below 1–3 ms, cost nothing. Where the
saturation switches within a step the step is split at the crossing; the boundary layer enters W
by its secant slope; and a step whose embedded error estimate exceeds ``tolerance`` is retaken in
halves (see ``_located_step``). A discrete law's step is one sampling period: measure with noise,
hold u, update ξ, integrate the plant over Ts in ``period_substeps`` (same error control), so the
steps align with the sampling instants. Steps are folded over ``steps_per_call`` with
``mapaccum``, mapped over the points with ``map`` (threads) and compiled to C (``sim.codegen``,
cached per machine). Inputs are constant in time per point (parameters, initial state,
references, user lean) — what the limit searches need; scenarios with pulses use the accurate
single-run simulator.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from wheeliekit.control.design import ANTI_WINDUP_TIME, LinearController
from wheeliekit.control.sliding_mode import SlidingModeController
from wheeliekit.models.balance import BALANCE_PARAM_NAMES, W_NAMES, plant
from wheeliekit.sim.codegen import compiled

NX = 4


@dataclass(frozen=True)
class Rosenbrock:
    """A Rosenbrock method in the transformed form (Hairer & Wanner, vol. II, IV.7):
    (I/(hγ) − J)·k_i = F(y + Σ_j a_ij·k_j) + Σ_j (c_ij/h)·k_j,  y⁺ = y + Σ_i m_i·k_i."""

    name: str
    """The method's name (its key in ROSENBROCK)."""
    gamma: float
    """γ, the diagonal of the standard form's Γ [-]."""
    a: tuple[tuple[float, ...], ...]
    """Row i: a_i1 … a_i,i−1 (row 1 empty)."""
    c: tuple[tuple[float, ...], ...]
    """Row i: c_i1 … c_i,i−1 (row 1 empty)."""
    m: tuple[float, ...]
    """The weights m_i of the stages in y⁺."""
    m_hat: tuple[float, ...]
    """The embedded method of order one less: y⁺ − ŷ estimates the error."""
    w_method: bool
    """Keeps its order with any approximation W of the Jacobian."""

    @classmethod
    def from_standard(cls, name, alpha, Gamma, b, b_hat, w_method):
        """From the standard form (I − hγJ)·k_i = h·F(y + Σ α_ij k_j) + hJ·Σ γ_ij k_j, y⁺ = y + Σ b_i k_i:
        a = α·Γ⁻¹, c = diag(1/γ) − Γ⁻¹, m = bᵀ·Γ⁻¹. ``name`` and ``w_method`` as the fields; ``alpha`` (α) and
        ``Gamma`` (Γ, lower triangular, γ on its diagonal): the stages' coefficients; ``b`` and ``b_hat``: the
        weights of the method and of its embedded one."""
        alpha, Gamma = np.asarray(alpha, float), np.asarray(Gamma, float)
        Gi = np.linalg.inv(Gamma)
        a, c = alpha @ Gi, -Gi
        rows = range(len(b))
        return cls(name, float(Gamma[0, 0]), tuple(tuple(float(v) for v in a[i, :i]) for i in rows),
                   tuple(tuple(float(v) for v in c[i, :i]) for i in rows), tuple(float(v) for v in np.asarray(b) @ Gi),
                   tuple(float(v) for v in np.asarray(b_hat) @ Gi), w_method)


_G2 = 1.0 + 1.0 / np.sqrt(2.0)
_G3 = 0.43586652150845899941601945119356
ROSENBROCK = {  # standard-form coefficients as published (and as PETSc's TSROSW registers them)
    # ROS2 (Verwer et al. 1999): L-stable, order 2 for any approximate Jacobian (a W-method)
    "ros2": Rosenbrock.from_standard("ros2", [[0, 0], [1, 0]], [[_G2, 0], [-2 * _G2, _G2]], [0.5, 0.5], [1, 0], True),
    # ROS3 (Sandu et al. 1997): L-stable, order 3 with the exact Jacobian, 2 evaluations of F
    "ros3": Rosenbrock.from_standard(
        "ros3", [[0, 0, 0], [_G3, 0, 0], [_G3, 0, 0]],
        [[_G3, 0, 0], [-0.19294655696029095575009695436041, _G3, 0], [0, 1.74927148125794685173529749738960, _G3]],
        [-0.75457412385404315829818998646589, 1.94100407061964420292840123379419, -0.18642994676560104463021124732829],
        [-1.53358745784149585370766523913002, 2.81745131148625772213931745457622, -0.28386385364476186843165221544619],
        False),
    # ROS34PW2 (Rang & Angermann 2005): L-stable, stiffly accurate, order 3 as a W-method
    "ros34pw2": Rosenbrock.from_standard(
        "ros34pw2", [[0, 0, 0, 0], [8.7173304301691801e-01, 0, 0, 0],
                     [8.4457060015369423e-01, -1.1299064236484185e-01, 0, 0], [0, 0, 1, 0]],
        [[4.3586652150845900e-01, 0, 0, 0], [-8.7173304301691801e-01, 4.3586652150845900e-01, 0, 0],
         [-9.0338057013044082e-01, 5.4180672388095326e-02, 4.3586652150845900e-01, 0],
         [2.4212380706095346e-01, -1.2232505839045147e+00, 5.4526025533510214e-01, 4.3586652150845900e-01]],
        [2.4212380706095346e-01, -1.2232505839045147e+00, 1.5452602553351020e+00, 4.3586652150845900e-01],
        [3.7810903145819369e-01, -9.6042292212423178e-02, 5.0e-01, 2.1793326075422950e-01], True),
    # RODAS3 (Sandu et al. 1997): L-stable, stiffly accurate, order 3, 3 evaluations of F
    "rodas3": Rosenbrock.from_standard(
        "rodas3", [[0, 0, 0, 0], [0, 0, 0, 0], [1, 0, 0, 0], [0.75, -0.25, 0.5, 0]],
        [[0.5, 0, 0, 0], [1, 0.5, 0, 0], [-0.25, -0.25, 0.5, 0], [1 / 12, 1 / 12, -2 / 3, 0.5]],
        [5 / 6, -1 / 6, -1 / 6, 0.5], [0.75, -0.25, 0.5, 0], False),
}


def _is_linear(controller) -> bool:
    return isinstance(controller, LinearController) or hasattr(controller, "gains_at")


def _law_parts(controller, x, z, r, gains=None, layer_slope=None):
    """(u_raw, e, Π) of the controller as CasADi expressions, with ż = e + Π·(u_raw − sat u)/T_t;
    a linear law takes its gains as the symbolic input ``gains`` = (vec K, vec Ki, vec pinv Ki),
    so one compiled code serves all. ``layer_slope`` replaces the boundary layer σ/(|σ| + ε) by
    σ·layer_slope (its secant, for the integrator's Jacobian)."""
    if _is_linear(controller):
        nk, nz = len(controller.mode.states), controller.n_integrators
        K = ca.reshape(gains[: 2 * nk], 2, nk)
        Ki = ca.reshape(gains[2 * nk: 2 * nk + 2 * nz], 2, nz)
        pinv = ca.reshape(gains[2 * nk + 2 * nz:], nz, 2)
        xs = ca.vertcat(*[x[i] for i in controller.mode.states])
        u_raw = -(K @ xs + Ki @ z)
        err = r - ca.vertcat(*[x[i] for i in controller.mode.outputs])
        return u_raw, err, pinv
    c = controller
    refs = [r[c.mode.outputs.index(i)] - x[i] for i in c.integrated]
    err = ca.vertcat(*refs, r[c.mode.outputs.index(1)] - x[1])
    k_w, ki_w = c._omega_gains()
    u_omega = ca.DM(k_w) * x[1] + ca.DM(ki_w) * z[z.numel() - 1]
    pinv = ca.DM(np.linalg.pinv(c.Ki_matrix()))
    xa = ca.vertcat(*[x[i] for i in c.reduced], *[z[j] for j in range(len(c.integrated))])
    s = ca.dot(ca.DM(c.S), xa)
    if hasattr(c, "K_lin"):  # discrete sliding mode (control.discrete_sliding_mode)
        common = ca.dot(ca.DM(c.K_lin), xa) - c.c_sw * ca.fmin(ca.fmax(s / c.phi, -1), 1)
        if c.integrated:
            common += ca.dot(ca.DM(c.K_ref), ca.vertcat(*[r[c.mode.outputs.index(i)] for i in c.integrated]))
        return common - u_omega, err, pinv
    layer = s / (ca.fabs(s) + c.eps) if layer_slope is None else s * layer_slope
    return ca.dot(ca.DM(c.K_eq), xa) - c.rho * c.SB_sign * layer - u_omega, err, pinv


def _law(controller, x, z, r, gains=None):
    """(u_sat, u_raw, ż) of the controller as CasADi expressions."""
    u_raw, err, pinv = _law_parts(controller, x, z, r, gains)
    u_sat = ca.fmin(ca.fmax(u_raw, -controller.u_max), controller.u_max)
    return u_sat, u_raw, err + pinv @ (u_raw - u_sat) / ANTI_WINDUP_TIME


def _layer_secant(controller, x, z):
    """1/(|σ| + ε): the secant slope of the sliding mode's boundary layer (None for a linear law)."""
    if not isinstance(controller, SlidingModeController):
        return None
    c = controller
    xa = ca.vertcat(*[x[i] for i in c.reduced], *[z[j] for j in range(len(c.integrated))])
    return 1.0 / (ca.fabs(ca.dot(ca.DM(c.S), xa)) + c.eps)


def factor(J, h, method: Rosenbrock):
    """QR of I/(hγ) − J (SX) for the step ``h`` [s] and the γ of ``method``; J the Jacobian (or its
    approximation W) of the closed loop. (LU without pivoting meets near-zero pivots here: measured on the
    fitted chair's Joystick loops.)"""
    return ca.qr(ca.densify(ca.SX.eye(J.shape[0]) / (h * method.gamma) - J))


def rosenbrock_stages(F, Q, R, y, h, method: Rosenbrock):
    """One step ``h`` [s] of ``method`` for ẏ = F(y) (SX) from ``y``, given the QR factors ``Q``, ``R`` of
    I/(hγ) − W (``factor``): (y⁺, its error estimate y⁺ − ŷ)."""
    ks, last_F = [], None
    for i in range(len(method.m)):
        if i == 0:
            Fi = F(y)
        elif np.allclose(method.a[i], method.a[i - 1] + (0.0,), rtol=0, atol=1e-14):
            Fi = last_F  # the previous stage's argument: reuse its evaluation
        else:
            Fi = F(y + sum(a * k for a, k in zip(method.a[i], ks)))
        rhs = Fi + sum((cij / h) * k for cij, k in zip(method.c[i], ks))
        ks.append(ca.solve(R, Q.T @ rhs))
        last_F = Fi
    return (y + sum(mi * k for mi, k in zip(method.m, ks)),
            sum((mi - mh) * k for mi, mh, k in zip(method.m, method.m_hat, ks)))


def rosenbrock_step(F, J, y, h, method: Rosenbrock):
    """One step ``h`` [s] of ``method`` for ẏ = F(y) from y with the Jacobian (or a W-method's approximation) J:
    (y⁺, its error estimate y⁺ − ŷ)."""
    return rosenbrock_stages(F, *factor(J, h, method), y, h, method)


GRADED_START = (1 / 16, 1 / 16, 1 / 8, 1 / 4, 1 / 2)  # fractions of a step: a graded first step
PERIOD_SUBSTEPS = (1 / 4, 1 / 4, 1 / 2)  # fractions of Ts, short first after the jump of u


@dataclass(frozen=True)
class BatchOptions:
    """Settings of the compiled balance batch simulator: step of a continuous law [s], a sampled law's
    substeps, the Rosenbrock method, Jacobian and tolerance."""

    dt: float = 0.02
    """Step of a continuous law [s] (the first one graded: GRADED_START)."""
    period_substeps: tuple[float, ...] = PERIOD_SUBSTEPS
    """A discrete law's substeps, fractions of Ts summing to 1."""
    method: str = "ros34pw2"
    """A key of ROSENBROCK."""
    jacobian: str = "secant"
    """``secant``: the boundary layer by its secant slope in W (a W-method only); ``exact``: its tangent slope."""
    tolerance: float = 1e-6
    """Largest |y⁺ − ŷ| (embedded estimate, any state, in its unit) of a step taken whole; else retaken in halves."""
    steps_per_call: int = 100
    """Steps folded into one compiled call (mapaccum)."""
    theta3_limit: float = 0.5
    """|θ3| past this is a fall [rad]."""
    threads: int = 2
    """Threads over the points (CasADi's map)."""
    jit: bool = True
    """Compiled to native code (sim.codegen: cached per machine)."""

    def __post_init__(self):
        if self.method not in ROSENBROCK:
            raise ValueError(f"unknown Rosenbrock method {self.method!r}: one of {sorted(ROSENBROCK)}")
        if self.jacobian not in ("exact", "secant"):
            raise ValueError(f"jacobian must be 'exact' or 'secant', not {self.jacobian!r}")
        if self.jacobian == "secant" and not ROSENBROCK[self.method].w_method:
            raise ValueError(f"the secant boundary layer needs a W-method; {self.method} is not one")
        if not (self.dt > 0 and all(f > 0 for f in self.period_substeps)
                and abs(sum(self.period_substeps) - 1.0) < 1e-12):
            raise ValueError("dt must be positive and period_substeps positive fractions summing to 1")


def gain_vector(K, Ki) -> np.ndarray:
    """(vec K, vec Ki, vec pinv Ki), column-major as CasADi reshapes."""
    return np.concatenate([np.asarray(K).ravel(order="F"), np.asarray(Ki).ravel(order="F"),
                           np.linalg.pinv(Ki).ravel(order="F")])


def _clip(v, u_max):
    return ca.fmin(ca.fmax(v, -u_max), u_max)


def _region(u_raw, u_max):
    """Per channel: +1 saturated high, −1 low, 0 inside the limits."""
    return (u_raw > u_max) - (u_raw < -u_max)


def _continuous_step(controller, method: Rosenbrock, jacobian: str, f, consts):
    """(step, u_raw) as SX functions. step(y, h, k, c, …) is one Rosenbrock step of the closed loop
    with the Jacobian of saturation branch k (per channel −1, 0, +1: u = (1 − |k|)·u_raw + k·u_max);
    its right-hand side is that branch (c = 0: a smooth field, so a step that stays on its branch
    never sees the clip's kink) or the clip itself (c = 1). u_raw(y, …) is the law."""
    p, w, r, g = consts
    u_max = controller.u_max
    n = NX + controller.n_integrators
    y, h, k, c = ca.SX.sym("y", n), ca.SX.sym("h"), ca.SX.sym("k", 2), ca.SX.sym("c")
    x, z = y[:NX], y[NX:]
    u_raw, err, pinv = _law_parts(controller, x, z, r, g)
    law = ca.Function("u_raw", [y, *consts], [u_raw])
    ur, inside = ca.SX.sym("ur", 2), 1 - ca.fabs(k)

    def branch(v, ur_v, clipped=0):  # the closed loop's right-hand side on branch k, given u_raw
        us = clipped * _clip(ur_v, u_max) + (1 - clipped) * (inside * ur_v + k * u_max)
        return ca.vertcat(f(v[:NX], us, p, w), _law_parts(controller, v[:NX], v[NX:], r, g)[1]
                          + pinv @ (ur_v - us) / ANTI_WINDUP_TIME)

    def F(v):
        return branch(v, law(v, *consts), c)

    secant = _layer_secant(controller, x, z) if jacobian == "secant" else None
    if secant is None:
        dU = ca.jacobian(u_raw, y)
    else:  # the boundary layer by its secant slope: W ≠ J, which a W-method allows
        slope = ca.SX.sym("slope")
        dU = ca.substitute(ca.jacobian(_law_parts(controller, x, z, r, g, slope)[0], y), slope, secant)
    Fb = branch(y, ur)
    J = ca.substitute(ca.jacobian(Fb, y) + ca.jacobian(Fb, ur) @ dU, ur, u_raw)
    step = ca.Function("rosenbrock_step", [y, h, k, c, *consts],
                       [ca.cse(ca.vertcat(*rosenbrock_step(F, J, y, h, method)))])
    return step, law


REFINE_LEVELS = 6  # a step over the tolerance is retaken as two halves, each of those over it as two
# halves again, down to h/64 (where the law jumps, e.g. across the sliding mode's boundary layer)


def _located_step(step, law, u_max, tol, Y, H, CONSTS):
    """One step, with the law's kinks and jumps resolved. Taken on its starting saturation branch;
    where the law leaves the branch within it, split at the crossing of the first channel to switch
    (secant of u_raw, refined once by regula falsi) and continued on the clip with the new branch's
    Jacobian; where the embedded error estimate of the step, or of a split part, exceeds
    ``tol``, retaken in halves. Returns (y⁺, |sat u|, |u − sat u|, steps evaluated)."""
    n = Y.numel()
    syms = [ca.MX.sym(nm, v.sparsity()) for nm, v in zip("pwrg", CONSTS)]

    def taken(v, h, k, clip, consts):
        out = step(v, h, k, clip, *consts)
        return out[:n], ca.mmax(ca.fabs(out[n:]))

    def refined(level):
        """(y, h, consts) → (y⁺, steps evaluated): two half steps on the clip, each over the
        tolerance retaken as halves again while level > 1."""
        v, h = ca.MX.sym("y", n), ca.MX.sym("h")
        y, count = v, 0
        deeper = refined(level - 1) if level > 1 else None
        for _ in range(2):
            out, e = taken(y, h / 2, _region(law(y, *syms), u_max), 1, syms)
            if deeper is not None:
                o = ca.MX.sym("out", n)
                keep = ca.Function("whole", [v, h, o, *syms], [o, ca.DM(0)])
                again = ca.Function("halves", [v, h, o, *syms], [*deeper(v, h, *syms)])
                out, c = ca.Function.if_else(f"half_{level}", again, keep)(e > tol, y, h / 2, out, *syms)
            else:
                c = 0
            y, count = out, count + 1 + c
        return ca.Function(f"refined_{level}", [v, h, *syms], [y, count])

    ur0 = law(Y, *CONSTS)
    k0 = _region(ur0, u_max)
    y1, e1 = taken(Y, H, k0, 0, CONSTS)
    ur1 = law(y1, *CONSTS)
    k1 = _region(ur1, u_max)
    bound = u_max * ca.if_else(k0 != 0, k0, k1)
    crossing = ca.if_else(k0 != k1, (bound - ur0) / (ur1 - ur0 + 1e-300), 2.0)
    first = ca.if_else(crossing[0] <= crossing[1], ca.DM([1, 0]), ca.DM([0, 1]))  # its channel
    together = crossing <= ca.mmin(crossing) + 1e-9  # channels switching with it (e.g. ω = 0: both)
    k_after = k0 + together * (k1 - k0)

    names = ("y", "h", "y1", "first", "bound", "k0", "k_after")
    ins = [ca.MX.sym(nm, v.sparsity()) for nm, v in zip(names, (Y, H, y1, first, bound, k0, k_after))] + syms
    y_, h_, y1_, first_, bound_, k0_, k_after_ = ins[:7]
    fine = refined(REFINE_LEVELS)

    def gap(v):  # the switching channel's distance to its bound
        return ca.dot(first_, law(v, *syms) - bound_)
    g0, g1 = gap(y_), gap(y1_)
    theta1 = ca.fmin(ca.fmax(g0 / (g0 - g1), 0.01), 0.99)
    gm = gap(taken(y_, theta1 * h_, k0_, 0, syms)[0])
    before = gm * g0 > 0  # not crossed yet at θ1: the crossing lies in (θ1, 1), else in (0, θ1)
    theta = ca.if_else(before, theta1 + (1 - theta1) * gm / (gm - g1), theta1 * g0 / (g0 - gm))
    theta = ca.fmin(ca.fmax(theta, 0.005), 0.995)
    y_theta, e_a = taken(y_, theta * h_, k0_, 0, syms)  # on the old branch up to the crossing
    # then on the clip (a channel may switch again within the step), with the new branch's Jacobian
    y_split, e_b = taken(y_theta, (1 - theta) * h_, k_after_, 1, syms)
    ys = ca.MX.sym("y_split", n)
    y_fine, n_fine = fine(y_, h_, *syms)
    f_split = ca.Function("split_whole", [*ins, ys], [ys, ca.DM(4)])  # the plain step, θ1's, 2 parts
    f_fine = ca.Function("split_refined", [*ins, ys], [y_fine, 4 + n_fine])
    split = ca.Function("split_step", ins, [*ca.Function.if_else("split_checked", f_fine, f_split)(
        ca.fmax(e_a, e_b) > tol, *ins, y_split)])
    plain = ca.Function("plain_step", ins, [y1_, ca.DM(1)])
    refine = ca.Function("refined_step", ins, [y_fine, 1 + n_fine])
    switched = ca.mmax(ca.fabs(k1 - k0)) > 0
    mode = ca.if_else(switched, 1, ca.if_else(e1 > tol, 2, 0))
    y_next, count = ca.Function.conditional("located_step", [plain, split], refine)(
        mode, Y, H, y1, first, bound, k0, k_after, *CONSTS)
    u = _clip(ur0, u_max)
    return y_next, ca.mmax(ca.fabs(u)), ca.mmax(ca.fabs(ur0 - u)), count


def _discrete_period(controller, method: Rosenbrock, substeps: tuple, tol, f, consts, Y, NOISE, CONSTS):
    """One sampling period: u from the noisy measurement, held over Ts (the plant in ``substeps``
    Rosenbrock steps, each over ``tol`` retaken in halves as a continuous step is), ξ updated once.
    Returns (y⁺, |sat u|, |u − sat u|, steps evaluated)."""
    p, w, r, g = consts
    n = NX + controller.n_integrators
    y, noise, h = ca.SX.sym("y", n), ca.SX.sym("noise", NX), ca.SX.sym("h")
    us, u_raw, zdot = _law(controller, y[:NX] + noise, y[NX:], r, g)
    law = ca.Function("sampled_law", [y, noise, *consts], [us, u_raw, zdot])
    xs, u = ca.SX.sym("x", NX), ca.SX.sym("u", 2)
    x_next, err = rosenbrock_step(lambda v: f(v, u, p, w), ca.jacobian(f(xs, u, p, w), xs), xs, h, method)
    step = ca.Function("plant_step", [xs, u, p, w, h], [ca.cse(ca.vertcat(x_next, ca.mmax(ca.fabs(err))))])
    X_, U_, H_, O_ = ca.MX.sym("x", NX), ca.MX.sym("u", 2), ca.MX.sym("h"), ca.MX.sym("out", NX)
    P_, W_ = ca.MX.sym("p", CONSTS[0].sparsity()), ca.MX.sym("w", CONSTS[1].sparsity())

    def refined(level):  # two halves, each over the tolerance halved again while level > 1
        Xr, count = X_, 0
        deeper = refined(level - 1) if level > 1 else None
        for _ in range(2):
            out = step(Xr, U_, P_, W_, H_ / 2)
            if deeper is not None:
                again = ca.Function("halves", [X_, U_, H_, O_, P_, W_], [*deeper(X_, U_, H_, P_, W_)])
                keep = ca.Function("whole", [X_, U_, H_, O_, P_, W_], [O_, ca.DM(0)])
                Xn, c = ca.Function.if_else(f"half_{level}", again, keep)(out[NX] > tol, Xr, U_, H_ / 2, out[:NX],
                                                                          P_, W_)
            else:
                Xn, c = out[:NX], 0
            Xr, count = Xn, count + 1 + c
        return ca.Function(f"refined_{level}", [X_, U_, H_, P_, W_], [Xr, count])
    fine = refined(REFINE_LEVELS)
    refine = ca.Function("refined", [X_, U_, H_, O_, P_, W_], [*fine(X_, U_, H_, P_, W_)])
    whole = ca.Function("whole", [X_, U_, H_, O_, P_, W_], [O_, ca.DM(0)])
    checked = ca.Function.if_else("plant_substep", refine, whole)
    U, U_raw, ZDOT = law(Y, NOISE, *CONSTS)
    X, count = Y[:NX], 0
    for fraction in substeps:
        hk = fraction * controller.Ts
        out = step(X, U, CONSTS[0], CONSTS[1], hk)
        X, c = checked(out[NX] > tol, X, U, hk, out[:NX], CONSTS[0], CONSTS[1])
        count += 1 + c
    return (ca.vertcat(X, Y[NX:] + controller.Ts * ZDOT), ca.mmax(ca.fabs(U)), ca.mmax(ca.fabs(U_raw - U)),
            count)


def _compile(controller, options: BatchOptions, substeps: tuple):
    """The block of ``steps_per_call`` closed-loop steps for one point, compiled (cached per machine)."""
    f = plant(False)
    method = ROSENBROCK[options.method]
    nz = controller.n_integrators
    n = NX + nz
    n_gains = (2 * len(controller.mode.states) + 4 * nz) if _is_linear(controller) else 1
    sizes = (len(BALANCE_PARAM_NAMES), len(W_NAMES), len(controller.mode.outputs), n_gains)
    consts = [ca.SX.sym(name, k) for name, k in zip("pwrg", sizes)]
    CONSTS = [ca.MX.sym(name, k) for name, k in zip("pwrg", sizes)]
    Y, NOISE = ca.MX.sym("y", n), ca.MX.sym("noise", NX)
    # stats: running max |θ3|, running max |u|, time saturated in the last second, Rosenbrock steps
    stats, sched = ca.MX.sym("stats", 4), ca.MX.sym("schedule", 3)  # schedule: (taken, in the last second, h)
    if substeps:
        y_next, u_abs, excess, taken = _discrete_period(controller, method, substeps, options.tolerance, f, consts,
                                                         Y, NOISE, CONSTS)
    else:
        step, law = _continuous_step(controller, method, options.jacobian, f, consts)
        y_next, u_abs, excess, taken = _located_step(step, law, controller.u_max, options.tolerance, Y, sched[2],
                                                     CONSTS)
    stats_n = ca.vertcat(ca.fmax(stats[0], ca.fabs(y_next[3])), ca.fmax(stats[1], u_abs),
                         stats[2] + sched[1] * sched[2] * (excess > 1e-9), stats[3] + taken)
    Yall = ca.vertcat(Y, stats)
    args = [Yall, *CONSTS, NOISE, sched]
    advance = ca.Function("advance", args, [ca.vertcat(y_next, stats_n)])
    hold = ca.Function("hold", args, [Yall])
    # a step past the run's end, or after a fall (|θ3| past the limit: the state then stays the
    # located fall's), is not taken
    taken_ = ca.logic_and(sched[0] > 0.5, stats[0] < options.theta3_limit)
    one = ca.Function("closed_loop_step", args,
                      [ca.Function.if_else("step_or_hold", advance, hold)(taken_, *args)])
    S = options.steps_per_call
    ys, noises, scheds = ca.MX.sym("y0", n + 4), ca.MX.sym("noises", NX, S), ca.MX.sym("schedules", 3, S)
    pm, wm, rm, gm = (ca.MX.sym(name, k) for name, k in zip("pwrg", sizes))
    last = one.mapaccum("closed_loop_steps", S)(ys, pm, wm, rm, gm, noises, scheds)[:, -1]
    block = ca.Function("balance_batch_block", [ys, pm, wm, rm, noises, gm, scheds], [last])
    return compiled(block) if options.jit else block


@lru_cache(maxsize=32)
def _compiled(controller_holder, options, substeps):
    return _compile(controller_holder.controller, options, substeps)


@lru_cache(maxsize=64)
def _mapped(controller_holder, options, substeps, n_points):
    return _compiled(controller_holder, options, substeps).map(n_points, "thread", options.threads)


class _Holder:
    """Hashable by the controller's gains, so one compiled function serves equal controllers."""

    def __init__(self, controller):
        self.controller = controller
        if _is_linear(controller):  # gains are inputs: the structure alone decides the code
            self.key = repr(("linear", controller.mode.name, controller.Ts, controller.n_integrators,
                             controller.u_max))
        else:
            d = controller.to_dict()
            self.key = repr(sorted((k, str(v)) for k, v in d.items()))

    def __hash__(self):
        return hash(self.key)

    def __eq__(self, other):
        return isinstance(other, _Holder) and self.key == other.key


@dataclass(frozen=True)
class BatchResult:
    """Per point: final state, extremes, saturation at the end, and whether it fell (SI)."""

    final: np.ndarray
    """(4, N): v, ω, θ̇3, θ3 at t_final, or at the first step end past a fall [m/s, rad/s, rad/s, rad]."""
    max_abs_theta3: np.ndarray
    """Largest |θ3| at t = 0 and the step ends [rad]."""
    max_abs_voltage: np.ndarray
    """Largest |u| of the saturated law at the step starts [V]."""
    saturated_fraction_end: np.ndarray
    """Share of the last second spent saturated (judged at step starts) [-]."""
    fell: np.ndarray
    """|θ3| passed the limit at some step."""
    finite: np.ndarray
    """Every entry of the final state, integrators and statistics finite."""
    steps: np.ndarray
    """Rosenbrock steps evaluated (those of split and retaken steps included)."""


def _schedule(controller, o: BatchOptions, t_final: float):
    """(step sizes, step start times, substep fractions of a period) for the run: a continuous law's
    steps end at t_final, a discrete law runs whole sampling periods (to the first at or after it)."""
    Ts = getattr(controller, "Ts", None)
    if Ts:
        n = int(np.ceil(t_final / Ts - 1e-9))
        hs = np.full(n, Ts)
        return hs, np.arange(n) * Ts, tuple(o.period_substeps)
    n = max(1, int(np.ceil(t_final / o.dt - 1e-9)))
    hs = np.concatenate([o.dt * np.array(GRADED_START), np.full(n - 1, o.dt)])
    hs[-1] -= n * o.dt - t_final  # the last step ends at t_final
    return hs, np.concatenate([[0.0], np.cumsum(hs)[:-1]]), ()


def simulate_batch(controller, params: np.ndarray, x0: np.ndarray, w: np.ndarray, r: np.ndarray,
                   t_final: float, options: BatchOptions | None = None, noise_sigma=None,
                   seed: int = 0) -> BatchResult:
    """Integrate N closed loops: params (n_p × N), x0 (4 × N), w (n_w × N), r (n_r × N);
    ``noise_sigma`` (per state of x) is a discrete law's sensor noise, drawn from ``seed``.

    ``controller``: a LinearController, a scheduled law (each point's gains at its own m4) or a sliding mode,
    continuous or sampled at its Ts, u the two motor voltages [V]; params in BALANCE_PARAM_NAMES order (SI),
    x0 = (v, ω, θ̇3, θ3) [m/s, rad/s, rad/s, rad], w in W_NAMES order and constant in time, r the references of
    the mode's integrated outputs (their units), noise_sigma in the units of x; ``t_final`` [s]: the run's end (a
    discrete law runs whole periods, to the first end at or after it); ``options``: steps, method, tolerance
    (BatchOptions). Returns a BatchResult."""
    o = options or BatchOptions()
    n = params.shape[1]
    hs, starts, substeps = _schedule(controller, o, t_final)
    end = starts[-1] + hs[-1]
    last_second = starts >= end - 1.0 - 1e-9
    S = o.steps_per_call
    fn = _mapped(_Holder(controller), o, substeps, n)
    nz = controller.n_integrators
    y = np.vstack([x0, np.zeros((nz, n)), np.abs(x0[3]), np.zeros((3, n))])  # max |θ3| from t = 0
    rng = np.random.default_rng(seed)
    sigma = np.zeros(NX) if noise_sigma is None else np.asarray(noise_sigma, float)
    if hasattr(controller, "gains_at"):  # scheduled: each point's gains from its own user mass
        m4 = params[BALANCE_PARAM_NAMES.index("m4")]
        G = np.column_stack([gain_vector(*controller.gains_at(float(m))) for m in m4])
    elif _is_linear(controller):
        G = np.tile(gain_vector(controller.K, controller.Ki)[:, None], (1, n))
    else:
        G = np.zeros((1, n))
    for start in range(0, len(hs), S):
        k = np.arange(start, start + S)
        inside = k < len(hs)
        kk = np.minimum(k, len(hs) - 1)
        sched = np.vstack([inside, inside & last_second[kk], hs[kk]]).astype(float)
        noise = (rng.normal(size=(NX, S * n)) * sigma[:, None]) if sigma.any() else np.zeros((NX, S * n))
        y = np.asarray(fn(y, params, w, r, noise, G, np.tile(sched, (1, n))))
    max_theta3, max_voltage, saturated, steps = y[-4:]
    return BatchResult(y[:NX], max_theta3, max_voltage, saturated / float(np.sum(hs[last_second])),
                       ~(max_theta3 < o.theta3_limit), np.isfinite(y).all(axis=0), steps)
