"""The curb ascent's page: the chair drawn to scale over the curb, what holds and what is not modelled,
the casters' path and the torque."""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from wheeliekit.reports.chair_drawing import chair_animation
from wheeliekit.reports.html import Page


def curb_verdicts(result, recovery: dict | None = None, climb: float | None = None, rear=None) -> list[str]:
    """One sentence per verdict of a solved curb ascent ``result`` (ocp.curb.CurbResult): the casters'
    clearance over the face [m], what the balancing law makes of its end (``recovery``,
    ``curb_recovery(...).to_dict()``), the rear wheels' climb (``rear``, sim.rear_climb.RearClimb, beside
    their quasi-static climb torque ``climb`` [N·m]) and the traction the ascent needs."""
    bound = result.torque_max
    out = [f"Casters over: their lowest point stays {1000 * result.clearance_min:.0f} mm above the curb's top "
           f"(at least {1000 * result.clearance:.0f} mm required) while they pass over the face."]
    if recovery is not None:
        out.append(f"After it, the paper's balancing law within the motor's bound: {recovery['reason']} "
                   f"(roll-back {recovery['rollback']:.3f} m); the chair "
                   + ("can be caught." if recovery["recovered"] else "cannot be caught: the curb is not mounted."))
    if rear is not None and np.isfinite(rear.speed_at_edge):
        motor = f"the motor's {bound:g} N·m" if bound is not None else f"the ascent's peak {result.peak_torque:.0f} N·m"
        out.append(f"Rear wheels: with the casters set down on the top they reach the edge at "
                   f"{rear.speed_at_edge:.2f} m/s ({rear.speed_after_impact:.2f} m/s after striking it, "
                   f"{rear.impact_loss:.0f} J lost) and, driven at {motor} (peak {rear.peak_torque:.0f} N·m, "
                   "lowered where it would lift the casters), "
                   + (f"get over it at {rear.final_speed:.2f} m/s: the whole chair is on the curb."
                      if rear.mounted else f"do not get up ({rear.reason}): the whole chair is not on the curb."))
    if climb is not None:
        out.append(f"For comparison, pivoting about the edge quasi-statically with the whole weight on the rear "
                   f"wheels needs {climb:.0f} N·m: the run-up's momentum and the casters' share of the weight "
                   "are what a dynamic climb adds.")
    friction = (result.options or {}).get("friction")
    out.append(f"Traction: the ascent needs |F_t|/N up to {result.peak_traction_ratio:.2f} at the rear wheels "
               + (f"(bounded by μ = {friction:g})." if friction is not None else "(reported, not bounded)."))
    return out


def _rear_climb(rear) -> go.Figure:
    """The rear axle's path over the edge, and its speed and the casters' force over time."""
    frame = rear.frame
    fig = make_subplots(rows=2, cols=1, vertical_spacing=0.14)
    fig.add_trace(go.Scatter(x=frame["axle_x"], y=frame["axle_y"], name="rear axle [m]"), row=1, col=1)
    fig.add_trace(go.Scatter(x=frame["t"], y=frame["speed"], name="axle speed [m/s]"), row=2, col=1)
    fig.add_trace(go.Scatter(x=frame["t"], y=frame["caster_force"] / 100.0, name="casters' force [100 N]"),
                  row=2, col=1)
    fig.update_xaxes(title_text="rear axle from the curb face [m]", row=1, col=1)
    fig.update_yaxes(title_text="height [m]", row=1, col=1)
    fig.update_xaxes(title_text="t from the casters set down [s]", row=2, col=1)
    fig.update_layout(height=520)
    return fig


def _drawing(result, drawing: dict) -> go.Figure:
    """The chair animated over the ascent, the curb drawn as a block from its face."""
    traj = result.trajectory
    fig = chair_animation(drawing, result.phi0, traj["t"], traj["phi"], traj["theta"], frames=90,
                          phase=np.minimum(traj["phase"].to_numpy(), 2))
    face, h = result.face_x, result.curb_height
    fig.add_shape(type="rect", x0=face, x1=face + 1.0, y0=0.0, y1=h, line=dict(color="#555"),
                  fillcolor="rgba(120,120,120,0.35)")
    fig.add_shape(type="line", x0=-0.8, x1=face, y0=0.0, y1=0.0, line=dict(color="#555"))
    fig.update_layout(xaxis=dict(range=[-0.8, face + 1.0]))
    return fig


def _path_and_torque(result) -> go.Figure:
    """The casters' lowest point over their position from the face, with the curb, and τ(t)."""
    traj, h = result.trajectory, result.curb_height
    fig = make_subplots(rows=2, cols=1, vertical_spacing=0.14)
    fig.add_trace(go.Scatter(x=traj["caster_x"], y=traj["caster_bottom"], name="casters' lowest point [m]"),
                  row=1, col=1)
    fig.add_trace(go.Scatter(x=[-0.6, 0.0, 0.0, 0.6], y=[0.0, 0.0, h, h], name="the curb", line=dict(color="#555")),
                  row=1, col=1)
    fig.add_trace(go.Scatter(x=traj["t"], y=traj["tau"], name="τ [N·m]"), row=2, col=1)
    fig.update_xaxes(title_text="caster axle from the curb face [m]", row=1, col=1)
    fig.update_yaxes(title_text="height [m]", row=1, col=1)
    fig.update_xaxes(title_text="t [s]", row=2, col=1)
    fig.update_yaxes(title_text="τ [N·m]", row=2, col=1)
    fig.update_layout(height=560)
    return fig


def curb_page(result, who: str, drawing: dict | None = None, recovery: dict | None = None,
              climb: float | None = None, rear=None) -> Page:
    """The page of a solved curb ascent ``result`` for the user ``who`` (a title's words): the chair to
    scale over the curb (``drawing``: models.trunk.compose_trunk(...).points [m]; None: not drawn), the
    verdicts (``curb_verdicts`` with ``recovery``, the rear wheels' ``climb`` torque [N·m] and their
    simulated climb ``rear``), the casters' path and τ(t), the rear axle over the edge, and the result's
    numbers."""
    bound = f"|τ| ≤ {result.torque_max:g} N·m" if result.torque_max is not None else "no torque bound"
    page = Page(f"Curb ascent, {who}",
                f"a {100 * result.curb_height:g} cm curb, its face {result.curb_distance:g} m ahead of the casters, "
                f"from {result.approach_speed:g} m/s, {bound}: the casters carried over ({result.message})")
    page.text("What holds, and what is not modelled", curb_verdicts(result, recovery, climb, rear))
    if drawing is not None:
        page.chart("The chair to scale over the curb (press play, or drag the time slider)", _drawing(result, drawing))
    page.chart("The casters' path over the face, and the motor's torque", _path_and_torque(result))
    if rear is not None and len(rear.frame):
        page.chart("The rear wheels up the step, the casters on the top", _rear_climb(rear))
    page.parameters("The ascent", {k: v for k, v in result.to_dict().items()
                                   if k in ("J", "peak_torque", "t_final", "liftoff_time", "time_at_face",
                                            "clearance_min", "phi_dot_final", "rear_wheel_gap",
                                            "peak_traction_ratio", "curb_height", "curb_distance", "torque_max")})
    return page
