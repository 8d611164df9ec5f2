"""Rolling down a slope into a small block: the seed-000 chair, coasting, meets a block with its casters,
in the manner of the simulation study of this test by Thomas, Borisoff and Sparrey (2018, Journal of
NeuroEngineering and Rehabilitation: a Madymo model validated against 189 trials), with its four
outcomes: the chair tips forward, tips backward, rolls over the block, or is stopped by it.

The run (``block_run``). The chair faces down a slope of ``slope_deg`` (the model's α = −slope), four
wheels down, coasting (τ = 0: the user neither pushes nor brakes) at ``speed`` [m/s] when its casters
are ``lead`` (5 mm) from the block's edge; the block, of height h normal to the slope, lies across the
path and is long (a step up: once over its edge the casters roll on its top). The model is
``models.contact_chair``: the casters on the ground, on the block's edge as a pivot (they roll about
it) or on its top; the rear wheels on the ground, rolling without slip; plastic impacts
(``sim.contact_chair``). The casters' first touch on the edge is such an impact: it takes the velocity
of the caster axle towards the edge, slows the chair and pitches it nose up.

Outcomes (OUTCOMES), the first of these to happen:

- **forward tip**: the rear wheels are off the ground and the frame's forward pitch γ = φ − φ0 reaches
  the tipping pitch (``models.forward_tip.tipping_pitch`` on the slope: the whole chair's centre of
  mass above the caster axle in the gravity frame), past which gravity only pitches it further;
- **backward tip**: the upper body passes ``fall_angle`` (0.6 rad) behind the ground's normal,
  φ < −fall_angle, the battery's and the hybrid simulator's fall (the chair has no anti-tippers);
- **stopped**: the rear axle's speed falls to zero with the rear wheels on the ground (the chair
  stops, then rests against the block) before the caster axle is over the edge (a chair pitched forward
  on its casters has not stopped until it is back on its rear wheels);
- **rolled over**: the caster axle passes over the edge, and the chair, upright, rolls on until the rear
  wheels reach the block or ``hold`` (1 s) has passed, with neither tip in that time.

A run that reaches ``duration`` (4 s) with none of these, or chatters between contacts, is
"undecided", with its reason; no shipped grid point is.

Not modelled: tyre and caster compliance, caster swivel, a block that is short (the rear wheels' climb
is not run: the run ends when they reach it), the user's reaction and bracing, rolling resistance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import pandas as pd

from wheeliekit.errors import ConfigError
from wheeliekit.models import compose
from wheeliekit.models.contact_chair import CONTACTS, ContactChair, four_wheels_state
from wheeliekit.models.forward_tip import tipping_pitch
from wheeliekit.params.wheelie import WheelieParams
from wheeliekit.robustness.coasting import check_coasting
from wheeliekit.sim.contact_chair import ContactOptions, Watch, simulate_contacts

OUTCOMES = ("forward tip", "backward tip", "rolled over", "stopped")
"""The four outcomes of the published study, in the order of the outcome maps' colours."""

BLOCK_COLUMNS = {
    "slope_deg": ("°", "the slope's magnitude, downhill: the chair faces down it"),
    "speed": ("m/s", "the chair's speed when its casters are `lead` from the block's edge (coasting, τ = 0)"),
    "block_height": ("m", "the block's height normal to the slope (below the caster radius)"),
    "outcome": ("-", "forward tip: rear wheels off and γ = φ − φ0 at the tipping pitch (centre of mass above the "
                     "caster axle); backward tip: φ < −fall_angle (0.6 rad); stopped: the rear axle's speed falls "
                     "to 0 before the casters are over the edge; rolled over: the caster axle passes over the "
                     "edge and the chair rolls on upright until the rear wheels reach the block or hold (1 s) "
                     "passes; undecided: none of these by duration (4 s)"),
    "reason": ("-", "what happened, in words, with the times"),
    "t_outcome": ("s", "when the outcome was decided, from the start"),
    "impact_speed_loss": ("m/s", "the rear axle's speed lost in the casters' impact on the edge"),
    "peak_forward_pitch": ("rad", "largest forward pitch γ = φ − φ0 of the run"),
    "peak_backward_pitch": ("rad", "largest backward pitch φ0 − φ of the run"),
    "tip_pitch": ("rad", "the forward tipping pitch on this slope"),
    "rear_lifted": ("-", "whether the rear wheels rose lift_height (5 mm) or more off the ground (a hop at the "
                         "casters' impact; less is the rigid model's rocking, within a tyre's deflection)"),
    "peak_rear_lift": ("m", "the rear wheels' highest rise off the ground"),
    "casters_over_s": ("s", "when the caster axle passed over the edge; NaN: never"),
    "final_speed": ("m/s", "the rear axle's speed along the ground at the outcome"),
    "block_at": ("m", "the block's edge along the ground from the rear axle's start"),
}
"""The downhill-block run's columns: name → (unit, meaning)."""


@dataclass(frozen=True)
class BlockOptions:
    """The run's settings (SI; the module docstring describes them)."""

    lead: float = 0.005
    """The casters' distance to the edge at the start [m]."""
    hold: float = 1.0
    """After the casters are over, the time the chair must roll on upright [s]."""
    duration: float = 4.0
    """The run's longest time [s]."""
    fall_angle: float = 0.6
    """Backward tip: φ < −fall_angle [rad]."""
    lift_height: float = 0.005
    """A rise of the rear wheels off the ground that counts as a lift [m]: about a tyre's deflection under
    load, which the rigid model does not have (its plastic impacts rock the wheels by about a millimetre)."""


def check_block(slope_deg: float, speed: float, block_height: float, caster_radius: float) -> None:
    """Refuse, with a one-line ConfigError, a ``slope_deg`` [°] or ``speed`` [m/s] a coasting run does not
    accept (``robustness.coasting.check_coasting``) or a ``block_height`` [m] not in (0, ``caster_radius``
    [m])."""
    check_coasting(slope_deg, speed)
    if not (math.isfinite(block_height) and 0.0 < block_height < caster_radius):
        raise ConfigError(f"block height {block_height} m is not allowed; expected a height in (0, {caster_radius:g}) "
                          "m (below the caster radius)")


def block_run(params: WheelieParams, slope_deg: float, speed: float, block_height: float,
              options: BlockOptions | None = None, series: bool = False) -> dict:
    """One downhill-block run (module docstring) of the user in the chair ``params``: the chair coasting down
    ``slope_deg`` [°] at ``speed`` [m/s] into a block ``block_height`` [m] high; ``options``: BlockOptions
    (the lead, the hold, the duration, the fall angle). Returns a row of
    BLOCK_COLUMNS (the inputs included); with ``series`` also ``"_series"``, the run's samples
    (sim.contact_chair's frame)."""
    o = options or BlockOptions()
    r_c = params.chair.caster_radius
    check_block(float(slope_deg), float(speed), float(block_height), r_c)
    body = replace(compose(params), slope=-math.radians(float(slope_deg)))
    h = float(block_height)
    reach = math.sqrt(r_c ** 2 - (r_c - h) ** 2)  # caster axle to edge, along the ground, at first touch
    x_r0 = 0.0
    y0 = four_wheels_state(body, x_r0, float(speed))
    x_edge = x_r0 + body.wheelbase + reach + o.lead
    chair = ContactChair(body.to_vector(), [body.phi0, body.wheelbase, r_c, x_edge, h])
    gamma_tip = tipping_pitch(body, r_c)
    state = {"over": math.nan}

    def valid(name, s):
        cx = s.points[2][0]
        if name in ("caster_ground", "caster_edge"):
            return cx < x_edge
        if name == "caster_top":
            return cx >= x_edge
        return name == "rear"

    def caster_x(y):
        return chair.evaluate(y).points[2][0]

    def over(t, y, active):
        return caster_x(y) - x_edge if math.isnan(state["over"]) else 1.0

    def on_event(name, t, y, active):
        state["over"] = t
        return y, tuple("caster_top" if n == "caster_edge" else n for n in active)

    watches = [
        Watch("backward tip", lambda t, y, a: y[2] + o.fall_angle, -1),
        Watch("forward tip", lambda t, y, a: -1.0 if "rear" in a else y[2] - body.phi0 - gamma_tip, +1),
        Watch("stopped", lambda t, y, a: y[4] if math.isnan(state["over"]) and "rear" in a else 1.0, -1),
        Watch("over", over, +1, stop=False),
        Watch("rolled over", lambda t, y, a: (float(chair.evaluate(y).gaps[CONTACTS.index("rear_edge")])
                                              if not math.isnan(state["over"]) else 1.0), -1),
        Watch("rolled over", lambda t, y, a: (t - state["over"] - o.hold) if not math.isnan(state["over"]) else -1.0,
              +1),
    ]
    run = simulate_contacts(chair, y0, ("rear", "caster_ground"), lambda t, y: 0.0, o.duration, watches, valid,
                            on_event, ContactOptions())
    f, ev = run.frame, run.events
    outcome = run.end if run.end in OUTCOMES else "undecided"
    impacts = ev[ev["kind"] == "impact"]
    loss = float(impacts["y_before"].iloc[0][4] - impacts["y_after"].iloc[0][4]) if len(impacts) else math.nan
    rise = float((f["y_r"] - body.R).max())
    lifted = rise >= o.lift_height
    t_over = state["over"]
    if outcome == "forward tip":
        reason = f"the rear wheels lift and the chair tips forward over the block at {run.t_end:.2f} s"
    elif outcome == "backward tip":
        reason = f"the casters' impact pitches the chair back; it tips backwards at {run.t_end:.2f} s"
    elif outcome == "stopped":
        reason = f"the chair stops against the block at {run.t_end:.2f} s, the casters not over its edge"
    elif outcome == "rolled over":
        reason = (f"the casters are over the edge at {t_over:.2f} s and the chair rolls on upright"
                  + (f" (the rear wheels hopped {rise * 1000:.0f} mm)" if lifted else ""))
    else:
        reason = (f"contact chatter at {run.t_end:.2f} s" if run.end == "chatter"
                  else f"none of the outcomes by {run.t_end:.2f} s")
    row = {"slope_deg": float(slope_deg), "speed": float(speed), "block_height": h, "outcome": outcome,
           "reason": reason, "t_outcome": run.t_end, "impact_speed_loss": loss,
           "peak_forward_pitch": float((f["phi"] - body.phi0).max()),
           "peak_backward_pitch": float((body.phi0 - f["phi"]).max()), "tip_pitch": gamma_tip,
           "rear_lifted": lifted, "peak_rear_lift": max(rise, 0.0), "casters_over_s": t_over,
           "final_speed": float(run.y[4]), "block_at": x_edge}
    if series:
        row["_series"] = f
    return row


def block_grid(params: WheelieParams, slopes_deg, speeds, heights, options: BlockOptions | None = None,
               progress=None) -> pd.DataFrame:
    """``block_run`` over every slope of ``slopes_deg`` [°] × speed of ``speeds`` [m/s] × block height of
    ``heights`` [m] of the user in the chair ``params``, with ``options`` (BlockOptions);
    ``progress(done, total)`` is called after each run. Returns a DataFrame of BLOCK_COLUMNS."""
    rows = []
    grid = [(s, v, h) for s in slopes_deg for v in speeds for h in heights]
    for k, (s, v, h) in enumerate(grid):
        rows.append(block_run(params, s, v, h, options))
        if progress:
            progress(k + 1, len(grid))
    return pd.DataFrame(rows, columns=list(BLOCK_COLUMNS))


def block_profile(x_E: float, height: float, before: float = 1.0, after: float = 2.0) -> tuple[list, list]:
    """The ground's profile (xs, ys) [m] of a block ``height`` [m] high whose edge is at ``x_E`` [m] along
    the ground, from ``before`` [m] behind it to ``after`` [m] beyond it (for a drawing)."""
    return [x_E - before, x_E, x_E, x_E + after], [0.0, 0.0, height, height]


def block_score(row: dict) -> tuple[int, str]:
    """(score, direction) of a downhill-block run ``row`` (BLOCK_COLUMNS) in the dynamic-stability
    battery's scale (robustness.dynamic_stability): 0 a tip — direction "rear" for a backward tip,
    "forward" for a forward one —; else "forward" and 2 when the rear wheels left the ground (a transient
    lift) or the run is undecided, 3 when they kept it (the casters rising over the block or against it
    is the manoeuvre, not a lift)."""
    if row["outcome"] == "backward tip":
        return 0, "rear"
    if row["outcome"] == "forward tip":
        return 0, "forward"
    return (2 if row["rear_lifted"] or row["outcome"] == "undecided" else 3), "forward"


def outcome_counts(frame: pd.DataFrame) -> dict[str, int]:
    """How many runs of ``frame`` (BLOCK_COLUMNS) end in each outcome, OUTCOMES first, "undecided" last."""
    counts = frame["outcome"].value_counts()
    return {name: int(counts.get(name, 0)) for name in (*OUTCOMES, "undecided")}

