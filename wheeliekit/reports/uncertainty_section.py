"""The section a page gives an outcome computed with the parameters' uncertainty: each outcome's value
± its standard deviation and the 95 % interval (value ± 1.96 sd, first order), and the uncertain
parameters with their σ."""

from __future__ import annotations

import pandas as pd

from wheeliekit.reports.html import Page

Z95 = 1.959963984540054  # the normal distribution's two-sided 95 % quantile

UNCERTAINTY_COLUMNS = {"outcome": ("-", "the outcome"), "unit": ("-", "its unit"),
                       "value": ("", "at the nominal parameters, in the row's unit"),
                       "sd": ("", "standard deviation from the parameters' uncertainty (first order)"),
                       "shown": ("-", "value ± sd"),
                       "low": ("", "95 % interval, value − 1.96 sd"), "high": ("", "95 % interval, value + 1.96 sd")}


def plus_minus(value: float, sd: float) -> str:
    """``value ± sd``: four significant digits of the value, two of the sd (in the caller's unit)."""
    return f"{value:.4g} ± {sd:.2g}"


def uncertainty_frame(spread: dict, labels: dict) -> pd.DataFrame:
    """One row per outcome of ``spread`` (name → {value, sd}) named in ``labels`` (name → (label,
    unit)), in the labels' order."""
    rows = []
    for name, (label, unit) in labels.items():
        if name in spread:
            v, sd = spread[name]["value"], spread[name]["sd"]
            rows.append({"outcome": label, "unit": unit, "value": v, "sd": sd, "shown": plus_minus(v, sd),
                         "low": v - Z95 * sd, "high": v + Z95 * sd})
    return pd.DataFrame(rows, columns=list(UNCERTAINTY_COLUMNS))


def add_uncertainty(page: Page, uncertainty: dict, labels: dict) -> Page:
    """Append to ``page`` the outcomes of ``uncertainty`` (outcome name → {value, sd}, and
    "parameters": name → {value, sigma}, as the commands' JSON gives it) named in ``labels``, and the
    uncertain parameters; returns the page."""
    page.table("With the parameters' uncertainty (first order: value ± 1 sd, 95 % interval)",
               uncertainty_frame(uncertainty, labels), UNCERTAINTY_COLUMNS)
    given = uncertainty.get("parameters", {})
    if given:
        page.text("The uncertain parameters", [", ".join(f"{n} = {p['value']:.6g} ± {p['sigma']:.3g}"
                                                           for n, p in given.items())]
                  + ([", ".join(f"correlation {k}: {v:+.3g}" for k, v in uncertainty["correlation"].items())]
                     if uncertainty.get("correlation") else []))
    return page
