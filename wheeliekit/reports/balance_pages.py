"""HTML pages of the self-balancing chair: one closed-loop run; the designs beside the thesis."""

from __future__ import annotations

import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from wheeliekit.reports.html import Page
from wheeliekit.sim.balance import BALANCE_COLUMNS, BalanceRun

_PANELS = (("v", "v_ref"), ("omega", "omega_ref"), ("theta3", "theta4"), ("V1", "V2"), ("F", "F_I"))


def balance_run_page(run: BalanceRun, title: str | None = None) -> Page:
    """The page of one closed-loop balance run: tilt, wheel speeds and voltages against time, and its
    verdict.

    ``run``: the simulated run (its samples, verdict and controller); ``title``: the
    page's heading (None: the controller's kind and mode and the scenario's name)."""
    c = run.controller
    page = Page(title or f"{c['kind'].upper()} in {c['mode']}: scenario {run.scenario}",
                f"{'stable' if run.stable else 'NOT stable'} ({run.reason}); max |θ3| = "
                f"{run.max_abs_theta3:.4f} rad; max |V| = {run.max_abs_voltage:.2f} V")
    f = run.frame
    fig = make_subplots(rows=len(_PANELS), cols=1, shared_xaxes=True, vertical_spacing=0.03)
    for i, pair in enumerate(_PANELS, start=1):
        for col in pair:
            fig.add_trace(go.Scatter(x=f["t"], y=f[col], mode="lines", name=col), row=i, col=1)
        units = {BALANCE_COLUMNS[col][0] for col in pair}
        fig.update_yaxes(title_text=" / ".join(pair) + f" [{', '.join(sorted(units))}]", row=i, col=1)
    fig.update_xaxes(title_text="t [s]", row=len(_PANELS), col=1)
    fig.update_layout(height=1000, margin=dict(l=80, r=20, t=20, b=50))
    page.chart("Closed-loop response (compare thesis Figs. 6.3–6.28)", fig)
    page.table("Outcome", pd.DataFrame([{"stable": run.stable, "reason": run.reason,
                                         "max_abs_theta3": run.max_abs_theta3,
                                         "max_abs_voltage": run.max_abs_voltage,
                                         **run.final_state()}]))
    page.parameters("Controller", {k: v for k, v in c.items()})
    return page


def designs_page(reproduction: pd.DataFrame, linear: dict[str, tuple[pd.DataFrame, pd.DataFrame]]) -> Page:
    """The thesis-linear designs beside the printed ones; each derived linearisation beside eq 4.63.

    ``reproduction``: every design entry beside its print
    (control.balance_reproduction's thesis_linear_reproduction(), columns in its
    COLUMNS), summarised per quantity and mode; ``linear``: {plant: (entries of A, B
    beside eq 4.63, open-loop poles beside eqs 4.66–4.73)} as
    linearisation_beside_printed() gives them, two tables per plant."""
    page = Page("Seed 001: linear model and controller designs beside the thesis",
                "Designs recomputed from the printed A, B (plant thesis-linear); tolerance = fraction "
                "of the matrix's largest printed entry")
    summary = (reproduction.groupby(["quantity", "mode"], sort=False)
               .agg(entries=("entry", "size"), within=("within", lambda w: int(sum(bool(x) for x in w))),
                    max_abs_rel_diff=("rel_diff", lambda r: float(r.abs().max())))
               .reset_index())
    page.table("Summary", summary)
    for plant, (entries, poles) in linear.items():
        page.table(f"Open-loop poles, plant {plant}, beside eqs 4.66–4.73", poles)
        page.table(f"A and B, plant {plant}, beside eq 4.63", entries)
    page.table("Every entry", reproduction)
    from wheeliekit.control.balance_designs import LQR_Q, LQR_R, PI_POLES
    page.parameters("Design specifications (thesis eqs 5.13–5.15, 5.34–5.36)", {
        **{f"PI poles, {m}": str(p) for m, p in PI_POLES.items()},
        **{f"LQR Q diagonal, {m}": str(q) for m, q in LQR_Q.items()}, "LQR R": f"{LQR_R}·I",
        "sliding mode": "ρ = 24 V, ε = 0.01", "sampling": "Ts = 0.02 s (ZOH)"})
    return page
