"""What a wheelie run meets: the wheel-speed reference and a push on the upper body over time, and
the ground along the way (a ramp: a change of slope at some distance)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace


@dataclass(frozen=True)
class Step:
    """A value that holds from ``start`` (s) until ``stop`` (s, or for ever)."""

    start: float
    value: float
    stop: float | None = None

    def at(self, t: float) -> float:
        """The step's value at time t [s]: ``value`` from ``start`` until ``stop``, else 0."""
        return self.value if self.start <= t and (self.stop is None or t < self.stop) else 0.0


@dataclass(frozen=True)
class Scenario:
    """θ̇_r(t) [rad/s] as a sum of steps (``reference``), a horizontal push F(t) [N] as a sum of steps (``push``)
    at ``push_height`` [m] along the upper body's axis from the axle, ``t_final`` [s] and the end of the rise
    ``t_rise`` [s]; the ground's slope changes by ``ramp_change`` [rad] (+ steeper up) once the axle has travelled
    ``ramp_at`` [m] — none by default (models.wheelie describes the rounded change). ``name`` and ``meta`` (its
    source and settings) label the scenario."""

    name: str
    t_final: float
    t_rise: float
    reference: tuple[Step, ...] = ()
    push: tuple[Step, ...] = ()
    push_height: float = 1.0
    meta: dict = field(default_factory=dict)
    ramp_at: float = 0.0
    ramp_change: float = 0.0

    def on_ground(self, body):
        """The body (a WheelieBody) with this scenario's ramp; the same body without one."""
        if self.ramp_change == 0.0:
            return body
        return replace(body, ramp_at=self.ramp_at, ramp_change=self.ramp_change)

    def wheel_speed_reference(self, t: float) -> float:
        """θ̇_r(t) [rad/s]: the sum of the reference steps at time t [s]."""
        return sum(s.at(t) for s in self.reference)

    def disturbance(self, t: float) -> tuple[float, float]:
        """(F [N], its height along the upper body [m]) at time t [s]: the sum of the push steps."""
        return sum(s.at(t) for s in self.push), self.push_height

    def describe(self, wheel_radius: float | None = None) -> str:
        """What this scenario applies, in words and SI units, for a page's subtitle: the rise, each
        reference step (as a speed in m/s when ``wheel_radius`` [m] is given), each push, the ramp and
        the final time — only what is applied."""
        parts = [f"rise 0–{self.t_rise:g} s"]
        for step in self.reference:
            speed = f" ({step.value * wheel_radius:.2f} m/s)" if wheel_radius else ""
            until = f" until {step.stop:g} s" if step.stop is not None else ""
            parts.append(f"θ̇_r = {step.value:.3g} rad/s{speed} from {step.start:g} s{until}")
        for push in self.push:
            length = f" for {push.stop - push.start:g} s" if push.stop is not None else ""
            parts.append(f"a {push.value:g} N push{length} at {push.start:g} s, {self.push_height:g} m above "
                         "the axle")
        if self.ramp_change:
            way = "uphill" if self.ramp_change > 0 else "downhill"
            parts.append(f"the ground's slope changes by {self.ramp_change:+.4g} rad "
                         f"({math.degrees(self.ramp_change):+.2f}°, {way}) {self.ramp_at:g} m on")
        if not self.push:
            parts.append("no push")
        return "; ".join(parts) + f"; to {self.t_final:g} s"

    def breakpoints(self) -> list[float]:
        """Times where an input jumps: the integrator restarts there."""
        times = {s.start for s in (*self.reference, *self.push)}
        times |= {s.stop for s in (*self.reference, *self.push) if s.stop is not None}
        return sorted(t for t in times if 0.0 < t < self.t_final)


def seed000_scenario() -> Scenario:
    """Paper §5.3: rise 0–5 s; θ̇_r = 1 rad/s from 5 s; 10 N for 0.1 s at 10 s, 1 m up; to 15 s."""
    return Scenario("seed000", t_final=15.0, t_rise=5.0, reference=(Step(5.0, 1.0),),
                    push=(Step(10.0, 10.0, 10.1),), push_height=1.0,
                    meta={"source": "seed 000 paper §5.3"})


def rise_scenario(t_final: float = 5.0) -> Scenario:
    """The rise alone, over ``t_final`` [s]: all references zero, no push."""
    return Scenario("rise", t_final=t_final, t_rise=t_final)


RAMP_AT = 2.0  # m of the axle's travel: the rise's own travel (under 1 m for the seed's users) is behind
RAMP_TIME_ON = 6.0  # s driven on the ramp at the reference speed before the run ends


def ramp_scenario(slope: float, speed: float, wheel_radius: float, ramp_at: float = RAMP_AT,
                  t_rise: float = 5.0, time_on: float = RAMP_TIME_ON) -> Scenario:
    """The wheelie balanced on level ground meets a ramp: the rise (0 … t_rise s, θ̇_r = 0), then
    θ̇_r = speed / wheel_radius (``speed`` m/s, forward > 0), the slope changing by ``slope`` rad
    (+ up, − down) once the axle has travelled ``ramp_at`` m, and ``time_on`` s beyond the time the
    reference takes to get there. No push."""
    rate = speed / wheel_radius
    reach = ramp_at / abs(speed) if speed else 0.0
    return Scenario("ramp", t_final=t_rise + reach + time_on, t_rise=t_rise,
                    reference=(Step(t_rise, rate),), ramp_at=ramp_at, ramp_change=slope,
                    meta={"slope": slope, "speed": speed, "ramp_at": ramp_at,
                          "source": "ramp: level ground, then the slope (seed 000 §1: what a wheelie is for)"})
