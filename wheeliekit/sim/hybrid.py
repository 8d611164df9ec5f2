"""Hybrid simulation of the whole wheelie: phase 1 (eq 19) ⇄ phase 2 (eqs 34/38), with falls.

Phase 1 holds φ = φ0 until the caster normal force reaches zero (lift-off); phase 2 runs until
φ returns to φ0 (touchdown, a plastic impact of the casters) or φ passes the rearward fall angle.
Every switch happens at the event located by the integrator, not at the next sample; inputs that
jump (reference steps, pushes) restart the integration at their breakpoints.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from wheeliekit.models import WheelieBody
from wheeliekit.models.wheelie import caster_impact, front_normal_force, ground_turn, phase1, phase2
from wheeliekit.sim.scenario import Scenario

Controller = Callable[[float, np.ndarray, float], float]  # τ = k(t, x, θ̇_r)

SERIES_COLUMNS = {
    "t": ("s", "time"), "phase": ("-", "1: four wheels down, 2: rear wheels only"),
    "phi": ("rad", "upper-body angle from the vertical, forward > 0"),
    "dphi": ("rad/s", "upper-body angular velocity"), "theta": ("rad", "rear wheel angle"),
    "dtheta": ("rad/s", "rear wheel angular velocity"), "tau": ("N·m", "rear wheel torque"),
    "effort": ("N²·s", "∫τ² dt from 0"), "dtheta_ref": ("rad/s", "wheel-speed reference"),
    "push": ("N", "horizontal force on the upper body"),
    "front_normal": ("N", "caster normal force (phase 1; NaN in phase 2)"),
}


# an events frame's columns, typed also when it is empty (pandas then guesses object)
EVENT_DTYPES = {"t": float, "kind": str, "phi": float, "dtheta": float}


@dataclass(frozen=True)
class HybridOptions:
    """Integration and event settings (SI)."""

    fall_angle: float = 0.6
    """Fall angle behind the vertical: φ < −fall_angle is a fall [rad]."""
    sample_dt: float = 0.005
    """Time between output samples [s]."""
    rtol: float = 1e-8
    """Relative tolerance of DOP853 [-]."""
    atol: float = 1e-10
    """Absolute tolerance of DOP853, in the states' units."""
    max_step: float = 0.05
    """Largest step of the integrator [s]."""
    max_evaluations: int = 200_000
    """Right-hand-side evaluations after which the run ends as ``stalled`` [-]: a law that switches
    faster than the integrator can follow (a bang-bang on φ) would otherwise run without end; a 15 s
    closed-loop run of the paper's gains takes about 7,000."""


class _Stalled(Exception):
    """Raised inside the integration when the run has used ``max_evaluations``."""


@dataclass(frozen=True)
class HybridResult:
    """Samples, events and outcome of one hybrid run."""

    frame: pd.DataFrame = field(repr=False)
    """The samples on the ``sample_dt`` grid and the final state (columns in SERIES_COLUMNS, SI)."""
    events: pd.DataFrame = field(repr=False)
    """One row per event: t [s], kind (liftoff, touchdown, fall), phi [rad], dtheta [rad/s]."""
    outcome: str
    """``completed``, ``fall`` or ``stalled`` (the integration stopped at ``max_evaluations``)."""
    t_end: float
    """When the run ended: t_final or the fall [s]."""

    def effort(self, t0: float, t1: float) -> float:
        """∫τ² dt over [t0, t1] (N²·s), from the integrated effort state."""
        f = self.frame
        return float(np.interp(t1, f["t"], f["effort"]) - np.interp(t0, f["t"], f["effort"]))

    def to_frame(self) -> pd.DataFrame:
        """A copy of the samples (columns in SERIES_COLUMNS)."""
        return self.frame.copy()

    def to_dict(self) -> dict:
        """The outcome, t_end [s] and the events (t [s], kind, phi [rad], dtheta [rad/s]) as plain dicts."""
        return {"outcome": self.outcome, "t_end": self.t_end,
                "events": self.events.to_dict(orient="records")}


class _Plant:
    """The body with its compiled model functions and the closed loop's right-hand sides."""

    def __init__(self, body: WheelieBody, controller: Controller, scenario: Scenario):
        self.body, self.p = body, body.to_vector()
        self.controller, self.scenario = controller, scenario
        ramp = body.ramp_change != 0.0  # the ground's profile only when there is one (cheaper)
        self.f1, self.f2, self.fn = phase1(ramp), phase2(ramp), front_normal_force(ramp)
        self.impact, self.turn = caster_impact(ramp), ground_turn()

    def touching(self, x) -> float:
        """φ + β(θ) − φ0 [rad]: zero when the casters touch the local ground (β = 0 without a ramp)."""
        return x[0] + float(self.turn(x[2], self.p)) - self.body.phi0 if self.body.ramp_change else x[0] - self.body.phi0

    def torque(self, t, x):
        return self.controller(t, x[:4], self.scenario.wheel_speed_reference(t))

    def normal(self, t, x):
        w = self.scenario.disturbance(t)
        return float(self.fn(x[2:4], self.torque(t, x), self.p, w, self.body.phi0, self.body.wheelbase))

    def rhs(self, phase):
        def f(t, x):
            tau = self.torque(t, x)
            F, d = self.scenario.disturbance(t)
            if phase == 1:
                dth = np.asarray(self.f1(x[2:4], tau, self.p, [0.0, F])).ravel()
                return [0.0, 0.0, dth[0], dth[1], tau * tau]
            dx = np.asarray(self.f2(x[:4], tau, self.p, [F, d])).ravel()
            return [dx[0], dx[1], dx[2], dx[3], tau * tau]
        return f

    def touchdown(self, x) -> np.ndarray:
        """Plastic caster impact (models.wheelie.caster_impact): φ̇ → 0, θ̇ += M12/M11·φ̇."""
        after = np.asarray(self.impact(x[:4], self.p, self.body.phi0)).ravel()
        return np.array([*after, x[4]])


def _counted(rhs, calls: list, limit: int):
    """``rhs`` counting its calls in ``calls[0]``; _Stalled once they pass ``limit``."""
    def f(t, x):
        calls[0] += 1
        if calls[0] > limit:
            raise _Stalled
        return rhs(t, x)
    return f


def _event(fn, direction):
    fn.terminal, fn.direction = True, direction
    return fn


def simulate_wheelie(body: WheelieBody, controller: Controller, scenario: Scenario,
                     options: HybridOptions | None = None, start_speed: float = 0.0) -> HybridResult:
    """Run ``scenario`` (speed references and pushes over time) for ``body`` under ``controller`` from
    four wheels down (φ = φ0 [rad]) rolling at ``start_speed`` [m/s] (0: at rest), through lift-off
    (eqs 42, 62), the rear-wheel phase (eqs 34, 38), touchdowns and falls, event-located (DOP853;
    ``options``: tolerances, the fall angle [rad]). Returns a HybridResult: the series (SI units) and
    the events."""
    o = options or HybridOptions()
    body = scenario.on_ground(body)
    plant = _Plant(body, controller, scenario)
    x = np.array([body.phi0, 0.0, 0.0, float(start_speed) / body.R, 0.0])
    t, phase, outcome = 0.0, 1, "completed"
    samples, events, calls = [], [], [0]
    stops = [*scenario.breakpoints(), scenario.t_final]
    grid = np.arange(0.0, scenario.t_final + 0.5 * o.sample_dt, o.sample_dt)
    while t < scenario.t_final - 1e-12 and outcome == "completed":
        if phase == 1 and plant.normal(t, x) <= 0.0:
            phase = 2
            events.append({"t": t, "kind": "liftoff", "phi": x[0], "dtheta": x[3]})
        t_stop = next(s for s in stops if s > t + 1e-12)
        if phase == 1:
            evs = [_event(lambda tt, xx: plant.normal(tt, xx), -1)]
        else:
            evs = [_event(lambda tt, xx: plant.touching(xx), 1),
                   _event(lambda tt, xx: xx[0] + o.fall_angle, -1)]
        try:
            sol = solve_ivp(_counted(plant.rhs(phase), calls, o.max_evaluations), (t, t_stop), x, method="DOP853",
                            events=evs, dense_output=True, rtol=o.rtol, atol=o.atol, max_step=o.max_step)
        except _Stalled:
            events.append({"t": t, "kind": "stalled", "phi": x[0], "dtheta": x[3]})
            outcome = "stalled"
            break
        t_new = float(sol.t[-1])
        inside = grid[(grid >= t) & (grid < t_new)]
        if inside.size:
            samples.append((phase, inside, sol.sol(inside)))
        x = sol.y[:, -1].copy()
        fired = [i for i, te in enumerate(sol.t_events) if te.size]
        t = t_new
        if not fired:
            continue
        if phase == 1:  # N_f reached zero: lift-off, continuous state
            phase = 2
            events.append({"t": t, "kind": "liftoff", "phi": x[0], "dtheta": x[3]})
        elif fired[0] == 0:  # touchdown
            x = plant.touchdown(x)
            events.append({"t": t, "kind": "touchdown", "phi": x[0], "dtheta": x[3]})
            phase = 1
        else:
            events.append({"t": t, "kind": "fall", "phi": x[0], "dtheta": x[3]})
            outcome = "fall"
    samples.append((phase, np.array([t]), x[:, None]))
    events = pd.DataFrame(events, columns=["t", "kind", "phi", "dtheta"]).astype(EVENT_DTYPES)
    return HybridResult(_frame(plant, samples), events,
                        outcome, t)


def _frame(plant: _Plant, samples) -> pd.DataFrame:
    rows = []
    for phase, ts, xs in samples:
        for k, t in enumerate(ts):
            x = xs[:, k]
            F, _ = plant.scenario.disturbance(t)
            rows.append((t, phase, *x[:4], plant.torque(t, x), x[4],
                         plant.scenario.wheel_speed_reference(t), F,
                         plant.normal(t, x) if phase == 1 else np.nan))
    return pd.DataFrame(rows, columns=list(SERIES_COLUMNS))
