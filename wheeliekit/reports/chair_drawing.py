"""An animated side view of the chair and its user (Plotly frames, play/pause and a time slider).

Points come from models.trunk.compose_trunk(...).points: the frame and the seated user with four
wheels down, relative to the rear axle (m). At time t the axle is at (R·θ, R), the frame has pitched
by φ − φ0 (forward > 0) and the trunk (HAT) by ψ more about the hip; ψ ≡ 0 draws today's rigid body.
"""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go

_CIRCLE = np.linspace(0, 2 * np.pi, 37)
_STYLE = {  # name: (colour, width)
    "ground": ("#888888", 1), "wheel": ("#333333", 3), "caster": ("#333333", 2),
    "frame": ("#1f77b4", 4), "legs": ("#d62728", 5), "trunk": ("#ff7f0e", 7), "head": ("#ff7f0e", 3),
}


def _frame_to_world(xy, alpha, axle):
    """Frame points (n × 2, four wheels down, axle-relative) after pitching by α, in the world."""
    c, s = np.cos(alpha), np.sin(alpha)
    x, y = xy[:, 0], xy[:, 1]
    return np.column_stack([axle[0] + x * c + y * s, axle[1] - x * s + y * c])


def _shapes(points: dict, phi0: float, phi: float, theta: float, psi: float) -> dict:
    """Polylines (x, y) of each part at one instant, in metres."""
    R, r = points["wheel_radius"], points["caster_radius"]
    axle = np.array([R * theta, R])
    alpha = phi - phi0

    def world(*names):
        return _frame_to_world(np.array([points[n] for n in names], float), alpha, axle)

    hip = np.array(points["hip"])
    hat = np.linalg.norm(np.subtract(points["shoulder"], hip))
    neck = np.linalg.norm(np.subtract(points["head"], hip))
    d = np.array([np.sin(psi), np.cos(psi)])
    trunk = _frame_to_world(np.array([hip, hip + hat * d]), alpha, axle)
    head_c = _frame_to_world(np.array([hip + neck * d]), alpha, axle)[0]
    rh = points["head_radius"]
    caster_c = world("caster")[0]
    spoke = axle + R * np.array([np.sin(theta), np.cos(theta)])
    return {
        "wheel": (np.r_[axle[0] + R * np.cos(_CIRCLE), np.nan, axle[0], spoke[0]],
                  np.r_[axle[1] + R * np.sin(_CIRCLE), np.nan, axle[1], spoke[1]]),
        "caster": (caster_c[0] + r * np.cos(_CIRCLE), caster_c[1] + r * np.sin(_CIRCLE)),
        "frame": _polylines(world("footrest", "seat_front", "seat_back", "back_top"),
                            np.vstack([[axle], world("seat_back")]), world("seat_front", "caster")),
        "legs": _polylines(world("hip", "knee", "ankle", "toe")),
        "trunk": (trunk[:, 0], trunk[:, 1]),
        "head": (head_c[0] + rh * np.cos(_CIRCLE), head_c[1] + rh * np.sin(_CIRCLE)),
    }


def _polylines(*parts):
    xs, ys = [], []
    for part in parts:
        xs += [*part[:, 0], np.nan]
        ys += [*part[:, 1], np.nan]
    return np.array(xs[:-1]), np.array(ys[:-1])


def chair_animation(points: dict, phi0: float, t, phi, theta, psi=None, frames: int = 60,
                    phase=None) -> go.Figure:
    """Side view animated over the trajectory (t s, φ, θ, ψ rad; ψ None: the rigid body)."""
    t, phi, theta = (np.asarray(v, float) for v in (t, phi, theta))
    psi = np.zeros_like(t) if psi is None else np.asarray(psi, float)
    picks = np.unique(np.linspace(0, len(t) - 1, min(frames, len(t))).round().astype(int))
    shapes = [_shapes(points, phi0, phi[k], theta[k], psi[k]) for k in picks]
    names = list(_STYLE)[1:]
    allx = np.concatenate([np.r_[s[n][0]] for s in shapes for n in names])
    ally = np.concatenate([np.r_[s[n][1]] for s in shapes for n in names])
    x0, x1 = np.nanmin(allx) - 0.1, np.nanmax(allx) + 0.1
    y1 = np.nanmax(ally) + 0.1
    fig = go.Figure()
    fig.add_trace(go.Scatter(x=[x0, x1], y=[0, 0], mode="lines", name="ground",
                             line=dict(color=_STYLE["ground"][0], width=_STYLE["ground"][1]), hoverinfo="skip"))
    for n in names:
        x, y = shapes[0][n]
        fig.add_trace(go.Scatter(x=x, y=y, mode="lines", name=n, hoverinfo="skip",
                                 line=dict(color=_STYLE[n][0], width=_STYLE[n][1])))
    def label(k):
        return f"{t[k]:.2f} s" + (f" (phase {int(phase[k])})" if phase is not None else "")

    fig.frames = [go.Frame(name=str(i), traces=list(range(1, len(names) + 1)),
                           data=[go.Scatter(x=s[n][0], y=s[n][1]) for n in names])
                  for i, s in enumerate(shapes)]
    every = max(1, len(picks) // 8)
    step = dict(frame=dict(duration=60, redraw=False), transition=dict(duration=0), mode="immediate")
    fig.update_layout(
        height=520, margin=dict(l=50, r=20, t=20, b=40), showlegend=False,
        xaxis=dict(range=[x0, x1], title_text="x [m]", zeroline=False),
        yaxis=dict(range=[-0.05, y1], title_text="y [m]", scaleanchor="x", scaleratio=1),
        updatemenus=[dict(type="buttons", direction="left", x=0.0, y=-0.12, xanchor="left", yanchor="top", buttons=[
            dict(label="play", method="animate", args=[None, {**step, "fromcurrent": True}]),
            dict(label="pause", method="animate", args=[[None], {**step, "frame": dict(duration=0, redraw=False)}]),
        ])],
        sliders=[dict(active=0, x=0.14, len=0.86, y=-0.08, yanchor="top",
                      currentvalue=dict(visible=False), steps=[
            dict(label=label(k) if i % every == 0 else "", method="animate", args=[[str(i)], step])
            for i, k in enumerate(picks)])],
    )
    return fig
