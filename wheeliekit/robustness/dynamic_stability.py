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
- **block** (``block``): coasting at ``block_speed`` (1.5 m/s) down the slope into a block
  ``block_height`` (2 cm) high met by the casters (``robustness.downhill_block``: its outcome —
  forward tip, backward tip, rolled over, stopped — is the verdict, ``block_score`` the score: 0 a tip
  either way, 2 the rear wheels lifted, 3 they kept the ground). Like the step it needs no motor.

A brake torque opposes the wheels' rotation, τ = −τ_b·sat(θ̇/ω_b) with ω_b = ``brake_band``
(0.5 rad/s): at the bound while the wheels turn faster than ω_b, smaller near rest (a brake does not
drive the chair the other way; on a slope steeper than the motor can hold the chair creeps).

Controllers: ``none``, the manoeuvre's torque alone (the user's push or brake through the motor,
no balance assist); every other one (``controller_gains``) is a K of y = (φ, φ̇, θ̇): the manoeuvre's
torque until the casters first lift, then τ = −K·y (speed reference 0, saturated at τ_max) commands
the motor while the casters are up — the assist that catches a wheelie — and, once they are down
again, the manoeuvre's torque capped so that the casters keep CASTER_RESERVE (1 N) of load. The Ks:
``paper``, the paper's gains (PAPER_K, §3.2, tuned there for its nominal user); ``tuned``, tuned by
optimal control (the paper's §3.2 problem, ``ocp.gain_tuning.tune_gains``) for this chair's user;
``lqr``, LQR on the wheelie linearised at this user (``control.wheelie.wheelie_lqr``); ``robust``, one
K tuned by optimal control over a box of users in this chair (ROBUST_BOX: mass 60–90 kg × stature
1.60–1.90 m × offset −0.05…0.10 m, ROBUST_SCENARIOS users, mean effort; ``ocp.robust_tuning``; about
4 s to tune, once per process and chair). Phase 1 keeps φ = φ0, φ̇ = 0 exactly in the simulator's
state, so the law sees the lift-off in the state it is given. Braking forward never lifts the casters,
so the stop forward runs the same under every controller.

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
from collections.abc import Mapping
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
import pandas as pd

from wheeliekit.control.wheelie import PAPER_K
from wheeliekit.errors import ConfigError
from wheeliekit.models import WheelieBody, compose
from wheeliekit.models.forward_tip import tipping_pitch
from wheeliekit.models.wheelie import front_normal_force
from wheeliekit.params.wheelie import WheelieParams
from wheeliekit.robustness.coasting import DEPTH_LIMIT, SPEED_LIMIT
from wheeliekit.robustness.downhill_block import BlockOptions, block_profile, block_run, block_score
from wheeliekit.robustness.step_down import StepOptions, step_profile, step_run
from wheeliekit.sim.forward_tip import ForwardTipOptions, simulate_forward_tip
from wheeliekit.sim.hybrid import HybridOptions, simulate_wheelie
from wheeliekit.sim.scenario import Scenario

CONTROLLERS = ("none", "paper", "tuned", "lqr", "robust")
"""The controllers the battery knows: the manoeuvre's torque alone (none), or with a K's assist once
the casters lift (the module docstring; ``controller_gains``)."""
DEFAULT_CONTROLLERS = ("none", "paper")
"""The controllers the battery runs unless told: without assist and with the paper's gains."""
CONTROLLER_MEANINGS = {
    "none": "the manoeuvre's torque alone: no balance assist",
    "paper": "the paper's gains (PAPER_K, §3.2, tuned there for its nominal user)",
    "tuned": "gains tuned by optimal control (the paper's §3.2 problem) for this chair's user",
    "lqr": "LQR on the wheelie linearised at this chair's user (Bryson weights)",
    "robust": "one K tuned by optimal control over a box of users in this chair (mass 60–90 kg × stature "
              "1.60–1.90 m × offset −0.05…0.10 m, 27 users, mean effort)",
}
"""What each controller of CONTROLLERS is, in words (the assisting ones act once the casters lift)."""
ROBUST_BOX = {"user.mass": (60.0, 90.0), "user.stature": (1.60, 1.90), "user.offset": (-0.05, 0.10)}
"""The box of users [kg, m, m] the ``robust`` K is tuned over: the sweeps' default robust_box."""
ROBUST_SCENARIOS = 27
"""The users of ROBUST_BOX in the robust tuning (a 3 × 3 × 3 grid) [-]."""
MANOEUVRES = ("start", "stop_forward", "stop_reverse", "step_down_5cm", "step_down_10cm", "block")
"""The battery's manoeuvres, in order (module docstring), with the default step depths (``step_manoeuvre``)."""
BACKWARD = ("start", "stop_reverse")
"""The manoeuvres that can tip the chair backwards (dynamic_rear_score)."""
FORWARD = ("stop_forward", "step_down_5cm", "step_down_10cm", "block")
"""The manoeuvres of forward travel (dynamic_forward_score; any step depth's ``step_manoeuvre``): the
coasting ones can tip the chair either way, and a tip of theirs counts here."""
DEFAULT_SLOPES_DEG = (0.0, 3.0, 6.0, 10.0)
"""The slopes [°] of the battery by default."""
SLOPE_LIMIT_DEG = 20.0
"""The steepest slope [°] the battery accepts."""
CASTER_RESERVE = 1.0
"""The casters' load [N] an assisting controller keeps after a touchdown (``_Assisted``)."""

SCORE_MEANINGS = {
    3: "no lift: the wheels that would unload keep their load",
    2: "a transient lift (casters lift and come down), or the rear wheels unload (would skid) or lift and land",
    1: "a wheelie that persists: on the rear wheels at the run's end",
    0: "a tip: backwards past the fall pitch, or forwards over the casters",
}
"""What each score means, in words."""

DYNAMIC_COLUMNS = {
    "controller": ("-", "none: the manoeuvre's torque alone; any other: its gains K, τ = −K·(φ, φ̇, θ̇) (reference "
                        "0, saturated at torque_max), while the casters are up from their first lift on — paper: "
                        "the paper's (PAPER_K); tuned: tuned by optimal control for this user; lqr: LQR at this "
                        "user; robust: one K tuned over users of 60–90 kg × 1.60–1.90 m × offset −0.05…0.10 m"),
    "manoeuvre": ("-", "start: from rest up the slope, τ ramped to torque_max and held; stop_forward: braking "
                       "at torque_max from speed down the slope; stop_reverse: braking at torque_max a backward "
                       "roll on an uphill; step_down_5cm, step_down_10cm: coasting at step_speed off a step down "
                       "of that depth, down the slope; block: coasting at block_speed down the slope into a block "
                       "block_height high"),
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
    block_speed: float = 1.5
    """The block run's speed at the block [m/s], coasting."""
    block_height: float = 0.02
    """The block's height [m] (a door threshold)."""


def step_manoeuvre(depth: float) -> str:
    """The battery's name of the step down ``depth`` [m] deep: step_down_5cm for 0.05."""
    return f"step_down_{round(float(depth) * 100, 1):g}cm"


@lru_cache(maxsize=8)
def _designed(name: str, chair: str) -> tuple[float, ...]:
    """The K of controller ``name`` (tuned, lqr, robust) for the parameters whose JSON is ``chair``,
    designed once per process."""
    params = WheelieParams.model_validate_json(chair)
    if name == "lqr":
        from wheeliekit.control.wheelie import wheelie_lqr
        return tuple(float(k) for k in wheelie_lqr(compose(params)).K)
    if name == "tuned":
        from wheeliekit.ocp.gain_tuning import tune_gains
        r = tune_gains(compose(params))
        label = "the gains tuned for this user"
    else:
        from wheeliekit.ocp.robust_tuning import robust_tune
        r = robust_tune(ROBUST_BOX, ROBUST_SCENARIOS, "mean", base=params, own=False)
        label = "the robust K over ROBUST_BOX"
    if not r.success:
        raise RuntimeError(f"{label} did not converge (IPOPT: {r.status}); controller {name!r} has no gains")
    return tuple(float(k) for k in r.K)


def controller_gains(name: str, params: WheelieParams):
    """The gains K of controller ``name`` (CONTROLLERS) for the user in the chair ``params``, in N·m per
    unit of y = (φ, φ̇, θ̇) (N·m/rad, N·m·s/rad, N·m·s/rad), as an array; None for ``none`` (no assist).
    ``tuned``, ``lqr`` and ``robust`` are designed on ``params`` once per process (``robust`` about 4 s);
    a tuning that does not converge raises RuntimeError, an unknown name a one-line ConfigError."""
    if name not in CONTROLLERS:
        raise ConfigError(f"controller {name!r} is not known; expected one or more of {', '.join(CONTROLLERS)}")
    if name == "none":
        return None
    if name == "paper":
        return np.asarray(PAPER_K, float).copy()
    return np.array(_designed(name, params.model_dump_json()))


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


def _backward(body: WheelieBody, manoeuvre: str, controller: str, gains, torque_max: float,
              o: DynamicOptions) -> dict:
    """One backward run (start or stop_reverse) on ``body``'s slope, scored; ``gains``: the K of
    ``controller`` that assists once the casters lift (None: no assist)."""
    if manoeuvre == "start":
        demand, v0 = (lambda t, x: torque_max * _ramp(t, o.ramp_time)), 0.0
    else:
        demand = lambda t, x: -torque_max * _ramp(t, o.brake_ramp) * float(np.clip(x[3] / o.brake_band, -1, 1))
        v0 = -o.reverse_speed
    law = _Assisted(demand, body, torque_max, gains)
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
    if gains is not None and len(lifts):
        reason += f"; the {controller} gains while the casters are up"
    reason += f"; {float(f['dtheta'].iloc[-1]) * body.R:+.2f} m/s at the end"
    return {"score": score, "verdict": verdict, "reason": reason, "peak_pitch": peak, "tip_pitch": tip,
            "pitch_margin": tip - peak, "min_normal": float(phase1.min()) if len(phase1) else float("nan"),
            "liftoff_s": t_lift, "tip_s": result.t_end if result.outcome == "fall" else float("nan"),
            "final_speed": float(f["dtheta"].iloc[-1]) * body.R, "peak_torque": float(f["tau"].abs().max()),
            "_series": f[["t", "phi", "theta", "tau"]].assign(pitch=body.phi0 - f["phi"],
                                                              normal=f["front_normal"].where(f["phase"] == 1))}


def _forward(body: WheelieBody, controller: str, gains, torque_max: float, o: DynamicOptions,
             caster_radius: float) -> dict:
    """One stop forward on ``body``'s (downhill) slope, scored; ``controller``'s ``gains`` never act
    (the casters never lift), the reason says so."""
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
    if gains is not None:
        reason += f"; the {controller} gains stay off (the casters never lift)"
    speed = float(f["ds"].iloc[-1]) if r.event == "end" else float(f["dtheta"].iloc[-1]) * body.R
    return {"score": score, "verdict": verdict, "reason": reason, "peak_pitch": peak, "tip_pitch": tip,
            "pitch_margin": tip - peak, "min_normal": float(rear.min()) if len(rear) else float("nan"),
            "liftoff_s": r.t_switch, "tip_s": r.t_event if score == 0 else float("nan"),
            "final_speed": speed, "peak_torque": float(f["tau"].abs().max()),
            "_series": f[["t", "s", "gamma", "theta", "tau"]].assign(
                phi=body.phi0 + f["gamma"], pitch=f["gamma"], normal=f["rear_normal"].where(f["phase"] == 1))}


def _nearer_tip(r: dict, f: pd.DataFrame, phi0: float, fall_angle: float, tipped_back: bool,
                tipped_forward: bool) -> tuple[float, float, pd.Series]:
    """(peak, tip, pitch) of a coasting run that can tip either way (a step, the block): its row ``r``
    (peak_forward_pitch, peak_backward_pitch, tip_pitch [rad]) and samples ``f`` (phi [rad]) read towards
    the tip it met (``tipped_back``, ``tipped_forward``) or else the one it came nearer to — backwards
    φ0 − φ against φ0 + ``fall_angle``, forwards φ − φ0 against tip_pitch; ``pitch`` the samples' pitch
    that way [rad]."""
    back_tip, back_peak = phi0 + fall_angle, r["peak_backward_pitch"]
    backward = tipped_back or (not tipped_forward and back_tip - back_peak < r["tip_pitch"] - r["peak_forward_pitch"])
    if backward:
        return back_peak, back_tip, phi0 - f["phi"]
    return r["peak_forward_pitch"], r["tip_pitch"], f["phi"] - phi0


def _step(params: WheelieParams, depth: float, slope_deg: float, o: DynamicOptions) -> dict:
    """One step down (``robustness.step_down.step_run``) on the downhill ``slope_deg`` [°], as a battery row."""
    r = step_run(params, depth, o.step_speed, slope_deg, StepOptions(fall_angle=o.fall_angle), series=True)
    f = r["_series"]
    peak, tip, pitch = _nearer_tip(r, f, compose(params).phi0, o.fall_angle, r["verdict"] == "tipped back",
                                   r["verdict"] == "tipped forward")
    return {"score": r["score"], "verdict": r["verdict"], "reason": r["reason"], "peak_pitch": peak, "tip_pitch": tip,
            "pitch_margin": tip - peak, "min_normal": r["min_rear_normal"], "liftoff_s": r["first_lift_s"],
            "tip_s": r["t_end"] if r["score"] == 0 else math.nan, "final_speed": r["final_speed"], "peak_torque": 0.0,
            "_series": _free_series(f, pitch, step_profile(r["step_at"], depth))}


def _free_series(f: pd.DataFrame, pitch: pd.Series, ground) -> pd.DataFrame:
    """A run in free coordinates (``sim.contact_chair``'s samples ``f``) as a battery run's samples: t [s],
    phi, theta [rad], tau [N·m], pitch [rad] towards the tip, normal (NaN: not a four-wheel load), and
    the rear axle x_r, y_r [m]; ``attrs["ground"]`` the ground's profile (xs, ys) [m] for the drawing."""
    out = f[["t", "phi", "theta", "tau", "x_r", "y_r"]].assign(pitch=pitch, normal=math.nan)
    out.attrs["ground"] = ground
    return out


def _block(params: WheelieParams, slope_deg: float, o: DynamicOptions) -> dict:
    """One downhill-block run (``robustness.downhill_block.block_run``) on the downhill ``slope_deg`` [°], as
    a battery row: its outcome the verdict, ``block_score`` the score, the pitch towards the tip that came
    nearer against its tipping pitch."""
    r = block_run(params, slope_deg, o.block_speed, o.block_height, BlockOptions(fall_angle=o.fall_angle),
                  series=True)
    f = r["_series"]
    score, _ = block_score(r)
    peak, tip, pitch = _nearer_tip(r, f, compose(params).phi0, o.fall_angle, r["outcome"] == "backward tip",
                                   r["outcome"] == "forward tip")
    rear = f["N_rear"]
    return {"score": score, "verdict": r["outcome"], "reason": r["reason"], "peak_pitch": peak, "tip_pitch": tip,
            "pitch_margin": tip - peak, "min_normal": float(rear.min()) if rear.notna().any() else math.nan,
            "liftoff_s": math.nan, "tip_s": r["t_outcome"] if score == 0 else math.nan,
            "final_speed": r["final_speed"], "peak_torque": 0.0,
            "_series": _free_series(f, pitch, block_profile(r["block_at"], o.block_height))}


def check_options(o: DynamicOptions, params: WheelieParams) -> None:
    """Refuse, with a one-line ConfigError naming the command's option, manoeuvres ``o`` (DynamicOptions)
    the chair ``params`` cannot run. Allowed: a ramp time [s] from 0 to the duration; step and block
    speeds [m/s] above 0 and at most SPEED_LIMIT; one or more step depths [m], each above 0 and below
    min(DEPTH_LIMIT, R);
    a block height [m] above 0 and below the caster radius."""
    if not (math.isfinite(o.ramp_time) and 0.0 <= o.ramp_time <= o.duration):
        raise ConfigError(f"--ramp-time = {o.ramp_time} is not allowed; expected a time in [0, {o.duration:g}] s "
                          "(0: a step)")
    for option, speed in (("--step-speed", o.step_speed), ("--block-speed", o.block_speed)):
        if not (math.isfinite(speed) and 0.0 < speed <= SPEED_LIMIT):
            raise ConfigError(f"{option} = {speed} is not allowed; expected a speed in (0, {SPEED_LIMIT:g}] m/s")
    deepest = min(DEPTH_LIMIT, params.chair.wheel_radius)
    if not o.step_depths or not all(math.isfinite(d) and 0.0 < d < deepest for d in o.step_depths):
        raise ConfigError(f"--step-depths = {','.join(f'{d:g}' for d in o.step_depths) or '(none)'} is not allowed; "
                          f"expected depths in (0, {deepest:g}) m")
    r_c = params.chair.caster_radius
    if not (math.isfinite(o.block_height) and 0.0 < o.block_height < r_c):
        raise ConfigError(f"--block-height = {o.block_height} is not allowed; expected a height in (0, {r_c:g}) m "
                          "(below the caster radius)")


def check_battery(torque_max: float, slopes_deg, controllers) -> None:
    """Refuse, with a one-line ConfigError, a ``torque_max`` [N·m] that is not finite or < 0, a slope of
    ``slopes_deg`` [°] outside [0, SLOPE_LIMIT_DEG] (magnitudes: each manoeuvre takes its own direction),
    no slopes, or no ``controllers`` or a name among them not in CONTROLLERS (a mapping label → K names
    its own controllers: only its labels' being there is checked)."""
    if not (math.isfinite(torque_max) and torque_max >= 0.0):
        raise ConfigError(f"torque_max = {torque_max} is not allowed; expected a finite torque ≥ 0 N·m")
    slopes = list(slopes_deg)
    if not slopes:
        raise ConfigError("no slopes: give at least one slope [°]")
    for s in slopes:
        if not (math.isfinite(s) and 0.0 <= s <= SLOPE_LIMIT_DEG):
            raise ConfigError(f"slope {s}° is not allowed; expected magnitudes in [0, {SLOPE_LIMIT_DEG:g}] ° "
                              "(each manoeuvre takes its own direction)")
    unknown = [] if isinstance(controllers, Mapping) else [c for c in controllers if c not in CONTROLLERS]
    if unknown or not list(controllers):
        raise ConfigError(f"controller {unknown[0] if unknown else '(none given)'!r} is not known; expected "
                          f"one or more of {', '.join(CONTROLLERS)}")


def dynamic_battery(params: WheelieParams, torque_max: float, slopes_deg=DEFAULT_SLOPES_DEG,
                    controllers=DEFAULT_CONTROLLERS, options: DynamicOptions | None = None,
                    series: bool = False) -> pd.DataFrame:
    """The dynamic-stability battery of the user in the chair ``params`` with the motor bound
    ``torque_max`` [N·m]: one row per controller × manoeuvre × slope (``slopes_deg``, magnitudes [°]),
    columns DYNAMIC_COLUMNS, scored as the module docstring says. ``controllers``: names from
    CONTROLLERS (their gains from ``controller_gains`` on ``params``; default DEFAULT_CONTROLLERS), or a
    mapping label → K (N·m per unit of y = (φ, φ̇, θ̇); None: no assist) for gains designed elsewhere.
    ``options``: the manoeuvres (DynamicOptions; a step down per depth of
    ``step_depths``). With ``series`` the frame's ``attrs["series"]`` holds,
    per row index, the run's samples (t [s], phi [rad], theta [rad], tau [N·m], pitch [rad] towards the
    tip, normal [N] on the wheels that unload while four wheels are down, NaN after; a stop forward's
    also s [m] and gamma [rad], ``sim.forward_tip``'s), and ``attrs["chair"]`` the chair's drawing
    (``chair_drawing``)."""
    o = options or DynamicOptions()
    check_battery(torque_max, slopes_deg, controllers)
    if isinstance(controllers, Mapping):
        laws = {label: None if k is None else np.asarray(k, float) for label, k in controllers.items()}
    else:
        laws = {name: controller_gains(name, params) for name in dict.fromkeys(controllers)}
    body = compose(params)
    rows, runs, steps, blocks = [], {}, {}, {}
    for controller, gains in laws.items():
        for manoeuvre in MANOEUVRES[:3]:
            for deg in slopes_deg:
                uphill = manoeuvre != "stop_forward"
                slope = math.radians(float(deg)) * (1.0 if uphill else -1.0)
                on = replace(body, slope=slope)
                if uphill:
                    run = _backward(on, manoeuvre, controller, gains, float(torque_max), o)
                else:
                    run = _forward(on, controller, gains, float(torque_max), o, params.chair.caster_radius)
                runs[len(rows)] = run.pop("_series")
                rows.append({"controller": controller, "manoeuvre": manoeuvre,
                             "direction": "rear" if uphill else "forward", "slope_deg": float(deg),
                             "slope": slope, **run})
        for depth in o.step_depths:  # coasting: the same run under every controller
            for deg in slopes_deg:
                if (depth, deg) not in steps:
                    steps[depth, deg] = _step(params, float(depth), float(deg), o)
                run = dict(steps[depth, deg])
                if gains is not None:
                    run["reason"] += f"; coasting: the gains of {controller} are not applied"
                runs[len(rows)] = run.pop("_series")
                rows.append({"controller": controller, "manoeuvre": step_manoeuvre(depth), "direction": "forward",
                             "slope_deg": float(deg), "slope": -math.radians(float(deg)), **run})
        for deg in slopes_deg:  # coasting into the block: the same run under every controller
            if deg not in blocks:
                blocks[deg] = _block(params, float(deg), o)
            run = dict(blocks[deg])
            if gains is not None:
                run["reason"] += f"; coasting: the gains of {controller} are not applied"
            runs[len(rows)] = run.pop("_series")
            rows.append({"controller": controller, "manoeuvre": "block", "direction": "forward",
                         "slope_deg": float(deg), "slope": -math.radians(float(deg)), **run})
    frame = pd.DataFrame(rows, columns=list(DYNAMIC_COLUMNS))
    if series:
        frame.attrs["series"] = runs
        frame.attrs["chair"] = chair_drawing(params)
    return frame


def chair_drawing(params: WheelieParams) -> dict:
    """What a drawing of the chair ``params`` needs: ``points`` (``models.trunk.compose_trunk``'s named
    points of the chair and the seated user, four wheels down, relative to the rear axle [m]), ``phi0``
    [rad] (the four-wheel rest angle) and ``com`` (the upper body's — user and frame — centre of mass
    there, relative to the rear axle [m])."""
    from wheeliekit.models.trunk import compose_trunk

    body = compose(params)
    return {"points": compose_trunk(params).points, "phi0": float(body.phi0),
            "com": (float(body.dx_cg), float(body.h_cg - body.R))}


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


def worst_instant(frame: pd.DataFrame) -> tuple[int, int]:
    """(row, sample): the index of a battery ``frame``'s worst run (``worst_run``) and the position in
    its samples (``frame.attrs["series"]``, ``dynamic_battery(series=True)``) of its worst instant: the
    peak pitch towards the tip; in a run whose wheels never lift (the pitch never leaves 0) the least
    normal force on the wheels that would unload."""
    k = worst_run(frame)
    run = frame.attrs["series"][k]
    pitch = run["pitch"].to_numpy()
    if pitch.max() > max(pitch[0], 0.0) + 1e-9 or run["normal"].isna().all():
        return k, int(np.argmax(pitch))
    return k, int(np.nanargmin(run["normal"].to_numpy()))
