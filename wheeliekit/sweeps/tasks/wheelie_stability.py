"""Task wheelie/stability: the static tipping angles of each point (``models.stability``): the
platform slopes at which the occupied chair tips backward (facing up-slope, casters lift) and forward
(facing down-slope, rear wheels lift), brakes on, and the centre of mass they come from. The user's
trunk lean ``trunk_lean`` [rad] is an input of the point (an axis, a sampling range or base; default
0, upright), not a parameter of the chair."""

from __future__ import annotations

from wheeliekit.errors import ParameterError
from wheeliekit.sweeps.tasks.base import Input
from wheeliekit.sweeps.tasks.wheelie import WheelieTask

TRUNK_LEAN = "trunk_lean"
STABILITY_TASK_COLUMNS = {
    "rear_tip_deg": ("°", "rearward tipping angle: platform slope, facing up-slope, at which the casters lift"),
    "forward_tip_deg": ("°", "forward tipping angle: platform slope, facing down-slope, at which the rear "
                             "wheels lift"),
    "com_x": ("m", "centre of mass of user, frame and rear wheels, forward of the rear wheels' ground contact"),
    "com_y": ("m", "centre of mass of user, frame and rear wheels, above the ground"),
}
STABILITY_METRICS = tuple(STABILITY_TASK_COLUMNS)
TRUNK_LEAN_COLUMN = ("rad", "the user's trunk (head, arms, trunk) about the hip, forward > 0")


def _check_trunk_lean(value: float) -> None:
    """ParameterError unless ``value`` [rad] is a trunk lean the static model accepts."""
    from wheeliekit.models.stability import check_trunk_lean
    try:
        check_trunk_lean(value)
    except ParameterError as exc:
        raise ParameterError(TRUNK_LEAN, value, exc.allowed) from None


class WheelieStability(WheelieTask):
    """wheelie/stability: metrics STABILITY_METRICS of one closed-form evaluation per point."""

    name = "stability"

    def inputs(self, spec) -> dict[str, Input]:
        """trunk_lean [rad]: the user's trunk about the hip, forward > 0 (default 0)."""
        return {TRUNK_LEAN: Input(0.0, *TRUNK_LEAN_COLUMN, _check_trunk_lean)}

    def metrics(self, spec) -> tuple[str, ...]:
        """STABILITY_METRICS: rearward and forward tipping angles [°], centre of mass x and y [m]."""
        return STABILITY_METRICS

    def columns(self, spec) -> dict[str, tuple[str, str]]:
        """trunk_lean and STABILITY_TASK_COLUMNS (and a limit search's)."""
        return {TRUNK_LEAN: TRUNK_LEAN_COLUMN, **STABILITY_TASK_COLUMNS, **super().columns(spec)}

    def run(self, ctx, inputs: dict, extra: dict | None = None) -> dict:
        """``static_stability`` of the point's parameters with the point's trunk lean."""
        from wheeliekit.models.stability import static_stability
        values = {TRUNK_LEAN: 0.0, **ctx.spec.base, **inputs, **(extra or {})}
        s = static_stability(ctx.params(inputs, extra), float(values[TRUNK_LEAN]))
        return {k: getattr(s, k) for k in STABILITY_METRICS}


TASK = WheelieStability()
