"""Minimum-effort lift-off of the front wheels (seed 000 paper §3.1, eq 6) by direct collocation.

min ∫τ² dt subject to the phase-2 dynamics (eqs 34/38), φ(0) = φ0, φ̇(0) = θ(0) = θ̇(0) = 0,
φ(tf) = φ̇(tf) = θ̇(tf) = 0 (θ free: the paper fixes no final wheel angle), tf ≤ tf_max, and φ ≤ φ0 (the front
wheels are never pushed into the ground). Options add a torque bound, a bound on |φ̈|, traction
(``friction``: |F_t| ≤ μ·N at the rear wheels at every sample, ``models.wheelie.rear_contact_forces``)
and warm start; the traction ratio |F_t|/N is reported either way (``peak_traction_ratio``).
On a slope α (``body.slope``) the final φ is the balance φ* of models.wheelie.slope_balance (φ
measured from the ground's normal) and the final torque the τ* that holds the chair still there, so
that the end is an equilibrium; on level ground the paper's problem is kept as it is — φ(tf) = 0
and τ(tf) free (it comes out at −0.03 N·m, an equilibrium to that).

A warm start from a converged result of the same problem restarts IPOPT from that result's primal
and dual solution (``warm_start_init_point``, a small barrier parameter): about 4–5 iterations
instead of 13 for a neighbouring user; if that fails, the solve falls back to a start from the
result's trajectory (interpolated, φ scaled to the new φ0) with the ordinary options.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import casadi as ca
import numpy as np
from pydantic import Field

from wheeliekit.models import PARAM_NAMES, WheelieBody, compose
from wheeliekit.models.wheelie import PHASE2_STATES, phase2, rear_contact_forces, slope_balance
from wheeliekit.ocp.core import (
    CollocationOptions,
    OcpResult,
    call_ipopt,
    decay_guess,
    ipopt_options,
    ipopt_solver,
    warm_restart_solver,
)
from wheeliekit.ocp.staged import StagedNLP
from wheeliekit.ocp.transcription import transcribe
from wheeliekit.params.validation import validated
from wheeliekit.params.wheelie import WheelieParams
from wheeliekit.sim.codegen import native_kernels

TRAJECTORY_COLUMNS = {
    "t": ("s", "time from lift-off"),
    "phi": ("rad", "upper-body angle from the vertical, forward > 0"),
    "dphi": ("rad/s", "upper-body angular velocity"),
    "theta": ("rad", "rear wheel angle, forward > 0"),
    "dtheta": ("rad/s", "rear wheel angular velocity"),
    "tau": ("N·m", "rear wheel torque (both motors together)"),
    "ddphi": ("rad/s²", "upper-body angular acceleration"),
    "traction": ("-", "F_t / N at the rear wheels: the ground's tangential over its normal force, + forward "
                      "(the friction coefficient the lift-off needs there)"),
}


class LiftoffOptions(CollocationOptions):
    """Transcription, mesh and bounds of the lift-off problem (SI units; CollocationOptions' fields)."""

    friction: float | None = Field(None, gt=0.0, le=2.0, description=(
        "ground friction coefficient μ: |F_t| ≤ μ·N at the rear wheels at every sample (None: not a "
        "constraint; the peak traction ratio is reported either way)"))


N_CONTROLS = 1  # the rear wheels' torque τ (both motors together)


SOLUTION_FIELDS = ("J", "peak_torque", "peak_torque_time", "t_final", "rise_time", "wheel_angle_final",
                   "peak_traction_ratio")


@dataclass(frozen=True, kw_only=True)
class LiftoffResult(OcpResult):
    """Outcome of one lift-off solve (and OcpResult's status, message, trajectory, …); a solver
    failure keeps IPOPT's status and message and its last iterate (``to_dict`` then gives
    SOLUTION_FIELDS as None and the raw values under ``last_iterate``)."""

    J: float
    """Minimum effort ∫τ² dt (paper eq 6) [N²·s]."""
    peak_torque: float
    """Largest |τ| [N·m]."""
    peak_torque_time: float
    """When |τ| is largest, from lift-off [s]."""
    t_final: float
    """Duration tf, lift-off to balance [s]."""
    phi0: float
    """Upper-body angle φ0 with four wheels down, the start [rad]."""
    rise_time: float
    """First time |φ| ≤ rise_fraction·φ0 [s]."""
    wheel_angle_final: float
    """Rear wheel angle θ(tf) [rad]."""
    params: dict
    """Phase-2 coefficients used, named as in eqs 34/38 (SI)."""
    peak_traction_ratio: float = float("nan")
    """Largest |F_t|/N at the rear wheels over the samples [-]: the friction coefficient the lift-off
    needs (``models.wheelie.rear_contact_forces``)."""
    start: str = "cold"
    """How IPOPT started: "cold" (the default guess), "guess" (the warm start's
    trajectory, ordinary options) or "warm" (the warm start's primal and dual solution);
    iterations and solve_time_s count every attempt (a failed warm attempt included)."""
    nlp_solution: dict | None = field(default=None, repr=False, compare=False)
    """The NLP's primal and dual solution {x, lam_x, lam_g} (arrays), for warm starts;
    not in ``to_dict``."""

    def to_dict(self) -> dict:
        """The result's numbers; a failed solve has None for each of SOLUTION_FIELDS and its raw
        values under ``last_iterate``."""
        out = self.solution_dict(("J", "peak_torque", "peak_torque_time", "t_final", "phi0", "rise_time",
                                  "wheel_angle_final", "peak_traction_ratio", "status", "success", "message", "method", "nodes",
                                  "solve_time_s", "iterations"), SOLUTION_FIELDS)
        return {**out, "params": self.params, "options": self.options}


def rise_time(t: np.ndarray, phi: np.ndarray, phi0: float, fraction: float = 0.05) -> float:
    """First time [s] |φ| falls to ``fraction``·|φ0| [-] (linear between samples) along
    the samples ``t`` [s], ``phi`` [rad] of a lift-off from ``phi0`` [rad]; NaN if it
    never does.

    The optimal pattern overshoots slightly behind the axle (φ < 0) to brake the wheels, so
    "stays below" would measure the braking, not the rise the paper describes (§5.2)."""
    limit = fraction * abs(phi0)
    inside = np.flatnonzero(np.abs(phi) <= limit)
    if inside.size == 0:
        return float("nan")
    k = inside[0]
    if k == 0:
        return 0.0
    a, b = abs(phi[k - 1]), abs(phi[k])
    return float(t[k - 1] + (a - limit) / (a - b) * (t[k] - t[k - 1]))



class LiftoffProblem:
    """The transcribed NLP for one set of options; solve it for any body, many times."""

    def __init__(self, options: LiftoffOptions | None = None):
        self.options = options or LiftoffOptions()
        o = self.options
        p = ca.SX.sym("p", len(PARAM_NAMES))
        f_model = phase2()
        tf = ca.SX.sym("tf") if o.free_tf else ca.SX(o.tf_max)

        def f(x, u):
            return f_model(x, u, p, ca.DM.zeros(2))

        col = transcribe(o.method, f, len(PHASE2_STATES), N_CONTROLS, o.nodes, tf, radau_degree=o.radau_degree)
        self._col = col
        samples = col.samples()
        w = col.variables()
        if o.free_tf:
            w = ca.vertcat(w, tf)
        # Constraints: defects, then φ at samples that are not state variables, then φ̈.
        node_ids = {id(x) for x in col.X}
        extra_phi = [x[0] for x, _, _ in samples if id(x) not in node_ids]
        ddphi = [f(x, u)[1] for x, u, _ in samples]
        contact = rear_contact_forces()
        traction = [ca.vertcat(*contact(x, u, p, ca.DM.zeros(2))) for x, u, _ in samples]
        traction = [c[0] / c[1] for c in traction]
        staged = StagedNLP(w, p)  # g: defects, φ at the samples that are not nodes, φ̈, F_t/N
        staged.add_rows(col.defects)
        self._n_defects = sum(d.numel() for d in col.defects)
        staged.add_rows(extra_phi)
        self._n_extra_phi = len(extra_phi)
        if o.phi_ddot_max is not None:
            staged.add_rows(ddphi)
        if o.friction is not None:
            staged.add_rows(traction)
        staged.add_cost(col.integral_terms(lambda x, u: u[0] ** 2, tf))
        J = col.integral(lambda x, u: u[0] ** 2, tf)
        nlp, derivatives = staged.build(compile_as="liftoff" if native_kernels() else None)
        ipopt = ipopt_options(o.tol, o.max_iter)  # bounds (tf, |τ|) hold exactly
        self._solver = ipopt_solver("liftoff", nlp, ipopt, **derivatives)
        self._nlp, self._ipopt, self._warm_solver = nlp, ipopt, None
        xs = ca.horzcat(*[x for x, _, _ in samples])
        us = ca.horzcat(*[u for _, u, _ in samples])
        self._samples_fn = ca.Function("samples", [w, p], [xs, us, ca.horzcat(*ddphi), J, tf,
                                                           ca.horzcat(*traction)])
        self._outcome_jacobian = ca.Function("outcome_jacobian", [w, p], [
            ca.jacobian(ca.vec(us), w), ca.jacobian(ca.vec(us), p), ca.jacobian(tf, w)])
        self._sensitivity = None
        self._sample_time = np.array([t for _, _, t in samples])
        self.nx_vars = len(PHASE2_STATES) * len(col.X)
        self.nu_vars = len(col.U)
        self.n_vars = w.numel()

    @property
    def warm_solver(self):
        """The same NLP with IPOPT's warm-start options (WARM_IPOPT); built on first use from the
        ordinary solver's derivative functions."""
        if self._warm_solver is None:
            self._warm_solver = warm_restart_solver("liftoff_warm", self._solver, self._nlp, self._ipopt,
                                                    self.options.max_iter)
        return self._warm_solver

    # -- bounds and guesses ----------------------------------------------------------------
    def _bounds(self, body: WheelieBody):
        o, nX = self.options, len(self._col.X)
        inf = np.inf
        lbx = np.tile([-inf, -inf, -inf, -inf], nX)
        ubx = np.tile([body.phi0, inf, inf, inf], nX)
        lbx[:4] = ubx[:4] = [body.phi0, 0.0, 0.0, 0.0]
        last = 4 * (nX - 1)
        for i in (1, 3):  # φ̇, θ̇ at tf; θ free
            lbx[last + i] = ubx[last + i] = 0.0
        lbx[last] = ubx[last] = slope_balance(body)[0]  # φ at tf: balance (0 on level ground)
        tmax = o.torque_max if o.torque_max is not None else inf
        lbu, ubu = np.full(self.nu_vars, -tmax), np.full(self.nu_vars, tmax)
        if body.slope != 0.0:  # held still at tf: τ(tf) = τ*, so that the balance is an equilibrium
            lbu[-1] = ubu[-1] = slope_balance(body)[1]
        lbx, ubx = np.concatenate([lbx, lbu]), np.concatenate([ubx, ubu])
        if o.free_tf:
            lbx, ubx = np.append(lbx, o.tf_min), np.append(ubx, o.tf_max)
        lbg = [np.zeros(self._n_defects), np.full(self._n_extra_phi, -inf)]
        ubg = [np.zeros(self._n_defects), np.full(self._n_extra_phi, body.phi0)]
        if o.phi_ddot_max is not None:
            n = len(self._sample_time)
            lbg.append(np.full(n, -o.phi_ddot_max))
            ubg.append(np.full(n, o.phi_ddot_max))
        if o.friction is not None:
            n = len(self._sample_time)
            lbg.append(np.full(n, -o.friction))
            ubg.append(np.full(n, o.friction))
        return lbx, ubx, np.concatenate(lbg), np.concatenate(ubg)

    def _guess(self, body: WheelieBody, warm: LiftoffResult | None) -> np.ndarray:
        o = self.options
        tf = warm.t_final if warm is not None else o.tf_max
        tf = min(max(tf, o.tf_min if o.free_tf else tf), o.tf_max)
        tx, tu = self._col.x_time * tf, self._col.u_time * tf
        if warm is not None:
            traj = warm.trajectory
            s_old = traj["t"].to_numpy() / warm.t_final
            xs = np.column_stack([np.interp(tx / tf, s_old, traj[c]) for c in PHASE2_STATES])
            xs[:, 0] *= body.phi0 / warm.phi0
            us = np.interp(tu / tf, s_old, traj["tau"].fillna(0.0))
        else:
            xs = np.column_stack([*decay_guess(body.phi0, tx), np.zeros_like(tx), np.zeros_like(tx)])
            us = np.zeros_like(tu)
        guess = np.concatenate([xs.ravel(), us])
        return np.append(guess, tf) if o.free_tf else guess

    # -- solve -----------------------------------------------------------------------------
    def solve(self, target: WheelieParams | WheelieBody,
              warm_start: LiftoffResult | None = None, duals: bool = True,
              fallback: Literal["guess", "cold"] = "guess") -> LiftoffResult:
        """Solve for ``target`` (parameter set or composed body); failures are results.

        A converged ``warm_start`` of this problem (same options) is a primal–dual restart
        (``duals``; result.start "warm"); any other starts IPOPT from its trajectory ("guess"), and
        so does a failed restart, or from the default guess with ``fallback`` "cold"."""
        body = compose(target) if isinstance(target, WheelieParams) else target
        if body.phi0 <= 0.0:  # not a problem IPOPT should be asked: there is nothing to lift
            return self._result(body, self._guess(body, None), NO_REST, False, no_rest_message(body.phi0), 0, 0.0)
        lbx, ubx, lbg, ubg = self._bounds(body)
        pv = body.to_vector()
        spent, its = 0.0, 0
        if duals and self._restartable(warm_start):
            x0 = self._scaled(warm_start, body)
            run = call_ipopt(self.warm_solver, x0, lbx, ubx, lbg, ubg, pv, duals=warm_start.nlp_solution)
            if run.success:
                return self._result(body, run.w, run.status, run.success, run.message, run.iterations,
                                    run.elapsed_s, "warm", run.solution)
            spent, its = run.elapsed_s, max(0, run.iterations)
            if fallback == "cold":
                warm_start = None
        x0 = self._guess(body, warm_start)
        run = call_ipopt(self._solver, x0, lbx, ubx, lbg, ubg, pv)
        iters = its + run.iterations if run.iterations >= 0 else run.iterations
        return self._result(body, run.w, run.status, run.success, run.message, iters, spent + run.elapsed_s,
                            "cold" if warm_start is None else "guess", run.solution)

    def sensitivity(self, result: LiftoffResult, body: WheelieBody,
                    changes: list[tuple[WheelieBody, WheelieBody, float]]) -> dict[str, np.ndarray]:
        """First-order changes of J [N²·s], peak_torque [N·m] and t_final [s] of a converged
        ``result`` for ``body`` along each of ``changes``: (body at u + h, body at u − h, h) for a
        quantity u the bodies were composed from (central differences of the composition, the NLP's
        own derivatives for the rest: ocp.sensitivity). Returns name → array of d(outcome)/du, one per
        change; a bound that is active (the torque bound, tf_max) stays active, so an outcome held at a
        bound has derivative 0."""
        from wheeliekit.ocp.sensitivity import Bounds, NlpSensitivity

        if self._sensitivity is None:
            self._sensitivity = NlpSensitivity(self._nlp, self._solver)
        p = np.asarray(body.to_vector(), float)
        bounds = Bounds(*self._bounds(body))
        dp, dbounds = [], []
        for plus, minus, h in changes:
            dp.append((np.asarray(plus.to_vector()) - np.asarray(minus.to_vector())) / (2 * h))
            hi, lo = self._bounds(plus), self._bounds(minus)
            dbounds.append(Bounds(*(_difference(a, b, h) for a, b in zip(hi, lo))))
        dp = np.column_stack(dp)
        dw, dJ = self._sensitivity.directions(result.nlp_solution, p, bounds, dp, dbounds)
        w = np.asarray(result.nlp_solution["x"], float)
        du_w, du_p, dtf_w = (np.asarray(ca.DM(m)) for m in self._outcome_jacobian(w, p))
        tau = np.asarray(self._samples_fn(w, p)[1]).ravel()
        k = int(np.nanargmax(np.abs(tau)))
        dtau = du_w[k] @ dw + du_p[k] @ dp
        return {"J": dJ, "peak_torque": np.sign(tau[k]) * dtau, "t_final": (dtf_w @ dw).ravel()}

    def _restartable(self, warm: LiftoffResult | None) -> bool:
        return (warm is not None and warm.success and warm.nlp_solution is not None
                and warm.options == self.options.model_dump() and len(warm.nlp_solution["x"]) == self.n_vars)

    def _scaled(self, warm: LiftoffResult, body: WheelieBody) -> np.ndarray:
        """The warm start's decision vector with φ at the nodes scaled by the φ0 ratio (φ ≤ φ0 holds)."""
        x0 = np.array(warm.nlp_solution["x"], dtype=float)
        x0[0:self.nx_vars:len(PHASE2_STATES)] *= body.phi0 / warm.phi0
        return x0

    def _result(self, body, w, status, success, message, iters, elapsed, start="cold",
                solution=None) -> LiftoffResult:
        xs, us, dd, J, tf, ratio = (np.asarray(v) for v in self._samples_fn(w, body.to_vector()))
        J, tf = J.item(), tf.item()
        t = self._sample_time * tf
        traj = {"t": t, **{c: xs[i] for i, c in enumerate(PHASE2_STATES)}, "tau": us.ravel(), "ddphi": dd.ravel(),
                "traction": ratio.ravel()}
        tau = traj["tau"]
        k = int(np.nanargmax(np.abs(tau)))
        o = self.options
        return LiftoffResult(
            J=float(J), peak_torque=float(abs(tau[k])), peak_torque_time=float(t[k]), t_final=tf,
            phi0=body.phi0, rise_time=rise_time(t, traj["phi"], body.phi0, o.rise_fraction),
            wheel_angle_final=float(traj["theta"][-1]),
            peak_traction_ratio=float(np.nanmax(np.abs(traj["traction"]))), status=status, success=success,
            message=message, method=o.method, nodes=o.nodes, solve_time_s=elapsed, iterations=iters,
            params=body.coefficients(), options=o.model_dump(), trajectory=traj, start=start,
            nlp_solution=solution)


def _difference(plus: np.ndarray, minus: np.ndarray, h: float) -> np.ndarray:
    """(plus − minus)/2h of two bound vectors; 0 where both are the same (infinite) bound."""
    same = plus == minus
    return np.where(same, 0.0, (np.where(same, 0.0, plus) - np.where(same, 0.0, minus)) / (2 * h))


NO_REST = "No_Four_Wheel_Rest"  # solver status of a body with φ0 ≤ 0, which is never solved


def no_rest_message(phi0: float) -> str:
    """Why a body with ``phi0`` φ0 ≤ 0 [rad] has no lift-off (its centre of mass at or
    behind the axle)."""
    return (f"no lift-off: φ0 = {phi0:.4f} rad ≤ 0, the centre of mass is at or behind the rear axle, so the "
            "chair has no rest on four wheels to lift from (move the axle back or the user forward)")


def solve_liftoff(target: WheelieParams | WheelieBody, options: LiftoffOptions | dict | None = None,
                  warm_start: LiftoffResult | None = None) -> LiftoffResult:
    """Minimum-effort lift-off (paper §3.1, eq 6): builds the problem, then solves it once.

    ``target``: a parameter set (composed here) or a composed body; ``options``: LiftoffOptions or a
    dict of their fields (method, nodes, tf_max [s], torque_max [N·m], phi_ddot_max [rad/s²], …);
    ``warm_start``: a result of the same problem to restart from. Returns a LiftoffResult (J [N²·s],
    peak_torque [N·m], t_final [s], the trajectory in SI units); a solver failure is a result too,
    with success False."""
    if isinstance(options, dict):
        options = validated(LiftoffOptions, options)
    return LiftoffProblem(options).solve(target, warm_start)


def time_at_bound(t: np.ndarray, values: np.ndarray, bound: float, rtol: float = 1e-4) -> float:
    """Time [s] the samples ``values`` (at times ``t`` [s]) spend at ``±bound`` (in their unit): the
    summed length of the sample intervals whose two ends both have |value| ≥ bound·(1 − ``rtol``) [-]
    (IPOPT holds bounds exactly, so a small relative tolerance suffices); 0 when no interval does."""
    t, values = np.asarray(t, float), np.abs(np.asarray(values, float))
    at = values >= abs(bound) * (1.0 - rtol)
    both = at[:-1] & at[1:]
    return float(np.sum(np.diff(t)[both])) if t.size > 1 else 0.0


LIMIT_FIELDS = {
    "tau_liftoff": ("N·m", "lift-off torque τ_nf (eq 62): the torque the motors must exceed to unload the casters"),
    "torque_max": ("N·m", "the torque bound |τ| ≤ torque_max (None: no bound)"),
    "torque_headroom": ("N·m", "torque_max − τ_nf: how far the bound lies above the lift-off torque (None: no "
                               "bound; < 0: the motor cannot lift the casters)"),
    "time_at_torque_bound_s": ("s", "time the torque spends at ±torque_max (None: no bound)"),
    "phi_ddot_max": ("rad/s²", "the bound |φ̈| ≤ phi_ddot_max (None: no bound)"),
    "time_at_phi_ddot_bound_s": ("s", "time |φ̈| spends at phi_ddot_max (None: no bound)"),
    "tf_max": ("s", "upper bound on the final time"),
    "tf_at_bound": ("-", "t_final is at tf_max (a free final time pressed against its bound; False with a "
                         "fixed tf)"),
    "wheel_radius": ("m", "rear wheel radius R"),
    "travel_m": ("m", "distance travelled by the chair, R·θ(tf)"),
}


def liftoff_limits(result: LiftoffResult, target: WheelieParams | WheelieBody, rtol: float = 1e-4) -> dict:
    """Which bounds of a lift-off ``result`` are active, the lift-off torque beside the torque bound, and
    the travel in metres, for the user and chair ``target`` it was solved for (parameters or composed
    body). Time on a bound counts the sample intervals at the bound within the relative tolerance
    ``rtol`` [-] (time_at_bound); t_final is at tf_max when within ``rtol``·tf_max of it. Returns a dict
    with the keys of LIMIT_FIELDS (units there); the time and travel entries are None for a failed solve."""
    from wheeliekit.models.liftoff_torque import liftoff_torque_of

    body = compose(target) if isinstance(target, WheelieParams) else target
    o = result.options
    tau_nf = liftoff_torque_of(body).tau_liftoff
    torque_max, phi_ddot_max, tf_max = o.get("torque_max"), o.get("phi_ddot_max"), float(o["tf_max"])
    ok = result.success
    t = result.trajectory_column("t") if ok else None
    return {
        "tau_liftoff": float(tau_nf), "torque_max": torque_max,
        "torque_headroom": None if torque_max is None else float(torque_max - tau_nf),
        "time_at_torque_bound_s": (time_at_bound(t, result.trajectory_column("tau"), torque_max, rtol)
                                   if torque_max is not None and ok else None),
        "phi_ddot_max": phi_ddot_max,
        "time_at_phi_ddot_bound_s": (time_at_bound(t, result.trajectory_column("ddphi"), phi_ddot_max, rtol)
                                     if phi_ddot_max is not None and ok else None),
        "tf_max": tf_max,
        "tf_at_bound": bool(ok and o.get("free_tf", True) and result.t_final >= tf_max * (1.0 - rtol)),
        "wheel_radius": float(body.R), "travel_m": float(body.R * result.wheel_angle_final) if ok else None,
    }
