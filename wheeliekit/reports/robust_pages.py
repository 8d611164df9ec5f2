"""The page of one K tuned over a box of users: the regret map, the per-user table, the
success rates over random users and the φ-sensor offset runs."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import plotly.graph_objects as go

from wheeliekit.files import replacing
from wheeliekit.ocp.robust_tuning import SCENARIO_COLUMNS, RobustTuningResult
from wheeliekit.reports.html import Page

_UNITS = {"J_robust": ("N²·s", SCENARIO_COLUMNS["J_robust"]), "J_own": ("N²·s", SCENARIO_COLUMNS["J_own"]),
          "J_paper": ("N²·s", SCENARIO_COLUMNS["J_paper"]), "regret_pct": ("%", SCENARIO_COLUMNS["regret_pct"]),
          "paper_vs_robust_pct": ("%", SCENARIO_COLUMNS["paper_vs_robust_pct"]),
          "peak_torque_robust": ("N·m", SCENARIO_COLUMNS["peak_torque_robust"]),
          "paper_settled": ("-", SCENARIO_COLUMNS["paper_settled"]),
          "own_success": ("-", SCENARIO_COLUMNS["own_success"])}


def regret_figures(result: RobustTuningResult) -> list[tuple[str, go.Figure]]:
    """Regret [%] against each user's own K, as (caption, figure) panels.

    ``result``: the robust tuning. With one box parameter: regret against it. Otherwise
    the first box parameter is x and the last y; with three or more, one panel per value
    of the second (if it takes at most 6 values, else one panel of all users, regret
    averaged). A panel is a heat map when its x × y grid is complete, else a scatter
    coloured by regret."""
    f = result.to_frame()
    names = list(result.box)
    if len(names) == 1:
        fig = go.Figure(go.Scatter(x=f[names[0]], y=f["regret_pct"], mode="markers+lines"))
        fig.update_layout(xaxis_title=names[0], yaxis_title="regret [%]")
        return [("Regret against each user's own K", fig)]
    x, y = names[0], names[-1]
    rest = [n for n in names if n not in (x, y)]
    groups = f.groupby(rest[0]) if rest and f[rest[0]].nunique() <= 6 else [("all users", f)]
    panels = []
    for value, sub in groups:
        grid = sub.pivot_table(index=y, columns=x, values="regret_pct", aggfunc="mean")
        if grid.isna().to_numpy().any() or len(grid) < 2 or len(grid.columns) < 2:
            fig = go.Figure(go.Scatter(x=sub[x], y=sub[y], mode="markers", marker=dict(
                color=sub["regret_pct"], colorscale="Viridis", size=12, colorbar=dict(title="regret [%]"))))
        else:
            fig = go.Figure(go.Heatmap(x=grid.columns, y=grid.index, z=grid.to_numpy(), colorscale="Viridis",
                                       colorbar=dict(title="regret [%]"), text=grid.round(1).to_numpy(),
                                       texttemplate="%{text}"))
        fig.update_layout(xaxis_title=x, yaxis_title=y, height=380, margin=dict(l=70, r=20, t=20, b=50))
        label = f"{rest[0]} = {value:g}" if rest and not isinstance(value, str) else str(value)
        panels.append((f"Regret [%], {label}", fig))
    return panels


STUDY_COLUMNS = {"table": ("-", "the table of this page"), "came_from": ("-", "what computed it here"),
                 "shipped_study": ("-", "the shipped study that gives it in full (`wheeliekit studies`)"),
                 "full_run": ("-", "the command that runs it in full"),
                 "in_full": ("-", "what the full run computes")}


def robust_tuning_page(result: RobustTuningResult, population: dict | None = None,
                       sensor: dict | None = None, studies: list[dict] | None = None) -> Page:
    """The page of one K tuned over a box of users: the regret panels and the per-user
    table.

    ``result``: the robust tuning; ``population``: success rates over random users (the
    PopulationRun's ``to_dict()``: its ``rows`` with ``success_rate`` [%]; None: no
    table); ``sensor``: the φ-sensor offset runs (a SensorErrorStudy's ``to_dict()``:
    ``runs``, ``tolerated_offset`` [rad] per law and ``speed_max`` [m/s]; None: no
    section); ``studies``: one row per table (STUDY_COLUMNS): where it came from and its
    shipped study."""
    source = {r["table"]: r for r in studies or []}

    def came_from(table: str) -> str:
        r = source.get(table)
        return f" Source: {r['came_from']}; in full: `{r['full_run']}` ({r['in_full']})." if r else ""

    page = Page(f"One K for {len(result.scenarios)} users ({result.objective} effort)",
                f"{result.message}; K = {', '.join(f'{k:.5g}' for k in result.K)}; J_mean = {result.J_mean:.1f}, "
                f"J_worst = {result.J_worst:.1f} N²·s (paper's K: {result.J_mean_paper:.1f} / "
                f"{result.J_worst_paper:.1f}); regret max {result.regret_max:.2f} %")
    page.figures("The price of robustness: each user's effort with the robust K against its own tuned K",
                 regret_figures(result))
    page.table("Per user", result.to_frame(), _UNITS,
               note=f"The paper's K meets the same constraints on {result.paper_settled} of "
                    f"{len(result.scenarios)} users." + came_from("per user"))
    if population:
        page.table("Success over random users (batch simulator, paper §5.3 run)", pd.DataFrame(population["rows"]),
                   {"success_rate": ("%", "users whose run succeeded")}, note=came_from("success").strip())
    if sensor:
        runs = pd.DataFrame(sensor["runs"])
        fig = go.Figure()
        for law, sub in runs[runs["gain_scale"] == 1.0].groupby("law"):
            sub = sub.sort_values("offset")
            fig.add_trace(go.Scatter(x=sub["offset"], y=sub["final_speed"], mode="lines+markers", name=law))
        fig.update_layout(xaxis_title="φ-sensor offset δ [rad]", yaxis_title="steady speed R·θ̇(tf) [m/s]")
        page.chart("φ-sensor offset: the lean settles, the chair drifts", fig,
                   note="δ > 0 rolls the chair backward (θ̇ < 0; θ > 0 is forward), δ < 0 forward. Without "
                        "rolling resistance (f_w = 0, the presets' value) the lean settles to 0 and the speed to "
                        "−K_φ·δ / K_θ̇; with f_w > 0 the upper body leans into the roll, sin φ = τ_ss / (Mc·g·l) "
                        "with τ_ss = f_w·(Mc + Mr)·g·R, and θ̇ = −(K_φ·(φ + δ) + τ_ss) / K_θ̇ "
                        "(robustness.sensor_error.steady_state). "
                        f"Tolerated |δ| [rad] (no fall, touchdown, unsettled lean or drift above "
                        f"{sensor['speed_max']} m/s): " + ", ".join(f"{k} {v:g}" for k, v in
                                                                    sensor["tolerated_offset"].items()))
        page.table("φ-sensor offset runs", runs, {k: v for k, v in {
            "offset": ("rad", ""), "final_phi": ("rad", ""), "final_dtheta": ("rad/s", ""),
            "final_speed": ("m/s", ""), "predicted_dtheta": ("rad/s", "−K_φ·δ / K_θ̇ (f_w = 0)"),
            "peak_torque": ("N·m", ""), "liftoff_s": ("s", "")}.items()}, filter_by="law",
            note=came_from("sensor").strip())
    if studies:
        page.table("Shipped studies behind these tables", pd.DataFrame(studies)[list(STUDY_COLUMNS)],
                   STUDY_COLUMNS, note="Each runs, resumes and exports like any study (docs/how-to/sweeps.md).")
    page.parameters("Options", result.options)
    return page


def write_robust_tuning(result: RobustTuningResult, out: Path, population=None, sensor=None,
                        studies: list[dict] | None = None) -> dict:
    """robust_tuning.html and scenarios.csv in ``out``; returns {name: path}.

    ``result``, ``population``, ``sensor`` and ``studies`` as robust_tuning_page; the
    paths are returned as text under ``page`` and ``scenarios``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    csv = out / "scenarios.csv"
    with replacing(csv) as partial:
        result.to_frame().to_csv(partial, index=False)
    html = robust_tuning_page(result, population, sensor, studies).write(out / "robust_tuning.html")
    return {"page": str(html), "scenarios": str(csv)}
