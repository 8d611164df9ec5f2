"""What a trunk motion buys the motor: the lift-off torque with the trunk held leaned (eqs 42, 62),
and the design table of the two-phase lift-off against the user's hip torque and the axle offset.

Static: the trunk held at ψ makes the upper body one rigid body again (TrunkBody.rigid_at), so
eqs 42 and 62 apply as they are. Dynamic: ocp/trunk_liftoff.py, solved for each offset with the
trunk locked (today's body, 'without') and for each hip-torque bound ('with'). The problems have
local optima, so each bound is solved from the locked answer and from its neighbours' (going up from
the tighter bound's, then down from the looser one's) and the best objective is kept.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from wheeliekit.models.trunk import TrunkBody, compose_trunk, trunk_phase1
from wheeliekit.ocp.trunk_liftoff import TrunkLiftoffOptions, TrunkLiftoffProblem, check_limits
from wheeliekit.params.trunk import TrunkParams
from wheeliekit.params.wheelie import WheelieParams
from wheeliekit.models.liftoff_torque import liftoff_torque_of

LEAN_COLUMNS = {
    "offset": ("m", "shoulder–rear axle offset, shoulder forward > 0"),
    "psi": ("rad", "trunk held at ψ relative to the frame (< 0: leaned back)"),
    "lean_deg": ("°", "the same angle in degrees"),
    "tau_liftoff": ("N·m", "lift-off torque with the trunk held at ψ (eq 62)"),
    "accel_liftoff": ("m/s²", "forward acceleration at lift-off (eq 42)"),
    "tau_change": ("N·m", "τ_nf at ψ minus τ_nf upright (ψ = 0), same offset"),
    "dx_cg": ("m", "upper body's centre of mass forward of the axle"),
    "h_cg": ("m", "upper body's centre of mass above the ground"),
    "hold_torque": ("N·m", "hip torque that holds the trunk at ψ at lift-off without a backrest "
                    "(τ = τ_nf; forward > 0)"),
}

DESIGN_COLUMNS = {
    "user": ("-", "user label: stature/mass"), "stature": ("m", "user stature"),
    "mass": ("kg", "user mass"), "offset": ("m", "shoulder–rear axle offset, shoulder forward > 0"),
    "hip_torque_max": ("N·m", "user's hip torque bound (the swept capacity)"),
    "objective": ("-", "what was minimised: effort (∫τ²) or peak (max |τ|)"),
    "success": ("-", "the trunk problem solved"),
    "J": ("N²·s", "motor effort ∫τ² with the trunk moving"),
    "peak_torque": ("N·m", "largest motor |τ| with the trunk moving"),
    "peak_hip_torque": ("N·m", "largest hip |τ_h| used"),
    "J_hip": ("N²·s", "the user's own effort ∫τ_h² with the trunk moving"),
    "hip_work": ("J", "the work of the user's hip on the trunk, ∫τ_h·ψ̇ dt"),
    "peak_hip_rate": ("N·m/s", "largest |dτ_h/dt| used (≤ trunk.hip_rate_max when bounded)"),
    "trunk_start_s": ("s", "how long before lift-off the trunk starts to move"),
    "psi_min_used": ("rad", "most backward trunk angle along the motion"),
    "psi_max_used": ("rad", "most forward trunk angle along the motion"),
    "J_rigid": ("N²·s", "motor effort with the trunk locked (today's rigid body)"),
    "peak_rigid": ("N·m", "largest motor |τ| with the trunk locked"),
    "hold_rigid": ("N·m", "largest hip (or backrest) torque the locked trunk needs"),
    "J_change": ("-", "J / J_rigid − 1"),
    "peak_change": ("-", "peak_torque / peak_rigid − 1"),
    "fits_motor": ("-", "peak_torque ≤ the motor limit (empty without a limit)"),
    "fits_motor_rigid": ("-", "peak_rigid ≤ the motor limit (empty without a limit)"),
}


@dataclass(frozen=True)
class LeanTorque:
    """τ_nf and x_nf (eqs 62, 42) with the trunk held at ψ, beside the upright trunk (SI)."""

    psi: float
    """The trunk's angle ψ relative to the frame [rad] (< 0: leaned back)."""
    tau_liftoff: float
    """Lift-off torque τ_nf with the trunk held at ψ [N·m] (eq 62)."""
    accel_liftoff: float
    """Forward acceleration x_nf at lift-off [m/s²] (eq 42)."""
    tau_upright: float
    """Lift-off torque with the trunk upright, ψ = 0 [N·m]."""
    hold_torque: float
    """Hip torque that holds the trunk at ψ at lift-off, without a backrest [N·m] (forward > 0)."""

    @property
    def tau_change(self) -> float:
        """N·m; negative when the lean lowers the lift-off torque."""
        return self.tau_liftoff - self.tau_upright

    def to_dict(self) -> dict:
        """Every field and tau_change (SI units, as in the fields' docstrings)."""
        return {**self.__dict__, "tau_change": self.tau_change}

    def to_frame(self) -> pd.DataFrame:
        """One row, the columns of ``to_dict``."""
        return pd.DataFrame([self.to_dict()])


def _lean_row(body: TrunkBody, psi: float) -> dict:
    held = body.rigid_at(psi)
    lt = liftoff_torque_of(held)
    unsupported = replace(body, k_b=0.0, c_b=0.0)  # the user's own torque, no backrest
    hold = trunk_phase1(True)([0, 0, psi, 0], [lt.tau_liftoff, 0], unsupported.to_vector(), [0, 0])[1]
    return {"psi": psi, "lean_deg": float(np.degrees(psi)), "tau_liftoff": lt.tau_liftoff,
            "accel_liftoff": lt.accel_liftoff, "dx_cg": lt.dx_cg, "h_cg": lt.h_cg, "hold_torque": float(hold)}


def lean_liftoff_torque(params: WheelieParams, psi: float, trunk: TrunkParams | None = None) -> LeanTorque:
    """τ_nf with the trunk held at ψ = ``psi`` (rad, < 0 back) for the parameter set ``params`` (eqs 42,
    62), the trunk split by ``trunk`` (default TrunkParams()). Returns a LeanTorque."""
    body = compose_trunk(params, trunk)
    row, upright = _lean_row(body, float(psi)), _lean_row(body, 0.0)
    return LeanTorque(float(psi), row["tau_liftoff"], row["accel_liftoff"], upright["tau_liftoff"],
                      row["hold_torque"])


@dataclass(frozen=True)
class LeanTable:
    """τ_nf over trunk lean × offset (long format, LEAN_COLUMNS)."""

    frame: pd.DataFrame = field(repr=False)
    """One row per offset × lean (LEAN_COLUMNS)."""

    def to_frame(self) -> pd.DataFrame:
        """A copy of the lean × offset rows (columns in LEAN_COLUMNS)."""
        return self.frame.copy()

    def to_dict(self) -> dict:
        """The lean × offset rows (LEAN_COLUMNS) as plain dicts."""
        return {"rows": self.frame.to_dict(orient="records")}

    def change_at(self, psi: float, offset: float) -> float:
        """τ_nf(ψ) − τ_nf(0) at the table's offset nearest ``offset`` [m], linear in ψ = ``psi`` [rad]
        between table rows, the end rows' value beyond them (N·m)."""
        offsets = self.frame["offset"].unique()
        g = self.frame[self.frame["offset"] == offsets[np.argmin(np.abs(offsets - offset))]]
        return float(np.interp(psi, g["psi"], g["tau_change"]))


def lean_torque_table(params: WheelieParams, leans=None, offsets=None,
                      trunk: TrunkParams | None = None) -> LeanTable:
    """τ_nf for leans [rad] (default −20°…+10° in 2.5° steps; ψ = 0 always) × offsets (default the
    user's offset, m) of the parameter set ``params``, the trunk split by ``trunk`` (default
    TrunkParams()). Returns a LeanTable."""
    leans = np.radians(np.arange(-20.0, 10.01, 2.5)) if leans is None else np.asarray(leans, float)
    offsets = [params.user.offset] if offsets is None else [float(d) for d in offsets]
    rows = []
    for d in offsets:
        body = compose_trunk(params.replace(**{"user.offset": d}), trunk)
        upright = _lean_row(body, 0.0)["tau_liftoff"]
        for psi in sorted({*map(float, leans), 0.0}):
            row = _lean_row(body, psi)
            rows.append({"offset": d, **row, "tau_change": row["tau_liftoff"] - upright})
    return LeanTable(pd.DataFrame(rows, columns=list(LEAN_COLUMNS)))


@dataclass(frozen=True)
class TrunkDesignTable:
    """Motor effort and peak torque with and without the trunk motion, per user × offset × hip bound."""

    frame: pd.DataFrame = field(repr=False)
    """One row per user × offset × hip bound (DESIGN_COLUMNS)."""
    objective: str
    """What was minimised: effort (∫τ²) or peak (max |τ|)."""
    torque_max: float | None
    """The motor limit the 'fits' columns compare with [N·m]; None: none."""
    limits: dict
    """The TrunkParams swept, as a dict (hip_torque_max varies)."""

    def to_frame(self) -> pd.DataFrame:
        """A copy of the user × offset × hip-bound rows (columns in DESIGN_COLUMNS)."""
        return self.frame.copy()

    def to_dict(self) -> dict:
        """The objective, the motor limit [N·m], the TrunkParams swept and every row (DESIGN_COLUMNS)
        as plain dicts."""
        return {"objective": self.objective, "torque_max": self.torque_max, "limits": self.limits,
                "rows": self.frame.to_dict(orient="records")}

    def motor_sizes(self) -> pd.DataFrame:
        """Peak motor torque (N·m) per user × offset: 'rigid' and one column per hip bound."""
        f = self.frame
        wide = f.pivot_table(index=["user", "offset"], columns="hip_torque_max", values="peak_torque",
                             aggfunc="first", sort=False)
        wide.columns = [f"trunk, |τ_h| ≤ {c:g} N·m" for c in wide.columns]
        rigid = f.groupby(["user", "offset"], sort=False)["peak_rigid"].first()
        return pd.concat([rigid.rename("rigid"), wide], axis=1).reset_index()


def _best(results):
    ok = [r for r in results if r is not None and r.success]
    return min(ok, key=lambda r: r.objective_value) if ok else next(r for r in results if r is not None)


def _better_than(result, rigid) -> bool:
    """True if a solved trunk motion costs no more than the locked trunk (the trunk never has to hurt)."""
    return result.success and (not rigid.success or result.objective_value <= rigid.objective_value)


def _via_free_rate(problem, body, bound: TrunkParams, rigid):
    """The bound solved from its own answer without the hip-rate bound: a start the rate-bounded
    solve misses from the locked trunk (e.g. 1509 instead of 61.6 N²·s for a reclined backrest, 10 N·m)."""
    free = problem.solve(body, bound.model_copy(update={"hip_rate_max": None}),
                         warm_start=rigid if rigid.success else None)
    return problem.solve(body, bound, warm_start=free) if free.success else None


def _offset_rows(problems, base: WheelieParams, stature: float, mass: float | None, offsets, hips,
                 objective: str, limits: TrunkParams, progress=None) -> list[dict]:
    """The design rows of one user over ``offsets`` [m]: at each, the locked trunk (from the default
    guess, so that an offset's rows never depend on which offsets were solved before it: the free
    problems are local and a locked start differing in the ninth digit can change their optimum)
    and every hip bound (see trunk_design_table)."""
    locked_problem, free_problem = problems
    rows = []
    for d in offsets:
        params = base.replace(**{"user.stature": float(stature), "user.mass": mass, "user.offset": d})
        body = compose_trunk(params, limits)
        rigid = locked_problem.solve(body, limits)
        previous, by_hip = None, {}
        for h in hips:  # up: from the tighter bound's answer (feasible here) and from the locked trunk
            bound = limits.model_copy(update={"hip_torque_max": h})
            tries = [free_problem.solve(body, bound, warm_start=w) for w in (previous, rigid)
                     if w is not None and w.success]
            best = _best(tries or [free_problem.solve(body, bound)])
            if limits.hip_rate_max is not None and not _better_than(best, rigid):
                best = _best([best, _via_free_rate(free_problem, body, bound, rigid)])
            by_hip[h], previous = best, best
        for lower, upper in zip(hips[-2::-1], hips[:0:-1]):  # down: from the looser bound's answer
            if by_hip[upper].success:
                bound = limits.model_copy(update={"hip_torque_max": lower})
                by_hip[lower] = _best([by_hip[lower], free_problem.solve(body, bound, warm_start=by_hip[upper])])
        m = params.user.body_mass
        for h, r in by_hip.items():
            ok = r.success
            rows.append({
                "user": f"{stature:.2f} m / {m:.0f} kg", "stature": float(stature), "mass": m,
                "offset": d, "hip_torque_max": h, "objective": objective, "success": ok,
                "J": r.J if ok else np.nan, "peak_torque": r.peak_torque if ok else np.nan,
                "peak_hip_torque": r.peak_hip_torque if ok else np.nan,
                "J_hip": r.J_hip if ok else np.nan, "hip_work": r.hip_work if ok else np.nan,
                "peak_hip_rate": r.peak_hip_rate if ok else np.nan,
                "trunk_start_s": r.trunk_start_s if ok else np.nan,
                "psi_min_used": r.psi_range_used[0] if ok else np.nan,
                "psi_max_used": r.psi_range_used[1] if ok else np.nan,
                "J_rigid": rigid.J if rigid.success else np.nan,
                "peak_rigid": rigid.peak_torque if rigid.success else np.nan,
                "hold_rigid": rigid.peak_hip_torque if rigid.success else np.nan})
        if progress:
            progress()
    return rows


_POOL_PROBLEMS: tuple | None = None  # the problems a forked worker inherits (built before the fork)


def _pool_run(job) -> list[dict]:
    return _offset_rows(_POOL_PROBLEMS, *job)


def trunk_design_table(base: WheelieParams, users: list[tuple[float, float | None]], hip_torques,
                       offsets=None, objective: str = "effort", torque_max: float | None = None,
                       limits: TrunkParams | dict | None = None, options: dict | None = None,
                       progress=None, workers: int = 1) -> TrunkDesignTable:
    """users = [(stature m, mass kg or None for BMI)]; hip_torques in N·m (ascending); offsets in m
    (default the base's). ``options`` go to TrunkLiftoffOptions (e.g. nodes). Each offset is solved
    on its own, so ``workers`` > 1 splits each user's offsets into that many runs solved in forked
    processes with the same rows. ``progress(done, total)`` after each offset (each run with workers).

    ``objective``: "effort" (∫τ²) or "peak" (max |τ|); ``torque_max``: the motor limit the 'fits'
    columns compare with [N·m] (None: no comparison; the problems themselves are not bounded by it);
    ``limits``: the TrunkParams (or a dict of its fields) whose hip_torque_max is swept (default
    TrunkParams()). Returns a TrunkDesignTable."""
    global _POOL_PROBLEMS
    hips = sorted(float(h) for h in hip_torques)
    offsets = [base.user.offset] if offsets is None else [float(d) for d in offsets]
    common = {"objective": objective, "torque_max": None, **(options or {})}
    free_options = TrunkLiftoffOptions(**common)
    limits = check_limits(free_options, limits)
    problems = (TrunkLiftoffProblem(TrunkLiftoffOptions(**{**common, "locked": True})),
                TrunkLiftoffProblem(free_options))
    total, done = len(users) * len(offsets), [0]
    workers = max(1, min(int(workers), len(offsets)))
    if workers == 1:
        def tick():
            done[0] += 1
            if progress:
                progress(done[0], total)
        rows = [row for stature, mass in users
                for row in _offset_rows(problems, base, stature, mass, offsets, hips, objective, limits, tick)]
    else:
        import multiprocessing

        runs = [list(run) for run in np.array_split(offsets, workers)]
        jobs = [(base, stature, mass, run, hips, objective, limits) for stature, mass in users for run in runs]
        _POOL_PROBLEMS = problems
        try:
            with multiprocessing.get_context("fork").Pool(workers) as pool:
                parts = []
                for job, part in zip(jobs, pool.imap(_pool_run, jobs)):
                    parts.append(part)
                    done[0] += len(job[3])
                    if progress:
                        progress(done[0], total)
        finally:
            _POOL_PROBLEMS = None
        rows = [row for part in parts for row in part]
    frame = pd.DataFrame(rows)
    frame["J_change"] = frame["J"] / frame["J_rigid"] - 1.0
    frame["peak_change"] = frame["peak_torque"] / frame["peak_rigid"] - 1.0
    if torque_max is not None:
        frame["fits_motor"] = frame["peak_torque"] <= torque_max
        frame["fits_motor_rigid"] = frame["peak_rigid"] <= torque_max
    else:
        frame["fits_motor"] = frame["fits_motor_rigid"] = None
    return TrunkDesignTable(frame[list(DESIGN_COLUMNS)], objective, torque_max, limits.model_dump())
