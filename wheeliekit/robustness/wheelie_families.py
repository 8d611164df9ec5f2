"""The seed's closed-loop robustness scenario (paper §5.3): families of users and their grid.

Each case runs the hybrid simulation of the scenario with one controller — exactly (sim.hybrid) or
all cases at once (sim.wheelie_batch) — and reports the effort of the rise, peak torque, the peak
|φ| after the push, settling times and whether the chair stayed up, with the reason when it did not.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from wheeliekit.control.wheelie import paper_gains, wheelie_lqr
from wheeliekit.errors import UnknownNameError
from wheeliekit.models import WheelieBody, compose
from wheeliekit.ocp.gain_tuning import tune_gains
from wheeliekit.params.wheelie import WheelieParams
from wheeliekit.sim.hybrid import HybridOptions, HybridResult, simulate_wheelie
from wheeliekit.sim.scenario import Scenario
from wheeliekit.sim.wheelie_batch import Bands, WheelieBatchOptions, WheelieBatchResult, simulate_wheelie_batch

FAMILIES = {  # paper §5.3 (Figs. 5–7); the first value of each is the nominal
    "mass": ("user.mass", "kg", (75.0, 60.0, 90.0)),
    "stature": ("user.stature", "m", (1.75, 1.60, 1.90)),
    "offset": ("user.offset", "m", (0.0, -0.05, 0.05, 0.10)),
}

SUMMARY_COLUMNS = {
    "case": ("-", "case id"), "family": ("-", "mass, stature, offset or grid; user for a run's one case"),
    "value": ("-", "the family's parameter value (kg or m); the grid's label"),
    "nominal": ("-", "True for the nominal user"),
    "mass": ("kg", "user mass"), "stature": ("m", "user stature"),
    "offset": ("m", "shoulder–axle offset"), "controller": ("-", "gains used"),
    "stable": ("-", "stayed up and settled (see reason)"), "reason": ("-", "why not, or 'ok'"),
    "J_rise": ("N²·s", "∫τ² over the rise"), "peak_torque": ("N·m", "largest |τ| of the run"),
    "peak_torque_rise": ("N·m", "largest |τ| during the rise"),
    "peak_phi_after_push": ("rad", "largest |φ| after the push starts"),
    "settle_rise_s": ("s", "from 0 until |φ| stays within 0.005 rad"),
    "settle_speed_s": ("s", "from the reference step until |θ̇ − θ̇_r| stays within 2 %"),
    "settle_push_s": ("s", "from the push until |φ| stays within 10 % of its post-push peak"),
    "liftoff_s": ("s", "time of the first lift-off"), "touchdowns": ("-", "front wheels came down"),
    "fall_s": ("s", "time of the fall, if any"),
    "max_retreat": ("rad", "largest fall of the wheel angle θ below its running maximum: R·max_retreat is how "
                           "far the chair rolled back"),
    "final_theta": ("rad", "wheel angle θ at the end of the run (R·θ: the axle's travel)"),
    "final_dtheta": ("rad/s", "wheel speed θ̇ at the end of the run"),
}


@dataclass(frozen=True)
class StabilityCriterion:
    """What 'stable' means for a wheelie run (rad, rad/s)."""

    phi_band: float = 0.005
    """The |φ| band the rise settles into (settle_rise_s) [rad]."""
    push_band: float = 0.1
    """After the push: |φ| within this fraction of its post-push peak (settle_push_s) [-]."""
    speed_band: float = 0.02
    """|θ̇ − θ̇_r| band (settle_speed_s), relative to the step [-] (absolute, in rad/s, when r = 0)."""
    final_phi: float = 0.01
    """|φ(tf)| must be below this [rad]."""
    final_speed: float = 0.05
    """|θ̇(tf) − θ̇_r(tf)| must be below this [rad/s]."""
    touchdown_is_failure: bool = True
    """A touchdown of the front wheels fails the run."""


def settling_time(t, y, band: float, t_from: float, t_to: float) -> float:
    """Seconds from t_from until |y| stays within band up to t_to; NaN if it never does. ``t``: the
    sample times [s], ``y`` the samples (``band`` in their unit), ``t_from`` and ``t_to`` [s]."""
    t, y = np.asarray(t), np.asarray(y)
    window = (t >= t_from) & (t <= t_to)
    tw, yw = t[window], np.abs(y[window])
    if tw.size == 0 or yw[-1] > band:
        return float("nan")
    outside = np.flatnonzero(yw > band)
    return 0.0 if outside.size == 0 else float(tw[min(outside[-1] + 1, tw.size - 1)] - t_from)


def verdict(criterion: StabilityCriterion, *, finite: bool, fell: bool, t_end: float, lifted: bool,
            touchdown_s: float, final_phi: float, final_speed_error: float) -> tuple[bool, str]:
    """(stable, reason) from a run's outcome: the one rule for the exact and the batch simulator.

    The run's ``finite`` state, whether it ``fell`` (at ``t_end`` [s]), whether it ``lifted`` off, its
    first touchdown ``touchdown_s`` [s] (NaN: none), its ``final_phi`` [rad] and
    ``final_speed_error`` θ̇ − θ̇_r at the end [rad/s], judged by ``criterion``."""
    if not finite:
        return False, "non-finite state"
    if fell:
        return False, f"fall at t = {t_end:.3f} s (φ < −fall angle)"
    if not lifted:
        return False, "no lift-off: the torque never unloaded the casters"
    if criterion.touchdown_is_failure and np.isfinite(touchdown_s):
        return False, f"front wheels touched down at t = {touchdown_s:.3f} s"
    if abs(final_phi) > criterion.final_phi:
        return False, f"not settled: |φ(tf)| = {abs(final_phi):.4f} rad"
    if abs(final_speed_error) > criterion.final_speed:
        return False, f"not settled: |θ̇ − θ̇_r| at tf = {abs(final_speed_error):.4f} rad/s"
    return True, "ok"


def judge(run: HybridResult, scenario: Scenario, criterion: StabilityCriterion) -> tuple[bool, str]:
    """(stable, reason) of one exact ``run`` by ``criterion`` (``verdict``); ``scenario`` is not used."""
    f, ev = run.frame, run.events
    if run.outcome == "stalled":
        return False, (f"integration stalled at t = {run.t_end:.3f} s (the law switches faster than the "
                       "integrator can follow)")
    touchdowns = ev.loc[ev["kind"] == "touchdown", "t"]
    last = f.iloc[-1]
    return verdict(criterion, finite=bool(np.isfinite(f[["phi", "dphi", "dtheta", "tau"]].to_numpy()).all()),
                   fell=run.outcome == "fall", t_end=run.t_end, lifted=bool((ev["kind"] == "liftoff").any()),
                   touchdown_s=float(touchdowns.iloc[0]) if len(touchdowns) else float("nan"),
                   final_phi=float(last["phi"]), final_speed_error=float(last["dtheta"] - last["dtheta_ref"]))


def case_metrics(run: HybridResult, scenario: Scenario, criterion: StabilityCriterion) -> dict:
    """The stability metrics of one closed-loop wheelie run (rise, step, push and final bands of the
    criterion; rad, rad/s, N²·s): the exact ``run`` of ``scenario`` (its rise, reference step and
    push times), judged by ``criterion``. Returns a dict with the keys of SUMMARY_COLUMNS' metrics."""
    f, ev = run.frame, run.events
    t = f["t"].to_numpy()
    push_start = min((s.start for s in scenario.push), default=scenario.t_final)
    step_start = min((s.start for s in scenario.reference), default=scenario.t_final)
    step_end = min(push_start, scenario.t_final)
    rise = t <= scenario.t_rise
    after = t >= push_start
    peak_after = float(f.loc[after, "phi"].abs().max()) if after.any() else float("nan")
    ref = scenario.wheel_speed_reference(step_start) or 1.0
    stable, reason = judge(run, scenario, criterion)
    lifts = ev.loc[ev["kind"] == "liftoff", "t"]
    return {
        "stable": stable, "reason": reason,
        "J_rise": run.effort(0.0, min(scenario.t_rise, run.t_end)),
        "peak_torque": float(f["tau"].abs().max()),
        "peak_torque_rise": float(f.loc[rise, "tau"].abs().max()),
        "peak_phi_after_push": peak_after,
        "settle_rise_s": settling_time(t, f["phi"], criterion.phi_band, 0.0, scenario.t_rise),
        "settle_speed_s": settling_time(t, f["dtheta"] - f["dtheta_ref"], criterion.speed_band * abs(ref),
                                        step_start, step_end),
        "settle_push_s": settling_time(t, f["phi"], criterion.push_band * peak_after, push_start,
                                       scenario.t_final) if after.any() else float("nan"),
        "liftoff_s": float(lifts.iloc[0]) if len(lifts) else float("nan"),
        "touchdowns": int((ev["kind"] == "touchdown").sum()),
        "fall_s": run.t_end if run.outcome == "fall" else float("nan"),
        "max_retreat": float((np.maximum.accumulate(f["theta"].to_numpy()) - f["theta"].to_numpy()).max()),
        "final_theta": float(f["theta"].iloc[-1]), "final_dtheta": float(f["dtheta"].iloc[-1]),
    }


@dataclass(frozen=True)
class Case:
    """One member of a scenario family: the family, the varied value, its parameter set and whether it is the
    nominal user."""

    family: str
    """The family: mass, stature, offset, grid or nominal."""
    value: object
    """The family's parameter value (kg or m); the grid's label, or nominal."""
    params: WheelieParams
    """The user and chair of the case."""
    nominal: bool
    """True for the nominal user."""


def family_cases(base: WheelieParams, family: str) -> list[Case]:
    """The cases of one ``family`` ('mass', 'stature', 'offset'), or 'all' (the three together), each
    the parameter set ``base`` with that value set (FAMILIES)."""
    names = list(FAMILIES) if family == "all" else [family]
    cases = []
    for name in names:
        path, _, values = FAMILIES[name]
        for v in sorted(values):
            cases.append(Case(name, v, base.replace(**{path: v}), v == values[0]))
    return cases


def grid_cases(base: WheelieParams) -> list[Case]:
    """The simultaneous variation of mass × stature × offset (the seed's main limitation) of the
    parameter set ``base`` (FAMILIES' values)."""
    paths = [FAMILIES[n][0] for n in FAMILIES]
    cases = []
    for combo in itertools.product(*(sorted(FAMILIES[n][2]) for n in FAMILIES)):
        label = "/".join(f"{v:g}" for v in combo)
        nominal = all(v == FAMILIES[n][2][0] for n, v in zip(FAMILIES, combo))
        cases.append(Case("grid", label, base.replace(**dict(zip(paths, combo))), nominal))
    return cases


@dataclass(frozen=True)
class FamilyRun:
    """Summary (one row per case) and time series (long, with a case column)."""

    summary: pd.DataFrame = field(repr=False)
    """One row per case (SUMMARY_COLUMNS)."""
    series: pd.DataFrame = field(repr=False)
    """Every case's samples, long, with case, family and value columns."""
    controller: dict
    """The controller's ``to_dict`` (empty if it has none)."""
    scenario: str
    """The scenario's name."""
    description: str = ""
    """What the scenario applied, in words (``Scenario.describe``)."""

    def to_frame(self) -> pd.DataFrame:
        """A copy of the summary, one row per case (columns in SUMMARY_COLUMNS)."""
        return self.summary.copy()

    def to_dict(self) -> dict:
        """The controller, the scenario's name and the summary's rows (SUMMARY_COLUMNS) as plain dicts."""
        return {"controller": self.controller, "scenario": self.scenario,
                "cases": self.summary.to_dict(orient="records")}


ENGINES = ("exact", "batch")


def batch_metrics(result: WheelieBatchResult, criterion: StabilityCriterion) -> list[dict]:
    """case_metrics of every lane of a batch run ``result`` judged by ``criterion``: the same keys and
    the same verdict rule."""
    rows = []
    for i in range(result.n):
        stable, reason = verdict(criterion, finite=bool(result.finite[i]), fell=bool(result.fell[i]),
                                 t_end=float(result.t_end[i]), lifted=bool(np.isfinite(result.liftoff_s[i])),
                                 touchdown_s=float(result.touchdown_s[i]), final_phi=float(result.final[0, i]),
                                 final_speed_error=float(result.final[3, i] - result.final_reference[i]))
        rows.append({"stable": stable, "reason": reason,
                     **{k: float(getattr(result, k)[i]) for k in BATCH_FLOATS},
                     "touchdowns": int(result.touchdowns[i]), "final_theta": float(result.final[2, i]),
                     "final_dtheta": float(result.final[3, i])})
    return rows


BATCH_FLOATS = ("J_rise", "peak_torque", "peak_torque_rise", "peak_phi_after_push", "settle_rise_s",
                "settle_speed_s", "settle_push_s", "liftoff_s", "fall_s", "max_retreat")


def bands(criterion: StabilityCriterion) -> Bands:
    """The batch simulator's bands (φ [rad], speed [rad/s], push) of a stability criterion."""
    return Bands(criterion.phi_band, criterion.speed_band, criterion.push_band)


def simulate_cases_batch(bodies, controllers, scenario: Scenario, criterion: StabilityCriterion | None = None,
                         options: WheelieBatchOptions | None = None, record: bool = False, progress=None):
    """(metrics per case, batch result): the batch simulator with this criterion's bands.

    ``bodies[i]`` under ``controllers[i]`` in ``scenario`` (one controller or scenario for all, or a
    list of them); ``criterion``: default StabilityCriterion(); ``options``: the batch simulator's;
    ``record``: also keep every lane's samples; ``progress(done, n)`` after each chunk."""
    criterion = criterion or StabilityCriterion()
    res = simulate_wheelie_batch(bodies, controllers, scenario, options, bands(criterion), record, progress)
    return batch_metrics(res, criterion), res


def run_cases(cases: list[Case], controller, scenario: Scenario,
              criterion: StabilityCriterion | None = None, options: HybridOptions | None = None,
              progress=None, engine: str = "exact") -> FamilyRun:
    """Simulate every one of ``cases`` with one ``controller`` in ``scenario``, judged by ``criterion``
    (default StabilityCriterion()); ``options``: the exact engine's (the batch engine takes its sample
    step and fall angle); ``progress(i, n)`` is called as cases finish. Returns a FamilyRun.

    ``engine``: "exact" runs sim.hybrid case by case (event-located DOP853); "batch" runs all
    cases in one compiled call of sim.wheelie_batch, on the same sample grid and fall angle."""
    if engine not in ENGINES:
        raise UnknownNameError("engine", engine, list(ENGINES))
    criterion, options = criterion or StabilityCriterion(), options or HybridOptions()
    rows, series, bodies = [], [], [compose(case.params) for case in cases]
    if engine == "batch":
        o = WheelieBatchOptions(sample_dt=options.sample_dt, fall_angle=options.fall_angle)
        metrics, res = simulate_cases_batch(bodies, controller, scenario, criterion, o, record=True,
                                            progress=progress)
        frames = res.series
    else:
        metrics, frames = [], []
        for i, body in enumerate(bodies):
            run = simulate_wheelie(body, controller, scenario, options)
            metrics.append(case_metrics(run, scenario, criterion))
            frames.append(run.frame)
            if progress:
                progress(i + 1, len(cases))
    for i, (case, m, frame) in enumerate(zip(cases, metrics, frames)):
        u = case.params.user
        rows.append({"case": i, "family": case.family, "value": case.value, "nominal": case.nominal,
                     "mass": u.body_mass, "stature": u.stature, "offset": u.offset,
                     "controller": getattr(controller, "name", "custom"), **m})
        series.append(frame.assign(case=i, family=case.family, value=str(case.value)))
    summary = pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))
    summary["value"] = summary["value"].astype(str)
    info = controller.to_dict() if hasattr(controller, "to_dict") else {}
    return FamilyRun(summary, pd.concat(series, ignore_index=True), info, scenario.name,
                     scenario.describe(bodies[0].R if bodies else None))


GAINS = ("paper", "tuned", "lqr")


def wheelie_controller(name: str, body: WheelieBody, torque_max: float | None = None):
    """The paper's gains, gains tuned for ``body`` by optimal control, or the LQR baseline, by ``name``
    (paper, tuned, lqr), saturated at ``torque_max`` [N·m] (None: unbounded). Returns a StateFeedback."""
    if name == "paper":
        return paper_gains(torque_max)
    if name == "tuned":
        return tune_gains(body).controller(torque_max)
    if name == "lqr":
        return wheelie_lqr(body, torque_max=torque_max)
    raise UnknownNameError("gains", name, list(GAINS))


def study_cases(base: WheelieParams, family: str | None = None, grid: bool = False) -> list[Case]:
    """The user of ``base`` alone (family "user", labelled with its mass, stature and offset), a ``family``
    ('mass', 'stature', 'offset', 'all'), the ``grid`` (True), or both, of the parameter set ``base``."""
    if family is not None and family not in (*FAMILIES, "all"):
        raise UnknownNameError("family", family, [*FAMILIES, "all"])
    cases = family_cases(base, family) if family else []
    if grid:
        cases += grid_cases(base)
    if cases:
        return cases
    u = base.user  # one case: the user itself, labelled by who it is
    return [Case("user", f"{u.body_mass:.0f} kg, {u.stature:.2f} m, offset {u.offset:+.3f} m", base, True)]
