"""Ramps in a wheelie: does the closed loop, balanced on level ground, hold its wheelie when the
ground turns into a ramp up or down, and what is the steepest ramp it holds?

A run (``sim.scenario.ramp_scenario``) rises on level ground, drives off at the reference speed and
meets the change of slope ``ramp_at`` metres on. It is *held* when the chair neither falls nor lets
its casters touch down and the state stays finite to the end; on the ramp the wheelie's balance
moves (``models.wheelie.slope_balance``: the body leans into the slope, the motor holds the chair),
so the level-ground settling bands of the families do not apply. The exact engine (event-located
DOP853, one run at a time) and the batch engine (every slope of a search in one compiled call) give
the same verdicts (tests).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from wheeliekit.errors import ConfigError
from wheeliekit.models import WheelieBody
from wheeliekit.robustness.wheelie_families import (ENGINES, StabilityCriterion, case_metrics,
                                                   simulate_cases_batch)
from wheeliekit.sim.hybrid import HybridOptions, simulate_wheelie
from wheeliekit.sim.scenario import RAMP_AT, ramp_scenario

# held: no fall, no touchdown, finite — the settling bands are those of level ground, not a ramp's
HELD = StabilityCriterion(final_phi=np.inf, final_speed=np.inf)
SLOPE_LIMIT = 0.6  # rad: |slope| must stay below this (the models' range)
RAMP_COLUMNS = {
    "slope": ("rad", "the ramp's slope after the change, + up the direction of travel"),
    "slope_deg": ("deg", "the same in degrees"),
    "speed": ("m/s", "the reference speed on the ramp"),
    "held": ("-", "no fall, no touchdown, finite to the end"),
    "reason": ("-", "why not, or 'ok'"),
    "peak_torque": ("N·m", "largest |τ| of the run"),
    "fall_s": ("s", "time of the fall, if any"),
    "touchdowns": ("-", "times the casters came down"),
}


def check_ramp(slope: float, speed: float, ramp_at: float = RAMP_AT) -> None:
    """Refuse a non-finite or out-of-range ``slope`` [rad] (|slope| < SLOPE_LIMIT), ``speed`` [m/s]
    (in (0, 3]) or distance ``ramp_at`` [m] (≥ 0) with a one-line ConfigError."""
    for name, value in (("slope", slope), ("speed", speed), ("ramp_at", ramp_at)):
        if not np.isfinite(value):
            raise ConfigError(f"{name} = {value} is not allowed; expected a finite number")
    if not abs(slope) < SLOPE_LIMIT:
        raise ConfigError(f"slope = {slope} is not allowed; expected |slope| < {SLOPE_LIMIT} rad")
    if not 0.0 < speed <= 3.0:
        raise ConfigError(f"speed = {speed} is not allowed; expected a number in (0, 3] m/s")
    if ramp_at < 0.0:
        raise ConfigError(f"ramp_at = {ramp_at} is not allowed; expected a distance ≥ 0 m")


def ramp_runs(body: WheelieBody, controller, slopes, speed: float, engine: str = "batch",
              ramp_at: float = RAMP_AT, options: HybridOptions | None = None) -> pd.DataFrame:
    """One run per slope of ``slopes`` [rad] at ``speed`` [m/s] for ``body`` under ``controller``, the
    slope changing ``ramp_at`` [m] of the axle's travel on; columns RAMP_COLUMNS. ``engine``: "batch"
    (all slopes in one compiled call) or "exact"; ``options``: the exact engine's (the batch engine
    takes its sample step and fall angle)."""
    if engine not in ENGINES:
        raise ConfigError(f"engine = {engine!r} is not allowed; expected one of {', '.join(ENGINES)}")
    slopes = [float(a) for a in np.atleast_1d(slopes)]
    for a in slopes:
        check_ramp(a, speed, ramp_at)
    scenarios = [ramp_scenario(a, speed, body.R, ramp_at) for a in slopes]
    options = options or HybridOptions()
    if engine == "batch":
        from wheeliekit.sim.wheelie_batch import WheelieBatchOptions
        o = WheelieBatchOptions(sample_dt=options.sample_dt, fall_angle=options.fall_angle)
        metrics, _ = simulate_cases_batch([body] * len(slopes), controller, scenarios, HELD, o)
    else:
        metrics = [case_metrics(simulate_wheelie(body, controller, sc, options), sc, HELD) for sc in scenarios]
    return _runs_frame(slopes, metrics, speed)


def _runs_frame(slopes, metrics: list[dict], speed: float) -> pd.DataFrame:
    """RAMP_COLUMNS of runs at ``slopes`` [rad] from their metrics (wheelie_families.case_metrics)."""
    rows = [{"slope": float(a), "slope_deg": float(np.degrees(a)), "speed": speed, "held": bool(m["stable"]),
             "reason": m["reason"], "peak_torque": m["peak_torque"], "fall_s": m["fall_s"],
             "touchdowns": m["touchdowns"]} for a, m in zip(slopes, metrics)]
    return pd.DataFrame(rows, columns=list(RAMP_COLUMNS))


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

    def to_dict(self) -> dict:
        """The limits in rad and degrees and every run."""
        return {"speed": self.speed, "max_up": self.up, "max_down": self.down,
                "max_up_deg": float(np.degrees(self.up)), "max_down_deg": float(np.degrees(self.down)),
                "step": self.step, "censored_up": self.censored_up, "censored_down": self.censored_down,
                "runs": self.runs.to_dict(orient="records")}


def _slope_grid(step: float, top: float) -> np.ndarray:
    """step, 2·step, … ≤ top [rad]."""
    if not 0.0 < step <= top < SLOPE_LIMIT:
        raise ConfigError(f"slope grid step = {step}, top = {top} is not allowed; expected 0 < step ≤ top < "
                          f"{SLOPE_LIMIT} rad")
    return np.arange(1, int(np.floor(top / step + 1e-9)) + 1) * step


def _limits(runs: pd.DataFrame, speed: float, step: float) -> "RampLimit":
    """The steepest slope held each way before the first one that is not (runs of one body)."""
    def limit(sign):
        side = runs[np.sign(runs["slope"]) == sign].sort_values("slope", key=abs)
        failed = np.flatnonzero(~side["held"].to_numpy())
        held = side["slope"].abs().to_numpy()[: failed[0] if failed.size else len(side)]
        return (float(held[-1]) if held.size else 0.0), not failed.size

    (up, cu), (down, cd) = limit(1), limit(-1)
    return RampLimit(speed, up, down, step, cu, cd, runs.reset_index(drop=True))


def largest_ramp(body: WheelieBody, controller, speed: float = 0.5, step: float = 0.01,
                 top: float = 0.4, engine: str = "batch", ramp_at: float = RAMP_AT) -> RampLimit:
    """The steepest ramp held by ``body`` under ``controller``, up and down, at ``speed`` [m/s]: slopes
    ``step``, 2·step, … ≤ ``top`` rad each way, met ``ramp_at`` [m] on, all simulated at once on the
    batch ``engine`` (or one by one on the exact one). Returns a RampLimit."""
    grid = _slope_grid(step, top)
    runs = ramp_runs(body, controller, np.concatenate([grid, -grid]), speed, engine, ramp_at)
    return _limits(runs, speed, step)


def largest_ramps(bodies: list[WheelieBody], controllers, speed: float = 0.5, step: float = 0.01,
                  top: float = 0.4, ramp_at: float = RAMP_AT) -> list[RampLimit]:
    """``largest_ramp`` for many bodies (``controllers``: one per body, or one for all) in one batch
    call: len(bodies) × 2 × (top/step) lanes; ``speed`` [m/s], ``step`` and ``top`` [rad] and
    ``ramp_at`` [m] as there. Returns one RampLimit per body."""
    from wheeliekit.sim.wheelie_batch import WheelieBatchOptions
    controllers = list(controllers) if isinstance(controllers, (list, tuple)) else [controllers] * len(bodies)
    check_ramp(top, speed, ramp_at)
    grid = _slope_grid(step, top)
    slopes = np.concatenate([grid, -grid])
    lanes = [(b, c, a) for b, c in zip(bodies, controllers) for a in slopes]
    scenarios = [ramp_scenario(float(a), speed, b.R, ramp_at) for b, _, a in lanes]
    o = WheelieBatchOptions(fall_angle=HybridOptions().fall_angle)
    metrics, _ = simulate_cases_batch([b for b, _, _ in lanes], [c for _, c, _ in lanes], scenarios, HELD, o)
    out = []
    for k in range(len(bodies)):
        chunk = metrics[k * len(slopes):(k + 1) * len(slopes)]
        out.append(_limits(_runs_frame(slopes, chunk, speed), speed, step))
    return out
