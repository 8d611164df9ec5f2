"""The measurement file of ``wheeliekit measure``: raw readings of a chair, validated (pydantic).

Masses from load-cell readings with and without the rear wheels; the frame's centre of mass from two
or more plumb lines (each by two points, in any unit with a scale); inertias from oscillation
periods of a compound pendulum at finite amplitude (seed 000 §3.1.7, §3.3, eqs 51–56).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

INERTIA_TARGETS = ("chair.wheel_inertia", "chair.frame_inertia", "chair.caster_inertia")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)  # NaN, inf: refused


Reading = Annotated[float, Field(gt=0.0, le=1000.0)]  # a load-cell reading [kg]
Period = Annotated[float, Field(gt=0.0, le=600.0)]  # an oscillation period [s]


class Masses(_Strict):
    """Load-cell readings [kg] of the chair with both rear wheels and without them; the display step
    ``resolution`` [kg] adds step/√12 to each mean's standard uncertainty."""

    with_wheels: list[Reading] = Field(min_length=1, description="readings of the chair with both rear wheels [kg]")
    without_wheels: list[Reading] = Field(min_length=1, description="readings without the rear wheels [kg]")
    resolution: float = Field(0.01, ge=0.0, le=5.0, description="load cell's display step [kg]")
    wheels: int = Field(2, ge=1, le=4, description="rear wheels removed between the two readings",
                        json_schema_extra={"unit": "-"})

    @model_validator(mode="after")
    def _heavier_with_wheels(self):
        if min(self.with_wheels + self.without_wheels) <= 0:
            raise ValueError("masses: every reading must be > 0 kg")
        if sum(self.with_wheels) / len(self.with_wheels) <= sum(self.without_wheels) / len(self.without_wheels):
            raise ValueError("masses: the chair with its wheels must read more than without them")
        return self


class CentreOfMass(_Strict):
    """Plumb lines of the frame (without rear wheels) hung from several points, drawn on one side
    view of the chair: each line by two points [unit]; ``scale`` [m per unit]; ``hip`` the hip (seat)
    reference point in the same unit; ``y_down``: image rows grow downward (pixels)."""

    unit: str = Field("px", description="unit of the points (e.g. px of a photograph, mm)")
    scale: float = Field(gt=0.0, description="metres per unit of the points [m per unit]")
    scale_sigma: float = Field(0.0, ge=0.0, description="standard uncertainty of the scale [m per unit]")
    hip: tuple[float, float] = Field(description="the hip reference point (x forward, y) [unit]")
    y_down: bool = Field(True, description="true when y grows downward (image rows)")
    point_sigma: float = Field(1.0, ge=0.0, description="standard uncertainty of each marked point [unit]")
    lines: list[tuple[tuple[float, float], tuple[float, float]]] = Field(
        min_length=2, description="plumb lines, each [[x1, y1], [x2, y2]] [unit]")

    @model_validator(mode="after")
    def _lines_are_lines(self):
        for i, (a, b) in enumerate(self.lines):
            if a == b:
                raise ValueError(f"centre_of_mass.lines[{i}]: its two points are the same point")
        return self


class Trial(_Strict):
    """One oscillation: the added mass [kg] at its distance from the pivot [m], the amplitude of the
    periods [°] and the measured periods [s]."""

    added_mass: float = Field(0.0, ge=0.0, le=100.0, description="mass fixed to the body [kg]")
    added_distance: float = Field(0.0, ge=0.0, le=3.0, description="its centre from the pivot [m]")
    amplitude_deg: float = Field(gt=0.0, lt=180.0, description="swing amplitude of the periods [°]")
    periods: list[Period] = Field(min_length=1, description="measured periods [s]")

    @model_validator(mode="after")
    def _positive_periods(self):
        if min(self.periods) <= 0:
            raise ValueError("inertia trial: every period must be > 0 s")
        return self


class InertiaExperiment(_Strict):
    """A body swung about a pivot as a compound pendulum: its own mass [kg] and centre-of-mass
    distance from the pivot [m] (0 for a balanced wheel), their uncertainties, and the trials."""

    parameter: Literal[INERTIA_TARGETS] = Field(description="the parameter the fit gives")
    body_mass: float = Field(0.0, ge=0.0, le=200.0, description="the body's own mass [kg]")
    body_distance: float = Field(0.0, ge=0.0, le=3.0, description="pivot to the body's centre of mass [m]")
    body_mass_sigma: float = Field(0.0, ge=0.0, description="standard uncertainty of body_mass [kg]")
    body_distance_sigma: float = Field(0.0, ge=0.0, description="standard uncertainty of body_distance [m]")
    added_mass_sigma: float = Field(0.0, ge=0.0, description="standard uncertainty of each added mass [kg]")
    added_distance_sigma: float = Field(0.0, ge=0.0, description="of each added distance [m]")
    period_sigma: float | None = Field(None, gt=0.0, description="of one period [s]; default: the spread of "
                                       "each trial's periods")
    about: Literal["centre", "pivot"] = Field("centre", description="the inertia reported: about the body's "
                                              "centre of mass (chair.frame_inertia) or about the pivot")
    trials: list[Trial] = Field(min_length=1, description="oscillation trials")

    @model_validator(mode="after")
    def _restoring(self):
        for i, t in enumerate(self.trials):
            if self.body_mass * self.body_distance + t.added_mass * t.added_distance <= 0:
                raise ValueError(f"inertia {self.parameter} trial {i}: nothing restores the swing (body_mass·"
                                 "body_distance + added_mass·added_distance must be > 0)")
        return self


class Measurements(_Strict):
    """A measurement file: the base ``preset``, gravity ``g`` and any of the ``masses``, the
    ``centre_of_mass`` and the ``inertia`` experiments."""

    preset: str = Field("agile2009-nominal", description="the parameter set the measured values replace")
    g: float = Field(9.81, ge=9.7, le=9.9, description="gravitational acceleration [m/s²]")
    masses: Masses | None = Field(None, description="the chair weighed with and without its rear wheels")
    centre_of_mass: CentreOfMass | None = Field(None, description="the frame's plumb lines")
    inertia: list[InertiaExperiment] = Field(default_factory=list, description="the pendulum experiments, one "
                                             "per inertia measured")

    @model_validator(mode="after")
    def _something(self):
        if self.masses is None and self.centre_of_mass is None and not self.inertia:
            raise ValueError("nothing measured: give [masses], [centre_of_mass] or [[inertia]]")
        return self
