"""Batch closed-loop simulation of the self-balancing chair: many parameter points and initial
conditions integrated together in compiled CasADi code.

One closed-loop step (fixed-step RK4 of eq 4.61 under the controller, with saturation and
back-calculation anti-windup; or, for a discrete controller, one sampling period: measure with
noise, hold u, integrate ``substeps`` RK4 steps) is folded over ``steps_per_call`` steps with
``mapaccum`` and mapped over the points with ``map`` (threads), then compiled once by CasADi's JIT.
Inputs are constant in time per point (parameters, initial state, references, user lean) — what
the limit searches need; scenarios with pulses use the accurate single-run simulator.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from wheeliekit.control.design import ANTI_WINDUP_TIME, LinearController
from wheeliekit.control.sliding_mode import SlidingModeController
from wheeliekit.models.balance import BALANCE_PARAM_NAMES, W_NAMES, plant

NX = 4


def _is_linear(controller) -> bool:
    return isinstance(controller, LinearController) or hasattr(controller, "gains_at")


def _law(controller, x, z, r, gains=None):
    """(u_sat, u_raw, ż) of the controller as CasADi expressions; a linear law takes its gains as
    the symbolic input ``gains`` = (vec K, vec Ki, vec pinv Ki), so one compiled code serves all."""
    u_max = controller.u_max
    if _is_linear(controller):
        nk, nz = len(controller.mode.states), controller.n_integrators
        K = ca.reshape(gains[: 2 * nk], 2, nk)
        Ki = ca.reshape(gains[2 * nk: 2 * nk + 2 * nz], 2, nz)
        pinv = ca.reshape(gains[2 * nk + 2 * nz:], nz, 2)
        xs = ca.vertcat(*[x[i] for i in controller.mode.states])
        u_raw = -(K @ xs + Ki @ z)
        err = r - ca.vertcat(*[x[i] for i in controller.mode.outputs])
        u_sat = ca.fmin(ca.fmax(u_raw, -u_max), u_max)
        return u_sat, u_raw, err + pinv @ (u_raw - u_sat) / ANTI_WINDUP_TIME
    elif hasattr(controller, "K_lin"):  # discrete sliding mode (control.discrete_sliding_mode)
        c = controller
        xa = ca.vertcat(*[x[i] for i in c.reduced], *[z[j] for j in range(len(c.integrated))])
        s = ca.dot(ca.DM(c.S), xa)
        common = ca.dot(ca.DM(c.K_lin), xa) - c.c_sw * ca.fmin(ca.fmax(s / c.phi, -1), 1)
        if c.integrated:
            common += ca.dot(ca.DM(c.K_ref), ca.vertcat(*[r[c.mode.outputs.index(i)] for i in c.integrated]))
        k_w, ki_w = c._omega_gains()
        u_raw = common - (ca.DM(k_w) * x[1] + ca.DM(ki_w) * z[z.numel() - 1])
        Ki = c.Ki_matrix()
        err = ca.vertcat(*[r[c.mode.outputs.index(i)] - x[i] for i in c.integrated], r[c.mode.outputs.index(1)] - x[1])
    else:
        c: SlidingModeController = controller
        xa = ca.vertcat(*[x[i] for i in c.reduced], *[z[j] for j in range(len(c.integrated))])
        s = ca.dot(ca.DM(c.S), xa)
        common = ca.dot(ca.DM(c.K_eq), xa) - c.rho * c.SB_sign * s / (ca.fabs(s) + c.eps)
        k_w, ki_w = c._omega_gains()
        u_raw = common - (ca.DM(k_w) * x[1] + ca.DM(ki_w) * z[z.numel() - 1])
        Ki = c.Ki_matrix()
        refs = [r[c.mode.outputs.index(i)] - x[i] for i in c.integrated]
        err = ca.vertcat(*refs, r[c.mode.outputs.index(1)] - x[1])
    u_sat = ca.fmin(ca.fmax(u_raw, -u_max), u_max)
    zdot = err + ca.DM(np.linalg.pinv(Ki)) @ (u_raw - u_sat) / ANTI_WINDUP_TIME
    return u_sat, u_raw, zdot


@dataclass(frozen=True)
class BatchOptions:
    dt: float | None = None  # s, RK4 step (or substep under a discrete law); None: 4 ms for linear
    # laws, 2 ms for the sliding mode, whose boundary layer (ρ/ε = 2400 V per unit σ) is stiffer
    steps_per_call: int = 100
    theta3_limit: float = 0.5  # rad
    threads: int = 2
    jit: bool = True


def gain_vector(K, Ki) -> np.ndarray:
    """(vec K, vec Ki, vec pinv Ki), column-major as CasADi reshapes."""
    return np.concatenate([np.asarray(K).ravel(order="F"), np.asarray(Ki).ravel(order="F"),
                           np.linalg.pinv(Ki).ravel(order="F")])


def _compile(controller, options: BatchOptions, n_points: int, discrete_substeps: int):
    f = plant(False)
    nz = controller.n_integrators
    n_gains = (2 * len(controller.mode.states) + 4 * nz) if _is_linear(controller) else 1
    gains = ca.MX.sym("gains", n_gains)
    nr = len(controller.mode.outputs)
    # MX keeps each plant evaluation a call of the one compiled model: small code, fast JIT.
    x, z = ca.MX.sym("x", NX), ca.MX.sym("z", nz)
    p, w, r = ca.MX.sym("p", len(BALANCE_PARAM_NAMES)), ca.MX.sym("w", len(W_NAMES)), ca.MX.sym("r", nr)
    stats = ca.MX.sym("stats", 3)  # running max |θ3|, running max |u|, saturated steps
    noise = ca.MX.sym("noise", NX)
    dt = options.dt
    if discrete_substeps:
        u, u_raw, zdot = _law(controller, x + noise, z, r, gains)
        xn = x
        for _ in range(discrete_substeps):
            k1 = f(xn, u, p, w)
            k2 = f(xn + dt / 2 * k1, u, p, w)
            k3 = f(xn + dt / 2 * k2, u, p, w)
            k4 = f(xn + dt * k3, u, p, w)
            xn = xn + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        zn = z + controller.Ts * zdot
    else:
        def rhs(xx, zz):
            us, _, zd = _law(controller, xx, zz, r, gains)
            return f(xx, us, p, w), zd
        u, u_raw, _ = _law(controller, x, z, r, gains)
        k1 = rhs(x, z)
        k2 = rhs(x + dt / 2 * k1[0], z + dt / 2 * k1[1])
        k3 = rhs(x + dt / 2 * k2[0], z + dt / 2 * k2[1])
        k4 = rhs(x + dt * k3[0], z + dt * k3[1])
        xn = x + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        zn = z + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    saturated = ca.if_else(ca.mmax(ca.fabs(u_raw - u)) > 1e-9, 1, 0)
    stats_n = ca.vertcat(ca.fmax(stats[0], ca.fabs(xn[3])), ca.fmax(stats[1], ca.mmax(ca.fabs(u))),
                         stats[2] + saturated)
    y = ca.vertcat(x, z, stats)
    step = ca.Function("closed_loop_step", [y, p, w, r, noise, gains], [ca.vertcat(xn, zn, stats_n)])
    S = options.steps_per_call
    acc = step.mapaccum("closed_loop_steps", S)
    ys, noises = ca.MX.sym("y0", y.numel()), ca.MX.sym("noises", NX, S)
    last = acc(ys, p, w, r, noises, gains)[:, -1]
    opts = {"jit": True, "compiler": "shell", "jit_cleanup": True,
            "jit_options": {"flags": ["-O1"], "verbose": False, "directory": _jit_directory()}} \
        if options.jit else {}
    block = ca.Function("closed_loop_block", [ys, p, w, r, noises, gains], [last], opts)
    return block.map(n_points, "thread", options.threads)


@lru_cache(maxsize=None)
def _jit_directory() -> str:
    """One temporary folder per process for the generated C and shared objects (never the cwd)."""
    import tempfile
    return tempfile.mkdtemp(prefix="wheeliekit-jit-")


@lru_cache(maxsize=32)
def _compiled(controller_holder, options, n_points, substeps):
    return _compile(controller_holder.controller, options, n_points, substeps)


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

    final: np.ndarray  # (4, N): v, ω, θ̇3, θ3
    max_abs_theta3: np.ndarray
    max_abs_voltage: np.ndarray
    saturated_fraction_end: np.ndarray  # share of the last second spent saturated
    fell: np.ndarray  # |θ3| passed the limit at some step
    finite: np.ndarray


def simulate_batch(controller, params: np.ndarray, x0: np.ndarray, w: np.ndarray, r: np.ndarray,
                   t_final: float, options: BatchOptions | None = None, noise_sigma=None,
                   seed: int = 0) -> BatchResult:
    """Integrate N closed loops: params (n_p × N), x0 (4 × N), w (n_w × N), r (n_r × N)."""
    o = options or BatchOptions()
    if o.dt is None:
        from dataclasses import replace as _replace
        o = _replace(o, dt=0.004 if _is_linear(controller) else 0.002)
    n = params.shape[1]
    Ts = getattr(controller, "Ts", None)
    substeps = int(round(Ts / o.dt)) if Ts else 0
    period = Ts if Ts else o.dt
    calls = int(np.ceil(t_final / (period * o.steps_per_call)))
    fn = _compiled(_Holder(controller), o, n, substeps)
    nz = controller.n_integrators
    y = np.vstack([x0, np.zeros((nz, n)), np.zeros((3, n))])
    rng = np.random.default_rng(seed)
    sigma = np.zeros(NX) if noise_sigma is None else np.asarray(noise_sigma, float)
    S = o.steps_per_call
    last_second_calls = max(1, int(round(1.0 / (period * S))))
    sat_history = []
    fell = np.zeros(n, bool)
    if hasattr(controller, "gains_at"):  # scheduled: each point's gains from its own user mass
        m4 = params[BALANCE_PARAM_NAMES.index("m4")]
        G = np.column_stack([gain_vector(*controller.gains_at(float(m))) for m in m4])
    elif _is_linear(controller):
        G = np.tile(gain_vector(controller.K, controller.Ki)[:, None], (1, n))
    else:
        G = np.zeros((1, n))
    for _ in range(calls):
        y[-1] = 0.0
        noise = (rng.normal(size=(NX, S * n)) * sigma[:, None]) if sigma.any() else np.zeros((NX, S * n))
        y = np.asarray(fn(y, params, w, r, noise, G))
        fell |= ~(y[-3] < o.theta3_limit)
        sat_history.append(y[-1].copy())
    sat_end = np.sum(sat_history[-last_second_calls:], axis=0) / (last_second_calls * S)
    final = y[:NX]
    return BatchResult(final, y[-3], y[-2], sat_end, fell, np.isfinite(y).all(axis=0))
