"""Ramps in a wheelie: does the closed loop, balanced on level ground, hold its wheelie when the
ground turns into a ramp up or down, and what is the steepest ramp it holds?

A run (``sim.scenario.ramp_scenario``) rises on level ground, drives off at the reference speed and
meets the change of slope ``ramp_at`` metres on. It is *held* (``held_on_ramp``, the one definition
the tables, the sweep task and the CLI use) when, on the run's samples:

- the chair neither falls nor lets its casters touch down, and its state stays finite;
- it never rolls back more than ``RampDefinition.rollback`` (0.05 m): the largest fall of the axle's
  travel R·θ below its running maximum, the rise included (the lift-off itself rolls the nominal
  chair back 1.5 cm);
- it climbs (or descends) at least ``RampDefinition.climb`` (2 m) on the slope by the end — less is a
  *stall*;
- its speed is within ``RampDefinition.speed_band`` (±10 %) of the commanded speed over the last
  ``RampDefinition.hold`` (1 s) of the run.

The reason of a run that is not held is one of no lift-off, fall, touchdown, not finite, rollback,
stall, speed, the first that applies. On the ramp the wheelie's balance moves
(``models.wheelie.slope_balance``: the body leans into the slope, the motor holds the chair). Uphill,
no wheelie can be held beyond the chair's static rearward tipping angle: there the centre of mass is
behind the rear contact even with the casters down. A limit says which bound ended it
(``limit_bound``): tipping (the slope is at or beyond the tipping angle), motor (the casters never
lifted within it, or holding the wheelie still on the slope needs all of it), or controller
(neither). Traction is not modelled here (no slip): a ramp's friction demand is not checked. The exact engine
(event-located DOP853, one run at a time) and the batch engine (every slope of a search in one
compiled call) give the same verdicts (tests).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from wheeliekit.errors import ConfigError
from wheeliekit.models import WheelieBody
from wheeliekit.models.wheelie import slope_balance
from wheeliekit.robustness.wheelie_families import (ENGINES, StabilityCriterion, case_metrics,
                                                   simulate_cases_batch)
from wheeliekit.sim.hybrid import HybridOptions, simulate_wheelie
from wheeliekit.sim.scenario import RAMP_AT, RAMP_TIME_ON, ramp_scenario

SLOPE_LIMIT = 0.6  # rad: |slope| must stay below this (the models' range)


@dataclass(frozen=True)
class RampDefinition:
    """What *held on a ramp* requires (``held_on_ramp``), in SI units."""

    speed_band: float = 0.10
    """Speed within this fraction of the commanded speed over the last ``hold`` seconds [-]."""
    climb: float = 2.0
    """Distance to cover on the slope by the end of the run [m]; less is a stall."""
    rollback: float = 0.05
    """Largest roll-back allowed anywhere in the run [m] (the lift-off's own is about 0.015 m)."""
    hold: float = 1.0
    """The speed must stay in its band over this last part of the run [s]."""


RAMP = RampDefinition()


def judged_ramp(slope: float, speed: float, wheel_radius: float, ramp_at: float = RAMP_AT,
                definition: RampDefinition = RAMP):
    """The ramp run that ``held_on_ramp`` judges: ``sim.scenario.ramp_scenario`` of ``slope`` [rad] at
    ``speed`` [m/s] for wheels of ``wheel_radius`` [m], the slope ``ramp_at`` [m] on, driven on the slope
    long enough to cover ``definition.climb`` at two thirds of the speed (at least RAMP_TIME_ON, 6 s): a
    slow chair is not called a stall for want of time."""
    return ramp_scenario(slope, speed, wheel_radius, ramp_at,
                         time_on=max(RAMP_TIME_ON, 1.5 * definition.climb / abs(speed)))


def ramp_criterion(definition: RampDefinition = RAMP) -> StabilityCriterion:
    """The simulators' criterion for ramp runs judged by ``definition``: the speed monitor at its band,
    the level-ground final bands open (``held_on_ramp`` then decides)."""
    return StabilityCriterion(speed_band=definition.speed_band, final_phi=np.inf, final_speed=np.inf)


HELD = ramp_criterion()
RAMP_REASONS = ("ok", "no lift-off", "fall", "touchdown", "not finite", "rollback", "stall", "speed")
# wheelie_families.verdict's reasons for the outcomes HELD fails, by their opening words
_OUTCOMES = (("non-finite", "not finite"), ("fall", "fall"), ("no lift-off", "no lift-off"),
             ("front wheels touched down", "touchdown"))
RAMP_BOUNDS = ("tipping", "motor", "controller")
RAMP_COLUMNS = {
    "slope": ("rad", "the ramp's slope after the change, + up the direction of travel"),
    "slope_deg": ("deg", "the same in degrees"),
    "speed": ("m/s", "the reference speed on the ramp"),
    "held": ("-", "held on the ramp: no fall or touchdown, finite, no roll-back over 0.05 m, at least 2 m covered "
                  "on the slope, the speed within ±10 % of the reference over the run's last second"),
    "reason": ("-", "why not (no lift-off, fall, touchdown, not finite, rollback, stall, speed), or 'ok'"),
    "climbed_m": ("m", "distance covered on the slope by the end of the run (negative: rolled back below its foot)"),
    "final_speed": ("m/s", "the chair's speed R·θ̇ at the end of the run"),
    "rollback_m": ("m", "largest roll-back of the run: the fall of R·θ below its running maximum"),
    "peak_torque": ("N·m", "largest |τ| of the run"),
    "fall_s": ("s", "time of the fall, if any"),
    "touchdowns": ("-", "times the casters came down"),
}


def held_on_ramp(metrics: dict, scenario, wheel_radius: float,
                 definition: RampDefinition = RAMP) -> tuple[bool, str]:
    """(held, reason) of one ramp run: its ``metrics`` (``case_metrics`` or ``batch_metrics`` keys, the
    speed monitor at ``definition.speed_band``), its ``scenario`` (``ramp_scenario``: the speed and where
    the slope starts) and the chair's ``wheel_radius`` [m], judged by ``definition`` (the module's
    docstring)."""
    if not metrics["stable"]:  # HELD fails a run only on these (its final bands are open)
        text = str(metrics["reason"])
        return False, next((reason for prefix, reason in _OUTCOMES if text.startswith(prefix)), text)
    if wheel_radius * metrics["max_retreat"] > definition.rollback:
        return False, "rollback"
    if _climbed(metrics, scenario, wheel_radius) < definition.climb:
        return False, "stall"
    settled = metrics["settle_speed_s"]
    window = scenario.t_final - scenario.t_rise - definition.hold
    if not np.isfinite(settled) or settled > window:
        return False, "speed"
    return True, "ok"


def _climbed(metrics: dict, scenario, wheel_radius: float) -> float:
    """Distance covered on the slope [m]: the axle's travel R·θ(end) past the ramp's foot."""
    return wheel_radius * metrics["final_theta"] - scenario.ramp_at


def limit_bound(slope: float, body: WheelieBody, rear_tip: float | None, torque_max: float | None,
                reason: str = "") -> str:
    """Which bound a ramp limit met at the first slope not held, ``slope`` [rad], for the chair ``body``
    (the run's ``reason``, RAMP_REASONS): "tipping" uphill at or beyond its static rearward tipping angle
    ``rear_tip`` [rad] (None: unknown); "motor" when the casters never lifted within ``torque_max``
    [N·m] (None: unbounded) or holding the wheelie still on that slope, (Mc + Mr)·g·R·|sin α|
    (``models.wheelie.slope_balance``), needs it or more; else "controller": the law, not the chair or
    its motor, ended it (a speed error, a roll-back or a fall it caused)."""
    if rear_tip is not None and slope > 0 and slope >= rear_tip:
        return "tipping"
    _, holding = slope_balance(replace(body, slope=float(slope)))
    if torque_max is not None and (reason == "no lift-off" or abs(holding) >= torque_max):
        return "motor"
    return "controller"


MAX_RAMP_AT = 50.0  # m: the farthest start of a ramp (a run covers it at the reference speed)


def check_ramp(slope: float, speed: float, ramp_at: float = RAMP_AT) -> None:
    """Refuse a non-finite or out-of-range ``slope`` [rad] (|slope| < SLOPE_LIMIT), ``speed`` [m/s]
    (in (0, 3]) or distance ``ramp_at`` [m] (in [0, MAX_RAMP_AT]) with a one-line ConfigError."""
    for name, value in (("slope", slope), ("speed", speed), ("ramp_at", ramp_at)):
        if not np.isfinite(value):
            raise ConfigError(f"{name} = {value} is not allowed; expected a finite number")
    if not abs(slope) < SLOPE_LIMIT:
        raise ConfigError(f"slope = {slope} is not allowed; expected |slope| < {SLOPE_LIMIT} rad")
    if not 0.0 < speed <= 3.0:
        raise ConfigError(f"speed = {speed} is not allowed; expected a number in (0, 3] m/s")
    if not 0.0 <= ramp_at <= MAX_RAMP_AT:
        raise ConfigError(f"ramp_at = {ramp_at} is not allowed; expected a distance in [0, {MAX_RAMP_AT:g}] m "
                          "(the run lasts until the chair has covered it)")


def ramp_runs(body: WheelieBody, controller, slopes, speed: float, engine: str = "batch",
              ramp_at: float = RAMP_AT, options: HybridOptions | None = None,
              definition: RampDefinition = RAMP) -> pd.DataFrame:
    """One run per slope of ``slopes`` [rad] at ``speed`` [m/s] for ``body`` under ``controller``, the
    slope changing ``ramp_at`` [m] of the axle's travel on; columns RAMP_COLUMNS. ``engine``: "batch"
    (all slopes in one compiled call) or "exact"; ``options``: the exact engine's (the batch engine
    takes its sample step and fall angle); ``definition``: what held means (RampDefinition)."""
    if engine not in ENGINES:
        raise ConfigError(f"engine = {engine!r} is not allowed; expected one of {', '.join(ENGINES)}")
    slopes = [float(a) for a in np.atleast_1d(slopes)]
    for a in slopes:
        check_ramp(a, speed, ramp_at)
    scenarios = [judged_ramp(a, speed, body.R, ramp_at, definition) for a in slopes]
    options, criterion = options or HybridOptions(), ramp_criterion(definition)
    if engine == "batch":
        from wheeliekit.sim.wheelie_batch import WheelieBatchOptions
        o = WheelieBatchOptions(sample_dt=options.sample_dt, fall_angle=options.fall_angle)
        metrics, _ = simulate_cases_batch([body] * len(slopes), controller, scenarios, criterion, o)
    else:
        metrics = [case_metrics(simulate_wheelie(body, controller, sc, options), sc, criterion) for sc in scenarios]
    return _runs_frame(slopes, metrics, speed, scenarios, body.R, definition)


def _runs_frame(slopes, metrics: list[dict], speed: float, scenarios, wheel_radius: float,
                definition: RampDefinition = RAMP) -> pd.DataFrame:
    """RAMP_COLUMNS of runs at ``slopes`` [rad] from their metrics (wheelie_families.case_metrics) and
    scenarios, judged by ``held_on_ramp`` under ``definition`` for a chair of ``wheel_radius`` [m]."""
    rows = []
    for a, m, sc in zip(slopes, metrics, scenarios):
        held, reason = held_on_ramp(m, sc, wheel_radius, definition)
        rows.append({"slope": float(a), "slope_deg": float(np.degrees(a)), "speed": speed, "held": held,
                     "reason": reason, "climbed_m": _climbed(m, sc, wheel_radius),
                     "final_speed": wheel_radius * m["final_dtheta"], "rollback_m": wheel_radius * m["max_retreat"],
                     "peak_torque": m["peak_torque"], "fall_s": m["fall_s"], "touchdowns": m["touchdowns"]})
    return pd.DataFrame(rows, columns=list(RAMP_COLUMNS))


def judge_ramp_metrics(metrics: list[dict], scenarios, wheel_radii) -> list[dict]:
    """``metrics`` of ramp runs (case_metrics or batch_metrics keys) with "stable" and "reason" replaced by
    ``held_on_ramp``'s verdict for each run's scenario (``scenarios``: one per run, or one for all) and
    chair (``wheel_radii`` [m], one per run, or one for all): what the sweep task and the CLI report as
    "stable" on a ramp."""
    scenarios = list(scenarios) if isinstance(scenarios, (list, tuple)) else [scenarios] * len(metrics)
    radii = np.broadcast_to(np.asarray(wheel_radii, float), (len(metrics),))
    out = []
    for m, sc, radius in zip(metrics, scenarios, radii):
        held, reason = held_on_ramp(m, sc, float(radius))
        out.append({**m, "stable": held, "reason": reason})
    return out


def judge_ramp_run(run, scenario, wheel_radii):
    """The FamilyRun ``run`` of ramp runs (``run_cases`` with HELD) with its summary's "stable" and "reason" replaced
    by ``held_on_ramp``'s verdict in ``scenario`` for each case's chair (``wheel_radii`` [m], one per
    case, or one for all). Returns a new FamilyRun."""
    rows = run.summary.to_dict(orient="records")
    judged = judge_ramp_metrics(rows, scenario, wheel_radii)
    summary = run.summary.assign(stable=[m["stable"] for m in judged], reason=[m["reason"] for m in judged])
    return replace(run, summary=summary)


@dataclass(frozen=True)
class RampLimit:
    """The steepest ramp held up and down at one speed [m/s], in rad and degrees, from a grid of
    slopes ``step`` rad apart (the first slope not held ends the search on each side), and the runs."""

    speed: float
    """The reference speed [m/s]."""
    up: float
    """Steepest uphill slope held [rad] (0 if none)."""
    down: float
    """Steepest downhill slope held, as a positive number [rad] (0 if none)."""
    step: float
    """The grid's spacing [rad]: the limits are within one step."""
    censored_up: bool
    """Every uphill slope of the grid was held: the limit is at least ``up``."""
    censored_down: bool
    """Every downhill slope of the grid was held: the limit is at least ``down``."""
    runs: pd.DataFrame = field(repr=False)
    """Every run, one row per slope (RAMP_COLUMNS)."""
    up_reason: str = ""
    """Why the first uphill slope beyond ``up`` was not held (RAMP_REASONS); "" when censored."""
    down_reason: str = ""
    """Why the first downhill slope beyond ``down`` was not held; "" when censored."""
    up_bound: str = ""
    """Which bound ended the uphill search (RAMP_BOUNDS: tipping, motor, controller); "" when censored."""
    down_bound: str = ""
    """Which bound ended the downhill search; "" when censored."""

    def to_dict(self) -> dict:
        """The limits in rad and degrees and every run."""
        return {"speed": self.speed, "max_up": self.up, "max_down": self.down,
                "max_up_deg": float(np.degrees(self.up)), "max_down_deg": float(np.degrees(self.down)),
                "step": self.step, "censored_up": self.censored_up, "censored_down": self.censored_down,
                "up_reason": self.up_reason, "down_reason": self.down_reason, "up_bound": self.up_bound,
                "down_bound": self.down_bound, "runs": self.runs.to_dict(orient="records")}


def _slope_grid(step: float, top: float) -> np.ndarray:
    """step, 2·step, … ≤ top [rad]."""
    if not 0.0 < step <= top < SLOPE_LIMIT:
        raise ConfigError(f"slope grid step = {step}, top = {top} is not allowed; expected 0 < step ≤ top < "
                          f"{SLOPE_LIMIT} rad")
    return np.arange(1, int(np.floor(top / step + 1e-9)) + 1) * step


def _limits(runs: pd.DataFrame, speed: float, step: float, body: WheelieBody, rear_tip: float | None = None,
            torque_max: float | None = None) -> "RampLimit":
    """The steepest slope held each way before the first one that is not (runs of ``body``), with the
    first failure's reason and bound (``limit_bound``: ``rear_tip`` [rad], ``torque_max`` [N·m])."""
    def limit(sign):
        side = runs[np.sign(runs["slope"]) == sign].sort_values("slope", key=abs)
        failed = np.flatnonzero(~side["held"].to_numpy())
        held = side["slope"].abs().to_numpy()[: failed[0] if failed.size else len(side)]
        if not failed.size:
            return (float(held[-1]) if held.size else 0.0), True, "", ""
        first = side.iloc[failed[0]]
        return ((float(held[-1]) if held.size else 0.0), False, str(first["reason"]),
                limit_bound(float(first["slope"]), body, rear_tip, torque_max, str(first["reason"])))

    (up, cu, ur, ub), (down, cd, dr, db) = limit(1), limit(-1)
    return RampLimit(speed, up, down, step, cu, cd, runs.reset_index(drop=True), ur, dr, ub, db)


def largest_ramp(body: WheelieBody, controller, speed: float = 0.5, step: float = 0.01,
                 top: float = 0.4, engine: str = "batch", ramp_at: float = RAMP_AT,
                 rear_tip: float | None = None, definition: RampDefinition = RAMP) -> RampLimit:
    """The steepest ramp held by ``body`` under ``controller``, up and down, at ``speed`` [m/s]: slopes
    ``step``, 2·step, … ≤ ``top`` rad each way, met ``ramp_at`` [m] on, all simulated at once on the
    batch ``engine`` (or one by one on the exact one); ``rear_tip``: the chair's static rearward tipping
    angle [rad], for the bound that ends the uphill search; ``definition``: what held means. Returns a
    RampLimit."""
    grid = _slope_grid(step, top)
    runs = ramp_runs(body, controller, np.concatenate([grid, -grid]), speed, engine, ramp_at,
                     definition=definition)
    return _limits(runs, speed, step, body, rear_tip, getattr(controller, "torque_max", None))


def largest_ramps(bodies: list[WheelieBody], controllers, speed: float = 0.5, step: float = 0.01,
                  top: float = 0.4, ramp_at: float = RAMP_AT, rear_tips=None,
                  definition: RampDefinition = RAMP) -> list[RampLimit]:
    """``largest_ramp`` for many bodies (``controllers``: one per body, or one for all) in one batch
    call: len(bodies) × 2 × (top/step) lanes; ``speed`` [m/s], ``step`` and ``top`` [rad], ``ramp_at``
    [m], the bodies' ``rear_tips`` [rad] (None: unknown) and ``definition`` as there. Returns one
    RampLimit per body."""
    from wheeliekit.sim.wheelie_batch import WheelieBatchOptions
    controllers = list(controllers) if isinstance(controllers, (list, tuple)) else [controllers] * len(bodies)
    check_ramp(top, speed, ramp_at)
    grid = _slope_grid(step, top)
    slopes = np.concatenate([grid, -grid])
    lanes = [(b, c, a) for b, c in zip(bodies, controllers) for a in slopes]
    scenarios = [judged_ramp(float(a), speed, b.R, ramp_at, definition) for b, _, a in lanes]
    o = WheelieBatchOptions(fall_angle=HybridOptions().fall_angle)
    metrics, _ = simulate_cases_batch([b for b, _, _ in lanes], [c for _, c, _ in lanes], scenarios,
                                      ramp_criterion(definition), o)
    rear_tips = [None] * len(bodies) if rear_tips is None else list(rear_tips)
    out = []
    for k, (body, law) in enumerate(zip(bodies, controllers)):
        part = slice(k * len(slopes), (k + 1) * len(slopes))
        frame = _runs_frame(slopes, metrics[part], speed, scenarios[part], body.R, definition)
        out.append(_limits(frame, speed, step, body, rear_tips[k], getattr(law, "torque_max", None)))
    return out
