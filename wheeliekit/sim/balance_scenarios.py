"""Scenarios of seed 001 §6.2–6.4 for the self-balancing chair, as smooth input profiles.

A profile is a sum of smooth ramps (C² "smootherstep" transitions, so the prescribed lean has the
second derivative eq 4.49 needs); pulses are rectangular. Times in s, angles in rad, forces in N.
Where the thesis gives no time (the ω_ref ramps of Fig. 6.2), the reading is ours and says so.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from wheeliekit.errors import UnknownNameError


def _smooth(s):
    s = np.clip(s, 0.0, 1.0)
    return s ** 3 * (10 - 15 * s + 6 * s ** 2), 30 * s ** 2 * (1 - s) ** 2, 60 * s * (1 - s) * (1 - 2 * s)


@dataclass(frozen=True)
class Ramp:
    """From 0 to ``delta`` between t0 and t1 (smootherstep)."""

    t0: float
    t1: float
    delta: float

    def eval(self, t: float) -> tuple[float, float, float]:
        """The ramp's value and its first two time derivatives at t [s]."""
        T = self.t1 - self.t0
        y, dy, ddy = _smooth((t - self.t0) / T)
        inside = self.t0 < t < self.t1
        return self.delta * y, (self.delta * dy / T if inside else 0.0), (self.delta * ddy / T ** 2 if inside else 0.0)


@dataclass(frozen=True)
class Profile:
    """A signal built from ramps plus a constant level; ``eval`` gives its value and first two derivatives."""

    ramps: tuple[Ramp, ...] = ()
    """The ramps, summed."""
    level: float = 0.0
    """Constant added to the ramps, in the signal's unit."""

    def eval(self, t: float) -> tuple[float, float, float]:
        """Value and first two time derivatives at t [s]: the level plus every ramp."""
        out = np.array([self.level, 0.0, 0.0])
        for r in self.ramps:
            out += r.eval(t)
        return tuple(out)

    def value(self, t: float) -> float:
        """The profile's value at t [s]."""
        return self.eval(t)[0]


def plateau(t0, t1, t2, t3, level) -> tuple[Ramp, Ramp]:
    """0 → level over [t0, t1], back to 0 over [t2, t3]."""
    return Ramp(t0, t1, level), Ramp(t2, t3, -level)


@dataclass(frozen=True)
class Pulses:
    """Rectangular pulses: (start, duration, value)."""

    pulses: tuple[tuple[float, float, float], ...] = ()

    def value(self, t: float) -> float:
        """Sum of the pulses running at t [s] (each over [start, start + duration))."""
        return sum(v for s, dur, v in self.pulses if s <= t < s + dur)

    def breakpoints(self):
        """Every pulse's start and end [s], where the input jumps."""
        return [p for s, dur, _ in self.pulses for p in (s, s + dur)]


@dataclass(frozen=True)
class Noise:
    """Gaussian values held for 1/rate s (rate in Hz), from ``start``; seeded.

    ``sigma``: the standard deviation, in the signal's unit (N·m for the terrain moments); ``rate`` [Hz]: draws per
    second; ``start`` [s]: the first draw (0 before it); ``t_final`` [s]: the last draw (held after it); ``seed``:
    of the draws."""

    sigma: float
    rate: float
    start: float
    t_final: float
    seed: int = 0

    def value(self, t: float) -> float:
        """The held Gaussian value at t [s]: 0 before ``start``, then one seeded draw per 1/rate s."""
        if t < self.start:
            return 0.0
        k = int((t - self.start) * self.rate)
        values = np.random.default_rng(self.seed).normal(0.0, self.sigma, int(self.t_final * self.rate) + 2)
        return float(values[min(k, values.size - 1)])


@dataclass(frozen=True)
class BalanceScenario:
    """A seed-001 scenario: duration [s]; the user's lean θ4 and lateral lean α4 [rad], the speed
    references and the slope as profiles; pushes on the chassis [N] and terrain moments on the
    wheels [N·m] (eq 4.43) with their noise, and the initial state (v, ω, θ̇3, θ3)."""

    name: str
    """The scenario's name (SCENARIO_NAMES)."""
    t_final: float
    """Duration [s]."""
    lean: Profile = Profile()
    """The user's lean θ4(t) [rad]."""
    lateral: Profile = Profile()
    """The user's lateral lean α4(t) [rad]."""
    v_ref: Profile = Profile()
    """The speed reference [m/s]."""
    omega_ref: Profile = Profile()
    """The turning-rate reference [rad/s]."""
    slope: Profile = Profile()
    """The ground's slope β(t) [rad], uphill > 0."""
    chassis_force: Pulses = Pulses()
    """Horizontal pushes F on the chassis at height h_C [N]."""
    terrain: Pulses = Pulses()
    """Terrain moments F_I on both wheels [N·m] (eq 4.43)."""
    terrain_noise: Noise | None = None
    """Held Gaussian noise added to the terrain moments [N·m]; None: none."""
    h_C: float = 0.35
    """Height of the chassis push [m] (§6.2: the user's centre-of-mass height)."""
    x0: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    """The initial state (v, ω, θ̇3, θ3) [m/s, rad/s, rad/s, rad]."""
    meta: dict = field(default_factory=dict)
    """Free notes carried with the scenario (the simulators do not read them)."""

    def terrain_force(self, t: float) -> float:
        """The terrain moment F_I [N·m] on each wheel at t [s]: the terrain pulses plus the noise, if any."""
        noise = self.terrain_noise.value(t) if self.terrain_noise else 0.0
        return self.terrain.value(t) + noise

    def breakpoints(self) -> list[float]:
        """Times in (0, t_final) [s] where an input jumps (the pulses' edges, the noise's steps); the
        simulators restart the integration there."""
        pts = set(self.chassis_force.breakpoints()) | set(self.terrain.breakpoints())
        if self.terrain_noise:
            n = self.terrain_noise
            pts |= {n.start + k / n.rate for k in range(int((self.t_final - n.start) * n.rate) + 1)}
        return sorted(p for p in pts if 0.0 < p < self.t_final)


def _trajectory(mode: str) -> BalanceScenario:
    # ω_ref ramps at 0.15 rad/s² to ±0.3 rad/s (§6.2); their times are our reading of Fig. 6.2.
    omega = Profile((*plateau(6.0, 8.0, 10.0, 12.0, 0.3), *plateau(15.0, 17.0, 19.0, 21.0, -0.3)))
    lateral = Profile(tuple(Ramp(r.t0, r.t1, r.delta) for r in omega.ramps))  # α4 ∝ ω_ref, ±0.3 rad
    if mode == "freerun":  # lean 0 → 0.05 → 0 over 1–4 s, 0 → −0.05 → 0 over 15–18 s
        lean = Profile((*plateau(1.0, 2.5, 2.5, 4.0, 0.05), *plateau(15.0, 16.5, 16.5, 18.0, -0.05)))
        return BalanceScenario("trajectory", 24.0, lean=lean, lateral=lateral, omega_ref=omega)
    if mode == "indoor":  # lean 0.1 rad from 2 to 18 s
        return BalanceScenario("trajectory", 24.0, lean=Profile(plateau(1.5, 2.5, 17.5, 18.5, 0.1)),
                               lateral=lateral, omega_ref=omega)
    # joystick: v_ref ramps at 0.25 m/s² to 0.5 m/s; no lean
    return BalanceScenario("trajectory", 24.0, v_ref=Profile(plateau(1.0, 3.0, 17.0, 19.0, 0.5)),
                           omega_ref=omega)


def balance_scenario(name: str, mode: str, seed: int = 0) -> BalanceScenario:
    """The named §6.2–6.4 scenario for a mode (the trajectory differs by mode).

    ``name``: one of SCENARIO_NAMES; ``mode``: freerun, indoor or joystick (joystick also cruises at 0.5 m/s on
    the terrain and slope scenarios); ``seed``: of the terrain noise. UnknownNameError for an unknown name."""
    doubling = tuple((float(k), 0.1, 2.0 ** (k - 1)) for k in range(1, 10))  # 1 → 256 N
    quarter = tuple((float(k), 0.1, 0.25 * 2.0 ** (k - 1)) for k in range(1, 10))  # 0.25 → 64 N
    v0 = (0.5, 0.0, 0.0, 0.0)
    cruise = Profile(level=0.5) if mode == "joystick" else Profile()  # keep the initial 0.5 m/s
    scenarios = {
        "trajectory": lambda: _trajectory(mode),
        "chassis-pulses": lambda: BalanceScenario("chassis-pulses", 10.0, chassis_force=Pulses(doubling)),
        "terrain-pulses": lambda: BalanceScenario("terrain-pulses", 10.0, terrain=Pulses(quarter), x0=v0,
                                                  v_ref=cruise),
        "terrain-noise": lambda: BalanceScenario("terrain-noise", 10.0, x0=v0, v_ref=cruise,
                                                 terrain_noise=Noise(10.0, 10.0, 0.0, 10.0, seed)),
        "slopes": lambda: BalanceScenario(
            "slopes", 10.0, slope=Profile((*plateau(0.5, 1.0, 3.0, 3.5, 0.1), *plateau(3.5, 4.0, 8.0, 8.5, -0.1))),
            lean=Profile(plateau(0.5, 1.0, 3.0, 3.5, 0.1)) if mode != "joystick" else Profile(),
            v_ref=Profile((Ramp(0.0, 2.0, 0.5),)) if mode == "joystick" else Profile()),
        "push-50N": lambda: BalanceScenario("push-50N", 10.0, chassis_force=Pulses(((1.0, 7.0, 50.0),))),
        "initial-tilt": lambda: BalanceScenario("initial-tilt", 10.0, x0=(0.0, 0.0, 0.0, 0.1)),
    }
    if name not in scenarios:
        raise UnknownNameError("scenario", name, list(scenarios))
    return scenarios[name]()


SCENARIO_NAMES = ("trajectory", "chassis-pulses", "terrain-pulses", "terrain-noise", "slopes",
                  "push-50N", "initial-tilt")
