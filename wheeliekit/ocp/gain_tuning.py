"""Gains tuned by optimal control (seed 000 paper §3.2): K minimising ∫τ² of the closed-loop rise.

The closed loop τ = −K·(φ, φ̇, θ̇) is transcribed by Hermite–Simpson collocation on [0, horizon]
from φ0 at rest; the decision variables are K and the collocated states. The paper's "restrictions
on the states' settling time" become: from ``settle_time`` on, |φ|, |φ̇| and |θ̇| stay inside a
small neighbourhood of the upright equilibrium. φ ≤ φ0 throughout (the chair must lift at once).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from wheeliekit.control.state_feedback import StateFeedback
from wheeliekit.control.wheelie import PAPER_K, wheelie_lqr
from wheeliekit.models import PARAM_NAMES, WheelieBody
from wheeliekit.models.wheelie import phase2
from wheeliekit.ocp.core import ipopt_options, ipopt_solver, solver_message
from wheeliekit.ocp.liftoff import LiftoffProblem
from wheeliekit.ocp.transcription import hermite_simpson
from wheeliekit.sim.trajectory import simulate_phase2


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

    @model_validator(mode="after")
    def _settle_in_horizon(self):
        if self.settle_time > self.horizon:
            raise ValueError(f"settle_time = {self.settle_time} must not exceed horizon = {self.horizon}")
        return self


@dataclass(frozen=True)
class TuningResult:
    """Tuned gains and the efforts they are judged by (N²·s)."""

    K: np.ndarray
    J: float  # closed-loop ∫τ² over the horizon with the tuned K (collocated)
    J_open: float  # open-loop minimum effort (issue "Foundation") for the same body
    J_paper: float  # closed-loop effort of the paper's K on the same mesh
    status: str
    success: bool
    message: str
    solve_time_s: float
    options: dict

    def controller(self, torque_max: float | None = None) -> StateFeedback:
        return StateFeedback(self.K.copy(), torque_max=torque_max, name="tuned",
                             meta={"J": self.J, "source": "wheeliekit tune"})

    def to_dict(self) -> dict:
        return {"K": [float(k) for k in self.K], "J": self.J, "J_open": self.J_open,
                "J_paper": self.J_paper, "J_ratio": self.J / self.J_open, "status": self.status,
                "success": self.success, "message": self.message,
                "solve_time_s": self.solve_time_s, "options": self.options}


class GainTuningProblem:
    """The transcribed closed-loop NLP; solve it for any body."""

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
        g = [*col.defects, *(x[0] for x, _, _ in samples),
             *(ca.vertcat(x[0], x[1], x[3]) for x in settled)]
        if o.torque_max is not None:
            g += taus
        w = ca.vertcat(*col.X, K)
        self._n = {"defects": 4 * o.nodes, "phi": len(samples), "settled": 3 * len(settled),
                   "tau": len(samples) if o.torque_max is not None else 0}
        nlp = {"x": w, "f": J, "g": ca.vertcat(*g), "p": p}
        self._solver = ipopt_solver("gain_tuning", nlp, ipopt_options(o.tol, exact_bounds=False))
        self._cost = ca.Function("closed_loop_cost", [w, p], [J])
        self._grid = np.linspace(0.0, o.horizon, o.nodes + 1)

    def closed_loop_cost(self, body: WheelieBody, K) -> float:
        """Collocated ∫τ² of the closed loop with gains K (states from an accurate simulation)."""
        return float(self._cost(np.append(self._states(body, K).ravel(), K), body.to_vector()))

    def _states(self, body, K):
        law = StateFeedback(np.asarray(K, float))
        traj = simulate_phase2(body, [body.phi0, 0, 0, 0], self.options.horizon,
                               torque=lambda t, x: law(t, x), samples=self.options.nodes + 1)
        return traj.frame[["phi", "dphi", "theta", "dtheta"]].to_numpy()

    def solve(self, body: WheelieBody, K0=None, J_open: float | None = None) -> TuningResult:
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
        start = time.perf_counter()
        sol = self._solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=body.to_vector())
        elapsed = time.perf_counter() - start
        stats = self._solver.stats()
        K = np.asarray(sol["x"]).ravel()[-3:]
        if J_open is None:
            J_open = LiftoffProblem().solve(body).J
        return TuningResult(K=K, J=float(sol["f"]), J_open=J_open,
                            J_paper=self.closed_loop_cost(body, PAPER_K), status=stats["return_status"],
                            success=bool(stats["success"]), message=solver_message(stats["return_status"]),
                            solve_time_s=elapsed, options=o.model_dump())


def tune_gains(body: WheelieBody, options: TuningOptions | None = None, K0=None) -> TuningResult:
    """Tune K for a body (builds the problem, then solves it once)."""
    return GainTuningProblem(options).solve(body, K0)
