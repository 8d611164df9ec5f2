"""The dynamic-stability page and files: the battery's scores per manoeuvre × slope for each controller,
colour-coded, the pitch over time of the worst run, the chair drawn at that run's worst instant, and
every row with its reason."""

from __future__ import annotations

from pathlib import Path

import math

import pandas as pd
import plotly.graph_objects as go

from wheeliekit.reports.chair_drawing import chair_figure
from wheeliekit.reports.html import Page
from wheeliekit.reports.tables import write_table
from wheeliekit.robustness.dynamic_stability import (DYNAMIC_COLUMNS, MANOEUVRES, SCORE_MEANINGS, worst_instant,
                                                     worst_run)

SCORE_COLOURS = [[0.0, "#d9534f"], [1 / 3, "#f0ad4e"], [2 / 3, "#f7e17b"], [1.0, "#8fd19e"]]
"""Red (0, a tip) to green (3, no lift): the heat maps' colour scale over the scores 0–3."""


def score_map(frame: pd.DataFrame, controller: str) -> go.Figure:
    """A manoeuvres × slopes heat map [°] of one ``controller``'s scores (0 red … 3 green) in the battery
    ``frame`` (DYNAMIC_COLUMNS), each cell labelled with its score and verdict."""
    rows = frame[frame["controller"] == controller]
    grid = rows.pivot_table(index="manoeuvre", columns="slope_deg", values="score", aggfunc="first", sort=False)
    words = rows.pivot_table(index="manoeuvre", columns="slope_deg", values="verdict", aggfunc="first", sort=False)
    order = [m for m in MANOEUVRES if m in grid.index] + [m for m in grid.index if m not in MANOEUVRES]
    grid, words = grid.loc[order], words.loc[order]
    text = [[f"{int(s)}: {w}" for s, w in zip(g, v)] for g, v in zip(grid.to_numpy(), words.to_numpy())]
    fig = go.Figure(go.Heatmap(z=grid.to_numpy(float), x=[f"{c:g}°" for c in grid.columns], y=list(grid.index),
                               text=text, texttemplate="%{text}", zmin=0, zmax=3, colorscale=SCORE_COLOURS,
                               colorbar=dict(title="score", tickvals=[0, 1, 2, 3])))
    fig.update_layout(xaxis_title="slope (uphill for start and stop_reverse, downhill for stop_forward and step_down)",
                      yaxis_title="manoeuvre", height=320)
    return fig


def worst_pitch(frame: pd.DataFrame) -> go.Figure:
    """The pitch towards the tip [rad] over time [s] of the battery's worst run (``worst_run``), with its
    tipping pitch; ``frame.attrs["series"]`` must hold the runs' samples (``dynamic_battery(series=True)``)."""
    k = worst_run(frame)
    row, series = frame.loc[k], frame.attrs["series"][k]
    fig = go.Figure([go.Scatter(x=series["t"], y=series["pitch"], mode="lines", name="pitch towards the tip"),
                     go.Scatter(x=[series["t"].min(), series["t"].max()], y=[row["tip_pitch"]] * 2, mode="lines",
                                name="tipping pitch", line=dict(dash="dash", color="#d62728"))])
    fig.update_layout(xaxis_title="t [s]", yaxis_title="pitch [rad] (backwards φ0 − φ, forwards γ)", height=360)
    return fig


def worst_chair(frame: pd.DataFrame) -> go.Figure:
    """The chair drawn to scale on its slope at the worst instant of the battery's worst run
    (``robustness.dynamic_stability.worst_instant``: its peak pitch): frame, rear wheel, caster, the
    seated user and the centre of mass of user and frame; titled with the manoeuvre, slope [°],
    controller, time [s] and pitch [rad, °]. A backward run is drawn pitched by φ about the rear axle at
    R·θ; a stop forward by γ about the caster axle at its travel s. ``frame.attrs`` must hold the runs'
    samples and the chair (``dynamic_battery(series=True)``)."""
    k, i = worst_instant(frame)
    row, sample, chair = frame.loc[k], frame.attrs["series"][k].iloc[i], frame.attrs["chair"]
    points, phi0 = chair["points"], chair["phi0"]
    run = frame.attrs["series"][k]
    if "x_r" in run:  # a run in free coordinates (a step down): the rear axle where it is, the ground's profile
        pose = dict(phi=float(sample["phi"]), theta=float(sample["theta"]), axle=(float(sample["x_r"]),
                                                                                 float(sample["y_r"])),
                    ground=run.attrs.get("ground"))
        way = "forward" if sample["phi"] >= phi0 else "back from four wheels down"
        pitch = (f"pitch {sample['pitch']:.3f} rad ({math.degrees(sample['pitch']):.1f}°) {way} "
                 f"(φ = {sample['phi']:.3f} rad)")
        ground = "downhill"
    elif row["manoeuvre"] == "stop_forward":
        pose = dict(phi=phi0 + float(sample["gamma"]), theta=float(sample["theta"]),
                    caster_at=points["caster"][0] + float(sample["s"]))
        pitch = f"pitch γ = {sample['gamma']:.3f} rad ({math.degrees(sample['gamma']):.1f}°) forward"
        ground = "downhill"
    else:
        pose = dict(phi=float(sample["phi"]), theta=float(sample["theta"]))
        pitch = (f"pitch {sample['pitch']:.3f} rad ({math.degrees(sample['pitch']):.1f}°) back from four wheels "
                 f"down (φ = {sample['phi']:.3f} rad)")
        ground = "uphill"
    title = (f"{row['manoeuvre']} on {row['slope_deg']:g}° {ground}, controller {row['controller']}: "
             f"t = {sample['t']:.2f} s, {pitch}")
    return chair_figure(points, phi0, slope=float(row["slope"]), com=chair["com"], title=title, **pose)


def dynamic_page(frame: pd.DataFrame, title_note: str = "") -> Page:
    """The battery ``frame``'s page (DYNAMIC_COLUMNS; with its runs' samples in ``attrs["series"]`` the
    worst run's pitch over time too, and with ``attrs["chair"]`` the chair at that run's worst instant);
    ``title_note``: who and which chair, for the subtitle."""
    page = Page("Dynamic stability: starts and stops at the motor's limit",
                (title_note + "; " if title_note else "") + "scores: "
                + "; ".join(f"{s} {SCORE_MEANINGS[s]}" for s in (3, 2, 1, 0)))
    for controller in dict.fromkeys(frame["controller"]):
        page.chart(f"Scores, controller {controller}", score_map(frame, controller))
    if "series" in frame.attrs and len(frame):
        row = frame.loc[worst_run(frame)]
        page.chart(f"The worst run: {row['controller']}, {row['manoeuvre']} on {row['slope_deg']:g}°",
                   worst_pitch(frame), note=str(row["reason"]))
        if "chair" in frame.attrs:
            page.chart("The chair at the worst run's worst instant", worst_chair(frame),
                       note="at its peak pitch towards the tip (a run whose wheels never lift: at the least load "
                            "on the wheels that would unload); to scale, on its slope; the cross: the centre of "
                            "mass of user and frame")
    page.table("Every run: its score and why", frame, DYNAMIC_COLUMNS, filter_by="controller")
    return page


def write_dynamic(frame: pd.DataFrame, out: str | Path, title_note: str = "") -> dict:
    """Write the battery ``frame`` as dynamic_stability.csv (with dynamic_stability.columns.csv) and its page
    dynamic_stability.html into ``out``, ``title_note`` (who and which chair) in its subtitle; returns the
    paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    plain = frame.copy()
    plain.attrs = {}  # the runs' samples go on the page only, not into the table's files
    csv = write_table(plain, out / "dynamic_stability.csv", DYNAMIC_COLUMNS)
    html = dynamic_page(frame, title_note).write(out / "dynamic_stability.html")
    return {"csv": str(csv), "html": str(html)}
