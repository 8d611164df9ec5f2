"""Gains tuned by optimal control (seed 000 paper §3.2): K minimising ∫τ² of the closed-loop rise.

The closed loop τ = −K·(φ, φ̇, θ̇) is transcribed by Hermite–Simpson collocation on [0, horizon]
from φ0 at rest; the decision variables are K and the collocated states. The paper's "restrictions
on the states' settling time" become: from ``settle_time`` on, |φ|, |φ̇| and |θ̇| stay inside a
small neighbourhood of the upright equilibrium. φ ≤ φ0 throughout (the chair must lift at once).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np
import pandas as pd
from pydantic import BaseModel, ConfigDict, Field, model_validator

from wheeliekit.control.state_feedback import StateFeedback
from wheeliekit.control.wheelie import PAPER_K, wheelie_lqr
from wheeliekit.models import PARAM_NAMES, WheelieBody
from wheeliekit.models.wheelie import phase2
from wheeliekit.ocp.core import OcpResult, call_ipopt, ipopt_options, ipopt_solver
from wheeliekit.ocp.liftoff import LiftoffProblem
from wheeliekit.ocp.staged import StagedNLP
from wheeliekit.ocp.transcription import hermite_simpson
from wheeliekit.sim.codegen import native_kernels


class TuningOptions(BaseModel):
    """Mesh, horizon and settling neighbourhood of the gain-tuning problem (SI units)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    nodes: int = Field(100, ge=10, le=2000, description="mesh intervals N")
    horizon: float = Field(5.0, gt=0.0, le=60.0, description="cost horizon [s] (the rise)")
    settle_time: float = Field(4.0, gt=0.0, le=60.0, description="states settled from here [s]")
    phi_tol: float = Field(0.01, gt=0.0, description="|φ| neighbourhood [rad]")
    dphi_tol: float = Field(0.02, gt=0.0, description="|φ̇| neighbourhood [rad/s]")
    dtheta_tol: float = Field(0.1, gt=0.0, description="|θ̇| neighbourhood [rad/s]")
    torque_max: float | None = Field(None, gt=0.0, description="|τ| bound [N·m]")
    tol: float = Field(1e-8, gt=0.0, le=1e-2, description="IPOPT tolerance")
    max_iter: int = Field(3000, ge=1, description="IPOPT iteration limit")

    @model_validator(mode="after")
    def _settle_in_horizon(self):
        if self.settle_time > self.horizon:
            raise ValueError(f"settle_time = {self.settle_time} must not exceed horizon = {self.horizon}")
        return self


TRAJECTORY_COLUMNS = {
    "t": "time from lift-off [s]",
    "phi": "frame angle φ [rad] (closed loop with the tuned K, collocated)",
    "dphi": "φ̇ [rad/s]",
    "theta": "wheel angle θ [rad]",
    "dtheta": "θ̇ [rad/s]",
    "tau": "motor torque τ = −K·(φ, φ̇, θ̇) [N·m]",
}


@dataclass(frozen=True, kw_only=True)
class TuningResult(OcpResult):
    """Tuned gains and the efforts they are judged by (N²·s), with OcpResult's status, message and
    the collocated closed-loop trajectory (TRAJECTORY_COLUMNS); a failed solve keeps IPOPT's last
    iterate (``to_dict`` gives K and J only under ``last_iterate``)."""

    SOLUTION_FIELDS: ClassVar[tuple[str, ...]] = ("K", "J", "J_ratio")

    K: np.ndarray
    """The tuned gains (K_φ [N·m/rad], K_φ̇ [N·m·s/rad], K_θ̇ [N·m·s/rad])."""
    J: float
    """Closed-loop ∫τ² over the horizon with the tuned K (collocated) [N²·s]."""
    J_open: float
    """Open-loop minimum effort for the same body (paper eq 6) [N²·s]."""
    J_paper: float
    """Closed-loop effort of the paper's K on the same mesh [N²·s]."""

    @property
    def J_ratio(self) -> float:
        """J / J_open: the tuned loop's effort relative to the open-loop optimum (≥ 1)."""
        return self.J / self.J_open

    def controller(self, torque_max: float | None = None) -> StateFeedback:
        """The tuned gains as a state-feedback law, saturated at ``torque_max`` [N·m] if given."""
        return StateFeedback(self.K.copy(), torque_max=torque_max, name="tuned",
                             meta={"J": self.J, "source": "wheeliekit tune"})

    def to_dict(self) -> dict:
        """The gains, efforts and the solver's report, JSON-safe."""
        out = self.solution_dict(("K", "J", "J_open", "J_paper", "J_ratio"))
        (out if self.success else out["last_iterate"])["K"] = [float(k) for k in self.K]
        return {**out, "options": self.options}


class GainTuningProblem:
    """The transcribed closed-loop NLP for ``options`` (TuningOptions; default its
    defaults); solve it for any body."""

    def __init__(self, options: TuningOptions | None = None):
        self.options = o = options or TuningOptions()
        p, K = ca.SX.sym("p", len(PARAM_NAMES)), ca.SX.sym("K", 3)
        model = phase2()

        def law(x):
            return -ca.dot(K, ca.vertcat(x[0], x[1], x[3]))

        def f(x, u):  # u is unused: the closed loop fixes τ
            return model(x, law(x), p, ca.DM.zeros(2))

        dummy = ca.SX.sym("unused")
        col = hermite_simpson(lambda x, u: f(x, dummy), 4, 1, o.nodes, ca.SX(o.horizon))
        samples = col.samples()
        J = col.integral(lambda x, u: law(x) ** 2, o.horizon)
        taus = [law(x) for x, _, _ in samples]
        settled = [x for x, _, t in samples if t * o.horizon >= o.settle_time - 1e-12]
        w = ca.vertcat(*col.X, K)
        staged = StagedNLP(w, p)  # g: defects, φ at every sample, the settled states, τ (bounded)
        staged.add_rows(col.defects)
        staged.add_rows([x[0] for x, _, _ in samples])
        staged.add_rows([ca.vertcat(x[0], x[1], x[3]) for x in settled])
        if o.torque_max is not None:
            staged.add_rows(taus)
        staged.add_cost(col.integral_terms(lambda x, u: law(x) ** 2, o.horizon))
        self._n = {"defects": 4 * o.nodes, "phi": len(samples), "settled": 3 * len(settled),
                   "tau": len(samples) if o.torque_max is not None else 0}
        nlp, derivatives = staged.build(compile_as="gain_tuning" if native_kernels() else None)
        self._solver = ipopt_solver("gain_tuning", nlp, ipopt_options(o.tol, o.max_iter, exact_bounds=False),
                                    **derivatives)
        self._cost = ca.Function("closed_loop_cost", [w, p], [J])
        self._grid = np.linspace(0.0, o.horizon, o.nodes + 1)
        self._integrator = None  # the closed loop's CVODES integrator, built on first use

    def closed_loop_cost(self, body: WheelieBody, K) -> float:
        """Collocated ∫τ² [N²·s] of the closed loop of ``body`` with the gains ``K``
        (K_φ [N·m/rad], K_φ̇ [N·m·s/rad], K_θ̇ [N·m·s/rad]; states from an accurate
        simulation)."""
        return float(self._cost(np.append(self._states(body, K).ravel(), K), body.to_vector()))

    def _states(self, body, K):
        """The closed loop τ = −K·(φ, φ̇, θ̇) from (φ0, 0, 0, 0) at the mesh nodes ((N + 1) × 4), by
        CVODES at rtol 1e-10, atol 1e-12 (the tolerances of sim.trajectory's DOP853)."""
        if self._integrator is None:
            x, K_sym, p = ca.SX.sym("x", 4), ca.SX.sym("K", 3), ca.SX.sym("p", len(PARAM_NAMES))
            tau = -ca.dot(K_sym, ca.vertcat(x[0], x[1], x[3]))
            dae = {"x": x, "p": ca.vertcat(K_sym, p), "ode": phase2()(x, tau, p, ca.DM.zeros(2))}
            self._integrator = ca.integrator("closed_loop", "cvodes", dae, 0.0, self._grid[1:],
                                             {"abstol": 1e-12, "reltol": 1e-10})
        x0 = np.array([body.phi0, 0.0, 0.0, 0.0])
        later = self._integrator(x0=x0, p=np.concatenate([np.asarray(K, float), body.to_vector()]))["xf"]
        return np.vstack([x0, np.asarray(later).T])

    def solve(self, body: WheelieBody, K0=None, J_open: float | None = None) -> TuningResult:
        """Tune K for ``body`` from ``K0`` (default: the body's LQR gains); ``J_open`` [N²·s] is the
        open-loop optimum to compare with (solved when not given). Never raises: a failed solve
        comes back as a TuningResult with IPOPT's status and its last iterate."""
        o, inf = self.options, np.inf
        K0 = wheelie_lqr(body).K if K0 is None else np.asarray(K0, float)
        x0 = np.append(self._states(body, K0).ravel(), K0)
        nX = 4 * (o.nodes + 1)
        lbx, ubx = np.full(nX + 3, -inf), np.full(nX + 3, inf)
        lbx[:4] = ubx[:4] = [body.phi0, 0.0, 0.0, 0.0]
        tol3 = np.tile([o.phi_tol, o.dphi_tol, o.dtheta_tol], self._n["settled"] // 3)
        tmax = o.torque_max or inf
        lbg = np.concatenate([np.zeros(self._n["defects"]), np.full(self._n["phi"], -inf), -tol3,
                              np.full(self._n["tau"], -tmax)])
        ubg = np.concatenate([np.zeros(self._n["defects"]), np.full(self._n["phi"], body.phi0), tol3,
                              np.full(self._n["tau"], tmax)])
        run = call_ipopt(self._solver, x0, lbx, ubx, lbg, ubg, body.to_vector())
        K = run.w[-3:].copy()
        states = run.w[:nX].reshape(-1, 4)
        if J_open is None:
            J_open = LiftoffProblem().solve(body).J
        trajectory = pd.DataFrame({"t": self._grid, "phi": states[:, 0], "dphi": states[:, 1],
                                   "theta": states[:, 2], "dtheta": states[:, 3],
                                   "tau": -states[:, [0, 1, 3]] @ K})
        return TuningResult(K=K, J=float(self._cost(run.w, body.to_vector())), J_open=J_open,
                            J_paper=self.closed_loop_cost(body, PAPER_K), status=run.status,
                            success=run.success, message=run.message, method="hermite-simpson",
                            nodes=o.nodes, solve_time_s=run.elapsed_s, iterations=run.iterations,
                            options=o.model_dump(), trajectory=trajectory)


def tune_gains(body: WheelieBody, options: TuningOptions | None = None, K0=None) -> TuningResult:
    """Tune K for ``body`` (paper §3.2): builds the problem for ``options``
    (TuningOptions; default its defaults), then solves it once from the gains ``K0``
    (default: the body's LQR gains). Returns a TuningResult."""
    return GainTuningProblem(options).solve(body, K0)
