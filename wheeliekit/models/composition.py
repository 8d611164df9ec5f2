"""Composition of user + chair into the phase-2 upper body (seed 000 eqs 60–61, appendix 6.1).

The upper body is the user plus the chair frame without rear wheels (paper §2.1). Its centre of
mass relative to the rear axle gives l and φ0; its inertia about that centre of mass is Jc. Every
position is in the chair's frame — x along the ground, y normal to it — so φ0 and l do not depend
on the ground's slope, which the models take as the separate parameter ``slope``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from wheeliekit.params.anthropometry import seated_user
from wheeliekit.params.wheelie import WheelieParams

# Order of the symbolic models' parameter vector p.
PARAM_NAMES = ("Mc", "Jc", "l", "R", "Mr", "JR", "g", "f_w", "caster_term", "drag_factor",
               "M_total", "slope", "ramp_at", "ramp_change")


def by_name(p) -> dict:
    """The model's parameter vector ``p`` (PARAM_NAMES order; CasADi symbols or numbers, in SI units) as a
    mapping name → entry, for writing the equations by name."""
    return {name: p[i] for i, name in enumerate(PARAM_NAMES)}


@dataclass(frozen=True)
class WheelieBody:
    """Phase-2 coefficients named as in eqs 34/38, plus the phase-1 lift-off geometry (SI)."""

    Mc: float
    """Upper body's mass (user + frame without rear wheels) [kg]."""
    Jc: float
    """Upper body's inertia about its centre of mass (× reading.jc_scale) [kg·m²]."""
    l: float
    """Rear axle to the upper body's centre of mass [m]."""
    R: float
    """Rear wheel radius [m]."""
    Mr: float
    """Rear wheel mass as it enters M11 = JR + (Mr + Mc)·R² [kg]."""
    JR: float
    """Rear wheel inertia as it enters M11 [kg·m²]."""
    g: float
    """Gravitational acceleration [m/s²]."""
    phi0: float
    """Upper-body angle φ0 from the ground's normal with four wheels down [rad]."""
    dx_cg: float
    """Upper body's centre of mass forward of the axle (Table 1 dx_cg) [m]."""
    h_cg: float
    """Upper body's centre of mass above the ground (Table 1 h_cg) [m]."""
    M_total: float
    """Mass accelerated in phase 1 (eqs 19, 62): Mc + Mr [kg]."""
    f_w: float
    """Rolling-resistance coefficient (eq 43) [-]."""
    caster_term: float
    """Σ J_r / r² of the front casters (eq 19) [kg]."""
    drag_factor: float
    """½·D·A·C_D (eq 44) [kg/m]."""
    wheelbase: float
    """Rear axle to caster axle, horizontal [m]."""
    hip_above_axle: float
    """Hip height above the rear axle, chair.hip_height − R [m]."""
    slope: float = 0.0
    """Ground inclination α, + up the direction of travel [rad]."""
    ramp_at: float = 0.0
    """Axle's travel from the start where the slope begins to change [m]."""
    ramp_change: float = 0.0
    """The slope's change there (a ramp: slope + ramp_change after it) [rad]."""

    def to_vector(self) -> list[float]:
        """The symbolic models' parameter vector, in PARAM_NAMES order."""
        return [float(getattr(self, name)) for name in PARAM_NAMES]

    def to_dict(self) -> dict:
        """Every field (SI units, as in the fields' docstrings)."""
        return asdict(self)

    def coefficients(self) -> dict:
        """The phase-2 coefficients actually used, named as in eqs 34/38."""
        return {k: float(getattr(self, k)) for k in ("Mc", "Jc", "l", "R", "Mr", "JR", "g", "phi0", "slope")}


def compose(params: WheelieParams) -> WheelieBody:
    """The phase-2 body (Mc, Jc, l, φ0; eqs 60–61) and lift-off geometry of the user in
    the chair of ``params``."""
    user = seated_user(params.user.stature, params.user.body_mass)
    chair, reading = params.chair, params.reading
    masses = np.array([user.mass, chair.frame_mass])
    coms = np.array([user.com, (chair.frame_com_x, chair.frame_com_y)])
    own = np.array([user.inertia, chair.frame_inertia])
    Mc = float(masses.sum())
    com = masses @ coms / Mc
    Jc = float((own + masses * ((coms - com) ** 2).sum(axis=1)).sum()) * reading.jc_scale
    R = chair.wheel_radius
    # The offset is measured from the shoulder, which this posture puts straight above the hip.
    axle = np.array([user.shoulder[0] - params.user.offset, -(chair.hip_height - R)])
    q = com - axle
    Mr = reading.wheel_mass_count * chair.wheel_mass
    return WheelieBody(
        Mc=Mc, Jc=Jc, l=float(np.hypot(*q)), R=R, Mr=Mr,
        JR=reading.wheel_inertia_count * chair.wheel_inertia, g=params.g,
        phi0=float(np.arctan2(q[0], q[1])), dx_cg=float(q[0]), h_cg=float(q[1] + R),
        M_total=Mc + Mr, f_w=chair.rolling_resistance,
        caster_term=2.0 * chair.caster_inertia / chair.caster_radius ** 2,
        drag_factor=0.5 * chair.air_density * chair.frontal_area * chair.drag_coefficient,
        wheelbase=chair.wheelbase, hip_above_axle=chair.hip_height - R, slope=params.slope,
    )
