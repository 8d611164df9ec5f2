"""Curb ascent by the casters: a run-up on four wheels, a lift-off and the casters carried over a
square curb edge, by direct collocation (three phases with free durations).

Geometry (x forward from the rear axle's start, y up from the lower ground; φ0 the angle with four
wheels down, α = φ0 − φ the frame's nose-up pitch): the rear axle is at (R·θ, R); the caster axle,
(L, r_c − R) from it in the chair frame at φ = φ0 (L the wheelbase, r_c the caster radius), is at

    x_c = R·θ + L·cos α − (r_c − R)·sin α,   y_c = R + L·sin α + (r_c − R)·cos α,

its leading point at x_c + r_c and its lowest point at y_c − r_c. The casters are points of a circle
of radius r_c rigidly attached to the frame (their swivel is ignored). The face is at
x_face = L + r_c + d: ``curb_distance`` d is the gap between the casters' leading point and the face
at the start; the curb is h high.

Phase 1 (four wheels down, models.wheelie.phase1, duration t1): θ = 0, θ̇ = v0/R at the start,
the motor free within its bound, the casters' normal force N_f ≥ 0 along it and N_f = 0 at its end
(lift-off). Phase 2a (on the rear wheels, models.wheelie.phase2): from φ = φ0, φ̇ = 0 with θ, θ̇
continuous, the casters above the lower ground (φ ≤ φ0) and short of the face (x_c + r_c ≤ x_face),
until their leading point reaches the face (x_c + r_c = x_face) with the lowest point at or above
h + clearance. Phase 2b (the casters over the face): the lowest point ≥ h + clearance at every
collocation point, until the caster axle is r_c past the face (x_c ≥ x_face + r_c: the whole caster
above the curb's top), where |φ̇| ≤ ``phi_dot_final_max``: the chair ends with its casters held
above the curb, ready to be set down on it, and not pitching fast. (Ending in balance instead would
need the chair to travel on until it stops, far beyond the curb.) The rear wheels stay on the lower
ground: with L > R + r_c they are still short of the face when the manoeuvre ends
(``rear_wheel_gap``).

Objective 'effort': ∫τ² over the three phases; 'peak': s² + w·∫τ² with |τ| ≤ s everywhere (an
epigraph variable, w = ``peak_effort_weight``); 'height': the highest curb the ascent can clear, h a
decision variable in [0, ``curb_height``] maximised under the same constraints
(−h/HEIGHT_UNIT + EFFORT_TIE·∫τ²: the small effort term picks one manoeuvre where several reach the
same h). That is the frontier of feasibility in h, not a verdict: whether the chair is then caught
(``curb_recovery``) and the rear wheels follow (``rear_climb_after``) is replayed after an ascent.
Bounds: |τ| ≤ torque_max, |φ̈| ≤ phi_ddot_max on the rear wheels, each duration ≥ phase_min, t1 + t2a + t2b ≤ tf_max, and θ̇ ≥ 0 at every node
and at every collocation point between them unless ``allow_reverse`` (the chair does not back up to
make room before the curb).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import ClassVar, Literal

import casadi as ca
import numpy as np
import pandas as pd
from pydantic import Field

from wheeliekit.models import PARAM_NAMES, WheelieBody, compose
from wheeliekit.models.caster_geometry import caster_position
from wheeliekit.models.wheelie import (PHASE1_STATES, PHASE2_STATES, SIGN_SMOOTHING, front_normal_force,
                                       rear_contact_forces, rear_contact_forces_phase1, rear_traction,
                                       phase1, phase2, phase2_energy)
from wheeliekit.ocp.core import (CollocationOptions, ConstraintRows, OcpResult, call_ipopt, constraint_bounds,
                                 ipopt_options, ipopt_solver)
from wheeliekit.ocp.transcription import transcribe
from wheeliekit.params.validation import validated
from wheeliekit.params.wheelie import WheelieParams
from wheeliekit.sim.codegen import native_kernels

CURB_TRAJECTORY_COLUMNS = {
    "t": ("s", "time from the start of the run-up"),
    "phase": ("-", "1: four wheels down, 2: on the rear wheels short of the face, 3: casters over the face"),
    "phi": ("rad", "upper-body angle from the vertical, forward > 0 (φ0 with four wheels down)"),
    "dphi": ("rad/s", "upper-body angular velocity"),
    "theta": ("rad", "rear wheel angle from the start, forward > 0"),
    "dtheta": ("rad/s", "rear wheel angular velocity"),
    "tau": ("N·m", "rear wheel torque (both motors together)"),
    "N_f": ("N", "casters' normal force (phase 1; NaN on the rear wheels)"),
    "ddphi": ("rad/s²", "upper-body angular acceleration (0 on four wheels)"),
    "caster_x": ("m", "caster axle, horizontal, from the curb face (< 0 before it)"),
    "caster_front": ("m", "casters' leading point, horizontal, from the curb face"),
    "caster_bottom": ("m", "casters' lowest point above the lower ground"),
    "traction": ("-", "F_t / N at the rear wheels: the ground's tangential over its normal force there, + forward "
                      "(models.wheelie.rear_contact_forces, _phase1 on four wheels)"),
}
CURB_CONTROLS = ("tau",)
PHASES = (1, 2, 3)  # run-up, on the rear wheels short of the face, over the face
SOLUTION_FIELDS = ("J", "objective_value", "peak_torque", "peak_torque_time", "t_final", "liftoff_time",
                   "time_at_face", "clearance_min", "clearance_at_face", "phi_dot_final",
                   "rear_wheel_gap", "peak_traction_ratio")
# Infeasibility, as IPOPT reports it: the statuses at which the bisection calls a bound too small.
# Options that enter only the NLP's parameters and bounds: a problem differing in these alone
# shares the transcribed solver (CurbProblem.variant).
BOUND_FIELDS = frozenset({"curb_height", "curb_distance", "clearance", "approach_speed", "torque_max",
                          "phi_dot_final_max", "phase_min", "tf_max", "allow_reverse", "phi_ddot_max",
                          "end_before_balance", "friction"})
RECOVERY_ROLLBACK = 0.3  # m: the roll-back a recovery after the curb may take (the casters are r_c past the face)
HEIGHT_UNIT = 0.01  # m: the 'height' objective counts h in these units (one per cm) ...
EFFORT_TIE = 1e-5  # 1/(N²·s): ... against this weight on ∫τ² (1,000 N²·s is worth 0.1 mm of h)
GUESS_HEIGHT = 0.03  # m: the curb the 'height' objective's default start is shaped for


class CurbOptions(CollocationOptions):
    """The curb problem's options (SI): the curb, the start, the objective and the phases' meshes,
    beside CollocationOptions' (``nodes`` is the mesh of each phase on the rear wheels, ``tf_max``
    bounds the whole manoeuvre, ``torque_max`` |τ| everywhere, ``phi_ddot_max`` |φ̈| on the rear
    wheels; the durations are always free, so ``free_tf`` and ``tf_min`` are not used)."""

    nodes: int = Field(40, ge=4, le=2000, description="mesh intervals of each phase on the rear wheels")
    nodes_phase1: int = Field(30, ge=2, le=2000, description="mesh intervals of the run-up")
    curb_height: float = Field(0.10, ge=0.0, le=0.5, description="curb height h [m]")
    curb_distance: float = Field(0.5, gt=0.0, le=20.0, description=(
        "gap d between the casters' leading point and the curb face at the start [m]"))
    clearance: float = Field(0.02, ge=0.0, le=0.3, description=(
        "least height of the casters' lowest point above the curb top over the face [m]"))
    approach_speed: float = Field(0.0, ge=0.0, le=5.0, description="speed at the start of the run-up [m/s]")
    objective: Literal["effort", "peak", "height"] = Field("effort", description=(
        "minimise ∫τ² or the peak |τ|, or maximise the curb height h ≤ curb_height"))
    peak_effort_weight: float = Field(0.01, ge=0.0, le=100.0,
                                      description="weight on ∫τ² beside s² in the peak objective [1/s]")
    phi_dot_final_max: float = Field(1.0, gt=0.0, le=20.0, description=(
        "|φ̇| bound when the casters are past the face [rad/s]"))
    allow_reverse: bool = Field(False, description=(
        "let the chair roll backwards (θ̇ < 0) to make room before the curb; off: θ̇ ≥ 0 at every node"))
    end_before_balance: bool = Field(True, description=(
        "end at or before the balance pitch, φ(tf) ≥ 0 (the centre of mass not behind the axle): a chair "
        "ending pitched back past it must roll back to be caught, off the curb"))
    phase_min: float = Field(0.02, ge=0.0, le=1.0, description=(
        "lower bound on each phase's duration [s]"))
    friction: float | None = Field(None, gt=0.0, le=2.0, description=(
        "ground friction coefficient μ: |F_t| ≤ μ·N at the rear wheels at every sample of the three phases "
        "(None: not a constraint; the peak traction ratio is reported either way)"))


@dataclass(frozen=True, kw_only=True)
class CurbResult(OcpResult):
    """Outcome of one curb solve (and OcpResult's status, message, trajectory, …); a failure keeps
    IPOPT's status and its last iterate (``to_dict`` then gives SOLUTION_FIELDS as None and the raw
    values under ``last_iterate``)."""

    SOLUTION_FIELDS: ClassVar[tuple[str, ...]] = SOLUTION_FIELDS

    J: float
    """∫τ² over the whole manoeuvre [N²·s]."""
    objective_value: float
    """The minimised objective (effort: ∫τ² [N²·s]; peak: s² [N²·m²] + w·∫τ² [N²·s])."""
    peak_torque: float
    """Largest |τ| [N·m]."""
    peak_torque_time: float
    """When |τ| is largest, from the start of the run-up [s]."""
    t_final: float
    """Duration of the whole manoeuvre, t1 + t2a + t2b [s]."""
    liftoff_time: float
    """The run-up's duration t1 (N_f = 0 at its end) [s]."""
    time_at_face: float
    """When the casters' leading point reaches the face [s]."""
    clearance_min: float
    """Smallest height of the casters' lowest point above the curb top while they pass
    over the face [m]."""
    clearance_at_face: float
    """The same when the leading point reaches the face [m]."""
    phi_dot_final: float
    """φ̇ at the end [rad/s]."""
    rear_wheel_gap: float
    """Rear wheels' leading point short of the face at the end [m] (> 0: they are still
    on the lower ground)."""
    curb_height: float
    """Curb height h [m] (the 'height' objective: the highest it found)."""
    curb_distance: float
    """Gap d between the casters' leading point and the face at the start [m]."""
    clearance: float
    """Least height required of the casters' lowest point above the curb top [m]."""
    approach_speed: float
    """Speed at the start of the run-up [m/s]."""
    torque_max: float | None
    """The |τ| bound solved with (None: unbounded) [N·m]."""
    face_x: float
    """The face from the rear axle's start, x_face = L + r_c + d [m]."""
    phi0: float
    """Upper-body angle φ0 with four wheels down [rad]."""
    caster_radius: float
    """Caster radius r_c [m]."""
    params: dict
    """Phase-2 coefficients used, named as in eqs 34/38 (SI)."""
    energy: dict
    """Energy balance along the optimum (``energy_balance``) [J]."""
    nodes_phase1: int
    """Mesh intervals of the run-up [-]."""
    peak_traction_ratio: float = float("nan")
    """Largest |F_t|/N at the rear wheels over the samples, run-up included [-]: the friction the
    ascent needs (reported, not bounded)."""
    nlp_solution: dict | None = field(default=None, repr=False, compare=False)
    """The NLP's primal and dual solution {x, lam_x, lam_g} (arrays), for warm starts;
    not in ``to_dict``."""

    def to_dict(self) -> dict:
        """The result's numbers, the curb, the parameters and options; a failed solve has None for
        each of SOLUTION_FIELDS and their raw values under ``last_iterate``."""
        keys = (*SOLUTION_FIELDS, "curb_height", "curb_distance", "clearance", "approach_speed",
                "torque_max", "face_x", "phi0", "caster_radius", "nodes_phase1")
        out = self.solution_dict(keys)
        return {**out, "energy": self.energy if self.success else None, "params": self.params,
                "options": self.options}


def face_position(body: WheelieBody, caster_radius: float, curb_distance: float) -> float:
    """The curb face's x [m] from the rear axle's start: the casters' leading point at
    the start, L + r_c (``body``'s wheelbase L, ``caster_radius`` r_c [m]), plus the gap
    d = ``curb_distance`` [m]."""
    return body.wheelbase + caster_radius + curb_distance


def lift_angle(body: WheelieBody, caster_radius: float, height: float) -> float:
    """The frame angle φ [rad] of ``body`` at which its casters' lowest point (casters
    of radius ``caster_radius`` [m]) is ``height`` [m] above the lower ground (nose up
    from φ0); φ0 − π/2 if the frame cannot lift them that high."""
    def bottom(a):
        return caster_position(body.phi0 - a, 0.0, body.phi0, body.R, body.wheelbase, caster_radius)[1] \
            - caster_radius - height
    if height <= 0.0:
        return body.phi0
    top = float(np.arctan2(body.wheelbase, body.R - caster_radius))  # the highest the casters get
    if bottom(top) < 0.0:
        return body.phi0 - np.pi / 2
    from scipy.optimize import brentq

    return body.phi0 - brentq(bottom, 0.0, top)


class CurbProblem:
    """The transcribed three-phase NLP for one set of options; solve it for any body, and any
    torque bound (the structure does not depend on it)."""

    def __init__(self, options: CurbOptions | None = None):
        self.options = o = options or CurbOptions()
        p = ca.SX.sym("p", len(PARAM_NAMES))
        # geometry: φ0, L, r_c, the face's x, the least caster height over it (h + clearance)
        q = ca.SX.sym("q", 5)
        phi0, L, r_c, face, lowest = q[0], q[1], q[2], q[3], q[4]
        self._height = height = o.objective == "height"
        hv = ca.SX.sym("h")  # the curb height, a variable with the 'height' objective (q[4] the clearance)
        if height:
            lowest = lowest + hv
        R = p[PARAM_NAMES.index("R")]
        zero_w = ca.DM.zeros(2)
        ph1, ph2, fn = phase1(), phase2(), front_normal_force()
        t1, t2a, t2b = ca.SX.sym("t1"), ca.SX.sym("t2a"), ca.SX.sym("t2b")

        def f1(x, u):
            return ph1(x, u, p, zero_w)

        def f2(x, u):
            return ph2(x, u, p, zero_w)

        def caster(x):
            return caster_position(x[0], x[2], phi0, R, L, r_c)

        c1 = transcribe(o.method, f1, len(PHASE1_STATES), 1, o.nodes_phase1, t1, radau_degree=o.radau_degree)
        ca_ = transcribe(o.method, f2, len(PHASE2_STATES), 1, o.nodes, t2a, radau_degree=o.radau_degree)
        cb = transcribe(o.method, f2, len(PHASE2_STATES), 1, o.nodes, t2b, radau_degree=o.radau_degree)
        self._cols = (c1, ca_, cb)
        s1, sa, sb = c1.samples(), ca_.samples(), cb.samples()
        s = ca.SX.sym("s")
        w = [c1.variables(), ca_.variables(), cb.variables(), t1, t2a, t2b]
        if o.objective == "peak":
            w.append(s)
        if height:
            w.append(hv)
        w = ca.vertcat(*w)

        blocks = ConstraintRows()  # the order of g; bounds are filled per solve
        add = blocks.add

        add("defects", [*c1.defects, *ca_.defects, *cb.defects])
        add("liftoff_junction", [ca_.X[0][2:] - c1.X[-1]])
        add("face_junction", [cb.X[0] - ca_.X[-1]])
        add("N_f", [fn(x, u, p, zero_w, phi0, L) for x, u, _ in s1[:-1]])
        add("liftoff", [fn(s1[-1][0], s1[-1][1], p, zero_w, phi0, L)])
        ids_a = {id(x) for x in ca_.X}
        add("phi", [x[0] - phi0 for x, _, _ in sa if id(x) not in ids_a])  # φ ≤ φ0 off the nodes
        # θ̇ ≥ 0 off the nodes too (at the nodes it is a bound): no roll-back inside an interval
        off_nodes = [(smp, {id(x) for x in col.X}) for smp, col in ((s1, c1), (sa, ca_), (sb, cb))]
        add("ahead", [x[-1] for smp, ids in off_nodes for x, _, _ in smp if id(x) not in ids])
        add("short_of_face", [caster(x)[0] + r_c - face for x, _, _ in sa[:-1]])  # the last is at_face
        xa = ca_.X[-1]
        add("at_face", [caster(xa)[0] + r_c - face])
        add("over_face", [caster(x)[1] - r_c - lowest for x, _, _ in sb])
        xb = cb.X[-1]
        add("past_face", [caster(xb)[0] - face - r_c])
        add("rear_short_of_face", [R * x[2] + R - face for x, _, _ in sb])  # the rear wheels stay below
        add("total_time", [t1 + t2a + t2b])
        ddphi = [f2(x, u)[1] for x, u, _ in (*sa, *sb)]
        add("ddphi", ddphi if o.phi_ddot_max is not None else [])
        if o.friction is not None:  # F_t/N at the rear wheels, on four wheels and on the rear wheels
            contact1, contact2 = rear_contact_forces_phase1(), rear_contact_forces()
            forces = ([contact1(x, u, p, zero_w, phi0, L) for x, u, _ in s1]
                      + [contact2(x, u, p, zero_w) for x, u, _ in (*sa, *sb)])
            add("traction", [F / N for F, N in forces])
        taus = [u[0] for _, u, _ in (*s1, *sa, *sb)]
        add("peak", [t - s for t in taus] + [t + s for t in taus] if o.objective == "peak" else [])
        self._sizes = blocks.sizes

        def effort_of(col, T):
            return col.integral(lambda x, u: u[0] ** 2, T)

        effort = effort_of(c1, t1) + effort_of(ca_, t2a) + effort_of(cb, t2b)
        J = {"effort": effort, "peak": s ** 2 + o.peak_effort_weight * effort,
             "height": -hv / HEIGHT_UNIT + EFFORT_TIE * effort}[o.objective]
        weight = {"effort": 1.0, "peak": o.peak_effort_weight, "height": EFFORT_TIE}[o.objective]
        cost = [weight * term for col, T in ((c1, t1), (ca_, t2a), (cb, t2b))
                for term in col.integral_terms(lambda x, u: u[0] ** 2, T)]
        pq = ca.vertcat(p, q)
        staged = blocks.staged(w, pq)
        staged.add_cost({"effort": cost, "peak": [s ** 2, *cost], "height": [-hv / HEIGHT_UNIT, *cost]}[o.objective])
        nlp, derivatives = staged.build(compile_as=("curb_height" if height else "curb") if native_kernels() else None)
        self._solver = ipopt_solver("curb", nlp, ipopt_options(o.tol, o.max_iter), **derivatives)
        rows = []
        for x, u, _ in s1:
            x4 = ca.vertcat(phi0, 0, x)
            cx, cy = caster(x4)
            rows.append(ca.vertcat(x4, u[0], fn(x, u, p, zero_w, phi0, L), 0, cx - face, cx + r_c - face, cy - r_c))
        for x, u, _ in (*sa, *sb):
            cx, cy = caster(x)
            rows.append(ca.vertcat(x, u[0], np.nan, f2(x, u)[1], cx - face, cx + r_c - face, cy - r_c))
        self._samples_fn = ca.Function("samples", [w, pq], [ca.horzcat(*rows), effort, J, t1, t2a, t2b,
                                                            hv if height else ca.SX(0.0)])
        self._times = tuple(np.array([t for _, _, t in smp]) for smp in (s1, sa, sb))
        self._weights = tuple(c.weights for c in self._cols)
        self._skip = tuple(len(smp) - len(c.weights) for smp, c in zip((s1, sa, sb), self._cols))
        self.n_vars = w.numel()

    def variant(self, **changes) -> "CurbProblem":
        """This problem with other options: the same transcribed solver when only BOUND_FIELDS
        change (the curb, the start, the bounds; milliseconds), a new build otherwise."""
        options = validated(CurbOptions, {**self.options.model_dump(), **changes})
        if (not set(changes) <= BOUND_FIELDS or (self.options.phi_ddot_max is None) != (options.phi_ddot_max is None)
                or (self.options.friction is None) != (options.friction is None)):
            return CurbProblem(options)
        twin = copy.copy(self)
        twin.options = options
        return twin

    def height_problem(self, high: float) -> "CurbProblem":
        """This problem with the 'height' objective, h ≤ ``high`` [m] (built once per problem and
        shared by its variants; FRONTIER_MAX_ITER iterations)."""
        twin = getattr(self, "_height_twin", None)
        if twin is None:
            twin = CurbProblem(validated(CurbOptions, {**self.options.model_dump(), "objective": "height",
                                                       "curb_height": high, "max_iter": FRONTIER_MAX_ITER}))
            self._height_twin = twin
        return twin.variant(**{k: v for k, v in self.options.model_dump().items()
                               if k in BOUND_FIELDS and k != "curb_height"}, curb_height=high)

    # -- geometry, bounds and guesses --------------------------------------------------------
    def _geometry(self, body: WheelieBody, caster_radius: float) -> list[float]:
        o = self.options
        return [body.phi0, body.wheelbase, caster_radius, face_position(body, caster_radius, o.curb_distance),
                o.clearance + (0.0 if self._height else o.curb_height)]

    def _bounds(self, body: WheelieBody, torque_max: float | None):
        o, inf = self.options, np.inf
        c1, ca_, cb = self._cols
        n1, na, nb = len(c1.X), len(ca_.X), len(cb.X)
        lx1, ux1 = np.full(2 * n1, -inf), np.full(2 * n1, inf)
        ahead = -inf if o.allow_reverse else 0.0  # the least θ̇ at the nodes
        lx1[1::2] = ahead
        lx1[:2] = ux1[:2] = [0.0, o.approach_speed / body.R]
        lxa, uxa = np.tile([-inf, -inf, -inf, ahead], na), np.tile([body.phi0, inf, inf, inf], na)
        lxa[:2] = uxa[:2] = [body.phi0, 0.0]
        lxb, uxb = np.tile([-inf, -inf, -inf, ahead], nb), np.full(4 * nb, inf)
        lxb[-3], uxb[-3] = -o.phi_dot_final_max, o.phi_dot_final_max
        if o.end_before_balance:  # level ground: the balance pitch is φ = 0
            lxb[-4] = 0.0
        tmax = torque_max if torque_max is not None else inf

        def torques(col):
            return np.full(len(col.U), -tmax), np.full(len(col.U), tmax)

        (lu1, uu1), (lua, uua), (lub, uub) = torques(c1), torques(ca_), torques(cb)
        lbx = [lx1, lu1, lxa, lua, lxb, lub, [o.phase_min] * 3]
        ubx = [ux1, uu1, uxa, uua, uxb, uub, [o.tf_max] * 3]
        if o.objective == "peak":
            lbx.append([0.0]), ubx.append([inf])
        if self._height:
            lbx.append([0.0]), ubx.append([o.curb_height])
        rows = {"defects": (0, 0), "liftoff_junction": (0, 0), "face_junction": (0, 0), "N_f": (0, inf),
                "ahead": (ahead, inf),
                "liftoff": (0, 0), "phi": (-inf, 0), "short_of_face": (-inf, 0), "at_face": (0, 0),
                "over_face": (0, inf), "past_face": (0, inf), "rear_short_of_face": (-inf, 0), "total_time": (0, o.tf_max),
                "ddphi": (-(o.phi_ddot_max or inf), o.phi_ddot_max or inf),
                "traction": (-(o.friction or inf), o.friction or inf)}
        lbg, ubg = constraint_bounds(self._sizes, rows)
        return np.concatenate(lbx), np.concatenate(ubx), lbg, ubg

    def _guess(self, body: WheelieBody, caster_radius: float, torque_max: float | None) -> np.ndarray:
        """A run-up of 0.3 s at the lift-off torque, the frame pitched linearly to the angle that
        lifts the casters 3 cm above h + clearance by the face, held there over it (the 'height'
        objective: shaped for h = GUESS_HEIGHT)."""
        o = self.options
        c1, ca_, cb = self._cols
        R, L, r_c = body.R, body.wheelbase, caster_radius
        face = face_position(body, r_c, o.curb_distance)
        h = min(GUESS_HEIGHT, o.curb_height) if self._height else o.curb_height
        phi_up = max(lift_angle(body, r_c, h + o.clearance + 0.03), body.phi0 - 1.2)
        xc_up, _ = caster_position(phi_up, 0.0, body.phi0, R, L, r_c)
        theta_face = (face - r_c - xc_up) / R  # the leading point at the face with φ = φ_up
        theta_end = theta_face + 2 * r_c / R + 0.02 / R
        t1, ta = 0.3, 0.6
        tb = 0.3
        v0 = o.approach_speed / R
        theta_lift = v0 * t1
        th_a = max(theta_face, theta_lift + 0.01)
        wa = (th_a - theta_lift) / ta
        x1 = np.column_stack([theta_lift * c1.x_time, np.full(len(c1.X), 0.5 * (v0 + wa))])
        xa = np.column_stack([body.phi0 + (phi_up - body.phi0) * ca_.x_time,
                              np.full(len(ca_.X), (phi_up - body.phi0) / ta),
                              theta_lift + (th_a - theta_lift) * ca_.x_time, np.full(len(ca_.X), wa)])
        wb = (theta_end - th_a) / tb
        xb = np.column_stack([np.full(len(cb.X), phi_up), np.zeros(len(cb.X)),
                              th_a + (theta_end - th_a) * cb.x_time, np.full(len(cb.X), wb)])
        tau0 = 45.0 if torque_max is None else min(45.0, torque_max)
        guess = [x1.ravel(), np.full(len(c1.U), tau0), xa.ravel(), np.full(len(ca_.U), tau0),
                 xb.ravel(), np.full(len(cb.U), 0.0), [t1, ta, tb]]
        if o.objective == "peak":
            guess.append([tau0])
        if self._height:
            guess.append([h])
        return np.concatenate(guess)

    # -- solve -----------------------------------------------------------------------------
    def solve(self, target: WheelieParams | WheelieBody, caster_radius: float | None = None,
              torque_max: float | None = ..., warm_start: CurbResult | None = None) -> CurbResult:
        """Solve for ``target``, a parameter set or a composed body (then
        ``caster_radius`` [m] is needed; a parameter set gives its chair's);
        ``torque_max`` [N·m] replaces the options' bound (None: unbounded). A converged
        ``warm_start`` of this problem starts IPOPT from its solution. Failures come
        back as a result."""
        if isinstance(target, WheelieParams):
            body, r_c = compose(target), target.chair.caster_radius
        else:
            body, r_c = target, caster_radius
            if r_c is None:
                raise TypeError("a composed body needs caster_radius [m]")
        tmax = self.options.torque_max if torque_max is ... else torque_max
        lbx, ubx, lbg, ubg = self._bounds(body, tmax)
        pq = [*body.to_vector(), *self._geometry(body, r_c)]
        if warm_start is not None and warm_start.nlp_solution is not None \
                and len(warm_start.nlp_solution["x"]) == self.n_vars:
            x0 = np.array(warm_start.nlp_solution["x"], dtype=float)
        else:
            x0 = self._guess(body, r_c, tmax)
        x0 = np.clip(x0, lbx, ubx)
        run = call_ipopt(self._solver, x0, lbx, ubx, lbg, ubg, pq)
        return self._result(body, r_c, tmax, pq, run)

    def _result(self, body, r_c, tmax, pq, run) -> CurbResult:
        o = self.options
        rows, effort, obj, t1, ta, tb, h = (np.asarray(v) for v in self._samples_fn(run.w, pq))
        t1, ta, tb = t1.item(), ta.item(), tb.item()
        h = h.item() if self._height else o.curb_height
        s1, sa, sb = self._times
        t = np.concatenate([s1 * t1, t1 + sa * ta, t1 + ta + sb * tb])
        phase = np.concatenate([np.full(len(s), k) for k, s in zip(PHASES, self._times)])
        names = [*PHASE2_STATES, "tau", "N_f", "ddphi", "caster_x", "caster_front", "caster_bottom"]
        traj = pd.DataFrame({"t": t, "phase": phase, **{c: rows[i] for i, c in enumerate(names)}})
        traj["traction"] = _traction(traj, body)
        traj = traj[list(CURB_TRAJECTORY_COLUMNS)]
        tau = traj["tau"].to_numpy()
        k = int(np.nanargmax(np.abs(tau)))
        over = traj[traj["phase"] == 3]
        face = pq[-2]
        last = traj.iloc[-1]
        rear_front = body.R * last["theta"] + body.R
        integral = self._quadrature((t1, ta, tb))
        return CurbResult(
            J=effort.item(), objective_value=obj.item(), peak_torque=float(abs(tau[k])),
            peak_torque_time=float(t[k]), t_final=t1 + ta + tb, liftoff_time=t1, time_at_face=t1 + ta,
            clearance_min=float(over["caster_bottom"].min() - h),
            clearance_at_face=float(over["caster_bottom"].iloc[0] - h),
            phi_dot_final=float(last["dphi"]), rear_wheel_gap=float(face - rear_front),
            curb_height=h, curb_distance=o.curb_distance, clearance=o.clearance,
            approach_speed=o.approach_speed, torque_max=tmax, face_x=float(face), phi0=body.phi0,
            caster_radius=r_c, params=body.coefficients(), energy=energy_balance(traj, body, integral),
            nodes_phase1=o.nodes_phase1, peak_traction_ratio=float(np.nanmax(np.abs(traj["traction"]))),
            status=run.status, success=run.success, message=run.message,
            method=o.method, nodes=o.nodes, solve_time_s=run.elapsed_s, iterations=run.iterations,
            options=o.model_dump(), trajectory=traj, nlp_solution=run.solution)

    def _quadrature(self, durations):
        """∫ v dt over the three phases of a column v sampled as the trajectory, by the
        transcription's own quadrature (LGR: t = 0 of each phase is a sample, not a quadrature point)."""
        sizes = [len(s) for s in self._times]
        starts = np.cumsum([0, *sizes[:-1]])

        def integral(values) -> float:
            v = np.asarray(values, dtype=float)
            return float(sum(wts * T @ v[a + skip:a + n] for wts, T, a, n, skip
                             in zip(self._weights, durations, starts, sizes, self._skip)))

        return integral


def _traction(traj: pd.DataFrame, body: WheelieBody) -> np.ndarray:
    """F_t/N at the rear wheels at each sample of a curb trajectory (CURB_TRAJECTORY_COLUMNS) of
    ``body``: on four wheels ``rear_contact_forces_phase1``, on the rear wheels ``rear_contact_forces``."""
    p, out = body.to_vector(), np.empty(len(traj))
    four = (traj["phase"] == 1).to_numpy()
    if four.any():
        rows = traj[four]
        F, N = (np.asarray(v).ravel() for v in rear_contact_forces_phase1().map(int(four.sum()))(
            rows[["theta", "dtheta"]].to_numpy().T, rows["tau"].to_numpy()[None, :], p, [0.0, 0.0],
            body.phi0, body.wheelbase))
        out[four] = F / N
    rear = traj[~four]
    out[~four] = rear_traction(rear[list(PHASE2_STATES)].to_numpy(), rear["tau"].to_numpy(), p)
    return out


def energy_balance(traj: pd.DataFrame, body: WheelieBody, integral) -> dict:
    """The motor's and the resistances' work along the manoeuvre ``traj``
    (CURB_TRAJECTORY_COLUMNS) of ``body`` beside the change of T + V [J]; ``integral``
    maps a column sampled as ``traj`` to its ∫ dt by the transcription's quadrature.

    The motor's generalised forces are +τ on θ and −τ on φ (eq 38: wheel against frame), so its power
    is τ·(θ̇ − φ̇); rolling resistance (eq 43) takes f_w·M·g·R·θ̇ (smoothed sign) and, on four wheels,
    air drag (eq 44) its share. E = models.wheelie.phase2_energy, which on four wheels (φ = φ0,
    φ̇ = 0) is the run-up's energy when the casters have no spin inertia. ``residual`` = ΔE − Σ work:
    zero for an exact solution of the dynamics, the collocation error otherwise."""
    pv = body.to_vector()
    th, dth, dphi = (traj[c].to_numpy() for c in ("theta", "dtheta", "dphi"))
    one = traj["phase"].to_numpy() == 1
    mass = np.where(one, body.M_total, body.Mc + body.Mr)
    rolling = body.f_w * mass * body.g * np.tanh(dth / SIGN_SMOOTHING) * body.R * dth
    v = body.R * dth
    drag = np.where(one, body.drag_factor * v * np.abs(v) * body.R * dth, 0.0)
    motor = integral(traj["tau"].to_numpy() * (dth - dphi))
    resistance = -integral(rolling + drag)
    energy = phase2_energy()

    def E(i: int) -> float:
        row = traj.iloc[i]
        return float(energy([row.phi, row.dphi, row.theta, row.dtheta], pv))

    delta = E(len(traj) - 1) - E(0)
    return {"delta_E": delta, "motor_work": motor, "resistance_work": resistance,
            "residual": delta - motor - resistance}


@dataclass(frozen=True)
class MotorBound:
    """The smallest torque bound that carries the casters over the curb, from a
    bisection: the bound ``torque_max`` [N·m] (None if even ``high`` cannot), the
    bracket searched, ``low`` to ``high`` [N·m], the ``solves`` it took and the
    ``result`` at the bound found (None if none)."""

    torque_max: float | None
    low: float
    high: float
    solves: int
    result: CurbResult | None = field(repr=False, default=None)

    def to_dict(self) -> dict:
        """The bound found [N·m] (None: none up to ``high``), the bracket [N·m] and the solves."""
        return {"torque_max": self.torque_max, "low": self.low, "high": self.high, "solves": self.solves}


def smallest_motor_for_curb(target: WheelieParams | WheelieBody, options: CurbOptions | dict | None = None,
                            low: float = 0.0, high: float = 300.0, tol: float = 0.5,
                            caster_radius: float | None = None,
                            problem: CurbProblem | None = None) -> MotorBound:
    """The smallest |τ| bound [N·m] from ``low`` to ``high`` [N·m] at which the curb
    problem solves for ``target`` (a parameter set, or a composed body with its
    ``caster_radius`` [m]), by bisection over torque_max to ``tol`` [N·m] (one solve
    each, warm-started from the last feasible one). The ``options``' (CurbOptions or a
    dict of their fields) own torque_max, when set and infeasible, raises ``low`` to it;
    a built ``problem`` is used instead of building one from ``options``. A bound is
    feasible when IPOPT converges; an infeasible or failed solve counts as too small.
    Returns a MotorBound."""
    if isinstance(options, dict):
        options = validated(CurbOptions, options)
    problem = problem or CurbProblem(options)
    solves = 0

    def attempt(bound, warm=None):
        nonlocal solves
        solves += 1
        return problem.solve(target, caster_radius, torque_max=bound, warm_start=warm)

    given, best = problem.options.torque_max, None
    if given is not None and low < given < high:
        first = attempt(given)
        if first.success:
            high, best = given, first
        else:
            low = given
    if best is None:
        best = attempt(high)
        if not best.success:
            return MotorBound(None, low, high, solves, None)
    lo, hi = low, high
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        run = attempt(mid, best)
        if not run.success:  # a warm start can stall where a fresh one converges
            run = attempt(mid)
        if run.success:
            hi, best = mid, run
        else:
            lo = mid
    return MotorBound(hi, low, high, solves, best)


@dataclass(frozen=True)
class CurbRecovery:
    """What a balancing law makes of a curb ascent's end state (``curb_recovery``)."""

    recovered: bool
    """The chair comes to rest on its rear wheels, or sets its casters down on the curb's top, without a
    fall and rolling back at most the allowed distance."""
    reason: str
    """"balanced at rest", "set down on the curb", or why not: "fall", "rollback", "casters down off the
    curb", "not at rest"."""
    rollback: float
    """Largest roll-back after the end [m]."""
    t_end: float
    """When the continuation ended (rest at the horizon, the casters down, a fall) [s after the ascent]."""
    peak_torque: float
    """Largest |τ| of the continuation [N·m] (at most the bound)."""

    def to_dict(self) -> dict:
        """Every field (SI)."""
        return dict(self.__dict__)


def curb_recovery(result: CurbResult, target: WheelieParams | WheelieBody, torque_max: float | None,
                  rollback_max: float = RECOVERY_ROLLBACK, horizon: float = 6.0) -> CurbRecovery:
    """Continue the curb ascent ``result`` for ``target`` from its end state with the paper's balancing
    law (seed 000 §3.2, K = PAPER_K on (φ, φ̇, θ̇) with θ̇_r = 0: brake to rest) saturated at ``torque_max``
    [N·m] (``sim.recovery.recover``, ``horizon`` [s]): recovered when the chair comes to rest on its rear
    wheels or sets its casters down on the curb's top (the caster axle past the face), with no fall and
    at most ``rollback_max`` [m] of roll-back. Returns a CurbRecovery."""
    from wheeliekit.control.state_feedback import StateFeedback
    from wheeliekit.control.wheelie import PAPER_K
    from wheeliekit.sim.recovery import recover

    body = compose(target) if isinstance(target, WheelieParams) else target
    end = result.to_frame().iloc[-1]
    r_c, face, h = result.caster_radius, result.face_x, result.curb_height

    def caster(x):
        return caster_position(x[0], x[2], body.phi0, body.R, body.wheelbase, r_c)

    def landed(x):  # the casters' height over what is below them: the curb's top or the lower ground
        xc, yc = caster(x)
        return yc - r_c - (h if xc + r_c >= face else 0.0)

    law = StateFeedback(PAPER_K, torque_max=torque_max, name="paper")
    run = recover(body, [end["phi"], end["dphi"], end["theta"], end["dtheta"]], law, horizon, landed=landed)
    last = run.frame.iloc[-1]
    if run.outcome == "fall":
        reason = "fall"
    elif run.rollback > rollback_max:
        reason = "rollback"
    elif run.outcome == "landed":
        reason = "set down on the curb" if caster([last["phi"], 0, last["theta"], 0])[0] >= face else \
            "casters down off the curb"
    elif run.outcome == "rest":
        reason = "balanced at rest"
    else:
        reason = "not at rest"
    return CurbRecovery(reason in ("balanced at rest", "set down on the curb"), reason, run.rollback, run.t_end,
                        run.peak_torque)


def rear_climb_after(result: CurbResult, target: WheelieParams | WheelieBody, torque_max: float | None,
                     push_torque: float = 0.0):
    """The rear wheels' climb (``sim.rear_climb.rear_climb``) after the curb ascent ``result`` for
    ``target``: the casters set down on the curb's top where the ascent ends (the drop of at least the
    clearance is not modelled: neither the energy it gives nor the impact's loss), the rear axle where
    it ended and rolling at its speed R·θ̇(tf), then the motors at ``torque_max`` [N·m] (None: the
    ascent's own peak, the least it needed) plus the user's ``push_torque`` [N·m] on the hand rims.
    Returns a sim.rear_climb.RearClimb; a curb at or above the rear axle is not climbed (reason
    "above the axle")."""
    from wheeliekit.sim.rear_climb import RearClimb, rear_climb

    body = compose(target) if isinstance(target, WheelieParams) else target
    if not 0.0 < result.curb_height < body.R:
        none = result.curb_height <= 0.0
        return RearClimb(none, "no curb" if none else "above the axle", *([np.nan] * 6), 0.0, pd.DataFrame())
    end = result.to_frame().iloc[-1]
    bound = result.peak_torque if torque_max is None else torque_max
    return rear_climb(body, result.caster_radius, result.curb_height, body.R * end["theta"] - result.face_x,
                      body.R * end["dtheta"], bound, push_torque)


def solve_curb(target: WheelieParams | WheelieBody, options: CurbOptions | dict | None = None,
               caster_radius: float | None = None) -> CurbResult:
    """The curb ascent for ``target`` (builds the problem, then solves it once).

    ``target``: a parameter set, or a composed body with its ``caster_radius`` [m];
    ``options``: CurbOptions or a dict of their fields (curb_height, curb_distance,
    clearance [m], approach_speed [m/s], torque_max [N·m], …). Returns a CurbResult (J
    [N²·s], peak_torque [N·m], the trajectory in SI units); a solver failure is a result
    too, with success False."""
    if isinstance(options, dict):
        options = validated(CurbOptions, options)
    return CurbProblem(options).solve(target, caster_radius)


GUESS_BRACKET = 0.02  # m: a guessed curb limit is first bracketed this far either side
FRONTIER_SLACK = 0.001  # m: a curb this far above the feasibility frontier is not solved: it cannot be cleared
FRONTIER_MAX_ITER = 500  # IPOPT iterations for the frontier (a warm start converges in tens)
INFEASIBLE = "Infeasible_Problem_Detected"


def feasibility_frontier(target: WheelieParams | WheelieBody, torque_max: float | None, problem: CurbProblem,
                         high: float = 0.25, caster_radius: float | None = None,
                         warm_start: CurbResult | None = None) -> CurbResult:
    """The highest curb [m] in [0, ``high``] whose ascent ``problem``'s constraints allow for ``target`` (a
    parameter set, or a composed body with its ``caster_radius`` [m]) with |τ| ≤ ``torque_max`` [N·m]: one
    solve of the problem with the 'height' objective (h a decision variable,
    maximised), started from ``warm_start`` (a neighbouring chair's frontier solve, solved or proved
    infeasible: its last iterate) and, when that neither converges nor proves the problem infeasible, from
    the default guess. Above it no curb can be cleared, so a search need not solve there; below it a curb
    may still not be mounted (the recovery and the rear wheels decide). Returns the CurbResult: solved
    (its curb_height the frontier), status Infeasible_Problem_Detected (no ascent clears even h = 0: the
    same certificate a bisection's solve at h = 0 gives), or another failure."""
    frontier = problem.height_problem(high)
    run = frontier.solve(target, caster_radius, torque_max=torque_max, warm_start=warm_start)
    if warm_start is not None and not run.success and run.status != INFEASIBLE:
        run = frontier.solve(target, caster_radius, torque_max=torque_max)
    return run


@dataclass(frozen=True)
class CurbLimit:
    """The highest curb [m] the casters are carried over with the torque bound
    ``torque_max`` [N·m] (None: unbounded), from a bisection over the curb's height:
    ``height`` (0 if not even ``low`` can), the bracket ``low`` to ``high`` [m], whether
    even the top was mounted (``censored``: the limit is at least ``high``), the
    ``solves`` it took and the ``result`` at the height found (None if none)."""

    height: float
    torque_max: float | None
    low: float
    high: float
    censored: bool
    solves: int
    result: CurbResult | None = field(repr=False, default=None)

    def to_dict(self) -> dict:
        """The height found [m], the bound [N·m], the bracket [m], censoring and the solves."""
        return {"max_curb": self.height, "torque_max": self.torque_max, "low": self.low, "high": self.high,
                "censored": self.censored, "solves": self.solves}


def largest_curb(target: WheelieParams | WheelieBody, torque_max: float | None,
                 options: CurbOptions | dict | None = None, low: float = 0.0, high: float = 0.25,
                 tol: float = 0.005, caster_radius: float | None = None,
                 problem: CurbProblem | None = None, guess: float | None = None,
                 recoverable: bool = True, whole_chair: bool = False, push_torque: float = 0.0,
                 frontier: float | None = None, solved: dict | None = None) -> CurbLimit:
    """The highest curb in [low, high] m the casters are carried over with |τ| ≤
    ``torque_max`` [N·m], from the options' start (``curb_distance``,
    ``approach_speed``), by bisection over ``curb_height`` to ``tol`` [m]: one solve
    each, warm-started from the last mounted one (then from the default guess when that
    stalls). An infeasible or failed solve counts as too high. With ``guess`` [m] (e.g.
    a neighbouring offset's limit) the bracket starts at guess ± GUESS_BRACKET.
    ``target``: a parameter set, or a composed body with its ``caster_radius`` [m];
    ``options``: CurbOptions or a dict of their fields; a built ``problem`` is used
    instead of building one from them. With ``recoverable`` a curb counts as mounted only when the
    ascent's end is recoverable too (``curb_recovery``: the paper's balancing law within the bound
    brings the chair to rest or sets its casters down on the curb, no fall, ≤ 0.3 m of roll-back).
    With ``whole_chair`` the rear wheels must climb it too (``rear_climb_after``: from the ascent's end,
    the motors at ``torque_max`` plus ``push_torque`` [N·m] from the user's hands). With ``frontier``
    [m] (``feasibility_frontier``) a curb more than FRONTIER_SLACK above it counts as too high without a
    solve. ``solved``: a dict shared by searches of the same chair, bound and options, that keeps each
    height's run and verdicts so that no height is solved or replayed twice. Returns a CurbLimit."""
    if isinstance(options, dict):
        options = validated(CurbOptions, options)
    base = problem or CurbProblem(options)
    solves = 0
    solved = {} if solved is None else solved

    def attempt(h, warm=None):
        nonlocal solves
        if frontier is not None and h > frontier + FRONTIER_SLACK:
            return None
        if float(h) in solved:
            return solved[float(h)]["run"]
        solves += 1
        run = base.variant(curb_height=float(h)).solve(target, caster_radius, torque_max=torque_max,
                                                        warm_start=warm)
        if not run.success and warm is not None:
            solves += 1
            run = base.variant(curb_height=float(h)).solve(target, caster_radius, torque_max=torque_max)
        solved[float(h)] = {"run": run}
        return run

    def verdict(run, name, judge):  # every run here is attempt's, kept in solved under its height
        entry = solved[float(run.curb_height)]
        if name not in entry:
            entry[name] = judge()
        return entry[name]

    def mounted(run) -> bool:
        return (run is not None and run.success
                and (not recoverable or verdict(run, "recovered",
                                                lambda: curb_recovery(run, target, torque_max).recovered))
                and (not whole_chair or verdict(run, "climbed", lambda: rear_climb_after(
                    run, target, torque_max, push_torque).mounted)))

    lo, hi, best = low, high, None
    if guess is not None and low < guess < high:
        near = attempt(guess)
        if mounted(near):
            lo, best = guess, near
            hi = min(high, guess + GUESS_BRACKET)
            above = attempt(hi, best)
            if mounted(above):
                lo, hi, best = hi, high, above
        else:
            hi = guess
            lo = max(low, guess - GUESS_BRACKET)
    if best is None:
        best = attempt(lo)
        if not mounted(best):
            if lo <= low:
                return CurbLimit(0.0, torque_max, low, high, False, solves, None)
            hi, lo = lo, low
            best = attempt(lo)
            if not mounted(best):
                return CurbLimit(0.0, torque_max, low, high, False, solves, None)
    if hi >= high:
        top = attempt(high, best)
        if mounted(top):
            return CurbLimit(high, torque_max, low, high, True, solves, top)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        run = attempt(mid, best)
        if mounted(run):
            lo, best = mid, run
        else:
            hi = mid
    return CurbLimit(lo, torque_max, low, high, False, solves, best)


@dataclass(frozen=True)
class CurbLimits:
    """The two curb limits of a chair and user with one torque bound: ``casters_over`` (the casters
    carried over the face, the ascent recoverable) and ``whole_chair`` (that, and the rear wheels
    up the step after it, ``rear_climb_after``), each a CurbLimit [m]; ``climb`` the rear wheels'
    climb at the whole-chair limit (None when there is none)."""

    casters_over: CurbLimit
    whole_chair: CurbLimit
    climb: object = field(repr=False, default=None)
    frontier: CurbResult | None = field(repr=False, default=None)
    """The feasibility frontier's solve (``feasibility_frontier``, solved or not; None when not searched): a
    warm start for a neighbouring chair's."""

    def to_dict(self) -> dict:
        """Both heights [m] (casters_over_m, max_curb_m), their searches and the climb's verdict."""
        return {"casters_over_m": self.casters_over.height, "max_curb_m": self.whole_chair.height,
                "torque_max": self.casters_over.torque_max, "casters_over": self.casters_over.to_dict(),
                "whole_chair": self.whole_chair.to_dict(),
                "climb": self.climb.to_dict() if self.climb is not None else None}


def curb_limits(target: WheelieParams | WheelieBody, torque_max: float | None,
                options: CurbOptions | dict | None = None, high: float = 0.25, tol: float = 0.005,
                caster_radius: float | None = None, problem: CurbProblem | None = None,
                guess: float | None = None, push_torque: float = 0.0, frontier: bool = True,
                frontier_start: CurbResult | None = None) -> CurbLimits:
    """Both curb limits [m] of ``target`` with |τ| ≤ ``torque_max`` [N·m]: the casters over (up to
    ``high`` [m]), then the whole chair, searched below the casters' limit (the rear wheels cannot
    follow casters that did not get over), the user adding ``push_torque`` [N·m] on the hand rims.
    ``options``, ``tol`` [m], ``caster_radius`` [m], ``problem`` and ``guess`` [m] are
    ``largest_curb``'s (one built ``problem`` serves both searches, and no height is solved twice).

    With ``frontier`` the search starts with one optimisation, ``feasibility_frontier`` (started from
    ``frontier_start``, e.g. the neighbouring offset's CurbLimits.frontier): when it proves no ascent
    feasible at all, both limits are 0 without a bisection; when it finds the frontier, the bisections run
    below it and never solve a curb above it, where IPOPT would spend a hundred or more iterations
    proving each infeasible (any other failure: the bisections alone). The verdicts are unchanged: a
    height counts as mounted by its minimum-effort ascent, as without ``frontier`` (the frontier's own
    ascent is not a witness; see the how-to on curbs). Returns CurbLimits."""
    if isinstance(options, dict):
        options = validated(CurbOptions, options)
    base = problem or CurbProblem(options)
    edge = feasibility_frontier(target, torque_max, base, high, caster_radius, frontier_start) if frontier else None
    if edge is not None and edge.status == INFEASIBLE:
        none = CurbLimit(0.0, torque_max, 0.0, high, False, 1, None)
        return CurbLimits(none, none, None, edge)
    common = {"tol": tol, "caster_radius": caster_radius, "problem": base, "solved": {},
              "frontier": edge.curb_height if edge is not None and edge.success else None}
    casters = largest_curb(target, torque_max, high=high, guess=guess, **common)
    if casters.height <= 0.0:
        return CurbLimits(casters, casters, None, edge)
    whole = largest_curb(target, torque_max, high=casters.height, whole_chair=True, push_torque=push_torque,
                         **common)
    whole = CurbLimit(whole.height, torque_max, 0.0, high, casters.censored and whole.height >= casters.height,
                      whole.solves, whole.result)
    climb = (rear_climb_after(whole.result, target, torque_max, push_torque)
             if whole.result is not None and whole.height > 0 else None)
    return CurbLimits(casters, whole, climb, edge)
