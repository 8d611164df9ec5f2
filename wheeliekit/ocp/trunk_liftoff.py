"""User-assisted lift-off: the motor and the user's trunk co-optimised (models/trunk.py), two phases.

Phase 1 (duration t1, the trunk's head start): the frame on the casters, chair and user at rest at
its start (ψ = ψ_start), the trunk free within its limits, N_f ≥ 0 (eqs 41–42 with the trunk's
reaction) and the motor off, τ = 0, as in today's problem, which starts the motor at lift-off (the
wheels roll freely under the trunk's reaction; a motor run-up before lift-off is not modelled).
Lift-off: phase 2 starts at φ = φ0, φ̇ = 0 with (θ, θ̇, ψ, ψ̇) continuous. Phase 2 (duration ≤ tf_max):
φ ≤ φ0, and at its end balance — the upper body's centre of mass above the axle — with φ̇ = θ̇ = ψ̇ = 0
and ψ = ψ_final (default: resting on the backrest), held still by the hip within its
bound. The user's hip torque is bounded, |τ_h| ≤ hip_torque_max, and so is
its rate, |dτ_h/dt| ≤ hip_rate_max between consecutive samples (when set: then τ_h is continuous at
lift-off and starts at the torque that holds the user at rest); the backrest at ψ_min (a cushion in
the model) pushes the trunk forward when it presses into it, ψ ≥ ψ_min − backrest travel. A range of
one angle (ψ_min = ψ_max = A) is the trunk locked at A.
Objective 'effort': ∫τ² + w_h·∫τ_h² over both phases (seed 000 paper eq 6 plus a small hip term);
'peak': s² + w_τ·∫τ² + w_h·∫τ_h² with |τ| ≤ s everywhere (an epigraph variable).
Locked (ψ ≡ ψ_start, the hip holding whatever it must), phase 2 is today's problem (liftoff.py; tests).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

import casadi as ca
import numpy as np
import pandas as pd
from pydantic import Field, model_validator

from wheeliekit.errors import ParameterError
from wheeliekit.models.trunk import (
    TRUNK_PARAM_NAMES,
    TRUNK_PHASE1_STATES,
    TRUNK_STATES,
    TrunkBody,
    compose_trunk,
    trunk_balance,
    trunk_com,
    trunk_lagrangian,
    trunk_phase1,
    trunk_phase2,
    trunk_rear_contact,
)
from wheeliekit.models.wheelie import SIGN_SMOOTHING
from wheeliekit.ocp.core import (
    CollocationOptions,
    ConstraintRows,
    OcpResult,
    call_ipopt,
    constraint_bounds,
    decay_guess,
    ipopt_options,
    ipopt_solver,
)
from wheeliekit.ocp.liftoff import LiftoffResult, rise_time
from wheeliekit.ocp.transcription import transcribe
from wheeliekit.params.trunk import TrunkParams
from wheeliekit.params.validation import validated
from wheeliekit.params.wheelie import WheelieParams
from wheeliekit.sim.codegen import native_kernels

TRUNK_CONTROLS = ("tau", "tau_h")  # the motor's torque on the wheels, the user's hip torque on the trunk
TRUNK_TRAJECTORY_COLUMNS = {
    "t": ("s", "time from lift-off (phase 1 < 0)"),
    "phase": ("-", "1: frame on the casters, 2: on the rear wheels"),
    "phi": ("rad", "frame angle: the upper body's centre-of-mass angle from the vertical at ψ = 0, forward > 0"),
    "dphi": ("rad/s", "frame angular velocity"),
    "theta": ("rad", "rear wheel angle, forward > 0"),
    "dtheta": ("rad/s", "rear wheel angular velocity"),
    "psi": ("rad", "trunk (HAT) angle relative to the frame, forward > 0"),
    "dpsi": ("rad/s", "trunk angular velocity relative to the frame"),
    "tau": ("N·m", "rear wheel torque (both motors together)"),
    "tau_h": ("N·m", "user's hip (muscle) torque on the trunk, forward > 0 (locked: the torque that holds it)"),
    "tau_backrest": ("N·m", "backrest's push on the trunk, forward > 0 (0 off the backrest)"),
    "N_f": ("N", "casters' normal force (phase 1; empty in phase 2)"),
    "ddphi": ("rad/s²", "frame angular acceleration"),
    "com_x": ("m", "upper body's centre of mass forward of the axle (0: balanced)"),
    "traction": ("-", "F_t / N at the rear wheels: the ground's tangential over its normal force there, + forward "
                      "(models.trunk.trunk_rear_contact)"),
}
SOLUTION_FIELDS = ("J", "J_phase1", "J_hip", "objective_value", "peak_torque", "peak_torque_time",
                   "peak_hip_torque", "peak_backrest_torque", "hip_work", "peak_hip_rate",
                   "hip_jump_at_liftoff", "trunk_start_s", "lead_time", "t_final",
                   "rise_time", "wheel_angle_final", "psi_range_used", "peak_traction_ratio")


class TrunkLiftoffOptions(CollocationOptions):
    """The two-phase lift-off's options (SI): CollocationOptions' (``nodes``, ``tf_min``/``tf_max``
    and ``phi_ddot_max`` are phase 2's) and the phases, objective and trunk's own."""

    nodes_phase1: int = Field(30, ge=2, le=2000, description="phase-1 mesh intervals")
    lead_max: float = Field(1.5, gt=0.0, le=10.0, description="upper bound on phase 1's duration [s]")
    lead_min: float = Field(0.05, gt=0.0, le=10.0, description="lower bound on phase 1's duration [s]")
    objective: Literal["effort", "peak"] = Field("effort", description="minimise ∫τ² or the peak |τ|")
    hip_weight: float = Field(0.01, ge=0.0, le=100.0, description="weight on ∫τ_h² beside ∫τ² [-]")
    peak_effort_weight: float = Field(0.01, ge=0.0, le=100.0,
                                      description="weight on ∫τ² beside s² in the peak objective [1/s]")
    psi_start: float = Field(0.0, ge=-1.2, le=1.5, description="trunk angle at rest before the motion [rad]")
    psi_final: float | None = Field(None, ge=-1.2, le=1.5, description=(
        "trunk angle at balance [rad]; none: resting on the backrest"))
    backrest_travel: float = Field(0.1, gt=0.0, le=0.5,
                                   description="how far the trunk may press into the backrest [rad]")
    locked: bool = Field(False, description="trunk held at ψ_start throughout (today's rigid body)")
    start_threshold: float = Field(0.01, gt=0.0, le=0.5,
                                   description="|ψ − ψ_start| at which the trunk counts as moving [rad]")
    friction: float | None = Field(None, gt=0.0, le=2.0, description=(
        "ground friction coefficient μ: |F_t| ≤ μ·N at the rear wheels at every sample of both phases "
        "(None: not a constraint; the peak traction ratio is reported either way)"))

    @model_validator(mode="after")
    def _consistent(self):
        if self.lead_min > self.lead_max:
            raise ValueError(f"lead_min = {self.lead_min} must not exceed lead_max = {self.lead_max}")
        if self.locked and self.psi_final not in (None, self.psi_start):
            raise ValueError(f"a locked trunk ends where it starts: psi_final = {self.psi_final} "
                             f"must equal psi_start = {self.psi_start}")
        return self


@dataclass(frozen=True, kw_only=True)
class TrunkLiftoffResult(OcpResult):
    """Outcome of one two-phase solve (and OcpResult's status, message, trajectory, …); a failure
    keeps IPOPT's status and its last iterate (``to_dict`` then gives SOLUTION_FIELDS as None and
    the raw values under ``last_iterate``)."""

    J: float
    """Motor ∫τ² over both phases [N²·s]."""
    J_phase1: float
    """The part of J before lift-off [N²·s]."""
    J_hip: float
    """∫τ_h² of the user's muscles, both phases (locked: the holding torque's)
    [N²·s]."""
    objective_value: float
    """The minimised objective (effort: [N²·s]; peak: [N²·m²], see the options)."""
    peak_torque: float
    """Largest |τ| [N·m]."""
    peak_torque_time: float
    """When |τ| is largest, from lift-off [s]."""
    peak_hip_torque: float
    """Largest |τ_h| of the muscles (locked: of the holding torque) [N·m]."""
    peak_backrest_torque: float
    """Largest push of the backrest [N·m]."""
    hip_work: float
    """∫τ_h·ψ̇ dt, the work of the user's muscles on the trunk (locked: 0) [J]."""
    peak_hip_rate: float
    """Largest |dτ_h/dt| between samples within a phase [N·m/s]."""
    hip_jump_at_liftoff: float
    """|τ_h| step at lift-off (0 with a rate bound) [N·m]."""
    trunk_start_s: float
    """How long before lift-off the trunk starts to move (NaN: never) [s]."""
    lead_time: float
    """Phase 1's duration t1 [s]."""
    t_final: float
    """Phase 2's duration, from lift-off to balance [s]."""
    phi0: float
    """Frame angle φ0 with four wheels down [rad]."""
    rise_time: float
    """First time from lift-off that |φ| ≤ rise_fraction·φ0 [s]."""
    wheel_angle_final: float
    """Rear wheel angle θ at balance [rad]."""
    psi_range_used: tuple
    """(min ψ, max ψ) along the motion [rad]."""
    model: str
    """The model solved: "trunk" or "locked"."""
    limits: dict
    """The TrunkParams used (SI), as their ``model_dump()``."""
    nodes_phase1: int
    """Mesh intervals of phase 1 [-]."""
    params: dict
    """Both bodies' coefficients (TRUNK_PARAM_NAMES) and, as "rigid", eqs 34/38's."""
    energy: dict
    """``energy_balance``: ΔE, the work of each force and the residual [J]."""
    peak_traction_ratio: float = float("nan")
    """Largest |F_t|/N at the rear wheels over the samples, both phases [-]: the friction coefficient
    the lift-off needs (bounded by ``friction`` when given)."""

    def to_dict(self) -> dict:
        """The result's numbers, the limits, parameters and options; a failed solve has None for
        each of SOLUTION_FIELDS and their raw values under ``last_iterate``."""
        keys = ("J", "J_phase1", "J_hip", "objective_value", "peak_torque", "peak_torque_time",
                "peak_hip_torque", "peak_backrest_torque", "hip_work", "peak_hip_rate",
                "hip_jump_at_liftoff", "trunk_start_s", "lead_time", "t_final", "phi0", "rise_time",
                "wheel_angle_final", "psi_range_used", "peak_traction_ratio", "model", "status", "success",
                "message", "method", "nodes", "nodes_phase1", "solve_time_s", "iterations")
        out = self.solution_dict(keys, SOLUTION_FIELDS)
        out["psi_range_allowed"] = [self.limits["psi_min"], self.limits["psi_max"]]
        return {**out, "energy": self.energy if self.success else None, "limits": self.limits,
                "params": self.params, "options": self.options}


class TrunkLiftoffProblem:
    """The transcribed two-phase NLP for one set of options; solve it for any body and limits."""

    def __init__(self, options: TrunkLiftoffOptions | None = None):
        self.options = o = options or TrunkLiftoffOptions()
        self._held = {}  # ψ [rad] → the locked problem of these options held there (built on first use)
        p = ca.SX.sym("p", len(TRUNK_PARAM_NAMES))
        phi0_p = p[TRUNK_PARAM_NAMES.index("phi0")]
        zero_w = ca.DM.zeros(2)
        ph1, ph2 = trunk_phase1(o.locked), trunk_phase2(o.locked)
        t1 = ca.SX.sym("t1")
        t2 = ca.SX.sym("t2") if o.free_tf else ca.SX(o.tf_max)

        def f1(x, u):
            return ph1(x, u, p, zero_w)[0]

        def f2(x, u):
            return ph2(x, u, p, zero_w)[0]

        c1 = transcribe(o.method, f1, len(TRUNK_PHASE1_STATES), len(TRUNK_CONTROLS), o.nodes_phase1, t1,
                        radau_degree=o.radau_degree)
        c2 = transcribe(o.method, f2, len(TRUNK_STATES), len(TRUNK_CONTROLS), o.nodes, t2, radau_degree=o.radau_degree)
        self._c1, self._c2 = c1, c2
        s1, s2 = c1.samples(), c2.samples()
        w = [c1.variables(), c2.variables(), t1]
        if o.free_tf:
            w.append(t2)
        s = ca.SX.sym("s")
        if o.objective == "peak":
            w.append(s)
        w = ca.vertcat(*w)

        blocks = ConstraintRows()  # the order of g; bounds are filled per solve
        add = blocks.add

        add("defects", [*c1.defects, *c2.defects])
        add("junction", [c2.X[0][2:] - c1.X[-1]])
        add("N_f", [ph1(x, u, p, zero_w)[3] for x, u, _ in s1])
        ids1, ids2 = {id(x) for x in c1.X}, {id(x) for x in c2.X}
        extra1 = [x for x, _, _ in s1 if id(x) not in ids1]
        extra2 = [x for x, _, _ in s2 if id(x) not in ids2]
        add("psi", [x[2] for x in extra1] + [x[4] for x in extra2])
        add("dpsi", [x[3] for x in extra1] + [x[5] for x in extra2])
        add("phi", [x[0] for x in extra2])
        xN = c2.X[-1]
        add("balance", [trunk_balance()(xN[0], xN[4], p)])
        # Balance is an equilibrium: the hip holds the trunk still there, within its bound, with the
        # backrest's push: τ_h = ∂V/∂ψ − τ_b at rest (the ψ row of M·q̈ + b = Q with q̇ = q̈ = 0).
        rest = ca.vertcat(xN[0], 0, xN[2], 0, xN[4], 0)
        _, _, push = ph2(rest, ca.DM.zeros(2), p, zero_w)
        gravity = trunk_lagrangian()(ca.vertcat(xN[2], xN[0], xN[4]), ca.DM.zeros(3), p)[1][2]
        add("hold", [] if o.locked else [gravity - push])
        add("ddphi", [f2(x, u)[1] for x, u, _ in s2] if o.phi_ddot_max is not None else [])
        contact1, contact2 = trunk_rear_contact(1, o.locked), trunk_rear_contact(2, o.locked)
        traction = ([ca.vertcat(*contact1(x, u, p)) for x, u, _ in s1]
                    + [ca.vertcat(*contact2(x, u, p)) for x, u, _ in s2])
        traction = [c[0] / c[1] for c in traction]
        add("traction", traction if o.friction is not None else [])
        # The hip torque's rate, sample to sample in each phase, |dτ_h/dt| ≤ hip_rate_max; with a rate
        # bound the torque is continuous at lift-off and starts at the one that holds the user at rest.
        def rates(samples, T):
            return [(b[1][1] - a[1][1]) / ((b[2] - a[2]) * T) for a, b in zip(samples, samples[1:])]

        rest1 = ca.vertcat(0, 0, o.psi_start, 0)
        start_hold = (trunk_lagrangian()(ca.vertcat(0, phi0_p, o.psi_start), ca.DM.zeros(3), p)[1][2]
                      - ph1(rest1, ca.DM.zeros(2), p, zero_w)[2])
        add("hip_rate", [] if o.locked else rates(s1, t1) + rates(s2, t2))
        add("hip_continuity", [] if o.locked else [s2[0][1][1] - s1[-1][1][1], s1[0][1][1] - start_hold])
        taus = [u[0] for _, u, _ in s1] + [u[0] for _, u, _ in s2]
        add("peak", [t - s for t in taus] + [t + s for t in taus] if o.objective == "peak" else [])
        self._sizes = blocks.sizes

        def both(L):
            return c1.integral(L, t1) + c2.integral(L, t2)

        def terms(L, weight=1.0):
            return [weight * t for t in c1.integral_terms(L, t1) + c2.integral_terms(L, t2)]

        effort = both(lambda x, u: u[0] ** 2)
        effort1 = c1.integral(lambda x, u: u[0] ** 2, t1)
        # Locked, u[1] is ignored by the dynamics; its weight keeps the NLP well posed (u[1] → 0).
        hip = both(lambda x, u: u[1] ** 2)
        if o.objective == "effort":
            J = effort + o.hip_weight * hip
            cost = terms(lambda x, u: u[0] ** 2) + terms(lambda x, u: u[1] ** 2, o.hip_weight)
        else:
            J = s ** 2 + o.peak_effort_weight * effort + o.hip_weight * hip
            cost = ([s ** 2] + terms(lambda x, u: u[0] ** 2, o.peak_effort_weight)
                    + terms(lambda x, u: u[1] ** 2, o.hip_weight))
        staged = blocks.staged(w, p)
        staged.add_cost(cost)
        nlp, derivatives = staged.build(compile_as="trunk_liftoff" if native_kernels() else None)
        self._solver = ipopt_solver("trunk_liftoff", nlp, ipopt_options(o.tol, o.max_iter), **derivatives)
        # Trajectory at every sample: phase-1 states lifted to the 6 states of phase 2.
        phi0 = p[TRUNK_PARAM_NAMES.index("phi0")]
        rows = []
        for (x, u, _), ratio in zip(s1, traction):
            _, tau_h, tau_b, n_f = ph1(x, u, p, zero_w)
            rows.append(ca.vertcat(phi0, 0, x, u[0], tau_h, tau_b, n_f, 0, trunk_com()(phi0, x[2], p)[0], ratio))
        for (x, u, _), ratio in zip(s2, traction[len(s1):]):
            xdot, tau_h, tau_b = ph2(x, u, p, zero_w)
            rows.append(ca.vertcat(x, u[0], tau_h, tau_b, np.nan, xdot[1], trunk_com()(x[0], x[4], p)[0], ratio))
        self._samples_fn = ca.Function("samples", [w, p], [ca.horzcat(*rows), effort, effort1, J, t1, t2])
        self._times = (np.array([t for _, _, t in s1]), np.array([t for _, _, t in s2]))
        self.n_vars = w.numel()

    def _held_at(self, psi: float) -> "TrunkLiftoffProblem":
        """The locked problem of these options with the trunk held at ψ [rad]."""
        if psi not in self._held:
            self._held[psi] = TrunkLiftoffProblem(self.options.model_copy(
                update={"locked": True, "psi_start": psi, "psi_final": None}))
        return self._held[psi]

    # -- bounds and guesses ----------------------------------------------------------------
    def _bounds(self, body: TrunkBody, limits: TrunkParams):
        o, inf = self.options, np.inf
        phi0 = body.rigid.phi0
        if o.locked:  # ψ̈ ≡ 0 in the dynamics: ψ, ψ̇ stay at their start without further bounds
            pmin, pmax, rate, hip = -inf, inf, inf, 0.0
        else:
            pmin, pmax = limits.psi_min - o.backrest_travel, limits.psi_max
            rate = limits.psi_rate_max if limits.psi_rate_max is not None else inf
            hip = limits.hip_torque_max
        hip_rate = limits.hip_rate_max if limits.hip_rate_max is not None and not o.locked else inf
        # (with no hip torque the bounds fix τ_h ≡ 0 already: a repeated equality would break LICQ)
        continuity = (0.0, 0.0) if np.isfinite(hip_rate) and hip > 0.0 else (-inf, inf)
        n1, n2 = len(self._c1.X), len(self._c2.X)
        lx1 = np.tile([-inf, -inf, pmin, -rate], n1)
        ux1 = np.tile([inf, inf, pmax, rate], n1)
        lx1[:4] = ux1[:4] = [0.0, 0.0, o.psi_start, 0.0]
        lx2 = np.tile([-inf, -inf, -inf, -inf, pmin, -rate], n2)
        ux2 = np.tile([phi0, inf, inf, inf, pmax, rate], n2)
        lx2[:2] = ux2[:2] = [phi0, 0.0]
        last = 6 * (n2 - 1)
        for i in (1, 3) if o.locked else (1, 3, 5):
            lx2[last + i] = ux2[last + i] = 0.0
        if not o.locked and o.psi_final is not None:
            lx2[last + 4] = ux2[last + 4] = o.psi_final
        elif not o.locked:  # on the backrest: pressed into its cushion
            lx2[last + 4], ux2[last + 4] = limits.psi_min - o.backrest_travel, limits.psi_min
        tmax = o.torque_max if o.torque_max is not None else inf
        lu1, uu1 = np.tile([0.0, -hip], len(self._c1.U)), np.tile([0.0, hip], len(self._c1.U))  # motor off
        lu2, uu2 = np.tile([-tmax, -hip], len(self._c2.U)), np.tile([tmax, hip], len(self._c2.U))
        lead = (o.lead_min, o.lead_min) if o.locked else (o.lead_min, o.lead_max)
        lbx = [lx1, lu1, lx2, lu2, [lead[0]]]
        ubx = [ux1, uu1, ux2, uu2, [lead[1]]]
        if o.free_tf:
            lbx.append([o.tf_min]), ubx.append([o.tf_max])
        if o.objective == "peak":
            lbx.append([0.0]), ubx.append([inf])
        rows = {"defects": (0, 0), "junction": (0, 0), "N_f": (0, inf),
                "psi": (pmin, pmax), "dpsi": (-rate, rate), "phi": (-inf, phi0), "balance": (0, 0),
                "hold": (-hip, hip), "hip_rate": (-hip_rate, hip_rate), "hip_continuity": continuity,
                "ddphi": (-(o.phi_ddot_max or inf), o.phi_ddot_max or inf),
                "traction": (-(o.friction or inf), o.friction or inf)}
        lbg, ubg = constraint_bounds(self._sizes, rows)
        return np.concatenate(lbx), np.concatenate(ubx), lbg, ubg

    def _guess(self, body: TrunkBody, warm) -> np.ndarray:
        """Phase 1 at rest; phase 2 from a warm start (trunk or rigid result) or φ0·e^(−4t)."""
        o = self.options
        c1, c2 = self._c1, self._c2
        lead, tf, phi0 = (o.lead_min if o.locked else min(max(0.3, o.lead_min), o.lead_max)), o.tf_max, body.rigid.phi0
        x1, u1 = np.zeros((len(c1.X), 4)), np.zeros((len(c1.U), 2))
        x2, u2 = np.zeros((len(c2.X), 6)), np.zeros((len(c2.U), 2))
        x1[:, 2] = x2[:, 4] = o.psi_start
        controls = TRUNK_CONTROLS
        if isinstance(warm, TrunkLiftoffResult):
            traj, lead_w, tf_w = warm.trajectory.fillna(0.0), warm.lead_time, warm.t_final
            tf = min(max(tf_w, o.tf_min if o.free_tf else tf_w), o.tf_max)
            one, two = traj[traj["phase"] == 1], traj[traj["phase"] == 2]
            if not o.locked:
                lead = min(max(lead_w, o.lead_min), o.lead_max)
                s_one = (one["t"].to_numpy() + lead_w) / lead_w
                x1 = np.column_stack([np.interp(c1.x_time, s_one, one[c]) for c in TRUNK_PHASE1_STATES])
                u1 = np.column_stack([np.interp(c1.u_time, s_one, one[c]) for c in controls])
            s_two = two["t"].to_numpy() / tf_w
            x2 = np.column_stack([np.interp(c2.x_time, s_two, two[c]) for c in TRUNK_STATES])
            x2[:, 0] *= phi0 / warm.phi0
            u2 = np.column_stack([np.interp(c2.u_time, s_two, two[c]) for c in controls])
            if o.locked:
                x2[:, 4], x2[:, 5], u2[:, 1] = o.psi_start, 0.0, 0.0
            elif warm.model == "locked" and o.psi_start <= body.psi_b:
                # From a locked solve: let the backrest's cushion give the holding torque.
                hold = np.interp(c2.x_time, s_two, two["tau_h"].clip(lower=0.0))
                x2[:, 4] = body.psi_b - np.sqrt(hold / body.k_b)
                x2[:, 5] = np.gradient(x2[:, 4], c2.x_time * tf)
                u2[:, 1] = 0.0
        elif isinstance(warm, LiftoffResult):
            traj = warm.trajectory.fillna(0.0)
            tf = min(max(warm.t_final, o.tf_min if o.free_tf else warm.t_final), o.tf_max)
            s_two = traj["t"].to_numpy() / warm.t_final
            for i, c in enumerate(("phi", "dphi", "theta", "dtheta")):
                x2[:, i] = np.interp(c2.x_time, s_two, traj[c])
            x2[:, 0] *= phi0 / warm.phi0
            u2[:, 0] = np.interp(c2.u_time, s_two, traj["tau"])
        else:
            x2[:, 0], x2[:, 1] = decay_guess(phi0, c2.x_time * tf)
        guess = [x1.ravel(), u1.ravel(), x2.ravel(), u2.ravel(), [lead]]
        if o.free_tf:
            guess.append([tf])
        if o.objective == "peak":
            guess.append([float(np.max(np.abs(np.concatenate([u1[:, 0], u2[:, 0]]))))])
        return np.concatenate(guess)

    # -- solve -----------------------------------------------------------------------------
    def solve(self, target: WheelieParams | TrunkBody, limits: TrunkParams | dict | None = None,
              warm_start: TrunkLiftoffResult | LiftoffResult | None = None) -> TrunkLiftoffResult:
        """Solve for ``target``, a parameter set or composed trunk body, within
        ``limits`` (TrunkParams or a dict of their fields; default their defaults), from
        ``warm_start`` (a trunk or rigid lift-off result) when given; failures come back
        as a result.

        A range of one angle (limits.psi_min = psi_max = A) holds the trunk there: the locked problem
        with ψ_start = A is solved instead (built once per angle and kept)."""
        limits = check_limits(self.options, limits)
        if limits.locked and not (self.options.locked and self.options.psi_start == limits.psi_min):
            return self._held_at(limits.psi_min).solve(target, limits, warm_start)
        if isinstance(target, WheelieParams):
            body = compose_trunk(target, limits)
        else:  # the backrest is the limits' (a composed body keeps its inertia share)
            body = replace(target, psi_b=limits.psi_min, k_b=limits.backrest_stiffness,
                           c_b=limits.backrest_damping)
        lbx, ubx, lbg, ubg = self._bounds(body, limits)
        x0 = np.clip(self._guess(body, warm_start), lbx, ubx)
        pv = body.to_vector()
        run = call_ipopt(self._solver, x0, lbx, ubx, lbg, ubg, pv)
        return self._result(body, limits, pv, run.w, run.status, run.success, run.message, run.iterations,
                            run.elapsed_s)

    def _result(self, body, limits, pv, w, status, success, message, iters, elapsed) -> TrunkLiftoffResult:
        o = self.options
        rows, J, J1, obj, t1, t2 = (np.asarray(v) for v in self._samples_fn(w, pv))
        t1, t2 = t1.item(), t2.item()
        s1, s2 = self._times
        t = np.concatenate([s1 * t1 - t1, s2 * t2])
        names = [*TRUNK_STATES, "tau", "tau_h", "tau_backrest", "N_f", "ddphi", "com_x", "traction"]
        traj = pd.DataFrame({"t": t, "phase": np.r_[np.ones(len(s1), int), np.full(len(s2), 2)],
                             **{c: rows[i] for i, c in enumerate(names)}})[list(TRUNK_TRAJECTORY_COLUMNS)]
        # ∫τ_h² of the user's muscles (locked: of the holding torque) and the works by the NLP's quadrature
        integral = _quadrature(self._c1.weights * t1, self._c2.weights * t2, len(s1))
        tau_h = traj["tau_h"].to_numpy()
        J_hip = integral(tau_h ** 2)
        energy = energy_balance(traj, body, integral)
        tau, psi = traj["tau"].to_numpy(), traj["psi"].to_numpy()
        k = int(np.nanargmax(np.abs(tau)))
        moved = np.flatnonzero(np.abs(psi - o.psi_start) >= o.start_threshold)
        start = float(-t[moved[0]]) if moved.size else float("nan")
        two = traj[traj["phase"] == 2]
        phi0 = body.rigid.phi0
        return TrunkLiftoffResult(
            J=J.item(), J_phase1=J1.item(), J_hip=J_hip, objective_value=obj.item(),
            peak_torque=float(abs(tau[k])), peak_torque_time=float(t[k]),
            peak_hip_torque=float(np.nanmax(np.abs(tau_h))),
            peak_backrest_torque=float(np.nanmax(traj["tau_backrest"])),
            hip_work=energy["hip_work"], peak_hip_rate=peak_rate(traj, "tau_h"),
            hip_jump_at_liftoff=float(abs(tau_h[len(s1)] - tau_h[len(s1) - 1])), trunk_start_s=start,
            lead_time=t1, t_final=t2, phi0=phi0,
            rise_time=rise_time(two["t"].to_numpy(), two["phi"].to_numpy(), phi0, o.rise_fraction),
            wheel_angle_final=float(two["theta"].iloc[-1]),
            psi_range_used=(float(psi.min()), float(psi.max())), model="locked" if o.locked else "trunk",
            limits=limits.model_dump(), status=status, success=success, message=message,
            method=o.method, nodes=o.nodes, nodes_phase1=o.nodes_phase1, solve_time_s=elapsed,
            iterations=iters, params={**body.coefficients(), "rigid": body.rigid.coefficients()},
            options=o.model_dump(), energy=energy, trajectory=traj,
            peak_traction_ratio=float(np.nanmax(np.abs(traj["traction"]))))


def _quadrature(weights1: np.ndarray, weights2: np.ndarray, n1: int):
    """∫ v dt over both phases of a column v sampled as the trajectory (phase 1's n1 samples, then
    phase 2's), by the transcription's own quadrature (weights in s)."""
    skip = n1 - len(weights1)  # LGR: t = 0 is a sample but not a quadrature point

    def integral(values: np.ndarray) -> float:
        v = np.asarray(values, dtype=float)
        return float(weights1 @ v[skip:n1] + weights2 @ v[n1 + skip:])

    return integral


def peak_rate(traj: pd.DataFrame, column: str) -> float:
    """Largest |dv/dt| between consecutive samples of the ``column`` v of ``traj``
    within each phase (unit of v per s)."""
    peaks = [0.0]
    for _, one in traj.groupby("phase"):
        dt, dv = np.diff(one["t"].to_numpy()), np.diff(one[column].to_numpy())
        if dt.size:
            peaks.append(float(np.max(np.abs(dv) / np.maximum(dt, 1e-15))))
    return max(peaks)


def energy_balance(traj: pd.DataFrame, body: TrunkBody, integral) -> dict:
    """The work of every force along the lift-off ``traj`` (TRUNK_TRAJECTORY_COLUMNS) of
    ``body`` beside the change of the mechanical energy [J]; ``integral`` maps a column
    sampled as ``traj`` to its ∫ dt by the transcription's quadrature.

    Power of the generalised forces of models/trunk.py (Q·q̇): the motor τ·(θ̇ − φ̇) (wheel against
    frame), the hip τ_h·ψ̇ and the backrest τ_b·ψ̇ (HAT against frame), rolling resistance (eq 43)
    and, on the casters, air drag (eq 44). E = T + V of the Lagrangian, plus the casters' spin
    ½·J_r/r²·R²·θ̇² on the casters, which leaves with them at lift-off (``caster_loss``).
    ``residual`` = ΔE + caster_loss − Σ work: zero for an exact solution of the dynamics."""
    pv = body.to_vector()
    P = body.coefficients()
    th, dth, dphi, dpsi = (traj[c].to_numpy() for c in ("theta", "dtheta", "dphi", "dpsi"))
    one = traj["phase"].to_numpy() == 1
    rolling = (P["f_w"] * (P["Mb"] + P["mh"] + P["Mr"]) * P["g"] * np.cos(P["slope"]) * np.tanh(dth / SIGN_SMOOTHING)
               * P["R"] * dth)
    v = P["R"] * dth
    drag = np.where(one, P["drag_factor"] * v * np.abs(v) * P["R"] * dth, 0.0)
    work = {"motor_work": integral(traj["tau"].to_numpy() * (dth - dphi)),
            "hip_work": integral(traj["tau_h"].to_numpy() * dpsi),
            "backrest_work": integral(traj["tau_backrest"].to_numpy() * dpsi),
            "resistance_work": -integral(rolling + drag)}
    lagrangian = trunk_lagrangian()

    def energy(i: int) -> float:
        row = traj.iloc[i]
        q, qd = [row.theta, row.phi, row.psi], [row.dtheta, row.dphi, row.dpsi]
        return float(lagrangian(q, qd, pv)[2])

    caster = 0.5 * P["caster_term"] * P["R"] ** 2
    first_two = int(np.argmin(one))
    e_start = energy(0) + caster * dth[0] ** 2
    caster_loss = caster * dth[first_two - 1] ** 2
    delta = energy(len(traj) - 1) - e_start
    total = sum(work.values())
    return {"delta_E": delta, **work, "caster_loss": caster_loss, "total_work": total,
            "residual": delta + caster_loss - total}


def check_limits(options: TrunkLiftoffOptions, limits: TrunkParams | dict | None) -> TrunkParams:
    """The validated ``limits`` (TrunkParams or a dict of their fields; None: the
    defaults), refused (ParameterError) if the ``options``' ψ_start or ψ_final lies
    outside the range."""
    if isinstance(limits, dict):
        limits = validated(TrunkParams, limits)
    limits = limits or TrunkParams()
    if not options.locked and not limits.locked:
        low = limits.psi_min - options.backrest_travel
        for name, value in (("psi_start", options.psi_start), ("psi_final", options.psi_final)):
            if value is not None and not low <= value <= limits.psi_max:
                raise ParameterError(name, value, f"an angle in the trunk range [{low:g}, {limits.psi_max:g}] "
                                                  "rad (ψ_min less the backrest's travel, ψ_max)")
    return limits


def solve_trunk_liftoff(target: WheelieParams | TrunkBody, limits: TrunkParams | dict | None = None,
                        options: TrunkLiftoffOptions | dict | None = None,
                        warm_start: TrunkLiftoffResult | LiftoffResult | None = None) -> TrunkLiftoffResult:
    """The two-phase lift-off with the trunk (builds the problem, then solves it once).

    ``target``: a parameter set or a composed TrunkBody; ``limits``: the hip's and
    trunk's TrunkParams (or a dict of their fields; hip_torque_max [N·m], psi_min,
    psi_max [rad], …); ``options``: TrunkLiftoffOptions or a dict of their fields;
    ``warm_start``: a trunk or rigid lift-off result to start from. Returns a
    TrunkLiftoffResult (J [N²·s], the trajectory in SI units); a solver failure is a
    result too, with success False."""
    if isinstance(options, dict):
        options = validated(TrunkLiftoffOptions, options)
    options = options or TrunkLiftoffOptions()
    limits = check_limits(options, limits)  # before the (seconds-long) build
    return TrunkLiftoffProblem(options).solve(target, limits, warm_start)
