"""HTML pages of the closed-loop wheelie: families like paper Figs. 5–7, the grid, the tuning."""

from __future__ import annotations

import plotly.colors
import plotly.graph_objects as go
from plotly.subplots import make_subplots

import numpy as np

from wheeliekit.reports.chair_drawing import chair_animation
from wheeliekit.reports.html import Page
from wheeliekit.robustness.wheelie_families import SUMMARY_COLUMNS, FamilyRun

_PANELS = (("phi", "φ [rad]"), ("dtheta", "θ̇ [rad/s]"), ("tau", "τ [N·m]"))


PLOT_EVERY = 3  # plot every 3rd sample of the 5 ms grid (15 ms: the 0.1 s push keeps 7 points); series.csv has all


def _thinned(s):
    """Every PLOT_EVERY-th row and the last: what a chart a screen wide can show."""
    if len(s) <= 2 * PLOT_EVERY:
        return s
    keep = list(range(0, len(s), PLOT_EVERY))
    if keep[-1] != len(s) - 1:
        keep.append(len(s) - 1)
    return s.iloc[keep]


def _family_figure(run: FamilyRun, family: str) -> go.Figure:
    cases = run.summary[run.summary["family"] == family]
    fig = make_subplots(rows=len(_PANELS), cols=1, shared_xaxes=True, vertical_spacing=0.04)
    palette = plotly.colors.qualitative.Plotly
    for j, (_, case) in enumerate(cases.iterrows()):
        s = _thinned(run.series[run.series["case"] == case["case"]])
        width = 3.5 if case["nominal"] else 1.5
        label = (str(case["value"]) if family == "user"
                 else f"{family} {case['value']}" + (" (nominal)" if case["nominal"] else ""))
        for i, (col, title) in enumerate(_PANELS, start=1):
            fig.add_trace(go.Scatter(x=s["t"], y=s[col], mode="lines", name=label,
                                     legendgroup=label, showlegend=i == 1,
                                     line=dict(width=width, color=palette[j % len(palette)])),
                          row=i, col=1)
            fig.update_yaxes(title_text=title, row=i, col=1)
    fig.update_xaxes(title_text="t [s]", row=len(_PANELS), col=1)
    fig.update_layout(height=760, margin=dict(l=70, r=20, t=30, b=50))
    return fig


def _nominal_series(run: FamilyRun):
    nominal = run.summary[run.summary["nominal"].astype(bool)] if "nominal" in run.summary else run.summary
    if not len(nominal):
        return None
    s = run.series[run.series["case"] == nominal["case"].iloc[0]].sort_values("t")
    return s if len(s) > 1 else None


def _nominal_figures(run: FamilyRun, drawing: dict, phi0: float) -> list:
    """The nominal case animated (chair to scale) beside its φ, θ̇ and τ."""
    s = _nominal_series(run)
    if s is None:
        return []
    t = s["t"].to_numpy()
    theta = s["theta"].to_numpy() if "theta" in s else np.concatenate(
        [[0.0], np.cumsum(np.diff(t) * 0.5 * (s["dtheta"].to_numpy()[1:] + s["dtheta"].to_numpy()[:-1]))])
    anim = chair_animation(drawing, phi0, t, s["phi"], theta, frames=120,
                           phase=s["phase"].to_numpy() if "phase" in s else None)
    fig = make_subplots(rows=len(_PANELS), cols=1, shared_xaxes=True, vertical_spacing=0.04)
    thin = _thinned(s)
    for i, (col, label) in enumerate(_PANELS, start=1):
        fig.add_trace(go.Scatter(x=thin["t"], y=thin[col], mode="lines", name=label), row=i, col=1)
        fig.update_yaxes(title_text=label, row=i, col=1)
    fig.update_xaxes(title_text="t [s]", row=len(_PANELS), col=1)
    fig.update_layout(height=520, showlegend=False, margin=dict(l=70, r=20, t=20, b=50))
    compare = " Compare paper Figs. 5–7 (nominal case) and the lift-off of Fig. 4." if run.scenario == "seed000" else ""
    return [("The nominal user and chair to scale over the whole scenario (press play or drag the slider): "
             f"{run.description or run.scenario}.{compare}", anim),
            ("Nominal case: φ, θ̇ and τ against t", fig)]


def families_page(run: FamilyRun, title: str | None = None,
                  drawing: dict | None = None, phi0: float | None = None) -> Page:
    """The nominal case animated (``drawing``: models.trunk.compose_trunk(...).points,
    ``phi0`` its initial angle [rad]; both needed), one figure per family (φ, θ̇, τ
    against t, nominal bold) and the summary table.

    ``run``: the family cases' summary and series; ``title``: the page's heading (default: the
    scenario's name). The subtitle says what ran: the scenario as applied, the controller and the
    nominal case's user."""
    families = list(dict.fromkeys(run.summary["family"]))
    controller = run.controller
    gains = ", ".join(f"{k:.5g}" for k in controller.get("K", []))
    bound = controller.get("torque_max")
    motor = f", |τ| ≤ {bound:g} N·m" if bound is not None else ", an ideal motor"
    nominal = run.summary[run.summary["nominal"].astype(bool)] if "nominal" in run.summary else run.summary
    user = ""
    if len(nominal):
        u = nominal.iloc[0]
        user = f"; user {u['mass']:.0f} kg, {u['stature']:.2f} m, shoulder–axle offset {u['offset']:+.3f} m"
    page = Page(title or f"Closed-loop wheelie: {run.scenario} scenario",
                f"scenario {run.scenario}: {run.description or 'as named'}; controller "
                f"{controller.get('name', '?')} K = ({gains}){motor}{user}")
    if drawing is not None and phi0 is not None:
        panels = _nominal_figures(run, drawing, phi0)
        if panels:
            page.figures("The nominal case: the chair drawn to scale, and its states and torque", panels)
    for family in families:
        if family == "grid":
            continue
        heading = ("The user: φ, θ̇ and τ against t" if family == "user"
                   else f"Family: {family} (compare paper Figs. 5–7)")
        page.chart(heading, _family_figure(run, family))
    if "grid" in families:
        grid = run.summary[run.summary["family"] == "grid"].sort_values("peak_torque", ascending=False)
        fig = go.Figure(go.Bar(x=grid["value"], y=grid["peak_torque"],
                               marker_color=["#2a7" if s else "#c33" for s in grid["stable"]]))
        fig.update_layout(xaxis_title="mass [kg] / stature [m] / offset [m]",
                          yaxis_title="peak torque [N·m]", height=460)
        page.chart("Grid: peak torque per combination (green stable, red not)", fig,
                   note="Sorted: the combinations that need the largest torque come first.")
    page.table("Summary", run.summary, SUMMARY_COLUMNS)
    page.parameters("Controller", {k: v for k, v in controller.items()})
    return page
