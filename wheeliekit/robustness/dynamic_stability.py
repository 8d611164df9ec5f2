"""Dynamic stability of the seed-000 chair, in the manner of ISO 7176-2: what a start, a stop and a
braked roll-back at the motor's bound do to the occupied chair on a slope.

The battery (``dynamic_battery``) runs each manoeuvre on each slope (default 0°, 3°, 6°, 10°) with each
controller and scores what happens, 3 (best) to 0 (worst):

- **start** (``start_uphill``): from rest, four wheels down, facing uphill (slope +α); the torque at the
  wheels ramps from 0 to the motor's bound τ_max over ``ramp_time`` (0.5 s) and is held to the end of
  the run (``duration``, 3 s): a start that keeps going. Phases 1 ⇄ 2 (``sim.hybrid``).
- **stop forward** (``stop_downhill``): rolling forward at ``speed`` (1.5 m/s) down the slope (−α),
  four wheels down; a brake torque ramps to τ_max over ``brake_ramp`` (0.2 s). Phase 1 and the
  forward-tipping phase 3 (``sim.forward_tip``).
- **stop reverse** (``stop_reverse_uphill``): rolling backward at ``reverse_speed`` (1.0 m/s) down an
  uphill (facing up, slope +α, θ̇ < 0); a brake torque ramps to τ_max over ``brake_ramp``. Its
  reaction pitches the chair back, and may lift the casters. Phases 1 ⇄ 2.
- **step down** (``step_down_5cm``, ``step_down_10cm``: one manoeuvre per depth of ``step_depths``):
  coasting (τ = 0) at ``step_speed`` (1.0 m/s) down the slope (−α) off a step down
  (``robustness.step_down``: the chair in free coordinates with unilateral contacts). Its score is the
  step's own (``step_down.STEP_SCORES``: a wheel going down at the edge is the step, not a lift; 2 a
  lift elsewhere, 1 the casters up at the end, 0 a tip either way); it needs no motor, so the
  controllers do not change it (the paper's gains are not applied: the run is the coasting one).

A brake torque opposes the wheels' rotation, τ = −τ_b·sat(θ̇/ω_b) with ω_b = ``brake_band``
(0.5 rad/s): at the bound while the wheels turn faster than ω_b, smaller near rest (a brake does not
drive the chair the other way; on a slope steeper than the motor can hold the chair creeps).

Controllers: ``none``, the manoeuvre's torque alone (the user's push or brake through the motor,
no balance assist); ``paper``, the same until the casters first lift, then the paper's gains (PAPER_K,
y = (φ, φ̇, θ̇), speed reference 0, saturated at τ_max) command the motor while the casters are up —
the assist that catches a wheelie — and, once they are down again, the manoeuvre's torque capped so
that the casters keep CASTER_RESERVE (1 N) of load. Phase 1 keeps φ = φ0, φ̇ = 0 exactly in the
simulator's state, so the law sees the lift-off in the state it is given. Braking forward never lifts
the casters, so the stop forward runs the same under both.

Scores. Backward (start, stop reverse): 3 the casters stay down; 2 they lift and are down again at the
end (a transient wheelie); 1 the chair is still on its rear wheels at the end (a wheelie that
persists); 0 it tips backwards: the simulator's fall event, φ < −``HybridOptions.fall_angle``
(0.6 rad, the upper body 34° behind the ground's normal; the chair has no anti-tippers). The
geometric condition — the whole chair's centre of mass behind the rear contact — is not used: in a
wheelie whose wheels roll it is the balance point itself (``models.wheelie.slope_balance``), crossed
back and forth by every balancing law, not a point of no return. Forward (stop forward): 3 the rear
wheels keep their load; 2 they unload — phase 1's N_r reaches 0 — but cannot lift (the run ends
"unloaded": braking alone makes the rear wheels skid first, ``sim.forward_tip``), or they lift and
land; 0 the chair tips forward over its casters (γ ≥ ``tipping_pitch``) or leaves the ground.

Not modelled (ISO 7176-2 measures them on the real chair): tyre compliance, caster swivel and
flutter, anti-tipper geometry, slip of the wheels, the user's own reaction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from wheeliekit.control.wheelie import PAPER_K
from wheeliekit.errors import ConfigError
from wheeliekit.models import WheelieBody, compose
from wheeliekit.models.forward_tip import tipping_pitch
from wheeliekit.models.wheelie import front_normal_force
from wheeliekit.params.wheelie import WheelieParams
from wheeliekit.sim.forward_tip import ForwardTipOptions, simulate_forward_tip
from wheeliekit.sim.hybrid import HybridOptions, simulate_wheelie
from wheeliekit.sim.scenario import Scenario

CONTROLLERS = ("none", "paper")
"""The controllers the battery knows: the manoeuvre's torque alone, or with the paper's gains once the
casters lift."""
MANOEUVRES = ("start", "stop_forward", "stop_reverse", "step_down_5cm", "step_down_10cm")
"""The battery's manoeuvres, in order (module docstring), with the default step depths (``step_manoeuvre``)."""
BACKWARD = ("start", "stop_reverse")
"""The manoeuvres that can tip the chair backwards (dynamic_rear_score)."""
FORWARD = ("stop_forward", "step_down_5cm", "step_down_10cm")
"""The manoeuvres that can tip it forwards (dynamic_forward_score; any step depth's ``step_manoeuvre``)."""
DEFAULT_SLOPES_DEG = (0.0, 3.0, 6.0, 10.0)
"""The slopes [°] of the battery by default."""
SLOPE_LIMIT_DEG = 20.0
"""The steepest slope [°] the battery accepts."""
CASTER_RESERVE = 1.0
"""The casters' load [N] the paper assist keeps after a touchdown (``_Assisted``)."""

SCORE_MEANINGS = {
    3: "no lift: the wheels that would unload keep their load",
    2: "a transient lift (casters lift and come down), or the rear wheels unload (would skid) or lift and land",
    1: "a wheelie that persists: on the rear wheels at the run's end",
    0: "a tip: backwards past the fall pitch, or forwards over the casters",
}
"""What each score means, in words."""

DYNAMIC_COLUMNS = {
    "controller": ("-", "none: the manoeuvre's torque alone; paper: the paper's gains (PAPER_K, reference 0, "
                        "saturated at torque_max) from the casters' first lift on"),
    "manoeuvre": ("-", "start: from rest up the slope, τ ramped to torque_max and held; stop_forward: braking "
                       "at torque_max from speed down the slope; stop_reverse: braking at torque_max a backward "
                       "roll on an uphill; step_down_5cm, step_down_10cm: coasting at step_speed off a step down "
                       "of that depth, down the slope"),
    "direction": ("-", "the way the manoeuvre can tip the chair: rear (backwards) or forward"),
    "slope_deg": ("°", "the slope's magnitude; uphill for start and stop_reverse, downhill for stop_forward and "
                       "step_down"),
    "slope": ("rad", "the ground's slope α as the model takes it, + up the direction the chair faces"),
    "score": ("-", "3 no lift (the wheels that would unload keep their load); 2 a transient lift (the casters "
                   "lift and are down at the end) or the rear wheels unload (would skid) or lift and land; "
                   "1 on the rear wheels at the end (a wheelie that persists); 0 a tip: φ < −fall_angle "
                   "(0.6 rad) backwards, or γ ≥ the forward tipping pitch / the casters leaving the ground; "
                   "step_down: robustness.step_down's score (a wheel going down at the edge is the step, not a "
                   "lift; 2 a lift of 5 mm or more elsewhere; 1 the casters up at the end; 0 a tip either way)"),
    "verdict": ("-", "the score in a word: no lift, transient, unloaded (would skid), landed, persists, "
                     "tipped back, tipped forward, airborne"),
    "reason": ("-", "what happened, in words, with the times"),
    "peak_pitch": ("rad", "largest pitch towards the tip: backwards φ0 − φ (rear), forwards γ = φ − φ0 "
                          "(forward); step_down: towards the tip that came nearer (the smaller margin)"),
    "tip_pitch": ("rad", "the pitch counted as a tip: φ0 + fall_angle backwards; tipping_pitch (the whole "
                         "chair's centre of mass above the caster axle) forwards"),
    "pitch_margin": ("rad", "tip_pitch − peak_pitch (≤ 0: tipped)"),
    "min_normal": ("N", "least normal force on the wheels that unload: the casters in phase 1 (rear), the rear "
                        "wheels in phase 1 (forward), the rear wheels while they touch (step_down)"),
    "liftoff_s": ("s", "first lift of the casters (rear) or unloading of the rear wheels (forward), first scored "
                       "lift (step_down); NaN: none"),
    "tip_s": ("s", "time of the tip; NaN: none"),
    "final_speed": ("m/s", "the chair's speed R·θ̇ at the run's end, forward > 0"),
    "peak_torque": ("N·m", "largest |τ| of the run"),
}
"""The battery's columns: name → (unit, meaning)."""


@dataclass(frozen=True)
class DynamicOptions:
    """The battery's manoeuvres (SI; the module docstring describes them)."""

    ramp_time: float = 0.5
    """The start's torque ramp from 0 to torque_max [s]."""
    duration: float = 3.0
    """Length of each run [s]."""
    speed: float = 1.5
    """The stop forward's initial speed down the slope [m/s]."""
    reverse_speed: float = 1.0
    """The stop reverse's initial speed rolling backwards [m/s]."""
    brake_ramp: float = 0.2
    """The brakes' torque ramp from 0 to torque_max [s]."""
    brake_band: float = 0.5
    """ω_b: below this wheel rate the brake torque falls in proportion [rad/s]."""
    fall_angle: float = HybridOptions().fall_angle
    """Backward tip: φ < −fall_angle [rad] (the simulator's fall event)."""
    step_depths: tuple = (0.05, 0.10)
    """The step down's depths [m], one manoeuvre each (``step_manoeuvre``)."""
    step_speed: float = 1.0
    """The step down's approach speed [m/s], coasting."""


def step_manoeuvre(depth: float) -> str:
    """The battery's name of the step down ``depth`` [m] deep: step_down_5cm for 0.05."""
    return f"step_down_{round(float(depth) * 100, 1):g}cm"


def _ramp(t: float, rise: float) -> float:
    """0 → 1 linearly over ``rise`` [s] from t = 0 [s], then 1."""
    return min(max(t / rise, 0.0), 1.0) if rise > 0 else 1.0


class _Assisted:
    """τ(t, x, r) of a backward manoeuvre: ``demand(t, x)`` [N·m] while four wheels are down; with
    ``gains``, the saturated state feedback −K·(φ, φ̇, θ̇) while the casters are up, and after the first
    lift, four wheels down again, the demand capped at the torque that leaves the casters
    ``CASTER_RESERVE`` of load (the assist keeps them down; without the cap the demand would lift them
    again at once). Stateless in (t, x) but for the first lift's time, the least t at which it was given
    a phase-2 state (φ, φ̇) ≠ (φ0, 0): the samples rebuilt after the run get the torques the run had."""

    def __init__(self, demand, body: WheelieBody, torque_max: float, gains=None):
        self.demand, self.body, self.torque_max = demand, body, float(torque_max)
        self.gains, self.lifted = (None if gains is None else np.asarray(gains, float)), math.inf
        self.p, self.normal = body.to_vector(), front_normal_force()

    def _cap(self, x) -> float:
        """The phase-1 torque [N·m] at which the casters carry CASTER_RESERVE (N_f is affine in τ)."""
        at = [float(self.normal(x[2:4], tau, self.p, [0.0, 0.0], self.body.phi0, self.body.wheelbase))
              for tau in (0.0, 1.0)]
        slope = at[1] - at[0]
        return (CASTER_RESERVE - at[0]) / slope if slope < 0 else math.inf

    def __call__(self, t: float, x, r: float = 0.0) -> float:
        phase2 = x[1] != 0.0 or x[0] != self.body.phi0  # phase 1 holds (φ, φ̇) = (φ0, 0) exactly
        if self.gains is not None and phase2:
            self.lifted = min(self.lifted, t)
            return float(np.clip(-self.gains @ np.array([x[0], x[1], x[3]]), -self.torque_max, self.torque_max))
        tau = float(np.clip(self.demand(t, x), -self.torque_max, self.torque_max))
        if self.gains is not None and t > self.lifted:
            tau = min(tau, self._cap(x))
        return tau


def _backward(body: WheelieBody, manoeuvre: str, controller: str, torque_max: float, o: DynamicOptions) -> dict:
    """One backward run (start or stop_reverse) on ``body``'s slope, scored."""
    if manoeuvre == "start":
        demand, v0 = (lambda t, x: torque_max * _ramp(t, o.ramp_time)), 0.0
    else:
        demand = lambda t, x: -torque_max * _ramp(t, o.brake_ramp) * float(np.clip(x[3] / o.brake_band, -1, 1))
        v0 = -o.reverse_speed
    law = _Assisted(demand, body, torque_max, PAPER_K if controller == "paper" else None)
    result = simulate_wheelie(body, law, Scenario(manoeuvre, t_final=o.duration, t_rise=0.0),
                              HybridOptions(fall_angle=o.fall_angle), start_speed=v0)
    f, ev = result.frame, result.events
    lifts, downs = ev[ev["kind"] == "liftoff"], ev[ev["kind"] == "touchdown"]
    tip = body.phi0 + o.fall_angle
    peak = float((body.phi0 - f["phi"]).max())
    phase1 = f.loc[f["phase"] == 1, "front_normal"]
    end_phase = int(f["phase"].iloc[-1])
    t_lift = float(lifts["t"].iloc[0]) if len(lifts) else float("nan")
    if result.outcome == "fall":
        score, verdict = 0, "tipped back"
        reason = (f"the casters lift at {t_lift:.2f} s and the chair tips backwards at {result.t_end:.2f} s "
                  f"(φ < −{o.fall_angle:g} rad)")
    elif not len(lifts):
        score, verdict = 3, "no lift"
        reason = f"the casters stay down (least caster load {phase1.min():.0f} N)"
    elif end_phase == 1:
        score, verdict = 2, "transient"
        reason = (f"the casters lift at {t_lift:.2f} s and are down again at {float(downs['t'].iloc[-1]):.2f} s "
                  f"({len(lifts)} lift{'s' if len(lifts) > 1 else ''})")
    else:
        score, verdict = 1, "persists"
        reason = (f"the casters lift at {t_lift:.2f} s and the chair is still on its rear wheels at "
                  f"{result.t_end:.2f} s (peak backward pitch {peak:.2f} rad of {tip:.2f})")
    if controller == "paper" and len(lifts):
        reason += "; the paper's gains while the casters are up"
    reason += f"; {float(f['dtheta'].iloc[-1]) * body.R:+.2f} m/s at the end"
    return {"score": score, "verdict": verdict, "reason": reason, "peak_pitch": peak, "tip_pitch": tip,
            "pitch_margin": tip - peak, "min_normal": float(phase1.min()) if len(phase1) else float("nan"),
            "liftoff_s": t_lift, "tip_s": result.t_end if result.outcome == "fall" else float("nan"),
            "final_speed": float(f["dtheta"].iloc[-1]) * body.R, "peak_torque": float(f["tau"].abs().max()),
            "_series": f[["t", "phi", "tau"]].assign(pitch=body.phi0 - f["phi"])}


def _forward(body: WheelieBody, controller: str, torque_max: float, o: DynamicOptions, caster_radius: float) -> dict:
    """One stop forward on ``body``'s (downhill) slope, scored."""
    def brake(t, x):
        return -torque_max * _ramp(t, o.brake_ramp) * float(np.clip(x[5] / o.brake_band, -1.0, 1.0))

    tip = tipping_pitch(body, caster_radius)
    r = simulate_forward_tip(body, [0.0, o.speed / body.R], brake, o.duration, r_c=caster_radius,
                             options=ForwardTipOptions(rtol=1e-8, atol=1e-10), tip_pitch=tip)
    f = r.frame
    rear = f.loc[f["phase"] == 1, "rear_normal"]
    peak = float(f["gamma"].max())
    if r.event in ("tipped", "airborne"):
        score = 0
        verdict = "tipped forward" if r.event == "tipped" else "airborne"
        reason = (f"the rear wheels lift at {r.t_switch:.2f} s and the chair "
                  + (f"tips forward over its casters at {r.t_event:.2f} s" if r.event == "tipped"
                     else f"leaves the ground at {r.t_event:.2f} s"))
    elif r.event == "unloaded":
        score, verdict = 2, "unloaded (would skid)"
        reason = (f"the rear wheels unload at {r.t_switch:.2f} s while braking: they cannot lift, they would "
                  "skid (no slip in the model: the run ends)")
    elif r.event == "landed":
        score, verdict = 2, "landed"
        reason = f"the rear wheels lift at {r.t_switch:.2f} s and land at {r.t_event:.2f} s ({r.landing})"
    else:
        score, verdict = 3, "no lift"
        reason = f"the rear wheels keep their load (least {rear.min():.0f} N)"
    if controller == "paper":
        reason += "; the paper's gains stay off (the casters never lift)"
    speed = float(f["ds"].iloc[-1]) if r.event == "end" else float(f["dtheta"].iloc[-1]) * body.R
    return {"score": score, "verdict": verdict, "reason": reason, "peak_pitch": peak, "tip_pitch": tip,
            "pitch_margin": tip - peak, "min_normal": float(rear.min()) if len(rear) else float("nan"),
            "liftoff_s": r.t_switch, "tip_s": r.t_event if score == 0 else float("nan"),
            "final_speed": speed, "peak_torque": float(f["tau"].abs().max()),
            "_series": f[["t", "tau"]].assign(phi=body.phi0 + f["gamma"], pitch=f["gamma"])}


def _step(params: WheelieParams, depth: float, slope_deg: float, o: DynamicOptions) -> dict:
    """One step down (``robustness.step_down.step_run``) on the downhill ``slope_deg`` [°], as a battery row."""
    from wheeliekit.robustness.step_down import StepOptions, step_run

    r = step_run(params, depth, o.step_speed, slope_deg, StepOptions(fall_angle=o.fall_angle), series=True)
    f, phi0 = r["_series"], compose(params).phi0
    back_tip, back_peak = phi0 + o.fall_angle, r["peak_backward_pitch"]
    backward = r["verdict"] == "tipped back" or (r["verdict"] != "tipped forward"
                                                 and back_tip - back_peak < r["pitch_margin"])
    peak, tip = (back_peak, back_tip) if backward else (r["peak_forward_pitch"], r["tip_pitch"])
    pitch = (phi0 - f["phi"]) if backward else (f["phi"] - phi0)
    return {"score": r["score"], "verdict": r["verdict"], "reason": r["reason"], "peak_pitch": peak, "tip_pitch": tip,
            "pitch_margin": tip - peak, "min_normal": r["min_rear_normal"], "liftoff_s": r["first_lift_s"],
            "tip_s": r["t_end"] if r["score"] == 0 else math.nan, "final_speed": r["final_speed"], "peak_torque": 0.0,
            "_series": f[["t", "phi", "tau"]].assign(pitch=pitch)}


def check_battery(torque_max: float, slopes_deg, controllers) -> None:
    """Refuse, with a one-line ConfigError, a ``torque_max`` [N·m] that is not finite or < 0, a slope of
    ``slopes_deg`` [°] outside [0, SLOPE_LIMIT_DEG] (magnitudes: each manoeuvre takes its own direction),
    no slopes, or one of ``controllers`` not in CONTROLLERS (or none)."""
    if not (math.isfinite(torque_max) and torque_max >= 0.0):
        raise ConfigError(f"torque_max = {torque_max} is not allowed; expected a finite torque ≥ 0 N·m")
    slopes = list(slopes_deg)
    if not slopes:
        raise ConfigError("no slopes: give at least one slope [°]")
    for s in slopes:
        if not (math.isfinite(s) and 0.0 <= s <= SLOPE_LIMIT_DEG):
            raise ConfigError(f"slope {s}° is not allowed; expected magnitudes in [0, {SLOPE_LIMIT_DEG:g}] ° "
                              "(each manoeuvre takes its own direction)")
    unknown = [c for c in controllers if c not in CONTROLLERS]
    if unknown or not list(controllers):
        raise ConfigError(f"controller {unknown[0] if unknown else '(none given)'!r} is not known; expected "
                          f"one or more of {', '.join(CONTROLLERS)}")


def dynamic_battery(params: WheelieParams, torque_max: float, slopes_deg=DEFAULT_SLOPES_DEG,
                    controllers=CONTROLLERS, options: DynamicOptions | None = None,
                    series: bool = False) -> pd.DataFrame:
    """The dynamic-stability battery of the user in the chair ``params`` with the motor bound
    ``torque_max`` [N·m]: one row per controller × manoeuvre × slope (``slopes_deg``, magnitudes [°];
    ``controllers`` from CONTROLLERS), columns DYNAMIC_COLUMNS, scored as the module docstring says.
    ``options``: the manoeuvres (DynamicOptions; a step down per depth of ``step_depths``). With ``series`` the frame's ``attrs["series"]`` holds,
    per row index, the run's samples (t [s], phi [rad], tau [N·m], pitch [rad] towards the tip)."""
    o = options or DynamicOptions()
    check_battery(torque_max, slopes_deg, controllers)
    body = compose(params)
    rows, runs, steps = [], {}, {}
    for controller in controllers:
        for manoeuvre in MANOEUVRES[:3]:
            for deg in slopes_deg:
                uphill = manoeuvre != "stop_forward"
                slope = math.radians(float(deg)) * (1.0 if uphill else -1.0)
                on = replace(body, slope=slope)
                if uphill:
                    run = _backward(on, manoeuvre, controller, float(torque_max), o)
                else:
                    run = _forward(on, controller, float(torque_max), o, params.chair.caster_radius)
                runs[len(rows)] = run.pop("_series")
                rows.append({"controller": controller, "manoeuvre": manoeuvre,
                             "direction": "rear" if uphill else "forward", "slope_deg": float(deg),
                             "slope": slope, **run})
        for depth in o.step_depths:  # coasting: the same run under every controller
            for deg in slopes_deg:
                if (depth, deg) not in steps:
                    steps[depth, deg] = _step(params, float(depth), float(deg), o)
                run = dict(steps[depth, deg])
                if controller == "paper":
                    run["reason"] += "; coasting: the paper's gains are not applied"
                runs[len(rows)] = run.pop("_series")
                rows.append({"controller": controller, "manoeuvre": step_manoeuvre(depth), "direction": "forward",
                             "slope_deg": float(deg), "slope": -math.radians(float(deg)), **run})
    frame = pd.DataFrame(rows, columns=list(DYNAMIC_COLUMNS))
    if series:
        frame.attrs["series"] = runs
    return frame


def dynamic_scores(frame: pd.DataFrame) -> tuple[int, int]:
    """(rear, forward): the worst score [-] of a battery ``frame`` (DYNAMIC_COLUMNS) over its backward
    manoeuvres (BACKWARD) and over its forward ones (FORWARD)."""
    rear = frame.loc[frame["manoeuvre"].isin(BACKWARD), "score"]
    forward = frame.loc[frame["manoeuvre"].isin(FORWARD) | frame["manoeuvre"].str.startswith("step_down"), "score"]
    return int(rear.min()), int(forward.min())


def worst_run(frame: pd.DataFrame) -> int:
    """The index of a battery ``frame``'s worst run: the lowest score, then the smallest pitch margin."""
    order = frame.sort_values(["score", "pitch_margin"], kind="stable")
    return int(order.index[0])
