"""Task wheelie/scenario: closed-loop wheelie runs. A chunk of points is one call of a batch engine:
the batch hybrid simulator (``sim.wheelie_batch``, scenarios seed000 and rise) or, for scenario
"sensor-offset", ``robustness.sensor_error.offset_runs``, where the law sees φ + δ and uses
gain_scale·K; δ = ``phi_sensor_offset`` [rad] and ``gain_scale`` [-] are inputs of the point (an
axis, a sampling range or base), not parameters of the chair. A limit search runs its lanes one at a
time through the same engine. Scenario "ramp": level ground, then a change of slope; its inputs
``slope`` [rad, + up], ``speed`` [m/s] and ``ramp_at`` [m] are inputs of the point (each lane its own
ramp, one batch call), and "stable" is *held on the ramp* (``robustness.ramps.held_on_ramp``: no fall,
touchdown or roll-back, 2 m covered on the slope, the speed within ±10 % at the end), so a limit
search over ``slope`` finds the steepest ramp held."""

from __future__ import annotations

import os
import time
import traceback

from wheeliekit.errors import ParameterError
from wheeliekit.robustness.ramps import MAX_RAMP_AT
from wheeliekit.sweeps.tasks.base import Input, finite, shared_records
from wheeliekit.sweeps.tasks.wheelie import WheelieTask

SCENARIOS = ("seed000", "rise", "sensor-offset", "ramp")
SENSOR_SCENARIO = "sensor-offset"
RAMP_SCENARIO = "ramp"
MAX_OFFSET = 0.5  # rad: a larger φ-sensor offset is not a calibration error
WHEELIE_SCENARIO_METRICS = ("stable", "reason", "J_rise", "peak_torque", "peak_torque_rise",
                            "peak_phi_after_push", "settle_rise_s", "settle_speed_s", "settle_push_s",
                            "liftoff_s", "touchdowns", "fall_s")
RAMP_METRICS = WHEELIE_SCENARIO_METRICS + ("max_retreat", "final_theta", "final_dtheta")
SENSOR_METRICS = ("ok", "reason", "final_phi", "final_dtheta", "final_speed", "predicted_dtheta",
                  "peak_torque", "liftoff_s")


def _check_offset(value: float) -> None:
    finite("phi_sensor_offset", value)
    if abs(value) > MAX_OFFSET:
        raise ParameterError("phi_sensor_offset", value, f"an offset in [−{MAX_OFFSET}, {MAX_OFFSET}] rad")


def _check_gain_scale(value: float) -> None:
    finite("gain_scale", value)
    if not 0.0 < value <= 10.0:
        raise ParameterError("gain_scale", value, "a gain scale in (0, 10]")


SENSOR_INPUTS = {
    "phi_sensor_offset": Input(0.0, "rad", "φ-sensor calibration offset δ: the law sees φ + δ", _check_offset),
    "gain_scale": Input(1.0, "-", "gain error: the law uses gain_scale·K", _check_gain_scale),
}


def _check_ramp_slope(value: float) -> None:
    finite("slope", value)
    if not abs(value) < 0.6:
        raise ParameterError("slope", value, "a slope in (−0.6, 0.6) rad")


def _check_speed(value: float) -> None:
    finite("speed", value)
    if not 0.0 < value <= 3.0:
        raise ParameterError("speed", value, "a speed in (0, 3] m/s")


def _check_ramp_at(value: float) -> None:
    finite("ramp_at", value)
    if not 0.0 <= value <= MAX_RAMP_AT:
        raise ParameterError("ramp_at", value, f"a distance in [0, {MAX_RAMP_AT:g}] m")


def _check_torque_max(value: float) -> None:
    finite("torque_max", value)
    if not 0.0 < value <= 500.0:
        raise ParameterError("torque_max", value, "a torque bound in (0, 500] N·m")


# every controller of a seed000, rise or ramp study drives the same motor: its bound is an input
MOTOR_INPUTS = {
    "torque_max": Input(None, "N·m", "the motor's |τ| bound at the wheels, for every controller of the study "
                        "(none given: an ideal motor)", _check_torque_max),
}

RAMP_INPUTS = {
    "slope": Input(0.0831, "rad", "the ramp's slope after the change, + up the direction of travel (1:12)",
                   _check_ramp_slope),
    "speed": Input(0.5, "m/s", "the reference speed, from the end of the rise", _check_speed),
    "ramp_at": Input(2.0, "m", "the axle's travel from the start to the change of slope", _check_ramp_at),
}


# points per chunk, each one batch call, when a study sets no chunk: the lanes of the batch engine are
# wide enough (65,536 users: 32 points a chunk took 38 s, 2,048 took 13.9 s) and a chunk's memory small
BATCH_CHUNK = 2048


def batch_options():
    """The batch engines' options in a sweep worker: one thread (the workers use the cores)."""
    from wheeliekit.sim.wheelie_batch import WheelieBatchOptions
    return WheelieBatchOptions(threads=1)  # in a worker: the workers use the cores


class WheelieSimulate(WheelieTask):
    """wheelie/scenario: metrics WHEELIE_SCENARIO_METRICS (SENSOR_METRICS for sensor-offset)."""

    name = "scenario"

    def inputs(self, spec) -> dict[str, Input]:
        """phi_sensor_offset [rad] and gain_scale [-] in scenario sensor-offset; slope [rad], speed
        [m/s] and ramp_at [m] in scenario ramp; the motor's bound torque_max [N·m] in every scenario
        but sensor-offset."""
        return {SENSOR_SCENARIO: dict(SENSOR_INPUTS),
                RAMP_SCENARIO: {**RAMP_INPUTS, **MOTOR_INPUTS}}.get(spec.scenario, dict(MOTOR_INPUTS))

    def metrics(self, spec) -> tuple[str, ...]:
        """The run's verdict and figures (wheelie_families.case_metrics, or sensor_error's runs)."""
        return {SENSOR_SCENARIO: SENSOR_METRICS, RAMP_SCENARIO: RAMP_METRICS}.get(spec.scenario,
                                                                                 WHEELIE_SCENARIO_METRICS)

    def columns(self, spec) -> dict[str, tuple[str, str]]:
        """sensor-offset: its inputs and sensor_error's columns; the other scenarios' metrics are
        the results' shared verdict columns (wheelie_families.SUMMARY_COLUMNS)."""
        out = super().columns(spec)
        if spec.scenario not in (SENSOR_SCENARIO, RAMP_SCENARIO):
            out = {**{k: (i.unit, i.meaning) for k, i in MOTOR_INPUTS.items()}, **out}
        if spec.scenario == SENSOR_SCENARIO:
            from wheeliekit.robustness.sensor_error import COLUMNS
            out = {**{k: (i.unit, i.meaning) for k, i in SENSOR_INPUTS.items()}, **COLUMNS, **out}
        elif spec.scenario == RAMP_SCENARIO:
            out = {**{k: (i.unit, i.meaning) for k, i in {**RAMP_INPUTS, **MOTOR_INPUTS}.items()},
                   "stable": ("-", "held on the ramp (robustness.ramps.held_on_ramp): no fall, touchdown or "
                                   "roll-back over 0.05 m, at least 2 m covered on the slope, the speed within "
                                   "±10 % of the reference over the run's last second"),
                   "reason": ("-", "why not: no lift-off, fall, touchdown, not finite, rollback, stall, speed; "
                                   "or 'ok'"), **out}
        return out

    def check_scenario(self, spec) -> None:
        """A scenario of SCENARIOS; none given: seed000."""
        if spec.scenario is None:
            spec.scenario = SCENARIOS[0]
        elif spec.scenario not in SCENARIOS:
            raise ValueError(f"scenario = {spec.scenario!r} is not allowed; expected one of {', '.join(SCENARIOS)}")

    def scenario(self, spec):
        """The scenario ``spec`` simulates (sensor-offset: its zero-offset base, each point sets its
        own δ; ramp: the default slope and speed with a 0.305 m wheel radius, each point builds its
        own)."""
        from wheeliekit.sim import rise_scenario, seed000_scenario
        if spec.scenario == RAMP_SCENARIO:
            from wheeliekit.sim.scenario import ramp_scenario
            return ramp_scenario(RAMP_INPUTS["slope"].default, RAMP_INPUTS["speed"].default, 0.305)
        if spec.scenario == SENSOR_SCENARIO:
            from wheeliekit.robustness.sensor_error import offset_scenario
            return offset_scenario(0.0)
        return {"seed000": seed000_scenario, "rise": rise_scenario}[spec.scenario]()

    def warm_up(self, spec, ctx) -> None:
        """The models, the batch simulator compiled (or loaded) once and each law designed (the
        robust K: an NLP), before the fork."""
        super().warm_up(spec, ctx)
        from wheeliekit.control.wheelie import paper_gains
        from wheeliekit.sim.wheelie_batch import prepare
        law = paper_gains()
        if spec.scenario == SENSOR_SCENARIO:
            from wheeliekit.robustness.sensor_error import offset_law
            law = offset_law(law.K)
        prepare(law, self.scenario(spec), batch_options())
        for name in spec.controllers:
            try:
                ctx.controller(name, None)
            except Exception:  # the points record it
                pass

    def chunk_size(self, spec) -> int | None:
        """BATCH_CHUNK points per chunk (one batch call) unless a limit search runs point by point."""
        return None if spec.limit is not None else BATCH_CHUNK

    def batch(self, ctx, cases: list[tuple[dict, dict | None]]) -> list:
        """Scenario metrics of many points in one batch call, in ``ctx`` (the chunk's Context):
        ``cases`` are the points' (inputs, extra) as ``run`` takes them. Returns one entry per case,
        its metrics or, for a point whose parameters or controller fail, its exception."""
        if ctx.spec.scenario == SENSOR_SCENARIO:
            return self._sensor_batch(ctx, cases)
        from wheeliekit.models import compose
        from wheeliekit.robustness.wheelie_families import StabilityCriterion, simulate_cases_batch
        ramp = ctx.spec.scenario == RAMP_SCENARIO
        found, bodies, laws, where, scenarios = [None] * len(cases), [], [], [], []
        for i, (inputs, extra) in enumerate(cases):
            try:
                body = compose(ctx.params(inputs, extra))
                laws.append(self._bounded(ctx.controller(inputs["controller"], None), ctx.spec, inputs, extra))
                if ramp:
                    scenarios.append(self._ramp(ctx.spec, body, inputs, extra))
                bodies.append(body)
                where.append(i)
            except Exception as exc:  # recorded per point by the caller
                found[i] = exc
        if where:
            if ramp:
                from wheeliekit.robustness.ramps import HELD, judge_ramp_metrics
                metrics, _ = simulate_cases_batch(bodies, laws, scenarios, HELD, batch_options())
                metrics = judge_ramp_metrics(metrics, scenarios, [b.R for b in bodies])
            else:
                scenario = ctx.once("scenario", lambda: self.scenario(ctx.spec))
                metrics, _ = simulate_cases_batch(bodies, laws, scenario, StabilityCriterion(), batch_options())
            for i, m in zip(where, metrics):
                found[i] = m
        return found

    @staticmethod
    def _bounded(law, spec, inputs: dict, extra: dict | None):
        """``law`` saturated at the point's torque_max [N·m] (the spec's base, the point or a limit
        search's value; none: as designed, an ideal motor)."""
        from dataclasses import replace
        bound = {**spec.base, **inputs, **(extra or {})}.get("torque_max")
        return law if bound is None else replace(law, torque_max=float(bound))

    @staticmethod
    def _ramp(spec, body, inputs: dict, extra: dict | None):
        """The point's ramp scenario from its inputs (defaults RAMP_INPUTS, the spec's base, the point,
        a limit search's value), for its chair's wheel radius."""
        from wheeliekit.robustness.ramps import judged_ramp
        values = {**{k: i.default for k, i in RAMP_INPUTS.items()}, **spec.base, **inputs, **(extra or {})}
        for name, inp in RAMP_INPUTS.items():
            inp.check(float(values[name]))
        return judged_ramp(float(values["slope"]), float(values["speed"]), body.R, float(values["ramp_at"]))

    def _sensor_batch(self, ctx, cases: list[tuple[dict, dict | None]]) -> list:
        """SENSOR_METRICS (plus "stable" = ok, for a limit search) of many sensor-offset points in one
        ``offset_runs`` call; a point whose parameters or controller fail comes back as its exception."""
        from wheeliekit.models import compose
        from wheeliekit.robustness.sensor_error import offset_runs

        spec = ctx.spec
        defaults = {k: i.default for k, i in SENSOR_INPUTS.items()}
        found, runs, where = [None] * len(cases), [], []
        for i, (inputs, extra) in enumerate(cases):
            try:
                values = {**defaults, **spec.base, **inputs, **(extra or {})}
                body = compose(ctx.params(inputs, extra))
                name = inputs["controller"]
                runs.append((body, name, ctx.controller(name, None).K, float(values["phi_sensor_offset"]),
                             float(values["gain_scale"])))
                where.append(i)
            except Exception as exc:  # recorded per point by the caller
                found[i] = exc
        if runs:
            for i, row in zip(where, offset_runs(runs, options=batch_options())):
                found[i] = {**{k: row[k] for k in SENSOR_METRICS}, "stable": row["ok"]}
        return found

    def run(self, ctx, inputs: dict, extra: dict | None = None) -> dict:
        """One point's metrics: one lane of the batch engine (raises the point's exception)."""
        found = self.batch(ctx, [(inputs, extra)])[0]
        if isinstance(found, Exception):
            raise found
        return found

    def evaluate(self, ctx, chunk: list[dict], keep: tuple[str, ...]) -> list[dict]:
        """Without a limit search, the whole chunk in one batch call (the wall time shared evenly; a
        failing batch fails every point with its reason); with one, point by point."""
        if ctx.spec.limit is not None:
            return super().evaluate(ctx, chunk, keep)
        start = time.perf_counter()
        try:
            found = self.batch(ctx, [(p["inputs"], None) for p in chunk])
        except Exception as exc:  # the batch itself failed: every point records the reason
            found = [exc] * len(chunk)
            if os.environ.get("WHEELIEKIT_DEBUG"):
                traceback.print_exc()
        return shared_records(chunk, found, keep, (time.perf_counter() - start) / max(1, len(chunk)))


TASK = WheelieSimulate()
