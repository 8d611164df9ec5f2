"""HTML pages of seed 000's lift-off results: the optimal pattern (paper Fig. 4) and Fig. 35."""

from __future__ import annotations

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from wheeliekit.ocp.liftoff import LIMIT_FIELDS, TRAJECTORY_COLUMNS, LiftoffResult, liftoff_limits
from wheeliekit.reference import PUBLISHED_KIND, SEED000_LIFTOFF
from wheeliekit.reports.html import Page
from wheeliekit.reports.chair_drawing import chair_animation
from wheeliekit.reports.uncertainty_section import add_uncertainty, plus_minus
from wheeliekit.models.liftoff_torque import MAP_COLUMNS, LiftoffTorque, TorqueMap
from wheeliekit.robustness.trunk_fitting import LEAN_COLUMNS, LeanTable

_PLOTTED = ("phi", "dphi", "theta", "dtheta", "tau")
FIG4 = ("Paper Fig. 4, for comparison: the torque starts at its peak, about 90 N·m, and falls away; φ "
        "drops from φ0 to upright in less than a second with a slight overshoot behind the axle; the "
        "wheels turn nearly once by tf = 5 s.")
_USER_KEYS = ("user.mass", "user.stature", "user.bmi", "user.offset", "chair.name", "chair.wheel_radius",
              "chair.wheelbase", "chair.frame_mass", "reading.jc_scale")


def user_and_chair(params, given=None, origin: str = "preset") -> pd.DataFrame:
    """The user and chair a lift-off was computed for: one row per quantity of
    ``params`` (the WheelieParams solved for) that names the user, the chair or the Jc
    reading, with columns ``quantity``, ``value``, ``unit``, ``source`` and ``meaning``.

    ``source`` says where each value came from: "given" for the dotted names in ``given`` (the
    command line's --mass, --stature, --bmi, --offset), ``origin`` for the rest ("preset", or e.g.
    "params file me.toml"), and "derived" for the one of mass and BMI computed from the other: with a
    mass, user.bmi is mass / stature² [kg/m²]; without one, user.mass is BMI·stature² [kg]. With
    ``given`` None the given names are those that differ from the preset ``params`` is named after
    (every value is then "given" or "preset"; "params" when no preset has that name)."""
    d = params.describe().set_index("name")
    if given is None:
        given, origin = _changed_from_preset(params, d)
    given, u = set(given), params.user
    rows = []
    for k in _USER_KEYS:
        if k not in d.index:
            continue
        value, meaning = d.loc[k, "value"], d.loc[k, "meaning"]
        source = "given" if k in given else origin
        if k == "user.mass" and u.mass is None:
            value, source, meaning = u.body_mass, "derived", "body mass: BMI·stature²"
        elif k == "user.mass":
            meaning = "body mass"
        elif k == "user.bmi" and u.mass is not None:
            value, source, meaning = u.mass / u.stature ** 2, "derived", "body-mass index: mass / stature²"
        rows.append({"quantity": k, "value": value, "unit": d.loc[k, "unit"], "source": source,
                     "meaning": meaning})
    return pd.DataFrame(rows)


def _changed_from_preset(params, described: pd.DataFrame) -> tuple[set, str]:
    """The names whose values differ from the preset ``params`` is named after, and the origin of the rest."""
    from wheeliekit.params import preset
    try:
        base = preset(params.name).describe().set_index("name")
    except Exception:  # an unknown name: the user's own file
        return set(), "params"
    return {k for k in _USER_KEYS if k in base.index and k in described.index
            and base.loc[k, "value"] != described.loc[k, "value"]}, "preset"


def is_preset(params) -> bool:
    """True when ``params`` is exactly a shipped preset (not a customised user or chair)."""
    from wheeliekit.params import preset
    try:
        return params == preset(params.name)
    except Exception:  # an unknown name: the user's own file
        return False


def _who(params) -> str:
    u = params.user
    mass = f"{u.mass:g} kg" if getattr(u, "mass", None) is not None else f"BMI {u.bmi:g}"
    label = params.name if is_preset(params) else f"your user and chair (based on {params.name})"
    return f"{label}: {mass}, {u.stature:g} m, shoulder–axle offset {u.offset:+g} m"


def liftoff_summary(result: LiftoffResult) -> pd.DataFrame:
    """Our lift-off numbers beside the paper's (§5.2); NaN where the solve failed.

    ``result``: the lift-off solved; one row per published quantity, columns
    ``quantity``, ``unit``, ``published``, ``published_kind``, ``ours``, ``rel_diff``
    (ours / published − 1) and ``where``."""
    rows = []
    for key, (published, unit, where) in SEED000_LIFTOFF.items():
        ours = getattr(result, key) if result.success else float("nan")
        rows.append({"quantity": key, "unit": unit, "published": published,
                     "published_kind": PUBLISHED_KIND.get(key, "value"), "ours": ours,
                     "rel_diff": ours / published - 1.0, "where": where})
    return pd.DataFrame(rows)


def limits_table(limits: dict) -> pd.DataFrame:
    """The lift-off's bounds, τ_nf beside the torque bound, and the travel as rows ``quantity``,
    ``value``, ``unit``, ``meaning``; ``limits``: ocp.liftoff.liftoff_limits(...) (None values shown as
    "none")."""
    rows = [{"quantity": k, "value": "none" if limits.get(k) is None else limits[k], "unit": unit,
             "meaning": meaning} for k, (unit, meaning) in LIMIT_FIELDS.items() if k in limits]
    return pd.DataFrame(rows)


def limits_sentence(limits: dict, t_final: float) -> str:
    """One sentence on the active bounds, τ_nf's headroom and the travel [m] of a solved lift-off;
    ``limits``: ocp.liftoff.liftoff_limits(...), ``t_final``: its final time [s]."""
    parts = [f"lift-off torque τ_nf = {limits['tau_liftoff']:.1f} N·m"]
    if limits.get("torque_max") is not None:
        parts.append(f"torque bound {limits['torque_max']:g} N·m, τ_nf headroom {limits['torque_headroom']:.1f} "
                     f"N·m; the torque is at the bound for {limits['time_at_torque_bound_s'] or 0:.2f} s")
    if limits.get("phi_ddot_max") is not None:
        parts.append(f"|φ̈| is at its bound {limits['phi_ddot_max']:g} rad/s² for "
                     f"{limits['time_at_phi_ddot_bound_s'] or 0:.2f} s")
    parts.append(f"t_final = {t_final:.2f} s " + ("is at the bound tf_max (active)" if limits["tf_at_bound"]
                                                  else f"is below tf_max = {limits['tf_max']:g} s"))
    if limits.get("travel_m") is not None:
        parts.append(f"travel {limits['travel_m']:.2f} m (R·θ(tf), R = {limits['wheel_radius']:g} m)")
    return "; ".join(parts) + "."


LIFTOFF_OUTCOMES = {"J": ("J, the effort", "N²·s"), "peak_torque": ("peak torque", "N·m"),
                    "t_final": ("t_final", "s"), "tau_liftoff": ("lift-off torque τ_nf (eq 62)", "N·m"),
                    "accel_liftoff": ("acceleration at lift-off x_nf (eq 42)", "m/s²")}


def liftoff_page(result: LiftoffResult, title: str = "Minimum-effort lift-off",
                 drawing: dict | None = None, params=None, given=None, origin: str = "preset",
                 uncertainty: dict | None = None) -> Page:
    """φ, φ̇, θ, θ̇ and τ against t beside the animated chair (``drawing``:
    models.trunk.compose_trunk(...).points), the user and chair it was computed for (``params``),
    the summary beside the paper (only for the paper's own preset users) and the coefficients used.

    ``result``: the lift-off solved (a failed solve's page shows its last iterate, no
    summary); ``title``: the page's heading, followed by who was solved for when
    ``params`` (WheelieParams) is given; without ``params`` the summary is always
    shown. With ``params`` a solved page also gives the active bounds, τ_nf beside the torque bound
    and the travel [m] (ocp.liftoff.liftoff_limits); ``given`` and ``origin``: where the user's values
    came from (user_and_chair); ``uncertainty``: the outcomes' spread from the parameters'
    uncertainty (the liftoff command's JSON "uncertainty"), shown as ± and 95 % intervals."""
    traj = result.trajectory
    compare = params is None or (is_preset(params) and params.name.startswith("agile2009"))
    if params is not None:
        title = f"{title}: {_who(params)}"
    fig = make_subplots(rows=len(_PLOTTED), cols=1, shared_xaxes=True, vertical_spacing=0.03)
    for i, col in enumerate(_PLOTTED, start=1):
        unit = TRAJECTORY_COLUMNS[col][0]
        fig.add_trace(go.Scatter(x=traj["t"], y=traj[col], mode="lines", name=col), row=i, col=1)
        fig.update_yaxes(title_text=f"{col} [{unit}]", row=i, col=1)
    fig.update_xaxes(title_text="t [s]", row=len(_PLOTTED), col=1)
    fig.update_layout(height=900, showlegend=False, margin=dict(l=70, r=20, t=20, b=50))
    if result.success:
        limits = liftoff_limits(result, params) if params is not None else None
        effort = (f"J = {plus_minus(result.J, uncertainty['J']['sd'])} N²·s" if uncertainty and "J" in uncertainty
                  else f"J = {result.J:.1f} N²·s")
        page = Page(title, f"{result.method}, N = {result.nodes}; solved: {result.message}; "
                           f"{effort}, tf = {result.t_final:.2f} s"
                           + (f"; {limits_sentence(limits, result.t_final)}" if limits else ""))
        if limits:
            page.table("Bounds, lift-off torque and travel", limits_table(limits))
        if uncertainty:
            add_uncertainty(page, uncertainty, LIFTOFF_OUTCOMES)
        if drawing is not None:
            page.figures("The lift-off: the chair drawn to scale, and its states and torque", [
                ("The chair and its user to scale (press play, or drag the time slider): rear wheel with a "
                 "spoke, caster, frame (blue), lower body (red), trunk and head (orange), one rigid body "
                 "pitching about the axle by φ(t) − φ0. " + FIG4, chair_animation(
                     drawing, result.phi0, traj["t"], traj["phi"], traj["theta"])),
                ("Optimal pattern: φ, φ̇, θ, θ̇ and τ against t (compare paper Fig. 4)", fig)])
        else:
            page.chart("Optimal pattern (compare paper Fig. 4)", fig, note=FIG4)
        if params is not None:
            page.table("Computed for this user and chair", user_and_chair(params, given, origin))
        if compare:
            page.table("Beside the paper (§5.2)", liftoff_summary(result),
                       {"published": ("-", "the paper's value, in the row's unit"),
                        "ours": ("-", "ours, in the row's unit"), "rel_diff": ("-", "ours / published − 1")})
        else:
            page.text("Beside the paper", ["Not compared: the paper's 964.3 N²·s, 90 N·m and 'less than a "
                                           "second' are for its nominal user (75 kg, 1.75 m, offset 0), not this "
                                           "one. Run `wheeliekit reproduce` for the comparison."])
    else:
        page = Page(f"{title}: the solve failed", f"{result.method}, N = {result.nodes}; NO SOLUTION "
                    f"after {result.iterations} iterations: {result.message}. The curves below are "
                    "IPOPT's last iterate, not a lift-off pattern.")
        page.chart("Last iterate of the failed solve (not a solution)", fig)
    page.parameters("Phase-2 coefficients used (eqs 34/38)", result.params)
    page.parameters("Options", result.options)
    return page


def torque_map_page(torque_map: TorqueMap, nominal: LiftoffTorque | None = None,
                    params: dict | None = None, lean: LeanTable | None = None,
                    uncertainty: dict | None = None) -> Page:
    """Contour of τ_nf over stature × offset (Fig. 35) with the sensitivity beside the seed's;
    ``lean`` adds τ_nf against a trunk held leaned (the trunk model's static answer).

    ``torque_map``: τ_nf [N·m] over the grid at its BMI; ``nominal``: the nominal user's
    lift-off torque, compared with paper Table 1 (None: no comparison); ``params``: the
    parameters as {dotted name: value}, listed on the page, whose ``user.stature`` [m]
    and ``user.offset`` [m] mark the nominal user on the map; ``uncertainty``: τ_nf's and x_nf's
    spread from the parameters' uncertainty (the command's JSON "uncertainty"), shown as ±."""
    grid = torque_map.grid()
    fig = go.Figure(go.Contour(z=grid.to_numpy(), x=grid.columns * 100.0, y=grid.index,
                               contours=dict(showlabels=True), colorbar=dict(title="τ_nf [N·m]")))
    if params and "user.stature" in params and "user.offset" in params:
        x, y = 100.0 * float(params["user.offset"]), float(params["user.stature"])
        tau = f", τ_nf = {nominal.tau_liftoff:.1f} N·m" if nominal is not None else ""
        fig.add_trace(go.Scatter(x=[x], y=[y], mode="markers+text", text=[f"nominal user{tau}"],
                                 textposition="top right", name="nominal user", showlegend=False,
                                 marker=dict(symbol="x", size=14, color="black", line=dict(width=2))))
    fig.update_layout(xaxis_title="shoulder–axle offset [cm]", yaxis_title="stature [m]",
                      height=520, margin=dict(l=70, r=20, t=20, b=50))
    page = Page("Lift-off torque", f"eq 62 at BMI {torque_map.bmi:g} (mass = BMI·stature²)")
    page.chart("Lift-off torque τ_nf (compare report Fig. 35 / paper Fig. 3)", fig)
    page.table("Sensitivity to the offset", pd.DataFrame([torque_map.sensitivity_beside_seed()]))
    if nominal is not None:
        page.table("Nominal condition beside paper Table 1", nominal.beside_table1())
    if lean is not None:
        _lean_section(page, lean)
    if uncertainty:
        add_uncertainty(page, uncertainty, LIFTOFF_OUTCOMES)
    page.table("All grid points", torque_map.frame, MAP_COLUMNS)
    if params:
        page.parameters("Parameters (the map varies stature, mass and offset)", params)
    return page


def _lean_section(page: Page, lean: LeanTable) -> None:
    """τ_nf against the trunk lean, one line per offset, and the 10°-back sentence."""
    f = lean.frame
    fig = go.Figure()
    for offset, g in f.groupby("offset", sort=False):
        fig.add_trace(go.Scatter(x=g["lean_deg"], y=g["tau_liftoff"], mode="lines+markers",
                                 name=f"offset {offset * 100:g} cm"))
    fig.update_layout(xaxis_title="trunk held at ψ [°] (< 0: leaned back)", yaxis_title="τ_nf [N·m]",
                      height=420, margin=dict(l=70, r=20, t=20, b=50))
    sentences = []
    for offset, g in f.groupby("offset", sort=False):
        if g["psi"].min() <= -np.radians(10) + 1e-9:
            less = -lean.change_at(-np.radians(10), offset)
            sentences.append(f"Offset {offset * 100:g} cm: lean back 10° and lift-off needs {less:.1f} N·m less "
                             f"({g.loc[g['psi'] == 0, 'tau_liftoff'].iloc[0]:.1f} → "
                             f"{g.loc[g['psi'] == 0, 'tau_liftoff'].iloc[0] - less:.1f} N·m; eq 62 with the trunk "
                             "held, the hip or a reclined backrest holding it).")
    page.text("Trunk lean", sentences or ["The lean table does not reach 10° back."])
    page.chart("Lift-off torque with the trunk held leaned (eq 62)", fig)
    page.table("Trunk lean × offset", f, LEAN_COLUMNS)
