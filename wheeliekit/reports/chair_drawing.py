"""An animated side view of the chair and its user, drawn and played in the browser.

Python builds one Plotly figure with a styled, empty trace per part (ground, wheel, caster, frame,
legs, trunk, head) and puts the chair's points and the trajectory's samples in ``layout.meta.chair``;
the page's script (``static/report.js``, ``animateChair``) draws each instant from them and adds the
play/pause button and the time slider. So a page carries the samples once instead of a Plotly frame
of every part at every instant, and Python builds seven traces instead of hundreds.

Points come from models.trunk.compose_trunk(...).points: the frame and the seated user with four
wheels down, relative to the rear axle (m). At time t the axle is at (R·θ, R), the frame has pitched
by φ − φ0 (forward > 0) and the trunk (HAT) by ψ more about the hip; ψ ≡ 0 draws today's rigid body.
"""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go

STYLE = {  # part: (colour, line width [px]), in the order of the figure's traces
    "ground": ("#888888", 1), "wheel": ("#333333", 3), "caster": ("#333333", 2),
    "frame": ("#1f77b4", 4), "legs": ("#d62728", 5), "trunk": ("#ff7f0e", 7), "head": ("#ff7f0e", 3),
}


def _rounded(values, digits: int = 5) -> list:
    return [round(float(v), digits) for v in values]


def chair_animation(points: dict, phi0: float, t, phi, theta, psi=None, frames: int = 60,
                    phase=None) -> go.Figure:
    """The chair's side view, animated in the browser over the trajectory.

    ``t`` [s] the sample times; ``phi`` the frame's angle φ [rad], ``theta`` the wheel's
    angle θ [rad] and ``psi`` the trunk's angle ψ about the hip [rad] (None: the rigid
    body), one per sample; ``phase`` (1 or 2 per sample, shown beside the time; None:
    not shown); drawn at ``frames`` instants evenly spaced in sample index. ``points``:
    compose_trunk(...).points [m]; ``phi0`` [rad] the four-wheel rest angle. Returns the
    Plotly figure (its ``layout.meta.chair`` holds the data)."""
    t, phi, theta = (np.asarray(v, float) for v in (t, phi, theta))
    picks = np.unique(np.linspace(0, len(t) - 1, min(frames, len(t))).round().astype(int))
    chair = {"points": {k: (float(v) if np.ndim(v) == 0 else _rounded(v, 6)) for k, v in points.items()},
             "phi0": float(phi0), "t": _rounded(t[picks], 4), "phi": _rounded(phi[picks]),
             "theta": _rounded(theta[picks]),
             "psi": None if psi is None else _rounded(np.asarray(psi, float)[picks]),
             "phase": None if phase is None else [int(p) for p in np.asarray(phase)[picks]]}
    fig = go.Figure([go.Scatter(x=[], y=[], mode="lines", name=part, hoverinfo="skip",
                                line=dict(color=colour, width=width))
                     for part, (colour, width) in STYLE.items()])
    fig.update_layout(
        height=520, margin=dict(l=50, r=20, t=20, b=40), showlegend=False, meta={"chair": chair},
        xaxis=dict(title_text="x [m]", zeroline=False),
        yaxis=dict(title_text="y [m]", scaleanchor="x", scaleratio=1))
    return fig
