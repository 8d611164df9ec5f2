"""The chart of a sweep's mapped metric: a heat map over the two axes of a two-axis study (one per
controller × mode × condition, up to a few), a line per group for a one-axis study."""

from __future__ import annotations

import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

MAX_HEATMAPS = 6


def _numeric(values: pd.Series) -> pd.Series:
    """A metric as numbers: true/false as 1/0, anything else coerced (failed points NaN)."""
    if values.dtype == bool or set(values.dropna().map(str)) <= {"True", "False", "true", "false"}:
        return values.map(lambda v: {"true": 1.0, "false": 0.0}.get(str(v).lower(), float("nan")))
    return pd.to_numeric(values, errors="coerce")


def metric_chart(spec, frame: pd.DataFrame, metric: str, unit: str = "") -> tuple[str, go.Figure]:
    """(heading, figure) of ``metric`` over the study's axes.

    ``spec``: the study (its ``axes`` give x and, for two or more, y of a heat map);
    ``frame``: its points (results_frame's), grouped by controller, mode and condition
    where they vary (a heat map per group, at most MAX_HEATMAPS, or a line per group);
    ``metric``: the column drawn, true/false as 1/0; ``unit``: shown in brackets after
    it ("": none)."""
    keys = [c for c in ("controller", "mode", "condition") if c in frame and frame[c].nunique() > 1]
    label = f"{metric} [{unit}]" if unit else metric
    y = _numeric(frame[metric])
    binary = bool(y.dropna().isin([0.0, 1.0]).all())
    if len(spec.axes) >= 2:
        ax, ay = spec.axes[0].name, spec.axes[1].name
        groups = list(frame.assign(_m=y).groupby(keys, sort=False)) if keys else [("", frame.assign(_m=y))]
        groups = groups[:MAX_HEATMAPS]
        names = [" / ".join(map(str, k if isinstance(k, tuple) else (k,))) for k, _ in groups]
        fig = make_subplots(rows=len(groups), cols=1, subplot_titles=names if keys else None,
                            vertical_spacing=0.12 if len(groups) > 1 else 0.0)
        for i, (_, g) in enumerate(groups, start=1):
            grid = g.pivot_table(index=ay, columns=ax, values="_m", aggfunc="mean")
            fig.add_trace(go.Heatmap(
                z=grid.to_numpy(), x=list(grid.columns), y=list(grid.index), coloraxis="coloraxis",
                hovertemplate=f"{ax} = %{{x}}<br>{ay} = %{{y}}<br>{metric} = %{{z}}<extra></extra>"), row=i, col=1)
            fig.update_xaxes(title_text=ax, row=i, col=1)
            fig.update_yaxes(title_text=ay, row=i, col=1)
        colorbar = dict(title=label)
        if binary:
            colorbar.update(tickvals=[0, 1], ticktext=["false", "true"])
        fig.update_layout(height=max(420, 360 * len(groups)), margin=dict(l=80, r=20, t=40, b=50),
                          coloraxis=dict(colorscale=[[0, "#d9534f"], [1, "#5cb85c"]] if binary else "Viridis",
                                         cmin=0 if binary else None, cmax=1 if binary else None,
                                         colorbar=colorbar))
        return f"{metric} over {ax} × {ay} (heat map)", fig
    x = spec.axes[0].name
    fig = go.Figure()
    groups = frame.assign(_m=y).groupby(keys, sort=False) if keys else [("", frame.assign(_m=y))]
    for key, g in groups:
        g = g.sort_values(x)
        fig.add_trace(go.Scatter(x=g[x], y=g["_m"], mode="lines+markers",
                                 name=" / ".join(map(str, key if isinstance(key, tuple) else (key,))) or metric))
    fig.update_layout(xaxis_title=x, yaxis_title=label, height=460)
    if binary:
        fig.update_yaxes(tickvals=[0, 1], ticktext=["false", "true"])
    return f"{metric} against {x}", fig
