"""Time-varying inputs of a wheelie run: wheel-speed reference and a push on the upper body."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Step:
    """A value that holds from ``start`` (s) until ``stop`` (s, or for ever)."""

    start: float
    value: float
    stop: float | None = None

    def at(self, t: float) -> float:
        return self.value if self.start <= t and (self.stop is None or t < self.stop) else 0.0


@dataclass(frozen=True)
class Scenario:
    """θ̇_r(t) (rad/s) as a sum of steps, a horizontal push F(t) (N) at ``push_height`` (m along
    the upper body's axis from the axle), ``t_final`` (s) and the end of the rise ``t_rise`` (s)."""

    name: str
    t_final: float
    t_rise: float
    reference: tuple[Step, ...] = ()
    push: tuple[Step, ...] = ()
    push_height: float = 1.0
    meta: dict = field(default_factory=dict)

    def wheel_speed_reference(self, t: float) -> float:
        return sum(s.at(t) for s in self.reference)

    def disturbance(self, t: float) -> tuple[float, float]:
        return sum(s.at(t) for s in self.push), self.push_height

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
    """The rise alone: all references zero, no push."""
    return Scenario("rise", t_final=t_final, t_rise=t_final)
