"""Driving off a step down: the seed-000 chair, coasting, rolls forward off a step of depth d, in the manner
of ISO 7176-2's descent of a step (the battery's manoeuvre ``step_down``, ``robustness.dynamic_stability``).

The run (``step_run``). Four wheels down on the upper level, on level ground or facing down a slope of
``slope_deg`` (the model's α = −slope, the step's depth normal to it), coasting (τ = 0) at ``speed``
[m/s] with the casters ``lead`` (5 mm) from the edge. The model is ``models.contact_chair`` on
``step_terrain``: each wheel on the upper level — its ground, its edge, about which a wheel rolls (the
rear wheels without slip: their axle on a circle of radius R about the edge), and the face below — or on
the lower ground; plastic impacts, contacts lost when their normal force reaches 0
(``sim.contact_chair``). The casters go over the edge first: they roll about it, or, faster, leave it at
once, and land on the lower ground; then the rear wheels reach the edge, roll about it or leave it, and
land. The run ends when the rear axle is ``run_on`` (1 m) past the edge with four wheels on the lower
ground, at a tip, or at ``duration`` (4 s).

Lifts. A wheel going down the step — leaving the upper level at its edge and landing on the lower ground,
whether it rolls about the edge first or flies off it at speed — is the step itself, not a lift: the
casters flying off the edge at 1 m/s are how a moving chair goes down a step, and say nothing of its
stability; their flight is reported (``caster_drop_s``). A lift is a wheel leaving its surface anywhere
else and rising ``lift_height`` (5 mm, about a tyre's deflection under load, which the rigid model does
not have) or more above it: the rear wheels hopping on the upper level when the casters land, bouncing
off the lower ground, the casters pitched up off the lower ground when the rear wheels land.

Scores (STEP_SCORES), as the battery's: 3 no lift; 2 a transient lift (down again at the end); 1 the
casters up at the end (a wheelie that persists on the lower level); 0 a tip: forwards, the rear wheels
off and the forward pitch γ = φ − φ0 at the tipping pitch (``models.forward_tip.tipping_pitch`` on the
slope, as in ``robustness.downhill_block``; the rear wheels are off or, the centre of mass past the caster
axle, about to lift: on a steep downhill a deep step's own pitch can reach it), or backwards, φ < −``fall_angle`` (0.6 rad). A run that
reaches ``duration`` or chatters is scored on what it did, its reason says so.

Not modelled: tyre and caster compliance (rigid wheels, plastic impacts: a real landing is softer and
may bounce), caster swivel, the user's reaction or push, the motor's assist, slip at the edge (the rear
wheels roll about it without slip however small their load), rolling resistance, a step deeper than the
rear wheels' radius (their axle would pass below the edge: refused).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from wheeliekit.errors import ConfigError
from wheeliekit.models import compose
from wheeliekit.models.contact_chair import ContactChair, four_wheels_state, step_terrain
from wheeliekit.models.forward_tip import tipping_pitch
from wheeliekit.params.wheelie import WheelieParams
from wheeliekit.robustness.coasting import DEPTH_LIMIT, check_coasting
from wheeliekit.sim.contact_chair import ContactOptions, Watch, simulate_contacts

STEP_SCORES = {
    3: "no lift: the wheels follow the step (each goes down at the edge and lands) and leave no other surface",
    2: "a transient lift: a wheel leaves its surface other than at the edge (the rear wheels hopping or bouncing, "
       "the casters pitched up) by lift_height or more, and all four are down at the end",
    1: "the casters up at the end: a wheelie that persists on the lower level",
    0: "a tip: forwards over the casters (γ ≥ the tipping pitch: the centre of mass above the caster axle) or backwards (φ < −fall_angle)",
}
"""What each score of a step-down run means, in words."""

STEP_COLUMNS = {
    "step_depth": ("m", "the step's depth, normal to the ground"),
    "speed": ("m/s", "the chair's speed when its casters are `lead` from the edge (coasting, τ = 0)"),
    "slope_deg": ("°", "the slope's magnitude, downhill: the chair faces down it"),
    "score": ("-", "3 no lift (each wheel goes down at the edge, rolling about it or flying off it, and lands; the "
                   "casters' drop off the edge is the step, not a lift); 2 a transient lift (a wheel leaves its "
                   "surface other than at the edge by lift_height, 5 mm, or more: the rear wheels hopping or "
                   "bouncing, the casters pitched up) and four wheels down at the end; 1 the casters up at the end; "
                   "0 a tip: γ = φ − φ0 at the forward tipping pitch (the centre of mass above the caster axle), or φ < −fall_angle "
                   "(0.6 rad)"),
    "verdict": ("-", "the score in a word: no lift, transient, persists, tipped forward, tipped back"),
    "reason": ("-", "what happened, in words, with the times"),
    "peak_forward_pitch": ("rad", "largest forward pitch γ = φ − φ0 of the run"),
    "peak_backward_pitch": ("rad", "largest backward pitch φ0 − φ of the run"),
    "tip_pitch": ("rad", "the forward tipping pitch on this slope (the whole chair's centre of mass above the "
                         "caster axle)"),
    "pitch_margin": ("rad", "tip_pitch − peak_forward_pitch (≤ 0: tipped forward)"),
    "min_rear_normal": ("N", "least normal force on the rear wheels while they touch"),
    "min_caster_normal": ("N", "least normal force on the casters while they touch"),
    "first_lift_s": ("s", "when the first lift (lift_height or more) began; NaN: none"),
    "peak_lift": ("m", "the highest lift of a wheel above its surface, other than going down at the edge; 0: none"),
    "caster_drop_s": ("s", "how long the casters were in the air going down the step (0: they rolled about the "
                           "edge onto the lower ground)"),
    "rear_drop_s": ("s", "how long the rear wheels were in the air going down the step (0: they rolled about the "
                         "edge)"),
    "t_end": ("s", "when the run ended, from the start"),
    "final_speed": ("m/s", "the rear axle's speed along the ground at the end"),
    "step_at": ("m", "the step's edge along the ground from the rear axle's start"),
}
"""The step-down run's columns: name → (unit, meaning)."""


def step_profile(x_S: float, depth: float, before: float = 1.0, after: float = 2.0) -> tuple[list, list]:
    """The ground's profile (xs, ys) [m] of a step ``depth`` [m] down at ``x_S`` [m] along the ground, from
    ``before`` [m] behind it to ``after`` [m] beyond it (for a drawing)."""
    return [x_S - before, x_S, x_S, x_S + after], [0.0, 0.0, -depth, -depth]


@dataclass(frozen=True)
class StepOptions:
    """The run's settings (SI; the module docstring describes them)."""

    lead: float = 0.005
    """The casters' distance to the edge at the start [m]."""
    run_on: float = 1.0
    """The run ends when the rear axle is this far past the edge, four wheels down [m]."""
    duration: float = 4.0
    """The run's longest time [s]."""
    lift_height: float = 0.005
    """A wheel leaving its surface counts as a lift from this height above it [m]."""
    fall_angle: float = 0.6
    """Backward tip: φ < −fall_angle [rad]."""


def check_step(depth: float, speed: float, slope_deg: float, rear_radius: float) -> None:
    """Refuse, with a one-line ConfigError, a ``depth`` [m] not in (0, DEPTH_LIMIT] or not below
    ``rear_radius`` [m], or a ``slope_deg`` [°] or ``speed`` [m/s] a coasting run does not accept
    (``robustness.coasting.check_coasting``)."""
    if not (math.isfinite(depth) and 0.0 < depth <= DEPTH_LIMIT and depth < rear_radius):
        raise ConfigError(f"step depth {depth} m is not allowed; expected a depth in (0, {DEPTH_LIMIT:g}] m and below "
                          f"the rear wheels' radius {rear_radius:g} m")
    check_coasting(slope_deg, speed)


def _wheel_gap(f, wheel: str, x, x_S: float):
    """The height [m] of ``wheel`` ("rear", "caster") above its surface at each sample of ``f``: its gap to the
    upper level, or to the lower ground once its axle ``x`` [m] is past the edge ``x_S`` [m]."""
    lower = np.where(x >= x_S, f[f"gap_{wheel}_lower"].to_numpy(), math.inf)
    return np.minimum(f[f"gap_{wheel}_upper"].to_numpy(), lower)


def _flights(f, wheel: str, x, x_S: float, gap):
    """The flights of ``wheel`` ("rear", "caster") in the samples ``f``: (start [s], end [s] or NaN if still
    up, down the step: whether it left the upper level at the edge and landed on the lower ground,
    height [m]: its highest gap in the air, ``gap`` its height at each sample); ``x`` its axle's position
    along the ground."""
    on = f["active"].str.contains(wheel).to_numpy()
    active = f["active"].to_numpy()
    out, k, n = [], 0, len(f)
    while k < n:
        if on[k]:
            k += 1
            continue
        j = k
        while j < n and not on[j]:
            j += 1
        before = active[k - 1] if k > 0 else ""
        after = active[j] if j < n else ""
        down = (f"{wheel}_upper" in before and x[k - 1] >= x_S - 1e-4 and f"{wheel}_lower" in after) if k else False
        height = float(gap[k:j].max())
        out.append((float(f["t"].iloc[k]), float(f["t"].iloc[j]) if j < n else math.nan, bool(down), height))
        k = j
    return out


def step_run(params: WheelieParams, depth: float, speed: float = 1.0, slope_deg: float = 0.0,
             options: StepOptions | None = None, series: bool = False) -> dict:
    """One step-down run (module docstring) of the user in the chair ``params``: coasting at ``speed`` [m/s]
    off a step ``depth`` [m] deep, on level ground or down ``slope_deg`` [°]; ``options``: StepOptions.
    Returns a row of STEP_COLUMNS; with ``series`` also ``"_series"``, the run's samples (sim.contact_chair's
    frame)."""
    o = options or StepOptions()
    body = compose(params)
    check_step(float(depth), float(speed), float(slope_deg), body.R)
    body = replace(body, slope=-math.radians(float(slope_deg)))
    r_c, d = params.chair.caster_radius, float(depth)
    x_S = body.wheelbase + o.lead
    chair = ContactChair(body.to_vector(), [body.phi0, body.wheelbase, r_c], terrain=step_terrain(x_S, d))
    gamma_tip = tipping_pitch(body, r_c)
    passed = {"rear": False, "caster": False}

    def valid(name, s):
        if name == "rear_lower":
            return s.points[0][0] >= x_S
        if name == "caster_lower":
            return s.points[2][0] >= x_S
        return True

    def on_edge(name, t, y, active):  # the integration restarts where the wheel's surface turns
        passed[name] = True
        return y, active

    watches = [
        Watch("tipped back", lambda t, y, a: y[2] + o.fall_angle, -1),
        Watch("tipped forward", lambda t, y, a: y[2] - body.phi0 - gamma_tip, +1),
        Watch("rear", lambda t, y, a: -1.0 if passed["rear"] else y[0] - x_S, +1, stop=False),
        Watch("caster", lambda t, y, a: -1.0 if passed["caster"] else chair.evaluate(y).points[2][0] - x_S, +1,
              stop=False),
        Watch("run on", lambda t, y, a: (y[0] - x_S - o.run_on if "rear_lower" in a and "caster_lower" in a
                                         else -1.0), +1),
    ]
    y0 = four_wheels_state(body, 0.0, float(speed))
    run = simulate_contacts(chair, y0, ("rear_upper", "caster_upper"), lambda t, y: 0.0, o.duration, watches, valid,
                            on_edge, ContactOptions())
    f = run.frame
    xr, xc = f["x_r"].to_numpy(), f["caster_x"].to_numpy()
    rear = _flights(f, "rear", xr, x_S, _wheel_gap(f, "rear", xr, x_S))
    caster = _flights(f, "caster", xc, x_S, _wheel_gap(f, "caster", xc, x_S))
    lifts = [(w, fl) for w, fls in (("rear", rear), ("casters", caster)) for fl in fls
             if not fl[2] and fl[3] >= o.lift_height]
    peak_lift = max([fl[3] for _, fls in (("rear", rear), ("casters", caster)) for fl in fls if not fl[2]],
                    default=0.0)
    caster_drop = sum((fl[1] - fl[0]) for fl in caster if fl[2])
    rear_drop = sum((fl[1] - fl[0]) for fl in rear if fl[2])
    casters_up = not f["active"].iloc[-1].count("caster")
    end = run.end
    if end == "tipped forward":
        score, verdict = 0, end
        reason = (f"the chair tips forward over its casters at {run.t_end:.2f} s (the rear wheels "
                  + ("off)" if not f["active"].iloc[-1].count("rear") else "about to lift)"))
    elif end == "tipped back":
        score, verdict = 0, end
        reason = f"the chair tips backwards at {run.t_end:.2f} s (φ < −{o.fall_angle:g} rad)"
    else:
        words = []
        for w, (t0, t1, _, h) in lifts:
            words.append(f"the {w} lift {h * 1e3:.0f} mm at {t0:.2f} s" + (f", down at {t1:.2f} s" if t1 == t1 else ""))
        drops = (f"the casters fly off the edge for {caster_drop:.2f} s" if caster_drop > 0
                 else "the casters roll about the edge") + (
            f", the rear wheels for {rear_drop:.2f} s" if rear_drop > 0 else ", the rear wheels roll about it")
        if casters_up:
            score, verdict = 1, "persists"
            reason = f"{drops}; the casters are still up at {run.t_end:.2f} s"
        elif lifts:
            score, verdict = 2, "transient"
            reason = f"{drops}; " + "; ".join(words) + "; four wheels down at the end"
        else:
            score, verdict = 3, "no lift"
            reason = f"{drops}; no other lift ({peak_lift * 1e3:.1f} mm at most); four wheels down at the end"
        if end == "chatter":
            reason += f" (contact chatter at {run.t_end:.2f} s: the run ends there)"
        elif end != "run on":
            reason += f" (the run reached {run.t_end:.2f} s before the rear axle was {o.run_on:g} m past the edge)"
    normals = f[["N_rear_upper", "N_rear_lower"]].min(axis=1)
    caster_normals = f[["N_caster_upper", "N_caster_lower"]].min(axis=1)
    peak = float((f["phi"] - body.phi0).max())
    row = {"step_depth": d, "speed": float(speed), "slope_deg": float(slope_deg), "score": score, "verdict": verdict,
           "reason": reason, "peak_forward_pitch": peak, "peak_backward_pitch": float((body.phi0 - f["phi"]).max()),
           "tip_pitch": gamma_tip, "pitch_margin": gamma_tip - peak,
           "min_rear_normal": float(np.nanmin(normals)) if normals.notna().any() else math.nan,
           "min_caster_normal": float(np.nanmin(caster_normals)) if caster_normals.notna().any() else math.nan,
           "first_lift_s": min((fl[0] for _, fl in lifts), default=math.nan), "peak_lift": float(peak_lift),
           "caster_drop_s": float(caster_drop), "rear_drop_s": float(rear_drop),
           "t_end": run.t_end, "final_speed": float(run.y[4]), "step_at": x_S}
    if series:
        row["_series"] = f
    return row
