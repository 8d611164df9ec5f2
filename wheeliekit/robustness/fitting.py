"""Design tables for wheelchair fitting: where to put the rear axle for a user so that an assisted
wheelie stays within the motor and the chair stays safe (seed 000's models, eqs 42, 62 and the OCP).

For each user and shoulder–axle offset: (a) the lift-off torque τ_nf ≤ the motor's limit;
(b) the minimum-effort lift-off with |τ| ≤ the limit is feasible; (c) the rearward static
stability margin — how far the centre of mass sits ahead of the rear axle with four wheels down,
dx_cg — is at least the required margin. Each row also carries the occupied chair's static tipping
angles (``models.stability``: platform slopes at which it tips backward and forward, brakes on) and
the steepest ramps the wheelie holds up and down (``robustness.ramps``: the paper's gains saturated at
the motor's limit, 0.5 m/s, every offset of a user in one batch call); a minimum rearward tipping
angle and a minimum ramp are further criteria when given.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from wheeliekit.models import compose
from wheeliekit.ocp.liftoff import LiftoffOptions, LiftoffProblem
from wheeliekit.params.wheelie import WheelieParams
from wheeliekit.models.liftoff_torque import liftoff_torque_of
from wheeliekit.models.stability import stability_of

FITTING_COLUMNS = {
    "user": ("-", "user label: stature/mass"), "stature": ("m", "user stature"), "mass": ("kg", "user mass"),
    "offset": ("m", "shoulder–rear axle offset, shoulder forward > 0"),
    "tau_liftoff": ("N·m", "lift-off torque (eq 62)"), "torque_ok": ("-", "τ_nf ≤ motor limit"),
    "J": ("N²·s", "minimum effort with the torque bound"), "ocp_feasible": ("-", "lift-off OCP solved (empty where tau_liftoff > "
                                                                      "the limit: not asked, torque_ok decides)"),
    "margin": ("m", "centre of mass ahead of the rear axle (static rearward margin)"),
    "margin_ok": ("-", "margin ≥ required"),
    "rear_stability_deg": ("°", "rearward tipping angle of the occupied chair (platform facing up-slope, "
                                "brakes on; models.stability)"),
    "forward_stability_deg": ("°", "forward tipping angle of the occupied chair (platform facing "
                                   "down-slope, brakes on)"),
    "stability_ok": ("-", "rearward tipping angle ≥ the required minimum (only with a minimum)"),
    "max_ramp_up_deg": ("°", "steepest uphill ramp the wheelie holds (robustness.ramps; 0: none, e.g. no "
                             "lift-off within the motor)"),
    "max_ramp_down_deg": ("°", "steepest downhill ramp the wheelie holds"),
    "max_ramp_deg": ("°", "steepest ramp held both ways: the smaller of the two"),
    "ramp_ok": ("-", "max_ramp_deg ≥ the required ramp (only with a required ramp)"),
    "max_curb_m": ("m", "highest curb the casters are carried over from the approach distance, from rest, "
                        "within the motor's limit (ocp.curb.largest_curb, to 1 cm; 0: none; NaN: not searched)"),
    "curb_ok": ("-", "max_curb_m ≥ the required curb (only with a required curb)"),
    "ok": ("-", "all criteria: torque_ok, ocp_feasible, margin_ok (and stability_ok, ramp_ok, curb_ok when "
                "required)"),
    # with an uncertainty (wheeliekit.uncertainty.outcomes.fitting_probabilities)
    "tau_liftoff_sd": ("N·m", "first-order standard deviation of tau_liftoff"),
    "margin_sd": ("m", "first-order standard deviation of margin"),
    "rear_stability_deg_sd": ("°", "first-order standard deviation of rear_stability_deg"),
    "p_torque_ok": ("-", "P(τ_nf ≤ motor limit), first order (normal)"),
    "p_margin_ok": ("-", "P(margin ≥ required), first order"),
    "p_stability_ok": ("-", "P(rearward tipping angle ≥ the required minimum), first order (only with a "
                            "minimum)"),
}
RANGE_COLUMNS = {"user": ("-", "the user's label (stature / mass)"), "stature": ("m", "the user's standing height"),
                 "mass": ("kg", "the user's body mass"),
                 "offset_min": ("m", "smallest offset meeting all criteria"),
                 "offset_max": ("m", "largest offset meeting all criteria"),
                 "n_ok": ("-", "offsets meeting all criteria")}


@dataclass(frozen=True)
class FittingTable:
    """The fitting design table: one row per user × offset with each criterion, the offset ranges that fit,
    and the criteria's limits (None: not a criterion)."""

    frame: pd.DataFrame = field(repr=False)
    """One row per user × offset (FITTING_COLUMNS)."""
    ranges: pd.DataFrame = field(repr=False)
    """One row per user: the offsets meeting all criteria (RANGE_COLUMNS)."""
    torque_max: float
    """The motor's limit [N·m]."""
    margin: float
    """The required static rearward margin [m]."""
    min_rear_stability: float | None = None
    """The minimum rearward tipping angle [°]; None: not a criterion."""
    min_ramp: float | None = None
    """The ramp the wheelie must hold both ways [°]; None: not a criterion."""
    min_curb: float | None = None
    """The curb the casters must be carried over [m]; None: not a criterion."""
    approach_distance: float = 0.3
    """The casters' leading point to the curb face at the start [m]."""

    def to_frame(self) -> pd.DataFrame:
        """A copy of the user × offset rows (columns in FITTING_COLUMNS)."""
        return self.frame.copy()

    def to_dict(self) -> dict:
        """The limits, the ranges and every user × offset row, as plain dicts."""
        return {"torque_max": self.torque_max, "margin": self.margin,
                "min_rear_stability": self.min_rear_stability, "min_ramp": self.min_ramp,
                "min_curb": self.min_curb, "approach_distance": self.approach_distance,
                "ranges": self.ranges.to_dict(orient="records"),
                "rows": self.frame.to_dict(orient="records")}


def fitting_table(base: WheelieParams, users: list[tuple[float, float | None]], torque_max: float,
                  margin: float, offsets=None, progress=None,
                  min_rear_stability: float | None = None, min_ramp: float | None = None,
                  ramp_speed: float = 0.5, curbs: bool = False, min_curb: float | None = None,
                  approach_distance: float = 0.3) -> FittingTable:
    """The fitting table of ``users`` = [(stature m, mass kg or None for BMI 25)] in chair ``base`` over
    ``offsets`` [m] (default −0.05…+0.15, 21), with the motor limit ``torque_max`` [N·m], the required
    static rearward margin ``margin`` [m] and, when given, the minimum rearward tipping angle
    ``min_rear_stability`` [°] (a criterion, column stability_ok) and the ramp ``min_ramp`` [°] the
    wheelie must hold both ways at ``ramp_speed`` [m/s] (a criterion, column ramp_ok). With ``curbs``
    (or a ``min_curb``) each offset also gets the highest curb mounted from ``approach_distance`` [m]
    (about 2 s an offset: a bisection of curb OCPs, started from the neighbouring offset's limit) and,
    with ``min_curb`` [m], the criterion curb_ok. ``progress(i, n)`` is called after each user.

    The lift-off OCP is solved only where τ_nf ≤ ``torque_max``: elsewhere the row already fails
    torque_ok, so the OCP cannot change its verdict, and IPOPT would spend 100–550 iterations on a
    problem at or past the edge of feasibility; ocp_feasible is then empty (not asked), J NaN.
    Returns a FittingTable."""
    from wheeliekit.ocp.curb import CurbOptions, CurbProblem, largest_curb
    from wheeliekit.control.state_feedback import StateFeedback
    from wheeliekit.control.wheelie import PAPER_K
    from wheeliekit.robustness.ramps import largest_ramps
    ramp_law = StateFeedback(np.asarray(PAPER_K, float), torque_max=torque_max, name="paper")
    if min_curb is not None:
        curbs = True
    curb_problem = CurbProblem(CurbOptions(curb_distance=approach_distance)) if curbs else None
    offsets = np.round(np.linspace(-0.05, 0.15, 21), 6) if offsets is None else np.asarray(offsets, float)
    problem = LiftoffProblem(LiftoffOptions(torque_max=torque_max, max_iter=500))
    rows = []
    for i, (stature, mass) in enumerate(users):
        warm, bodies, curb_guess = None, [], None
        for d in offsets:
            params = base.replace(**{"user.stature": float(stature), "user.mass": mass,
                                     "user.offset": float(d)})
            body = compose(params)
            bodies.append(body)
            tau = liftoff_torque_of(body).tau_liftoff
            result = None
            if tau <= torque_max:
                result = problem.solve(body, warm_start=warm if warm is not None and warm.success else None)
                warm = result
            m = params.user.body_mass
            stability = stability_of(body, 2.0 * params.chair.wheel_mass, float(d))
            curb = np.nan
            if curb_problem is not None:
                limit = largest_curb(params, torque_max, problem=curb_problem, tol=0.01, guess=curb_guess)
                curb, curb_guess = limit.height, (limit.height if limit.height > 0 else None)
            rows.append({"user": f"{stature:.2f} m / {m:.0f} kg", "stature": stature, "mass": m,
                         "offset": float(d), "tau_liftoff": tau, "torque_ok": tau <= torque_max,
                         "J": result.J if result is not None and result.success else np.nan,
                         "ocp_feasible": pd.NA if result is None else result.success,
                         "margin": body.dx_cg, "margin_ok": body.dx_cg >= margin,
                         "rear_stability_deg": stability.rear_tip_deg,
                         "forward_stability_deg": stability.forward_tip_deg, "max_curb_m": curb})
        for row, ramp in zip(rows[-len(bodies):], largest_ramps(bodies, ramp_law, ramp_speed)):
            up, down = np.degrees(ramp.up), np.degrees(ramp.down)
            row.update(max_ramp_up_deg=float(up), max_ramp_down_deg=float(down), max_ramp_deg=float(min(up, down)))
        if progress:
            progress(i + 1, len(users))
    frame = pd.DataFrame(rows).astype({"ocp_feasible": "boolean"})
    frame["ok"] = (frame["torque_ok"] & frame["ocp_feasible"] & frame["margin_ok"]).astype(bool)  # NA: torque fails
    if min_rear_stability is not None:
        frame.insert(frame.columns.get_loc("ok"), "stability_ok",
                     frame["rear_stability_deg"] >= min_rear_stability)
        frame["ok"] &= frame["stability_ok"]
    if min_ramp is not None:
        frame.insert(frame.columns.get_loc("ok"), "ramp_ok", frame["max_ramp_deg"] >= min_ramp)
        frame["ok"] &= frame["ramp_ok"]
    if min_curb is not None:
        frame.insert(frame.columns.get_loc("ok"), "curb_ok", frame["max_curb_m"] >= min_curb)
        frame["ok"] &= frame["curb_ok"]
    ranges = []
    for user, g in frame.groupby("user", sort=False):
        good = g[g["ok"]]
        ranges.append({"user": user, "stature": g["stature"].iloc[0], "mass": g["mass"].iloc[0],
                       "offset_min": good["offset"].min() if len(good) else np.nan,
                       "offset_max": good["offset"].max() if len(good) else np.nan, "n_ok": len(good)})
    return FittingTable(frame, pd.DataFrame(ranges), torque_max, margin, min_rear_stability, min_ramp, min_curb,
                        approach_distance)
