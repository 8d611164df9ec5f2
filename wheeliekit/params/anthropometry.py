"""Seated-user anthropometry: Winter's segment table in the posture of seed 000, appendix 6.1.

Segment lengths are fractions of stature (Winter 2009, Fig. 4.1; seed 000 Fig. 24), masses fractions
of body mass, centres of mass and radii of gyration fractions of segment length (seed 000, Tabela 3).
The posture is the appendix's ``parameters(H, Px, Py, M)``: feet forward, shanks vertical, thighs
horizontal, head-arms-trunk (HAT) vertical, so the shoulder lies straight above the hip.
Coordinates are relative to the hip (greater trochanter), x forward, y up, in metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

# Landmark heights as fractions of stature (Winter's figure, used by appendix 6.1).
ANKLE_HEIGHT = 0.039
KNEE_HEIGHT = 0.285
HIP_HEIGHT = 0.530
SHOULDER_HEIGHT = 0.818
FOOT_LENGTH = 0.152
FOOT_FORWARD_FRACTION = 2.0 / 3.0  # ankle to toe, appendix 6.1: l(1) = (2/3)*0.152*H


@dataclass(frozen=True)
class WinterSegment:
    """One row of Winter's table (seed 000 Tabela 3) as the appendix uses it."""

    name: str
    """Segment name: "foot", "leg", "thigh" or "hat"."""
    count: int
    """2 for the paired limb segments, 1 for HAT [-]."""
    mass_fraction: float
    """Mass of one segment as a fraction of body mass [-]."""
    com_from_proximal: float
    """Centre of mass from the proximal end as a fraction of segment length [-]."""
    radius_of_gyration: float
    """About the segment's own centre of mass, as a fraction of segment length [-]."""


SEGMENTS = (
    WinterSegment("foot", 2, 0.0145, 0.50, 0.475),
    WinterSegment("leg", 2, 0.0465, 0.433, 0.302),
    WinterSegment("thigh", 2, 0.100, 0.433, 0.323),
    WinterSegment("hat", 1, 0.678, 0.626, 0.496),
)


@dataclass(frozen=True)
class SeatedUser:
    """Mass properties of a seated user, hip-relative (m, kg, kg·m²)."""

    stature: float
    """Standing height H [m]."""
    mass: float
    """Body mass, the sum of the segments' [kg]."""
    table: dict = field(repr=False)
    """SEGMENT_COLUMNS as arrays, one entry per segment."""
    com: tuple[float, float]
    """The user's centre of mass (x forward, y up) from the hip [m]."""
    inertia: float
    """About the user's centre of mass, sagittal plane [kg·m²]."""
    shoulder: tuple[float, float]
    """The shoulder (x forward, y up) from the hip, straight above it [m]."""

    @property
    def segments(self) -> pd.DataFrame:
        """One row per segment (count: how many sides); columns in SEGMENT_COLUMNS."""
        import pandas as pd

        return pd.DataFrame(self.table, columns=list(SEGMENT_COLUMNS))

    def to_frame(self) -> pd.DataFrame:
        """A copy of the per-segment rows (columns in SEGMENT_COLUMNS)."""
        return self.segments.copy()

    def to_dict(self) -> dict:
        """Stature [m], mass [kg], centre of mass com_x, com_y [m] and inertia [kg·m²], with the segment
        rows (SEGMENT_COLUMNS) as plain dicts."""
        return {"stature": self.stature, "mass": self.mass, "com_x": self.com[0],
                "com_y": self.com[1], "inertia": self.inertia,
                "segments": self.segments.to_dict(orient="records")}


SEGMENT_COLUMNS = {
    "segment": ("-", "segment name (Winter)"),
    "count": ("-", "how many such segments (2 for left and right)"),
    "mass": ("kg", "mass of one segment"),
    "length": ("m", "segment length"),
    "com_x": ("m", "centre of mass, forward of the hip"),
    "com_y": ("m", "centre of mass, above the hip"),
    "inertia_own": ("kg·m²", "moment of inertia of one segment about its own centre of mass"),
}


def _segment_table(stature: float, mass: float) -> dict[str, np.ndarray]:
    """SEGMENT_COLUMNS as arrays, one entry per segment of SEGMENTS (plain NumPy: compose() runs
    once per user of a sweep)."""
    H = stature
    foot = FOOT_FORWARD_FRACTION * FOOT_LENGTH * H
    ankle = ANKLE_HEIGHT * H
    leg = (KNEE_HEIGHT - ANKLE_HEIGHT) * H
    thigh = (HIP_HEIGHT - KNEE_HEIGHT) * H
    hat = (SHOULDER_HEIGHT - HIP_HEIGHT) * H
    # Proximal and distal ends of each segment in the posture, hip at the origin.
    ends = {
        "foot": ((thigh, -(ankle + leg)), (thigh + foot, -(ankle + leg))),  # ankle to toe
        "leg": ((thigh, 0.0), (thigh, -leg)),  # knee to ankle
        "thigh": ((0.0, 0.0), (thigh, 0.0)),  # hip to knee
        "hat": ((0.0, 0.0), (0.0, hat)),  # hip to shoulder
    }
    (px, py), (dx, dy) = (np.array([ends[seg.name][k] for seg in SEGMENTS]).T for k in (0, 1))
    length = np.hypot(dx - px, dy - py)
    c = np.array([seg.com_from_proximal for seg in SEGMENTS])
    m = np.array([seg.mass_fraction for seg in SEGMENTS]) * mass
    k = np.array([seg.radius_of_gyration for seg in SEGMENTS])
    return {"segment": np.array([seg.name for seg in SEGMENTS]),
            "count": np.array([seg.count for seg in SEGMENTS]), "mass": m, "length": length,
            "com_x": px + c * (dx - px), "com_y": py + c * (dy - py), "inertia_own": m * (k * length) ** 2}


def seated_user(stature: float, mass: float) -> SeatedUser:
    """Segment masses, centres of mass and inertias of a seated user of ``stature`` [m]
    and body ``mass`` [kg] (seed 000 eqs 60–61, app. 6.1)."""
    t = _segment_table(stature, mass)
    weights = t["count"] * t["mass"]
    total = float(weights.sum())
    cx = float((weights * t["com_x"]).sum() / total)
    cy = float((weights * t["com_y"]).sum() / total)
    inertia = float((t["count"] * (t["inertia_own"] + t["mass"] * (
        (t["com_x"] - cx) ** 2 + (t["com_y"] - cy) ** 2))).sum())
    hat = (SHOULDER_HEIGHT - HIP_HEIGHT) * stature
    return SeatedUser(stature, total, t, (cx, cy), inertia, (0.0, hat))
