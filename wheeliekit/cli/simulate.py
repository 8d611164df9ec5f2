"""`simulate wheelie` and `simulate balance`: the closed-loop simulations of both seeds' chairs."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer

from wheeliekit.cli.common import (BMI, JSON, MASS, OFFSET, PARAMS, PRESET, STATURE, TYPER, _discrete_law_period,
                                   _kv_table, _outputs, _params, _print_frame, _print_json, app, err_console,
                                   out_console)
from wheeliekit.errors import ConfigError

simulate_app = typer.Typer(**TYPER, help="Closed-loop simulations.")
app.add_typer(simulate_app, name="simulate")


@simulate_app.command("wheelie")
def simulate_wheelie_cmd(
    preset_name: Optional[str] = PRESET, params_file: Optional[Path] = PARAMS,
    mass: Optional[float] = MASS, stature: Optional[float] = STATURE, bmi: Optional[float] = BMI,
    offset: Optional[float] = OFFSET,
    scenario: str = typer.Option("seed000", help="scenario: seed000 (paper §5.3), rise, or ramp (level "
                                 "ground, then --slope at --ramp-at; --speed on it)"),
    slope: Optional[float] = typer.Option(None, "--slope", help="ramp: the slope after the change [rad], "
                                          "+ up, − down (1:12 is 0.0831)"),
    speed: Optional[float] = typer.Option(None, "--speed", help="ramp: reference speed [m/s] (0.5)"),
    ramp_at: Optional[float] = typer.Option(None, "--ramp-at", help="ramp: the axle's travel to the change of "
                                            "slope [m] (2.0)"),
    family: Optional[str] = typer.Option(None, help="mass | stature | offset | all"),
    grid: bool = typer.Option(False, "--grid", help="also mass × stature × offset together"),
    gains: str = typer.Option("paper", help="paper | tuned | lqr"),
    torque_max: Optional[float] = typer.Option(None, "--torque-max", help="saturation [N·m]"),
    fall_angle: float = typer.Option(0.6, "--fall-angle", help="rearward fall angle [rad]"),
    engine: Optional[str] = typer.Option(
        None, "--engine", help="batch (all cases in one compiled call; the default for more than one "
        "case) | exact (event-located DOP853, case by case; the default for one)"),
    out: Optional[Path] = typer.Option(None, "--out", help="output folder (wheeliekit-out/wheelie; with --json, files only when --out is given)"),
    as_json: bool = JSON,
):
    """The seed's closed-loop scenario for the nominal user, a family, and/or the grid."""
    from rich.progress import Progress

    from wheeliekit.models import compose
    from wheeliekit.reports.writers import write_family_run
    from wheeliekit.robustness.wheelie_families import ENGINES, GAINS, run_cases, study_cases, wheelie_controller
    from wheeliekit.sim import HybridOptions, rise_scenario, seed000_scenario
    from wheeliekit.errors import UnknownNameError

    scenarios = {"seed000": seed000_scenario, "rise": rise_scenario, "ramp": None}
    if scenario not in scenarios:
        raise UnknownNameError("scenario", scenario, list(scenarios))
    if scenario == "ramp":
        from wheeliekit.robustness.ramps import check_ramp
        from wheeliekit.sim.scenario import RAMP_AT
        if slope is None:
            raise ConfigError("--scenario ramp needs --slope [rad] (+ up, − down)")
        speed, ramp_at = 0.5 if speed is None else speed, RAMP_AT if ramp_at is None else ramp_at
        check_ramp(slope, speed, ramp_at)
    elif slope is not None:
        raise ConfigError("--slope needs --scenario ramp (a constant slope is `slope = …` [rad] in a params file)")
    else:
        ignored = [name for name, value in (("--speed", speed), ("--ramp-at", ramp_at)) if value is not None]
        if ignored:
            raise ConfigError(f"{' and '.join(ignored)} need{'s' if len(ignored) == 1 else ''} --scenario ramp "
                              f"(the {scenario} scenario sets its own references)")
    if gains not in GAINS:
        raise UnknownNameError("gains", gains, list(GAINS))
    if torque_max is not None and torque_max <= 0:
        raise ConfigError(f"--torque-max = {torque_max} is not allowed; expected a number > 0 N·m")
    if not 0.05 <= fall_angle <= 1.5:
        raise ConfigError(f"--fall-angle = {fall_angle} is not allowed; expected a number in [0.05, 1.5] rad")
    if engine is not None and engine not in ENGINES:
        raise UnknownNameError("engine", engine, list(ENGINES))
    params = _params(preset_name, params_file, mass, stature, bmi, offset)
    cases = study_cases(params, family, grid)
    engine = engine or ("batch" if len(cases) > 1 else "exact")
    body = compose(params)
    criterion, limit = None, None
    if scenario == "ramp":
        from wheeliekit.robustness.ramps import HELD, judged_ramp
        chosen, criterion = judged_ramp(slope, speed, body.R, ramp_at), HELD
    else:
        chosen = scenarios[scenario]()
    out = _outputs(out, as_json, "wheelie")
    with err_console.status(f"designing the {gains} controller", spinner="dots"):
        controller = wheelie_controller(gains, body, torque_max)
    if engine == "batch":
        from wheeliekit.sim.wheelie_batch import prepare
        with err_console.status("compiling the batch simulator (cached after the first time)", spinner="dots"):
            prepare(controller, chosen, record=True)
    with Progress(console=err_console, transient=True) as bar:
        task = bar.add_task(f"simulating ({engine})", total=len(cases))
        run = run_cases(cases, controller, chosen, criterion, options=HybridOptions(fall_angle=fall_angle),
                        progress=lambda i, n: bar.update(task, completed=i), engine=engine)
    if scenario == "ramp":
        from wheeliekit.models.stability import static_stability
        from wheeliekit.robustness.ramps import judge_ramp_run, largest_ramp
        run = judge_ramp_run(run, chosen, [compose(case.params).R for case in cases])
        with err_console.status("the steepest ramp held (batch)", spinner="dots"):
            limit = largest_ramp(body, controller, speed, ramp_at=ramp_at,
                                 rear_tip=static_stability(params).rear_tip_rad)
    files = {} if out is None else write_family_run(run, out)
    if as_json:
        extra = {"ramp_limit": {k: v for k, v in limit.to_dict().items() if k != "runs"}} if limit else {}
        _print_json({**run.to_dict(), "engine": engine, **extra, "outputs": files})
        return
    shown = ["family", "value", "stable", "reason", "J_rise", "peak_torque", "peak_phi_after_push",
             "settle_rise_s", "settle_speed_s"]
    _print_frame(run.summary[shown])
    if limit is not None:
        out_console.print(_kv_table(f"Steepest ramp held at {speed:g} m/s (nominal user, {gains} gains)", {
            "up [deg]": f"{'≥ ' if limit.censored_up else ''}{math.degrees(limit.up):.2f}",
            "down [deg]": f"{'≥ ' if limit.censored_down else ''}{math.degrees(limit.down):.2f}",
            "up ended by": f"{limit.up_reason} ({limit.up_bound})" if limit.up_reason else "the search's end",
            "down ended by": f"{limit.down_reason} ({limit.down_bound})" if limit.down_reason else "the search's end",
            "grid step [deg]": f"{math.degrees(limit.step):.2f}"}))
    out_console.print(_kv_table("Written", files))


@simulate_app.command("balance")
def simulate_balance_cmd(
    ctx: typer.Context,
    controller: str = typer.Option("lqr", help="pi | lqr | smc | dsmc | robust | scheduled "
                                   "(dsmc: discrete sliding mode, with --discrete TS, e.g. the thesis's 0.02 s)"),
    mode: str = typer.Option("joystick", help="freerun | indoor | joystick"),
    scenario: str = typer.Option("initial-tilt", help="trajectory | chassis-pulses | terrain-pulses | "
                                 "terrain-noise | slopes | push-50N | initial-tilt"),
    plant: str = typer.Option("derived", help="simulated model: derived | derived-fit"),
    design_plant: Optional[str] = typer.Option(None, "--design-plant",
                                               help="design on: thesis-linear | derived | derived-fit "
                                                    "(default: the simulated plant)"),
    discrete: Optional[float] = typer.Option(None, "--discrete", help="sampling period Ts [s]"),
    inductance: bool = typer.Option(False, "--inductance", help="motor currents as states (eq 4.51)"),
    seed: int = typer.Option(0, help="seed of the terrain noise (and of the firmware's IMU noise)"),
    empty_chair: bool = typer.Option(False, "--empty-chair", help="the chair without its user (m4 = 0), "
                                     "as the prototype was tested (§7)"),
    firmware: Optional[str] = typer.Option(None, "--firmware", help="appendix-c: the prototype's own code "
                                           "(appendix C: Freerun, PI) compiled and stepped in the loop with "
                                           "its sensors, instead of --controller"),
    firmware_law: str = typer.Option("printed", "--firmware-law", help="printed | design: the firmware's own "
                                     "law, or --controller (with --discrete) run by it"),
    firmware_reading: str = typer.Option("decimal", "--firmware-reading", help="decimal | comma: L3944 "
                                         "'-1,9' and L3950 '20,347' as decimal commas (meant) or C comma "
                                         "operators (as printed)"),
    wiring: Optional[float] = typer.Option(None, "--wiring", help="firmware: model voltage = WIRING × "
                                           "bridge voltage, -1 or 1 (default: -1 for the printed law, 1 for "
                                           "a design)"),
    out: Optional[Path] = typer.Option(None, "--out", help="output folder (wheeliekit-out/balance; with --json, files only when --out is given)"),
    as_json: bool = JSON,
):
    """Nonlinear closed loop of the self-balancing chair in a §6.2–6.4 scenario (CSV + HTML)."""
    from wheeliekit.control.balance_designs import design_balance, plant_params
    from wheeliekit.reports.writers import write_balance_run
    from wheeliekit.sim.balance import BalanceOptions, simulate_balance
    from wheeliekit.sim.balance_scenarios import balance_scenario

    if firmware is None:  # these set how the firmware runs: without it they would do nothing
        given = [f"--{name.replace('_', '-')}" for name in ("firmware_law", "firmware_reading", "wiring")
                 if ctx.get_parameter_source(name).name != "DEFAULT"]
        if given:
            raise ConfigError(f"{', '.join(given)} {'needs' if len(given) == 1 else 'need'} --firmware appendix-c")
    if firmware is not None:
        if firmware != "appendix-c":
            raise ConfigError(f"--firmware {firmware!r} is not allowed; expected appendix-c")
        if mode != "freerun":
            raise ConfigError(f"--mode {mode!r}: the appendix-C firmware runs freerun")
        if firmware_law not in ("printed", "design") or firmware_reading not in ("decimal", "comma"):
            raise ConfigError("--firmware-law expects printed or design; --firmware-reading decimal or comma")
        if wiring not in (None, 1.0, -1.0):
            raise ConfigError(f"--wiring = {wiring} is not allowed; expected -1 or 1")
        if firmware_law == "design" and (not discrete or controller not in ("pi", "lqr", "robust", "scheduled")):
            raise ConfigError("--firmware-law design runs a sampled linear law: --controller pi, lqr, robust or "
                              "scheduled with --discrete TS")
    _discrete_law_period(controller, discrete)
    out = _outputs(out, as_json, "balance")
    params = plant_params(plant)
    if empty_chair:
        from wheeliekit.sim.firmware import empty_chair as without_user
        params = without_user(params)
    sc = balance_scenario(scenario, mode, seed)
    if firmware is not None:
        from wheeliekit.sim.firmware import FirmwareReading, simulate_firmware
        design = None
        if firmware_law == "design":
            design = design_balance(controller, mode, design_plant or plant, discrete,
                                    params if empty_chair else None)
            design = design.at(params.m4) if hasattr(design, "at") else design
        with err_console.status(f"compiling and running the appendix-C firmware ({scenario})", spinner="dots"):
            fw = simulate_firmware(params, sc, FirmwareReading(firmware_reading, wiring, seed=seed), design=design)
        run = fw.run
        files = {} if out is None else write_balance_run(run, out)
        if as_json:
            _print_json({**fw.to_dict(), "plant": plant, "empty_chair": empty_chair, "outputs": files})
            return
        out_console.print(_kv_table(f"firmware appendix-c ({firmware_law}, {firmware_reading}) / {scenario} "
                                    f"on {plant}", {
            "held": run.stable, "reason": run.reason, "max |θ3| [rad]": run.max_abs_theta3,
            "max |V| [V]": run.max_abs_voltage, **files}))
        return
    ctrl = design_balance(controller, mode, design_plant or plant, discrete, params if empty_chair else None)
    if hasattr(ctrl, "at"):  # gain scheduling: the law for the simulated user's mass
        ctrl = ctrl.at(params.m4)
    with err_console.status(f"simulating {controller}/{mode}/{scenario}", spinner="dots"):
        run = simulate_balance(params, ctrl, sc, BalanceOptions(inductance=inductance))
    files = {} if out is None else write_balance_run(run, out)
    if as_json:
        _print_json({**run.to_dict(), "plant": plant, "design_plant": design_plant or plant,
                     "empty_chair": empty_chair, "outputs": files})
        return
    out_console.print(_kv_table(f"{controller}/{mode}/{scenario} on {plant}", {
        "stable": run.stable, "reason": run.reason, "max |θ3| [rad]": run.max_abs_theta3,
        "max |V| [V]": run.max_abs_voltage, **{f"final {k}": v for k, v in run.final_state().items()},
        **files}))
