"""Design tables for wheelchair fitting: where to put the rear axle for a user so that an assisted
wheelie stays within the motor and the chair stays safe (seed 000's models, eqs 42, 62 and the OCP).

For each user and shoulder–axle offset: (a) the lift-off torque τ_nf ≤ the motor's limit;
(b) the minimum-effort lift-off with |τ| ≤ the limit is feasible; (c) the rearward static
stability margin — how far the centre of mass sits ahead of the rear axle with four wheels down,
dx_cg — is at least the required margin.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from wheeliekit.models import compose
from wheeliekit.ocp.liftoff import LiftoffOptions, LiftoffProblem
from wheeliekit.params.wheelie import WheelieParams
from wheeliekit.models.liftoff_torque import liftoff_torque_of

FITTING_COLUMNS = {
    "user": ("-", "user label: stature/mass"), "stature": ("m", "user stature"), "mass": ("kg", "user mass"),
    "offset": ("m", "shoulder–rear axle offset, shoulder forward > 0"),
    "tau_liftoff": ("N·m", "lift-off torque (eq 62)"), "torque_ok": ("-", "τ_nf ≤ motor limit"),
    "J": ("N²·s", "minimum effort with the torque bound"), "ocp_feasible": ("-", "lift-off OCP solved"),
    "margin": ("m", "centre of mass ahead of the rear axle (static rearward margin)"),
    "margin_ok": ("-", "margin ≥ required"), "ok": ("-", "all three"),
}
RANGE_COLUMNS = {"user": ("-", "the user's label (stature / mass)"), "stature": ("m", "the user's standing height"),
                 "mass": ("kg", "the user's body mass"),
                 "offset_min": ("m", "smallest offset meeting all three"),
                 "offset_max": ("m", "largest offset meeting all three"),
                 "n_ok": ("-", "offsets meeting all three")}


@dataclass(frozen=True)
class FittingTable:
    """The fitting design table: one row per user × offset with each criterion, the offset ranges that fit,
    the motor limit [N·m] and the margin [m]."""

    frame: pd.DataFrame = field(repr=False)
    ranges: pd.DataFrame = field(repr=False)
    torque_max: float
    margin: float

    def to_frame(self) -> pd.DataFrame:
        return self.frame.copy()

    def to_dict(self) -> dict:
        return {"torque_max": self.torque_max, "margin": self.margin,
                "ranges": self.ranges.to_dict(orient="records")}


def fitting_table(base: WheelieParams, users: list[tuple[float, float | None]], torque_max: float,
                  margin: float, offsets=None, progress=None) -> FittingTable:
    """users = [(stature m, mass kg or None for BMI 25)]; offsets in m (default −0.05…+0.15, 21)."""
    offsets = np.round(np.linspace(-0.05, 0.15, 21), 6) if offsets is None else np.asarray(offsets, float)
    problem = LiftoffProblem(LiftoffOptions(torque_max=torque_max, max_iter=500))
    rows = []
    for i, (stature, mass) in enumerate(users):
        warm = None
        for d in offsets:
            params = base.replace(**{"user.stature": float(stature), "user.mass": mass,
                                     "user.offset": float(d)})
            body = compose(params)
            tau = liftoff_torque_of(body).tau_liftoff
            result = problem.solve(body, warm_start=warm if warm is not None and warm.success else None)
            warm = result
            m = params.user.body_mass
            rows.append({"user": f"{stature:.2f} m / {m:.0f} kg", "stature": stature, "mass": m,
                         "offset": float(d), "tau_liftoff": tau, "torque_ok": tau <= torque_max,
                         "J": result.J if result.success else np.nan, "ocp_feasible": result.success,
                         "margin": body.dx_cg, "margin_ok": body.dx_cg >= margin})
        if progress:
            progress(i + 1, len(users))
    frame = pd.DataFrame(rows)
    frame["ok"] = frame["torque_ok"] & frame["ocp_feasible"] & frame["margin_ok"]
    ranges = []
    for user, g in frame.groupby("user", sort=False):
        good = g[g["ok"]]
        ranges.append({"user": user, "stature": g["stature"].iloc[0], "mass": g["mass"].iloc[0],
                       "offset_min": good["offset"].min() if len(good) else np.nan,
                       "offset_max": good["offset"].max() if len(good) else np.nan, "n_ok": len(good)})
    return FittingTable(frame, pd.DataFrame(ranges), torque_max, margin)
