"""The page and files of the self-balancing chair's start-and-stop battery (robustness.dynamic_balance):
the 0–3 scores per controller × mode and slope, coloured, the margins, and the worst run's pitch."""

from __future__ import annotations

from pathlib import Path

import plotly.graph_objects as go

from wheeliekit import files
from wheeliekit.reports.html import Page
from wheeliekit.reports.json_text import dumps
from wheeliekit.reports.tables import write_table
from wheeliekit.robustness.dynamic_balance import (BALANCE_BATTERY_COLUMNS, PITCH_BAND, T_START, T_STOP, Battery,
                                                   score_table)

SCORE_COLOURS = {0: "#d73027", 1: "#fc8d59", 2: "#fee08b", 3: "#1a9850"}  # tip … no lift
_ROW_CLASS = {3: "within", 2: "explained", 1: "explained", 0: "differs"}  # the page's row colours


def _score_chart(wide) -> go.Figure:
    slopes = [c for c in wide.columns if c.endswith("°")]
    labels = [f"{c} / {m}" for c, m in zip(wide["controller"], wide["mode"])]
    z = wide[slopes].to_numpy().tolist()  # plain lists: the scores readable in the page's JSON
    scale = [[k / 3, SCORE_COLOURS[k]] for k in range(4)]
    fig = go.Figure(go.Heatmap(z=z, x=slopes, y=labels, zmin=0, zmax=3, colorscale=scale, text=z,
                               texttemplate="%{text}", name="score",
                               colorbar=dict(title="score", tickvals=[0, 1, 2, 3])))
    fig.update_layout(height=120 + 28 * len(labels), margin=dict(l=140, r=20, t=20, b=50),
                      xaxis_title="slope, uphill", yaxis=dict(autorange="reversed", title="controller / mode"))
    return fig


def _pitch_chart(battery: Battery, key) -> go.Figure:
    run = battery.runs[key]
    f = run.frame
    fall = float(battery.table["fall_pitch_rad"].iloc[0])
    fig = go.Figure()
    fig.add_trace(go.Scatter(x=f["t"], y=f["theta3"], mode="lines", name="θ3, chassis pitch"))
    for level, name in ((PITCH_BAND, f"±{PITCH_BAND} rad band"), (fall, f"±{fall:g} rad fall pitch")):
        for sign in (1, -1):
            fig.add_trace(go.Scatter(x=[0, float(f["t"].iloc[-1])], y=[sign * level] * 2, mode="lines",
                                     line=dict(dash="dash" if level == PITCH_BAND else "dot"),
                                     name=name, showlegend=sign == 1))
    for t, text in ((T_START, "command to full speed"), (T_STOP, "command to zero")):
        fig.add_vline(x=t, line_dash="dot", annotation_text=text)
    fig.update_layout(height=420, margin=dict(l=70, r=20, t=30, b=50), xaxis_title="t [s]",
                      yaxis_title="θ3 [rad]")
    return fig


def dynamic_balance_page(battery: Battery) -> Page:
    """The battery's page: the score table (controller × mode rows, one column per slope, rows coloured by
    their worst score) and its heat map, the margins table and the pitch of the worst run over time.

    ``battery``: the scored runs (robustness.dynamic_balance.run_battery)."""
    table = battery.table
    wide = score_table(table)
    wide["row"] = [_ROW_CLASS[int(s)] for s in wide["worst"]]
    page = Page("Self-balancing chair: start and stop on slopes",
                "A command to full speed and back to zero on each slope, in each mode, for each controller; "
                "scored 3 no lift, 2 a transient lift, 1 a lift that persists or needs help, 0 a tip "
                "(ISO 7176-2's scale read for a two-wheeled chair)")
    page.table("Scores: controller × mode by slope", wide.drop(columns="row").assign(row=wide["row"]),
               units={"worst": ("0–3", "the row's lowest score"), "row": ("-", "the row's colour: within (all 3), "
                                                                         "explained (1–2), differs (a tip)")},
               note=BALANCE_BATTERY_COLUMNS["score"][1], row_class="row", one_line=True)
    page.chart("Scores (0 tip … 3 no lift)", _score_chart(wide))
    margins = table.drop(columns=["reason"]).assign(reason=table["reason"])
    page.table("Margins of every run", margins, units=BALANCE_BATTERY_COLUMNS, filter_by="mode")
    key = battery.worst()
    row = table[(table["controller"] == key[0]) & (table["mode"] == key[1]) & (table["slope_deg"] == key[2])].iloc[0]
    page.chart(f"Worst run: {key[0]} in {key[1]} on {key[2]:g}° — score {int(row['score'])}",
               _pitch_chart(battery, key), note=str(row["reason"]))
    page.text("What the model leaves out", [
        "ISO 7176-2 tips a real chair on a test plane: tyre compliance, the casters' swivel and the anti-tippers' "
        "geometry decide its lifts. The model has rigid wheels on a rigid slope (the slope enters as a force, "
        "eq 4.42), no casters and no anti-tip stops; a lift here is the chassis pitching beyond the band, "
        "not a wheel leaving the ground (the normal forces come from the model's vertical force balance)."])
    return page


def write_dynamic_balance(battery: Battery, out: str | Path) -> dict:
    """dynamic_balance.csv (+ Parquet and the column dictionary), dynamic_balance.json and dynamic_balance.html
    in ``out``. ``battery``: the scored runs; returns the paths as text under ``csv``, ``json`` and ``html``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    csv = write_table(battery.table, out / "dynamic_balance.csv", BALANCE_BATTERY_COLUMNS)
    payload = out / "dynamic_balance.json"
    files.write_text(payload, dumps({"rows": battery.table.to_dict(orient="records")}) + "\n")
    html = dynamic_balance_page(battery).write(out / "dynamic_balance.html")
    return {"csv": str(csv), "json": str(payload), "html": str(html)}
