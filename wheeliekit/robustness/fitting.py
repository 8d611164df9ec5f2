"""Design tables for wheelchair fitting: where to put the rear axle for a user so that an assisted
wheelie stays within the motor and the chair stays safe (seed 000's models, eqs 42, 62 and the OCP).

For each user and shoulder–axle offset: (a) the lift-off torque τ_nf ≤ the motor's limit;
(b) the minimum-effort lift-off with |τ| ≤ the limit is feasible; (c) the rearward static
stability margin — how far the centre of mass sits ahead of the rear axle with four wheels down,
dx_cg — is at least the required margin. Each row also carries the occupied chair's static tipping
angles (``models.stability``: platform slopes at which it tips backward and forward, brakes on) and
the steepest ramps the wheelie holds up and down (``robustness.ramps``: the paper's gains saturated at
the motor's limit, 0.5 m/s, every offset of a user in one batch call).

(d) The rearward tipping angle is a criterion by default: a chair that tips backwards at rest on the
steepest slope it must handle, brakes on, is not a safe fitting, wheelie or not. The required angle
is that slope — the ramp the table is asked for, else a 1:12 ramp (4.76°, the steepest slope
accessibility codes allow for a ramp) — plus a margin (default 1°, a chosen reserve, not a figure
of a standard), unless a minimum is given outright. A minimum ramp and a curb are further criteria
when given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from wheeliekit.models import compose
from wheeliekit.ocp.liftoff import LiftoffOptions, LiftoffProblem
from wheeliekit.params.wheelie import WheelieParams
from wheeliekit.models.liftoff_torque import liftoff_torque_of
from wheeliekit.models.stability import stability_of

FITTING_COLUMNS = {
    "user": ("-", "user label: [name:] stature / mass (BMI)"), "stature": ("m", "user stature"),
    "mass": ("kg", "user mass"), "bmi": ("kg/m²", "user body-mass index, mass / stature²"),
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
    "stability_ok": ("-", "rearward tipping angle ≥ the required minimum: the steepest slope asked for (the "
                          "required ramp, else a 1:12 ramp, 4.76°) plus the tipping margin (default 1°), or the "
                          "minimum given; a chair that tips backwards at rest on that slope, brakes on, fails"),
    "max_ramp_up_deg": ("°", "steepest uphill ramp held in a wheelie at the ramp speed (robustness.ramps."
                             "held_on_ramp: no fall, touchdown or roll-back, 2 m climbed, the speed within ±10 %; "
                             "0: none, e.g. no lift-off within the motor; empty: the ramps were not searched, "
                             "searched only with ramps (CLI --ramps) or a required ramp)"),
    "ramp_up_by": ("-", "what ended the uphill search: the first slope not held's reason and bound, e.g. "
                        "'speed (controller)', 'touchdown (tipping)'; empty: held to the search's end, or not "
                        "searched (max_ramp_up_deg empty)"),
    "max_ramp_down_deg": ("°", "steepest downhill ramp held in a wheelie"),
    "ramp_down_by": ("-", "what ended the downhill search (as ramp_up_by)"),
    "max_ramp_deg": ("°", "steepest ramp held both ways: the smaller of the two"),
    "ramp_ok": ("-", "max_ramp_deg ≥ the required ramp (only with a required ramp)"),
    "casters_over_m": ("m", "highest curb the casters are carried over from the approach distance, from rest, "
                            "within the motor's limit, ending where the paper's balancing law can catch the chair "
                            "(ocp.curb.curb_limits: below the feasibility frontier, a height counted by its minimum-effort "
                            "ascent; to 1 cm; 0: none; NaN: not searched)"),
    "max_curb_m": ("m", "highest curb the whole chair mounts: the casters over (casters_over_m) and then the rear "
                        "wheels up the step, with the casters on the top, the run-up's momentum and the motor's "
                        "limit (ocp.curb.curb_limits, sim.rear_climb; to 1 cm; 0: none; NaN: not searched)"),
    "curb_ok": ("-", "max_curb_m ≥ the required curb: the whole chair mounts it (only with a required curb)"),
    "dynamic_rear_score": ("-", "worst score of the dynamic battery's backward manoeuvres (robustness."
                                "dynamic_stability: a start up the slope and a braked roll-back, at the motor's limit, "
                                "slopes 0–10°, without assist and with the paper's gains): 3 no lift, 2 a transient "
                                "lift, 1 a wheelie that persists, 0 a backward tip; empty: not asked (CLI --dynamic)"),
    "dynamic_forward_score": ("-", "worst score of its forward manoeuvres (a stop from 1.5 m/s down the slope, braking "
                                   "at the motor's limit: 3 the rear wheels keep their load, 2 they unload (would "
                                   "skid) or lift and land, 0 a forward tip; coasting at 1 m/s off a 5 and a 10 cm "
                                   "step down: 3 no lift, 2 a transient lift, 1 the casters up at the end, 0 a tip "
                                   "either way; coasting at 1.5 m/s into a 2 cm block met by the casters: 3 no lift, "
                                   "2 the rear wheels hop 5 mm or more, 0 a tip either way); empty: not asked"),
    "dynamic_ok": ("-", "both dynamic scores ≥ the required score (only with a required score, --min-dynamic-score)"),
    "ok": ("-", "all criteria: torque_ok, ocp_feasible, margin_ok, stability_ok (and ramp_ok, curb_ok, dynamic_ok when "
                "required)"),
    # with an uncertainty (wheeliekit.uncertainty.outcomes.fitting_probabilities)
    "tau_liftoff_sd": ("N·m", "first-order standard deviation of tau_liftoff"),
    "margin_sd": ("m", "first-order standard deviation of margin"),
    "rear_stability_deg_sd": ("°", "first-order standard deviation of rear_stability_deg"),
    "p_torque_ok": ("-", "P(τ_nf ≤ motor limit), first order (normal)"),
    "p_margin_ok": ("-", "P(margin ≥ required), first order"),
    "p_stability_ok": ("-", "P(rearward tipping angle ≥ the required minimum), first order"),
}
DESIGN_SLOPE_DEG = math.degrees(math.atan(1.0 / 12.0))  # ° — a 1:12 ramp, the steepest a ramp may be in
# accessibility codes: the slope the tipping criterion guards against when no --ramp is asked for
TIPPING_MARGIN_DEG = 1.0  # ° — the reserve above that slope (a chosen default, not a standard's figure)


def required_rear_stability(min_ramp: float | None = None, tipping_margin: float = TIPPING_MARGIN_DEG) -> float:
    """The rearward tipping angle [°] a fitting needs by default: the steepest slope it must handle — the
    required ramp ``min_ramp`` [°] when given, else a 1:12 ramp (DESIGN_SLOPE_DEG, 4.76°) — plus
    ``tipping_margin`` [°]."""
    return (DESIGN_SLOPE_DEG if min_ramp is None else float(min_ramp)) + float(tipping_margin)


# the criterion each verdict column stands for, in limit_low_by / limit_high_by
CRITERION_NAMES = {"torque_ok": "motor", "ocp_feasible": "lift-off", "margin_ok": "margin",
                   "stability_ok": "tipping", "ramp_ok": "ramp", "curb_ok": "curb", "dynamic_ok": "dynamic"}
GRID_EDGE = "grid edge"
RANGE_COLUMNS = {"user": ("-", "the user's label ([name:] stature / mass (BMI))"),
                 "stature": ("m", "the user's standing height"),
                 "mass": ("kg", "the user's body mass"),
                 "bmi": ("kg/m²", "the user's body-mass index, mass / stature²"),
                 "offset_min": ("m", "smallest offset meeting all criteria"),
                 "offset_max": ("m", "largest offset meeting all criteria"),
                 "n_ok": ("-", "offsets meeting all criteria"),
                 "tolerance_m": ("m", "offset_max − offset_min: how far the axle may sit from a fitting offset and "
                                      "still fit, to the grid's spacing; 0 when one grid offset fits (no tolerance); "
                                      "NaN when none does"),
                 "limit_low_by": ("-", "what ends the range below offset_min: the criteria failing at the grid "
                                       "offset just below it, joined by '+' (motor: torque_ok, lift-off: "
                                       "ocp_feasible, margin: margin_ok, tipping: stability_ok, ramp: ramp_ok, curb: "
                                       "curb_ok, dynamic: dynamic_ok), or 'grid edge' when offset_min is the grid's first offset; empty "
                                       "when no offset fits"),
                 "limit_high_by": ("-", "what ends the range above offset_max (as limit_low_by; 'grid edge' when "
                                        "offset_max is the grid's last offset)"),
                 "low_at_grid_edge": ("-", "offset_min is the grid's first offset: the range may go further down "
                                           "(widen --offsets)"),
                 "high_at_grid_edge": ("-", "offset_max is the grid's last offset: the range may go further up"),
                 "recommended_offset": ("m", "the grid offset meeting all criteria nearest the middle of the range, "
                                             "(offset_min + offset_max) / 2 (the lower of two equally near); NaN when "
                                             "no offset fits")}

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
    min_rear_stability: float = DESIGN_SLOPE_DEG + TIPPING_MARGIN_DEG
    """The minimum rearward tipping angle [°] (stability_ok)."""
    min_ramp: float | None = None
    """The ramp the wheelie must hold both ways [°]; None: not a criterion."""
    min_curb: float | None = None
    """The curb the casters must be carried over [m]; None: not a criterion."""
    approach_distance: float = 0.3
    """The casters' leading point to the curb face at the start [m]."""
    rear_stability_basis: str = ""
    """Where min_rear_stability comes from, in words ("a 1:12 ramp (4.76°) + 1° margin", "given")."""
    min_dynamic_score: int | None = None
    """The dynamic score both directions must reach [-] (dynamic_ok); None: not a criterion."""

    def to_frame(self) -> pd.DataFrame:
        """A copy of the user × offset rows (columns in FITTING_COLUMNS)."""
        return self.frame.copy()

    def to_dict(self) -> dict:
        """The limits, the ranges and every user × offset row, as plain dicts."""
        return {"torque_max": self.torque_max, "margin": self.margin,
                "min_rear_stability": self.min_rear_stability, "min_ramp": self.min_ramp,
                "min_curb": self.min_curb, "approach_distance": self.approach_distance,
                "rear_stability_basis": self.rear_stability_basis, "min_dynamic_score": self.min_dynamic_score,
                "ranges": self.ranges.to_dict(orient="records"),
                "rows": self.frame.to_dict(orient="records")}


def fitting_table(base: WheelieParams, users: list[tuple], torque_max: float,
                  margin: float, offsets=None, progress=None,
                  min_rear_stability: float | None = None, min_ramp: float | None = None,
                  ramp_speed: float = 0.5, curbs: bool = False, min_curb: float | None = None,
                  approach_distance: float = 0.3, offset_progress=None,
                  tipping_margin: float = TIPPING_MARGIN_DEG, push_torque: float = 0.0,
                  workers: int = 1, curb_frontier: bool = True, ramps: bool = False, dynamic: bool = False,
                  min_dynamic_score: int | None = None) -> FittingTable:
    """The fitting table of ``users`` = [(stature m, mass kg or None for the chair's BMI[, name])] in chair
    ``base`` over
    ``offsets`` [m] (default −0.05…+0.15, 21), with the motor limit ``torque_max`` [N·m], the required
    static rearward margin ``margin`` [m], the minimum rearward tipping angle ``min_rear_stability`` [°]
    (column stability_ok; None: ``required_rear_stability(min_ramp, tipping_margin)``, the steepest slope
    asked for plus ``tipping_margin`` [°]) and, when given, the ramp ``min_ramp`` [°] the
    wheelie must hold both ways at ``ramp_speed`` [m/s] (a criterion, column ramp_ok). With ``ramps``
    (or a ``min_ramp``) each offset also gets the steepest ramps held up and down (max_ramp_up_deg,
    max_ramp_down_deg, max_ramp_deg; ``robustness.ramps.largest_ramps``, all the user's offsets ×
    slopes in one batch call); without them those columns are empty. With ``curbs``
    (or a ``min_curb``) each offset also gets the highest curb whose casters are carried over from
    ``approach_distance`` [m] (casters_over_m) and the highest the whole chair mounts, the rear wheels
    climbing it after them with the user adding ``push_torque`` [N·m] on the hand rims (max_curb_m;
    ``ocp.curb.curb_limits``: the feasibility frontier, one OCP with the height a variable warm-started
    from the neighbouring offset's, then bisections of curb OCPs below it started from that offset's
    limit) and, with ``min_curb`` [m], the criterion curb_ok on the whole chair. ``progress(i, n)`` is
    called after each user, and ``offset_progress(k, total)`` after each offset (k of total = users ×
    offsets). With ``workers`` > 1 the users are shared among that many spawned processes (each builds
    its problems once); the rows are the same. ``curb_frontier`` False: the curb limits by the
    bisections alone (``curb_limits(frontier=False)``, the reference the frontier search is checked and
    timed against). With ``dynamic`` (or a ``min_dynamic_score``) each offset also gets the dynamic
    battery at ``torque_max`` (``robustness.dynamic_stability.dynamic_battery``, its default slopes and
    both controllers): dynamic_rear_score and dynamic_forward_score, the worst over its backward and its
    forward manoeuvres (24 runs and 8 step-down runs, about 12 s an offset); without it those columns are empty. With
    ``min_dynamic_score`` [-] (0–3) both must reach it (dynamic_ok).

    The lift-off OCP is solved only where τ_nf ≤ ``torque_max``: elsewhere the row already fails
    torque_ok, so the OCP cannot change its verdict, and IPOPT would spend 100–550 iterations on a
    problem at or past the edge of feasibility; ocp_feasible is then empty (not asked), J NaN.
    Returns a FittingTable."""
    if min_curb is not None:
        curbs = True
    ramps = ramps or min_ramp is not None
    dynamic = dynamic or min_dynamic_score is not None
    offsets = np.round(np.linspace(-0.05, 0.15, 21), 6) if offsets is None else np.asarray(offsets, float)
    job = _UserRows(base, tuple(offsets), torque_max, margin, ramp_speed, curbs, approach_distance, push_torque,
                    curb_frontier, ramps, dynamic)
    total = len(users) * len(offsets)
    rows = []
    if workers > 1 and len(users) > 1:
        rows = _pooled_rows(job, users, workers, total, progress, offset_progress)
    else:
        for i, user in enumerate(users):
            done = i * len(offsets)
            rows += job(user, (lambda j: offset_progress(done + j, total)) if offset_progress else None)
            if progress:
                progress(i + 1, len(users))
    frame = pd.DataFrame(rows).astype({"ocp_feasible": "boolean", "dynamic_rear_score": "Int64",
                                       "dynamic_forward_score": "Int64"})
    frame["ok"] = (frame["torque_ok"] & frame["ocp_feasible"] & frame["margin_ok"]).astype(bool)  # NA: torque fails
    if min_rear_stability is None:
        min_rear_stability = required_rear_stability(min_ramp, tipping_margin)
        slope = (f"the required {min_ramp:g}° ramp" if min_ramp is not None
                 else f"a 1:12 ramp ({DESIGN_SLOPE_DEG:.2f}°)")
        basis = f"{slope} + {tipping_margin:g}° margin"
    else:
        basis = "given"
    frame.insert(frame.columns.get_loc("ok"), "stability_ok", frame["rear_stability_deg"] >= min_rear_stability)
    frame["ok"] &= frame["stability_ok"]
    if min_ramp is not None:
        frame.insert(frame.columns.get_loc("ok"), "ramp_ok", frame["max_ramp_deg"] >= min_ramp)
        frame["ok"] &= frame["ramp_ok"]
    if min_curb is not None:
        frame.insert(frame.columns.get_loc("ok"), "curb_ok", frame["max_curb_m"] >= min_curb)
        frame["ok"] &= frame["curb_ok"]
    if min_dynamic_score is not None:
        frame.insert(frame.columns.get_loc("ok"), "dynamic_ok",
                     ((frame["dynamic_rear_score"] >= min_dynamic_score)
                      & (frame["dynamic_forward_score"] >= min_dynamic_score)).astype(bool))
        frame["ok"] &= frame["dynamic_ok"]
    ranges = [offset_range(user, g, offsets) for user, g in frame.groupby("user", sort=False)]
    return FittingTable(frame, pd.DataFrame(ranges), torque_max, margin, float(min_rear_stability), min_ramp,
                        min_curb, approach_distance, basis, min_dynamic_score)


def _pooled_rows(job, users, workers: int, total: int, progress=None, offset_progress=None) -> list[dict]:
    """``job``'s rows of every user, the users shared among ``workers`` spawned processes, in the users'
    order; each offset a worker finishes is counted through a managed queue, so ``offset_progress(k,
    total)`` still comes offset by offset, and ``progress(i, n)`` as users finish."""
    import multiprocessing
    import queue
    from concurrent.futures import ProcessPoolExecutor

    context = multiprocessing.get_context("spawn")
    with context.Manager() as manager, ProcessPoolExecutor(min(workers, len(users)), mp_context=context) as pool:
        ticks = manager.Queue()
        futures = [pool.submit(job, user, None, ticks) for user in users]
        done, finished = 0, 0
        while finished < len(futures) or done < total:
            try:
                ticks.get(timeout=0.5)
                done += 1
                if offset_progress:
                    offset_progress(done, total)
            except queue.Empty:
                pass
            now = sum(f.done() for f in futures)
            if progress and now > finished:
                progress(now, len(users))
            finished = now
            failed = [f for f in futures if f.done() and f.exception() is not None]
            if failed:
                raise failed[0].exception()
        return [row for future in futures for row in future.result()]


@dataclass(frozen=True)
class _UserRows:
    """One user's rows of the fitting table (picklable, for a worker process): every offset's lift-off
    torque and OCP, margin, tipping angles and, with ``curbs``, curb limits; then, with ``ramps``, the
    ramps of all the user's offsets in one batch call. The problems are built on first use in each
    process."""

    base: WheelieParams
    offsets: tuple
    torque_max: float
    margin: float
    ramp_speed: float
    curbs: bool
    approach_distance: float
    push_torque: float
    curb_frontier: bool = True
    ramps: bool = False
    dynamic: bool = False

    def __call__(self, user: tuple, offset_done=None, ticks=None) -> list[dict]:
        """The rows of ``user`` = (stature m, mass kg or None[, name]); ``offset_done(j)`` after the j-th
        offset, and one item put on the queue ``ticks`` (a worker's way to report it)."""
        problem, curb_problem = _problems(self.torque_max, self.approach_distance if self.curbs else None)
        stature, mass, name = (*user, None)[:3]
        rows, warm, bodies, curb_guess, frontier = [], None, [], None, None
        for j, d in enumerate(self.offsets):
            params = self.base.replace(**{"user.stature": float(stature), "user.mass": mass,
                                          "user.offset": float(d)})
            body = compose(params)
            bodies.append(body)
            tau = liftoff_torque_of(body).tau_liftoff
            result = None
            if tau <= self.torque_max:
                result = problem.solve(body, warm_start=warm if warm is not None and warm.success else None)
                warm = result
            m = params.user.body_mass
            stability = stability_of(body, 2.0 * params.chair.wheel_mass, float(d))
            casters, curb = np.nan, np.nan
            if curb_problem is not None:
                from wheeliekit.ocp.curb import curb_limits

                limits = curb_limits(params, self.torque_max, problem=curb_problem, tol=0.01, guess=curb_guess,
                                     push_torque=self.push_torque, frontier=self.curb_frontier,
                                     frontier_start=frontier)
                casters, curb = limits.casters_over.height, limits.whole_chair.height
                curb_guess, frontier = (casters if casters > 0 else None), limits.frontier
            dynamic = self._dynamic(params) if self.dynamic else (pd.NA, pd.NA)
            rows.append({"user": user_label(stature, m, name), "stature": stature, "mass": m,
                         "bmi": m / stature ** 2, "offset": float(d),
                         "tau_liftoff": tau, "torque_ok": tau <= self.torque_max,
                         "J": result.J if result is not None and result.success else np.nan,
                         "ocp_feasible": pd.NA if result is None else result.success,
                         "margin": body.dx_cg, "margin_ok": body.dx_cg >= self.margin,
                         "rear_stability_deg": stability.rear_tip_deg,
                         "forward_stability_deg": stability.forward_tip_deg, "casters_over_m": casters,
                         "max_curb_m": curb, **_NO_RAMPS,
                         "dynamic_rear_score": dynamic[0], "dynamic_forward_score": dynamic[1]})
            if offset_done:
                offset_done(j + 1)
            if ticks is not None:
                ticks.put(1)
        if self.ramps:
            self._add_ramps(rows, bodies)
        return rows

    def _dynamic(self, params: WheelieParams) -> tuple[int, int]:
        """(rear, forward): the dynamic battery's worst scores [-] of ``params`` at the motor's limit."""
        from wheeliekit.robustness.dynamic_stability import dynamic_battery, dynamic_scores

        return dynamic_scores(dynamic_battery(params, self.torque_max))

    def _add_ramps(self, rows: list[dict], bodies: list) -> None:
        """Each row's steepest ramps held up and down, every offset × slope in one batch call."""
        from wheeliekit.control.state_feedback import StateFeedback
        from wheeliekit.control.wheelie import PAPER_K
        from wheeliekit.robustness.ramps import largest_ramps

        ramp_law = StateFeedback(np.asarray(PAPER_K, float), torque_max=self.torque_max, name="paper")
        tips = [np.radians(row["rear_stability_deg"]) for row in rows]
        for row, ramp in zip(rows, largest_ramps(bodies, ramp_law, self.ramp_speed, rear_tips=tips)):
            up, down = np.degrees(ramp.up), np.degrees(ramp.down)
            row.update(max_ramp_up_deg=float(up), ramp_up_by=_ended(ramp.up_reason, ramp.up_bound),
                       max_ramp_down_deg=float(down), ramp_down_by=_ended(ramp.down_reason, ramp.down_bound),
                       max_ramp_deg=float(min(up, down)))


_NO_RAMPS = {"max_ramp_up_deg": np.nan, "ramp_up_by": "", "max_ramp_down_deg": np.nan, "ramp_down_by": "",
             "max_ramp_deg": np.nan}  # a row's ramp columns when the ramps are not searched


_PROBLEMS: dict = {}


def _problems(torque_max: float, approach_distance: float | None):
    """The lift-off problem with the bound ``torque_max`` [N·m] and, for an ``approach_distance`` [m],
    the curb problem: built once per process and kept."""
    key = (float(torque_max), approach_distance)
    if key not in _PROBLEMS:
        if approach_distance is not None:
            from wheeliekit.ocp.curb import CurbOptions, CurbProblem
        curb = CurbProblem(CurbOptions(curb_distance=approach_distance)) if approach_distance is not None else None
        _PROBLEMS[key] = (LiftoffProblem(LiftoffOptions(torque_max=torque_max, max_iter=500)), curb)
    return _PROBLEMS[key]


def _ended(reason: str, bound: str) -> str:
    """A ramp search's end as one label: "speed (controller)"; "" when it held to the search's end."""
    return f"{reason} ({bound})" if reason else ""


def user_label(stature: float, mass: float, name: str | None = None) -> str:
    """A user's label: ``name``: (when given) ``stature`` [m] / ``mass`` [kg] (BMI mass / stature² [kg/m²]),
    e.g. "1.60 m / 51 kg (BMI 20)"."""
    label = f"{stature:.2f} m / {mass:.0f} kg (BMI {mass / stature ** 2:.0f})"
    return f"{name}: {label}" if name else label


def failing_criteria(row) -> str:
    """The criteria that fail in one user × offset row, as CRITERION_NAMES joined by '+'."""
    names = [name for column, name in CRITERION_NAMES.items()
             if column in row.index and not pd.isna(row[column]) and not bool(row[column])]
    return "+".join(names)


def offset_range(user: str, rows: pd.DataFrame, offsets) -> dict:
    """The range of offsets meeting all criteria for one ``user`` (its label) from its rows ``rows`` of a
    fitting frame (FITTING_COLUMNS, one per offset of the grid ``offsets`` [m], in order): one record with
    RANGE_COLUMNS — offset_min, offset_max [m], n_ok, what ends each side (limit_low_by, limit_high_by:
    the criteria failing at the neighbouring grid offset, or 'grid edge'), whether a side is the grid's
    edge, and recommended_offset [m], the fitting grid offset nearest the middle of the range."""
    rows = rows.reset_index(drop=True)
    good = rows.index[rows["ok"].astype(bool)]
    first = rows["stature"].iloc[0], rows["mass"].iloc[0]
    out = {"user": user, "stature": first[0], "mass": first[1], "bmi": first[1] / first[0] ** 2,
           "offset_min": np.nan, "offset_max": np.nan, "n_ok": len(good), "tolerance_m": np.nan,
           "limit_low_by": None,
           "limit_high_by": None, "low_at_grid_edge": False, "high_at_grid_edge": False,
           "recommended_offset": np.nan}
    if not len(good):
        return out
    lo, hi = good.min(), good.max()
    ok_offsets = rows.loc[good, "offset"].to_numpy(float)
    middle = 0.5 * (rows.loc[lo, "offset"] + rows.loc[hi, "offset"])
    distance = np.round(np.abs(ok_offsets - middle), 9)
    out.update(offset_min=float(rows.loc[lo, "offset"]), offset_max=float(rows.loc[hi, "offset"]),
               tolerance_m=float(rows.loc[hi, "offset"] - rows.loc[lo, "offset"]),
               low_at_grid_edge=bool(lo == 0), high_at_grid_edge=bool(hi == len(rows) - 1),
               limit_low_by=GRID_EDGE if lo == 0 else failing_criteria(rows.loc[lo - 1]),
               limit_high_by=GRID_EDGE if hi == len(rows) - 1 else failing_criteria(rows.loc[hi + 1]),
               recommended_offset=float(ok_offsets[np.flatnonzero(distance == distance.min())[0]]))
    return out


MAX_USERS = 200  # users of one --users file: a table of 200 runs about 7 minutes (half an hour with --curbs)


def read_users(path) -> list[tuple[float, float, str | None]]:
    """The users of a clinic's CSV file ``path``: columns ``stature`` [m] and ``mass`` [kg] or ``bmi``
    [kg/m²] (mass = BMI·stature²; a row may give either where both columns exist), and optionally ``name``.
    Returns [(stature m, mass kg, name or None)], in the file's order. Raises ConfigError, naming the
    file and the row, for an unreadable file, a missing or repeated column, a row with more or fewer
    cells than the header, a repeated name, no rows, more than MAX_USERS rows or a value that is not a
    number (ranges are checked where the users are used)."""
    import csv
    from pathlib import Path

    from wheeliekit.errors import ConfigError

    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8-sig") as handle:
            rows = list(csv.reader(handle))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ConfigError(f"--users {path}: cannot read the file ({exc.__class__.__name__}: {exc})") from None
    header = [c.strip().lower() for c in rows[0]] if rows else []
    twice = sorted({c for c in header if header.count(c) > 1 and c})
    if twice:
        raise ConfigError(f"--users {path}: the column {twice[0]} appears twice in the header")
    records = []
    for line, row in enumerate(rows[1:], start=2):
        if not any(cell.strip() for cell in row):
            continue
        if len(row) != len(header):
            raise ConfigError(f"--users {path}, line {line}: {len(row)} cells, the header has {len(header)}")
        records.append((line, dict(zip(header, (cell.strip() for cell in row)))))
    if len(records) > MAX_USERS:
        raise ConfigError(f"--users {path}: {len(records)} users; a fitting table takes at most {MAX_USERS} "
                          f"(about 2 s each, 10 with --curbs): split the file")
    if "stature" not in header or not ({"mass", "bmi"} & set(header)):
        raise ConfigError(f"--users {path}: expected a CSV header with stature [m] and mass [kg] or bmi, "
                          f"and optionally name; found {', '.join(header) or 'no header'}")
    users, names = [], {}
    for line, record in records:
        try:
            stature = float(record["stature"])
            mass = float(record["mass"]) if record.get("mass") else None
            bmi = float(record["bmi"]) if mass is None and record.get("bmi") else None
        except ValueError:
            raise ConfigError(f"--users {path}, line {line}: stature, mass and bmi must be numbers") from None
        if mass is None and bmi is None:
            raise ConfigError(f"--users {path}, line {line}: give a mass [kg] or a bmi [kg/m²]")
        if not all(np.isfinite(v) for v in (stature, mass if mass is not None else bmi)):
            raise ConfigError(f"--users {path}, line {line}: stature, mass and bmi must be finite numbers")
        name = record.get("name") or None
        if name is not None and name in names:
            raise ConfigError(f"--users {path}, line {line}: the name {name!r} is already on line {names[name]}; "
                              "each user needs a name of their own")
        names[name] = line
        users.append((stature, mass if mass is not None else bmi * stature ** 2, name))
    if not users:
        raise ConfigError(f"--users {path}: no users (the file has a header but no rows)")
    return users
