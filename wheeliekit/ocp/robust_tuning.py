"""One feedback K for many users: the gain-tuning NLP of ``ocp.gain_tuning`` over S
scenarios at once.

Each scenario s is a user (a point of a box of dotted parameters, e.g. ``user.mass=60:90``) with its
own body coefficients, its own closed-loop trajectory from its own φ0 at rest, and its own
constraints (φ ≤ φ0 throughout: it lifts at once and never touches down; from ``settle_time`` on
|φ|, |φ̇|, |θ̇| inside the settling neighbourhood; |τ| ≤ torque_max). The gains K are shared. The
objective is the mean of the users' efforts J_s = ∫τ_s² dt [N²·s], or the worst of them through an
epigraph variable t ≥ J_s (min t). The NLP is built once for S scenarios; the bodies are NLP
parameters (an S × len(PARAM_NAMES) vector) and φ0_s enters through the variable and constraint
bounds, so another box with the same S re-solves without rebuilding.

The price of robustness is measured against each user's own optimum: the single-user problem
(``GainTuningProblem``) solved for every scenario, regret_s = (J_s(K_robust) − J_s(K_own)) /
J_s(K_own) · 100 %; and against the paper's K (§3.2) on the same scenarios.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np
import pandas as pd
from scipy.stats import qmc

from wheeliekit.control.wheelie import PAPER_K
from wheeliekit.errors import ConfigError, UnknownNameError
from wheeliekit.models import PARAM_NAMES, compose
from wheeliekit.models.wheelie import phase2
from wheeliekit.ocp.gain_tuning import GainTuningProblem, TuningOptions
from wheeliekit.ocp.core import OcpResult, call_ipopt, ipopt_options, ipopt_solver
from wheeliekit.ocp.transcription import hermite_simpson
from wheeliekit.params import WheelieParams

OBJECTIVES = ("mean", "worst")
SCENARIO_COLUMNS = {
    "J_robust": "effort ∫τ² of the robust K on this user (collocated) [N²·s]",
    "J_own": "effort of this user's own tuned K (single-user optimum) [N²·s]",
    "J_paper": "effort of the paper's K on this user (simulated states, same mesh) [N²·s]",
    "regret_pct": "(J_robust − J_own) / J_own [%]",
    "paper_vs_robust_pct": "(J_paper − J_robust) / J_robust [%]",
    "peak_torque_robust": "largest |τ| of the robust K on this user [N·m]",
    "paper_settled": "the paper's K meets this user's constraints (φ ≤ φ0, settled from settle_time)",
    "own_success": "IPOPT solved this user's own tuning problem",
}


def scenario_points(box: dict, scenarios: int, seed: int = 0) -> pd.DataFrame:
    """S = ``scenarios`` points of the ``box`` {dotted name: (low, high)}: the full grid
    when S = n^d (n ≥ 2 per parameter, corners included), otherwise a Latin-hypercube
    sample (``seed``). Returns one row per point, one column per name."""
    if not box:
        raise ConfigError("the user box is empty; give at least one --users NAME=LOW:HIGH")
    if not 1 <= scenarios <= 400:
        raise ConfigError(f"--scenarios = {scenarios} is not allowed; expected an integer in [1, 400]")
    names = list(box)
    d = len(names)
    n = round(scenarios ** (1.0 / d))
    if n >= 2 and n ** d == scenarios:
        axes = [np.linspace(*box[k], n) for k in names]
        pts = np.array(list(itertools.product(*axes)), float)
    else:
        unit = qmc.LatinHypercube(d, seed=seed).random(scenarios)
        lo, hi = np.array([box[k][0] for k in names]), np.array([box[k][1] for k in names])
        pts = lo + unit * (hi - lo)
    return pd.DataFrame(pts, columns=names)


def scenario_params(base: WheelieParams, points: pd.DataFrame) -> list[WheelieParams]:
    """The validated parameter set of each row of ``points`` (dotted name → value)
    applied to ``base`` (a one-line ParameterError if one is not allowed)."""
    return [base.replace(**{k: float(v) for k, v in row.items()}) for _, row in points.iterrows()]


def check_user_box(box: dict, base: WheelieParams) -> None:
    """Refuse a box of users before any work: every name must be a numeric dotted parameter of
    ``base`` and both ends of its range values that parameter allows.

    box: {dotted name: (low, high)}, e.g. ``{"user.mass": (60.0, 90.0)}``.
    base: the parameter set the users vary around.
    Raises UnknownNameError (listing the parameter names) or ParameterError (naming the end).
    """
    table = base.describe()
    names = [n for n, v in zip(table["name"], table["value"]) if not isinstance(v, str)]
    for name, (lo, hi) in box.items():
        if name not in names:
            raise UnknownNameError("parameter", name, names)
        for v in (lo, hi):
            base.replace(**{name: v})


@dataclass(frozen=True, kw_only=True)
class RobustTuningResult(OcpResult):
    """One K for S users, with the efforts it is judged by (N²·s) and each user's regret (%), and
    OcpResult's status and message; ``to_frame`` gives the scenarios (one row per user: the box
    point and SCENARIO_COLUMNS). A failed solve keeps IPOPT's last iterate (``to_dict`` gives K and
    the efforts only under ``last_iterate``)."""

    SOLUTION_FIELDS: ClassVar[tuple[str, ...]] = ("K", "J_mean", "J_worst", "regret_max", "regret_mean")
    FRAME: ClassVar[str] = "scenarios"

    K: np.ndarray
    """The robust gains (K_φ [N·m/rad], K_φ̇ [N·m·s/rad], K_θ̇ [N·m·s/rad])."""
    objective: str
    """What was minimised: "mean" or "worst" of the users' efforts."""
    J_mean: float
    """Mean over the scenarios of J_s(K) [N²·s]."""
    J_worst: float
    """Largest over the scenarios of J_s(K) [N²·s]."""
    J_mean_paper: float
    """Mean effort of the paper's K on the same scenarios [N²·s]."""
    J_worst_paper: float
    """Largest effort of the paper's K on the same scenarios [N²·s]."""
    regret_max: float
    """Largest regret, max_s regret_s [%] (NaN without each user's own K)."""
    regret_mean: float
    """Mean regret over the scenarios [%] (NaN without each user's own K)."""
    paper_settled: int
    """Scenarios on which the paper's K meets the constraints [-]."""
    scenarios: pd.DataFrame
    """One row per user: the box point and SCENARIO_COLUMNS."""
    build_time_s: float
    """Time to build the robust NLP [s]."""
    box: dict
    """The users' box, {dotted name: (low, high)} in each parameter's unit."""

    def to_dict(self) -> dict:
        """K, the efforts and regrets, the scenarios and the solver's report, JSON-safe."""
        out = self.solution_dict(("K", "objective", "J_mean", "J_worst", "J_mean_paper", "J_worst_paper",
                                  "regret_max", "regret_mean", "paper_settled", "build_time_s"))
        (out if self.success else out["last_iterate"])["K"] = [float(k) for k in self.K]
        return {**out, "S": len(self.scenarios), "box": {k: list(v) for k, v in self.box.items()},
                "options": self.options, "scenarios": self.scenarios.to_dict(orient="records"),
                "columns": SCENARIO_COLUMNS}


class RobustTuningProblem:
    """The S-scenario closed-loop NLP, built once; solve it for any S bodies.

    ``scenarios``: S, the number of users; ``objective``: "mean" or "worst" of their
    efforts ∫τ² [N²·s]; ``options``: TuningOptions (mesh, horizon, settling
    neighbourhood, |τ| bound; default their defaults)."""

    def __init__(self, scenarios: int, objective: str = "mean", options: TuningOptions | None = None):
        if objective not in OBJECTIVES:
            raise ConfigError(f"--objective {objective!r} is not allowed; expected mean or worst")
        start = time.perf_counter()
        S = self.S = scenarios
        self.objective = objective
        self.options = o = options or TuningOptions()
        # one scenario as a function of its states, the shared K and its body
        p, K = ca.SX.sym("p", len(PARAM_NAMES)), ca.SX.sym("K", 3)
        model = phase2()

        def law(x):
            return -ca.dot(K, ca.vertcat(x[0], x[1], x[3]))

        col = hermite_simpson(lambda x, u: model(x, law(x), p, ca.DM.zeros(2)), 4, 1, o.nodes,
                              ca.SX(o.horizon))
        samples = col.samples()
        settled = [x for x, _, t in samples if t * o.horizon >= o.settle_time - 1e-12]
        Xs = ca.vertcat(*col.X)
        parts = {"defects": ca.vertcat(*col.defects), "phi": ca.vertcat(*(x[0] for x, _, _ in samples)),
                 "settled": ca.vertcat(*(ca.vertcat(x[0], x[1], x[3]) for x in settled)),
                 "tau": ca.vertcat(*(law(x) for x, _, _ in samples))}
        J = col.integral(lambda x, u: law(x) ** 2, o.horizon)
        one = ca.Function("scenario", [Xs, K, p], [J, *parts.values()])
        self._one, self._nx = one, Xs.numel()
        self._n = {k: v.numel() for k, v in parts.items()}
        self._peak = ca.Function("peak", [Xs, K, p], [ca.mmax(ca.fabs(parts["tau"]))])

        # S copies as one mapped call (MX): the build stays seconds for S in the tens
        Xall = ca.MX.sym("X", self._nx, S)
        P = ca.MX.sym("P", len(PARAM_NAMES), S)
        Kd = ca.MX.sym("Kd", 3)
        Jrow, *gs = one.map(S)(Xall, ca.repmat(Kd, 1, S), P)
        Js = Jrow.T
        keep = gs if o.torque_max is not None else gs[:3]
        g = [ca.vec(ca.vertcat(*keep))]  # scenario by scenario: its defects, φ, settled, τ
        w = [ca.vec(Xall), Kd]
        if objective == "worst":
            t = ca.MX.sym("t")
            w.append(t)
            f = t
            g.append(t - Js)  # epigraph: t ≥ J_s
        else:
            f = ca.sum1(Js) / S
        self._w = ca.vertcat(*w)
        self._efforts = ca.Function("efforts", [self._w, ca.vec(P)], [Js])
        nlp = {"x": self._w, "f": f, "g": ca.vertcat(*g), "p": ca.vec(P)}
        keep = list(parts.values()) if o.torque_max is not None else list(parts.values())[:3]
        self._nlp, derivatives = nlp, self._derivatives(Xs, K, p, J, ca.vertcat(*keep), nlp)
        self._solver = ipopt_solver("robust_tuning", nlp, ipopt_options(o.tol, o.max_iter, exact_bounds=False), **derivatives)
        self.single = GainTuningProblem(o)  # each user's own optimum, same mesh and constraints
        self.build_time_s = time.perf_counter() - start

    def _bounds(self, phi0s):
        o, inf = self.options, np.inf
        nX = self._nx * self.S
        extra = 1 if self.objective == "worst" else 0
        lbx, ubx = np.full(nX + 3 + extra, -inf), np.full(nX + 3 + extra, inf)
        lbg, ubg = [], []
        tol3 = np.tile([o.phi_tol, o.dphi_tol, o.dtheta_tol], self._n["settled"] // 3)
        tmax = o.torque_max or inf
        for s, phi0 in enumerate(phi0s):
            lbx[s * self._nx: s * self._nx + 4] = ubx[s * self._nx: s * self._nx + 4] = [phi0, 0, 0, 0]
            lbg += [np.zeros(self._n["defects"]), np.full(self._n["phi"], -inf), -tol3]
            ubg += [np.zeros(self._n["defects"]), np.full(self._n["phi"], phi0), tol3]
            if o.torque_max is not None:
                lbg.append(np.full(self._n["tau"], -tmax))
                ubg.append(np.full(self._n["tau"], tmax))
        if self.objective == "worst":
            lbg.append(np.zeros(self.S))
            ubg.append(np.full(self.S, inf))
        return lbx, ubx, np.concatenate(lbg), np.concatenate(ubg)

    def _derivatives(self, V, K, p, J, G, nlp) -> dict:
        """IPOPT's gradient, constraint Jacobian and Lagrangian Hessian, assembled from one scenario's
        (SX, sparse, in its states V and K) mapped S times: block-diagonal in the scenarios, with K's
        columns stacked (and K's Hessian block summed). CasADi's own derivatives of the mapped MX
        graph colour the whole NLP at once: generating them took most of the build, and the worst
        objective's rows t ≥ J_s, which touch all of a scenario's states, took 400+ directions
        (S = 27: build 2.9 → 0.7 s; solve, mean 2.3 → 1.6 s, worst 11.9 → 1.7 s; same iterations)."""
        S, worst = self.S, self.objective == "worst"
        z = ca.vertcat(V, K)
        nv, ng, nz = V.numel(), G.numel(), V.numel() + 3
        # the worst objective's Jacobian has J_s's gradient in its rows; the mean's gradient alone
        dJdz = ca.jacobian(J, z)
        jac = ca.Function("scenario_jac", [V, K, p], [ca.jacobian(G, z), *([dJdz] if worst else [])]).map(S)
        grad_one = ca.Function("scenario_grad", [V, K, p], [dJdz]).map(S)
        lam, c = ca.SX.sym("lam", ng), ca.SX.sym("c")
        hess = ca.Function("scenario_hess", [V, K, p, lam, c],
                           [ca.hessian(c * J + ca.dot(lam, G), z)[0]]).map(S)
        x, P = ca.MX.sym("x", nlp["x"].numel()), ca.MX.sym("p", nlp["p"].numel())
        args = [ca.reshape(x[:nv * S], nv, S), ca.repmat(x[nv * S: nv * S + 3], 1, S),
                ca.reshape(P, nlp["p"].numel() // S, S)]
        cuts = list(range(0, nz * S + 1, nz))
        dG, *dJ = jac.call(args)
        dJ = dJ[0] if worst else grad_one(*args)
        rows = [[ca.diagcat(*(b[:, :nv] for b in ca.horzsplit(dG, cuts))),
                 ca.vertcat(*(b[:, nv:] for b in ca.horzsplit(dG, cuts)))]]
        if worst:  # the epigraph rows t − J_s ≥ 0, and t's column
            rows[0].append(ca.MX(ng * S, 1))
            rows.append([-ca.diagcat(*(b[:, :nv] for b in ca.horzsplit(dJ, cuts))),
                         -ca.vertcat(*(b[:, nv:] for b in ca.horzsplit(dJ, cuts))), ca.MX.ones(S, 1)])
        grads = ca.reshape(dJ, nz, S)  # column s: J_s's gradient in (V_s, K)
        grad = (ca.vertcat(ca.MX(nv * S + 3, 1), 1) if worst
                else ca.vertcat(ca.vec(grads[:nv, :]), ca.sum2(grads[nv:, :])) / S)
        f = ca.Function("f", [nlp["x"], nlp["p"]], [nlp["f"]])(x, P)
        g = ca.Function("g", [nlp["x"], nlp["p"]], [nlp["g"]])(x, P)
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", nlp["g"].numel())
        # scenario s's Lagrangian: c_s·J_s + λ_sᵀ·G_s, c_s = λ_f / S (mean) or −(t − J_s's multiplier)
        cs = -lam_g[ng * S:].T if worst else ca.repmat(lam_f / S, 1, S)
        H = ca.horzsplit(hess(*args, ca.reshape(lam_g[:ng * S], ng, S), cs), cuts)
        VK = ca.vertcat(*(b[:nv, nv:] for b in H))
        full = ca.blockcat([[ca.diagcat(*(b[:nv, :nv] for b in H)), VK], [VK.T, sum(b[nv:, nv:] for b in H)]])
        if worst:
            full = ca.diagcat(full, ca.MX(1, 1))
        return {"grad_f": ca.Function("nlp_grad_f", [x, P], [f, ca.densify(grad)]),
                "jac_g": ca.Function("nlp_jac_g", [x, P], [g, ca.blockcat(rows)]),
                "hess_lag": ca.Function("nlp_hess_l", [x, P, lam_f, lam_g], [ca.triu(full)])}

    def _settled(self, body, states) -> bool:
        """Does a simulated closed loop meet the NLP's constraints (at the mesh nodes)?"""
        o = self.options
        t = np.linspace(0.0, o.horizon, o.nodes + 1)
        late = t >= o.settle_time - 1e-12
        ok = np.all(states[:, 0] <= body.phi0 + 1e-6)
        tols = np.array([o.phi_tol, o.dphi_tol, o.dtheta_tol])
        return bool(ok and np.all(np.abs(states[late][:, [0, 1, 3]]) <= tols * (1 + 1e-3)))

    def solve(self, params: list[WheelieParams], K0=None, own: bool = True):
        """Robust K for the S users ``params`` from the gains ``K0`` (default: the
        paper's K); with ``own`` also each user's own tuned K (regret). Returns (the
        scenarios' frame of SCENARIO_COLUMNS, K, IPOPT's ``IpoptOutcome``)."""
        if len(params) != self.S:
            raise ConfigError(f"{len(params)} users given to a problem built for S = {self.S}")
        bodies = [compose(q) for q in params]
        K0 = np.asarray(PAPER_K if K0 is None else K0, float)
        P = np.array([b.to_vector() for b in bodies]).T.ravel(order="F")
        paper_states = [self.single._states(b, PAPER_K) for b in bodies]
        start_states = paper_states if np.allclose(K0, PAPER_K) else [self.single._states(b, K0) for b in bodies]
        x0 = [np.concatenate([st.ravel() for st in start_states]), K0]
        J_paper = np.array([self.single.closed_loop_cost(b, PAPER_K) for b in bodies])
        if self.objective == "worst":  # t = the largest J_s of the start
            x0.append([float(np.asarray(self._efforts(np.concatenate([x0[0], K0, [0.0]]), P)).max())])
        lbx, ubx, lbg, ubg = self._bounds([b.phi0 for b in bodies])
        run = call_ipopt(self._solver, np.concatenate([np.ravel(v) for v in x0]), lbx, ubx, lbg, ubg, P)
        w = run.w
        K = w[self._nx * self.S: self._nx * self.S + 3]
        Js = np.asarray(self._efforts(w, P)).ravel()
        peaks = [float(self._peak(w[s * self._nx:(s + 1) * self._nx], K, bodies[s].to_vector()))
                 for s in range(self.S)]
        if own:
            results = [self.single.solve(b, K0=K, J_open=float("nan")) for b in bodies]
            J_own = np.array([r.J for r in results])
            own_ok = [r.success for r in results]
        else:
            J_own, own_ok = np.full(self.S, np.nan), [False] * self.S
        regret = (Js - J_own) / J_own * 100.0
        frame = pd.DataFrame(dict(J_robust=Js, J_own=J_own, J_paper=J_paper, regret_pct=regret,
                             paper_vs_robust_pct=(J_paper - Js) / Js * 100.0, peak_torque_robust=peaks,
                             paper_settled=[self._settled(b, st) for b, st in zip(bodies, paper_states)],
                             own_success=own_ok))
        return frame, K.copy(), run


def robust_tune(box: dict, scenarios: int = 27, objective: str = "mean",
                options: TuningOptions | None = None, base: WheelieParams | None = None,
                K0=None, seed: int = 0, own: bool = True) -> RobustTuningResult:
    """One K over ``scenarios`` users of ``box`` ({dotted name: (low, high)} in the
    parameter's unit, e.g. {"user.mass": (60, 90)} [kg], around ``base``, default the
    nominal preset): the closed loop's mean or worst ∫τ² [N²·s] (``objective``)
    minimised from ``K0`` (default: the paper's K, §3.2), the users a grid when
    ``scenarios`` = n^d, else a Latin hypercube drawn with ``seed``; ``own`` also tunes
    each user's own K for the regret; ``options``: TuningOptions (mesh, horizon [s],
    settling neighbourhood, |τ| bound [N·m]; default their defaults). Returns a
    RobustTuningResult."""
    from wheeliekit.params import preset

    base = base or preset()
    check_user_box(box, base)
    points = scenario_points(box, scenarios, seed)
    params = scenario_params(base, points)
    problem = RobustTuningProblem(scenarios, objective, options)
    frame, K, run = problem.solve(params, K0, own)
    frame = pd.concat([points.reset_index(drop=True), frame.reset_index(drop=True)], axis=1)
    Js, Jp = frame["J_robust"].to_numpy(), frame["J_paper"].to_numpy()
    return RobustTuningResult(
        K=K, objective=objective, J_mean=float(Js.mean()), J_worst=float(Js.max()),
        J_mean_paper=float(Jp.mean()), J_worst_paper=float(Jp.max()),
        regret_max=float(np.nanmax(frame["regret_pct"])) if own else float("nan"),
        regret_mean=float(np.nanmean(frame["regret_pct"])) if own else float("nan"),
        paper_settled=int(frame["paper_settled"].sum()), scenarios=frame,
        status=run.status, success=run.success, message=run.message, method="hermite-simpson",
        nodes=problem.options.nodes, solve_time_s=run.elapsed_s, iterations=run.iterations, trajectory=None,
        build_time_s=problem.build_time_s, box={k: tuple(map(float, v)) for k, v in box.items()},
        options={**problem.options.model_dump(), "seed": seed})
