"""One open-loop torque pattern for many users: the lift-off of ``ocp.liftoff`` over S
scenarios at once.

The pattern τ(t) on [0, T] (T = ``horizon``, fixed; Hermite–Simpson controls at nodes and
midpoints) is shared; each user s has its own body (NLP parameters), its own states from its own
φ0 at rest, φ_s ≤ φ0_s at every node and midpoint (lifts at once, never touches down) and at T its
own settling neighbourhood |φ_s| ≤ ``phi_tol`` [rad], |φ̇_s| ≤ ``dphi_tol`` [rad/s],
|θ̇_s| ≤ ``dtheta_tol`` [rad/s] (one pattern cannot bring every user exactly to rest upright). Every
user sees the same ∫τ² [N²·s], so the mean and the worst effort coincide; the price of robustness
is the regret against each user's own optimal pattern with the same fixed T (``LiftoffProblem``,
exact terminal state), in %.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np
import pandas as pd

from wheeliekit.models import PARAM_NAMES, compose
from wheeliekit.models.wheelie import phase2
from wheeliekit.ocp.core import OcpResult, call_ipopt, ipopt_options, ipopt_solver
from wheeliekit.ocp.liftoff import LiftoffOptions, LiftoffProblem
from wheeliekit.ocp.robust_tuning import check_user_box, scenario_params, scenario_points
from wheeliekit.ocp.transcription import hermite_simpson
from wheeliekit.params import WheelieParams

SCENARIO_COLUMNS = {
    "J_own": "this user's own optimal pattern, same T [N²·s]",
    "regret_pct": "(J_robust − J_own) / J_own [%]",
    "own_success": "IPOPT solved this user's own lift-off",
    "final_phi": "φ(T) under the robust pattern (collocated) [rad]",
    "final_dtheta": "θ̇(T) under the robust pattern (collocated) [rad/s]",
}


@dataclass(frozen=True, kw_only=True)
class RobustLiftoffResult(OcpResult):
    """One torque pattern for S users, with OcpResult's status and message; J is every user's ∫τ²
    [N²·s]. The trajectory is the pattern (t [s], tau [N·m]); ``to_frame`` gives the scenarios (the
    box point and SCENARIO_COLUMNS). A failed solve keeps IPOPT's last iterate (``to_dict`` gives J
    and the regrets only under ``last_iterate``)."""

    SOLUTION_FIELDS: ClassVar[tuple[str, ...]] = ("J", "J_mean", "J_worst", "peak_torque", "regret_max",
                                                  "regret_mean")
    FRAME: ClassVar[str] = "scenarios"

    J: float
    """Every user's effort ∫τ² of the shared pattern [N²·s]."""
    peak_torque: float
    """Largest |τ| of the pattern [N·m]."""
    regret_max: float
    """Largest regret over the users, (J − J_own) / J_own [%]."""
    regret_mean: float
    """Mean regret over the users [%]."""
    scenarios: pd.DataFrame
    """One row per user: the box point and SCENARIO_COLUMNS."""

    @property
    def J_mean(self) -> float:
        """The mean of the users' efforts [N²·s]: every user's is J (one pattern, one effort)."""
        return self.J

    @property
    def J_worst(self) -> float:
        """The largest of the users' efforts [N²·s]: J."""
        return self.J

    @property
    def pattern(self) -> pd.DataFrame:
        """The shared torque pattern: t [s], tau [N·m]."""
        return self.trajectory

    def to_dict(self) -> dict:
        """J, the peak torque and regrets, the scenarios and the solver's report, JSON-safe."""
        out = self.solution_dict(("J", "J_mean", "J_worst", "peak_torque", "regret_max", "regret_mean"))
        return {**out, "S": len(self.scenarios), "options": self.options,
                "scenarios": self.scenarios.to_dict(orient="records"), "columns": SCENARIO_COLUMNS}


def robust_liftoff(box: dict, scenarios: int = 8, nodes: int = 100, horizon: float = 5.0,
                   torque_max: float | None = None, phi_tol: float = 0.01, dphi_tol: float = 0.02,
                   dtheta_tol: float = 0.1, base: WheelieParams | None = None, seed: int = 0,
                   tol: float = 1e-8) -> RobustLiftoffResult:
    """One open-loop pattern over ``scenarios`` users of ``box`` (module docstring).

    ``box``: {dotted name: (low, high)} in the parameter's unit, around ``base``
    (default the nominal preset); the users a grid when ``scenarios`` = n^d, else a
    Latin hypercube drawn with ``seed``. ``nodes``: Hermite–Simpson intervals N [-] on
    the fixed ``horizon`` T [s]; ``torque_max``: |τ| bound [N·m] (None: unbounded);
    ``phi_tol`` [rad], ``dphi_tol`` [rad/s] and ``dtheta_tol`` [rad/s]: each user's
    settling neighbourhood at T; ``tol``: the robust NLP's IPOPT tolerance [-].
    Returns a RobustLiftoffResult (J [N²·s], regrets [%])."""
    from wheeliekit.params import preset

    base = base or preset()
    check_user_box(box, base)
    points = scenario_points(box, scenarios, seed)
    bodies = [compose(q) for q in scenario_params(base, points)]
    S, N, inf = scenarios, nodes, np.inf
    p, model = ca.SX.sym("p", len(PARAM_NAMES)), phase2()
    col = hermite_simpson(lambda x, u: model(x, u, p, ca.DM.zeros(2)), 4, 1, N, ca.SX(horizon))
    Xs, Us = ca.vertcat(*col.X), ca.vertcat(*col.U)
    mids = [x[0] for x, _, t in col.samples() if round(t * N * 2) % 2 == 1]  # φ at interval midpoints
    one = ca.Function("scenario", [Xs, Us, p], [ca.vertcat(*col.defects), ca.vertcat(*mids)])
    J_fn = ca.Function("J", [Us], [col.integral(lambda x, u: u[0] ** 2, horizon)])
    nx = Xs.numel()
    X, P, U = ca.MX.sym("X", nx, S), ca.MX.sym("P", len(PARAM_NAMES), S), ca.MX.sym("U", Us.numel())
    defects, phis = one.map(S)(X, ca.repmat(U, 1, S), P)
    g = ca.vec(ca.vertcat(defects, phis))
    w = ca.vertcat(ca.vec(X), U)
    solver = ipopt_solver("robust_liftoff", {"x": w, "f": J_fn(U), "g": g, "p": ca.vec(P)},
                          ipopt_options(tol, exact_bounds=False))
    own_problem = LiftoffProblem(LiftoffOptions(nodes=N, tf_max=horizon, free_tf=False, torque_max=torque_max))
    own = [own_problem.solve(b) for b in bodies]
    lbx, ubx = np.full(w.numel(), -inf), np.full(w.numel(), inf)
    lbg, ubg = [], []
    tmax = torque_max or inf
    lbx[nx * S:], ubx[nx * S:] = -tmax, tmax
    x0 = np.zeros(w.numel())
    for s, b in enumerate(bodies):
        k = s * nx
        ubx[k:k + nx:4] = b.phi0
        lbx[k:k + 4] = ubx[k:k + 4] = [b.phi0, 0, 0, 0]
        end = k + nx - 4
        lbx[end:end + 4] = [-phi_tol, -dphi_tol, -inf, -dtheta_tol]
        ubx[end:end + 4] = [phi_tol, dphi_tol, inf, dtheta_tol]
        lbg += [np.zeros(4 * N), np.full(N, -inf)]
        ubg += [np.zeros(4 * N), np.full(N, b.phi0)]
        traj = own[s].trajectory  # warm start: each user's own optimal states
        x0[k:k + nx] = np.column_stack([np.interp(col.x_time * horizon, traj["t"], traj[c])
                                        for c in ("phi", "dphi", "theta", "dtheta")]).ravel()
    x0[nx * S:] = np.mean([np.interp(col.u_time * horizon, r.trajectory["t"], r.trajectory["tau"])
                           for r in own], axis=0)
    P_val = np.array([b.to_vector() for b in bodies]).T.ravel(order="F")
    run = call_ipopt(solver, x0, lbx, ubx, np.concatenate(lbg), np.concatenate(ubg), P_val)
    wv = run.w
    tau, J = wv[nx * S:], float(J_fn(wv[nx * S:]))
    J_own = np.array([r.J for r in own])
    ends = np.array([wv[s * nx + nx - 4: s * nx + nx] for s in range(S)])
    frame = pd.concat([points.reset_index(drop=True), pd.DataFrame({
        "J_own": J_own, "regret_pct": (J - J_own) / J_own * 100.0, "own_success": [r.success for r in own],
        "final_phi": ends[:, 0], "final_dtheta": ends[:, 3]})], axis=1)
    return RobustLiftoffResult(
        J=J, peak_torque=float(np.max(np.abs(tau))), regret_max=float(frame["regret_pct"].max()),
        regret_mean=float(frame["regret_pct"].mean()),
        trajectory=pd.DataFrame({"t": col.u_time * horizon, "tau": tau}), scenarios=frame,
        status=run.status, success=run.success, message=run.message, method="hermite-simpson", nodes=N,
        solve_time_s=run.elapsed_s, iterations=run.iterations, options={"nodes": N, "horizon": horizon, "torque_max": torque_max,
                                       "phi_tol": phi_tol, "dphi_tol": dphi_tol, "dtheta_tol": dtheta_tol,
                                       "seed": seed, "box": {k: list(v) for k, v in box.items()}})
