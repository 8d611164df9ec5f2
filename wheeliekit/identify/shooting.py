"""Parameter estimation from a recorded trial by multiple-shooting least squares (CasADi + IPOPT).

Every logged sample t_k carries a state x_k (a decision variable; for a log faster than the model's
RK4 step, every sample within NODE_SPACING of a node is the node's motion instead); between samples
the model is integrated by RK4 (steps ≤ ``substep``) with the inputs as logged — held until the next
sample (zero-order hold, ``input_hold="zoh"``) or varying linearly between samples ("foh") — and
continuity x_{k+1} = F(x_k, u_k, θ) is a constraint, so an unstable chair's long trial neither
diverges nor needs a controller model. The cost is ½·Σ ((y − x)/σ_c)² over every sampled channel c;
σ_c, unless given, starts from the channel's sample-to-sample scatter and is re-estimated from the
residuals at the optimum (then the problem is solved again).

Uncertainty: the Gauss–Newton covariance of the constrained least squares — the θ block of
[[JᵣᵀJᵣ, Cᵀ], [C, 0]]⁻¹, Jᵣ the weighted residuals' Jacobian and C the continuity constraints' — with
each channel's variance inflated by its residuals' integrated autocorrelation time (quantisation of a
slowly moving signal is not white noise, and white-noise errors would be too small), and,
on request, a residual bootstrap (each channel's residuals resampled onto the fit and the problem
solved again). A parameter whose standard error is ten times its value (or its starting value's
scale), or two whose correlation exceeds CORRELATION_WARNING, is named in a warning: the trial cannot
tell it (them) apart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from wheeliekit.errors import ConfigError
from wheeliekit.identify.diagnostics import (autocorrelation_time, quantum, second_difference_scatter, whiteness,
                                             whiteness_warnings)
from wheeliekit.identify.log import TrialLog
from wheeliekit.identify.models import TrialModel
from wheeliekit.params.dotted import allowed_range

CORRELATION_WARNING = 0.98
INPUT_HOLDS = ("zoh", "foh")  # the input between two samples: held (zero order) or interpolated (first)
Z95 = 1.959963984540054  # the normal distribution's two-sided 95 % quantile


@dataclass(frozen=True)
class IdentifyOptions:
    """Settings of the estimator: the largest RK4 step [s] (None: the model's own), the channels' noise σ (name → σ in the
    channel's unit; None: estimated), how the logged inputs were applied between samples
    (``input_hold``, INPUT_HOLDS: "zoh" held until the next sample, "foh" varying linearly between
    them, for an input applied continuously or faster than it was logged), bootstrap repeats (0: none),
    the coverage check's synthetic trials (``coverage``, 0: none; ``check_coverage``) and their seed,
    IPOPT's tolerance and the most re-linearisations."""

    substep: float | None = None
    noise: dict | None = None
    input_hold: str = "zoh"
    bootstrap: int = 0
    coverage: int = 0
    seed: int = 0
    tol: float = 1e-10
    max_outer: int = 12


@dataclass(frozen=True)
class Identification:
    """Estimates of ``names`` [their units]: ``values``, standard errors ``se``, 95 % intervals
    ``low``/``high``, the ``correlation`` matrix [-], ``warnings`` (parameters the trial cannot
    identify), each channel's noise σ, the fit and residuals per sample (``fit``: DataFrame), the
    observations used, IPOPT's iterations, and the bootstrap's standard errors and percentile
    intervals (None without it)."""

    model: str
    names: tuple[str, ...]
    values: np.ndarray
    se: np.ndarray
    correlation: np.ndarray
    warnings: list[str]
    noise: dict
    fit: object = field(repr=False)
    observations: int = 0
    iterations: int = 0
    success: bool = True
    bootstrap_se: np.ndarray | None = None
    bootstrap_low: np.ndarray | None = None
    bootstrap_high: np.ndarray | None = None
    coverage: dict | None = None
    """The coverage check (``check_coverage``): per name {coverage, bias_se, widened_by}, and "trials"."""
    bounds: tuple | None = None
    """(lower, upper) physical bounds of the parameters, in their units (±inf where a field has none):
    the intervals are cut at them, and ``bounded`` names those the data push against."""
    bounded: tuple = ()
    """The names whose 95 % interval reaches a physical bound (a resistance at 0, an inertia near 0):
    their interval is one-sided there."""
    whiteness: dict | None = None
    """Per channel, the Ljung–Box test of its residuals (diagnostics.whiteness): {q, lags, p, rms,
    quantum, coloured}; a coloured channel is named in ``warnings``."""

    @property
    def low(self) -> np.ndarray:
        """Lower ends of the 95 % intervals (value − 1.96·se), never below the parameter's lower bound."""
        return np.maximum(self.values - Z95 * self.se, self.bounds[0]) if self.bounds is not None else \
            self.values - Z95 * self.se

    @property
    def high(self) -> np.ndarray:
        """Upper ends of the 95 % intervals (value + 1.96·se), never above the parameter's upper bound."""
        return np.minimum(self.values + Z95 * self.se, self.bounds[1]) if self.bounds is not None else \
            self.values + Z95 * self.se

    def to_dict(self) -> dict:
        """Estimates {value, se, ci95 [low, high], (bootstrap)}, the correlation matrix, the warnings,
        the channels' σ and the fit's size."""
        estimates = {}
        for i, n in enumerate(self.names):
            row = {"value": float(self.values[i]), "se": float(self.se[i]),
                   "ci95": [float(self.low[i]), float(self.high[i])]}
            if self.bootstrap_se is not None:
                row["bootstrap"] = {"se": float(self.bootstrap_se[i]),
                                    "ci95": [float(self.bootstrap_low[i]), float(self.bootstrap_high[i])]}
            if self.coverage is not None:
                row["coverage"] = {**self.coverage[n], "trials": self.coverage["trials"]}
            if n in self.bounded:
                row["at_bound"] = True
            estimates[n] = row
        return {"model": self.model, "success": self.success, "estimates": estimates,
                "correlation": {"names": list(self.names), "matrix": self.correlation.tolist()},
                "warnings": list(self.warnings), "noise": dict(self.noise), "whiteness": self.whiteness or {},
                "observations": self.observations,
                "iterations": self.iterations}


class _Problem:
    """The multiple-shooting NLP of one trial, built once; p = P0 + Dm·(z − Zlin) is
    re-linearised between solves through its parameters."""

    def __init__(self, model: TrialModel, t: np.ndarray, n_u: int, channels: list[str], n_theta: int,
                 n_p: int, substep: float, hold: str = "zoh"):
        nx, K = len(model.states), t.size
        self.nx, self.K, self.n_theta, self.hold = nx, K, n_theta, hold
        x, pp, h = ca.SX.sym("x", nx), ca.SX.sym("p", n_p), ca.SX.sym("h")
        ua, ub = ca.SX.sym("ua", n_u), ca.SX.sym("ub", n_u)  # the input at a step's start and end
        f = ca.Function("f", [x, ua, pp], [model.rhs(x, ua, pp)])
        mid = 0.5 * (ua + ub)
        k1 = f(x, ua, pp)
        k2 = f(x + h / 2 * k1, mid, pp)
        k3 = f(x + h / 2 * k2, mid, pp)
        k4 = f(x + h * k3, ub, pp)
        rk4 = ca.Function("rk4", [x, ua, ub, pp, h], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
        z = ca.MX.sym("z", n_theta)
        P0, Dm, Zlin = ca.MX.sym("P0", n_p), ca.MX.sym("Dm", n_p, n_theta), ca.MX.sym("Zlin", n_theta)
        p = P0 + ca.mtimes(Dm, z - Zlin)
        # the inputs as logged: held over each interval (zoh), or interpolated between its samples (foh)
        U = ca.MX.sym("U", n_u, K - 1 if hold == "zoh" else K)
        dt = np.diff(t)
        steps = np.maximum(1, np.ceil(dt / substep - 1e-9)).astype(int)
        blocks = _blocks(dt, steps)
        self.nodes = np.r_[[start for start, _, _ in blocks], K - 1]  # the samples that carry a state
        X = ca.MX.sym("X", nx, self.nodes.size)
        # one kernel per (samples, RK4 steps per sample) of a block: the states at the block's samples
        # after its node, the last being the next node's (continuity)
        columns, sources = [], {}
        offset = self.nodes.size  # column of the first kernel output in horzcat(X, outputs…)
        for length, n in sorted({(length, n) for _, length, n in blocks}):
            group = [b for b, (_, bl, bn) in enumerate(blocks) if (bl, bn) == (length, n)]
            xs, ps = ca.SX.sym("xs", nx), ca.SX.sym("ps", n_p)
            u0, u1, hs = ca.SX.sym("u0", n_u, length), ca.SX.sym("u1", n_u, length), ca.SX.sym("hs", 1, length)
            y, outs = xs, []
            for i in range(length):
                for j in range(n):  # u0 → u1 across the sample interval (equal under zoh)
                    y = rk4(y, u0[:, i] + (u1[:, i] - u0[:, i]) * j / n, u0[:, i] + (u1[:, i] - u0[:, i]) * (j + 1) / n,
                            ps, hs[i] / n)
                outs.append(y)
            F = ca.Function(f"F{length}x{n}", [xs, u0, u1, ps, hs], [ca.horzcat(*outs)])
            samples = np.concatenate([blocks[b][0] + np.arange(length) for b in group])  # each interval's start
            start = U[:, samples.tolist()]
            end = start if hold == "zoh" else U[:, (samples + 1).tolist()]
            columns.append(F.map(len(group))(X[:, group], start, end, p, ca.DM(dt[samples]).T))
            for q, b in enumerate(group):
                for i in range(length):
                    sources[blocks[b][0] + i + 1] = offset + q * length + i
            offset += len(group) * length
        everything = ca.horzcat(X, *columns)
        at_nodes = dict(zip(self.nodes.tolist(), range(self.nodes.size)))
        states = everything[:, [at_nodes.get(k, sources.get(k)) for k in range(K)]]  # every sample's state
        ends = everything[:, [sources[k] for k in self.nodes[1:].tolist()]]
        defects = X[:, 1:] - ends
        Y = ca.MX.sym("Y", len(channels), K)
        W = ca.MX.sym("W", len(channels), K)  # mask / σ (0 where not sampled)
        rows = [model.states.index(model.measured(c)) for c in channels]
        # a reading of a state less an offset of the parameters (the IMU's pitch = φ − φ0)
        offsets = ca.vertcat(*[p[model.readings[c][1]] if c in model.readings else 0 for c in channels])
        residuals = ca.vec((states[rows, :] - ca.repmat(offsets, 1, K) - Y) * W)
        w = ca.vertcat(ca.vec(X), z)
        params = ca.vertcat(ca.vec(Y), ca.vec(W), ca.vec(U), P0, ca.vec(Dm), Zlin)
        g = ca.vec(defects)
        nlp = {"x": w, "p": params, "f": 0.5 * ca.sumsqr(residuals), "g": g}
        # The interval kernel stays mapped over the samples (MX over one SX function): time and memory
        # grow linearly with the samples (a whole-trial SX graph took 4 GB at 4,000 samples, and was
        # slower even at 400). The wheelie: the Gauss–Newton Hessian λ_f·JᵣᵀJᵣ (the constraints' and,
        # between the nodes of a block, the motion's curvature left out), a few dozen iterations; the
        # balancing chair: CasADi's exact Hessian (TrialModel.gauss_newton).
        extra = {}
        if model.gauss_newton:
            Jr = ca.jacobian(residuals, w)
            lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.numel())
            extra = {"hess_lag": ca.Function("hess_lag", [w, params, lam_f, lam_g],
                                             [ca.triu(lam_f * ca.mtimes(Jr.T, Jr))])}
        # QAMD: MUMPS's symbolic factorisation of the shooting KKT, redone at every solve, is half the
        # time with its default ordering (19 s against 36 s at 20,000 samples)
        ipopt = {"print_level": 0, "tol": 1e-10, "max_iter": 500, "sb": "yes", "mumps_pivot_order": 6}
        self.solver = ca.nlpsol("identify", "ipopt", nlp, {"ipopt": ipopt, "print_time": False,
                                                           "error_on_fail": False, **extra})
        # the re-solves (new weights, a new linearisation) restart from the last primal–dual solution
        shared = {"grad_f": self.solver.get_function("nlp_grad_f"), "jac_g": self.solver.get_function("nlp_jac_g"),
                  "hess_lag": self.solver.get_function("nlp_hess_l")}
        self.warm = ca.nlpsol("identify_warm", "ipopt", nlp, {
            "ipopt": {**ipopt, "warm_start_init_point": "yes", "mu_init": 1e-6, "warm_start_bound_push": 1e-9,
                      "warm_start_mult_bound_push": 1e-9}, "print_time": False, "error_on_fail": False, **shared})
        self.parts = ca.Function("parts", [w, params], [residuals, ca.jacobian(residuals, w), g, ca.jacobian(g, w),
                                                       states])
        self.n_g = g.numel()

    def pack(self, Y, Wt, U, P0, Dm, Zlin):
        """The NLP's parameter vector: data ``Y``, weights ``Wt`` (mask/σ), inputs ``U`` (K − 1 × n_u)
        and the linearisation p = P0 + Dm·(z − Zlin)."""
        held = U[:-1] if self.hold == "zoh" else U
        return np.concatenate([Y.ravel(order="F"), Wt.ravel(order="F"), held.T.ravel(order="F"), P0,
                               Dm.ravel(order="F"), Zlin])


NODE_SPACING = 0.01
"""s: the longest shooting interval over samples that each take one RK4 step (a log faster than the
model's step): a 1 kHz log keeps a state every 10th sample, and the samples between are the node's
motion (the same optimum, a tenth of the variables)."""


def _blocks(dt: np.ndarray, steps: np.ndarray) -> list[tuple[int, int, int]]:
    """The shooting intervals (first sample, samples, RK4 steps per sample): one per sample interval,
    or, where every interval takes one step, runs of them up to NODE_SPACING long."""
    if dt.size == 0:
        return []
    if np.all(steps == 1):
        length = max(1, int(NODE_SPACING / float(np.median(dt)) + 1e-9))
        return [(k, min(length, dt.size - k), 1) for k in range(0, dt.size, length)]
    return [(k, 1, int(n)) for k, n in enumerate(steps)]


_PROBLEMS: dict = {}  # the last NLPs built, by (model, times, channels, sizes): a repeated trial grid reuses one


def _problem(model: TrialModel, t: np.ndarray, n_u: int, channels: list[str], n_theta: int, n_p: int,
             substep: float, hold: str = "zoh") -> "_Problem":
    key = (model.name, t.tobytes(), n_u, tuple(channels), n_theta, n_p, substep, hold)
    if key not in _PROBLEMS:
        if len(_PROBLEMS) >= 4:
            _PROBLEMS.pop(next(iter(_PROBLEMS)))
        _PROBLEMS[key] = _Problem(model, t, n_u, channels, n_theta, n_p, substep, hold)
    return _PROBLEMS[key]


def _scaled(model: TrialModel, log: TrialLog, factors: dict) -> TrialLog:
    """``log`` with each scaled channel (TrialModel.scaled: the encoder's counts) turned into the state
    it measures, times its factor from ``factors``; one line when the factor is missing or the state
    is logged too."""
    columns = dict(log.columns)
    for channel, (state, option) in model.scaled.items():
        if channel not in columns:
            continue
        if channel not in factors:
            raise ConfigError(f"{log.source}: the log gives {channel}; give {option} to turn them into {state}")
        if state in columns:
            raise ConfigError(f"{log.source}: the log gives both {channel} and {state}; keep one")
        columns[state] = factors[channel] * columns.pop(channel)
    return TrialLog(log.t, columns, log.source)


def _scatter_noise(values: np.ndarray) -> float:
    """A channel's starting noise σ: the robust scatter of its second differences (a signal smooth at
    the logging rate leaves only the noise there, with variance 6σ²), and at least the σ of its
    quantisation, q/√12 with q the smallest step between logged values."""
    x = values[np.isfinite(values)]
    if x.size < 4:
        return 1.0
    scatter = second_difference_scatter(x)
    q = quantum(x)
    floor = max(q / math.sqrt(12.0), 1e-9 * max(1.0, float(np.ptp(x))))
    return max(scatter, floor)


def identify(model: TrialModel, params, log: TrialLog, names: list[str],
             options: IdentifyOptions | None = None, torque_constant: float | None = None,
             factors: dict | None = None, progress=None) -> Identification:
    """Estimates of the dotted parameters ``names`` of ``params`` from the trial ``log`` on ``model``
    (module docstring). ``torque_constant`` [N·m/A] turns a logged motor current into the torque;
    ``factors`` gives each scaled channel's factor (TrialModel.scaled; "counts": rad per count);
    ``progress(stage, done, total)``, if given, hears of each solve, the covariance and each trial of
    the bootstrap and the coverage check."""
    o = options or IdentifyOptions()
    tell = progress or (lambda stage, done, total: None)
    log = _scaled(model, log, factors or {})
    logged = [c for c in (*model.states, *model.readings) if c in log.columns and np.isfinite(log.columns[c]).any()]
    if not logged:
        raise ConfigError(f"{log.source}: no measured channel; log any of "
                          f"{', '.join((*model.states, *model.readings, *model.scaled))}")
    for reading, (needed, why) in model.companions.items():
        if reading in logged and not any(c in logged for c in needed):
            raise ConfigError(f"{log.source}: {reading} needs {' or '.join(needed)} beside it: {why}")
    n_obs = log.observations(logged)
    if n_obs <= len(names) + len(model.states):
        raise ConfigError(f"{log.source}: {n_obs} sampled values cannot fit {len(names)} parameters and the "
                          f"{len(model.states)} initial states; log a longer trial")
    # a channel that never changes (ω of a chair that only went straight) carries no information
    channels = [c for c in logged if np.ptp(log.columns[c][np.isfinite(log.columns[c])]) > 1e-12]
    if not channels:
        raise ConfigError(f"{log.source}: no logged channel changes during the trial; nothing to fit")
    n_obs = log.observations(channels)
    u = []
    for name in model.inputs:
        if name in log.columns:
            u.append(log.columns[name])
        else:
            if torque_constant is None:
                raise ConfigError(f"{log.source}: the log gives {model.alternatives[name]}, not {name}: give "
                                  "--torque-constant (N·m/A at the wheel)")
            u.append(torque_constant * log.columns[model.alternatives[name]])
    u = np.column_stack(u)
    theta0 = np.array([model.value(params, n) for n in names])
    scale = np.maximum(np.abs(theta0), 1e-3)
    Y = np.vstack([np.nan_to_num(log.columns[c]) for c in channels])
    mask = np.vstack([np.isfinite(log.columns[c]) for c in channels]).astype(float)
    given = o.noise or {}
    sigma = np.array([given.get(c, _scatter_noise(log.columns[c])) for c in channels])
    start_sigma = sigma.copy()
    n_p = len(model.vector(params))
    if o.input_hold not in INPUT_HOLDS:
        raise ConfigError(f"input hold {o.input_hold!r} is not allowed; choose one of {', '.join(INPUT_HOLDS)}")
    problem = _problem(model, log.t, u.shape[1], channels, len(names), n_p, o.substep or model.substep,
                       o.input_hold)
    lo, hi = np.array([allowed_range(params, n) for n in names]).T
    span = 1e-6  # keep strictly inside the fields' ranges (z is θ over its scale)
    lbx = np.r_[np.full(len(model.states) * problem.nodes.size, -np.inf), (lo - theta0) / scale + span]
    ubx = np.r_[np.full(len(model.states) * problem.nodes.size, np.inf), (hi - theta0) / scale - span]
    guess = _state_guess(model, log, np.asarray(model.vector(params), float))[:, problem.nodes]
    w0 = np.concatenate([guess.ravel(order="F"), np.zeros(len(names))])
    z_lin, iterations, success, sol = np.zeros(len(names)), 0, False, None
    re_estimated = bool(set(channels) - set(given))
    for outer in range(o.max_outer):
        tell(f"fitting {', '.join(names)} to {log.t.size} samples (solve {outer + 1})", outer, 0)
        theta_lin = theta0 + scale * z_lin
        p_lin, D = model.jacobian(params, names, theta_lin)
        args = problem.pack(Y, mask / sigma[:, None], u, p_lin, D * scale, z_lin)
        solver = problem.solver if sol is None else problem.warm
        duals = {} if sol is None else {"lam_x0": sol["lam_x"], "lam_g0": sol["lam_g"]}
        sol = solver(x0=w0, p=args, lbg=0, ubg=0, lbx=lbx, ubx=ubx, **duals)
        stats = solver.stats()
        if duals and not stats.get("success"):  # a failed restart: solve again from the primal point alone
            iterations += int(stats.get("iter_count", 0))
            sol = problem.solver(x0=w0, p=args, lbg=0, ubg=0, lbx=lbx, ubx=ubx)
            stats = problem.solver.stats()
        iterations += int(stats.get("iter_count", 0))
        success = bool(stats.get("success"))
        w0 = np.asarray(sol["x"]).ravel()
        z = w0[-len(names):]
        moved = float(np.max(np.abs(z - z_lin)))
        z_lin = z
        if re_estimated:  # the channels' σ from the residuals at this optimum
            r = np.asarray(problem.parts(w0, args)[0]).ravel().reshape(len(channels), -1, order="F")
            dof = 1.0 - (len(names) + len(model.states)) / n_obs
            new = np.array([max(sigma[i] * math.sqrt(float(np.sum(r[i] ** 2)) / max(1.0, mask[i].sum() * dof)),
                                1e-3 * start_sigma[i]) if c not in given else sigma[i]
                            for i, c in enumerate(channels)])
            changed = float(np.max(np.abs(new / sigma - 1.0)))
            sigma = new
            if moved < 1e-7 and changed < 1e-3:
                break
        elif moved < 1e-7:
            break
    p_lin, D = model.jacobian(params, names, theta0 + scale * z_lin)
    args = problem.pack(Y, mask / sigma[:, None], u, p_lin, D * scale, z_lin)
    values = theta0 + scale * z_lin
    residuals = np.asarray(problem.parts(w0, args)[0]).ravel().reshape(len(channels), -1, order="F")
    tell("the covariance", 0, 0)
    inflation = np.array([autocorrelation_time(residuals[i][mask[i] > 0]) for i in range(len(channels))])
    covariance_args = problem.pack(Y, mask / (sigma * np.sqrt(inflation))[:, None], u, p_lin, D * scale, z_lin)
    try:
        cov_z, states = _covariance(problem, w0, covariance_args, len(names))
    except UnseenStates:
        raise ConfigError(f"{log.source}: the logged channels ({', '.join(channels)}) cannot determine the chair's "
                          f"states and {', '.join(names)}; log an angle too (phi, pitch or theta)") from None
    cov = cov_z * np.outer(scale, scale)
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    corr = np.nan_to_num(corr)
    np.fill_diagonal(corr, 1.0)
    warnings = _warnings(names, values, se, corr, scale)
    bounded = tuple(n for i, n in enumerate(names) if values[i] - Z95 * se[i] < lo[i] or values[i] + Z95 * se[i] > hi[i])
    for i, n in enumerate(names):
        if n in bounded:
            side, bound = ("lower", lo[i]) if values[i] - Z95 * se[i] < lo[i] else ("upper", hi[i])
            warnings.append(f"{n} = {values[i]:.4g} ± {se[i]:.2g}: its 95 % interval reaches the {side} bound {bound:g}, "
                            "where it is cut (one-sided): the trial does not keep it away from the bound")
    fitted = _channel_fits(channels, states, model, p_lin)
    fit = _fit_frame(log.t, channels, Y, mask, fitted)
    white = whiteness(fit, channels, log.columns)
    warnings += whiteness_warnings(white, o.input_hold)
    result = Identification(model.name, tuple(names), values, se, corr, warnings, dict(zip(channels, sigma)), fit,
                            n_obs, iterations, success, bounds=(lo, hi), bounded=bounded, whiteness=white)
    if o.bootstrap:
        result = _bootstrap(result, problem, w0, Y, mask, sigma, states, model, (p_lin, D * scale), theta0, scale,
                            z_lin, o, lbx, ubx, u, tell)
    if o.coverage:
        result = check_coverage(result, problem, w0, Y, mask, sigma, inflation, states, model,
                                (p_lin, D * scale), theta0, scale, z_lin, o, lbx, ubx, u, tell)
    return result


COVERAGE_FLOOR = 0.90  # below this empirical coverage of the 95 % intervals, they are widened
BIAS_LIMIT = 1.0  # a mean estimate this many standard errors off the truth widens them too


def check_coverage(result, problem, w, Y, mask, sigma, inflation, states, model, linearisation, theta0, scale,
                   z_lin, o, lbx, ubx, u, tell=lambda stage, done, total: None):
    """The 95 % intervals checked on the trial itself: ``o.coverage`` synthetic trials made from the
    estimate — the fitted trajectory (a motion of the model with the estimated parameters and the
    trial's own input and sampling) plus each channel's residuals resampled in blocks as long as
    their autocorrelation time (``inflation``), so their colour is kept — each identified again with its
    own interval. Coverage: the share of those intervals that hold the estimate they were made from;
    bias: their estimates' mean offset from it, in standard errors. When the coverage is below
    COVERAGE_FLOOR or the bias beyond BIAS_LIMIT, the standard errors are widened to what the trials'
    95th percentile of |error|/se needs, and a warning says so. Returns the Identification with
    ``coverage`` and, if widened, the wider ``se``."""
    from dataclasses import replace

    rng = np.random.default_rng(o.seed + 1)
    p_lin, Dm = linearisation
    fitted, residual = _fitted_and_residuals(result, states, model, Y, mask, p_lin)
    n_theta = len(result.names)
    truth = (result.values - theta0) / scale  # the estimate, in z
    weights = mask / sigma[:, None]
    covariance_weights = mask / (sigma * np.sqrt(inflation))[:, None]
    errors = []  # each trial's estimate minus the value it was made from, in its own standard errors
    for trial in range(o.coverage):
        tell("the coverage check's trials", trial, o.coverage)
        Yb = fitted.copy()
        for i in range(len(result.noise)):
            pool = np.flatnonzero(mask[i] > 0)
            block = max(1, int(round(inflation[i])))
            starts = rng.integers(0, max(1, pool.size - block + 1), size=pool.size // block + 1)
            picks = np.concatenate([pool[s:s + block] for s in starts])[:pool.size]
            Yb[i, pool] = fitted[i, pool] + residual[i, picks]
        wb = _refit(problem, w, Yb, weights, u, linearisation, z_lin, lbx, ubx)
        cov_b, _ = _covariance(problem, wb, problem.pack(Yb, covariance_weights, u, p_lin, Dm, z_lin), n_theta)
        errors.append((wb[-n_theta:] - truth) / np.sqrt(np.maximum(np.diag(cov_b), 1e-300)))
    errors = np.array(errors)
    ratios = np.abs(errors)
    covered = (ratios <= Z95).mean(axis=0)
    bias = errors.mean(axis=0)
    needed = np.maximum(1.0, np.percentile(ratios, 95, axis=0) / Z95)
    widen = (covered < COVERAGE_FLOOR) | (np.abs(bias) > BIAS_LIMIT)
    factor = np.where(widen, needed, 1.0)
    warnings = list(result.warnings)
    for i, name in enumerate(result.names):
        if widen[i]:
            warnings.append(f"{name}: on {o.coverage} trials made from the estimate its 95 % interval held the value "
                            f"{100 * covered[i]:.0f} % of the time (bias {bias[i]:+.2f} standard errors); the "
                            f"interval is widened ×{factor[i]:.2f}")
    report = {name: {"coverage": float(covered[i]), "bias_se": float(bias[i]), "widened_by": float(factor[i])}
              for i, name in enumerate(result.names)}
    return replace(result, se=result.se * factor, warnings=warnings, coverage={**report, "trials": o.coverage})


def _state_guess(model: TrialModel, log: TrialLog, p: np.ndarray) -> np.ndarray:
    """States at the samples: each logged channel interpolated over its gaps (a reading plus its
    offset from the parameter vector ``p``: φ = pitch + φ0); a rate not logged is the derivative of its
    logged angle (φ̇ from φ …); otherwise 0."""
    t, out = log.t, np.zeros((len(model.states), log.t.size))
    sources = {**{state: (c, p[j]) for c, (state, j) in model.readings.items()},
               **{name: (name, 0.0) for name in model.states}}  # a state logged itself is preferred
    for i, name in enumerate(model.states):
        column, offset = sources[name]
        values = log.columns.get(column)
        if values is not None and np.isfinite(values).sum() >= 2:
            ok = np.isfinite(values)
            out[i] = np.interp(t, t[ok], values[ok]) + offset
    rates = {"dphi": "phi", "dtheta": "theta", "dtheta3": "theta3"}
    for i, name in enumerate(model.states):
        angle = rates.get(name)
        if angle in model.states and name not in log.columns and t.size > 2:
            out[i] = np.gradient(out[model.states.index(angle)], t)
    return out


def _sparse(m) -> sp.csc_matrix:
    m = ca.DM(m)
    r, c = m.sparsity().get_triplet()
    return sp.csc_matrix((np.asarray(m.nonzeros(), float), (r, c)), shape=m.shape)


def _covariance(problem: _Problem, w: np.ndarray, args: np.ndarray, n_theta: int):
    """(Cov of the scaled parameters z, the fitted states): the θ block of [[JᵀJ, Cᵀ], [C, 0]]⁻¹ (a
    1e-12 ridge on the z block keeps a parameter the trial cannot see finite and huge), factorised by
    MUMPS (CasADi's linear solver: a fill-reducing ordering and pivoting for a symmetric indefinite
    matrix), whose fill grows linearly with the samples of a shooting problem. (SuperLU's column
    ordering filled 10⁸ entries at 4,000 samples; eliminating the states instead is single shooting,
    whose sensitivities of an unstable chair grow like e^(λt) and leave no digit in the normal
    equations.)"""
    _, Jr, _, Jc, X = problem.parts(w, args)
    Jr, Jc = _sparse(Jr), _sparse(Jc)
    H = (Jr.T @ Jr).tocsc()
    n = H.shape[0]
    # a state no channel sees leaves a direction the data cannot fix (θ's origin when no wheel angle or
    # rate is logged: θ enters nothing else): a ridge far below the data's weights pins it without
    # moving the parameters' block
    floor = 1e-12 * max(float(H.diagonal().max()), 1.0)
    ridge = sp.diags(np.r_[np.full(n - n_theta, floor), np.full(n_theta, 1e-12)])
    K = sp.bmat([[H + ridge, Jc.T], [Jc, None]], format="csc")
    banded = _banded_theta_block(K, problem.nx, problem.nodes.size, n_theta)
    if banded is not None:
        return banded, np.asarray(X)
    K.sort_indices()
    sparsity = ca.Sparsity(K.shape[0], K.shape[1], K.indptr.tolist(), K.indices.tolist())
    values = ca.DM(sparsity, K.data)
    solver = ca.Linsol("identify_kkt", "mumps", sparsity)
    solver.sfact(values)
    solver.nfact(values)
    rhs = np.zeros((K.shape[0], n_theta))
    rhs[n - n_theta + np.arange(n_theta), np.arange(n_theta)] = 1.0
    solved = np.asarray(solver.solve(values, ca.DM(rhs)))
    if not np.abs(K @ solved - rhs).max() <= 1e-6:  # MUMPS gave up (a log that sees few states)
        try:
            solved = spla.splu(K).solve(rhs)
        except RuntimeError:  # singular: the logged channels cannot fix the states and parameters
            raise UnseenStates() from None
    cov = solved[n - n_theta:n]
    return 0.5 * (cov + cov.T), np.asarray(X)


MAX_BANDWIDTH = 64  # a KKT system whose interleaved band is wider goes to MUMPS


def _banded_theta_block(K: sp.csc_matrix, nx: int, samples: int, n_theta: int) -> np.ndarray | None:
    """The θ block of K⁻¹ through the band of the shooting structure: with each sample's states
    followed by its continuity defect (x_0, g_0, x_1, g_1, …), the system without θ, A, is banded
    (bandwidth about 2·nx), and the θ block is S⁻¹ for the Schur complement S = D − Bᵀ·A⁻¹·B, B the
    θ columns — LAPACK's banded LU with partial pivoting, time and memory linear in the samples (a
    twentieth of MUMPS's at 20,000 samples). None when A is singular, the band is wider than
    MAX_BANDWIDTH, or the solution's residual in K is not small (MUMPS takes over)."""
    import scipy.linalg as sla

    n = nx * samples + n_theta
    states = np.arange(nx * samples).reshape(samples, nx)
    defects = n + np.arange(nx * (samples - 1)).reshape(samples - 1, nx)
    interleaved = np.concatenate([np.hstack([states[:-1], defects]).ravel(), states[-1]])
    order = np.concatenate([interleaved, np.arange(n - n_theta, n)])
    P = K[order][:, order].tocsc()
    m = P.shape[0] - n_theta
    A = P[:m, :m].tocoo()
    width = int(np.max(np.abs(A.row - A.col))) if A.nnz else 0
    if width > MAX_BANDWIDTH:
        return None
    bands = np.zeros((2 * width + 1, m))
    bands[width + A.row - A.col, A.col] = A.data
    B, D = P[:m, m:].toarray(), P[m:, m:].toarray()
    try:
        AiB = sla.solve_banded((width, width), bands, B, check_finite=False)
        cov = np.linalg.inv(D - B.T @ AiB)
    except (np.linalg.LinAlgError, ValueError):
        return None
    solution = np.vstack([-AiB @ cov, cov])  # P·solution = the unit vectors of θ
    unit = np.zeros_like(solution)
    unit[m + np.arange(n_theta), np.arange(n_theta)] = 1.0
    if not np.all(np.isfinite(solution)) or not np.abs(P @ solution - unit).max() <= 1e-6:
        return None
    return 0.5 * (cov + cov.T)


class UnseenStates(ArithmeticError):
    """The trial's channels leave the states and parameters undetermined (a singular KKT system)."""


def _warnings(names, values, se, corr, scale) -> list[str]:
    """The parameters the trial cannot identify: a standard error ten times the larger of the value
    and its scale (the starting value, at least 1e-3), and pairs correlated beyond CORRELATION_WARNING."""
    out = []
    for i, n in enumerate(names):
        if not np.isfinite(se[i]) or se[i] > 10 * max(abs(values[i]), scale[i]):
            out.append(f"{n} is not identifiable from this trial: its standard error {se[i]:.3g} dwarfs its value "
                       f"{values[i]:.3g}")
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            if abs(corr[i, j]) > CORRELATION_WARNING:
                out.append(f"{names[i]} and {names[j]} cannot be told apart by this trial (correlation "
                           f"{corr[i, j]:+.3f}): fix one, or record a trial that moves them differently")
    return out


def _channel_fits(channels, states, model, p) -> np.ndarray:
    """The logged channels as the fitted model gives them at the samples: the state each measures, less
    its reading's offset from the parameter vector ``p`` (TrialModel.readings)."""
    return np.vstack([states[model.states.index(model.measured(c))]
                      - (p[model.readings[c][1]] if c in model.readings else 0.0) for c in channels])


def _fit_frame(t, channels, Y, mask, fitted):
    import pandas as pd

    data = {"t": t}
    for i, c in enumerate(channels):
        data[c] = np.where(mask[i] > 0, Y[i], np.nan)
        data[f"{c}_fit"] = fitted[i]
        data[f"{c}_residual"] = np.where(mask[i] > 0, Y[i] - fitted[i], np.nan)
    return pd.DataFrame(data)


def _fitted_and_residuals(result, states, model, Y, mask, p) -> tuple[np.ndarray, np.ndarray]:
    """The fitted channels of ``result`` (from ``states`` and the parameter vector ``p``) and the
    residuals where sampled (0 elsewhere)."""
    fitted = _channel_fits(list(result.noise), states, model, p)
    return fitted, np.where(mask > 0, Y - fitted, 0.0)


def _refit(problem, w, Yb, weights, u, linearisation, z_lin, lbx, ubx) -> np.ndarray:
    """The NLP's solution for the data ``Yb`` with ``weights`` (mask/σ), from ``w``, with the final
    ``linearisation`` (P0, Dm) of p about ``z_lin``."""
    p_lin, Dm = linearisation
    sol = problem.solver(x0=w, p=problem.pack(Yb, weights, u, p_lin, Dm, z_lin), lbg=0, ubg=0, lbx=lbx, ubx=ubx)
    return np.asarray(sol["x"]).ravel()


def _bootstrap(result, problem, w, Y, mask, sigma, states, model, linearisation, theta0, scale, z_lin, o, lbx, ubx,
               u, tell=lambda stage, done, total: None):
    """The residual bootstrap: ``o.bootstrap`` data sets fit + each channel's residuals resampled,
    each solved from the estimate with the final ``linearisation`` (P0, Dm) of p; standard errors and
    2.5–97.5 % percentile intervals."""
    from dataclasses import replace

    rng = np.random.default_rng(o.seed)
    fitted, residual = _fitted_and_residuals(result, states, model, Y, mask, linearisation[0])
    n_theta = len(result.names)
    draws = []
    for repeat in range(o.bootstrap):
        tell("the bootstrap's repeats", repeat, o.bootstrap)
        Yb = fitted.copy()
        for i in range(len(result.noise)):
            pool = residual[i][mask[i] > 0]
            Yb[i] = fitted[i] + rng.choice(pool, size=fitted.shape[1], replace=True)
        wb = _refit(problem, w, Yb, mask / sigma[:, None], u, linearisation, z_lin, lbx, ubx)
        draws.append(theta0 + scale * wb[-n_theta:])
    draws = np.array(draws)
    return replace(result, bootstrap_se=draws.std(axis=0, ddof=1), bootstrap_low=np.percentile(draws, 2.5, axis=0),
                   bootstrap_high=np.percentile(draws, 97.5, axis=0))
