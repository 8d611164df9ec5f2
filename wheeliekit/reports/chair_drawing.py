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


CIRCLE = 36  # segments of a drawn circle (as static/report.js)


def _circle(centre, radius: float) -> tuple[list, list]:
    a = np.linspace(0.0, 2.0 * np.pi, CIRCLE + 1)
    return list(centre[0] + radius * np.cos(a)), list(centre[1] + radius * np.sin(a))


def _lines(parts) -> tuple[list, list]:
    xs, ys = [], []
    for i, part in enumerate(parts):
        if i:
            xs.append(None)
            ys.append(None)
        for q in part:
            xs.append(float(q[0]))
            ys.append(float(q[1]))
    return xs, ys


def chair_pose(points: dict, phi0: float, phi: float, theta: float = 0.0, caster_at: float | None = None,
               com=None, axle=None) -> dict:
    """The chair's parts at one instant, in the ground's frame (x along the ground, forward > 0; y normal
    to it) [m]: part → (xs, ys), None breaking a polyline, as ``static/report.js`` draws an instant of
    ``chair_animation`` (ψ = 0, the rigid body). The frame has pitched by φ − φ0 (``phi``, ``phi0``
    [rad]; forward > 0) about the rear axle at (R·θ, R) (``theta`` [rad]) or, with ``caster_at`` [m],
    about the caster axle at (caster_at, r) — the forward-tipping phase, the rear wheels off the ground —
    or, with ``axle`` = (x, y) [m], about the rear axle there (a run in free coordinates,
    ``models.contact_chair``). ``points``: models.trunk.compose_trunk(...).points [m]; ``com``: a point of the frame relative to the
    rear axle, four wheels down [m] (the centre of mass), drawn as part "com" (None: not drawn)."""
    R, r = points["wheel_radius"], points["caster_radius"]
    a = float(phi) - float(phi0)
    rot = np.array([[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]])  # pitches forward (clockwise) by a
    caster = np.asarray(points["caster"], float)
    if axle is not None:
        axle = np.asarray(axle, float)
    elif caster_at is None:
        axle = np.array([R * float(theta), R])
    else:
        axle = np.array([float(caster_at), r]) - rot @ caster

    def world(q) -> np.ndarray:
        return axle + rot @ np.asarray(q, float)

    def named(*names) -> list:
        return [world(points[n]) for n in names]

    wheel = _circle(axle, R)
    spoke = axle + R * np.array([np.sin(theta), np.cos(theta)])
    hip, shoulder, head = (np.asarray(points[n], float) for n in ("hip", "shoulder", "head"))
    out = {
        "wheel": (wheel[0] + [None, float(axle[0]), float(spoke[0])], wheel[1] + [None, float(axle[1]), float(spoke[1])]),
        "caster": _circle(world(caster), r),
        "frame": _lines([named("footrest", "seat_front", "seat_back", "back_top"), [axle, world(points["seat_back"])],
                         named("seat_front", "caster")]),
        "legs": _lines([named("hip", "knee", "ankle", "toe")]),
        "trunk": _lines([[world(hip), world(hip + [0.0, float(np.hypot(*(shoulder - hip)))])]]),
        "head": _circle(world(hip + [0.0, float(np.hypot(*(head - hip)))]), points["head_radius"]),
    }
    if com is not None:
        c = world(com)
        out["com"] = ([float(c[0])], [float(c[1])])
    return out


def chair_figure(points: dict, phi0: float, phi: float, theta: float = 0.0, caster_at: float | None = None,
                 slope: float = 0.0, com=None, title: str = "", axle=None, ground=None) -> go.Figure:
    """A static side view of the chair at one instant (``chair_pose``: ``points`` [m], ``phi0``, ``phi``,
    ``theta`` [rad], ``caster_at`` [m], ``com`` [m], ``axle`` [m]) on a slope ``slope`` [rad] (+ up the
    direction the chair faces: the ground and the chair drawn turned by it), the centre of mass marked
    with a cross, and ``title``; ``ground``: the ground's profile (xs, ys) [m] in the slope's frame (a step
    or a block; None: flat). Returns the Plotly figure (drawn by Plotly alone: no animation)."""
    pose = chair_pose(points, phi0, phi, theta, caster_at, com, axle)
    c, s = np.cos(slope), np.sin(slope)

    def turned(xs, ys):
        x = [None if u is None else c * u - s * v for u, v in zip(xs, ys)]
        y = [None if u is None else s * u + c * v for u, v in zip(xs, ys)]
        return x, y

    xs = [u for part in pose.values() for u in part[0] if u is not None]
    lo, hi = min(xs) - 0.4, max(xs) + 0.4
    gx, gy = turned(*(ground if ground is not None else ([lo, hi], [0.0, 0.0])))
    traces = [go.Scatter(x=gx, y=gy, mode="lines", name="ground", hoverinfo="skip",
                         line=dict(color=STYLE["ground"][0], width=2))]
    for part, (colour, width) in STYLE.items():
        if part != "ground":
            x, y = turned(*pose[part])
            traces.append(go.Scatter(x=x, y=y, mode="lines", name=part, hoverinfo="skip",
                                     line=dict(color=colour, width=width)))
    if "com" in pose:
        x, y = turned(*pose["com"])
        traces.append(go.Scatter(x=x, y=y, mode="markers", name="centre of mass (user and frame)",
                                 marker=dict(symbol="x-thin", size=14, line=dict(width=3, color="#2ca02c")),
                                 hovertemplate="centre of mass<br>x %{x:.3f} m, y %{y:.3f} m<extra></extra>"))
    fig = go.Figure(traces)
    fig.update_layout(
        title=dict(text=title), height=480, margin=dict(l=50, r=20, t=50, b=40), showlegend=False,
        xaxis=dict(title_text="x [m] (level)", zeroline=False),
        yaxis=dict(title_text="y [m] (vertical)", scaleanchor="x", scaleratio=1))
    return fig
