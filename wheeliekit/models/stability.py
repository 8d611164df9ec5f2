"""Static stability of the occupied chair: its rearward and forward tipping angles, as the ISO 7176-1
tilting-platform test measures them.

The chair stands with four wheels down on a platform that is tilted slowly, brakes on. Facing
up-slope, the casters lift when the vertical through the centre of mass passes over the rear wheels'
ground contact; facing down-slope, the rear wheels lift when it passes over the casters' contact.
The centre of mass is that of the whole occupied chair: the upper body of ``compose()`` (user and
frame; with a trunk lean, the trunk model's body held at that lean) plus the two rear wheels.

Assumptions: the chair and the user's pose are rigid and fixed while the platform tilts; brakes on,
so the chair neither rolls nor slides; the rear wheels' mass is the physical two wheels,
2·chair.wheel_mass, at the axle (R above the ground; ``reading.wheel_mass_count`` is a reading of
the dynamic model and does not enter here); the casters' mass is neglected (the parameters carry
none); the caster's ground contact lies directly below the caster axle, a horizontal ``wheelbase``
ahead of the rear contact (caster trail neglected); tyre deflection neglected.

Coordinates: x [m] forward of the rear wheels' ground contact (directly below the rear axle), y [m]
above the ground, four wheels down on level ground. The parameters' ``slope`` does not enter: the
tipping angle is itself the platform's slope, measured from level.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from wheeliekit.errors import ParameterError
from wheeliekit.models.composition import WheelieBody, compose
from wheeliekit.models.trunk import compose_trunk
from wheeliekit.params.wheelie import WheelieParams

TRUNK_LEAN_LIMIT = 1.2  # rad: the largest |ψ| the static model accepts (the HAT about the hip)

STABILITY_COLUMNS = {
    "offset": ("m", "shoulder–rear axle horizontal distance, shoulder forward > 0 (user.offset)"),
    "trunk_lean": ("rad", "the user's trunk (head, arms, trunk) about the hip, forward > 0"),
    "rear_tip_deg": ("°", "rearward tipping angle: platform slope, facing up-slope, at which the casters lift"),
    "forward_tip_deg": ("°", "forward tipping angle: platform slope, facing down-slope, at which the rear "
                             "wheels lift"),
    "rear_tip_rad": ("rad", "rearward tipping angle, atan2(com_x, com_y)"),
    "forward_tip_rad": ("rad", "forward tipping angle, atan2(wheelbase − com_x, com_y)"),
    "com_x": ("m", "centre of mass of user, frame and rear wheels, forward of the rear wheels' ground contact"),
    "com_y": ("m", "centre of mass of user, frame and rear wheels, above the ground"),
    "mass": ("kg", "user + frame + two rear wheels"),
    "wheelbase": ("m", "rear contact to caster contact, horizontal (caster trail neglected)"),
}


@dataclass(frozen=True)
class StaticStability:
    """Tipping angles of the occupied chair on a tilted platform (ISO 7176-1 style), brakes on.

    ``rear_tip_deg``/``rear_tip_rad``: the slope [°/rad], chair facing up-slope, at which the casters
    lift (negative: the chair already tips backward on level ground). ``forward_tip_deg``/
    ``forward_tip_rad``: the slope, facing down-slope, at which the rear wheels lift (negative: it
    already tips forward). ``com_x`` [m] forward of the rear contact and ``com_y`` [m] above the
    ground: the centre of mass of user, frame and rear wheels, four wheels down on level ground;
    ``mass`` [kg] its mass; ``wheelbase`` [m]; ``offset`` [m] the user.offset and ``trunk_lean``
    [rad] the trunk angle it was computed at."""

    rear_tip_deg: float
    forward_tip_deg: float
    rear_tip_rad: float
    forward_tip_rad: float
    com_x: float
    com_y: float
    mass: float
    wheelbase: float
    offset: float
    trunk_lean: float

    def to_dict(self) -> dict:
        """The fields as a dict of floats, named as STABILITY_COLUMNS."""
        return {k: float(v) for k, v in asdict(self).items()}

    def to_frame(self) -> pd.DataFrame:
        """One row, columns in STABILITY_COLUMNS order."""
        return pd.DataFrame([self.to_dict()], columns=list(STABILITY_COLUMNS))


def check_trunk_lean(trunk_lean: float) -> float:
    """``trunk_lean`` [rad] as a float; ParameterError unless it is finite and |ψ| ≤ TRUNK_LEAN_LIMIT."""
    try:
        psi = float(trunk_lean)
    except (TypeError, ValueError):
        raise ParameterError("trunk_lean", trunk_lean, f"an angle in [-{TRUNK_LEAN_LIMIT}, "
                             f"{TRUNK_LEAN_LIMIT}] rad") from None
    if not (math.isfinite(psi) and abs(psi) <= TRUNK_LEAN_LIMIT):
        raise ParameterError("trunk_lean", psi, f"an angle in [-{TRUNK_LEAN_LIMIT}, {TRUNK_LEAN_LIMIT}] rad")
    return psi


def upper_body(params: WheelieParams, trunk_lean: float = 0.0) -> WheelieBody:
    """The composed upper body (user + frame) with the trunk at ``trunk_lean`` [rad] (forward > 0):
    ``compose(params)`` when upright, else the trunk model's body held at that lean."""
    psi = check_trunk_lean(trunk_lean)
    return compose(params) if psi == 0.0 else compose_trunk(params).rigid_at(psi)


def stability_of(body: WheelieBody, wheel_mass: float, offset: float = 0.0,
                 trunk_lean: float = 0.0) -> StaticStability:
    """Tipping angles of an upper body ``body`` on its rear wheels of total mass ``wheel_mass`` [kg]
    (at the axle, ``body.R`` [m] above the ground).

    ``offset`` [m] and ``trunk_lean`` [rad] are only recorded in the result. Returns StaticStability."""
    mass = body.Mc + wheel_mass
    # The upper body's centre of mass is dx_cg forward of the axle, which is above the rear contact.
    com_x = body.Mc * body.dx_cg / mass
    com_y = (body.Mc * body.h_cg + wheel_mass * body.R) / mass
    rear = math.atan2(com_x, com_y)
    forward = math.atan2(body.wheelbase - com_x, com_y)
    return StaticStability(rear_tip_deg=math.degrees(rear), forward_tip_deg=math.degrees(forward),
                           rear_tip_rad=rear, forward_tip_rad=forward, com_x=com_x, com_y=com_y,
                           mass=mass, wheelbase=body.wheelbase, offset=float(offset),
                           trunk_lean=float(trunk_lean))


def static_stability(params: WheelieParams, trunk_lean: float = 0.0) -> StaticStability:
    """Rearward and forward tipping angles of the occupied chair ``params`` with the user's trunk
    (head, arms, trunk, about the hip) at ``trunk_lean`` [rad], forward > 0, |ψ| ≤ 1.2 rad.

    The rear wheels count as the physical two, 2·chair.wheel_mass [kg]. Returns StaticStability;
    ParameterError for a trunk lean that is not finite or out of range."""
    psi = check_trunk_lean(trunk_lean)
    return stability_of(upper_body(params, psi), 2.0 * params.chair.wheel_mass,
                        params.user.offset, psi)


def stability_along_offsets(params: WheelieParams, offsets, trunk_lean: float = 0.0) -> pd.DataFrame:
    """``static_stability`` of ``params`` at each shoulder–rear axle offset of
    ``offsets`` [m] (user.offset, shoulder forward > 0), trunk at ``trunk_lean`` [rad].
    Returns one row per offset, columns STABILITY_COLUMNS."""
    psi = check_trunk_lean(trunk_lean)
    rows = [static_stability(params.replace(**{"user.offset": float(d)}), psi).to_dict()
            for d in np.asarray(offsets, dtype=float).ravel()]
    return pd.DataFrame(rows, columns=list(STABILITY_COLUMNS))
