"""HTML pages of the closed-loop wheelie: families like paper Figs. 5–7, the grid, the tuning."""

from __future__ import annotations

import plotly.colors
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from wheeliekit.reports.html import Page
from wheeliekit.robustness.wheelie_families import SUMMARY_COLUMNS, FamilyRun

_PANELS = (("phi", "φ [rad]"), ("dtheta", "θ̇ [rad/s]"), ("tau", "τ [N·m]"))


def _family_figure(run: FamilyRun, family: str) -> go.Figure:
    cases = run.summary[run.summary["family"] == family]
    fig = make_subplots(rows=len(_PANELS), cols=1, shared_xaxes=True, vertical_spacing=0.04)
    palette = plotly.colors.qualitative.Plotly
    for j, (_, case) in enumerate(cases.iterrows()):
        s = run.series[run.series["case"] == case["case"]]
        width = 3.5 if case["nominal"] else 1.5
        label = f"{family} {case['value']}" + (" (nominal)" if case["nominal"] else "")
        for i, (col, title) in enumerate(_PANELS, start=1):
            fig.add_trace(go.Scatter(x=s["t"], y=s[col], mode="lines", name=label,
                                     legendgroup=label, showlegend=i == 1,
                                     line=dict(width=width, color=palette[j % len(palette)])),
                          row=i, col=1)
            fig.update_yaxes(title_text=title, row=i, col=1)
    fig.update_xaxes(title_text="t [s]", row=len(_PANELS), col=1)
    fig.update_layout(height=760, margin=dict(l=70, r=20, t=30, b=50))
    return fig


def families_page(run: FamilyRun, title: str = "Closed-loop wheelie, seed 000 scenario") -> Page:
    """One figure per family (φ, θ̇, τ against t, nominal bold) and the summary table."""
    families = list(dict.fromkeys(run.summary["family"]))
    controller = run.controller
    gains = ", ".join(f"{k:.5g}" for k in controller.get("K", []))
    page = Page(title, f"scenario {run.scenario}; controller {controller.get('name', '?')} "
                       f"K = ({gains}); rise 0–5 s, θ̇_r = 1 rad/s from 5 s, 10 N push for 0.1 s "
                       "at 10 s, 1 m above the axle")
    for family in families:
        if family == "grid":
            continue
        page.chart(f"Family: {family} (compare paper Figs. 5–7)", _family_figure(run, family))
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
