"""Quasi-static climb of a square curb edge by the rear wheels: the torque at the axle that rolls a
wheel of radius R up an edge of height h < R.

Idealisation: a rigid wheel on a rigid, square edge, no slip at the edge, quasi-static (no
acceleration, so no inertia), the whole weight W on the rear wheels (as in a wheelie). At the
moment the wheel leaves the lower ground it pivots about the edge; the weight acts at the axle, whose
horizontal distance from the edge point is sqrt(R² − (R − h)²), so the torque that holds the wheel
there, and rolls it up from rest, is

    τ = W·sqrt(R² − (R − h)²) = W·sqrt(h·(2R − h)).

It is the largest torque of the climb: the lever arm shrinks as the wheel rises.
"""

from __future__ import annotations

import math

from wheeliekit.errors import ParameterError
from wheeliekit.models.composition import WheelieBody


def rear_climb_torque(wheel_radius: float, curb_height: float, weight: float) -> float:
    """The quasi-static torque [N·m] (both rear wheels together) that rolls rear wheels of radius
    ``wheel_radius`` [m] up a square edge of height ``curb_height`` [m] carrying ``weight`` [N]:
    τ = W·sqrt(R² − (R − h)²). Refuses (ParameterError) h < 0, h ≥ R (the edge at or above the axle:
    the wheel cannot pivot up it), R ≤ 0 and W < 0."""
    R, h, W = float(wheel_radius), float(curb_height), float(weight)
    if not math.isfinite(R) or R <= 0.0:
        raise ParameterError("wheel_radius", wheel_radius, "a positive number [m]")
    if not math.isfinite(W) or W < 0.0:
        raise ParameterError("weight", weight, "a non-negative number [N]")
    if not math.isfinite(h) or not 0.0 <= h < R:
        raise ParameterError("curb_height", curb_height,
                             f"a number in [0, {R:g}) m: below the rear wheel's radius, which the wheel "
                             "can pivot up")
    return W * math.sqrt(R * R - (R - h) ** 2)


def rear_climb_torque_of(body: WheelieBody, curb_height: float) -> float:
    """The quasi-static rear-wheel climb torque [N·m] of a composed body over a curb of height
    ``curb_height`` [m]: W = M_total·g (user, frame and rear wheels) on wheels of radius R."""
    return rear_climb_torque(body.R, curb_height, body.M_total * body.g)
