"""Certificates as files and pages: one certification (its systems and slack), and the overview."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import plotly.graph_objects as go

from wheeliekit import files
from wheeliekit.reports.html import Page, dumps
from wheeliekit.reports.tables import write_table
from wheeliekit.robustness.certification import CERTIFICATE_COLUMNS, MODEL_OF, Certification
from wheeliekit.robustness.limits import censored_text

SYSTEM_COLUMNS = {
    "kind": ("-", "vertex of the box or grid point"),
    "max_real_eigenvalue": ("1/s", "slowest mode of the linearised closed loop there"),
    "lyapunov_max_eigenvalue": ("-", "largest eigenvalue of AᵀP + PA + 2αP (≤ 0: certified)"),
}
METHOD = [
    "Common quadratic Lyapunov function: P ≻ 0 with AᵢᵀP + PAᵢ + 2αP ≼ 0 for every vertex and grid "
    "system of the box (Clarabel), α the largest decay rate bisection finds; checked again in NumPy.",
    "Region of attraction: an ellipsoid {xᵀPx ≤ 1} that the saturated loop cannot leave (Hu & Lin's "
    "convex hull of sat(G·x), with the anti-windup), reaching as far as possible along the initial "
    "tilt; again checked in NumPy. The common P and the first two regions are for the plant "
    "linearised at upright (no rolling resistance, as the thesis's §4.8); the nonlinear region "
    "covers the nonlinear chair (without rolling resistance) through the convex hull of its "
    "Jacobians over a box of tilt, tilt rate and speed, re-checked on a finer grid.",
]


CENSORED = (("alpha", "alpha_censored"), ("region_reach_nonlinear", "region_censored"))
REGION_CODES = ("FR", "SM", "sampled", "failed")


def shown(frame: pd.DataFrame) -> pd.DataFrame:
    """The summary with a censored value as its bound's text ("≥ 5.0 (search bound)").

    ``frame``: certification summaries (one row each, columns in CERTIFICATE_COLUMNS); a
    copy is returned in which ``alpha`` and ``region_reach_nonlinear`` become text where
    their flag column (``alpha_censored``, ``region_censored``) says ``upper`` or
    ``lower``."""
    out = frame.copy()
    for value, flag in CENSORED:
        if value in out and flag in out:
            out[value] = [censored_text(v, c) for v, c in zip(out[value], out[flag].fillna(""))]
    return out


def _legend(page: Page) -> None:
    """Which model each column's certificate holds for, and the codes of region_status."""
    from wheeliekit.robustness.certified_limits import CERTIFIED_BY
    page.table("Which model each certificate holds for", pd.DataFrame(
        {"column": list(MODEL_OF), "model": list(MODEL_OF.values())}))
    page.table("region_status: the codes", pd.DataFrame(
        {"code": list(REGION_CODES), "meaning": [CERTIFIED_BY[c] for c in REGION_CODES]}))


def certificate_page(run: Certification) -> Page:
    """The page of one certificate: every vertex and grid system's slowest mode and slack, the region and the
    verdict.

    ``run``: the certification (its certificate over the box, regions and summary)."""
    cert, summary = run.certificate, run.summary()
    verdict = f"certified, α = {cert.alpha:.3f} 1/s" if cert.certified else "NOT certified"
    page = Page(f"Certificate: {run.controller}{f' in {run.mode}' if run.mode else ''} ({run.plant})",
                f"{verdict} over {summary['box']}")
    systems = cert.system_table()
    fig = go.Figure()
    fig.add_trace(go.Bar(x=list(range(len(systems))), y=systems["max_real_eigenvalue"], name="max Re λ [1/s]"))
    if cert.certified:
        fig.add_trace(go.Bar(x=list(range(len(systems))), y=systems["lyapunov_max_eigenvalue"],
                             name="max eig(AᵀP + PA + 2αP)"))
    fig.update_layout(barmode="group", xaxis_title="system (vertices first, then the grid)", height=420)
    page.chart("Every system of the box: slowest mode and the certificate's slack", fig)
    page.table("Summary", shown(pd.DataFrame([summary])), CERTIFICATE_COLUMNS)
    _legend(page)
    page.table("Systems", systems, SYSTEM_COLUMNS)
    page.text("Method", METHOD)
    return page


def write_certification(run: Certification, out: str | Path) -> dict:
    """certificate.json, systems.csv (+ column dictionary) and certificate.html in ``out``.

    ``run``: the certification written (``to_dict()`` as the JSON, its certificate's
    systems as the CSV); returns the paths as text under ``json``, ``systems_csv`` and
    ``html``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    payload = out / "certificate.json"
    files.write_text(payload, dumps(run.to_dict()) + "\n")
    systems = write_table(run.certificate.system_table(), out / "systems.csv", SYSTEM_COLUMNS)
    html = certificate_page(run).write(out / "certificate.html")
    return {"json": str(payload), "systems_csv": str(systems), "html": str(html)}


def overview_page(frame: pd.DataFrame) -> Page:
    """The page of every controller's certificate (α [1/s], regions, reasons) over both seeds.

    ``frame``: one summary row per certificate (columns in CERTIFICATE_COLUMNS, a
    ``plant`` column of ``"wheelie"`` for seed 000); the chart shows the balance rows'
    certified tilt [rad]."""
    page = Page("Certificates of every controller",
                "Seed 000: the wheelie's gains over the §5.3 users; seed 001: the five controllers over "
                "users of 60–120 kg with centre of mass 0.30–0.40 m high (plant derived-fit)")
    balance = frame[frame["plant"] != "wheelie"]
    fig = go.Figure()
    for column, name in (("region_reach_nominal", "linearised, nominal chair"),
                         ("region_reach_box", "linearised, every user of the box"),
                         ("region_reach_nonlinear", "nonlinear chair (Jacobian LDI)")):
        fig.add_trace(go.Bar(x=balance["mode"] + " " + balance["controller"], y=balance[column], name=name))
    fig.update_layout(barmode="group", yaxis_title="certified initial tilt θ3 [rad] under ±24 V", height=420)
    page.chart("Certified initial tilt (ellipsoid under ±24 V)", fig,
               "Empty: Freerun (FR: a line of equilibria, free rolling) and the sliding mode (SM: its "
               "boundary layer is a second nonlinearity) have no certified ellipsoid; see region_status.")
    page.table("Every certificate", shown(frame), CERTIFICATE_COLUMNS)
    _legend(page)
    page.text("Method", METHOD)
    return page


def write_overview(frame: pd.DataFrame, out: str | Path) -> dict:
    """Write the certificates overview as CSV (with its column dictionary) and HTML into ``out``; returns the
    paths.

    ``frame``: one summary row per certificate (as overview_page); the files are
    certificates.csv and certificates.html, returned as text under ``csv`` and
    ``html``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    csv = write_table(frame, out / "certificates.csv", CERTIFICATE_COLUMNS)
    html = overview_page(frame).write(out / "certificates.html")
    return {"csv": str(csv), "html": str(html)}
