"""Task wheelie/downhill-block: the chair coasting down a slope into a small block
(``robustness.downhill_block.block_run``), and which of the four outcomes of the published simulation
study it meets — forward tip, backward tip, rolled over, stopped. The slope ``slope_deg`` [°], the speed
``speed`` [m/s] at the block and the block's height ``block_height`` [m] are inputs of the point (axes,
sampling ranges or base); the user and the chair are the preset's parameters (``user.offset`` and the
rest as axes). The chair coasts (τ = 0): the task's one controller is "none"."""

from __future__ import annotations

import pandas as pd

from wheeliekit.errors import ConfigError, ParameterError
from wheeliekit.robustness.coasting import SLOPE_LIMIT_DEG, SPEED_LIMIT
from wheeliekit.sweeps.tasks.base import Input, in_range
from wheeliekit.sweeps.tasks.wheelie import WheelieTask

OUTCOME_COLOURS = {"forward tip": "#d9534f", "backward tip": "#7b4fa0", "rolled over": "#5cb85c",
                   "stopped": "#f0ad4e", "undecided": "#9e9e9e"}
"""The outcome map's colour of each outcome (OUTCOMES and "undecided")."""
BLOCK_METRICS = ("outcome", "reason", "t_outcome", "impact_speed_loss", "peak_forward_pitch", "peak_backward_pitch",
                 "tip_pitch", "rear_lifted", "peak_rear_lift", "casters_over_s", "final_speed")
"""The metrics a point records (their columns: robustness.downhill_block.BLOCK_COLUMNS)."""


BLOCK_INPUTS = {
    "slope_deg": Input(6.0, "°", "the slope's magnitude, downhill: the chair faces down it",
                       in_range("slope_deg", 0.0, SLOPE_LIMIT_DEG, "°")),
    "speed": Input(1.5, "m/s", "the chair's speed as its casters meet the block (coasting)",
                   in_range("speed", 0.01, SPEED_LIMIT, "m/s")),
    "block_height": Input(0.02, "m", "the block's height normal to the slope (below the caster radius)",
                          in_range("block_height", 0.001, 0.1, "m")),
}


class WheelieBlock(WheelieTask):
    """wheelie/downhill-block: metrics BLOCK_METRICS of one downhill-block run per point."""

    name = "downhill-block"
    controllers = ("none",)
    own_controllers = True
    meanings = {"none": "coasting: τ = 0 (the user neither pushes nor brakes; no assist)"}

    def inputs(self, spec) -> dict[str, Input]:
        """slope_deg [°], speed [m/s] and block_height [m] (BLOCK_INPUTS)."""
        return dict(BLOCK_INPUTS)

    def metrics(self, spec) -> tuple[str, ...]:
        """BLOCK_METRICS: the outcome, its reason and time, and the run's margins."""
        return BLOCK_METRICS

    def columns(self, spec) -> dict[str, tuple[str, str]]:
        """The inputs and the run's columns (robustness.downhill_block.BLOCK_COLUMNS)."""
        from wheeliekit.robustness.downhill_block import BLOCK_COLUMNS
        return {**{k: (i.unit, i.meaning) for k, i in BLOCK_INPUTS.items()},
                **{k: BLOCK_COLUMNS[k] for k in BLOCK_METRICS}, **super().columns(spec)}

    def uses_robust_k(self, spec) -> bool:
        """No controller is designed: the chair coasts."""
        return False

    def outcome_map(self, spec) -> tuple[str, dict[str, str]]:
        """(metric, category → colour): the page maps ``outcome`` over the study's axes."""
        return "outcome", dict(OUTCOME_COLOURS)

    def summary(self, frame):
        """How many points end in each outcome, per value of the slope and of every swept parameter (the
        dotted names, such as user.offset): the outcome map's panels, summed over its speed × block
        height cells."""
        from wheeliekit.robustness.downhill_block import outcome_counts
        done = frame[frame["status"] == "done"] if "status" in frame else frame
        if done.empty:
            return None
        keys = [c for c in done.columns if (c == "slope_deg" or "." in c) and done[c].nunique() > 1]
        groups = done.groupby(keys, sort=True) if keys else [((), done)]
        rows = []
        for key, g in groups:
            key = key if isinstance(key, tuple) else (key,)
            rows.append({**dict(zip(keys, key)), **outcome_counts(g), "points": len(g)})
        return pd.DataFrame(rows)

    def run(self, ctx, inputs: dict, extra: dict | None = None) -> dict:
        """``block_run`` of the point's parameters with its slope, speed and block."""
        from wheeliekit.robustness.downhill_block import block_run
        values = {**{k: i.default for k, i in BLOCK_INPUTS.items()}, **ctx.spec.base, **inputs, **(extra or {})}
        params = ctx.params(inputs, extra)
        try:
            row = block_run(params, float(values["slope_deg"]), float(values["speed"]), float(values["block_height"]))
        except ConfigError as exc:
            raise ParameterError("block_height", values["block_height"], str(exc), message=str(exc)) from None
        return {k: row[k] for k in BLOCK_METRICS}


TASK = WheelieBlock()
