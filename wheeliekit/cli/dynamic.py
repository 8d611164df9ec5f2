"""`dynamic-stability`: the seed-000 chair's dynamic-stability battery (a start up a slope, a stop down
it and a braked roll-back, at the motor's limit) for one user and chair."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer

from wheeliekit.cli.common import (BMI, JSON, MASS, OFFSET, PARAMS, PRESET, STATURE, _outputs, _params, _print_frame,
                                   _print_json, _kv_table, app, out_console)
from wheeliekit.errors import ConfigError


def _numbers(text: str, option: str, example: str) -> list[float]:
    """A comma-separated list of finite numbers, or a one-line ConfigError naming ``option``."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ConfigError(f"{option} {text!r} is not allowed; expected numbers separated by commas, e.g. "
                          f"{example}") from None
    if not all(math.isfinite(v) for v in values):
        raise ConfigError(f"{option} {text!r}: every value must be a finite number")
    return values


@app.command("dynamic-stability")
def dynamic_stability(
    preset_name: Optional[str] = PRESET, params_file: Optional[Path] = PARAMS,
    mass: Optional[float] = MASS, stature: Optional[float] = STATURE, bmi: Optional[float] = BMI,
    offset: Optional[float] = OFFSET,
    torque_max: float = typer.Option(60.0, "--torque-max", help="motor torque limit at the wheels [N·m]: the "
                                     "start's torque, the brakes' and the assist's saturation"),
    slopes: str = typer.Option("0,3,6,10", "--slopes", help="slopes [°], magnitudes separated by commas, each in "
                               "[0, 20]: uphill for the start and the braked roll-back, downhill for the stop"),
    controllers: str = typer.Option("none,paper", "--controllers", help="separated by commas: none (the "
                                    "manoeuvre's torque alone); with a balance assist once the casters lift: paper "
                                    "(the paper's gains), tuned (tuned by optimal control for this user, about "
                                    "1 s), lqr (LQR at this user), robust (one K tuned over users of 60–90 kg × "
                                    "1.60–1.90 m × offset −0.05…0.10 m in this chair: about 4 s more)"),
    ramp_time: float = typer.Option(0.5, "--ramp-time", help="the start's torque ramp from 0 to --torque-max [s]; "
                                    "0: a step"),
    step_speed: float = typer.Option(1.0, "--step-speed", help="speed off the steps down [m/s], coasting"),
    step_depths: str = typer.Option("0.05,0.10", "--step-depths", help="the steps' depths [m], separated by "
                                    "commas, each below the rear wheels' radius and at most 0.3 m"),
    block_speed: float = typer.Option(1.5, "--block-speed", help="speed into the block [m/s], coasting"),
    block_height: float = typer.Option(0.02, "--block-height", help="the block's height [m], below the caster "
                                       "radius"),
    out: Optional[Path] = typer.Option(None, "--out", help="output folder (default wheeliekit-out/"
                                       "dynamic-stability; with --json and no --out nothing is written)"),
    as_json: bool = JSON,
):
    """Dynamic stability (ISO 7176-2 style): a start from rest up each slope at the motor's limit, a stop
    from 1.5 m/s down it, a braked roll-back at 1 m/s on it, steps down of 5 and 10 cm and a 2 cm block
    met coasting down it, each scored 3 (no lift) to 0 (a tip), for each controller (by default without
    assist and with the paper's gains); writes dynamic_stability.csv and dynamic_stability.html."""
    from wheeliekit.reports.dynamic_pages import write_dynamic
    from wheeliekit.robustness.dynamic_stability import (DynamicOptions, check_battery, check_options,
                                                         dynamic_battery, dynamic_scores)
    from wheeliekit.robustness.fitting import user_label

    if not (math.isfinite(torque_max) and 0.0 < torque_max <= 1000.0):
        raise ConfigError(f"--torque-max = {torque_max} is not allowed; expected a torque in (0, 1000] N·m")
    grid = _numbers(slopes, "--slopes", "0,3,6,10")
    laws = [c.strip() for c in controllers.split(",") if c.strip()]
    check_battery(torque_max, grid, laws)
    depths = _numbers(step_depths, "--step-depths", "0.05,0.10")
    params = _params(preset_name, params_file, mass, stature, bmi, offset)
    options = DynamicOptions(ramp_time=ramp_time, step_speed=step_speed, step_depths=tuple(depths),
                             block_speed=block_speed, block_height=block_height)
    check_options(options, params)
    folder = _outputs(out, as_json, "dynamic-stability")
    frame = dynamic_battery(params, torque_max, grid, laws, options, series=folder is not None)
    rear, forward = dynamic_scores(frame)
    user = params.user
    note = (f"{user_label(user.stature, user.body_mass)}, shoulder–axle offset {user.offset:+g} m; motor limit "
            f"{torque_max:g} N·m")
    files = write_dynamic(frame, folder, note) if folder is not None else {}
    if as_json:
        _print_json({"torque_max": torque_max, "slopes_deg": grid, "controllers": laws,
                     "dynamic_rear_score": rear, "dynamic_forward_score": forward,
                     "rows": frame.to_dict(orient="records"), "outputs": files})
        return
    _print_frame(frame[["controller", "manoeuvre", "slope_deg", "score", "verdict", "pitch_margin"]].round(3))
    out_console.print(_kv_table("Worst scores", {"rear (start, stop_reverse)": rear,
                                                 "forward (stop_forward, steps down, block)": forward}))
    out_console.print(_kv_table("Written", files))
