"""The fitting design table as CSV and an HTML heat map (users × offsets)."""

from __future__ import annotations

from pathlib import Path

import plotly.graph_objects as go

from wheeliekit.reports.html import Page
from wheeliekit.reports.tables import write_table
from wheeliekit.robustness.fitting import FITTING_COLUMNS, RANGE_COLUMNS, FittingTable


# each criterion the combined verdict is made of, in the order of FITTING_COLUMNS
CRITERIA = {"torque_ok": "Lift-off torque within the motor's limit", "ocp_feasible": "Bounded lift-off feasible",
            "margin_ok": "Static rearward margin", "stability_ok": "Rearward tipping angle",
            "ramp_ok": "Ramp held up and down", "curb_ok": "Curb mounted"}


def _criterion_map(f, column: str) -> go.Figure:
    """A users × offsets heat map of one criterion (green: met); axis in cm as the main map."""
    grid = f.pivot_table(index="user", columns="offset", values=column, aggfunc="first", sort=False).astype(float)
    fig = go.Figure(go.Heatmap(z=grid.to_numpy(), x=grid.columns * 100.0, y=list(grid.index), zmin=0, zmax=1,
                               colorscale=[[0, "#e8a0a0"], [1, "#8fd19e"]], showscale=False))
    fig.update_layout(xaxis_title="shoulder–axle offset [cm]", yaxis_title="user",
                      height=max(220, 40 * len(grid) + 140))
    return fig


PROBABILITIES = {"p_torque_ok": "Probability that τ_nf is within the motor's limit",
                 "p_margin_ok": "Probability that the rearward margin holds",
                 "p_stability_ok": "Probability that the rearward tipping angle holds"}


def _probability_map(f, column: str) -> go.Figure:
    """A users × offsets heat map of a verdict's probability [-] (with an uncertainty), in %."""
    grid = f.pivot_table(index="user", columns="offset", values=column, aggfunc="first", sort=False).astype(float)
    fig = go.Figure(go.Heatmap(z=grid.to_numpy() * 100.0, x=grid.columns * 100.0, y=list(grid.index), zmin=0,
                               zmax=100, colorscale=[[0, "#e8a0a0"], [0.5, "#f3e3a0"], [1, "#8fd19e"]],
                               text=(grid * 100.0).round(0).to_numpy(), texttemplate="%{text}",
                               colorbar={"title": "%"}))
    fig.update_layout(xaxis_title="shoulder–axle offset [cm] (cell: probability, %)", yaxis_title="user",
                      height=max(220, 40 * len(grid) + 140))
    return fig


def fitting_page(table: FittingTable) -> Page:
    """The fitting table's page: which shoulder–axle offsets fit each user (heat map with τ_nf [N·m]) and the
    ranges."""
    f = table.frame
    grid = f.pivot_table(index="user", columns="offset", values="ok", aggfunc="first", sort=False).astype(float)
    tau = f.pivot_table(index="user", columns="offset", values="tau_liftoff", aggfunc="first", sort=False)
    fig = go.Figure(go.Heatmap(z=grid.to_numpy(), x=grid.columns * 100.0, y=list(grid.index),
                               text=tau.round(1).to_numpy(), texttemplate="%{text}",
                               colorscale=[[0, "#e8a0a0"], [1, "#8fd19e"]], showscale=False))
    fig.update_layout(xaxis_title="shoulder–axle offset [cm] (cell: lift-off torque, N·m)",
                      yaxis_title="user", height=max(320, 60 * len(grid) + 160))
    stability = (f"; minimum rearward tipping angle {table.min_rear_stability:g}°"
                 if table.min_rear_stability is not None else "")
    ramp = f"; a {table.min_ramp:g}° ramp held up and down" if table.min_ramp is not None else ""
    if table.min_curb is not None:
        ramp += f"; a {table.min_curb:g} m curb mounted from {table.approach_distance:g} m"
    page = Page("Wheelchair fitting: where to put the rear axle",
                f"motor limit {table.torque_max:g} N·m; required static rearward margin {table.margin:g} m"
                f"{stability}{ramp}; green: τ_nf within the limit, the bounded minimum-effort lift-off feasible, "
                "the margin met" + (" and the rearward tipping angle at least the minimum" if stability else "")
                + (" and the ramp held" if ramp else "")
                + "; every row also gives the chair's static tipping angles (platform, brakes on) and the "
                "steepest ramps the wheelie holds (the paper's gains within the motor's limit, 0.5 m/s)")
    page.chart("Offsets that meet all criteria (green)", fig)
    for column, meaning in CRITERIA.items():
        if column in f:
            page.chart(f"{meaning} ({column}; green: met)", _criterion_map(f, column))
    for column, meaning in PROBABILITIES.items():
        if column in f:
            page.chart(f"{meaning} ({column}, first order)", _probability_map(f, column))
    page.table("Range of offsets per user", table.ranges, RANGE_COLUMNS)
    page.table("Every user × offset", f, FITTING_COLUMNS)
    return page


def write_fitting(table: FittingTable, out: str | Path) -> dict:
    """Write the fitting table, its ranges (CSV with column dictionaries) and its page into ``out``; returns
    the paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    csv = write_table(table.frame, out / "fitting.csv", FITTING_COLUMNS)
    ranges = write_table(table.ranges, out / "fitting_ranges.csv", RANGE_COLUMNS)
    html = fitting_page(table).write(out / "fitting.html")
    return {"fitting_csv": str(csv), "ranges_csv": str(ranges), "html": str(html)}
