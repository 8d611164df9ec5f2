"""Task balance/scenario: one closed-loop simulation of the self-balancing chair per point (a
scenario of ``sim.balance_scenarios`` in the point's mode and speed condition, with its initial tilt
and leans), by the point's controller or, with ``firmware = "appendix-c"``, by the appendix-C
firmware in the loop (``firmware`` module)."""

from __future__ import annotations

from dataclasses import replace

from wheeliekit.sweeps.tasks.balance import CONDITIONS, BalanceTask
from wheeliekit.sweeps.tasks.firmware import check_firmware, firmware_run

SCENARIOS = ("trajectory", "chassis-pulses", "terrain-pulses", "terrain-noise", "slopes", "push-50N",
             "initial-tilt")
DEFAULT_SCENARIO = "initial-tilt"
BALANCE_METRICS = ("stable", "reason", "max_abs_theta3", "max_abs_voltage", "final_v", "final_omega",
                   "final_dtheta3", "final_theta3")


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

    def run(self, ctx, inputs: dict, extra: dict | None = None) -> dict:
        """The scenario in the point's mode and condition; theta3_0, theta4, alpha4 (inputs or a limit
        search's ``extra``) set the initial tilt and the leans [rad]."""
        from wheeliekit.sim.balance import simulate_balance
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
        if ctx.spec.firmware:
            run = firmware_run(ctx, params, sc, inputs["controller"])
        else:
            controller = ctx.controller(inputs["controller"], mode)
            if hasattr(controller, "at"):  # gain scheduling: the law for this point's user mass
                controller = controller.at(params.m4)
            run = simulate_balance(params, controller, sc)
        final = run.final_state()
        return {"stable": run.stable, "reason": run.reason, "max_abs_theta3": run.max_abs_theta3,
                "max_abs_voltage": run.max_abs_voltage, **{f"final_{k}": v for k, v in final.items()}}


TASK = BalanceSimulate()
