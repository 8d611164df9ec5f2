"""Task wheelie/dynamic-stability: the dynamic-stability battery (``robustness.dynamic_stability``, ISO
7176-2 style) of each point's chair and user on one slope: a start up it at the motor's bound, a stop
forward down it, a braked roll-back on it, steps down of 5 and 10 cm and a 2 cm block met coasting down
it, each scored
3 (no lift) … 0 (a tip), with its pitch margin. The motor's bound ``torque_max`` [N·m] and the slope's magnitude ``slope_deg`` [°] are inputs of
the point (axes, sampling ranges or base), not parameters of the chair.

The study's controller is the assist: ``none`` runs the manoeuvres alone (no balance assist), and
paper, tuned, lqr and robust are the wheelie controllers of every wheelie study (designed once, on the
preset's nominal user or over the robust_box, not on each point's user), whose K commands the motor
while the casters are up, as the battery's assist does. So a study compares assists by listing them in
``controllers``, each point run once per controller."""

from __future__ import annotations

import math

from wheeliekit.sweeps.tasks.base import Input, in_range
from wheeliekit.sweeps.tasks.wheelie import CONTROLLER_MEANINGS, WheelieTask

MANOEUVRE_NAMES = ("start", "stop_forward", "stop_reverse", "step_down_5cm", "step_down_10cm",
                   "block")  # robustness.dynamic_stability.MANOEUVRES
MANOEUVRE_WORDS = {
    "start": "the start from rest up the slope, τ ramped to torque_max and held",
    "stop_forward": "the stop from 1.5 m/s down the slope, braking at torque_max",
    "stop_reverse": "the braked roll-back at 1 m/s on the uphill, braking at torque_max",
    "step_down_5cm": "coasting at 1 m/s off a 5 cm step down the slope (no motor, no assist)",
    "step_down_10cm": "coasting at 1 m/s off a 10 cm step down the slope (no motor, no assist)",
    "block": "coasting at 1.5 m/s down the slope into a 2 cm block (no motor, no assist)",
}
WAYS = {"start": "rear", "stop_forward": "forward", "stop_reverse": "rear", "step_down_5cm": "step",
        "step_down_10cm": "step", "block": "block"}
DYNAMIC_TASK_COLUMNS = {
    "dynamic_rear_score": ("-", "worst score of the backward manoeuvres (start, stop_reverse): 3 the casters stay "
                                "down, 2 they lift and come down, 1 a wheelie that persists, 0 a backward tip"),
    "dynamic_forward_score": ("-", "worst score of the forward manoeuvres (stop_forward, the steps down, the "
                                   "block): 3 no "
                                   "lift, 2 the rear wheels unload (would skid) or a transient lift, 1 the casters "
                                   "up at a step's end, 0 a tip"),
}
VERDICT_WORDS = {"rear": "no lift, transient, persists or tipped back",
                 "forward": "no lift, unloaded (would skid), landed, tipped forward or airborne",
                 "step": "no lift, transient, persists, tipped forward or tipped back",
                 "block": "forward tip, backward tip, rolled over or stopped"}
PITCH_WORDS = {"rear": "backwards, φ0 − φ, against φ0 + 0.6 rad (the fall pitch)",
               "forward": "forwards about the caster axle, γ, against the forward tipping pitch",
               "step": "towards whichever tip came nearer, forwards (γ against the tipping pitch) or backwards "
                       "(φ0 − φ against φ0 + 0.6 rad)",
               "block": "towards whichever tip came nearer, as for the steps"}
for _m in MANOEUVRE_NAMES:
    _way = WAYS[_m]
    DYNAMIC_TASK_COLUMNS[f"{_m}_score"] = ("-", f"score of {MANOEUVRE_WORDS[_m]} (3 no lift … 0 a tip)")
    DYNAMIC_TASK_COLUMNS[f"{_m}_verdict"] = ("-", f"its verdict in words: {VERDICT_WORDS[_way]}")
    DYNAMIC_TASK_COLUMNS[f"{_m}_pitch_margin"] = ("rad", f"its tipping pitch − its peak pitch {PITCH_WORDS[_way]} "
                                                         "(≤ 0: tipped)")
DYNAMIC_METRICS = tuple(DYNAMIC_TASK_COLUMNS)


DYNAMIC_INPUTS = {
    "torque_max": Input(60.0, "N·m", "the motor's |τ| bound at the wheels: the start's torque, the brakes' and "
                                     "the assist's saturation", in_range("torque_max", 0, 1000, "N·m", True)),
    "slope_deg": Input(0.0, "°", "the slope's magnitude: uphill for start and stop_reverse, downhill for "
                                 "stop_forward", in_range("slope_deg", 0, 20, "°")),
}
DYNAMIC_CONTROLLER_MEANINGS = {
    "none": "no balance assist: the manoeuvres' torque alone (the user's push or brake through the motor)",
    **{name: f"{meaning}; its K assists while the casters are up" for name, meaning in CONTROLLER_MEANINGS.items()},
}


class WheelieDynamic(WheelieTask):
    """wheelie/dynamic-stability: metrics DYNAMIC_METRICS of one battery on one slope per point."""

    name = "dynamic-stability"
    controllers = ("none", *WheelieTask.controllers)
    own_controllers = True
    meanings = DYNAMIC_CONTROLLER_MEANINGS

    def inputs(self, spec) -> dict[str, Input]:
        """torque_max [N·m] and slope_deg [°] (DYNAMIC_INPUTS)."""
        return dict(DYNAMIC_INPUTS)

    def metrics(self, spec) -> tuple[str, ...]:
        """DYNAMIC_METRICS: the worst scores rear and forward, and each manoeuvre's score, verdict and
        pitch margin [rad]."""
        return DYNAMIC_METRICS

    def columns(self, spec) -> dict[str, tuple[str, str]]:
        """The inputs and DYNAMIC_TASK_COLUMNS."""
        return {**{k: (i.unit, i.meaning) for k, i in DYNAMIC_INPUTS.items()}, **DYNAMIC_TASK_COLUMNS,
                **super().columns(spec)}

    def check_options(self, spec) -> None:
        """As every task's, and no limit search (a point records scores, not "stable")."""
        super().check_options(spec)
        if spec.limit is not None:
            raise ValueError("limit: a dynamic-stability study has no limit search (sweep slope_deg or torque_max)")

    def design(self, spec, name: str, mode: str | None, base):
        """None for ``none`` (no assist); otherwise the wheelie controller ``name`` (WheelieTask.design)."""
        return None if name == "none" else super().design(spec, name, mode, base)

    def warm_up(self, spec, ctx) -> None:
        """The models, the forward-tipping phase's, and the study's controllers (the robust K's tuning
        among them) once before the fork; a failing design is left to the points, which record it."""
        super().warm_up(spec, ctx)
        from wheeliekit.models.forward_tip import forward_tip
        forward_tip()
        for name in spec.controllers:
            try:
                ctx.controller(name, None)
            except Exception:  # the points record it
                pass

    def run(self, ctx, inputs: dict, extra: dict | None = None) -> dict:
        """``dynamic_battery`` of the point's parameters on its slope with its motor bound, assisted by
        the study's controller's K (none: not assisted)."""
        from wheeliekit.robustness.dynamic_stability import dynamic_battery, dynamic_scores

        values = {**{k: i.default for k, i in DYNAMIC_INPUTS.items()}, **ctx.spec.base, **inputs, **(extra or {})}
        name = inputs["controller"]
        law = ctx.controller(name, None)
        frame = dynamic_battery(ctx.params(inputs, extra), float(values["torque_max"]),
                                [float(values["slope_deg"])], {name: None if law is None else law.K})
        rear, forward = dynamic_scores(frame)
        out = {"dynamic_rear_score": rear, "dynamic_forward_score": forward}
        for _, row in frame.iterrows():
            m = row["manoeuvre"]
            margin = float(row["pitch_margin"])
            out.update({f"{m}_score": int(row["score"]), f"{m}_verdict": str(row["verdict"]),
                        f"{m}_pitch_margin": margin if math.isfinite(margin) else None})
        return out


TASK = WheelieDynamic()
