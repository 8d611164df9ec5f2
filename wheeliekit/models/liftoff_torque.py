"""Lift-off torque and acceleration (seed 000 eqs 42, 62) for one user or over a user grid (Fig. 35)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from wheeliekit.models import WheelieBody, compose
from wheeliekit.models.wheelie import liftoff
from wheeliekit.params.wheelie import WheelieParams
from wheeliekit.reference import SEED000_TABLE1, SEED000_TORQUE_PER_5CM

if TYPE_CHECKING:  # pandas is imported where a frame is made: τ_nf alone (liftoff --json) needs none
    import pandas as pd

MAP_COLUMNS = {
    "stature": ("m", "user stature"),
    "offset": ("m", "horizontal shoulder–rear axle distance, shoulder forward > 0"),
    "mass": ("kg", "user mass (BMI·stature²)"),
    "tau_liftoff": ("N·m", "rear wheel torque that lifts the front wheels (eq 62)"),
    "accel_liftoff": ("m/s²", "forward acceleration at lift-off (eq 42)"),
    "dx_cg": ("m", "upper-body centre of mass forward of the axle"),
    "h_cg": ("m", "upper-body centre of mass above the ground"),
}


@dataclass(frozen=True)
class LiftoffTorque:
    """Lift-off condition of one user in one chair (SI)."""

    tau_liftoff: float
    """Rear wheel torque τ_nf that lifts the front wheels (eq 62) [N·m]."""
    accel_liftoff: float
    """Forward acceleration x_nf at lift-off (eq 42) [m/s²]."""
    dx_cg: float
    """Upper body's centre of mass forward of the axle (Table 1 dx_cg) [m]."""
    h_cg: float
    """Upper body's centre of mass above the ground (Table 1 h_cg) [m]."""
    M_total: float
    """Mass accelerated before lift-off, Mc + Mr (eqs 19, 62) [kg]."""
    M_user_frame: float
    """Upper body's mass Mc, user + frame [kg]."""
    h_cg_hip_level: float
    """The appendix 6.1 height q(2) + R evaluated with the axle at hip level [m]."""

    def to_dict(self) -> dict:
        """Every field (SI units, as in the fields' docstrings)."""
        return dict(self.__dict__)

    def to_frame(self) -> pd.DataFrame:
        """One row, one column per field (SI units, as in the fields' docstrings)."""
        import pandas as pd

        return pd.DataFrame([self.to_dict()])

    def beside_table1(self) -> pd.DataFrame:
        """Ours beside paper Table 1, with the relative difference."""
        import pandas as pd

        rows = []
        for key, (published, unit, where) in SEED000_TABLE1.items():
            ours = getattr(self, key)
            if key == "h_cg":  # printed value matches the hip-level evaluation (docs/explanations/readings.md)
                rows.append({"quantity": "h_cg (axle at hip level)", "unit": unit,
                             "published": published, "ours": self.h_cg_hip_level,
                             "rel_diff": self.h_cg_hip_level / published - 1.0, "where": where})
            rows.append({"quantity": key, "unit": unit, "published": published, "ours": ours,
                         "rel_diff": ours / published - 1.0, "where": where})
        return pd.DataFrame(rows)


def liftoff_torque_of(body: WheelieBody) -> LiftoffTorque:
    """τ_nf [N·m] and x_nf [m/s²] (eqs 62, 42) of a composed body, with the quantities of Table 1 they come
    from."""
    accel, tau = liftoff()(body.to_vector(), body.dx_cg, body.h_cg)
    return LiftoffTorque(float(tau), float(accel), body.dx_cg, body.h_cg, body.M_total, body.Mc,
                         body.h_cg - body.hip_above_axle)


def liftoff_torque(params: WheelieParams) -> LiftoffTorque:
    """The lift-off torque τ_nf [N·m] (eq 62) and acceleration x_nf [m/s²] (eq 42) of the user and
    chair ``params``: what the motors must exceed to unload the casters. Returns a LiftoffTorque."""
    return liftoff_torque_of(compose(params))


@dataclass(frozen=True)
class TorqueMap:
    """τ_nf over stature × offset at a fixed BMI (Fig. 35), long format."""

    frame: pd.DataFrame = field(repr=False)
    """One row per stature × offset (MAP_COLUMNS; tau_liftoff [N·m])."""
    bmi: float
    """The users' body-mass index [kg/m²]."""

    def to_frame(self) -> pd.DataFrame:
        """A copy of the stature × offset rows (columns in MAP_COLUMNS)."""
        return self.frame.copy()

    def grid(self) -> pd.DataFrame:
        """τ_nf pivoted: rows stature, columns offset."""
        return self.frame.pivot(index="stature", columns="offset", values="tau_liftoff")

    def torque_per_offset(self, step: float = 0.05) -> float:
        """Mean rise of τ_nf for `step` m more offset (N·m), by a least-squares slope per stature."""
        slopes = [np.polyfit(g["offset"], g["tau_liftoff"], 1)[0]
                  for _, g in self.frame.groupby("stature")]
        return float(np.mean(slopes) * step)

    def sensitivity_beside_seed(self) -> dict:
        """Our rise of τ_nf per +5 cm offset [N·m] beside the paper's: quantity, unit, published,
        ours, rel_diff and where."""
        published, unit, where = SEED000_TORQUE_PER_5CM
        ours = self.torque_per_offset(0.05)
        return {"quantity": "tau_liftoff per +5 cm offset", "unit": unit, "published": published,
                "ours": ours, "rel_diff": ours / published - 1.0, "where": where}

    def to_dict(self) -> dict:
        """The BMI [kg/m²], the rise of τ_nf per +5 cm offset [N·m] and every stature × offset row
        (MAP_COLUMNS) as plain dicts."""
        return {"bmi": self.bmi, "torque_per_5cm": self.torque_per_offset(0.05),
                "rows": self.frame.to_dict(orient="records")}


def liftoff_torque_map(base: WheelieParams, statures=None, offsets=None,
                       bmi: float = 25.0) -> TorqueMap:
    """τ_nf [N·m] (eq 62) on a grid of ``statures`` H [m] × ``offsets`` [m]
    (user.offset), default 1.60–1.90 m × −0.05…+0.15 m, 31 × 21 points, mass = BMI·H²
    with ``bmi`` [kg/m²], the rest of the parameter set from ``base``. Returns a
    TorqueMap."""
    statures = np.linspace(1.60, 1.90, 31) if statures is None else np.asarray(statures, float)
    import pandas as pd

    offsets = np.linspace(-0.05, 0.15, 21) if offsets is None else np.asarray(offsets, float)
    rows = []
    for H in statures:
        for d in offsets:
            params = base.replace(**{"user.stature": float(H), "user.mass": None,
                                     "user.bmi": bmi, "user.offset": float(d)})
            lt = liftoff_torque(params)
            rows.append({"stature": float(H), "offset": float(d), "mass": bmi * H ** 2,
                         "tau_liftoff": lt.tau_liftoff, "accel_liftoff": lt.accel_liftoff,
                         "dx_cg": lt.dx_cg, "h_cg": lt.h_cg})
    return TorqueMap(pd.DataFrame(rows, columns=list(MAP_COLUMNS)), bmi)
