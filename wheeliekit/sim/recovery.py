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
    """ẋ(t, x) of phase 2 under ``law`` (τ = law(t, x, 0)), the model and the law called in turn, for
    solve_ivp."""
    p, f = body.to_vector(), phase2()
    return lambda t, xv: np.asarray(f(xv, law(t, xv, 0.0), p, [0.0, 0.0])).ravel()


REFINE = 64  # substeps of the sample interval in which an event is located on the compiled path


def _integrator(body: WheelieBody, law, grid: np.ndarray) -> ca.Function:
    """CVODES (rtol 1e-8, atol 1e-10, as the DOP853 path) of phase 2 under the state feedback ``law`` (its
    CasADi ``expression``, saturation included), the body's numbers built in, with outputs at ``grid`` [s]
    from t = 0 (the closed loop is time-invariant)."""
    x = ca.SX.sym("x", 4)
    ode = phase2()(x, law.expression(x, 0.0), body.to_vector(), ca.DM.zeros(2))
    return ca.integrator("recovery", "cvodes", {"x": x, "ode": ode}, 0.0, list(grid),
                         {"abstol": 1e-10, "reltol": 1e-8, "max_num_steps": 100000})


def _first_down(values: np.ndarray) -> int | None:
    """The first k with values[k-1] > 0 ≥ values[k] (a downward zero crossing, as solve_ivp's events with
    direction −1 see it between steps); None if there is none."""
    k = np.flatnonzero((values[:-1] > 0.0) & (values[1:] <= 0.0))
    return int(k[0]) + 1 if k.size else None


def _sampled(body: WheelieBody, x0, law, horizon: float, fall_angle: float, landed, sample_dt: float):
    """The compiled path of ``recover`` for a state feedback: states at every ``sample_dt`` [s] in one
    CVODES call, the first fall or landing located within its sample interval on REFINE substeps (linear
    between them). Returns (times, states 4 × n, event name or None)."""
    grid = np.arange(1, int(np.floor(horizon / sample_dt + 1e-9)) + 1) * sample_dt
    if grid.size == 0 or grid[-1] < horizon - 1e-12:
        grid = np.append(grid, horizon)
    x0 = np.asarray(x0, float)
    states = np.column_stack([x0, np.asarray(_integrator(body, law, grid)(x0=x0)["xf"])])
    times = np.append(0.0, grid)

    def events(xs):
        fall = xs[0] + fall_angle
        down = np.array([landed(xi) for xi in xs.T]) if landed is not None else np.ones(xs.shape[1])
        return fall, down

    fall, down = events(states)
    hits = {name: _first_down(v) for name, v in (("fall", fall), ("landed", down))}
    hits = {name: k for name, k in hits.items() if k is not None}
    if not hits:
        return times, states, None
    k = min(hits.values())
    fine_dt = (times[k] - times[k - 1]) / REFINE
    fine = np.column_stack([states[:, k - 1], np.asarray(_integrator(body, law, fine_dt * np.arange(1, REFINE + 1))(
        x0=states[:, k - 1])["xf"])])
    fall_f, down_f = events(fine)
    found = {name: _first_down(v) for name, v in (("fall", fall_f), ("landed", down_f))}
    found = {name: j for name, j in found.items() if j is not None}
    if not found:  # the crossing was in the coarse samples only (rounding): end at the sample
        name, j, a = min(hits, key=hits.get), REFINE, 1.0
    else:
        name = min(found, key=found.get)
        j = found[name]
        g = fall_f if name == "fall" else down_f
        a = g[j - 1] / (g[j - 1] - g[j])  # linear between the substeps
    t_end = times[k - 1] + fine_dt * (j - 1 + a)
    x_end = fine[:, j - 1] + a * (fine[:, j] - fine[:, j - 1])
    keep = times < t_end
    return np.append(times[keep], t_end), np.column_stack([states[:, keep], x_end]), name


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
    fires; samples every ``sample_dt`` [s]. A state feedback with a CasADi ``expression`` (a
    StateFeedback) runs compiled: CVODES with the body's numbers built in, all samples in one call, an
    event located to 1/REFINE of its sample interval (``_sampled``); any other law by DOP853 with events,
    model and law called in turn (``_exact``), to the same tolerances. Returns a RecoveryRun."""
    if hasattr(law, "expression"):
        times, x, event = _sampled(body, x0, law, horizon, fall_angle, landed, sample_dt)
        t_end = float(times[-1])
    else:
        times, x, event, t_end = _exact(body, x0, law, horizon, fall_angle, landed, sample_dt)
    tau = np.array([law(t, xi, 0.0) for t, xi in zip(times, x.T)])
    frame = pd.DataFrame({"t": times, "phi": x[0], "dphi": x[1], "theta": x[2], "dtheta": x[3], "tau": tau})
    travel = body.R * x[2]
    rollback = float(np.max(np.maximum.accumulate(travel) - travel))
    if event is not None:
        outcome = event
    elif abs(x[1, -1]) < REST_RATE and abs(x[3, -1]) < REST_RATE:
        outcome = "rest"
    else:
        outcome = "moving"
    return RecoveryRun(outcome, t_end, rollback, float(np.max(np.abs(tau))), frame)


def _exact(body: WheelieBody, x0, law, horizon: float, fall_angle: float, landed, sample_dt: float):
    """``recover`` by DOP853 with located events (rtol 1e-8, atol 1e-10), for any law. Returns (times,
    states 4 × n, event name or None, t_end [s])."""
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
    event = None if sol.status != 1 else ("fall" if sol.t_events[0].size else "landed")
    return times, sol.sol(times), event, t_end
