"""Pages and files of the user-assisted lift-off (the trunk model): the two-phase pattern, the
animated chair with its moving trunk, and the design table with and without the trunk motion."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from wheeliekit.ocp.trunk_liftoff import TRUNK_TRAJECTORY_COLUMNS, TrunkLiftoffResult
from wheeliekit.params.trunk import TrunkParams
from wheeliekit.reports.chair_drawing import chair_animation
from wheeliekit.reports.liftoff_pages import user_and_chair
from wheeliekit.reports.html import Page
from wheeliekit.reports.tables import write_table
from wheeliekit.robustness.trunk_fitting import DESIGN_COLUMNS, TrunkDesignTable

_PLOTTED = (("phi", "psi"), ("tau",), ("tau_h", "tau_backrest"), ("N_f",))
SUMMARY_COLUMNS = {"quantity": ("-", "what"), "unit": ("-", "its unit"),
                   "trunk": ("-", "with the trunk moving"), "locked": ("-", "trunk locked (today's rigid body)")}


def _pattern_figure(traj: pd.DataFrame) -> go.Figure:
    fig = make_subplots(rows=len(_PLOTTED), cols=1, shared_xaxes=True, vertical_spacing=0.04)
    for i, cols in enumerate(_PLOTTED, start=1):
        for c in cols:
            fig.add_trace(go.Scatter(x=traj["t"], y=traj[c], mode="lines", name=c), row=i, col=1)
        unit = TRUNK_TRAJECTORY_COLUMNS[cols[0]][0]
        fig.update_yaxes(title_text=f"{', '.join(cols)} [{unit}]", row=i, col=1)
        fig.add_vline(x=0.0, line=dict(color="#999", dash="dot"), row=i, col=1)
    fig.update_xaxes(title_text="t from lift-off [s] (phase 1 < 0)", row=len(_PLOTTED), col=1)
    fig.update_layout(height=820, margin=dict(l=80, r=20, t=20, b=50))
    return fig


def trunk_summary(result: TrunkLiftoffResult, locked: TrunkLiftoffResult | None = None) -> pd.DataFrame:
    """The numbers with the trunk moving beside the locked trunk's (NaN where a solve failed).

    ``result``: the solve with the trunk moving; ``locked``: the same lift-off with the
    trunk locked (None: its column all NaN). Columns ``quantity``, ``unit``, ``trunk``
    and ``locked`` (SUMMARY_COLUMNS), a last row with the ψ range used [rad]."""
    rows = [("J (motor ∫τ²)", "N²·s", "J"), ("peak motor torque", "N·m", "peak_torque"),
            ("peak hip torque", "N·m", "peak_hip_torque"), ("J_hip (the user's ∫τ_h²)", "N²·s", "J_hip"),
            ("hip work (∫τ_h·ψ̇)", "J", "hip_work"), ("peak hip torque rate", "N·m/s", "peak_hip_rate"),
            ("hip torque step at lift-off", "N·m", "hip_jump_at_liftoff"),
            ("peak backrest push", "N·m", "peak_backrest_torque"),
            ("trunk starts before lift-off", "s", "trunk_start_s"), ("phase 1 (before lift-off)", "s", "lead_time"),
            ("lift-off to balance", "s", "t_final"), ("rise time", "s", "rise_time"),
            ("wheel angle at balance", "rad", "wheel_angle_final")]

    def value(r, key):
        return float(getattr(r, key)) if r is not None and r.success else float("nan")

    out = [{"quantity": q, "unit": u, "trunk": value(result, k), "locked": value(locked, k)} for q, u, k in rows]
    lo, hi = result.psi_range_used if result.success else (np.nan, np.nan)
    out += [{"quantity": "ψ range used", "unit": "rad", "trunk": f"{lo:.3f} … {hi:.3f}", "locked": "0"}]
    return pd.DataFrame(out)


def trunk_liftoff_page(result: TrunkLiftoffResult, drawing: dict | None = None,
                       locked: TrunkLiftoffResult | None = None,
                       title: str = "User-assisted lift-off (trunk and motor)", params=None) -> Page:
    """The two-phase pattern, the animated chair, the numbers beside the locked trunk, the user and
    chair it was computed for (``params``, WheelieParams), the limits.

    ``result``: the two-phase solve (a failed one's page shows its last iterate);
    ``drawing``: the chair's points (models.trunk.compose_trunk(...).points; None: no
    animation); ``locked``: the locked trunk's solve, beside it in the summary;
    ``title``: the page's heading."""
    traj = result.trajectory
    limits = result.limits
    head = (f"{result.method}, N = {result.nodes} (phase 1: {result.nodes_phase1}); objective "
            f"{result.options['objective']} (hip weight {result.options['hip_weight']:g}); "
            f"|τ_h| ≤ {limits['hip_torque_max']:g} N·m, "
            + (f"|dτ_h/dt| ≤ {limits['hip_rate_max']:g} N·m/s" if limits.get("hip_rate_max") else "no hip rate bound")
            + f", ψ in "
            f"[{limits['psi_min']:g}, {limits['psi_max']:g}] rad (backrest at ψ_min)")
    if result.success:
        page = Page(title, f"{head}; solved: {result.message}; J = {result.J:.1f} N²·s, peak "
                           f"{result.peak_torque:.1f} N·m")
        page.chart("Pattern: frame φ and trunk ψ, motor τ, hip τ_h and backrest, casters' N_f", _pattern_figure(traj))
        if drawing is not None:
            page.chart("The chair and its user (press play)",
                       chair_animation(drawing, result.phi0, traj["t"], traj["phi"], traj["theta"], traj["psi"],
                                       phase=traj["phase"]),
                       note="rear wheel, caster, frame (blue), lower body (red) and trunk (orange) at ψ(t)")
        page.table("With the trunk moving, beside it locked", trunk_summary(result, locked), SUMMARY_COLUMNS)
    else:
        page = Page(f"{title}: the solve failed", f"{head}; NO SOLUTION after {result.iterations} "
                    f"iterations: {result.message}. The curves are IPOPT's last iterate, not a lift-off.")
        page.chart("Last iterate of the failed solve (not a solution)", _pattern_figure(traj))
    if params is not None:
        page.table("Computed for this user and chair", user_and_chair(params))
    described = TrunkParams(**limits).describe().drop(columns="name")
    described.insert(0, "name", list(limits))
    page.table("The user's limits (assumed unless a source is given)", described)
    page.parameters("Two-body coefficients (models/trunk.py)",
                    {k: v for k, v in result.params.items() if k != "rigid"})
    page.parameters("Options", result.options)
    return page


def write_trunk_liftoff(result: TrunkLiftoffResult, out: str | Path, drawing: dict | None = None,
                        locked: TrunkLiftoffResult | None = None, params=None) -> dict:
    """trajectory.csv (+ column dictionary) and liftoff.html in ``out``; a failed solve writes
    last_iterate.csv instead and removes an earlier run's trajectory (as write_liftoff).

    ``result``, ``drawing``, ``locked`` and ``params`` as trunk_liftoff_page; returns
    the paths as text under ``trajectory_csv`` (or ``last_iterate_csv``) and
    ``html``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    stem, other = ("trajectory", "last_iterate") if result.success else ("last_iterate", "trajectory")
    for stale in (f"{other}.csv", f"{other}.columns.csv", f"{other}.parquet"):
        (out / stale).unlink(missing_ok=True)
    columns = TRUNK_TRAJECTORY_COLUMNS if result.success else {
        k: (u, f"{m} (last iterate of a failed solve)") for k, (u, m) in TRUNK_TRAJECTORY_COLUMNS.items()}
    csv = write_table(result.trajectory, out / f"{stem}.csv", columns)
    html = trunk_liftoff_page(result, drawing, locked, params=params).write(out / "liftoff.html")
    return {f"{stem}_csv": str(csv), "html": str(html)}


def trunk_fitting_page(table: TrunkDesignTable) -> Page:
    """Peak motor torque and effort against the hip-torque bound, per offset, beside the locked trunk.

    ``table``: the design table (its rows per user × offset × hip bound, the motor limit
    [N·m] and the TrunkParams swept)."""
    f = table.frame
    fig = make_subplots(rows=1, cols=2, subplot_titles=("peak motor torque [N·m]", "motor effort J [N²·s]"))
    colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22"]
    for i, ((user, offset), g) in enumerate(f.groupby(["user", "offset"], sort=False)):
        colour = colours[i % len(colours)]
        name = f"{user}, offset {offset * 100:g} cm"
        for col, (y, rigid) in enumerate((("peak_torque", "peak_rigid"), ("J", "J_rigid")), start=1):
            fig.add_trace(go.Scatter(x=g["hip_torque_max"], y=g[y], mode="lines+markers", name=name,
                                     legendgroup=name, showlegend=col == 1, line=dict(color=colour)), row=1, col=col)
            fig.add_trace(go.Scatter(x=g["hip_torque_max"], y=g[rigid], mode="lines", name=f"{name}, locked",
                                     legendgroup=name, showlegend=False, line=dict(color=colour, dash="dash")),
                          row=1, col=col)
    fig.update_xaxes(title_text="user's hip torque bound [N·m]")
    fig.update_layout(height=460, margin=dict(l=60, r=20, t=40, b=50))
    motor = "" if table.torque_max is None else f"; motor limit {table.torque_max:g} N·m"
    page = Page("Motor size with and without the trunk motion",
                f"objective {table.objective}{motor}; dashed: trunk locked (today's rigid body); "
                f"backrest at ψ_min = {table.limits['psi_min']:g} rad, ψ_max = {table.limits['psi_max']:g} rad")
    page.chart("Against the user's hip torque", fig)
    page.table("Peak motor torque per offset [N·m]", table.motor_sizes())
    page.table("Every user × offset × hip bound", f, DESIGN_COLUMNS)
    return page


def write_trunk_fitting(table: TrunkDesignTable, out: str | Path) -> dict:
    """trunk_fitting.csv (+ column dictionary) and trunk_fitting.html in ``out``.

    ``table``: the design table (as trunk_fitting_page); returns the paths as text under
    ``trunk_fitting_csv`` and ``trunk_html``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    csv = write_table(table.frame, out / "trunk_fitting.csv", DESIGN_COLUMNS)
    html = trunk_fitting_page(table).write(out / "trunk_fitting.html")
    return {"trunk_fitting_csv": str(csv), "trunk_html": str(html)}
