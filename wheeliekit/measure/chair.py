"""Raw measurements → the chair's parameters with standard uncertainties, and the params TOML every
command takes (its ``[uncertainty]`` and ``[correlation]`` tables carry the σ)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from wheeliekit.errors import ConfigError
from wheeliekit.measure.fits import (CentreFit, Estimate, InertiaFit, fit_centre_of_mass, fit_inertia, fit_masses,
                                     period)
from wheeliekit.measure.spec import Measurements
from wheeliekit.params.presets import preset
from wheeliekit.params.toml_io import END_LINE, GENERATED_PREFIX
from wheeliekit.params.validation import validated


@dataclass(frozen=True)
class MeasuredChair:
    """The fits of one measurement file: the ``measurements`` themselves, ``estimates`` (dotted
    parameter → Estimate), ``correlations`` ("A, B" → ρ [-]), the ``centre``-of-mass fit and the
    ``inertias`` fits, and the params they make."""

    measurements: Measurements
    estimates: dict[str, Estimate]
    correlations: dict[str, float] = field(default_factory=dict)
    centre: CentreFit | None = None
    inertias: list[InertiaFit] = field(default_factory=list)

    @property
    def params(self):
        """The base preset with the measured values (validated WheelieParams)."""
        base = preset(self.measurements.preset)
        return base.replace(**{name: e.value for name, e in self.estimates.items()})

    def to_toml(self, source: str = "") -> str:
        """The params TOML: the preset, the measured values and their [uncertainty]/[correlation];
        ``source`` (the measurement file) is named in its first comment; it ends with
        params.toml_io.END_LINE, which --params requires of a file written by wheeliekit."""
        lines = [f"{GENERATED_PREFIX}, written by wheeliekit measure{' ' + source if source else ''}:",
                 "# measured values and their standard uncertainties (one standard deviation, in each "
                 "parameter's unit)",
                 f'preset = "{self.measurements.preset}"', "", "[chair]"]
        lines += [f"{name.split('.', 1)[1]} = {e.value!r}  # {e.unit}" for name, e in self.estimates.items()]
        lines += ["", "[uncertainty]"] + [f'"{name}" = {e.sigma!r}' for name, e in self.estimates.items()]
        if self.correlations:
            lines += ["", "[correlation]"] + [f'"{pair}" = {rho!r}' for pair, rho in self.correlations.items()]
        return "\n".join([*lines, "", END_LINE]) + "\n"

    def to_dict(self) -> dict:
        """The estimates {value, sigma, unit}, the correlations and each fit's details."""
        out = {"preset": self.measurements.preset,
               "estimates": {k: e.to_dict() for k, e in self.estimates.items()},
               "correlations": dict(self.correlations)}
        if self.centre is not None:
            out["centre_of_mass"] = {"point": self.centre.point.tolist(), "residuals": self.centre.residuals.tolist(),
                                     "birge_ratio": self.centre.birge, "unit": self.measurements.centre_of_mass.unit}
        out["inertia"] = [{"parameter": f.parameter, "mean_period_s": f.measured.tolist(),
                           "period_sigma_s": f.measured_sigma.tolist(), "model_period_s": f.model.tolist(),
                           "amplitude_deg": f.amplitudes_deg.tolist(), "small_angle_eq56": f.small_angle.tolist()}
                          for f in self.inertias]
        return out


def measure(measurements: Measurements) -> MeasuredChair:
    """Every fit of the ``measurements`` (measure.fits), in one MeasuredChair; a fit that cannot be
    made (parallel plumb lines) raises ConfigError."""
    estimates, correlations, centre, inertias = {}, {}, None, []
    if measurements.masses is not None:
        estimates.update(fit_masses(measurements.masses))
    if measurements.centre_of_mass is not None:
        try:
            centre = fit_centre_of_mass(measurements.centre_of_mass)
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
        estimates["chair.frame_com_x"], estimates["chair.frame_com_y"] = centre.x, centre.y
        if centre.x.sigma > 0 and centre.y.sigma > 0:
            rho = centre.covariance[0, 1] / (centre.x.sigma * centre.y.sigma)
            correlations["chair.frame_com_x, chair.frame_com_y"] = float(max(-1.0, min(1.0, rho)))
    for experiment in measurements.inertia:
        if experiment.parameter == "chair.frame_inertia" and "chair.frame_mass" in estimates:
            _check_swung_mass(experiment, estimates["chair.frame_mass"], measurements.g)
        fit = fit_inertia(experiment, measurements.g)
        inertias.append(fit)
        estimates[experiment.parameter] = fit.inertia
    chair = MeasuredChair(measurements, estimates, correlations, centre, inertias)
    chair.params  # the measured values must make a valid chair
    return chair


MASS_AGREEMENT = 3.0  # standard uncertainties within which the swung frame's mass must match the weighed one


def _check_swung_mass(experiment, weighed: Estimate, g: float) -> None:
    """The frame swung for its inertia is the frame weighed in [masses]: a ``body_mass`` that differs
    from the weighed frame mass by more than MASS_AGREEMENT combined standard uncertainties (at least
    the load cell's 0.01 kg) is a ConfigError that gives the inertia either mass makes."""
    spread = MASS_AGREEMENT * max(math.hypot(experiment.body_mass_sigma, weighed.sigma), 0.01)
    if abs(experiment.body_mass - weighed.value) <= spread:
        return
    given = fit_inertia(experiment, g).inertia.value
    weighed_fit = fit_inertia(experiment.model_copy(update={"body_mass": weighed.value}), g).inertia.value
    raise ConfigError(f"[[inertia]] chair.frame_inertia: body_mass = {experiment.body_mass:g} kg, but [masses] weighs "
                      f"the frame at {weighed.value:.4g} ± {weighed.sigma:.2g} kg; the frame inertia would be "
                      f"{given:.4g} kg·m² with the first and {weighed_fit:.4g} with the second "
                      f"({100 * (given / weighed_fit - 1):+.0f} %): set body_mass to the frame's weighed mass")


def load_measurements(path: str | Path) -> Measurements:
    """A Measurements from the TOML file at ``path``; errors name the file and the field."""
    from wheeliekit.params.toml_io import read_toml

    return validated(Measurements, read_toml(path), source=str(path))


def template() -> str:
    """A commented measurement file. Its numbers are illustrative, made to give values near the
    measured Agile 2009 of seed 000 (which publishes results, not raw readings)."""
    g, J_wheel, d = 9.81, 0.140, 0.25
    rows = []
    for m, amp in ((0.930, 15), (0.930, 30), (0.930, 60), (1.852, 15), (1.852, 30)):
        T = period(J_wheel + m * d ** 2, m * d, math.radians(amp), g)
        rows.append(f"[[inertia.trials]]\nadded_mass = {m}\nadded_distance = {d}\namplitude_deg = {amp}\n"
                    f"periods = [{T - 0.002:.4f}, {T:.4f}, {T + 0.002:.4f}]\n")
    J_frame, Mb, db = 1.67, 12.7, 0.256
    frame_rows = []
    for amp in (5, 10):
        T = period(J_frame + Mb * db ** 2, Mb * db, math.radians(amp), g)
        frame_rows.append(f"[[inertia.trials]]\namplitude_deg = {amp}\nperiods = [{T - 0.003:.4f}, {T:.4f}, "
                          f"{T + 0.003:.4f}]\n")
    return TEMPLATE.format(wheel_trials="\n".join(rows), frame_trials="\n".join(frame_rows))


TEMPLATE = '''# wheeliekit measure FILE.toml --out DIR: raw measurements of a chair -> a params file with
# standard uncertainties. Illustrative numbers: replace them with your own readings.
# Procedure and precision: see the docs, "How-to: measuring your chair".

preset = "agile2009-nominal"   # the parameter set the measured values replace
g = 9.81                       # m/s²

[masses]                       # load-cell readings, kg (seed 000 §3.3.3)
with_wheels = [17.79, 17.77, 17.78]     # the chair with both rear wheels
without_wheels = [12.71, 12.69, 12.70]  # the same chair, rear wheels removed
resolution = 0.01              # the display's step, kg
wheels = 2                     # wheels removed between the two readings

[centre_of_mass]               # the frame without rear wheels hung from 2+ points (seed 000 §3.3.1)
unit = "px"                    # unit of the points below (pixels of one side photo of the frame)
scale = 0.001                  # metres per unit: measure a ruler in the same photo
scale_sigma = 0.00001          # its standard uncertainty, m per unit
hip = [400.0, 300.0]           # the hip (seat) reference point in the photo, same unit
y_down = true                  # image rows grow downward
point_sigma = 2.0              # how precisely each point is marked, same unit
# each plumb line, transferred onto the same side view, by two points [[x1, y1], [x2, y2]]
lines = [[[593.0, 150.0], [593.0, 750.0]],
         [[300.0, 474.0], [900.0, 472.0]],
         [[394.0, 273.0], [794.0, 673.0]]]

[[inertia]]                    # a rear wheel swung about its axle with a mass on its rim (eqs 53–56)
parameter = "chair.wheel_inertia"
body_mass = 0.0                # the wheel is balanced about its axle
body_distance = 0.0
added_mass_sigma = 0.001       # kg
added_distance_sigma = 0.002   # m
about = "pivot"                # the wheel's inertia about its axle

{wheel_trials}
[[inertia]]                    # the frame swung about the rear axle, wheels clamped (seed 000 §3.3.5)
parameter = "chair.frame_inertia"
body_mass = 12.7               # kg, the swinging frame
body_distance = 0.256          # m, axle to its centre of mass
body_mass_sigma = 0.02
body_distance_sigma = 0.01
about = "centre"               # reported about the frame's centre of mass

{frame_trials}'''
