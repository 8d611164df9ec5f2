"""The wheelie from a given state on: what a law does next, on the rear wheels (phase 2, eqs 34/38),
event-located — whether the chair comes to rest, falls backwards, or sets its casters down.

A manoeuvre that ends on the rear wheels (a curb ascent, a lift-off) is only as good as the state it
ends in: ``recover`` continues it with a law (a balancing or braking controller within the motor's
bound) from that state, so that a verdict can ask whether the chair is then brought to rest, how far
it rolls back meanwhile, and whether it tips.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from wheeliekit.models import WheelieBody
from wheeliekit.models.wheelie import phase2

REST_RATE = 0.05  # rad/s: |φ̇| and |θ̇| below this at the horizon is at rest


def _closed_loop(body: WheelieBody, law):
    """ẋ(t, x) of phase 2 under ``law`` (τ = law(t, x, 0)) for solve_ivp: one CasADi function of x when
    the law is a time-invariant state feedback with an ``expression``, else the model and the law called
    in turn."""
    p, f = body.to_vector(), phase2()
    if hasattr(law, "expression"):
        x = ca.SX.sym("x", 4)
        closed = ca.Function("closed_loop", [x], [f(x, law.expression(x, 0.0), p, ca.DM.zeros(2))])
        return lambda t, xv: np.asarray(closed(xv)).ravel()
    return lambda t, xv: np.asarray(f(xv, law(t, xv, 0.0), p, [0.0, 0.0])).ravel()


@dataclass(frozen=True)
class RecoveryRun:
    """A continuation on the rear wheels from a given state (SI)."""

    outcome: str
    """"rest" (|φ̇|, |θ̇| < REST_RATE at the horizon), "fall" (φ < −fall_angle), "landed" (the ``landed``
    event fired: e.g. the casters reached the ground or a curb's top) or "moving" (none by the horizon)."""
    t_end: float
    """When it ended: the event's time or the horizon [s, from the start state]."""
    rollback: float
    """Largest fall of the axle's travel R·θ below its running maximum [m]."""
    peak_torque: float
    """Largest |τ| [N·m]."""
    frame: pd.DataFrame = field(repr=False)
    """Samples: t [s], phi [rad], dphi [rad/s], theta [rad], dtheta [rad/s], tau [N·m]."""


def recover(body: WheelieBody, x0, law, horizon: float = 6.0, fall_angle: float = 0.6, landed=None,
            sample_dt: float = 0.005) -> RecoveryRun:
    """Simulate ``body`` on its rear wheels from the state ``x0`` = (φ [rad], φ̇ [rad/s], θ [rad], θ̇
    [rad/s]) under ``law`` (τ = law(t, x, 0) [N·m], a controller as sim.hybrid takes) for ``horizon`` [s]
    or until it falls (φ < −``fall_angle`` [rad]) or ``landed(x)`` (a function of the state that crosses
    zero downwards when the chair comes down, e.g. the casters' height over what is below them [m])
    fires. DOP853 with events; samples every ``sample_dt`` [s]. A law with a CasADi ``expression`` of
    the state (a StateFeedback) is compiled into the right-hand side with the body's numbers, one call
    a step stage instead of the law's and the model's. Returns a RecoveryRun."""
    rhs = _closed_loop(body, law)

    def fall(t, x):
        return x[0] + fall_angle

    fall.terminal, fall.direction = True, -1
    events = [fall]
    if landed is not None:
        def down(t, x):
            return landed(x)
        down.terminal, down.direction = True, -1
        events.append(down)
    sol = solve_ivp(rhs, (0.0, horizon), np.asarray(x0, float), method="DOP853", events=events,
                    dense_output=True, rtol=1e-8, atol=1e-10, max_step=0.02)
    t_end = float(sol.t[-1])
    times = np.append(np.arange(0.0, t_end, sample_dt), t_end)
    x = sol.sol(times)
    tau = np.array([law(t, xi, 0.0) for t, xi in zip(times, x.T)])
    frame = pd.DataFrame({"t": times, "phi": x[0], "dphi": x[1], "theta": x[2], "dtheta": x[3], "tau": tau})
    travel = body.R * x[2]
    rollback = float(np.max(np.maximum.accumulate(travel) - travel))
    if sol.status == 1 and sol.t_events[0].size:
        outcome = "fall"
    elif sol.status == 1:
        outcome = "landed"
    elif abs(x[1, -1]) < REST_RATE and abs(x[3, -1]) < REST_RATE:
        outcome = "rest"
    else:
        outcome = "moving"
    return RecoveryRun(outcome, t_end, rollback, float(np.max(np.abs(tau))), frame)
