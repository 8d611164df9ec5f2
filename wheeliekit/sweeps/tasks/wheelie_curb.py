"""Task wheelie/curb: the highest curbs each point's chair and user mount (``ocp.curb.curb_limits``: a
bisection of curb-ascent OCPs over the curb's height for the casters, then one for the whole chair, the
rear wheels climbing after them; to 1 cm). The motor's bound ``torque_max`` [N·m], the start
``curb_distance`` [m] (the casters' leading point to the face) and ``approach_speed`` [m/s], the user's
``push_torque`` [N·m] on the hand rims and the ground's ``friction`` μ are inputs of the point (axes,
sampling ranges or base), not parameters of the chair. One transcribed curb problem serves every point
of a process (one with the traction bound, one without)."""

from __future__ import annotations

import math

from wheeliekit.sweeps.tasks.base import Input, in_range
from wheeliekit.sweeps.tasks.wheelie import WheelieTask

CURB_TASK_COLUMNS = {
    "casters_over": ("m", "highest curb the casters are carried over, the end recoverable (0: none; to 1 cm)"),
    "casters_over_censored": ("-", "upper: carried over even at the search's top (0.25 m); the limit is at least "
                                   "that"),
    "max_curb": ("m", "highest curb the whole chair mounts: the casters over, then the rear wheels up the step "
                      "with the casters on the top (sim.rear_climb; 0: none; to 1 cm)"),
    "curb_solves": ("-", "curb OCPs the two bisections solved"),
    "peak_torque_at_max": ("N·m", "largest |τ| of the casters' ascent at max_curb"),
    "time_at_face_at_max": ("s", "when the casters' leading point reaches the face, at max_curb"),
    "edge_speed_at_max": ("m/s", "the rear axle's speed when the rear wheels strike the edge, at max_curb"),
    "peak_traction_at_max": ("-", "largest |F_t|/N at the rear wheels of the casters' ascent at max_curb"),
}
CURB_METRICS = tuple(CURB_TASK_COLUMNS)


CURB_INPUTS = {
    "torque_max": Input(60.0, "N·m", "the motor's |τ| bound at the wheels", in_range("torque_max", 0, 500, "N·m", True)),
    "curb_distance": Input(0.3, "m", "the casters' leading point to the curb face at the start",
                           in_range("curb_distance", 0, 20, "m", True)),
    "approach_speed": Input(0.0, "m/s", "speed at the start of the run-up", in_range("approach_speed", 0, 5, "m/s")),
    "push_torque": Input(0.0, "N·m", "the user's push on the hand rims while the rear wheels climb",
                         in_range("push_torque", 0, 500, "N·m")),
    "friction": Input(None, "-", "ground friction coefficient μ bounding |F_t|/N at the rear wheels in the "
                                 "casters' ascent (none given: not bounded)", in_range("friction", 0, 2, "", True)),
}


class WheelieCurb(WheelieTask):
    """wheelie/curb: metrics CURB_METRICS of one bisection of curb OCPs per point."""

    name = "curb"

    def inputs(self, spec) -> dict[str, Input]:
        """torque_max [N·m], curb_distance [m] and approach_speed [m/s] (CURB_INPUTS)."""
        return dict(CURB_INPUTS)

    def metrics(self, spec) -> tuple[str, ...]:
        """CURB_METRICS: both limits [m], censoring, the solves, and the ascent at the whole-chair limit."""
        return CURB_METRICS

    def columns(self, spec) -> dict[str, tuple[str, str]]:
        """The inputs and CURB_TASK_COLUMNS (and a limit search's)."""
        return {**{k: (i.unit, i.meaning) for k, i in CURB_INPUTS.items()}, **CURB_TASK_COLUMNS,
                **super().columns(spec)}

    def run(self, ctx, inputs: dict, extra: dict | None = None) -> dict:
        """``curb_limits`` of the point's parameters with its motor bound, start, push and friction."""
        from wheeliekit.ocp.curb import CurbOptions, CurbProblem, curb_limits
        from wheeliekit.sweeps.designs import cached
        values = {**{k: i.default for k, i in CURB_INPUTS.items()}, **ctx.spec.base, **inputs, **(extra or {})}
        friction = values["friction"]
        bounded = friction is not None
        base = cached(("curb-problem", bounded), lambda: CurbProblem(CurbOptions(friction=1.0 if bounded else None)))
        problem = base.variant(curb_distance=float(values["curb_distance"]),
                               approach_speed=float(values["approach_speed"]),
                               friction=float(friction) if bounded else None)
        limits = curb_limits(ctx.params(inputs, extra), float(values["torque_max"]), problem=problem, tol=0.01,
                             push_torque=float(values["push_torque"]))
        whole, best = limits.whole_chair, limits.whole_chair.result
        found = best is not None and whole.height > 0
        return {"casters_over": limits.casters_over.height,
                "casters_over_censored": "upper" if limits.casters_over.censored else "",
                "max_curb": whole.height,
                "curb_solves": limits.casters_over.solves + (whole.solves if whole is not limits.casters_over else 0),
                "peak_torque_at_max": best.peak_torque if found else math.nan,
                "time_at_face_at_max": best.time_at_face if found else math.nan,
                "edge_speed_at_max": limits.climb.speed_at_edge if limits.climb is not None else math.nan,
                "peak_traction_at_max": best.peak_traction_ratio if found else math.nan}


TASK = WheelieCurb()
