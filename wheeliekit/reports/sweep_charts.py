"""The charts of a sweep: its mapped metric as a heat map over the two axes of a two-axis study (one per
controller × mode × condition, up to a few) or a line per group for a one-axis study; a categorical
outcome as a map of coloured cells over the first two axes, a panel per value of the third and fourth."""

from __future__ import annotations

import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

MAX_HEATMAPS = 6
MAX_PANELS = 6  # values of the third and of the fourth axis an outcome map draws panels for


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


def outcome_chart(spec, frame: pd.DataFrame, metric: str, colours: dict[str, str],
                  units: dict[str, str] | None = None) -> tuple[str, go.Figure]:
    """(heading, figure): the categorical ``metric`` of ``frame`` (results_frame's) mapped over the axes of
    the study ``spec`` — x the first axis, y the second, a panel per value of the third (rows) and of the fourth
    (columns), at most MAX_PANELS each — each cell coloured by its category (``colours``: category →
    colour, in legend order; a cell of several points shows the category most of them have).
    ``units``: an axis's unit by name, shown in brackets after it."""
    names = [a.name for a in spec.axes]
    units = units or {}

    def unit(name):
        return units[name] if units.get(name) not in (None, "", "-") else ""

    def label(name):
        return f"{name} [{unit(name)}]" if unit(name) else name
    ax, ay = names[0], names[1] if len(names) > 1 else None
    rows_axis, cols_axis = (names[2] if len(names) > 2 else None), (names[3] if len(names) > 3 else None)
    row_values = sorted(frame[rows_axis].unique())[:MAX_PANELS] if rows_axis else [None]
    col_values = sorted(frame[cols_axis].unique())[:MAX_PANELS] if cols_axis else [None]
    categories = list(colours)
    code = {c: i for i, c in enumerate(categories)}
    n = len(categories)
    scale = []
    for i, c in enumerate(categories):  # a step per category on 0..n-1
        scale += [[i / n, colours[c]], [(i + 1) / n, colours[c]]]
    titles = [" · ".join(f"{a} = {v:g} {unit(a)}".rstrip() for a, v in ((rows_axis, r), (cols_axis, c)) if a)
              for r in row_values for c in col_values]
    fig = make_subplots(rows=len(row_values), cols=len(col_values), shared_xaxes=True, shared_yaxes=True,
                        subplot_titles=titles if rows_axis else None, horizontal_spacing=0.04, vertical_spacing=0.08)
    for i, r in enumerate(row_values, start=1):
        for j, c in enumerate(col_values, start=1):
            g = frame
            if rows_axis:
                g = g[g[rows_axis] == r]
            if cols_axis:
                g = g[g[cols_axis] == c]
            g = g[g[metric].isin(categories)]
            if ay is None:
                g = g.assign(_y=0.0)
            y_name = ay or "_y"
            mode = g.groupby([y_name, ax])[metric].agg(lambda s: s.value_counts().index[0]).unstack(ax)
            z = mode.apply(lambda col: col.map(code)).to_numpy(float)
            text = mode.fillna("").to_numpy()
            fig.add_trace(go.Heatmap(
                z=(z + 0.5) / n * (n - 1) if n > 1 else z, x=[f"{v:g}" for v in mode.columns],
                y=[f"{v:g}" for v in mode.index], text=text, coloraxis="coloraxis",
                hovertemplate=f"{ax} = %{{x}}<br>{ay or ''} = %{{y}}<br>%{{text}}<extra></extra>"), row=i, col=j)
            if i == len(row_values):
                fig.update_xaxes(title_text=label(ax), row=i, col=j)
            if j == 1 and ay:
                fig.update_yaxes(title_text=label(ay), row=i, col=j)
    for c in categories:  # the legend: one invisible marker per category
        fig.add_trace(go.Scatter(x=[None], y=[None], mode="markers", name=c,
                                 marker=dict(size=12, color=colours[c], symbol="square")))
    fig.update_layout(height=max(420, 230 * len(row_values) + 120), margin=dict(l=80, r=20, t=60, b=60),
                      coloraxis=dict(colorscale=scale, cmin=0, cmax=n - 1, showscale=False),
                      legend=dict(orientation="h", y=1.08, x=0), plot_bgcolor="white")
    return f"{metric} over {ax}" + (f" × {ay}" if ay else "") + " (outcome map)", fig
