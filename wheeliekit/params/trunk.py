"""The user's trunk: limits of the hip (strength, range, speed) and how the calibrated inertia is read.

The trunk model (models/trunk.py) splits the upper body at the hip into the chair frame with the
user's lower body and the HAT segment (head, arms and trunk; Winter's fractions, seed 000 app. 6.1).
The backrest sits at ψ_min: a stiff cushion that only pushes the trunk forward (it holds the trunk
of today's rigid body at balance), while the user's muscles give at most hip_torque_max either way.
No seed gives human strength or range of motion: every limit here is marked *assumed*, and the
tables of the trunk-assisted lift-off (docs/how-to/trunk-liftoff.md) sweep the hip torque rather
than trust one number.
"""

from __future__ import annotations

import math

import pandas as pd
from pydantic import model_validator

from wheeliekit.params.wheelie import _f, _Params


class TrunkParams(_Params):
    """Hip torque bound, trunk range and optional rate bound (SI, ψ relative to the frame)."""

    hip_torque_max: float = _f(50.0, "N·m", "bound on the user's hip torque |τ_h|", ge=0.0, le=500.0)
    hip_rate_max: float | None = _f(250.0, "N·m/s", "bound on the rate of change of the hip torque "
                                    "|dτ_h/dt|; none: the torque may step", gt=0.0, le=1e5)
    psi_min: float = _f(0.0, "rad", "the backrest: most backward trunk angle ψ relative to the frame, "
                        "where the backrest holds the trunk (psi_min = psi_max: the trunk locked there)",
                        ge=-1.2, le=1.5)
    psi_max: float = _f(0.52, "rad", "most forward trunk angle ψ relative to the frame", ge=-1.2, le=1.5)
    psi_rate_max: float | None = _f(None, "rad/s", "bound on |ψ̇|; none if not given", gt=0.0, le=50.0)
    backrest_stiffness: float = _f(5.0e4, "N·m/rad²", "backrest cushion: push = k·pen² (pen = ψ_min − ψ "
                                   "when the trunk presses into it)", gt=0.0, le=1e7)
    backrest_damping: float = _f(5.0e4, "N·m·s/rad³", "backrest cushion damping: push = pen²·(k − c·ψ̇)",
                                 ge=0.0, le=1e7)
    hat_inertia_share: float = _f(0.0, "-", "share of the calibrated extra upper-body inertia "
                                  "(reading.jc_scale) carried by the HAT; the rest by the frame", ge=0.0, le=1.0)

    @model_validator(mode="after")
    def _range_order(self):
        if self.psi_min > self.psi_max:
            raise ValueError(f"trunk psi_min = {self.psi_min} must not exceed psi_max = {self.psi_max}")
        if not self.locked and not self.psi_min <= 0.0 <= self.psi_max:
            raise ValueError(f"trunk range [{self.psi_min}, {self.psi_max}] rad must hold the seated posture "
                             "ψ = 0 (psi_min ≤ 0 ≤ psi_max), or be one angle (psi_min = psi_max: locked)")
        return self

    @property
    def locked(self) -> bool:
        """True when the range is one angle: the trunk is held there (the rigid body leaned by ψ)."""
        return self.psi_min == self.psi_max

    def describe(self, prefix: str = "trunk.") -> pd.DataFrame:
        """One row per field: name (after ``prefix``), value, unit, meaning, source."""
        table = super().describe(prefix)
        table["source"] = table["name"].str.removeprefix(prefix).map(TRUNK_SOURCES).fillna("")
        return table


TRUNK_SOURCES = {
    "hip_torque_max": "assumed: no seed gives human strength; swept 0–150 N·m in docs/how-to/trunk-liftoff.md",
    "psi_min": ("assumed: the backrest at the app. 6.1 posture (HAT vertical, four wheels down); "
                "a reclined backrest is ψ_min < 0"),
    "psi_max": f"assumed: {math.degrees(0.52):.0f}° forward",
    "hip_rate_max": ("assumed: 50 N·m built up in 0.2 s, the order of a healthy adult's voluntary rate of "
                     "torque development; no seed gives it. Without it the optimum steps the hip torque "
                     "by ~40 N·m within 25 ms (docs/how-to/trunk-liftoff.md, swept there)"),
    "psi_rate_max": "assumed: no bound (the hip torque and its rate bound limit the speed)",
    "backrest_stiffness": "assumed: holds the nominal HAT at balance (44.5 N·m) at 1.7° of cushion travel",
    "backrest_damping": "assumed: Hunt–Crossley c = k·(1 s/rad), a soft, mostly plastic contact",
    "hat_inertia_share": ("reading: the HAT keeps Winter's radius of gyration 0.496 (seed 000 app. 6.1); "
                          "the calibrated extra inertia is the frame's (docs/explanations/readings.md, 'The trunk model')"),
}
