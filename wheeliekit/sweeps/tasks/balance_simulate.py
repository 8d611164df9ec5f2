"""Task balance/scenario: one closed-loop simulation of the self-balancing chair per point (a
scenario of ``sim.balance_scenarios`` in the point's mode and speed condition, with its initial tilt
and leans), by the point's controller or, with ``firmware = "appendix-c"``, by the appendix-C
firmware in the loop (``firmware`` module).

Batch path: when a study's scenario holds its inputs constant (initial-tilt), with no limit search,
firmware or sampled law, a chunk's points of each continuous linear or gain-scheduled controller ×
mode are first simulated together by the batch simulator (``sim.batch``, one compiled call). A point
it finds clearly stable (``screened_stable``) takes the batch's figures; every other point — falling,
not settled, near a bound of the verdict, or a controller the batch does not take (sliding modes) —
is run by the exact simulator as before, so "stable" and "reason" mean exactly what they meant."""

from __future__ import annotations

import os
import time
import traceback
from dataclasses import replace

import numpy as np

from wheeliekit.sweeps.tasks.balance import CONDITIONS, BalanceTask
from wheeliekit.sweeps.tasks.base import shared_records
from wheeliekit.sweeps.tasks.firmware import check_firmware, firmware_run

SCENARIOS = ("trajectory", "chassis-pulses", "terrain-pulses", "terrain-noise", "slopes", "push-50N",
             "initial-tilt")
DEFAULT_SCENARIO = "initial-tilt"
BALANCE_METRICS = ("stable", "reason", "max_abs_theta3", "max_abs_voltage", "final_v", "final_omega",
                   "final_dtheta3", "final_theta3")
FINAL_NAMES = ("v", "omega", "dtheta3", "theta3")  # the batch result's final rows, in order

# Points per chunk on the batch path when a study sets none (the runner caps it at an equal share per
# worker): one batch call per controller × mode is cheap (210 lanes of the quick study: 0.4 s), the
# points it hands to the exact simulator are not (its 30 unstable ones: ~95 % of its CPU), so chunks
# stay small enough to share them out (64: two workers ran 128 and 82 points, 3–7 s of tail).
BATCH_CHUNK = 16
# The batch screen trusts "stable" only this far inside the exact verdict's bounds: the final θ3 and θ̇3
# within SCREEN_MARGIN of their settled bands (on the quick study the batch's final θ3, θ̇3 are within
# 2e-4 of the exact run's, 50 to 100 times less than the margin), the largest |θ3| at the step ends
# FALL_MARGIN below the fall angle (θ3 may peak between two 20 ms step ends: 0.05 rad at 2.5 rad/s).
SCREEN_MARGIN = 0.5
FALL_MARGIN = 0.1


def batch_options():
    """The batch simulator's options in a sweep worker: one thread (the workers use the cores), the
    exact simulator's fall angle (``BalanceOptions.theta3_limit`` [rad]), the other settings the
    defaults (``sim.batch.BatchOptions``)."""
    from wheeliekit.sim.balance import BalanceOptions
    from wheeliekit.sim.batch import BatchOptions
    return BatchOptions(threads=1, theta3_limit=BalanceOptions().theta3_limit)


def constant_inputs(scenario, controller=None):
    """Whether ``scenario`` (a BalanceScenario) holds its inputs constant in time — no ramps in the
    leans, references or slope, no pushes, terrain pulses or noise — as the batch simulator needs.
    With ``controller`` (a law of the scenario's mode): those constant inputs, (w, r) as
    ``sim.batch.simulate_batch`` takes them — w in W_NAMES order, r the references of the mode's
    integrated outputs — or None when they are not constant; evaluated by the exact simulator's own
    ``sim.balance`` input functions at t = 0."""
    profiles = (scenario.lean, scenario.lateral, scenario.v_ref, scenario.omega_ref, scenario.slope)
    constant = (not any(p.ramps for p in profiles) and not scenario.chassis_force.pulses
                and not scenario.terrain.pulses and scenario.terrain_noise is None)
    if controller is None or not constant:
        return constant if controller is None else None
    from wheeliekit.sim.balance import scenario_inputs, scenario_references
    return np.asarray(scenario_inputs(scenario, 0.0), float), np.asarray(scenario_references(controller, scenario, 0.0), float)


def screened_stable(res, margin: float = SCREEN_MARGIN, fall_margin: float = FALL_MARGIN):
    """Per lane of the batch run ``res`` (sim.batch.BatchResult): True where the batch finds it clearly
    stable by the exact simulator's verdict (``sim.balance``: no fall, finite, |θ3(tf)| ≤ final_theta3
    and |θ̇3(tf)| ≤ final_rate of BalanceOptions) with room to spare — finite, no fall, the largest
    |θ3| at most (1 − fall_margin)·theta3_limit [rad], |θ3(tf)| ≤ margin·final_theta3 [rad] and
    |θ̇3(tf)| ≤ margin·final_rate [rad/s]. ``margin``, ``fall_margin`` [-]: fractions of the settled
    bands and of the fall angle (defaults SCREEN_MARGIN, FALL_MARGIN). Returns a bool array per lane;
    the False lanes go to the exact simulator."""
    from wheeliekit.sim.balance import BalanceOptions
    o = BalanceOptions()
    return (res.finite & ~res.fell & (res.max_abs_theta3 <= (1.0 - fall_margin) * o.theta3_limit)
            & (np.abs(res.final[3]) <= margin * o.final_theta3) & (np.abs(res.final[2]) <= margin * o.final_rate))


def balance_columns() -> dict[str, tuple[str, str]]:
    """The column dictionary of BALANCE_METRICS beyond stable and reason: name → (unit, meaning)."""
    from wheeliekit.sim.balance import BALANCE_COLUMNS
    return {"max_abs_theta3": ("rad", "largest |θ3|"), "max_abs_voltage": ("V", "largest |V|"),
            **{f"final_{k}": (BALANCE_COLUMNS[k][0], f"{BALANCE_COLUMNS[k][1]} at the end")
               for k in ("v", "omega", "dtheta3", "theta3")}}


class BalanceSimulate(BalanceTask):
    """balance/scenario: metrics BALANCE_METRICS of one simulated run per point."""

    name = "scenario"

    def metrics(self, spec) -> tuple[str, ...]:
        """BALANCE_METRICS: verdict, largest |θ3| [rad] and |V| [V], the final state."""
        return BALANCE_METRICS

    def columns(self, spec) -> dict[str, tuple[str, str]]:
        """The balance run's metric columns (and a limit search's)."""
        return {**super().columns(spec), **balance_columns()}

    def check_scenario(self, spec) -> None:
        """A scenario of SCENARIOS; none given: initial-tilt."""
        if spec.scenario is None:
            spec.scenario = DEFAULT_SCENARIO
        elif spec.scenario not in SCENARIOS:
            raise ValueError(f"scenario = {spec.scenario!r} is not allowed; expected one of {', '.join(SCENARIOS)}")

    def check_firmware(self, spec) -> None:
        """The firmware's own checks of ``spec`` when it sets one (Freerun, its law and chain
        elements: ``firmware.check_firmware``)."""
        if spec.firmware is not None:
            check_firmware(spec)

    def warm_designs(self, spec, ctx) -> None:
        """The controllers of each mode, unless the firmware runs (it designs per point)."""
        if not spec.firmware:
            super().warm_designs(spec, ctx)

    def scenario_at(self, ctx, inputs: dict, extra: dict | None = None):
        """The point's chair and scenario, as ``run`` simulates them: (BalanceParams, BalanceScenario).

        ``ctx``: the chunk's Context; ``inputs``: the point's (mode, condition, controller, parameter
        values; theta3_0, theta4, alpha4 [rad]); ``extra``: a limit search's values on top of them. The
        scenario of ``ctx.spec`` in the point's mode, its initial speed and references from the
        condition, its initial tilt and leans [rad] from the point; the chair without its user when
        the spec sets ``empty_chair``. Raises ParameterError for a value that is not allowed."""
        from wheeliekit.sim.balance_scenarios import balance_scenario
        values = {**inputs, **(extra or {})}
        params = ctx.params(inputs, extra)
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
        return params, sc

    def run(self, ctx, inputs: dict, extra: dict | None = None) -> dict:
        """The scenario in the point's mode and condition; theta3_0, theta4, alpha4 (inputs or a limit
        search's ``extra``) set the initial tilt and the leans [rad]. One exact closed-loop run
        (``sim.balance.simulate_balance``, or the firmware in the loop). Returns BALANCE_METRICS."""
        from wheeliekit.sim.balance import simulate_balance
        params, sc = self.scenario_at(ctx, inputs, extra)
        if ctx.spec.firmware:
            run = firmware_run(ctx, params, sc, inputs["controller"])
        else:
            run = simulate_balance(params, self.law(ctx, inputs, params), sc)
        final = run.final_state()
        return {"stable": run.stable, "reason": run.reason, "max_abs_theta3": run.max_abs_theta3,
                "max_abs_voltage": run.max_abs_voltage, **{f"final_{k}": v for k, v in final.items()}}

    @staticmethod
    def law(ctx, inputs: dict, params):
        """The point's controller (``inputs``: its controller and mode; ``ctx.controller`` designs it once
        per process); a gain-scheduled one as the law for the point's user mass ``params.m4`` [kg]."""
        controller = ctx.controller(inputs["controller"], inputs["mode"])
        if hasattr(controller, "at"):  # gain scheduling: the law for this point's user mass
            controller = controller.at(params.m4)
        return controller

    # --- the batch path ----------------------------------------------------------------------
    def batch_supported(self, spec) -> bool:
        """Whether points of ``spec`` may go through the batch simulator (``sim.batch``): no limit
        search, no firmware, no sampled law (``discrete``), and a scenario whose inputs are constant
        in time in each of its modes (``constant_inputs``: initial-tilt). Which controllers a lane
        takes is decided per point (``batch_law``); the others run one at a time."""
        if spec.limit is not None or spec.firmware or spec.discrete is not None:
            return False
        from wheeliekit.sim.balance_scenarios import balance_scenario
        try:
            return all(constant_inputs(balance_scenario(spec.scenario, mode)) for mode in spec.modes)
        except Exception:  # an unknown scenario: the points report it
            return False

    def chunk_size(self, spec) -> int | None:
        """BATCH_CHUNK points per chunk (one batch call per controller × mode) when ``spec`` takes the
        batch path (``batch_supported``); None otherwise (the runner's small, tapered chunks)."""
        return BATCH_CHUNK if self.batch_supported(spec) else None

    @staticmethod
    def batch_law(controller):
        """``controller`` as a batch lane runs it, or None when the batch path does not take it: a
        continuous LinearController (pi, lqr, robust) or a continuous gain-scheduled law (each lane
        gets the gains at its own m4, as ``ScheduledController.at``); sliding modes and sampled laws
        run one at a time on the exact simulator."""
        from wheeliekit.control.design import LinearController
        if getattr(controller, "Ts", None) is not None:
            return None
        if isinstance(controller, LinearController) or hasattr(controller, "gains_at"):
            return controller
        return None

    def warm_up(self, spec, ctx) -> None:
        """The models and the designs (``BalanceTask.warm_up``) and, on the batch path, each batch law's
        compiled simulator loaded (compiled once per machine) before the fork."""
        super().warm_up(spec, ctx)
        if not self.batch_supported(spec):
            return
        from wheeliekit.models.balance import to_vector
        from wheeliekit.sim.balance_scenarios import balance_scenario
        from wheeliekit.sim.batch import simulate_batch
        for name in spec.controllers:
            for mode in spec.modes:
                try:
                    law = self.batch_law(ctx.controller(name, mode))
                    if law is None:
                        continue
                    w, r = constant_inputs(balance_scenario(spec.scenario, mode), law)
                    simulate_batch(law, np.array(to_vector(ctx.base), float)[:, None], np.zeros((4, 1)),
                                   w[:, None], r[:, None], 0.02, batch_options())
                except Exception:  # the points record it
                    pass

    def batch(self, ctx, cases: list[tuple[dict, dict | None]]) -> list:
        """BALANCE_METRICS of many points, their lanes in one batch call per controller × mode.

        ``ctx``: the chunk's Context; ``cases``: the points' (inputs, extra) as ``run`` takes them.
        Each lane is simulated by ``sim.batch.simulate_batch``; a lane the batch finds clearly stable
        (``screened_stable``) gets its metrics from it (stable True, reason "ok", max_abs_theta3 [rad]
        and max_abs_voltage [V] the batch's extremes, final_* its state at t_final). Every other point
        — the batch found it falling, not settled, not finite or near a bound of the exact verdict, its
        controller or scenario is not one the batch takes, or its batch call failed — is run exactly
        (``run``), so each "unstable" verdict, its reason and its figures are the exact simulator's.
        Returns one entry per case: its metrics or, for a point that fails, its exception."""
        return self._batch(ctx, cases)[0]

    def _batch(self, ctx, cases):
        """(found, wall_s): ``batch``'s entries and each point's wall time [s] (its share of its batch
        call, plus its own exact run if it had one)."""
        from wheeliekit.models.balance import to_vector
        from wheeliekit.sim.batch import simulate_batch
        found, wall = [None] * len(cases), [0.0] * len(cases)
        groups: dict = {}  # (controller, mode) → [(case index, params, scenario)]
        exact = []
        for i, (inputs, extra) in enumerate(cases):
            start = time.perf_counter()
            if ctx.spec.firmware:  # the firmware in the loop: always one exact run
                exact.append(i)
                continue
            try:
                params, sc = self.scenario_at(ctx, inputs, extra)
                law = self.batch_law(ctx.controller(inputs["controller"], inputs["mode"]))
                if law is None or not constant_inputs(sc):
                    exact.append(i)
                else:
                    groups.setdefault((inputs["controller"], inputs["mode"]), []).append((i, params, sc))
            except Exception as exc:  # recorded per point by the caller
                found[i] = exc
            wall[i] += time.perf_counter() - start
        for (name, mode), lanes in groups.items():
            start = time.perf_counter()
            try:
                law = self.batch_law(ctx.controller(name, mode))
                t_final = {sc.t_final for _, _, sc in lanes}
                if len(t_final) != 1:
                    raise ValueError("lanes of one batch call share their duration")
                consts = [constant_inputs(sc, law) for _, _, sc in lanes]
                res = simulate_batch(law, np.array([to_vector(p) for _, p, _ in lanes], float).T,
                                     np.array([sc.x0 for _, _, sc in lanes], float).T,
                                     np.array([w for w, _ in consts], float).T,
                                     np.array([r for _, r in consts], float).T, t_final.pop(), batch_options())
                trusted = screened_stable(res)
            except Exception:  # the batch call failed: its lanes run exactly
                if os.environ.get("WHEELIEKIT_DEBUG"):
                    traceback.print_exc()
                res, trusted = None, np.zeros(len(lanes), bool)
            share = (time.perf_counter() - start) / len(lanes)
            for k, (i, _, _) in enumerate(lanes):
                wall[i] += share
                if trusted[k]:
                    found[i] = {"stable": True, "reason": "ok", "max_abs_theta3": float(res.max_abs_theta3[k]),
                                "max_abs_voltage": float(res.max_abs_voltage[k]),
                                **{f"final_{n}": float(res.final[j, k]) for j, n in enumerate(FINAL_NAMES)}}
                else:
                    exact.append(i)
        for i in sorted(exact):
            start = time.perf_counter()
            try:
                found[i] = self.run(ctx, *cases[i])
            except Exception as exc:  # recorded per point by the caller
                found[i] = exc
            wall[i] += time.perf_counter() - start
        return found, wall

    def evaluate(self, ctx, chunk: list[dict], keep: tuple[str, ...]) -> list[dict]:
        """On the batch path (``batch_supported``), the chunk through ``batch`` (each point's wall time
        its share of its batch call plus its own exact run, if any); otherwise point by point."""
        if not self.batch_supported(ctx.spec):
            return super().evaluate(ctx, chunk, keep)
        found, wall = self._batch(ctx, [(p["inputs"], None) for p in chunk])
        out = []
        for p, r, w in zip(chunk, found, wall):
            out.extend(shared_records([p], [r], keep, w))
        return out

TASK = BalanceSimulate()
