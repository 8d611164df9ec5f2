"""The page and files of ``wheeliekit identify``: estimates, correlations, fit and residuals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import plotly.graph_objects as go

from wheeliekit import files
from wheeliekit.identify.shooting import Identification
from wheeliekit.params.toml_io import END_LINE, GENERATED_PREFIX, params_toml_lines
from wheeliekit.reports.html import Page
from wheeliekit.reports.tables import write_table

ESTIMATE_COLUMNS = {"parameter": ("-", "estimated parameter"), "value": ("", "estimate (the parameter's unit)"),
                    "se": ("", "standard error (Gauss–Newton covariance)"), "low": ("", "95 % interval, low end"),
                    "high": ("", "95 % interval, high end"),
                    "bootstrap_se": ("", "standard error of the residual bootstrap"),
                    "bootstrap_low": ("", "bootstrap 2.5 % percentile"),
                    "bootstrap_high": ("", "bootstrap 97.5 % percentile")}


def estimates_frame(result: Identification) -> pd.DataFrame:
    """One row per parameter of the identification ``result``: value, se, the 95 % interval (and the
    bootstrap's)."""
    frame = pd.DataFrame({"parameter": result.names, "value": result.values, "se": result.se,
                          "low": result.low, "high": result.high})
    if result.bootstrap_se is not None:
        frame["bootstrap_se"] = result.bootstrap_se
        frame["bootstrap_low"] = result.bootstrap_low
        frame["bootstrap_high"] = result.bootstrap_high
    return frame


def fit_columns(result: Identification, units: dict) -> dict:
    """The fit CSV's column dictionary for ``result``: t, and each channel, its fit and its residual,
    with ``units`` (channel → unit)."""
    columns = {"t": ("s", "time as logged")}
    for c in result.noise:
        columns[c] = (units[c], f"{c} as logged (empty: not sampled)")
        columns[f"{c}_fit"] = (units[c], f"{c} of the fitted model at the sample")
        columns[f"{c}_residual"] = (units[c], "logged − fitted")
    return columns


def identify_page(result: Identification, units: dict, source: str = "") -> Page:
    """The page of ``result``: estimates with intervals, the correlation matrix, each channel's fit and
    residuals (in ``units``, channel → unit), the warnings first; ``source`` names the log."""
    page = Page(f"Identification from {source}" if source else "Identification",
                f"model: {result.model}; {result.observations} logged values; IPOPT iterations {result.iterations}; "
                "channel noise σ: " + ", ".join(f"{c} {s:.3g} {units[c]}" for c, s in result.noise.items()))
    if result.warnings:
        page.text("Warnings", result.warnings)
    page.table("Estimates", estimates_frame(result), ESTIMATE_COLUMNS)
    fig = go.Figure(go.Heatmap(z=result.correlation, x=list(result.names), y=list(result.names), zmin=-1, zmax=1,
                               colorscale="RdBu", text=np.round(result.correlation, 3), texttemplate="%{text}"))
    page.chart("Correlation of the estimates", fig)
    fit = result.fit
    for c in result.noise:
        chart = go.Figure()
        chart.add_trace(go.Scatter(x=fit["t"], y=fit[c], mode="markers", name="logged", marker={"size": 3}))
        chart.add_trace(go.Scatter(x=fit["t"], y=fit[f"{c}_fit"], mode="lines", name="fit"))
        chart.update_layout(xaxis_title="t [s]", yaxis_title=f"{c} [{units[c]}]")
        page.chart(f"{c}: logged and fitted", chart)
        residual = go.Figure(go.Scatter(x=fit["t"], y=fit[f"{c}_residual"], mode="markers", marker={"size": 3}))
        residual.update_layout(xaxis_title="t [s]", yaxis_title=f"residual [{units[c]}]")
        page.chart(f"{c}: residuals (σ {result.noise[c]:.3g} {units[c]})", residual)
    return page


def identified_toml(result: Identification, params) -> str:
    """The complete params file of an identification: every field of ``params`` (the starting preset or
    --params file with the estimates of ``result`` written over it: the user and chair it was identified
    for), the estimates' standard errors and correlations as [uncertainty]/[correlation], for every
    command's --params; it ends with params.toml_io.END_LINE (a truncated copy is refused)."""
    lines = [f"{GENERATED_PREFIX}, written by wheeliekit identify: the starting parameters with the estimates "
             f"({', '.join(result.names)}) over them, their standard errors and correlations", ""]
    lines += params_toml_lines(params)
    lines += ["", "[uncertainty]", *[f'"{n}" = {float(s)!r}' for n, s in zip(result.names, result.se)]]
    pairs = [(a, b, result.correlation[i, j]) for i, a in enumerate(result.names) for j, b in enumerate(result.names)
             if i < j]
    if pairs:
        lines += ["", "[correlation]", *[f'"{a}, {b}" = {float(np.clip(r, -1, 1))!r}' for a, b, r in pairs]]
    return "\n".join([*lines, "", END_LINE]) + "\n"


def write_identification(result: Identification, out: str | Path, units: dict, source: str = "",
                         params=None) -> dict:
    """Write estimates.csv, fit.csv (with column dictionaries; ``units``: channel → unit),
    identified.toml (``identified_toml`` of ``params``, the identified parameter set; None: not written)
    and identify.html (naming ``source``) of ``result`` into ``out``; returns their paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    estimates = write_table(estimates_frame(result), out / "estimates.csv", ESTIMATE_COLUMNS)
    fit = write_table(result.fit, out / "fit.csv", fit_columns(result, units))
    written = {"estimates_csv": str(estimates), "fit_csv": str(fit)}
    if params is not None:
        toml = out / "identified.toml"
        files.write_text(toml, identified_toml(result, params))
        written["params_toml"] = str(toml)
    written["html"] = str(identify_page(result, units, source).write(out / "identify.html"))
    return written
