"""Parameters of the self-balancing wheelchair (seed 001 Table 4.1), with the inertias it omits.

The thesis prints masses, lengths and motor constants (Table 4.1) but none of its 24 moments of
inertia (§4.8). Ours are estimated from the prototype's geometry (§3.1, Fig. 3.2) and, for the
user, from the seated-user model of seed 000 (Winter, appendix 6.1); see INERTIA_SOURCES.
"""

from __future__ import annotations

import pandas as pd
from pydantic import Field

from wheeliekit.params.anthropometry import seated_user
from wheeliekit.params.wheelie import _f, _Params

INERTIA_NAMES = [f"I{axis}{k}" for k in range(1, 5) for axis in ("x", "y", "z", "xy", "xz", "yz")]


class BalanceParams(_Params):
    """Table 4.1 (SI) plus inertias, resistances and the motor model's optional terms."""

    name: str = Field("prototype-2019", description="parameter set name")
    m1: float = _f(2.0, "kg", "right wheel", gt=0.0, le=20.0)
    m2: float = _f(2.0, "kg", "left wheel", gt=0.0, le=20.0)
    m3: float = _f(45.0, "kg", "prototype (chassis)", gt=0.0, le=200.0)
    m4: float = _f(80.0, "kg", "user", ge=20.0, le=250.0)
    l3: float = _f(0.2, "m", "axle to prototype centre of mass", gt=0.0, le=1.0)
    l4: float = _f(0.35, "m", "prototype to user centre of mass", gt=0.0, le=1.0)
    g: float = _f(9.8, "m/s²", "gravity (Table 4.1)", ge=9.7, le=9.9)
    r: float = _f(0.32, "m", "wheel radius", gt=0.1, le=0.6)
    d: float = _f(0.3, "m", "half track: wheel to axle centre", gt=0.1, le=1.0)
    gear: float = _f(14.54, "-", "transmission ratio 1:gear (motor turns per wheel turn)", gt=1.0, le=100.0)
    ke: float = _f(0.35, "V·s/rad", "back-emf constant", gt=0.0, le=5.0)
    km: float = _f(0.35, "N·m/A", "torque constant", gt=0.0, le=5.0)
    R: float = _f(4.1, "Ω", "armature resistance", gt=0.0, le=100.0)
    L: float = _f(0.0019, "H", "armature inductance", gt=0.0, le=1.0)
    f_R: float = _f(0.01, "-", "rolling-resistance coefficient (eq 4.41)", ge=0.0, le=0.2)
    B_m: float = _f(0.0, "N·m·s/rad", "motor viscous friction (eq 4.40), not given", ge=0.0, le=1.0)
    B_c: float = _f(0.0, "N·m·s/rad", "component friction (eq 4.40), not given", ge=0.0, le=10.0)
    # Inertias about each body's centre of mass, body axes x forward, y left, z up (kg·m²).
    Ix1: float = _f(0.082, "kg·m²", "wheel 1 about x", ge=0.0, le=5.0)
    Iy1: float = _f(0.164, "kg·m²", "wheel 1 about its axle", ge=0.0, le=5.0)
    Iz1: float = _f(0.082, "kg·m²", "wheel 1 about z", ge=0.0, le=5.0)
    Ixy1: float = _f(0.0, "kg·m²", "wheel 1 product xy", ge=-5.0, le=5.0)
    Ixz1: float = _f(0.0, "kg·m²", "wheel 1 product xz", ge=-5.0, le=5.0)
    Iyz1: float = _f(0.0, "kg·m²", "wheel 1 product yz", ge=-5.0, le=5.0)
    Ix2: float = _f(0.082, "kg·m²", "wheel 2 about x", ge=0.0, le=5.0)
    Iy2: float = _f(0.164, "kg·m²", "wheel 2 about its axle", ge=0.0, le=5.0)
    Iz2: float = _f(0.082, "kg·m²", "wheel 2 about z", ge=0.0, le=5.0)
    Ixy2: float = _f(0.0, "kg·m²", "wheel 2 product xy", ge=-5.0, le=5.0)
    Ixz2: float = _f(0.0, "kg·m²", "wheel 2 product xz", ge=-5.0, le=5.0)
    Iyz2: float = _f(0.0, "kg·m²", "wheel 2 product yz", ge=-5.0, le=5.0)
    Ix3: float = _f(3.40, "kg·m²", "prototype about x (roll)", ge=0.0, le=50.0)
    Iy3: float = _f(3.19, "kg·m²", "prototype about y (pitch)", ge=0.0, le=50.0)
    Iz3: float = _f(3.89, "kg·m²", "prototype about z (yaw)", ge=0.0, le=50.0)
    Ixy3: float = _f(0.0, "kg·m²", "prototype product xy", ge=-50.0, le=50.0)
    Ixz3: float = _f(0.0, "kg·m²", "prototype product xz", ge=-50.0, le=50.0)
    Iyz3: float = _f(0.0, "kg·m²", "prototype product yz", ge=-50.0, le=50.0)
    Ix4: float = _f(9.28, "kg·m²", "user about x (roll)", ge=0.0, le=50.0)
    Iy4: float = _f(9.28, "kg·m²", "user about y (pitch)", ge=0.0, le=50.0)
    Iz4: float = _f(4.64, "kg·m²", "user about z (yaw)", ge=0.0, le=50.0)
    Ixy4: float = _f(0.0, "kg·m²", "user product xy", ge=-50.0, le=50.0)
    Ixz4: float = _f(0.0, "kg·m²", "user product xz", ge=-50.0, le=50.0)
    Iyz4: float = _f(0.0, "kg·m²", "user product yz", ge=-50.0, le=50.0)

    @property
    def total_mass(self) -> float:
        """Both wheels, the chassis and the user, m1 + m2 + m3 + m4 [kg]."""
        return self.m1 + self.m2 + self.m3 + self.m4


def user_pitch_inertia(mass: float, stature: float = 1.75) -> float:
    """Seated user's inertia [kg·m²] about the sagittal axis through its centre of mass
    (seed 000 model) for a body ``mass`` [kg] and ``stature`` [m]."""
    return seated_user(stature, mass).inertia


INERTIA_SOURCES = {
    "wheel": "26 in bicycle wheel, 2 kg (§3.1): 80 % of the mass on a ring of r = 0.32 m gives "
             "Iy = 0.8·2·0.32² = 0.164; thin-disc rule Ix = Iz = Iy/2",
    "prototype": "uniform box of 45 kg over the mass-carrying part 0.70 × 0.74 × 0.60 m "
                 "(length × width × height: base, motors, batteries, seat frame; §3.1, Fig. 3.2)",
    "user": "80 kg, 1.75 m seated user in seed 000's Winter posture: Iy = 9.28 kg·m² "
            "(user_pitch_inertia); no frontal data, so Ix = Iy and Iz = Iy/2",
    "products": "all zero: the bodies are taken symmetric about their planes (§4.9 notes the "
                "model is symmetric)",
}


def prototype_preset() -> BalanceParams:
    """Table 4.1 with the documented inertia estimates (the thesis's nominal user: 80 kg)."""
    return BalanceParams()


def describe_balance(params: BalanceParams | None = None) -> pd.DataFrame:
    """One row per parameter of seed 001's chair ``params`` (default the prototype's):
    name, value, unit, meaning."""
    return (params or prototype_preset()).describe()
