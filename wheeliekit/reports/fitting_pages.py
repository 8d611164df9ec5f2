"""The fitting design table as CSV and an HTML heat map (users × offsets)."""

from __future__ import annotations

from pathlib import Path

import plotly.graph_objects as go

from wheeliekit.reports.html import Page
from wheeliekit.reports.tables import write_table
from wheeliekit.robustness.fitting import FITTING_COLUMNS, RANGE_COLUMNS, FittingTable, failing_criteria


OFFSET_AXIS = "shoulder–axle offset [m]"
USER_AXIS = "user: stature / mass (BMI)"


def users_by_offsets(f, column: str):
    """The fitting frame ``f``'s ``column`` as a users × offsets [m] table of floats, users in its order."""
    return f.pivot_table(index="user", columns="offset", values=column, aggfunc="first", sort=False).astype(float)


def _mark_recommended(fig: go.Figure, ranges) -> None:
    """Mark each user's recommended offset on a users × offsets heat map ``fig`` (from ``ranges``)."""
    r = ranges.dropna(subset=["recommended_offset"])
    fig.add_trace(go.Scatter(x=r["recommended_offset"], y=r["user"], mode="markers", name="recommended offset",
                             marker={"symbol": "circle-open", "size": 22, "color": "black", "line": {"width": 2}},
                             showlegend=False, hovertemplate="recommended offset %{x} m<extra>%{y}</extra>"))


def range_sentences(ranges) -> list[str]:
    """One sentence per user of a fitting table's ``ranges`` (RANGE_COLUMNS): the range [m], what ends each
    side (a side at the grid's edge says so: the range may go on) and the recommended offset [m]."""
    out = []
    for r in ranges.itertuples(index=False):
        if not r.n_ok:
            out.append(f"{r.user}: no offset of the grid meets all criteria.")
            continue
        low = ("the grid's edge (the range may go lower: widen --offsets)" if r.low_at_grid_edge
               else f"{r.limit_low_by}")
        high = ("the grid's edge (the range may go higher: widen --offsets)" if r.high_at_grid_edge
                else f"{r.limit_high_by}")
        if r.n_ok == 1:
            out.append(f"{r.user}: only {r.offset_min:+.3f} m fits — no tolerance: the grid's next offsets either "
                       f"side fail ({low} below, {high} above), so an axle set a little off this position does "
                       f"not fit.")
            continue
        out.append(f"{r.user}: {r.offset_min:+.3f} m to {r.offset_max:+.3f} m (tolerance {r.tolerance_m:.3f} m), "
                   f"limited below by {low} and above by {high}; recommended offset {r.recommended_offset:+.3f} m.")
    return out


# each criterion the combined verdict is made of, in the order of FITTING_COLUMNS
CRITERIA = {"torque_ok": "Lift-off torque within the motor's limit", "ocp_feasible": "Bounded lift-off feasible",
            "margin_ok": "Static rearward margin", "stability_ok": "Rearward tipping angle",
            "ramp_ok": "Ramp held up and down", "curb_ok": "Curb mounted by the whole chair",
            "dynamic_ok": "Dynamic stability scores (start, stops at the motor's limit)"}


def _criterion_map(f, column: str) -> go.Figure:
    """A users × offsets heat map of one criterion (green: met); offsets in m as the main map."""
    grid = users_by_offsets(f, column)
    fig = go.Figure(go.Heatmap(z=grid.to_numpy(), x=list(grid.columns), y=list(grid.index), zmin=0, zmax=1,
                               colorscale=[[0, "#e8a0a0"], [1, "#8fd19e"]], showscale=False))
    fig.update_layout(xaxis_title=OFFSET_AXIS, yaxis_title=USER_AXIS,
                      height=max(220, 40 * len(grid) + 140))
    return fig


def _with_colour_bar(rows: int) -> int:
    """A users × offsets heat map's height [px] for ``rows`` users when it draws a colour bar: plotly.js
    needs room for the bar's length (at 220 px with one user, plotly 6 fails 'axis scaling')."""
    return max(320, 40 * rows + 160)


PROBABILITIES = {"p_torque_ok": "Probability that τ_nf is within the motor's limit",
                 "p_margin_ok": "Probability that the rearward margin holds",
                 "p_stability_ok": "Probability that the rearward tipping angle holds"}


def _probability_map(f, column: str) -> go.Figure:
    """A users × offsets heat map of a verdict's probability [-] (with an uncertainty), in %."""
    grid = users_by_offsets(f, column)
    fig = go.Figure(go.Heatmap(z=grid.to_numpy() * 100.0, x=list(grid.columns), y=list(grid.index), zmin=0,
                               zmax=100, colorscale=[[0, "#e8a0a0"], [0.5, "#f3e3a0"], [1, "#8fd19e"]],
                               text=(grid * 100.0).round(0).to_numpy(), texttemplate="%{text}",
                               colorbar={"title": "%"}))
    fig.update_layout(xaxis_title=f"{OFFSET_AXIS} (cell: probability, %)", yaxis_title=USER_AXIS,
                      height=_with_colour_bar(len(grid)))
    return fig


def _angle_map(f, column: str, required: float | None) -> go.Figure:
    """A users × offsets heat map of a tipping angle ``column`` [°], each cell's value written in it; with
    ``required`` [°] the colour scale turns from red to green at the required angle."""
    grid = users_by_offsets(f, column)
    z = grid.to_numpy()
    low, high = float(min(z.min(), required if required is not None else z.min())), float(z.max())
    scale = "Viridis"
    if required is not None and high > low:
        cut = min(max((required - low) / (high - low), 0.0), 1.0)
        scale = ([[0, "#c94c4c"], [cut, "#eab0b0"], [cut, "#cfe8c4"], [1, "#4c9a5e"]] if cut < 1
                 else [[0, "#c94c4c"], [1, "#eab0b0"]])  # a sharp step at the required angle
    fig = go.Figure(go.Heatmap(z=z, x=list(grid.columns), y=list(grid.index), zmin=low, zmax=high,
                               colorscale=scale, text=grid.round(1).to_numpy(), texttemplate="%{text}",
                               colorbar={"title": "°"}))
    fig.update_layout(xaxis_title=f"{OFFSET_AXIS} (cell: angle, °)", yaxis_title=USER_AXIS,
                      height=_with_colour_bar(len(grid)))
    return fig


# the columns of the page's row table (the rest are in fitting.csv): who, where, the verdict and why, and
# the numbers the criteria are made of
KEY_COLUMNS = ("user", "offset", "ok", "fails", "tau_liftoff", "margin", "rear_stability_deg", "max_ramp_deg",
               "casters_over_m", "max_curb_m", "dynamic_rear_score", "dynamic_forward_score")
SEARCHED_ONLY = ("casters_over_m", "max_curb_m", "max_ramp_deg", "dynamic_rear_score",
                 "dynamic_forward_score")  # empty unless the curbs, ramps, dynamic battery were run


def key_rows(f):
    """The page's row table of a fitting frame ``f``: KEY_COLUMNS, ``fails`` the criteria failing in each
    row (as limit_low_by names them; empty when ok), the curb limits only when searched."""
    rows = f.assign(fails=[failing_criteria(r) for _, r in f.iterrows()])
    columns = [c for c in KEY_COLUMNS if c in rows and not (c in SEARCHED_ONLY and rows[c].isna().all())]
    return rows[columns]


def fitting_page(table: FittingTable) -> Page:
    """The fitting table's page for ``table``: which shoulder–axle offsets [m] fit each user (heat map with
    τ_nf [N·m]; users labelled by stature, mass and BMI), the ranges with what ends each side and the
    recommended offset."""
    f = table.frame
    grid, tau = users_by_offsets(f, "ok"), users_by_offsets(f, "tau_liftoff")
    fig = go.Figure(go.Heatmap(z=grid.to_numpy(), x=list(grid.columns), y=list(grid.index),
                               text=tau.round(1).to_numpy(), texttemplate="%{text}",
                               colorscale=[[0, "#e8a0a0"], [1, "#8fd19e"]], showscale=False))
    fig.update_layout(xaxis_title=f"{OFFSET_AXIS} (cell: lift-off torque, N·m)",
                      yaxis_title=USER_AXIS, height=max(320, 60 * len(grid) + 160))
    _mark_recommended(fig, table.ranges)
    basis = f": {table.rear_stability_basis}" if table.rear_stability_basis else ""
    stability = f"; minimum rearward tipping angle {table.min_rear_stability:.3g}°{basis}"
    ramp = f"; a {table.min_ramp:g}° ramp held up and down" if table.min_ramp is not None else ""
    if table.min_curb is not None:
        ramp += f"; a {table.min_curb:g} m curb mounted by the whole chair from {table.approach_distance:g} m"
    page = Page("Wheelchair fitting: where to put the rear axle",
                f"motor limit {table.torque_max:g} N·m; required static rearward margin {table.margin:g} m"
                f"{stability}{ramp}; green: τ_nf within the limit, the bounded minimum-effort lift-off feasible, "
                "the margin met and the rearward tipping angle at least the minimum"
                + (" and the ramp held" if ramp else "")
                + "; every row also gives the chair's static tipping angles (platform, brakes on)"
                + ("" if f["max_ramp_deg"].isna().all() else
                   " and the steepest ramps the wheelie holds (the paper's gains within the motor's limit, 0.5 m/s)"))
    page.text("Range of offsets per user (limit_low_by, limit_high_by: what ends each side)",
              range_sentences(table.ranges))
    page.chart("Offsets that meet all criteria (green; circled: the recommended offset)", fig)
    for column, meaning in CRITERIA.items():
        if column in f:
            page.chart(f"{meaning} ({column}; green: met)", _criterion_map(f, column))
    for column, meaning in (("rear_stability_deg", "Rearward tipping angle"),
                            ("forward_stability_deg", "Forward tipping angle")):
        required = table.min_rear_stability if column == "rear_stability_deg" else None
        note = (f"the occupied chair's static tipping angle, brakes on; the rearward one must reach "
                f"{table.min_rear_stability:.3g}° (red below, green above)" if required is not None
                else "the occupied chair's static tipping angle, brakes on (not a criterion)")
        page.chart(f"{meaning} ({column}, °)", _angle_map(f, column, required), note=note)
    for column, meaning in PROBABILITIES.items():
        if column in f:
            page.chart(f"{meaning} ({column}, first order)", _probability_map(f, column))
    page.table("Range of offsets per user", table.ranges, RANGE_COLUMNS, one_line=True)
    units = {**FITTING_COLUMNS, "fails": ("-", "the criteria failing in this row (motor, lift-off, margin, "
                                                "tipping, ramp, curb, dynamic); empty when ok")}
    page.table("Every user × offset: the verdict and what it is made of", key_rows(f), units, filter_by="user",
               one_line=True, note="every column of every row, with the criteria and any probabilities, is in "
                                   "fitting.csv (its dictionary: fitting.columns.csv)")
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
