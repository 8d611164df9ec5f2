"""Batch hybrid simulation of the wheelie (seed 000): many lanes — users × controllers × scenarios —
in one compiled call, each lane in its own phase.

A lane runs phase 1 (eq 19 with eqs 43–44, casters down, φ = φ0) until the caster normal force
N_f (eq 38 with φ̈ = 0) reaches 0, phase 2 (eqs 34/38) until touchdown (φ back up to φ0, the plastic
caster impact of ``models.wheelie.caster_impact``) or a fall (φ < −fall angle): the hybrid system
of ``sim.hybrid``, from the same model functions and the same control law
(``StateFeedback.expression``).

Integration is fixed-step RK4, ``samples_per_step`` samples of ``sim.hybrid``'s 5 ms grid per
step (25 ms; 15 ms for a second after t = 0 and after every reference step or push, where the
transients are fastest), the samples read from RK4's continuous extension; reference steps,
pushes, the end of the rise and the final time are step boundaries. A step in which an event
function changes sign — lift-off, touchdown, fall, or the torque entering or leaving saturation
(a kink RK4 must not step across) — takes the event path: the event is bracketed by bisection to
``event_tolerance`` and refined by Illinois iterations on the RK4 sub-step, the switch or reset is
applied there and the rest of the step is integrated in the new phase, checked again (four events
per step; the rest after a fourth is counted as ``overflow``). Other steps never run that code.

The metrics of ``robustness.wheelie_families.case_metrics`` are accumulated as the lanes run —
∫τ² (a state), running maxima over the samples, the last exits of the settling bands, event
times — so memory does not grow with the run length; lanes are simulated in chunks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache, reduce

import casadi as ca
import numpy as np
import pandas as pd

from wheeliekit.models.composition import PARAM_NAMES, WheelieBody
from wheeliekit.models.wheelie import caster_impact, front_normal_force, ground_turn, phase1, phase2
from wheeliekit.sim.codegen import compiled
from wheeliekit.sim.hybrid import SERIES_COLUMNS
from wheeliekit.sim.scenario import Scenario

NO_EVENT, LIFTOFF, TOUCHDOWN, FALL, SATURATION = 0, 1, 2, 3, 4
RUNNING, FELL, FINISHED = 0, 1, 2
ADVANCES = 4  # located events per step; the rest of the step after each is checked again
SLOT = 6  # per sample slot of a step: t_j, on the grid, at the step's end, three dense-output weights


@dataclass(frozen=True)
class WheelieBatchOptions:
    """Step, events and chunking of the batch simulator (SI)."""

    sample_dt: float = 0.005
    """The sample grid of sim.hybrid, on which the metrics are defined [s]."""
    samples_per_step: int = 5
    """Samples per RK4 step: the step is samples_per_step × sample_dt."""
    transient_window: float = 1.0
    """Time after t = 0 and after every input jump with shorter steps [s]."""
    transient_samples_per_step: int = 3
    """Samples per RK4 step inside a transient window."""
    fall_angle: float = 0.6
    """Fall angle behind the vertical: φ < −fall_angle is a fall [rad]."""
    event_tolerance: float = 1e-3
    """Bracket of an event after the bisections [s]."""
    event_iterations: int = 6
    """Illinois iterations after the bisections."""
    steps_per_call: int = 100
    """RK4 steps folded into one compiled call."""
    lanes_per_call: int = 64
    """Lanes looped over inside the compiled code (a block)."""
    lanes_per_chunk: int = 1024
    """Lanes held at once."""
    threads: int = 2
    """Threads over a chunk's blocks (1 in a sweep worker: the workers use the cores)."""
    compiled: bool = True
    """Native code; False: CasADi's interpreter (slow; no C compiler needed)."""

    @property
    def step(self) -> float:
        """The RK4 step [s]: samples_per_step × sample_dt."""
        return self.samples_per_step * self.sample_dt

    def code(self) -> "_Code":
        """What the generated code depends on (the rest are inputs of each call)."""
        return _Code(self.samples_per_step, max(0, math.ceil(math.log2(self.step / self.event_tolerance))),
                     self.event_iterations, self.steps_per_call, self.lanes_per_call, self.compiled)


@dataclass(frozen=True)
class _Code:
    samples_per_step: int
    bisections: int
    event_iterations: int
    steps_per_call: int
    lanes_per_call: int
    compiled: bool


@dataclass(frozen=True)
class Bands:
    """Settling bands of the metrics (case_metrics): ``phi``, of |φ| over the rise [rad]; ``speed``, of
    |θ̇ − θ̇_r| relative to the reference step [-] (in rad/s when the step is 0); ``push``, of |φ| after the push
    relative to its post-push peak [-]."""

    phi: float = 0.005
    speed: float = 0.02
    push: float = 0.1


class _Layout:
    """Named rows of a column vector (a lane's inputs, a lane's state)."""

    def __init__(self, *fields: tuple[str, int]):
        self.slices, start = {}, 0
        for name, n in fields:
            self.slices[name] = slice(start, start + n)
            start += n
        self.size = start

    def get(self, v, name):
        s = self.slices[name]
        return v[s.start] if s.stop - s.start == 1 else v[s]

    def unpack(self, v) -> dict:
        return {name: self.get(v, name) for name in self.slices}

    def pack(self, values: dict):
        return ca.vertcat(*[values[name] for name in self.slices])


MONITOR = ("pending", "t_after")  # last sample in the window outside; the sample after the last exit
STATE = _Layout(("x", 5), ("phase", 1), ("status", 1), ("t_end", 1), ("liftoff_s", 1),
                ("last_liftoff_s", 1), ("touchdowns", 1), ("touchdown_s", 1), ("overflow", 1),
                ("J_rise", 1), ("peak_torque", 1), ("peak_torque_rise", 1), ("peak_phi_after_push", 1),
                ("finite", 1), ("theta_peak", 1), ("max_retreat", 1),
                *[(f"{m}_{k}", 1) for m in ("rise", "speed", "push") for k in MONITOR])
ROW = ("t", "phase", "phi", "dphi", "theta", "dtheta", "tau", "effort", "dtheta_ref", "push",
       "front_normal", "valid")


def _lane_layout(n_gains: int, n_ref: int, n_push: int) -> _Layout:
    return _Layout(("p", len(PARAM_NAMES)), ("phi0", 1), ("wheelbase", 1), ("K", n_gains),
                   ("torque_max", 1), ("fall_angle", 1), ("t_final", 1), ("t_rise", 1),
                   ("push_height", 1), ("step_start", 1), ("step_end", 1), ("push_start", 1),
                   ("phi_band", 1), ("speed_band", 1), ("push_band", 1),
                   ("ref_on", n_ref), ("ref_value", n_ref), ("ref_off", n_ref),
                   ("push_on", n_push), ("push_value", n_push), ("push_off", n_push))


def _steps_at(t, on, value, off, n):
    """Σ Step.at(t): each value holds on [on, off)."""
    total = 0
    for i in range(n):
        total += ca.if_else(ca.logic_and(t >= on[i], t < off[i]), value[i], 0)
    return total


def _crossed(g0, g1, direction):
    """solve_ivp's event test between two points: up (−→+) for +1, down (+→−) for −1; for 0 a
    strict sign change (a kink: the torque entering or leaving saturation)."""
    if direction == 0:
        return g0 * g1 < 0
    return ca.logic_and(g0 <= 0, g1 >= 0) if direction > 0 else ca.logic_and(g0 >= 0, g1 <= 0)


def _locate(G, g0, g1, direction, bisections, iterations):
    """s in [0, 1] just past the root of G (G(0) = g0 and G(1) = g1 bracket it): bisections, then
    Illinois; the end of the final bracket on the far side of the crossing is returned."""
    a, ga, b, gb = 0, g0, 1, g1
    for k in range(bisections + iterations):
        if k < bisections:
            s = 0.5 * (a + b)
        else:
            denom = ca.if_else(gb != ga, gb - ga, 1)
            s = ca.if_else(gb != ga, (a * gb - b * ga) / denom, 0.5 * (a + b))
            s = ca.fmin(ca.fmax(s, ca.fmin(a, b)), ca.fmax(a, b))
        gs = G(s)
        flip = gs * gb < 0
        a, ga = ca.if_else(flip, b, a), ca.if_else(flip, gb, ga if k < bisections else ga / 2)
        b, gb = s, gs
    side = direction if direction else ca.sign(g1)
    return ca.if_else(side * gb >= 0, b, a)


def dense_weights(theta):
    """RK4's continuous extension (order 3): the weights (b1, b2 = b3, b4) of its stages at ``theta`` = θ ∈ [0, 1],
    the fraction of the step."""
    t2, t3 = theta * theta, theta * theta * theta
    return theta - 1.5 * t2 + 2.0 / 3.0 * t3, t2 - 2.0 / 3.0 * t3, -0.5 * t2 + 2.0 / 3.0 * t3


def _dense(x0, K, h, weights):
    b1, b23, b4 = weights
    return x0 + h * (b1 * K[:, 0] + b23 * (K[:, 1] + K[:, 2]) + b4 * K[:, 3])


class _Lane:
    """One lane's closed loop as CasADi functions of (x5, q, r, F), x5 = (φ, φ̇, θ, θ̇, ∫τ²); with
    ``ramp`` the ground's profile (a change of slope) enters the models, otherwise a constant slope
    (cheaper: the profile's terms cost about 40 % of a step)."""

    def __init__(self, law, lane: _Layout, ramp: bool = False):
        self.lane = lane
        x5, q = ca.MX.sym("x", 5), ca.MX.sym("q", lane.size)
        r, F = ca.MX.sym("r"), ca.MX.sym("F")
        p, d = lane.get(q, "p"), lane.get(q, "push_height")
        phi0, L, limit = lane.get(q, "phi0"), lane.get(q, "wheelbase"), lane.get(q, "torque_max")
        tau = law.expression(x5[:4], r, lane.get(q, "K"), limit)
        tau_raw = law.expression(x5[:4], r, lane.get(q, "K"), None)
        f1 = phase1(ramp)(x5[2:4], tau, p, ca.vertcat(0, F))  # eq 19: no wind, push F
        f2 = phase2(ramp)(x5[:4], tau, p, ca.vertcat(F, d))  # eqs 34/38, on the ground's profile
        args = [x5, q, r, F]
        self.tau = ca.Function("tau", [x5, q, r], [tau])
        self.rhs = {1: ca.Function("rhs1", args, [ca.vertcat(0, 0, f1, tau ** 2)]),
                    2: ca.Function("rhs2", args, [ca.vertcat(f2, tau ** 2)])}
        self.normal = ca.Function("normal", args, [front_normal_force(ramp)(x5[2:4], tau, p,
                                                                           ca.vertcat(F, d), phi0, L)])
        self.impact = ca.Function("impact", [x5, q], [ca.vertcat(caster_impact(ramp)(x5[:4], p, phi0), x5[4])])
        # the casters touch the local ground: φ + β(θ) = φ0 (β = 0 without a ramp)
        turn = ground_turn()(x5[2], p) if ramp else 0
        touchdown = ca.Function("g_touchdown", args, [x5[0] + turn - phi0])
        fall = ca.Function("g_fall", args, [x5[0] + lane.get(q, "fall_angle")])
        kinks = [(ca.Function("g_saturation_high", args, [tau_raw - limit]), 0, SATURATION),
                 (ca.Function("g_saturation_low", args, [tau_raw + limit]), 0, SATURATION)]
        self.events = {1: [(self.normal, -1, LIFTOFF), *kinks],
                       2: [(touchdown, 1, TOUCHDOWN), (fall, -1, FALL), *kinks]}
        self.rk = {ph: self._rk4(ph) for ph in (1, 2)}

    def _rk4(self, phase):
        x5, h, q = ca.MX.sym("x", 5), ca.MX.sym("h"), ca.MX.sym("q", self.lane.size)
        r, F = ca.MX.sym("r"), ca.MX.sym("F")
        f = self.rhs[phase]
        k1 = f(x5, q, r, F)
        k2 = f(x5 + h / 2 * k1, q, r, F)
        k3 = f(x5 + h / 2 * k2, q, r, F)
        k4 = f(x5 + h * k3, q, r, F)
        x1 = x5 + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return ca.Function(f"rk4_phase{phase}", [x5, h, q, r, F], [x1, ca.horzcat(k1, k2, k3, k4)])

    def fired(self, phase, x0, x1, h, q, r, F):
        """Per event of ``phase``: did its function change sign over the step?"""
        return [ca.logic_and(_crossed(g(x0, q, r, F), g(x1, q, r, F), dr), h > 0)
                for g, dr, _ in self.events[phase]]


class _Step:
    """The symbolic pieces of one step of one lane, on dicts of named state entries."""

    def __init__(self, model: _Lane, lane: _Layout, n_ref: int, n_push: int, code: _Code, record: bool):
        self.m, self.lane, self.o, self.record = model, lane, code, record
        self.n_ref, self.n_push = n_ref, n_push
        self.n_slots = code.samples_per_step
        self.n_info = 3 + SLOT * self.n_slots
        self.n_rows = len(ROW) * (self.n_slots + 1)  # the slots, then the fall point
        self.bisections = code.bisections

    def syms(self):
        return (ca.MX.sym("z", STATE.size), ca.MX.sym("info", self.n_info), ca.MX.sym("q", self.lane.size))

    # inputs --------------------------------------------------------------------------------
    def reference(self, L, t):
        return _steps_at(t, L["ref_on"], L["ref_value"], L["ref_off"], self.n_ref)

    def push(self, L, t):
        return _steps_at(t, L["push_on"], L["push_value"], L["push_off"], self.n_push)

    def slots(self, info):
        """(t_j, on the sample grid, t_j = t1, the three dense-output weights at t_j over the step);
        an unused slot has t_j = −1 and is on no grid."""
        return [tuple(info[3 + SLOT * j + k] for k in range(SLOT)) for j in range(self.n_slots)]

    # samples -------------------------------------------------------------------------------
    def sample(self, s: dict, L, q, t, x5, r, inside, rows, j):
        """A sample at t (what case_metrics reads of one row of the frame), if ``inside``."""
        tau = self.m.tau(x5, q, r)
        phi, dtheta = x5[0], x5[3]
        s["peak_torque"] = ca.fmax(s["peak_torque"], ca.if_else(inside, ca.fabs(tau), 0))  # peaks ≥ 0
        in_rise = ca.logic_and(inside, t <= L["t_rise"])
        after = ca.logic_and(inside, t >= L["push_start"])
        peak = ca.fmax(s["peak_phi_after_push"], ca.if_else(after, ca.fabs(phi), 0))
        s["peak_phi_after_push"] = peak
        # roll-back: how far θ falls below its running maximum (θ starts at 0, the peak with it)
        theta_peak = ca.if_else(inside, ca.fmax(s["theta_peak"], x5[2]), s["theta_peak"])
        s["max_retreat"] = ca.if_else(inside, ca.fmax(s["max_retreat"], theta_peak - x5[2]), s["max_retreat"])
        s["theta_peak"] = theta_peak
        _monitor(s, "rise", in_rise, ca.fabs(phi), L["phi_band"], t)
        in_speed = ca.logic_and(inside, ca.logic_and(t >= L["step_start"], t <= L["step_end"]))
        _monitor(s, "speed", in_speed, ca.fabs(dtheta - r), L["speed_band"], t)
        # relative to the running peak: the last exit is the one of the final peak, since the
        # sample that sets a new peak is itself outside the band
        _monitor(s, "push", after, ca.fabs(phi), L["push_band"] * peak, t)
        if self.record:
            F = self.push(L, t)
            nf = ca.if_else(s["phase"] == 1, self.m.normal(x5, q, r, F), np.nan)
            row = ca.vertcat(t, s["phase"], x5[:4], tau, x5[4], r, F, nf, 1)
            rows[j] = ca.if_else(inside, row, rows[j])

    def segment(self, s, L, q, info, x0, K, ta, h, lo, hi, r_in, rows, whole=False):
        """The slots in (lo, hi] of a stretch integrated from x0 at ta over h (stages K); ``whole``:
        the stretch is the whole step, whose dense-output weights come with the step."""
        t1, tf = info[1], L["t_final"]
        r_jump = self.reference(L, t1) - r_in  # a reference step at t1 is already on at t1
        for j, (tj, on_grid, at_end, *weights) in enumerate(self.slots(info)):
            # a running lane's slots lie at or before its t_final: its samples are the grid's and t_final
            inside = ca.logic_or(on_grid == 1, tj == tf)
            if not whole:
                inside = ca.logic_and(inside, ca.logic_and(tj > lo, tj <= hi))
                theta = ca.if_else(h > 0, (tj - ta) / ca.if_else(h > 0, h, 1), 0)
                weights = dense_weights(ca.fmin(ca.fmax(theta, 0), 1))
            xj = _dense(x0, K, h, weights)
            self.sample(s, L, q, tj, xj, r_in + at_end * r_jump, inside, rows, j)

    def end(self, s, L, info, running, t_reached):
        """∫τ² and the peak torque at the end of the rise (a step boundary); a state that is not
        finite stays so (NaN and ∞ propagate); the lane finishes at its final time."""
        t1 = info[1]
        in_rise = ca.logic_and(running, t_reached <= L["t_rise"])
        s["J_rise"] = ca.if_else(in_rise, s["x"][4], s["J_rise"])
        s["peak_torque_rise"] = ca.if_else(in_rise, s["peak_torque"], s["peak_torque_rise"])
        finite = reduce(ca.logic_and, [s["x"][k] - s["x"][k] == 0 for k in range(5)])
        s["finite"] = ca.if_else(finite, s["finite"], 0)
        ends = ca.logic_and(ca.logic_and(running, s["status"] == RUNNING), t1 >= L["t_final"])
        s["t_end"] = ca.if_else(ends, t1, s["t_end"])
        s["status"] = ca.if_else(ends, FINISHED, s["status"])

    def rows0(self):
        return [ca.MX.zeros(len(ROW), 1) for _ in range(self.n_slots + 1)]

    def rows_out(self, rows):
        return [ca.vertcat(*rows)] if self.record else []

    def outputs(self, s, rows):
        return [STATE.pack(s), *self.rows_out(rows)]

    # the quiet path ------------------------------------------------------------------------
    def fast(self, phase):
        """A step in ``phase`` as if no event happened: RK4, the samples from its continuous
        extension, and whether an event did happen (then the event path redoes the step)."""
        z, info, q = self.syms()
        s, L = STATE.unpack(z), self.lane.unpack(q)
        t0, t1, force = info[0], info[1], info[2]
        h = t1 - t0
        r_in, F_in = self.reference(L, 0.5 * (t0 + t1)), self.push(L, 0.5 * (t0 + t1))
        x0 = s["x"]
        x1, K = self.m.rk[phase](x0, h, q, r_in, F_in)
        fire = reduce(ca.logic_or, self.m.fired(phase, x0, x1, h, q, r_in, F_in))
        if phase == 1:  # N_f ≤ 0 at the start: lift-off at once, then phase 2 (the event path)
            fire = ca.logic_or(fire, self.m.normal(x0, q, r_in, F_in) <= 0)
        rows = self.rows0()
        self.segment(s, L, q, info, x0, K, t0, h, ca.if_else(force == 1, -1, t0), t1, r_in, rows, whole=True)
        s["x"] = x1
        self.end(s, L, info, ca.MX(1), t1)
        f = ca.Function(f"fast_phase{phase}", [z, info, q], [fire, *self.outputs(s, rows)])
        return _inlined(f)

    # the event path ------------------------------------------------------------------------
    def _advance(self):
        """From t towards t1: the phase-1 lift-off test (N_f ≤ 0 lifts at once, as at every
        segment start of sim.hybrid), then integration to t1 or the first event, its reset applied."""
        z, info, q = self.syms()
        t, r_in, F_in = ca.MX.sym("t"), ca.MX.sym("r"), ca.MX.sym("F")
        rows_in = ca.MX.sym("rows", self.n_rows) if self.record else None
        s = STATE.unpack(z)
        lift = ca.logic_and(s["phase"] == 1, self.m.normal(s["x"], q, r_in, F_in) <= 0)
        _liftoff(s, lift, t)
        s["phase"] = ca.if_else(lift, 2, s["phase"])
        z1 = STATE.pack(s)
        extra = [rows_in] if self.record else []
        args = [z1, t, info, q, r_in, F_in, *extra]
        by_phase = ca.Function.if_else("integrate_by_phase", self._integrate(1), self._integrate(2))
        out = by_phase(s["phase"] == 1, *args)
        inputs = [z, t, info, q, r_in, F_in, *extra]
        go = ca.Function("advance", inputs, list(out))
        stay = ca.Function("stay", inputs, [z, t, *extra])
        return ca.Function.if_else("maybe_advance", go, stay)

    def _integrate(self, phase):
        z, info, q = self.syms()
        t, r_in, F_in = ca.MX.sym("t"), ca.MX.sym("r"), ca.MX.sym("F")
        rows_in = ca.MX.sym("rows", self.n_rows) if self.record else None
        extra = [rows_in] if self.record else []
        inputs = [z, t, info, q, r_in, F_in, *extra]
        s0, L = STATE.unpack(z), self.lane.unpack(q)
        t1 = info[1]
        h = t1 - t
        rk = self.m.rk[phase]
        x0 = s0["x"]
        x1, K = rk(x0, h, q, r_in, F_in)
        fired = self.m.fired(phase, x0, x1, h, q, r_in, F_in)

        def split(rows_sym):
            return [rows_sym[k * len(ROW):(k + 1) * len(ROW)] for k in range(self.n_slots + 1)] \
                if self.record else self.rows0()

        lo = ca.if_else(info[2] == 1, -1, t)  # the first step also samples t = 0
        # no event: to t1
        s, rows = dict(s0), split(rows_in)
        self.segment(s, L, q, info, x0, K, t, h, lo, t1, r_in, rows)
        s["x"] = x1
        quiet = ca.Function("quiet", inputs, [STATE.pack(s), t1, *self.rows_out(rows)])
        # an event: locate the first, integrate to it, apply it
        s, rows = dict(s0), split(rows_in)
        best, kind = ca.MX(2.0), ca.MX(NO_EVENT)
        for (g, dr, code), fire in zip(self.m.events[phase], fired):
            G = lambda v, g=g: g(rk(x0, v * h, q, r_in, F_in)[0], q, r_in, F_in)  # noqa: E731
            loc = ca.Function("locate", [z, t, info, q, r_in, F_in],
                              [_locate(G, g(x0, q, r_in, F_in), g(x1, q, r_in, F_in), dr, self.bisections,
                                       self.o.event_iterations)])
            none = ca.Function("not_fired", [z, t, info, q, r_in, F_in], [ca.MX(2.0)])
            at = ca.Function.if_else("locate_if_fired", loc, none)(fire, z, t, info, q, r_in, F_in)
            earlier = at < best
            best, kind = ca.if_else(earlier, at, best), ca.if_else(earlier, code, kind)
        he = best * h
        te = t + he
        xe, Ke = rk(x0, he, q, r_in, F_in)
        self.segment(s, L, q, info, x0, Ke, t, he, t, te, r_in, rows)
        if phase == 1:
            s["x"] = xe
            s["phase"] = ca.if_else(kind == LIFTOFF, 2, 1)
            _liftoff(s, kind == LIFTOFF, te)
        else:
            td, falls = kind == TOUCHDOWN, kind == FALL
            s["x"] = ca.if_else(td, self.m.impact(xe, q), xe)
            s["phase"] = ca.if_else(td, 1, 2)
            s["touchdowns"] = s["touchdowns"] + ca.if_else(td, 1, 0)
            s["touchdown_s"] = ca.if_else(ca.logic_and(td, s["touchdown_s"] < 0), te, s["touchdown_s"])
            s["status"] = ca.if_else(falls, FELL, s["status"])
            s["t_end"] = ca.if_else(falls, te, s["t_end"])
            self.sample(s, L, q, te, xe, r_in, falls, rows, self.n_slots)  # the fall point
        loud = ca.Function("located", inputs, [STATE.pack(s), te, *self.rows_out(rows)])
        switch = ca.Function.if_else(f"integrate{phase}_switch", loud, quiet)
        out = switch(reduce(ca.logic_or, fired), *inputs)
        return ca.Function(f"integrate_phase{phase}", inputs, list(out))

    def slow(self):
        """A step with events: up to ADVANCES located, then the rest without events (overflow)."""
        z, info, q = self.syms()
        s, L = STATE.unpack(z), self.lane.unpack(q)
        t0, t1 = info[0], info[1]
        r_in, F_in = self.reference(L, 0.5 * (t0 + t1)), self.push(L, 0.5 * (t0 + t1))
        running = s["status"] == RUNNING
        advance = self._advance()
        rows = ca.MX.zeros(self.n_rows, 1)
        t, zc = t0, z
        for k in range(ADVANCES):  # the first step, [0, 0], runs the lift-off test and samples t = 0
            more = ca.logic_or(t < t1, info[2] == 1) if k == 0 else t < t1
            go = ca.logic_and(STATE.get(zc, "status") == RUNNING, more)
            out = advance(go, zc, t, info, q, r_in, F_in, *([rows] if self.record else []))
            zc, t = out[0], out[1]
            if self.record:
                rows = out[2]
        s = STATE.unpack(zc)
        behind = ca.logic_and(s["status"] == RUNNING, t < t1)
        x_rest = ca.if_else(s["phase"] == 1, self.m.rk[1](s["x"], t1 - t, q, r_in, F_in)[0],
                            self.m.rk[2](s["x"], t1 - t, q, r_in, F_in)[0])
        s["x"] = ca.if_else(behind, x_rest, s["x"])
        s["overflow"] = s["overflow"] + ca.if_else(behind, 1, 0)
        self.end(s, L, info, running, ca.if_else(s["status"] == FELL, s["t_end"], t1))
        row_list = [rows[k * len(ROW):(k + 1) * len(ROW)] for k in range(self.n_slots + 1)]
        return ca.Function("slow_step", [z, info, q], self.outputs(s, row_list))

    def build(self) -> ca.Function:
        """The step: idle (not running), the quiet path of the lane's phase, or the event path."""
        z, info, q = self.syms()
        s = STATE.unpack(z)
        index = ca.if_else(s["status"] == RUNNING, s["phase"], 0)
        n_out = 2 if self.record else 1
        idle = ca.Function("idle", [z, info, q], [ca.MX(0), z, *self.rows_out(self.rows0())])
        quiet = ca.Function.conditional("quiet_step", [idle, self.fast(1)], self.fast(2))
        out = quiet(index, z, info, q)
        fire, fast_out = out[0], list(out[1:1 + n_out])
        outs = [ca.MX.sym(f"o{k}", *fo.shape) for k, fo in enumerate(fast_out)]
        take = ca.Function("take", [z, info, q, *outs], outs)
        slow = self.slow()
        redo = slow(z, info, q)
        slow_in = ca.Function("slow", [z, info, q, *outs], list(redo) if n_out > 1 else [redo])
        result = ca.Function.if_else("event_or_not", slow_in, take)(fire, z, info, q, *fast_out)
        result = list(result) if isinstance(result, (list, tuple)) else [result]
        return ca.Function("wheelie_step", [z, info, q], result)


def _inlined(f: ca.Function) -> ca.Function:
    """``f`` as one SX expression graph with common subexpressions merged (sin φ, cos φ, ...)."""
    g = f.expand()
    args = g.sx_in()
    return ca.Function(f.name(), args, g.call(args), {"cse": True})


def _liftoff(s: dict, lifted, t):
    s["liftoff_s"] = ca.if_else(ca.logic_and(lifted, s["liftoff_s"] < 0), t, s["liftoff_s"])
    s["last_liftoff_s"] = ca.if_else(lifted, t, s["last_liftoff_s"])


def _monitor(s: dict, name: str, inside, value, band, t):
    """Streaming form of wheelie_families.settling_time: the sample after the last one outside."""
    out = value > band
    pend, t_after = s[f"{name}_pending"], s[f"{name}_t_after"]
    s[f"{name}_pending"] = pend + inside * (out - pend)  # 0/1 flags and finite times: blends, not branches
    back = inside * pend * (1 - out)
    s[f"{name}_t_after"] = t_after + back * (t - t_after)


@dataclass(frozen=True)
class _LawTemplate:
    """The structure of a state-feedback law (which outputs, which one the reference sets); its
    gains and saturation are per-lane inputs."""

    outputs: tuple
    reference_output: int
    kind: type

    def expression(self, x, r, K, torque_max):
        law = self.kind(np.zeros(len(self.outputs)), self.outputs, self.reference_output)
        return law.expression(x, r, K, torque_max)


def _structure(controller) -> tuple:
    if not hasattr(controller, "expression") or not hasattr(controller, "K"):
        raise TypeError(f"the batch simulator needs a state-feedback law with an expression(); got "
                        f"{type(controller).__name__}")
    return (tuple(controller.outputs), int(controller.reference_output), type(controller))


@lru_cache(maxsize=16)
def _block(structure: tuple, n_ref: int, n_push: int, record: bool, code: _Code, ramp: bool = False):
    """``steps_per_call`` steps of ``lanes_per_call`` lanes: the step folded with mapaccum, mapped
    over the lanes inside the generated code (CasADi's run-time map over a loaded library costs
    several times the step itself), compiled (cached per key)."""
    law = _LawTemplate(*structure)
    lane = _lane_layout(len(law.outputs), n_ref, n_push)
    step = _Step(_Lane(law, lane, ramp), lane, n_ref, n_push, code, record)
    S = code.steps_per_call
    z, info, q = ca.MX.sym("z", STATE.size), ca.MX.sym("info", step.n_info, S), ca.MX.sym("q", lane.size)
    out = step.build().mapaccum("wheelie_steps", S)(z, info, q)
    out = list(out) if isinstance(out, (list, tuple)) else [out]
    name = (f"wheelie_block_r{n_ref}_p{n_push}" + ("_record" if record else "")
            + ("_ramp" if ramp else ""))  # the code hash tells more
    outs = [out[0][:, -1]] + ([ca.reshape(out[1], -1, 1)] if record else [])
    one = ca.Function("wheelie_lane", [z, info, q], outs)
    Z, Q = ca.MX.sym("Z", STATE.size, code.lanes_per_call), ca.MX.sym("Q", lane.size, code.lanes_per_call)
    many = one.map(code.lanes_per_call, "serial")(Z, info, Q)
    block = ca.Function(name, [Z, info, Q], list(many) if isinstance(many, (list, tuple)) else [many])
    return compiled(block) if code.compiled else block, step.n_info, step.n_slots


def _scenario_rows(sc: Scenario, n_ref: int, n_push: int, bands: Bands) -> dict:
    """A scenario's entries of the lane vector: its steps and case_metrics' windows and bands."""
    push_start = min((s.start for s in sc.push), default=sc.t_final)
    step_start = min((s.start for s in sc.reference), default=sc.t_final)
    ref = sc.wheel_speed_reference(step_start) or 1.0

    def steps(items, n):
        on, value, off = np.full(n, np.inf), np.zeros(n), np.full(n, np.inf)
        for i, s in enumerate(items):
            on[i], value[i], off[i] = s.start, s.value, np.inf if s.stop is None else s.stop
        return on, value, off

    ron, rval, roff = steps(sc.reference, n_ref)
    pon, pval, poff = steps(sc.push, n_push)
    return {"t_final": sc.t_final, "t_rise": sc.t_rise, "push_height": sc.push_height,
            "step_start": step_start, "step_end": min(push_start, sc.t_final), "push_start": push_start,
            "phi_band": bands.phi, "speed_band": bands.speed * abs(ref), "push_band": bands.push,
            "ref_on": ron, "ref_value": rval, "ref_off": roff, "push_on": pon, "push_value": pval,
            "push_off": poff}


def _steps(scenarios: list[Scenario], o: WheelieBatchOptions, n_slots: int) -> np.ndarray:
    """Per step (columns): t0, t1, force, then per sample slot in (t0, t1] its time (−1: unused),
    whether it is on sim.hybrid's sample grid, whether it is t1, and its dense-output weights. The first step is
    [0, 0] (the lift-off test and the sample at t = 0); steps end every samples_per_step samples
    (transient_samples_per_step for transient_window after t = 0 and after every breakpoint) and at
    every breakpoint, t_rise and t_final."""
    t_max = max(sc.t_final for sc in scenarios)
    grid = np.arange(0.0, t_max + 0.5 * o.sample_dt, o.sample_dt)
    grid = grid[grid < t_max]
    finals = {sc.t_final for sc in scenarios}
    bounds = {t for sc in scenarios for t in (*sc.breakpoints(), sc.t_rise, sc.t_final) if 0.0 < t <= t_max}
    k, k0 = o.samples_per_step, o.transient_samples_per_step
    windows = []  # transients: [jump, jump + transient_window), overlapping ones merged
    for jump in sorted({0.0} | {t for sc in scenarios for t in sc.breakpoints()}):
        if windows and jump <= windows[-1][1]:
            windows[-1][1] = jump + o.transient_window
        else:
            windows.append([jump, jump + o.transient_window])
    regular = grid[k::k]
    for a, b in windows:
        regular = regular[(regular < a) | (regular >= b)]
    ends = set(regular.tolist()) | bounds | {t_max}
    for a, b in windows:
        short = grid[np.searchsorted(grid, a)::k0]
        ends |= set(short[(short > 0.0) & (short < b)].tolist())
    ends = sorted(ends)
    unused = [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    cols = [np.array([0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0] + unused * (n_slots - 1))]
    t0, k = 0.0, 0
    while k < len(ends):
        t1 = ends[k]
        a, b = np.searchsorted(grid, t0, side="right"), np.searchsorted(grid, t1, side="right")
        times, on = list(grid[a:b]), [1.0] * (b - a)
        if t1 in finals and (not times or times[-1] != t1):  # an off-grid final time is a sample too
            times.append(t1)
            on.append(0.0)
        if len(times) > n_slots:  # more samples than slots: end a step earlier
            ends.insert(k, times[n_slots - 1])
            continue
        slots = []
        for tj, g in zip(times, on):
            slots += [tj, g, float(tj == t1), *dense_weights((tj - t0) / (t1 - t0))]
        cols.append(np.array([t0, t1, 0.0] + slots + unused * (n_slots - len(times))))
        t0, k = t1, k + 1
    return np.column_stack(cols)


@dataclass(frozen=True)
class WheelieBatchResult:
    """Per lane (SI): outcome, events, final state and the streamed metrics of case_metrics."""

    final: np.ndarray
    """(4, N): φ, φ̇, θ, θ̇ at t_end [rad, rad/s, rad, rad/s]."""
    effort: np.ndarray
    """∫τ² from 0 to t_end [N²·s]."""
    t_end: np.ndarray
    """The fall or t_final [s]."""
    fell: np.ndarray
    """Whether the lane fell (φ < −fall_angle)."""
    finite: np.ndarray
    """Every step end's state (φ, φ̇, θ, θ̇, ∫τ²) finite."""
    final_reference: np.ndarray
    """θ̇_r(t_end) [rad/s]."""
    liftoff_s: np.ndarray
    """First lift-off [s] (NaN: none)."""
    last_liftoff_s: np.ndarray
    """Last lift-off [s] (NaN: none)."""
    touchdowns: np.ndarray
    """Caster touchdowns counted."""
    touchdown_s: np.ndarray
    """First touchdown [s] (NaN: none)."""
    fall_s: np.ndarray
    """The fall [s] (NaN: no fall)."""
    J_rise: np.ndarray
    """∫τ² from 0 to min(t_rise, t_end) [N²·s]."""
    peak_torque: np.ndarray
    """Largest |τ| over the samples [N·m]."""
    peak_torque_rise: np.ndarray
    """Largest |τ| over the samples with t ≤ t_rise [N·m]."""
    peak_phi_after_push: np.ndarray
    """Largest |φ| over the samples with t ≥ push start [rad] (NaN: none)."""
    max_retreat: np.ndarray
    """Largest fall of θ below its running maximum over the samples [rad]: R·max_retreat is how far
    the chair rolled back [m]."""
    settle_rise_s: np.ndarray
    """Settling time of |φ| into the ``phi`` band over the rise, from t = 0 [s] (NaN: not settled)."""
    settle_speed_s: np.ndarray
    """Settling time of |θ̇ − θ̇_r| into the ``speed`` band, from the reference step to the push (or t_final)
    [s] (NaN: not settled)."""
    settle_push_s: np.ndarray
    """Settling time of |φ| into the ``push`` band, from the push start to t_final [s] (NaN: not settled)."""
    overflow: np.ndarray
    """Steps with more than four events (their rest not checked)."""
    series: list | None = field(default=None, repr=False)
    """Per lane, a frame of its samples (columns in SERIES_COLUMNS) when recorded; None otherwise."""

    @property
    def n(self) -> int:
        """How many lanes were simulated."""
        return self.t_end.size


def prepare(controller, scenario: Scenario, options: WheelieBatchOptions | None = None, record: bool = False):
    """Compile (or load from the cache) the code for this law structure and scenario shape: that of ``controller``
    (a StateFeedback: its outputs and reference entry) and of ``scenario`` (its numbers of reference steps and
    pushes, a ramp or not), with the code settings of ``options`` and, with ``record``, the samples as output."""
    _block(_structure(controller), max(1, len(scenario.reference)), max(1, len(scenario.push)), record,
           (options or WheelieBatchOptions()).code(), scenario.ramp_change != 0.0)


def simulate_wheelie_batch(bodies: list[WheelieBody], controllers, scenarios,
                           options: WheelieBatchOptions | None = None, bands: Bands | None = None,
                           record: bool = False, progress=None) -> WheelieBatchResult:
    """Simulate N lanes: ``bodies[i]`` under ``controllers[i]`` in ``scenarios[i]`` (a single
    controller or scenario serves every lane). Controllers are state-feedback laws (``StateFeedback``)
    of one structure; gains and saturations may differ. ``record`` also returns each lane's samples
    (memory then grows with the run). ``progress(done, n)`` is called after each chunk. ``options``: step, events
    and chunking (WheelieBatchOptions); ``bands``: the metrics' settling bands (Bands). Returns a
    WheelieBatchResult (SI)."""
    o, bands = options or WheelieBatchOptions(), bands or Bands()
    n = len(bodies)
    controllers = list(controllers) if isinstance(controllers, (list, tuple)) else [controllers] * n
    scenarios = list(scenarios) if isinstance(scenarios, (list, tuple)) else [scenarios] * n
    if n == 0 or not len(controllers) == len(scenarios) == n:
        raise ValueError(f"need as many controllers and scenarios as bodies (≥ 1); got {n} bodies, "
                         f"{len(controllers)} controllers, {len(scenarios)} scenarios")
    bodies = [sc.on_ground(b) for b, sc in zip(bodies, scenarios)]
    structures = {_structure(c) for c in controllers}
    if len(structures) > 1:
        raise ValueError("the controllers of one batch must share their structure (outputs, reference)")
    structure = structures.pop()
    n_ref = max(1, max(len(sc.reference) for sc in scenarios))
    n_push = max(1, max(len(sc.push) for sc in scenarios))
    lane = _lane_layout(len(structure[0]), n_ref, n_push)
    lanes = _lane_matrix(lane, bodies, controllers, scenarios, o, bands, n_ref, n_push)
    ramp = any(sc.ramp_change != 0.0 for sc in scenarios)  # the profile's code only when a lane meets one
    block, n_info, n_slots = _block(structure, n_ref, n_push, record, o.code(), ramp)
    info = _steps(list({id(sc): sc for sc in scenarios}.values()), o, n_slots)
    S = o.steps_per_call
    n_calls = -(-info.shape[1] // S)
    last = info[:, -1:].copy()
    last[0], last[2:] = last[1], 0.0
    last[3::SLOT] = -1.0
    info = np.hstack([info, np.repeat(last, n_calls * S - info.shape[1], axis=1)])  # zero-length padding
    calls = [ca.DM(info[:, k * S:(k + 1) * S]) for k in range(n_calls)]
    finals, rows = [], []
    for start in range(0, n, o.lanes_per_chunk):
        q = lanes[:, start:start + o.lanes_per_chunk]
        z, chunk_rows = _run_chunk(block, q, lane, calls, o, record, n_slots)
        finals.append(z)
        rows += chunk_rows
        if progress:
            progress(min(n, start + o.lanes_per_chunk), n)
    t_max = max(sc.t_final for sc in scenarios)
    grid = np.arange(0.0, t_max + 0.5 * o.sample_dt, o.sample_dt)
    return _result(np.hstack(finals), lanes, lane, n_ref, rows if record else None, grid)


def _lane_matrix(lane, bodies, controllers, scenarios, o, bands, n_ref, n_push) -> np.ndarray:
    """The lanes' inputs (columns): body, law, fall angle and scenario rows, filled per field."""
    q = np.zeros((lane.size, len(bodies)))
    q[lane.slices["p"]] = np.array([b.to_vector() for b in bodies]).T
    q[lane.slices["phi0"]] = [b.phi0 for b in bodies]
    q[lane.slices["wheelbase"]] = [b.wheelbase for b in bodies]
    laws = {id(c): c for c in controllers}
    which = [id(c) for c in controllers]
    K = {k: np.asarray(c.K, float) for k, c in laws.items()}
    q[lane.slices["K"]] = np.array([K[k] for k in which]).T
    q[lane.slices["torque_max"]] = [np.inf if laws[k].torque_max is None else laws[k].torque_max for k in which]
    q[lane.slices["fall_angle"]] = o.fall_angle
    rows = {k: _scenario_rows(sc, n_ref, n_push, bands) for k, sc in {id(sc): sc for sc in scenarios}.items()}
    index = {k: j for j, k in enumerate(rows)}
    which = [index[id(sc)] for sc in scenarios]
    for name in next(iter(rows.values())):
        per_scenario = np.array([np.atleast_1d(r[name]) for r in rows.values()]).T  # (rows, scenarios)
        q[lane.slices[name]] = per_scenario[:, which]
    return q


def _initial_state(lanes: np.ndarray, lane: _Layout) -> np.ndarray:
    z = np.zeros((STATE.size, lanes.shape[1]))
    z[STATE.slices["x"].start] = lane.get(lanes, "phi0")
    z[STATE.slices["phase"].start] = 1
    for name in ("liftoff_s", "last_liftoff_s", "touchdown_s", "rise_t_after",
                 "speed_t_after", "push_t_after"):
        z[STATE.slices[name].start] = -1.0
    z[STATE.slices["finite"].start] = 1.0
    return z


@lru_cache(maxsize=64)
def _mapped(block, n: int, threads: int):
    return block.map(n, "thread", threads) if threads > 1 else block.map(n, "serial")


def _run_chunk(block, q, lane, calls, o, record, n_slots):
    """One chunk of lanes through all calls; padded to whole blocks with copies of its first lane."""
    used, L = q.shape[1], o.lanes_per_call
    blocks = -(-used // L)
    q = np.hstack([q, np.repeat(q[:, :1], blocks * L - used, axis=1)])
    n = q.shape[1]
    fn = _mapped(block, blocks, o.threads)
    z, q = ca.DM(_initial_state(q, lane)), ca.DM(q)  # kept as DM between calls: no conversions
    status = STATE.slices["status"].start
    rows = [[] for _ in range(n)] if record else []
    for cols in calls:
        out = fn(z, cols, q)
        if record:
            z = out[0]
            r = np.asarray(out[1]).reshape(len(ROW), -1, n, order="F")  # row, slot of a step, lane
            for i in range(n):
                keep = r[-1, :, i] == 1
                if keep.any():
                    rows[i].append(r[:-1, keep, i])
        else:
            z = out
        if (np.asarray(z[status, :]) != RUNNING).all():
            break
    return np.asarray(z)[:, :used], rows[:used] if record else rows


def _has_sample(grid: np.ndarray, t_end: np.ndarray, lo, hi) -> np.ndarray:
    """Whether a lane has a sample in [lo, hi]: its samples are the grid before t_end, and t_end."""
    first = np.searchsorted(grid, lo, side="left")
    last = np.minimum(np.searchsorted(grid, t_end, side="left"), np.searchsorted(grid, hi, side="right"))
    return (last > first) | ((t_end >= lo) & (t_end <= hi))


def _settle(z: np.ndarray, name: str, has_sample: np.ndarray, t_from: np.ndarray) -> np.ndarray:
    """settling_time from the monitor: NaN without a sample in the window or when its last one is
    outside the band; 0 when never outside; else from t_from to the sample after the last exit."""
    pending, t_after = STATE.get(z, f"{name}_pending"), STATE.get(z, f"{name}_t_after")
    value = np.where(t_after >= 0, t_after - t_from, 0.0)
    return np.where(~has_sample | (pending == 1), np.nan, value)


def _result(z, lanes, lane, n_ref, rows, grid) -> WheelieBatchResult:
    def g(name):
        return STATE.get(z, name)

    def none_is_nan(v):
        return np.where(v == -1.0, np.nan, v)

    def W(name):  # noqa: N802 — a window bound of each lane
        return lane.get(lanes, name)

    t_end = g("t_end")
    on, value, off = (np.reshape(lane.get(lanes, k), (n_ref, -1)) for k in ("ref_on", "ref_value", "ref_off"))
    fell = g("status") == FELL
    series = None
    if rows is not None:
        series = [pd.DataFrame(np.hstack(rr).T if rr else np.empty((0, len(ROW) - 1)),
                               columns=list(SERIES_COLUMNS)).astype({"phase": int}) for rr in rows]
    return WheelieBatchResult(
        final=z[STATE.slices["x"]][:4], effort=z[STATE.slices["x"]][4], t_end=t_end, fell=fell,
        finite=g("finite") == 1, final_reference=(value * ((t_end >= on) & (t_end < off))).sum(axis=0),
        liftoff_s=none_is_nan(g("liftoff_s")), last_liftoff_s=none_is_nan(g("last_liftoff_s")),
        touchdowns=g("touchdowns").astype(int), touchdown_s=none_is_nan(g("touchdown_s")),
        fall_s=np.where(fell, t_end, np.nan), J_rise=g("J_rise"), peak_torque=g("peak_torque"),
        peak_torque_rise=g("peak_torque_rise"), max_retreat=g("max_retreat"),
        peak_phi_after_push=np.where(_has_sample(grid, t_end, W("push_start"), W("t_final")),
                                     g("peak_phi_after_push"), np.nan),
        settle_rise_s=_settle(z, "rise", _has_sample(grid, t_end, 0.0, W("t_rise")), 0.0),
        settle_speed_s=_settle(z, "speed", _has_sample(grid, t_end, W("step_start"), W("step_end")),
                               W("step_start")),
        settle_push_s=_settle(z, "push", _has_sample(grid, t_end, W("push_start"), W("t_final")),
                              W("push_start")),
        overflow=g("overflow").astype(int), series=series)
