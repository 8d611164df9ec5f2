"""Task wheelie/curb: the highest curb each point's chair and user mount with the casters
(``ocp.curb.largest_curb``: a bisection of curb-ascent OCPs over the curb's height, to 1 cm). The
motor's bound ``torque_max`` [N·m], the start ``curb_distance`` [m] (the casters' leading point to the
face) and ``approach_speed`` [m/s] are inputs of the point (axes, sampling ranges or base), not
parameters of the chair. One transcribed curb problem serves every point of a process."""

from __future__ import annotations

import math

from wheeliekit.errors import ParameterError
from wheeliekit.sweeps.tasks.base import Input, finite
from wheeliekit.sweeps.tasks.wheelie import WheelieTask

CURB_TASK_COLUMNS = {
    "max_curb": ("m", "highest curb the casters are carried over (0: none; bisection to 1 cm)"),
    "max_curb_censored": ("-", "upper: mounted even at the search's top (0.25 m); the limit is at least that"),
    "curb_solves": ("-", "curb OCPs the bisection solved"),
    "peak_torque_at_max": ("N·m", "largest |τ| of the ascent of the highest curb"),
    "time_at_face_at_max": ("s", "when the casters' leading point reaches the face, highest curb"),
}
CURB_METRICS = tuple(CURB_TASK_COLUMNS)


def _check(name: str, low: float, high: float, unit: str, low_open: bool = False):
    def check(value: float) -> None:
        finite(name, value)
        if not (low < value if low_open else low <= value) or value > high:
            raise ParameterError(name, value, f"a value in {'(' if low_open else '['}{low:g}, {high:g}] {unit}")
    return check


CURB_INPUTS = {
    "torque_max": Input(60.0, "N·m", "the motor's |τ| bound at the wheels", _check("torque_max", 0, 500, "N·m", True)),
    "curb_distance": Input(0.3, "m", "the casters' leading point to the curb face at the start",
                           _check("curb_distance", 0, 20, "m", True)),
    "approach_speed": Input(0.0, "m/s", "speed at the start of the run-up", _check("approach_speed", 0, 5, "m/s")),
}


class WheelieCurb(WheelieTask):
    """wheelie/curb: metrics CURB_METRICS of one bisection of curb OCPs per point."""

    name = "curb"

    def inputs(self, spec) -> dict[str, Input]:
        """torque_max [N·m], curb_distance [m] and approach_speed [m/s] (CURB_INPUTS)."""
        return dict(CURB_INPUTS)

    def metrics(self, spec) -> tuple[str, ...]:
        """CURB_METRICS: the highest curb [m], its censoring, the solves, its peak torque and time at the face."""
        return CURB_METRICS

    def columns(self, spec) -> dict[str, tuple[str, str]]:
        """The inputs and CURB_TASK_COLUMNS (and a limit search's)."""
        return {**{k: (i.unit, i.meaning) for k, i in CURB_INPUTS.items()}, **CURB_TASK_COLUMNS,
                **super().columns(spec)}

    def run(self, ctx, inputs: dict, extra: dict | None = None) -> dict:
        """``largest_curb`` of the point's parameters with its motor bound and start."""
        from wheeliekit.ocp.curb import CurbOptions, CurbProblem, largest_curb
        from wheeliekit.sweeps.designs import cached
        values = {**{k: i.default for k, i in CURB_INPUTS.items()}, **ctx.spec.base, **inputs, **(extra or {})}
        base = cached(("curb-problem",), lambda: CurbProblem(CurbOptions()))
        problem = base.variant(curb_distance=float(values["curb_distance"]),
                               approach_speed=float(values["approach_speed"]))
        limit = largest_curb(ctx.params(inputs, extra), float(values["torque_max"]), problem=problem, tol=0.01)
        best = limit.result
        return {"max_curb": limit.height, "max_curb_censored": "upper" if limit.censored else "",
                "curb_solves": limit.solves,
                "peak_torque_at_max": best.peak_torque if best is not None else math.nan,
                "time_at_face_at_max": best.time_at_face if best is not None else math.nan}


TASK = WheelieCurb()
