"""`fitting` (the design table of shoulder–axle offsets for one user, a population or a clinic's list)
and `stability` (the static tipping angles), which share the offset grid."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from wheeliekit.cli.common import (BMI, JSON, MASS, OFFSET, PARAMS, PRESET, STATURE, UNCERTAINTY, _counted_progress,
                                   _kv_table, _out_dir, _params, _plus_minus, _print_frame, _print_json, _safe,
                                   _trunk_limits, _uncertainty, app, out_console)
from wheeliekit.errors import ConfigError, WheeliekitError


@app.command()
def stability(
    preset_name: Optional[str] = PRESET, params_file: Optional[Path] = PARAMS,
    mass: Optional[float] = MASS, stature: Optional[float] = STATURE, bmi: Optional[float] = BMI,
    offset: Optional[float] = OFFSET,
    trunk_lean: float = typer.Option(
        0.0, "--trunk-lean", help="the user's trunk about the hip [rad], forward > 0, |ψ| ≤ 1.2"),
    offsets: Optional[str] = typer.Option(
        None, "--offsets", help="START:STOP:NUM [m]: also one row per shoulder–axle offset"),
    uncertainty: Optional[Path] = UNCERTAINTY,
    as_json: bool = JSON,
):
    """Static stability: the platform slopes [°] at which the occupied chair tips backward (facing
    up-slope, casters lift) and forward (facing down-slope, rear wheels lift), brakes on."""
    from wheeliekit.models.stability import (STABILITY_COLUMNS, TRUNK_LEAN_LIMIT, stability_along_offsets,
                                             static_stability)

    if not abs(trunk_lean) <= TRUNK_LEAN_LIMIT:
        raise ConfigError(f"--trunk-lean = {trunk_lean} is not allowed; expected an angle in "
                          f"[-{TRUNK_LEAN_LIMIT}, {TRUNK_LEAN_LIMIT}] rad")
    grid = _offset_grid(offsets) if offsets is not None else None
    params = _params(preset_name, params_file, mass, stature, bmi, offset)
    unc = _uncertainty(uncertainty, params_file, params)
    result = static_stability(params, trunk_lean)
    rows = stability_along_offsets(params, grid, trunk_lean) if grid is not None else None
    spread = None
    if unc is not None:
        from wheeliekit.uncertainty.outcomes import stability_uncertainty

        spread = stability_uncertainty(params, unc, trunk_lean)
    if as_json:
        payload = result.to_dict()
        if spread is not None:
            payload["uncertainty"] = {**spread, **unc.to_dict()}
        if rows is not None:
            payload["rows"] = rows.to_dict(orient="records")
        _print_json(payload)
        return
    out_console.print(_kv_table(
        f"Static stability, trunk at {trunk_lean:g} rad ({math.degrees(trunk_lean):.1f}°)", {
            "rearward tipping angle [°]": result.rear_tip_deg if spread is None else _plus_minus(
                result.rear_tip_deg, spread["rear_tip_deg"]["sd"]),
            "forward tipping angle [°]": result.forward_tip_deg if spread is None else _plus_minus(
                result.forward_tip_deg, spread["forward_tip_deg"]["sd"]),
            "centre of mass ahead of the rear contact, com_x [m]": result.com_x,
            "centre of mass above the ground, com_y [m]": result.com_y,
            "mass: user + frame + rear wheels [kg]": result.mass,
            "shoulder–axle offset [m]": result.offset}))
    if rows is not None:
        shown = ("offset", "rear_tip_deg", "forward_tip_deg", "com_x", "com_y")
        table = Table(title="Along the shoulder–axle offsets")
        for name in shown:
            table.add_column(_safe(f"{name} [{STABILITY_COLUMNS[name][0]}]"), justify="right")
        for row in rows.itertuples(index=False):
            table.add_row(*(f"{getattr(row, name):.4g}" for name in shown))
        out_console.print(table)


def _offset_grid(text: str):
    """START:STOP:NUM → NUM offsets [m] in [-0.30, 0.30]; each message names the part that is wrong."""
    import numpy as np

    parts = text.split(":")
    example = "expected START:STOP:NUM, e.g. -0.05:0.15:21"
    if len(parts) != 3:
        raise ConfigError(f"--offsets {text!r} is not allowed; {example}")
    try:
        start, stop = float(parts[0]), float(parts[1])
    except ValueError:
        raise ConfigError(f"--offsets {text!r}: START and STOP must be numbers [m]; {example}") from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise ConfigError(f"--offsets {text!r}: START and STOP must be finite numbers [m]")
    if not parts[2].strip().isdigit() or not 1 <= int(parts[2]) <= 1000:
        raise ConfigError(f"--offsets {text!r}: NUM = {parts[2]!r} must be a whole number of offsets in [1, 1000]")
    if not (abs(start) <= 0.30 and abs(stop) <= 0.30):
        raise ConfigError(f"--offsets {text!r}: START and STOP must lie in [-0.30, 0.30] m")
    return np.round(np.linspace(start, stop, int(parts[2])), 6)


def _hip_grid(text: str):
    """START:STOP:NUM → NUM hip-torque bounds [N·m] in [0, 500]."""
    import numpy as np

    example = "expected START:STOP:NUM in N·m, e.g. 0:100:3"
    parts = text.split(":")
    try:
        start, stop = float(parts[0]), float(parts[1])
        count = int(parts[2]) if len(parts) == 3 and parts[2].strip().isdigit() else 0
    except (ValueError, IndexError):
        start = stop = count = None
    if count is None or not (math.isfinite(start) and math.isfinite(stop)) or not 1 <= count <= 50:
        raise ConfigError(f"--hip-torques {text!r} is not allowed; {example} (NUM in [1, 50])")
    if not (0.0 <= start <= 500.0 and 0.0 <= stop <= 500.0):
        raise ConfigError(f"--hip-torques {text!r}: START and STOP must lie in [0, 500] N·m")
    if start > stop:
        raise ConfigError(f"--hip-torques {text!r}: START must not exceed STOP (the bounds run upward)")
    return np.round(np.linspace(start, stop, count), 6)


@app.command()
def fitting(
    preset_name: Optional[str] = PRESET, params_file: Optional[Path] = PARAMS,
    stature: Optional[float] = STATURE, mass: Optional[float] = MASS, bmi: Optional[float] = BMI,
    population: bool = typer.Option(False, "--population", help="statures 1.60–1.90 m × BMI 20, 25, 30"),
    users_file: Optional[Path] = typer.Option(
        None, "--users", help="CSV file of users: columns stature [m], and mass [kg] or bmi [kg/m²], optional "
        "name; one table row per user"),
    torque_max: float = typer.Option(60.0, "--torque-max", help="motor torque limit at the wheels [N·m]"),
    margin: float = typer.Option(0.05, "--margin", help="required static rearward margin [m]"),
    min_rear_stability: Optional[float] = typer.Option(
        None, "--min-rear-stability", help="the rearward tipping angle required [°] (platform facing up-slope, "
        "brakes on; see `wheeliekit stability`); default: the steepest slope asked for (--ramp, else a 1:12 "
        "ramp, 4.76°) plus --tipping-margin"),
    tipping_margin: Optional[float] = typer.Option(
        None, "--tipping-margin", help="reserve [°] of the default required rearward tipping angle above the "
        "steepest slope (default 1°; not with --min-rear-stability)"),
    ramp: Optional[float] = typer.Option(
        None, "--ramp", help="also require the wheelie to hold a ramp of this slope [°] up and down (the "
        "paper's gains within --torque-max, 0.5 m/s; see `simulate wheelie --scenario ramp`)"),
    curb: Optional[float] = typer.Option(
        None, "--curb", help="also require the whole chair to mount a curb this high [m] from "
        "--approach-distance: the casters carried over, then the rear wheels up it, within --torque-max "
        "(see `liftoff --curb-height`)"),
    approach_distance: float = typer.Option(
        0.3, "--approach-distance", help="the casters' start before the curb face for the curb limits [m]"),
    ramps: Optional[bool] = typer.Option(None, "--ramps/--no-ramps", help="search the steepest ramp held up and "
                                         "down per offset (one batch run of every offset × slope a user; on "
                                         "with --ramp); without it the max_ramp columns are empty"),
    curbs: Optional[bool] = typer.Option(None, "--curbs/--no-curbs", help="search the highest curb per offset, "
                                         "casters over and whole chair (about 0.6 s an offset on a core; on with --curb); "
                                         "without it casters_over_m and max_curb_m are empty"),
    dynamic: Optional[bool] = typer.Option(
        None, "--dynamic/--no-dynamic", help="run the dynamic-stability battery per offset (a start up the slope, "
        "a stop down it and a braked roll-back at --torque-max, coasting off a 5 and a 10 cm step down and into a "
        "2 cm block; slopes 0–10°, without assist and with the paper's gains; about 20 s an offset on a core; on "
        "with --min-dynamic-score; see `wheeliekit dynamic-stability`); without it "
        "dynamic_rear_score and dynamic_forward_score are empty"),
    min_dynamic_score: Optional[int] = typer.Option(
        None, "--min-dynamic-score", help="also require both dynamic scores to reach this (0–3: 3 no lift, 2 a "
        "transient lift or unloaded rear wheels, 1 a wheelie that persists, 0 a tip)"),
    push_torque: float = typer.Option(
        0.0, "--push-torque", help="the user's push on the hand rims while the rear wheels climb a curb, beside "
        "the motor [N·m]"),
    offsets: str = typer.Option("-0.05:0.15:21", "--offsets", help="START:STOP:NUM [m]"),
    trunk: bool = typer.Option(False, "--trunk", help="also the motor's peak torque and effort with and "
                               "without the user's trunk motion (slow: two-phase OCPs per offset × hip bound)"),
    hip_torques: str = typer.Option("0:100:3", "--hip-torques",
                                    help="START:STOP:NUM hip-torque bounds [N·m] for --trunk"),
    trunk_range: Optional[str] = typer.Option(
        None, "--trunk-range", help="MIN:MAX trunk angle [rad] for --trunk; MIN is the backrest (assumed 0:0.52)"),
    objective: str = typer.Option("effort", "--objective", help="effort | peak: what --trunk minimises"),
    fitting_hip_rate_max: Optional[float] = typer.Option(
        None, "--hip-rate-max", help="bound on the hip torque's rate [N·m/s] for --trunk (assumed 250)"),
    fitting_free_hip_rate: bool = typer.Option(False, "--free-hip-rate", help="no hip-rate bound for --trunk"),
    workers: Optional[int] = typer.Option(None, "--workers", help="processes for --trunk's offsets, "
                                          "and for the users' curb searches (default: the machine's cores, at "
                                          "most 4; without curbs one)"),
    uncertainty: Optional[Path] = typer.Option(
        None, "--uncertainty", help="TOML file with [uncertainty] \"name\" = sigma: each verdict also as a "
        "probability (p_torque_ok, p_margin_ok, p_stability_ok; first order); a --params file's own "
        "[uncertainty] table is used without it"),
    out: Path = typer.Option(Path("wheeliekit-out/fitting"), "--out", help="output folder"),
    as_json: bool = JSON,
):
    """Design table: the shoulder–axle offsets that keep an assisted wheelie within the motor, what ends
    each side of the range and a recommended offset; --users a clinic's own list of users; --trunk adds the
    motor size with and without the user's trunk motion."""
    from rich.progress import TextColumn

    from wheeliekit.errors import UnknownNameError
    from wheeliekit.reports.fitting_pages import write_fitting
    from wheeliekit.robustness.fitting import TIPPING_MARGIN_DEG, fitting_table

    grid = _offset_grid(offsets)
    if objective not in ("effort", "peak"):
        raise UnknownNameError("objective", objective, ["effort", "peak"])
    if not trunk and (fitting_hip_rate_max is not None or fitting_free_hip_rate):
        raise ConfigError("--hip-rate-max and --free-hip-rate need --trunk")
    if not trunk and trunk_range is not None:
        raise ConfigError("--trunk-range needs --trunk")
    if workers is not None and not 1 <= workers <= 64:
        raise ConfigError(f"--workers = {workers} is not allowed; expected a whole number in [1, 64]")
    hips = _hip_grid(hip_torques) if trunk else None
    limits = _trunk_limits(None, trunk_range, fitting_hip_rate_max, fitting_free_hip_rate) if trunk else None
    if torque_max <= 0:
        raise ConfigError(f"--torque-max = {torque_max} is not allowed; expected a number > 0 N·m")
    if not -0.5 <= margin <= 0.5:
        raise ConfigError(f"--margin = {margin} is not allowed; expected a number in [-0.5, 0.5] m")
    if min_rear_stability is not None and not -90.0 < min_rear_stability < 90.0:
        raise ConfigError(f"--min-rear-stability = {min_rear_stability} is not allowed; expected an angle "
                          "in (-90, 90) °")
    if tipping_margin is not None and not 0.0 <= tipping_margin <= 30.0:
        raise ConfigError(f"--tipping-margin = {tipping_margin} is not allowed; expected an angle in [0, 30] °")
    if min_rear_stability is not None and tipping_margin is not None:
        raise ConfigError("--tipping-margin sets the default required tipping angle: not with --min-rear-stability")
    if ramp is not None and not 0.0 <= ramp < 34.0:
        raise ConfigError(f"--ramp = {ramp} is not allowed; expected a slope in [0, 34) °")
    if curb is not None and not 0.0 <= curb <= 0.25:
        raise ConfigError(f"--curb = {curb} is not allowed; expected a height in [0, 0.25] m")
    if not 0.0 < approach_distance <= 20.0:
        raise ConfigError(f"--approach-distance = {approach_distance} is not allowed; expected a distance in "
                          "(0, 20] m")
    if ramp is not None and ramps is False:
        raise ConfigError("--ramp needs the ramp search (drop --no-ramps)")
    if curb is not None and curbs is False:
        raise ConfigError("--curb needs the curb search (drop --no-curbs)")
    if min_dynamic_score is not None and not 0 <= min_dynamic_score <= 3:
        raise ConfigError(f"--min-dynamic-score = {min_dynamic_score} is not allowed; expected a score in 0–3")
    if min_dynamic_score is not None and dynamic is False:
        raise ConfigError("--min-dynamic-score needs the dynamic battery (drop --no-dynamic)")
    if not (math.isfinite(push_torque) and 0.0 <= push_torque <= 500.0):
        raise ConfigError(f"--push-torque = {push_torque} is not allowed; expected a torque in [0, 500] N·m")
    curbs = bool(curbs) or curb is not None
    base = _params(preset_name, params_file, None, None, None, None)
    if users_file is not None and (population or any(v is not None for v in (stature, mass, bmi))):
        raise ConfigError("--users gives the users: not with --population, --stature, --mass or --bmi")
    if users_file is not None:
        from wheeliekit.robustness.fitting import read_users

        users = read_users(users_file)
    elif population:
        users = [(h, b * h * h) for b in (20.0, 25.0, 30.0) for h in (1.60, 1.70, 1.80, 1.90)]
    else:
        user = _params(preset_name, params_file, mass, stature, bmi, None).user
        users = [(user.stature, user.body_mass)]
    for h, m, *name in users:  # validated before anything is written
        try:
            base.replace(**{"user.stature": h, "user.mass": m})
        except WheeliekitError as exc:
            if users_file is None:
                raise
            raise ConfigError(f"--users {users_file}: {name[0] + ': ' if name and name[0] else ''}{exc}") from None
    unc = _uncertainty(uncertainty, params_file, base)
    out = _out_dir(out)
    with _counted_progress("fitting", "fitting", len(users) * len(grid), TextColumn("{task.fields[users]}"),
                           users=f"user 0/{len(users)}") as bar:
        table = fitting_table(base, users, torque_max, margin, grid,
                              progress=lambda i, n: bar.update(users=f"user {i}/{n}"),
                              offset_progress=lambda k, n: bar.update(completed=k),
                              min_rear_stability=min_rear_stability, min_ramp=ramp, ramps=bool(ramps), curbs=curbs,
                              min_curb=curb, approach_distance=approach_distance, push_torque=push_torque,
                              dynamic=bool(dynamic), min_dynamic_score=min_dynamic_score,
                              tipping_margin=TIPPING_MARGIN_DEG if tipping_margin is None else tipping_margin,
                              workers=workers or (min(4, os.cpu_count() or 1) if curbs else 1))
    if unc is not None:
        from dataclasses import replace

        from wheeliekit.uncertainty.outcomes import fitting_probabilities

        table = replace(table, frame=fitting_probabilities(table, base, unc))
    files = write_fitting(table, out)
    design = None
    if trunk:
        from wheeliekit.reports.trunk_pages import write_trunk_fitting
        from wheeliekit.robustness.trunk_fitting import trunk_design_table

        with _counted_progress("fitting", "with and without the trunk", len(users) * len(grid)) as bar:
            design = trunk_design_table(base, [(h, m) for h, m, *_ in users], hips, grid, objective, torque_max, limits,
                                        {"nodes": 50, "nodes_phase1": 20},
                                        progress=lambda i, n: bar.update(completed=i),
                                        workers=workers or min(4, os.cpu_count() or 1))
        files.update(write_trunk_fitting(design, out))
    if as_json:
        _print_json({**table.to_dict(), **({"trunk": design.to_dict()} if design else {}), "outputs": files})
        return
    _print_frame(table.ranges.round({"bmi": 1}))
    if design is not None:
        _print_frame(design.motor_sizes().round(2))
    out_console.print(_kv_table("Written", files))
