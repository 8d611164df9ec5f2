"""Sweeps over one K for many users: the robust K as a wheelie controller, the φ-sensor offset scenario and the
robust-tuning task. ``sweeps.tasks`` calls these; the numbers come from ``ocp.robust_tuning`` and
``robustness.sensor_error`` (nothing is recomputed another way here).

* controller ``"robust"`` (wheelie scenario studies): the K of ``robust_tune(robust_box,
  robust_scenarios, robust_objective)`` about the preset (like ``"tuned"``, designed on the preset,
  not on the study's ``base``) — tuned once per process and kept (it is deterministic), before the
  fork in the local pool's warm-up so the workers inherit it.
* scenario ``"sensor-offset"``: the law sees φ + δ and uses gain_scale·K (``sensor_error.offset_runs``);
  δ = ``phi_sensor_offset`` [rad] and ``gain_scale`` [-] are inputs of the point (an axis, a sampling
  range or base), not parameters of the chair.
* task ``"robust-tune"``: each point tunes one K over the study's box with its half-widths scaled
  by ``box_scale`` about the centre; controllers ``robust-mean`` / ``robust-worst`` are the objectives.
"""

from __future__ import annotations

import json
import math

import numpy as np

from wheeliekit.errors import ParameterError
from wheeliekit.sweeps.spec import StudySpec

SENSOR_SCENARIO = "sensor-offset"
SENSOR_INPUTS = {"phi_sensor_offset": 0.0, "gain_scale": 1.0}  # name → value when the study gives none
BOX_SCALE = "box_scale"
MAX_OFFSET = 0.5  # rad: a larger φ-sensor offset is not a calibration error
DEFAULT_BOX = {"user.mass": (60.0, 90.0), "user.stature": (1.60, 1.90), "user.offset": (-0.05, 0.10)}
SENSOR_METRICS = ("ok", "reason", "final_phi", "final_dtheta", "final_speed", "predicted_dtheta",
                  "peak_torque", "liftoff_s")
ROBUST_TUNE_COLUMNS = {  # empty K and J when IPOPT failed, like the lift-off task
    "K_phi": ("N·m/rad", "the robust K's φ gain (τ = −K·(φ, φ̇, θ̇))"),
    "K_dphi": ("N·m·s/rad", "the robust K's φ̇ gain"),
    "K_dtheta": ("N·m·s/rad", "the robust K's θ̇ gain"),
    "J_mean": ("N²·s", "mean over the box's S users of ∫τ² with the robust K"),
    "J_worst": ("N²·s", "largest ∫τ² over the S users with the robust K"),
    "J_mean_paper": ("N²·s", "mean ∫τ² of the paper's K on the same users"),
    "J_worst_paper": ("N²·s", "largest ∫τ² of the paper's K on the same users"),
    "regret_max": ("%", "largest (J_s(robust) − J_s(own K)) / J_s(own K) over the users"),
    "regret_mean": ("%", "mean regret over the users"),
    "paper_settled": ("-", "users on which the paper's K meets the robust problem's constraints"),
    "scenarios": ("-", "S, users of the box in the NLP (grid when S = n^d, else Latin hypercube)"),
    "box": ("-", "the box tuned over, NAME=LOW:HIGH each"),
    "solver_success": ("-", "IPOPT converged (the K and J above are a solution)"),
    "solver_status": ("-", "IPOPT's return status"),
}
ROBUST_TUNE_METRICS = tuple(ROBUST_TUNE_COLUMNS)
INPUT_COLUMNS = {
    "phi_sensor_offset": ("rad", "φ-sensor calibration offset δ: the law sees φ + δ"),
    "gain_scale": ("-", "gain error: the law uses gain_scale·K"),
    BOX_SCALE: ("-", "the robust_box's half-widths × box_scale about its centre"),
}

_DESIGNS: dict = {}  # memo key → RobustTuningResult of the "robust" controller, per process


def special_inputs(spec: StudySpec) -> dict:
    """Inputs of this study that are not chair or user parameters: name → default."""
    if spec.plant != "wheelie":
        return {}
    if spec.task == "robust-tune":
        return {BOX_SCALE: 1.0}
    if spec.task == "scenario" and spec.scenario == SENSOR_SCENARIO:
        return dict(SENSOR_INPUTS)
    return {}


def robust_box(spec: StudySpec) -> dict:
    return {k: (float(lo), float(hi)) for k, (lo, hi) in (spec.robust_box or DEFAULT_BOX).items()}


def scaled_box(box: dict, scale: float) -> dict:
    """The box with each half-width × scale about its centre."""
    out = {}
    for k, (lo, hi) in box.items():
        c, h = 0.5 * (lo + hi), 0.5 * (hi - lo) * scale
        out[k] = (round(c - h, 12), round(c + h, 12))
    return out


def check_box(spec: StudySpec, base, box: dict, with_values) -> None:
    """Every end of the box is an allowed value of its parameter (ParameterError names it)."""
    for name, (lo, hi) in box.items():
        for v in (lo, hi):
            with_values(spec, base, {name: v})


def check_special(spec: StudySpec, base, name: str, value: float, with_values) -> None:
    """A special input's value is allowed (ParameterError, one line, names it and what is allowed)."""
    if not math.isfinite(value):
        raise ParameterError(name, value, "a finite number")
    if name == "gain_scale" and not 0.0 < value <= 10.0:
        raise ParameterError(name, value, "a gain scale in (0, 10]")
    if name == "phi_sensor_offset" and abs(value) > MAX_OFFSET:
        raise ParameterError(name, value, f"an offset in [−{MAX_OFFSET}, {MAX_OFFSET}] rad")
    if name == BOX_SCALE:
        if not 0.0 < value <= 10.0:
            raise ParameterError(name, value, "a scale of the box's half-widths in (0, 10]")
        try:
            check_box(spec, base, scaled_box(robust_box(spec), value), with_values)
        except ParameterError as exc:
            raise ParameterError(name, value, f"a scale keeping the robust_box allowed ({exc})") from None


def validate(spec: StudySpec, base, with_values) -> None:
    """robust_box (when used) names parameters and its ends are allowed, and a robust-tune study
    sweeps or fixes no parameter of its box (the box sets them); raises ParameterError."""
    if spec.task == "robust-tune":
        clash = [n for n in spec.parameter_names() if n in robust_box(spec)]
        if clash:
            raise ParameterError(clash[0], "swept or fixed", "a parameter outside the robust_box",
                                 message=f"{clash[0]}: a robust-tune study's robust_box sets it for each "
                                         "of its users; sweep box_scale, or parameters outside the box")
    if spec.plant == "wheelie" and ("robust" in spec.controllers or spec.task == "robust-tune"):
        try:
            check_box(spec, base, robust_box(spec), with_values)
        except ParameterError as exc:
            raise ParameterError("robust_box", {k: list(v) for k, v in robust_box(spec).items()},
                                 "a box of allowed values", message=f"robust_box: {exc}") from None


def _base_key(base) -> str:
    return base.model_dump_json() if hasattr(base, "model_dump_json") else repr(base)


def robust_design(spec: StudySpec, base):
    """The RobustTuningResult behind controller "robust" (no per-user solves: only its K is used)."""
    from wheeliekit.ocp.robust_tuning import robust_tune

    box, S, objective = robust_box(spec), spec.robust_scenarios, spec.robust_objective or "mean"
    key = json.dumps([sorted(box.items()), S, objective, _base_key(base)])
    if key not in _DESIGNS:
        _DESIGNS[key] = robust_tune(box, S, objective, base=base, own=False)
    return _DESIGNS[key]


def robust_controller(spec: StudySpec, base):
    """τ = −K·(φ, φ̇, θ̇) with the robust K; a failed tuning raises (each point records why)."""
    from wheeliekit.control.state_feedback import StateFeedback

    r = robust_design(spec, base)
    if not r.success:
        raise RuntimeError(f"the robust K did not converge (IPOPT: {r.status}) over robust_box")
    return StateFeedback(np.asarray(r.K, float).copy(), name="robust",
                         meta={"box": {k: list(v) for k, v in r.box.items()}, "scenarios": len(r.scenarios),
                               "objective": r.objective, "J_mean": r.J_mean})


def robust_tune_point(spec: StudySpec, base, values: dict) -> dict:
    """One point of task robust-tune: robust_tune over the scaled box about ``base`` (the study's
    parameters at this point: base and axes outside the box), with each user's own K."""
    from wheeliekit.ocp.robust_tuning import robust_tune

    objective = values["controller"].split("-", 1)[1]
    box = scaled_box(robust_box(spec), float(values.get(BOX_SCALE, 1.0)))
    S = spec.robust_scenarios
    r = robust_tune(box, S, objective, base=base)
    ok = bool(r.success)
    keep = (lambda v: float(v) if ok else None)
    return {"K_phi": keep(r.K[0]), "K_dphi": keep(r.K[1]), "K_dtheta": keep(r.K[2]),
            "J_mean": keep(r.J_mean), "J_worst": keep(r.J_worst), "J_mean_paper": r.J_mean_paper,
            "J_worst_paper": r.J_worst_paper, "regret_max": keep(r.regret_max),
            "regret_mean": keep(r.regret_mean), "paper_settled": r.paper_settled, "scenarios": S,
            "box": " ".join(f"{k}={lo:g}:{hi:g}" for k, (lo, hi) in box.items()),
            "solver_success": ok, "solver_status": r.status}


def sensor_batch(spec: StudySpec, cases: list[tuple[dict, dict]], design, params_of, options) -> list:
    """Metrics (SENSOR_METRICS, plus "stable" = ok for a limit search) of many sensor-offset points
    in one batch run; a point whose parameters or controller fail comes back as its exception."""
    from wheeliekit.models import compose
    from wheeliekit.robustness.sensor_error import offset_runs

    found, runs, where = [None] * len(cases), [], []
    for i, (inputs, extra) in enumerate(cases):
        try:
            values = {**SENSOR_INPUTS, **spec.base, **inputs, **(extra or {})}
            body = compose(params_of(inputs, extra))
            name = inputs["controller"]
            runs.append((body, name, design(name).K, float(values["phi_sensor_offset"]),
                         float(values["gain_scale"])))
            where.append(i)
        except Exception as exc:  # recorded per point by the caller
            found[i] = exc
    if runs:
        for i, row in zip(where, offset_runs(runs, options=options)):
            found[i] = {**{k: row[k] for k in SENSOR_METRICS}, "stable": row["ok"]}
    return found
