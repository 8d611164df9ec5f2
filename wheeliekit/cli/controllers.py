"""The self-balancing chair's controllers: `design` one, `reproduce-designs` beside the thesis, and
`export-controller` as C99 code."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from wheeliekit.cli.common import (JSON, _discrete_law_period, _kv_table, _out_dir, _print_json, app, err_console,
                                   out_console)
from wheeliekit.errors import ConfigError


@app.command()
def design(
    plant: str = typer.Option("derived", help="thesis-linear | derived | derived-fit"),
    controller: str = typer.Option("lqr", help="pi | lqr | smc | dsmc | robust | scheduled "
                                   "(dsmc: discrete sliding mode, with --discrete TS, e.g. the thesis's 0.02 s)"),
    mode: str = typer.Option("joystick", help="freerun | indoor | joystick"),
    discrete: Optional[float] = typer.Option(None, "--discrete", help="sampling period Ts [s] (ZOH)"),
    as_json: bool = JSON,
):
    """Design a self-balancing controller (seed 001 ch. 5) and print its gains and poles."""
    from wheeliekit.control.balance_designs import design_balance

    _discrete_law_period(controller, discrete)
    ctrl = design_balance(controller, mode, plant, discrete)
    payload = {"plant": plant, **ctrl.to_dict()}
    if as_json:
        _print_json(payload)
        return
    out_console.print(_kv_table(f"{controller.upper()} / {mode} / {plant}", {
        k: (v if not isinstance(v, list) else str(v)) for k, v in payload.items()}))


@app.command("reproduce-designs")
def reproduce_designs(
    out: Path = typer.Option(Path("wheeliekit-out/designs"), "--out", help="output folder"),
    as_json: bool = JSON,
):
    """Seed 001's designs recomputed from its printed A, B, and our linearisation beside eq 4.63."""
    from wheeliekit.control.balance_reproduction import linearisation_beside_printed, thesis_linear_reproduction
    from wheeliekit.reports.writers import write_designs

    out = _out_dir(out)
    table = thesis_linear_reproduction()
    linear = {p: linearisation_beside_printed(p) for p in ("derived", "derived-fit")}
    files = write_designs(table, linear, out)
    judged = table.dropna(subset=["tolerance"])
    payload = {"entries": len(table), "judged": len(judged),
               "within": int(judged["within"].astype(bool).sum()), "outputs": files,
               "poles": {p: v[1].to_dict(orient="records") for p, v in linear.items()}}
    if as_json:
        _print_json(payload)
        return
    out_console.print(_kv_table("Designs beside the thesis", {
        "entries compared": payload["entries"], "judged": payload["judged"],
        "within tolerance": payload["within"], **files}))


@app.command("export-controller")
def export_controller(
    controller: str = typer.Option("lqr", help="pi | lqr | smc | dsmc | robust | scheduled"),
    mode: str = typer.Option("joystick", help="freerun | indoor | joystick"),
    plant: str = typer.Option("derived", help="design on: thesis-linear | derived | derived-fit"),
    discrete: float = typer.Option(0.02, "--discrete", help="sampling period Ts [s] the C code runs at"),
    out: Path = typer.Option(Path("wheeliekit-out/controller"), "--out", help="output folder"),
    prefix: Optional[str] = typer.Option(None, "--prefix", help="C identifier prefix (default "
                                         "wk_<controller>_<mode>)"),
    check: bool = typer.Option(False, "--check", help="compile it (-std=c99 -Wall -Wextra -Werror, PC "
                               "and freestanding) and run it in the loop against the Python law"),
    scenario: str = typer.Option("trajectory", help="--check scenario: trajectory | chassis-pulses | "
                                 "terrain-pulses | terrain-noise | slopes | push-50N | initial-tilt"),
    sim_plant: Optional[str] = typer.Option(None, "--sim-plant", help="--check chair: derived | derived-fit "
                                            "(default: the design plant; derived for thesis-linear)"),
    as_json: bool = JSON,
):
    """Write a dependency-free C99 header and source of a designed law (init/step API, saturation and
    anti-windup); --check compiles it and runs it in the loop against the Python law."""
    from wheeliekit.control.balance_designs import design_balance, plant_params
    from wheeliekit.control.export_c import c_controller
    from wheeliekit.sim.balance_scenarios import balance_scenario
    from wheeliekit.sim.sil import SIL_COLUMNS, build_checks, sil_check, write_c

    out = _out_dir(out)
    chair = sim_plant or (plant if plant != "thesis-linear" else "derived")
    params = plant_params(chair)
    sc = balance_scenario(scenario, mode) if check else None
    law = design_balance(controller, mode, plant, discrete)
    try:
        code = c_controller(law, prefix)
    except ValueError as exc:
        raise ConfigError(f"--prefix {prefix!r}: {exc}") from None
    files = write_c(code, out)
    payload = {"files": files, "prefix": code.prefix, "Ts": code.Ts, "law": code.description,
               "sil_max_abs_diff": None}
    if check:
        with err_console.status("compiling and running the C law in the loop", spinner="dots"):
            payload["build"] = build_checks(code)
            result = sil_check(law, params, sc, code)
        from wheeliekit.reports.tables import write_table
        trace = write_table(result.trace, out / "sil.csv", SIL_COLUMNS)
        payload.update({"sil_max_abs_diff": result.max_abs_diff, "sil_plant": chair, **result.to_dict(),
                        "files": files + [str(trace)]})
    if as_json:
        _print_json(payload)
        return
    out_console.print(_kv_table(f"C export: {code.prefix}", {
        k: (v if not isinstance(v, (list, dict)) else str(v)) for k, v in payload.items()}))
