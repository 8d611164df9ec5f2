"""Named parameter sets, each value with its source in seed 000 (or "calibrated: how")."""

from __future__ import annotations

from typing import TYPE_CHECKING

from wheeliekit.errors import UnknownNameError
from wheeliekit.params.wheelie import Chair, Reading, User, WheelieParams

if TYPE_CHECKING:
    import pandas as pd

# The one calibrated value: the factor on the composed upper-body inertia that brings the
# nominal minimum-effort lift-off to the paper's J = 964.3 N²·s (Hermite–Simpson, 100 intervals).
# Regenerate with `wheeliekit calibrate` (wheeliekit.ocp.calibration.calibrate_jc_scale).
CALIBRATED_JC_SCALE = 1.2706

SOURCES = {
    "user.stature": "paper Table 1 / §2.2: nominal stature 1.75 m",
    "user.mass": "paper Table 1 / §2.2: nominal user mass 75 kg",
    "user.bmi": "§3.3.6 and appendix 6.1: BMI 25 when the mass is not given",
    "user.offset": "paper §2.2: shoulder vertically aligned with the rear axle",
    "chair.name": "paper §2.2: Agile 2009 (Ortopedia Jaguaripe)",
    "chair.frame_mass": "§3.3.3 and Table 1: 12.7 kg (paper §2.2: 12.71 kg)",
    "chair.frame_com_x": "appendix 6.1 code: CMcx = 0.193 m from the hip",
    "chair.frame_com_y": "appendix 6.1 code: CMcy = -0.173 m from the hip",
    "chair.frame_inertia": "§3.3.5 and paper §2.2: 1.67 kg·m² about the frame's centre of mass",
    "chair.wheel_mass": "§3.3.3 and Table 1: 2.54 kg per wheel (paper §2.2: 2.546 kg)",
    "chair.wheel_inertia": "§3.3.4 (0.1373–0.1480) and paper §2.2: 0.140 kg·m²",
    "chair.wheel_radius": "Table 1: 0.305 m (24 in wheel, appendix 6.3)",
    "chair.hip_height": "appendix 6.2 code: CGy + 0.5356 is the height above the ground",
    "chair.caster_radius": "appendix 6.3: 8 in caster",
    "chair.caster_inertia": "not measured; neglected as in paper Table 1",
    "chair.wheelbase": "appendix 6.3 drawing code: 0.650 m",
    "chair.rolling_resistance": "paper §2.2: rolling resistance neglected (F_R = 0)",
    "chair.drag_coefficient": "§3.1.5 (Hofstad 1994): C_D = 1.40 with user",
    "chair.frontal_area": "not given by the seed; drag off as in the paper",
    "chair.air_density": "§3.1.5: D = 1.23 kg/m³",
    "reading.wheel_mass_count": "Table 1 reading: tau_nf = 45.1 N·m needs M = 75 + 12.7 + 2·2.54",
    "reading.wheel_inertia_count": "Table 1 reading: JR = 0.14 kg·m² as printed (one wheel)",
    "reading.jc_scale": "see the preset",
    "g": "standard gravity (the seed's w.g)",
    "slope": "level ground, as every experiment and simulation of both seeds",
    "name": "preset name",
}

_JC_SOURCES = {
    "agile2009-nominal": (f"calibrated: {CALIBRATED_JC_SCALE} so that the nominal J = 964.3 N²·s "
                          "(paper §5.2); `wheeliekit calibrate`"),
    "agile2009-literal": "1: the Winter posture inertia as composed, no calibration",
}


def _preset(name: str, jc_scale: float) -> WheelieParams:
    return WheelieParams(name=name, user=User(stature=1.75, mass=75.0, offset=0.0),
                         chair=Chair(), reading=Reading(jc_scale=jc_scale))


_PRESETS = {
    "agile2009-nominal": lambda: _preset("agile2009-nominal", CALIBRATED_JC_SCALE),
    "agile2009-literal": lambda: _preset("agile2009-literal", 1.0),
}
DEFAULT_PRESET = "agile2009-nominal"


def preset_names() -> list[str]:
    """The names of the shipped wheelie parameter sets."""
    return list(_PRESETS)


def preset(name: str = DEFAULT_PRESET) -> WheelieParams:
    """The parameter set called ``name`` (``agile2009-nominal`` is the paper's nominal
    condition; preset_names lists them)."""
    if name not in _PRESETS:
        raise UnknownNameError("preset", name, list(_PRESETS))
    return _PRESETS[name]()


def describe_preset(name: str = DEFAULT_PRESET) -> pd.DataFrame:
    """Every value of the preset called ``name`` with unit, meaning and source."""
    table = preset(name).describe()
    sources = dict(SOURCES, **{"reading.jc_scale": _JC_SOURCES[name]})
    table["source"] = table["name"].map(sources).fillna("")
    return table
