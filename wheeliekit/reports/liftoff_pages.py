"""HTML pages of seed 000's lift-off results: the optimal pattern (paper Fig. 4) and Fig. 35."""

from __future__ import annotations

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from wheeliekit.ocp.liftoff import TRAJECTORY_COLUMNS, LiftoffResult
from wheeliekit.reference import SEED000_LIFTOFF
from wheeliekit.reports.html import Page
from wheeliekit.reports.chair_drawing import chair_animation
from wheeliekit.robustness.liftoff_torque import MAP_COLUMNS, LiftoffTorque, TorqueMap
from wheeliekit.robustness.trunk_fitting import LEAN_COLUMNS, LeanTable

_PLOTTED = ("phi", "dphi", "theta", "dtheta", "tau")


def liftoff_summary(result: LiftoffResult) -> pd.DataFrame:
    """Our lift-off numbers beside the paper's (§5.2); NaN where the solve failed."""
    rows = []
    for key, (published, unit, where) in SEED000_LIFTOFF.items():
        ours = getattr(result, key) if result.success else float("nan")
        rows.append({"quantity": key, "unit": unit, "published": published, "ours": ours,
                     "rel_diff": ours / published - 1.0, "where": where})
    return pd.DataFrame(rows)


def liftoff_page(result: LiftoffResult, title: str = "Minimum-effort lift-off",
                 drawing: dict | None = None) -> Page:
    """φ, φ̇, θ, θ̇ and τ against t, the summary beside the paper, and the coefficients used;
    ``drawing`` (models.trunk.compose_trunk(...).points) adds the animated chair."""
    traj = result.trajectory
    fig = make_subplots(rows=len(_PLOTTED), cols=1, shared_xaxes=True, vertical_spacing=0.03)
    for i, col in enumerate(_PLOTTED, start=1):
        unit = TRAJECTORY_COLUMNS[col][0]
        fig.add_trace(go.Scatter(x=traj["t"], y=traj[col], mode="lines", name=col), row=i, col=1)
        fig.update_yaxes(title_text=f"{col} [{unit}]", row=i, col=1)
    fig.update_xaxes(title_text="t [s]", row=len(_PLOTTED), col=1)
    fig.update_layout(height=900, showlegend=False, margin=dict(l=70, r=20, t=20, b=50))
    if result.success:
        page = Page(title, f"{result.method}, N = {result.nodes}; solved: {result.message}; "
                           f"J = {result.J:.1f} N²·s, tf = {result.t_final:.2f} s")
        page.chart("Optimal pattern (compare paper Fig. 4)", fig)
        if drawing is not None:
            page.chart("The chair and its user (press play)",
                       chair_animation(drawing, result.phi0, traj["t"], traj["phi"], traj["theta"]),
                       note="rear wheel, caster, frame (blue), lower body (red), trunk (orange): one rigid body")
        page.table("Beside the paper (§5.2)", liftoff_summary(result))
    else:
        page = Page(f"{title}: the solve failed", f"{result.method}, N = {result.nodes}; NO SOLUTION "
                    f"after {result.iterations} iterations: {result.message}. The curves below are "
                    "IPOPT's last iterate, not a lift-off pattern.")
        page.chart("Last iterate of the failed solve (not a solution)", fig)
    page.parameters("Phase-2 coefficients used (eqs 34/38)", result.params)
    page.parameters("Options", result.options)
    return page


def torque_map_page(torque_map: TorqueMap, nominal: LiftoffTorque | None = None,
                    params: dict | None = None, lean: LeanTable | None = None) -> Page:
    """Contour of τ_nf over stature × offset (Fig. 35) with the sensitivity beside the seed's;
    ``lean`` adds τ_nf against a trunk held leaned (the trunk model's static answer)."""
    grid = torque_map.grid()
    fig = go.Figure(go.Contour(z=grid.to_numpy(), x=grid.columns * 100.0, y=grid.index,
                               contours=dict(showlabels=True), colorbar=dict(title="τ_nf [N·m]")))
    fig.update_layout(xaxis_title="shoulder–axle offset [cm]", yaxis_title="stature [m]",
                      height=520, margin=dict(l=70, r=20, t=20, b=50))
    page = Page("Lift-off torque", f"eq 62 at BMI {torque_map.bmi:g} (mass = BMI·stature²)")
    page.chart("Lift-off torque τ_nf (compare report Fig. 35 / paper Fig. 3)", fig)
    page.table("Sensitivity to the offset", pd.DataFrame([torque_map.sensitivity_beside_seed()]))
    if nominal is not None:
        page.table("Nominal condition beside paper Table 1", nominal.beside_table1())
    if lean is not None:
        _lean_section(page, lean)
    page.table("All grid points", torque_map.frame, MAP_COLUMNS)
    if params:
        page.parameters("Parameters (the map varies stature, mass and offset)", params)
    return page


def _lean_section(page: Page, lean: LeanTable) -> None:
    """τ_nf against the trunk lean, one line per offset, and the 10°-back sentence."""
    f = lean.frame
    fig = go.Figure()
    for offset, g in f.groupby("offset", sort=False):
        fig.add_trace(go.Scatter(x=g["lean_deg"], y=g["tau_liftoff"], mode="lines+markers",
                                 name=f"offset {offset * 100:g} cm"))
    fig.update_layout(xaxis_title="trunk held at ψ [°] (< 0: leaned back)", yaxis_title="τ_nf [N·m]",
                      height=420, margin=dict(l=70, r=20, t=20, b=50))
    sentences = []
    for offset, g in f.groupby("offset", sort=False):
        if g["psi"].min() <= -np.radians(10) + 1e-9:
            less = -lean.change_at(-np.radians(10), offset)
            sentences.append(f"Offset {offset * 100:g} cm: lean back 10° and lift-off needs {less:.1f} N·m less "
                             f"({g.loc[g['psi'] == 0, 'tau_liftoff'].iloc[0]:.1f} → "
                             f"{g.loc[g['psi'] == 0, 'tau_liftoff'].iloc[0] - less:.1f} N·m; eq 62 with the trunk "
                             "held, the hip or a reclined backrest holding it).")
    page.text("Trunk lean", sentences or ["The lean table does not reach 10° back."])
    page.chart("Lift-off torque with the trunk held leaned (eq 62)", fig)
    page.table("Trunk lean × offset", f, LEAN_COLUMNS)
