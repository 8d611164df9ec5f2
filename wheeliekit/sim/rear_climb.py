"""The rear wheels up a curb, simulated: from the casters set down on the curb's top, the chair rolls
to the edge, strikes it and pivots up it under the motor's bound (and, as an option, the user's push
on the hand rims), with the casters' normal force checked throughout (models.rear_climb).

The drive is the most the bounds allow: τ = torque_max + push_torque, lowered where it would lift the
casters off the top (N = 0 there: pressing harder would pop a wheelie, which is not the manoeuvre).
Verdict: ``mounted`` when the axle passes over the edge (β = π/2) still moving forward: the chair is
then on the upper level, where braking to rest is level-ground braking. Otherwise why not: "stall" (the
wheels stop on the edge and roll back down), "casters lift" (the casters leave the top even with no
torque: the impact or the climb pitches the chair back), or "timeout" (neither within the horizon).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from wheeliekit.errors import ParameterError
from wheeliekit.models import WheelieBody
from wheeliekit.models.rear_climb import CLIMB_PARAMS, edge_impact, rolling_dynamics, rolling_energy

CLIMB_FRAME_COLUMNS = {
    "t": ("s", "time from the casters set down on the curb's top"),
    "stage": ("-", "approach (rear wheels on the lower ground) or climb (pivoting on the edge)"),
    "s": ("m or rad", "approach: the rear axle's x from the curb face [m]; climb: its angle β about the edge [rad]"),
    "alpha": ("rad", "the frame's nose-up pitch from its four-wheels-down attitude"),
    "axle_x": ("m", "rear axle, horizontal, from the curb face"),
    "axle_y": ("m", "rear axle above the lower ground"),
    "speed": ("m/s", "rear axle's speed"),
    "tau": ("N·m", "torque on the rear wheels: motor plus the user's push"),
    "caster_force": ("N", "the casters' normal force on the curb's top"),
}
HORIZON = 8.0  # s: the longest a climb is followed


@dataclass(frozen=True)
class RearClimb:
    """What the rear wheels make of a curb edge (SI)."""

    mounted: bool
    """The axle passed over the edge still moving forward: the whole chair is on the upper level."""
    reason: str
    """"over", or why not: "stall", "casters lift", "timeout"."""
    speed_at_edge: float
    """The axle's speed when the wheels strike the edge [m/s]."""
    speed_after_impact: float
    """The axle's speed just after the impact [m/s]."""
    impact_loss: float
    """Kinetic energy lost in the impact [J]."""
    final_speed: float
    """The axle's speed at the end (over the edge, or when it stalled) [m/s]."""
    peak_torque: float
    """Largest torque on the rear wheels [N·m] (≤ torque_max + push_torque)."""
    min_caster_force: float
    """Smallest normal force of the casters on the top [N] (≥ 0 while they stay on it)."""
    duration: float
    """From the casters set down to the end [s]."""
    frame: pd.DataFrame = field(repr=False)
    """Samples (CLIMB_FRAME_COLUMNS)."""

    def to_dict(self) -> dict:
        """Every field but the samples, JSON-ready."""
        return {k: v for k, v in self.__dict__.items() if k != "frame"}


def climb_vector(body: WheelieBody, caster_radius: float, curb_height: float) -> list[float]:
    """The models.rear_climb parameter vector (CLIMB_PARAMS) of ``body`` with casters of radius
    ``caster_radius`` [m] over a curb ``curb_height`` [m] high."""
    values = {**body.to_dict(), "caster_radius": caster_radius, "curb_height": curb_height}
    return [float(values[name]) for name in CLIMB_PARAMS]


def top_pitch(body: WheelieBody, caster_radius: float, axle_height: float, curb_height: float) -> float:
    """The frame's pitch α [rad] of ``body`` (wheelbase L, rear wheel radius R) that puts the lowest
    point of its casters (radius ``caster_radius`` r_c [m]) on a curb's top ``curb_height`` h [m] high
    with the rear axle at ``axle_height`` y_A [m]: L·sin α + (r_c − R)·cos α = h + r_c − y_A."""
    L, k = body.wheelbase, caster_radius - body.R
    rhs = curb_height + caster_radius - axle_height
    return math.asin(rhs / math.hypot(L, k)) - math.atan2(k, L)


def _closed_loop(f, p, drive: float):
    """ẋ and the casters' force with no torque, N0, as one CasADi function of x = (q, q̇) for the stage
    dynamics ``f`` (rolling_dynamics) with parameters ``p``: the torque is ``drive`` [N·m], lowered where
    it would lift the casters (N is affine in τ, N = N0 + slope·τ, kept ≥ 0), as ``rear_climb``'s
    ``torque`` does point by point."""
    x = ca.SX.sym("x", 4)
    q, dq = x[:2], x[2:]
    _, n0, slope = f(q, dq, 0.0, p)
    cap = ca.if_else(slope >= 0, drive, ca.fmin(drive, ca.fmax(n0, 0.0) / ca.fmax(-slope, 1e-300)))
    ddq = f(q, dq, cap, p)[0]
    return ca.Function("rear_climb_closed_loop", [x], [ca.vertcat(dq, ddq), n0])


def rear_climb(body: WheelieBody, caster_radius: float, curb_height: float, start_x: float, speed: float,
               torque_max: float, push_torque: float = 0.0, sample_dt: float = 0.002) -> RearClimb:
    """Simulate the rear wheels of ``body`` up a curb ``curb_height`` h [m] high (h < R), the casters
    (radius ``caster_radius`` [m]) on its top from the start: the rear axle at ``start_x`` [m] from the
    face (< 0, short of it), rolling forward at ``speed`` [m/s]; the torque at most ``torque_max``
    [N·m] from the motors plus ``push_torque`` [N·m] from the user's hands (module docstring).
    DOP853 with events, samples every ``sample_dt`` [s]. Returns a RearClimb."""
    R = body.R
    if not (math.isfinite(curb_height) and 0.0 < curb_height < R):
        raise ParameterError("curb_height", curb_height, f"a height in (0, {R:g}) m: below the rear axle")
    touch_x = -math.sqrt(R * R - (R - curb_height) ** 2)  # the axle's x when the wheel meets the edge
    if not start_x <= touch_x:
        raise ParameterError("start_x", start_x, f"at most {touch_x:.4g} m: the rear wheels short of the edge")
    if not (math.isfinite(torque_max) and torque_max >= 0 and math.isfinite(push_torque) and push_torque >= 0):
        raise ParameterError("torque_max", torque_max, "non-negative torques [N·m]")
    p = climb_vector(body, caster_radius, curb_height)
    drive = float(torque_max + push_torque)
    alpha_h = top_pitch(body, caster_radius, R, curb_height)
    samples = []

    def torque(f, q, dq):
        """The drive, lowered to keep the casters on the top (N is affine in τ), and N with no torque."""
        _, n0, slope = f(q, dq, 0.0, p)
        n0, slope = float(n0), float(slope)
        cap = drive if slope >= 0 else min(drive, max(n0, 0.0) / -slope)
        return cap, n0

    def run(stage, x0, t0, stop):
        f = rolling_dynamics(stage)
        closed = _closed_loop(f, p, drive)

        def rhs(t, x):
            return np.asarray(closed(x)[0]).ravel()

        def lifted(t, x):  # the casters' force with no torque: below 0 they leave the top
            return float(closed(x)[1])

        def stalled(t, x):
            return x[2]

        events = [stop, lifted, stalled]
        for e in events:
            e.terminal = True
        stop.direction, lifted.direction, stalled.direction = 1, -1, -1
        sol = solve_ivp(rhs, (t0, t0 + HORIZON), x0, method="DOP853", events=events, dense_output=True,
                        rtol=1e-9, atol=1e-11, max_step=0.01)
        t_end = float(sol.t[-1])
        times = np.append(np.arange(t0, t_end, sample_dt), t_end)
        states = sol.sol(times)
        drive_n = [torque(f, x[:2], x[2:]) for x in states.T]
        taus = np.array([tau for tau, _ in drive_n])
        forces = np.array([float(f(x[:2], x[2:], tau, p)[1]) for x, tau in zip(states.T, taus)])
        axle = (np.vstack([states[0], np.full_like(states[0], R)]) if stage == "approach" else
                np.vstack([-R * np.cos(states[0]), curb_height + R * np.sin(states[0])]))
        speed = states[2] * (1.0 if stage == "approach" else R)
        samples.append(pd.DataFrame({"t": times, "stage": stage, "s": states[0], "alpha": states[1],
                                     "axle_x": axle[0], "axle_y": axle[1], "speed": speed, "tau": taus,
                                     "caster_force": forces}))
        fired = [name for name, te in zip(("end", "casters lift", "stall"), sol.t_events) if te.size]
        return states[:, -1], t_end, (fired[0] if fired else "timeout")

    def at_edge(t, x):
        return x[0] - touch_x

    end, t_edge, how = run("approach", np.array([start_x, alpha_h, speed, 0.0]), 0.0, at_edge)
    v_edge, v_after, loss, reason = float(end[2]), math.nan, math.nan, how
    if how == "end":
        beta0 = math.asin((R - curb_height) / R)
        dq_plus = np.asarray(edge_impact()(beta0, end[1], v_edge, p)[0]).ravel()
        q_plus = np.array([beta0, end[1]])
        loss = float(rolling_energy("approach")(end[:2], end[2:], p)[0]) - float(
            rolling_energy("climb")(q_plus, dq_plus, p)[0])
        v_after = R * float(dq_plus[0])

        def over(t, x):
            return x[0] - math.pi / 2

        _, _, how = run("climb", np.concatenate([q_plus, dq_plus]), t_edge, over)
        reason = "over" if how == "end" else how
    frame = pd.concat(samples, ignore_index=True)
    return RearClimb(reason == "over", reason, v_edge, v_after, loss, float(frame["speed"].iloc[-1]),
                     float(frame["tau"].max()), float(frame["caster_force"].min()),
                     float(frame["t"].iloc[-1]), frame)
