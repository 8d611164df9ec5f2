"""What one point computes: a closed-loop scenario, a lift-off OCP, the lift-off torque, a robust
tuning over a box of users (``robust_tasks``, also the "robust" K and the φ-sensor offset
scenario), or a limit search by bisection — for the wheelie (seed 000) or the self-balancing chair
(seed 001).

``evaluate_chunk`` runs in a worker process (local pool or Dask); it designs each controller once
per process (a design is deterministic: the memo ``_DESIGNS`` keeps it across chunks, and the local
pool's ``warm_up`` designs them before the fork) and never raises: a failing point comes back as
failed with its reason. A chunk of wheelie scenario points is one call of the batch hybrid simulator
(sim.wheelie_batch). Its first result carries the chunk's timing under ``chunk`` (setup, designs,
whole chunk), which the runner sums into RunSummary.stages.
"""

from __future__ import annotations

import os
import socket
import time
import traceback
from dataclasses import replace

from wheeliekit.errors import ParameterError
from wheeliekit.params.validation import validated
from wheeliekit.sweeps.spec import CONDITIONS, StudySpec

WHEELIE_SCENARIO_METRICS = ("stable", "reason", "J_rise", "peak_torque", "peak_torque_rise",
                            "peak_phi_after_push", "settle_rise_s", "settle_speed_s", "settle_push_s",
                            "liftoff_s", "touchdowns", "fall_s")
LIFTOFF_COLUMNS = {  # the solver's fields are named solver_*: "status" is the point's own column
    "J": ("N²·s", "∫τ² dt of the minimum-effort lift-off; empty when IPOPT failed"),
    "peak_torque": ("N·m", "largest |τ| of the lift-off; empty when IPOPT failed"),
    "rise_time": ("s", "first time |φ| ≤ 5 % of φ0 (LiftoffOptions.rise_fraction); empty when IPOPT failed"),
    "t_final": ("s", "final time of the lift-off; empty when IPOPT failed"),
    "wheel_angle_final": ("rad", "rear wheel angle θ(tf); empty when IPOPT failed"),
    "solver_success": ("-", "IPOPT converged (the numbers above are a solution)"),
    "solver_status": ("-", "IPOPT's return status, e.g. Solve_Succeeded, Infeasible_Problem_Detected; No_Four_Wheel_Rest when φ0 ≤ 0 (not solved)"),
    "solver_iterations": ("-", "IPOPT iterations (every attempt: a failed warm start and the cold solve after it)"),
    "solver_start": ("-", "warm: IPOPT restarted from the nearest point its worker had solved; cold: the "
                          "default start (a worker's first point, or after a restart that failed)"),
}
LIFTOFF_METRICS = tuple(LIFTOFF_COLUMNS)
TORQUE_METRICS = ("tau_liftoff", "accel_liftoff", "dx_cg", "h_cg")
BALANCE_METRICS = ("stable", "reason", "max_abs_theta3", "max_abs_voltage", "final_v", "final_omega",
                   "final_dtheta3", "final_theta3")
LIMIT_METRICS = ("limit", "limit_censored", "limit_evaluations", "stable_at_low", "stable_at_high")
TABLE_METRICS = ("limit", "limit_censored", "printed", "diff", "reason_above", "certified", "certified_censored",
                 "certified_by")
NOISE_SCALE = (0.01, 0.01, 0.01, 0.002)  # σ of v, ω, θ̇3, θ3 measurement noise per unit sensor_noise
_DESIGNS: dict = {}  # (spec JSON, design key) → controller, per process; designs are deterministic
_DESIGNS_MAX = 64  # a long-lived Dask worker running many studies keeps at most this many


def metric_names(spec: StudySpec) -> tuple[str, ...]:
    if spec.task == "limits":
        return TABLE_METRICS
    if spec.limit is not None:
        return LIMIT_METRICS
    if spec.plant == "balance":
        return BALANCE_METRICS
    from wheeliekit.sweeps.robust_tasks import ROBUST_TUNE_METRICS, SENSOR_METRICS, SENSOR_SCENARIO
    if spec.task == "scenario" and spec.scenario == SENSOR_SCENARIO:
        return SENSOR_METRICS
    return {"scenario": WHEELIE_SCENARIO_METRICS, "robust-tune": ROBUST_TUNE_METRICS, "liftoff": LIFTOFF_METRICS,
            "liftoff-torque": TORQUE_METRICS}[spec.task]


def base_params(spec: StudySpec):
    if spec.plant == "wheelie":
        from wheeliekit.params import preset
        return preset()
    from wheeliekit.control.balance_designs import plant_params
    return plant_params(spec.model)


def with_values(spec: StudySpec, base, values: dict):
    """The base parameters with named values set, validated (ParameterError names the field)."""
    values = {k: v for k, v in values.items() if not (spec.plant == "balance" and k in ("theta3_0", "theta4", "alpha4"))}
    if spec.plant == "wheelie":  # phi_sensor_offset, gain_scale, box_scale are not parameters
        from wheeliekit.sweeps import robust_tasks
        special = robust_tasks.special_inputs(spec)
        for k in [k for k in values if k in special]:
            robust_tasks.check_special(spec, base, k, float(values.pop(k)), with_values)
    if not values:
        return base
    if spec.plant == "wheelie":
        try:
            return base.replace(**values)
        except KeyError as exc:
            raise ParameterError(".".join(values), exc.args[0], "a dotted parameter name such as "
                                 "user.mass, user.stature, user.offset or chair.frame_mass") from None
    from wheeliekit.params.balance import BalanceParams
    return validated(BalanceParams, {**base.model_dump(), **values})


class _Context:
    """Per-chunk state: the spec, the base parameters and the controllers designed on them (from the
    process's memo when an earlier chunk of the same spec designed them); design_s: time designing."""

    def __init__(self, spec: StudySpec, spec_json: str | None = None):
        self.spec, self.base = spec, base_params(spec)
        self.spec_json = spec_json if spec_json is not None else spec.model_dump_json()
        self._controllers = {}
        self._scenario = None
        self.design_s = 0.0

    def designed(self, key, build):
        """``build()``, once per process for this spec and key (a failed design is not kept)."""
        memo = (self.spec_json, key)
        if memo not in _DESIGNS:
            start = time.perf_counter()
            try:
                design = build()
            finally:
                self.design_s += time.perf_counter() - start
            if len(_DESIGNS) >= _DESIGNS_MAX:
                _DESIGNS.clear()
            _DESIGNS[memo] = design
        return _DESIGNS[memo]

    def wheelie_scenario(self):
        if self._scenario is None:
            self._scenario = _wheelie_scenario(self.spec)
        return self._scenario

    def controller(self, name: str, mode: str | None):
        key = (name, mode)
        if key not in self._controllers:
            self._controllers[key] = self.designed(key, lambda: self._design(name, mode))
        return self._controllers[key]

    def _design(self, name: str, mode: str | None):
        if self.spec.plant == "wheelie":
            return _wheelie_design(self.spec, name, self.base)
        from wheeliekit.control.balance_designs import design_balance
        return design_balance(name, mode, self.spec.design_plant or self.spec.model, self.spec.discrete,
                              self.base)


def _params_of(ctx: _Context, inputs: dict, extra: dict | None = None):
    names = set(ctx.spec.parameter_names())
    values = {**ctx.spec.base, **{k: v for k, v in inputs.items() if k in names}, **(extra or {})}
    return with_values(ctx.spec, ctx.base, values)


def _wheelie(ctx: _Context, inputs: dict, extra: dict | None = None) -> dict:
    spec = ctx.spec
    if spec.task == "scenario":
        found = _wheelie_batch(ctx, [(inputs, extra)])[0]  # one lane of the batch simulator
        if isinstance(found, Exception):
            raise found
        return found
    params = _params_of(ctx, inputs, extra)
    if spec.task == "liftoff-torque":
        from wheeliekit.models.liftoff_torque import liftoff_torque
        lt = liftoff_torque(params)
        return {k: getattr(lt, k) for k in TORQUE_METRICS}
    if spec.task == "robust-tune":
        from wheeliekit.sweeps.robust_tasks import robust_tune_point
        return robust_tune_point(spec, params, {**spec.base, **inputs, **(extra or {})})  # the box about params
    from wheeliekit.sweeps.liftoff_worker import solve_point  # the lift-off task
    r = solve_point(spec, params, {**inputs, **(extra or {})})  # one problem per process, warm-started
    return {**r.to_dict(), "solver_success": r.success, "solver_status": r.status,
            "solver_iterations": r.iterations, "solver_start": r.start}  # to_dict: no numbers from a failed solve


def _wheelie_design(spec: StudySpec, name: str, base):
    """A wheelie controller by name; "robust" is the K tuned over the study's robust_box."""
    if name == "robust":
        from wheeliekit.sweeps.robust_tasks import robust_controller
        return robust_controller(spec, base)
    from wheeliekit.models import compose
    from wheeliekit.robustness.wheelie_families import wheelie_controller
    return wheelie_controller(name, compose(base))


def _wheelie_scenario(spec: StudySpec):
    from wheeliekit.sim import rise_scenario, seed000_scenario
    if spec.scenario == "sensor-offset":  # each point's own offset: robust_tasks.sensor_batch
        from wheeliekit.robustness.sensor_error import offset_scenario
        return offset_scenario(0.0)
    return {"seed000": seed000_scenario, "rise": rise_scenario}[spec.scenario]()


def _batch_options():
    from wheeliekit.sim.wheelie_batch import WheelieBatchOptions
    return WheelieBatchOptions(threads=1)  # in a worker: the workers use the cores


def _wheelie_batch(ctx: _Context, cases: list[tuple[dict, dict | None]]) -> list:
    """Scenario metrics (case_metrics' keys) of many points in one call of the batch hybrid
    simulator; a point whose parameters or controller fail comes back as its exception."""
    if ctx.spec.scenario == "sensor-offset":  # the φ-sensor offset runs (sensor_error)
        from wheeliekit.sweeps.robust_tasks import sensor_batch
        return sensor_batch(ctx.spec, cases, lambda name: ctx.controller(name, None),
                            lambda inputs, extra: _params_of(ctx, inputs, extra), _batch_options())
    from wheeliekit.models import compose
    from wheeliekit.robustness.wheelie_families import StabilityCriterion, simulate_cases_batch
    found, bodies, laws, where = [None] * len(cases), [], [], []
    for i, (inputs, extra) in enumerate(cases):
        try:
            body = compose(_params_of(ctx, inputs, extra))
            laws.append(ctx.controller(inputs["controller"], None))
            bodies.append(body)
            where.append(i)
        except Exception as exc:  # recorded per point by the caller
            found[i] = exc
    if where:
        metrics, _ = simulate_cases_batch(bodies, laws, ctx.wheelie_scenario(), StabilityCriterion(),
                                          _batch_options())
        for i, m in zip(where, metrics):
            found[i] = m
    return found


def _error(exc: Exception) -> str:
    return f"{type(exc).__name__}: {exc}".splitlines()[0]


def _wheelie_scenario_chunk(ctx: _Context, points: list[dict], keep) -> list[dict]:
    """A chunk of wheelie scenario points in one batch call; the wall time is shared evenly."""
    start = time.perf_counter()
    try:
        found = _wheelie_batch(ctx, [(p["inputs"], None) for p in points])
    except Exception as exc:  # the batch itself failed: every point records the reason
        found = [exc] * len(points)
        if os.environ.get("WHEELIEKIT_DEBUG"):
            traceback.print_exc()
    wall = (time.perf_counter() - start) / max(1, len(points))
    out = []
    for p, r in zip(points, found):
        failed = isinstance(r, Exception)
        out.append({"point_id": p["point_id"], "status": "failed" if failed else "done",
                    "metrics": {} if failed else {k: r.get(k) for k in keep}, "error": _error(r) if failed else "",
                    "wall_s": wall, "host": socket.gethostname(), "worker": str(os.getpid()),
                    "finished": time.time()})
    return out


def _balance(ctx: _Context, inputs: dict, extra: dict | None = None) -> dict:
    from wheeliekit.sim.balance import simulate_balance
    from wheeliekit.sim.balance_scenarios import balance_scenario
    values = {**inputs, **(extra or {})}
    params = _params_of(ctx, inputs, extra)
    mode = inputs["mode"]
    sc = balance_scenario(ctx.spec.scenario, mode)
    v_c, w_c = CONDITIONS[inputs.get("condition", "still")]
    x0 = list(sc.x0)
    x0[0], x0[1] = x0[0] or v_c, x0[1] or w_c
    if "theta3_0" in values:
        x0[3] = values["theta3_0"]
    sc = replace(sc, x0=tuple(x0),
                 v_ref=replace(sc.v_ref, level=sc.v_ref.level or (v_c if mode == "joystick" else 0.0)),
                 omega_ref=replace(sc.omega_ref, level=sc.omega_ref.level or w_c),
                 lean=replace(sc.lean, level=values.get("theta4", sc.lean.level)),
                 lateral=replace(sc.lateral, level=values.get("alpha4", sc.lateral.level)))
    if ctx.spec.empty_chair:  # the prototype as tested: no user (m4 = 0)
        from wheeliekit.sim.firmware import empty_chair
        params = empty_chair(params)
    if ctx.spec.firmware:
        run = _firmware_run(ctx, params, sc, inputs["controller"])
    else:
        controller = ctx.controller(inputs["controller"], mode)
        if hasattr(controller, "at"):  # gain scheduling: the law for this point's user mass
            controller = controller.at(params.m4)
        run = simulate_balance(params, controller, sc)
    final = run.final_state()
    return {"stable": run.stable, "reason": run.reason, "max_abs_theta3": run.max_abs_theta3,
            "max_abs_voltage": run.max_abs_voltage, **{f"final_{k}": v for k, v in final.items()}}


def _firmware_run(ctx: _Context, params, sc, controller: str):
    """The appendix-C firmware in the loop (sim.firmware): its printed law, or the point's design
    (on the same chair, empty or not) run by it; the chain elements named ideal are ideal."""
    from wheeliekit.sim.firmware import FirmwareChain, FirmwareReading, simulate_firmware
    spec = ctx.spec
    design = None
    if spec.firmware_law == "design":
        key = ("firmware-design", controller, spec.empty_chair)

        def build():
            from wheeliekit.control.balance_designs import design_balance
            base = ctx.base
            if spec.empty_chair:
                from wheeliekit.sim.firmware import empty_chair
                base = empty_chair(base)
            return design_balance(controller, "freerun", spec.design_plant or spec.model, spec.discrete, base)

        if key not in ctx._controllers:
            ctx._controllers[key] = ctx.designed(key, build)
        design = ctx._controllers[key]
        if hasattr(design, "at"):
            design = design.at(params.m4)
    chain = FirmwareChain(**{name: False for name in spec.firmware_ideal})
    return simulate_firmware(params, sc, FirmwareReading(constants=spec.firmware_reading), chain,
                             design=design).run


def evaluate_point(ctx: _Context, inputs: dict) -> dict:
    run = _wheelie if ctx.spec.plant == "wheelie" else _balance
    lim = ctx.spec.limit
    if lim is None:
        return run(ctx, inputs)
    from wheeliekit.robustness.limits import bisect_limit
    found = bisect_limit(lambda value: bool(run(ctx, inputs, {lim.name: value}).get("stable")),
                         lim.low, lim.high, lim.tol)
    d = found.to_dict()
    censored = "upper" if d["stable_at_high"] else "lower" if not d["stable_at_low"] else ""  # as the tables
    return {"limit": d["limit"], "limit_censored": censored, "limit_evaluations": d["evaluations"],
            "stable_at_low": d["stable_at_low"], "stable_at_high": d["stable_at_high"]}


def warm_up(spec_json: str) -> None:
    """Build the symbolic models and design the controllers once, so forked workers inherit them
    instead of each rebuilding (a design that fails here is left to the points, which record it)."""
    spec = StudySpec.model_validate_json(spec_json)
    if spec.plant == "balance":
        from wheeliekit.models.balance import plant
        plant(False)
        if not spec.firmware:
            ctx = _Context(spec, spec_json)
            for name in spec.controllers:
                for mode in spec.modes:
                    try:
                        ctx.controller(name, mode)
                    except Exception:  # the points record it
                        pass
    else:
        from wheeliekit.models.wheelie import front_normal_force, liftoff, phase1, phase2
        phase1(), phase2(), front_normal_force(), liftoff()
        if spec.task == "liftoff":  # the lift-off NLP and its warm-start solver, built once
            from wheeliekit.sweeps.liftoff_worker import problem
            problem()
        if spec.task == "scenario":  # compile (or load) the batch simulator once, before the fork
            from wheeliekit.control.wheelie import paper_gains
            from wheeliekit.sim.wheelie_batch import prepare
            law = paper_gains()
            if spec.scenario == "sensor-offset":
                from wheeliekit.robustness.sensor_error import offset_law
                law = offset_law(law.K)
            prepare(law, _wheelie_scenario(spec), _batch_options())
        if spec.task == "scenario":  # design each law once (the robust K: an NLP), before the fork
            ctx = _Context(spec, spec_json)
            for name in spec.controllers:
                try:
                    ctx.controller(name, None)
                except Exception:  # the points record it
                    pass


def evaluate_chunk(spec_json: str, points: list[dict]) -> list[dict]:
    """Evaluate points ({point_id, inputs}); each result carries status, metrics, error, timing; the
    first also ``chunk``: {setup_s (spec, context), design_s, wall_s and cpu_s (the whole chunk), started,
    worker, points}."""
    started, start, cpu = time.time(), time.perf_counter(), time.process_time()
    spec = StudySpec.model_validate_json(spec_json)
    ctx = _Context(spec, spec_json)
    keep = spec.metrics or metric_names(spec)
    setup = time.perf_counter() - start
    out = _evaluate(ctx, points, keep)
    if out:
        out[0]["chunk"] = {"setup_s": setup, "design_s": ctx.design_s, "wall_s": time.perf_counter() - start,
                           "cpu_s": time.process_time() - cpu, "started": started, "worker": str(os.getpid()),
                           "points": len(points)}
    return out


def _evaluate(ctx: _Context, points: list[dict], keep) -> list[dict]:
    spec = ctx.spec
    if spec.task == "limits":
        return _limit_chunk(ctx, points, keep)
    if spec.plant == "wheelie" and spec.task == "scenario" and spec.limit is None:
        return _wheelie_scenario_chunk(ctx, points, keep)
    out = []
    for p in points:
        start = time.perf_counter()
        try:
            metrics = evaluate_point(ctx, p["inputs"])
            status, error = "done", ""
            metrics = {k: metrics.get(k) for k in keep}
        except Exception as exc:  # a failing point is recorded, never fatal to the study
            status, error, metrics = "failed", f"{type(exc).__name__}: {exc}".splitlines()[0], {}
            if os.environ.get("WHEELIEKIT_DEBUG"):
                traceback.print_exc()
        out.append({"point_id": p["point_id"], "status": status, "metrics": metrics, "error": error,
                    "wall_s": time.perf_counter() - start, "host": socket.gethostname(),
                    "worker": str(os.getpid()), "finished": time.time()})
    return out


def _limit_chunk(ctx: _Context, points: list[dict], keep) -> list[dict]:
    """Table cells by lock-step bisection on the batch simulator, grouped by controller × mode."""
    from wheeliekit.robustness.balance_limits import limit_rows

    spec, out = ctx.spec, []
    groups: dict = {}
    for p in points:
        groups.setdefault((p["inputs"]["controller"], p["inputs"]["mode"]), []).append(p)
    sigma = [spec.sensor_noise * s for s in NOISE_SCALE] if spec.sensor_noise else None
    for (controller, mode), members in groups.items():
        start = time.perf_counter()
        cells = {(m["inputs"]["condition"], m["inputs"]["quantity"]): m["point_id"] for m in members}
        try:
            rows = limit_rows(spec.table, ctx.controller(controller, mode), mode, ctx.base, set(cells),
                              noise_sigma=sigma, certify=spec.certify)
            by_cell = {(r["condition"], r["quantity"]): r for r in rows}
            results = [("done", {k: by_cell[c].get(k) for k in keep}, "") for c in cells]
        except Exception as exc:  # the whole group failed: record each point with the reason
            results = [("failed", {}, f"{type(exc).__name__}: {exc}".splitlines()[0])] * len(cells)
        wall = (time.perf_counter() - start) / max(1, len(cells))
        for (cell, pid), (status, metrics, error) in zip(cells.items(), results):
            out.append({"point_id": pid, "status": status, "metrics": metrics, "error": error,
                        "wall_s": wall, "host": socket.gethostname(), "worker": str(os.getpid()),
                        "finished": time.time()})
    return out
