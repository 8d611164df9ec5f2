"""Validated parameter sets of the wheelie study (seed 000): user, chair and seed reading.

Every field carries its SI unit and its allowed range; presets add each value's source.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from wheeliekit.errors import ParameterError
from wheeliekit.params.validation import validated

if TYPE_CHECKING:
    import pandas as pd


def _f(default, unit: str, meaning: str, ge=None, le=None, gt=None, lt=None):
    return Field(default, description=meaning, ge=ge, le=le, gt=gt, lt=lt,
                 json_schema_extra={"unit": unit})


class _Params(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)

    def describe(self, prefix: str = "") -> pd.DataFrame:
        """One row per scalar field: name, value, unit, meaning."""
        import pandas as pd

        return pd.DataFrame(self._rows(prefix), columns=["name", "value", "unit", "meaning"])

    def _rows(self, prefix: str) -> list[dict]:
        """describe's rows as dicts, nested fields flattened under their dotted names."""
        rows = []
        for name, info in type(self).model_fields.items():
            value = getattr(self, name)
            if isinstance(value, _Params):
                rows += value._rows(f"{prefix}{name}.")
                continue
            extra = info.json_schema_extra or {}
            rows.append({"name": prefix + name, "value": value, "unit": extra.get("unit", "-"),
                         "meaning": info.description or ""})
        return rows


class User(_Params):
    """The seated user (seed 000 §3.3.2, appendix 6.1)."""

    stature: float = _f(1.75, "m", "standing height", ge=1.40, le=2.10)
    mass: float | None = _f(None, "kg", "body mass; default from BMI", ge=30.0, le=200.0)
    bmi: float = _f(25.0, "kg/m²", "body-mass index used when mass is not given", ge=15.0, le=45.0)
    offset: float = _f(0.0, "m", "horizontal shoulder–rear axle distance, shoulder forward > 0",
                       ge=-0.30, le=0.30)

    @property
    def body_mass(self) -> float:
        """Body mass in kg: the given mass, else BMI·stature² (appendix 6.1, ``M = 25*H^2``)."""
        return self.mass if self.mass is not None else self.bmi * self.stature ** 2


class Chair(_Params):
    """The wheelchair, by default the measured Agile 2009 (seed 000 §3.3, paper §2.2)."""

    name: str = Field("agile2009", description="chair name")
    frame_mass: float = _f(12.7, "kg", "chair without rear wheels", gt=0.0, le=100.0)
    frame_com_x: float = _f(0.193, "m", "frame centre of mass forward of the hip", ge=-1.0, le=1.0)
    frame_com_y: float = _f(-0.173, "m", "frame centre of mass above the hip", ge=-1.0, le=1.0)
    frame_inertia: float = _f(1.67, "kg·m²", "frame inertia about its centre of mass", gt=0.0, le=50.0)
    wheel_mass: float = _f(2.54, "kg", "mass of one rear wheel", gt=0.0, le=20.0)
    wheel_inertia: float = _f(0.140, "kg·m²", "inertia of one rear wheel about its axle", gt=0.0, le=5.0)
    wheel_radius: float = _f(0.305, "m", "rear wheel radius", ge=0.15, le=0.50)
    hip_height: float = _f(0.5356, "m", "hip (seat) height above the ground", ge=0.2, le=1.2)
    caster_radius: float = _f(0.1016, "m", "front caster radius", gt=0.0, le=0.3)
    caster_inertia: float = _f(0.0, "kg·m²", "inertia of one front caster (eq 19, J_r)", ge=0.0, le=1.0)
    wheelbase: float = _f(0.650, "m", "rear axle to caster axle, horizontal", gt=0.1, le=2.0)
    rolling_resistance: float = _f(0.0, "-", "rolling coefficient f_w = d/R (eq 43)", ge=0.0, le=0.2)
    drag_coefficient: float = _f(1.40, "-", "C_D of chair with user (eq 44)", ge=0.0, le=3.0)
    frontal_area: float = _f(0.0, "m²", "frontal area A for air drag (eq 44); 0 disables drag",
                             ge=0.0, le=3.0)
    air_density: float = _f(1.23, "kg/m³", "air density D (eq 44)", gt=0.0, le=2.0)

    @model_validator(mode="after")
    def _axle_below_hip(self):
        if self.hip_height < self.wheel_radius:
            raise ValueError(f"chair.hip_height = {self.hip_height} must be at least "
                             f"chair.wheel_radius = {self.wheel_radius} (the axle is not above the hip)")
        return self


class Reading(_Params):
    """How the seed's ambiguous quantities are read (see docs/explanations/readings.md)."""

    wheel_mass_count: Literal[1, 2] = Field(
        2, description="rear wheels whose mass enters Mr and the lift-off mass M (1 or 2)")
    wheel_inertia_count: Literal[1, 2] = Field(
        1, description="rear wheels whose inertia enters JR (1 or 2)")
    jc_scale: float = _f(1.0, "-", "factor on the composed upper-body inertia Jc", gt=0.2, le=5.0)


class WheelieParams(_Params):
    """Everything the wheelie models need: user, chair, seed reading, gravity and the ground's slope."""

    name: str = Field("custom", description="parameter set name")
    user: User = Field(default_factory=User, description="the seated user")
    chair: Chair = Field(default_factory=Chair, description="the wheelchair")
    reading: Reading = Field(default_factory=Reading, description="how the seed's ambiguous quantities are read")
    g: float = _f(9.81, "m/s²", "gravitational acceleration", ge=9.7, le=9.9)
    slope: float = _f(0.0, "rad", "ground inclination α, + up the direction of travel (1:12 ramp: 0.0831)",
                      gt=-0.6, lt=0.6)

    def get(self, dotted: str):
        """The value of a dotted field, e.g. ``get('user.mass')``."""
        node = self
        for key in dotted.split("."):
            node = getattr(node, key)
        return node

    def replace(self, **changes) -> "WheelieParams":
        """A copy with dotted fields changed, validated, e.g. ``replace(**{'user.mass': 90})``."""
        data = self.model_dump()
        for dotted, value in changes.items():
            node, owner = data, type(self).__name__
            *parents, leaf = dotted.split(".")
            for key in parents:
                if not isinstance(node.get(key), dict):
                    raise ParameterError(dotted, value, f"a key of {owner}: {', '.join(node)}",
                                         message=f"{dotted} is not a parameter; {owner} has: {', '.join(node)}")
                node, owner = node[key], key if owner == type(self).__name__ else f"{owner}.{key}"
            node[leaf] = value
        return validated(WheelieParams, data)
