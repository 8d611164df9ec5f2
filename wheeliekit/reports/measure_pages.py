"""The page and files of ``wheeliekit measure``: each fit beside its readings."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import plotly.graph_objects as go

from wheeliekit import files
from wheeliekit.measure.chair import MeasuredChair
from wheeliekit.measure.fits import period
from wheeliekit.reports.html import Page
from wheeliekit.reports.json_text import dumps

ESTIMATE_COLUMNS = {"parameter": ("-", "the parameter the measurement gives"), "value": ("", "fitted value"),
                    "sigma": ("", "standard uncertainty (one standard deviation)"), "unit": ("-", "unit of both")}


def _centre_chart(chair: MeasuredChair) -> go.Figure:
    c, fit = chair.measurements.centre_of_mass, chair.centre
    fig = go.Figure()
    for i, (a, b) in enumerate(np.asarray(c.lines, float)):
        d = (b - a) / np.linalg.norm(b - a)
        span = np.linalg.norm(b - a)
        ends = np.array([a - 0.25 * span * d, b + 0.25 * span * d])
        fig.add_trace(go.Scatter(x=ends[:, 0], y=ends[:, 1], mode="lines", name=f"line {i + 1} "
                                 f"(residual {fit.residuals[i]:.2g} {c.unit})"))
    # the 1-sigma ellipse of the intersection, drawn in the drawing's unit
    sign = -1.0 if c.y_down else 1.0
    to_unit = np.diag([1.0 / c.scale, sign / c.scale])
    cov = to_unit @ fit.covariance @ to_unit.T
    vals, vecs = np.linalg.eigh(cov)
    s = np.linspace(0, 2 * math.pi, 60)
    ring = fit.point[:, None] + vecs @ (np.sqrt(np.maximum(vals, 0))[:, None] * np.vstack([np.cos(s), np.sin(s)]))
    fig.add_trace(go.Scatter(x=ring[0], y=ring[1], mode="lines", name="1 σ", line={"dash": "dot"}))
    fig.add_trace(go.Scatter(x=[fit.point[0]], y=[fit.point[1]], mode="markers", name="centre of mass",
                             marker={"size": 10, "symbol": "x"}))
    fig.add_trace(go.Scatter(x=[c.hip[0]], y=[c.hip[1]], mode="markers", name="hip reference",
                             marker={"size": 9}))
    fig.update_layout(xaxis_title=f"x [{c.unit}]", yaxis_title=f"y [{c.unit}]",
                      yaxis={"autorange": "reversed" if c.y_down else True, "scaleanchor": "x"})
    return fig


def _inertia_chart(chair: MeasuredChair, index: int) -> go.Figure:
    fit, experiment = chair.inertias[index], chair.measurements.inertia[index]
    g = chair.measurements.g
    fig = go.Figure()
    groups = {}
    for i, t in enumerate(experiment.trials):
        groups.setdefault((t.added_mass, t.added_distance), []).append(i)
    for (m, d), rows in groups.items():
        label = f"{m:g} kg at {d:g} m" if m else "the body alone"
        fig.add_trace(go.Scatter(x=fit.amplitudes_deg[rows], y=fit.measured[rows], mode="markers", name=label,
                                 error_y={"type": "data", "array": 2 * fit.measured_sigma[rows]}))
        amp = np.linspace(1.0, max(90.0, fit.amplitudes_deg.max()), 60)
        J = fit.inertia.value
        Jp = J + (0.0 if experiment.about == "pivot" else experiment.body_mass * experiment.body_distance ** 2) + m * d ** 2
        moment = experiment.body_mass * experiment.body_distance + m * d
        fig.add_trace(go.Scatter(x=amp, y=[period(Jp, moment, math.radians(a), g) for a in amp], mode="lines",
                                 name=f"fit, {label}"))
    fig.update_layout(xaxis_title="amplitude [°]", yaxis_title="period [s] (bars: ±2 σ of the mean)")
    return fig


def measure_page(chair: MeasuredChair, source: str = "") -> Page:
    """The page of the measured ``chair``: the estimates, the plumb lines and their intersection, and
    each inertia fit with the small-angle reading (eq 56) beside it; ``source`` names the file."""
    page = Page("Chair measurements", f"{source}: fitted parameters with standard uncertainties (one "
                "standard deviation); the params file beside this page carries them to every command")
    rows = pd.DataFrame([{"parameter": k, **e.to_dict()} for k, e in chair.estimates.items()])
    page.table("Estimates", rows, ESTIMATE_COLUMNS)
    m = chair.measurements.masses
    if m is not None:
        readings = pd.DataFrame({"reading": ["with wheels"] * len(m.with_wheels) + ["without wheels"] *
                                 len(m.without_wheels), "kg": m.with_wheels + m.without_wheels})
        page.table("Load-cell readings", readings, {"kg": ("kg", "reading")},
                   note=f"display step {m.resolution:g} kg; one wheel = (with − without)/{m.wheels}")
    if chair.centre is not None:
        page.chart("Centre of mass: the plumb lines and their least-squares intersection", _centre_chart(chair),
                   note=f"Birge ratio {chair.centre.birge:.2f} (1: the points' σ explain the lines' scatter)")
    for i, fit in enumerate(chair.inertias):
        page.chart(f"{fit.parameter}: periods against amplitude (finite-amplitude pendulum)", _inertia_chart(chair, i))
        trials = pd.DataFrame({"amplitude_deg": fit.amplitudes_deg, "mean_period_s": fit.measured,
                               "model_period_s": fit.model, "small_angle_eq56": fit.small_angle,
                               "fitted": fit.inertia.value})
        page.table(f"{fit.parameter}: each trial", trials, {
            "amplitude_deg": ("°", "swing amplitude"), "mean_period_s": ("s", "mean measured period"),
            "model_period_s": ("s", "the fit's period"),
            "small_angle_eq56": ("kg·m²", "the inertia the small-angle formula (eq 56) reads from this trial"),
            "fitted": ("kg·m²", "the inertia fitted to every trial at its amplitude")},
            note="the small-angle reading grows with the amplitude; the finite-amplitude fit does not")
    return page


def write_measurements(chair: MeasuredChair, out: str | Path, source: str = "") -> dict:
    """Write the measured ``chair``'s params.toml (values and [uncertainty]), measurement.json and
    measure.html (naming ``source``) into ``out``; returns their paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    params = out / "params.toml"
    files.write_text(params, chair.to_toml(source))
    details = out / "measurement.json"
    files.write_text(details, dumps(chair.to_dict()) + "\n")
    html = measure_page(chair, source).write(out / "measure.html")
    return {"params_toml": str(params), "measurement_json": str(details), "html": str(html)}
