"""The wheeliekit command line: each command parses, calls one library function, prints/writes."""

from __future__ import annotations

import contextlib
import functools
import math
import os
import re
import shlex
import signal
import sqlite3
import sys
import threading
import tempfile
import unicodedata
from pathlib import Path
from typing import Optional

import click
import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from wheeliekit.errors import ConfigError, WheeliekitError

# rich_markup_mode=None: help text is plain, so units such as "[kg]" are not eaten as markup.
TYPER = {"no_args_is_help": True, "rich_markup_mode": None}
app = typer.Typer(add_completion=False, pretty_exceptions_enable=False, **TYPER,
                  help="Trajectory optimisation and robustness of wheelchairs on two wheels.")
out_console = Console()
err_console = Console(stderr=True)

def _version(value: bool) -> None:
    if value:
        from importlib.metadata import version

        sys.stdout.write(f"wheeliekit {version('wheeliekit')}\n")
        raise typer.Exit()


@app.callback()
def _root(version: bool = typer.Option(False, "--version", is_eager=True, callback=_version,
                                       help="print the version and exit")) -> None:
    """Trajectory optimisation and robustness of wheelchairs on two wheels."""


PRESET = typer.Option(None, "--preset", help="named parameter set (see `wheeliekit params`)")
PARAMS = typer.Option(None, "--params", help="TOML file with [user], [chair], [reading]")
MASS = typer.Option(None, "--mass", help="user mass [kg]")
STATURE = typer.Option(None, "--stature", help="user stature [m]")
BMI = typer.Option(None, "--bmi", help="body-mass index [kg/m²]; sets mass = BMI·stature²")
OFFSET = typer.Option(None, "--offset", help="shoulder–rear axle offset [m], shoulder forward > 0")
JSON = typer.Option(False, "--json", help="print exactly one JSON object on stdout")
UNCERTAINTY = typer.Option(None, "--uncertainty", help="TOML file with [uncertainty] \"name\" = sigma (in the "
                           "parameter's unit, or \"N%\"): each outcome's first-order standard deviation; added "
                           "to a --params file's own [uncertainty] table (a name in both: this file's)")


MAX_IDENTIFY_SAMPLES = 120_000  # a log's samples identify fits at once: 60,000 (1 kHz) take 33 s and 0.75 GB


def _params(preset_name, params_file, mass, stature, bmi, offset):
    from wheeliekit.params import DEFAULT_PRESET, load_params, preset

    if preset_name and params_file:
        raise ConfigError("give --preset or --params, not both")
    base = load_params(params_file) if params_file else preset(preset_name or DEFAULT_PRESET)
    if params_file:  # its [uncertainty]/[correlation] are checked by every command, used or not
        _uncertainty(None, params_file, base)
    changes = {}
    if stature is not None:
        changes["user.stature"] = stature
    if offset is not None:
        changes["user.offset"] = offset
    if bmi is not None:  # a BMI replaces the preset's mass unless --mass is given too
        changes.update({"user.bmi": bmi, "user.mass": None})
    if mass is not None:
        changes["user.mass"] = mass
    return base.replace(**changes) if changes else base


def _uncertainty(uncertainty_file: Path | None, params_file: Path | None, params):
    """The --params file's own [uncertainty] table with --uncertainty's over it (each name it gives
    replaces the file's, with its correlations; ``uncertainty.spec.merged``), either alone, or None."""
    from wheeliekit.uncertainty import load_uncertainty, uncertainty_from_tables
    from wheeliekit.uncertainty.spec import merged

    own = None
    if params_file is not None:
        from wheeliekit.params.toml_io import read_toml

        own = uncertainty_from_tables(params, read_toml(params_file), str(params_file))
    added = load_uncertainty(uncertainty_file, params) if uncertainty_file is not None else None
    return merged(own, added)


def _plus_minus(value: float, sd: float) -> str:
    """``value ± sd`` as the pages show it (reports.uncertainty_section.plus_minus)."""
    from wheeliekit.reports.uncertainty_section import plus_minus

    return plus_minus(value, sd)


def _out_dir(out: Path) -> Path:
    """Refuse, before any work, an --out that is a file, lies under a file or cannot be written."""
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a folder")
    existing = next(p for p in [out, *out.absolute().parents] if p.exists())
    if not existing.is_dir():
        raise ConfigError(f"--out {out}: {existing} is a file, not a folder")
    try:  # os.access says yes to root on a read-only filesystem: make and remove an empty folder
        if not os.access(existing, os.W_OK | os.X_OK):
            raise PermissionError
        os.rmdir(tempfile.mkdtemp(prefix=".wheeliekit-probe-", dir=existing))
    except OSError:
        raise ConfigError(f"--out {out}: cannot write in {existing} (permission denied or read-only)") from None
    return out


def _outputs(out: Path | None, as_json: bool, default: str) -> Path | None:
    """The checked output folder of a command that writes files: ``--out`` when given, else
    wheeliekit-out/DEFAULT; with ``--json`` and no ``--out``, None: the JSON alone, nothing written."""
    if out is None:
        if as_json:
            return None
        out = Path("wheeliekit-out") / default
    return _out_dir(out)


def _plain(text: object) -> str:
    """User-supplied text made inert for a terminal: control characters (escape codes, newlines)
    shown as escapes, never sent as they are."""
    return "".join(c if unicodedata.category(c) != "Cc" else repr(c)[1:-1] for c in str(text))


def _safe(text: object) -> str:
    """User-supplied text for a Rich console: inert control characters and escaped markup."""
    return escape(_plain(text))


def _print_json(obj) -> None:
    from wheeliekit.reports.json_text import dumps

    sys.stdout.write(dumps(obj) + "\n")


def _print_frame(frame) -> None:
    sys.stdout.write("\n".join(_plain(line) for line in frame.to_string(index=False).splitlines()) + "\n")


def _kv_table(title: str, rows: dict) -> Table:
    table = Table(title=_safe(title), show_header=False)
    for key, value in rows.items():
        text = f"{value:.6g}" if isinstance(value, float) else str(value)
        table.add_row(_safe(key), _safe(text))
    return table


def _trunk_range(text: str | None) -> dict:
    """MIN:MAX → {psi_min, psi_max} [rad]: the backrest (MIN ≤ 0) and the forward limit (MAX ≥ 0)."""
    if text is None:
        return {}
    example = ("expected MIN:MAX in rad, MIN in [-1.2, 0] (the backrest), MAX in [0, 1.5], e.g. 0:0.52, "
               "or A:A with A in [-1.2, 1.5] (the trunk held at A)")
    parts = text.split(":")
    try:
        low, high = (float(v) for v in parts) if len(parts) == 2 else (None, None)
    except ValueError:
        low = high = None
    if low is None or not (math.isfinite(low) and math.isfinite(high)):
        raise ConfigError(f"--trunk-range {text!r} is not allowed; {example}")
    held = low == high and -1.2 <= low <= 1.5
    if not (held or (-1.2 <= low <= 0.0 and 0.0 <= high <= 1.5)):
        raise ConfigError(f"--trunk-range {text!r}: {example}")
    return {"psi_min": low, "psi_max": high}


def _trunk_limits(hip_torque_max: float | None, trunk_range: str | None, hip_rate_max: float | None = None,
                  free_hip_rate: bool = False):
    """The user's trunk limits from the options (TrunkParams' assumed defaults where not given);
    free_hip_rate lifts the bound on the hip torque's rate."""
    from wheeliekit.params.trunk import TrunkParams
    from wheeliekit.params.validation import validated

    if hip_torque_max is not None and not 0.0 <= hip_torque_max <= 500.0:
        raise ConfigError(f"--hip-torque-max = {hip_torque_max} is not allowed; expected a number in [0, 500] N·m")
    if hip_rate_max is not None and free_hip_rate:
        raise ConfigError("--hip-rate-max and --free-hip-rate exclude each other")
    if hip_rate_max is not None and not 0.0 < hip_rate_max <= 1e5:
        raise ConfigError(f"--hip-rate-max = {hip_rate_max} is not allowed; expected a number in (0, 1e5] N·m/s")
    given = {"hip_torque_max": hip_torque_max} if hip_torque_max is not None else {}
    if hip_rate_max is not None or free_hip_rate:
        given["hip_rate_max"] = hip_rate_max
    return validated(TrunkParams, {**given, **_trunk_range(trunk_range)})


def _trunk_liftoff(params, model, objective, limits, common, out, as_json):
    """--model trunk, or rigid with --objective peak: the two-phase problem (locked for rigid)."""
    from wheeliekit.models.trunk import compose_trunk
    from wheeliekit.ocp.trunk_liftoff import TrunkLiftoffOptions, TrunkLiftoffProblem, check_limits
    from wheeliekit.params.validation import validated
    from wheeliekit.reports.trunk_pages import write_trunk_liftoff

    options = {**common, "objective": objective}
    locked_options = validated(TrunkLiftoffOptions, {**options, "locked": True,
                                                     "psi_start": limits.psi_min if limits.locked else 0.0})
    free_options = validated(TrunkLiftoffOptions, options)
    check_limits(free_options, limits)
    body = compose_trunk(params, limits)
    out = _outputs(out, as_json, "liftoff")
    with err_console.status(f"solving lift-off with the trunk locked ({common['method']}, N = {common['nodes']})",
                            spinner="dots"):
        locked = TrunkLiftoffProblem(locked_options).solve(body, limits)
    result = locked
    if model == "trunk" and not limits.locked:  # a range A:A is the locked solve at A
        with err_console.status("solving lift-off with the trunk moving", spinner="dots"):
            result = TrunkLiftoffProblem(free_options).solve(body, limits, warm_start=locked if locked.success else None)
    files = {} if out is None else write_trunk_liftoff(result, out, body.points, locked if model == "trunk" else None,
                                                       params)
    written = {f"written: {k}": v for k, v in files.items()}
    if as_json:
        compared = {k: locked.to_dict()[k] for k in ("J", "peak_torque", "peak_hip_torque", "success")}
        held = {"trunk_held_at": limits.psi_min} if limits.locked else {}
        _print_json({**result.to_dict(), "model": result.model if limits.locked else model, **held,
                     "locked": compared, "preset": params.name,
                     "outputs": files})
    elif result.success:
        out_console.print(_kv_table(f"Lift-off ({model} model, {objective}), {params.name}", {
            "status": result.message, "J [N²·s]": result.J, "peak torque [N·m]": result.peak_torque,
            "peak hip torque [N·m]": result.peak_hip_torque,
            "J_hip, user's ∫τ_h² [N²·s]": result.J_hip, "hip work [J]": result.hip_work,
            "peak hip torque rate [N·m/s]": result.peak_hip_rate,
            "hip rate bound [N·m/s]": limits.hip_rate_max if limits.hip_rate_max is not None else "none",
            "trunk starts before lift-off [s]": result.trunk_start_s,
            "psi range used [rad]": "{:.3f} … {:.3f}".format(*result.psi_range_used),
            "peak traction |F_t|/N": (f"{result.peak_traction_ratio:.3g}"
                                      + (f" (μ = {common['friction']:g})" if common.get("friction") else
                                         " (no friction bound)")),
            "J, trunk locked [N²·s]": locked.J if locked.success else "no solution",
            "peak torque, trunk locked [N·m]": locked.peak_torque if locked.success else "no solution",
            "t_final [s]": result.t_final, "solve time [s]": result.solve_time_s, **written}))
    else:
        out_console.print(_kv_table(f"Lift-off ({model} model), {params.name}: no solution", {
            "status": result.message, "J, peak torque": "no solution", "iterations": result.iterations,
            **written}))
    if not result.success:
        raise typer.Exit(1)


def _given_user(mass, stature, bmi, offset) -> list[str]:
    """The dotted names of the user options given on the command line (--mass, --stature, --bmi, --offset)."""
    return [name for name, value in (("user.mass", mass), ("user.stature", stature), ("user.bmi", bmi),
                                     ("user.offset", offset)) if value is not None]


def _liftoff_title(params, params_file: Path | None, given: list[str]) -> str:
    """The lift-off table's title: who was solved for (the params file's name, or "your user" when
    --mass/--stature/--bmi/--offset were given, else the preset) with mass, stature and offset."""
    u = params.user
    body = f"{u.body_mass:.4g} kg, {u.stature:.3g} m, shoulder–axle offset {u.offset:+.3g} m"
    if params_file is not None:
        return f"Lift-off, {params_file.name}: {body}"
    if given:
        return f"Lift-off, your user: {body} (chair: {params.name})"
    return f"Lift-off, {params.name}: {body}"


def _limit_rows(limits: dict, spread: dict, solved: bool = True) -> dict:
    """Console rows of liftoff_limits: τ_nf beside the torque bound and its headroom (± τ_nf's sd when
    ``spread`` has it), and, for a solved lift-off (``solved``), the time on each active bound."""
    tau = limits["tau_liftoff"]
    rows = ({"lift-off torque τ_nf [N·m] (±1 sd)": _plus_minus(spread["tau_liftoff"]["value"],
                                                               spread["tau_liftoff"]["sd"])}
            if "tau_liftoff" in spread else {"lift-off torque τ_nf [N·m]": tau})
    if limits["torque_max"] is None:
        rows["torque bound [N·m]"] = "none (--torque-max not given)"
    else:
        rows["torque bound [N·m]"] = limits["torque_max"]
        headroom = limits["torque_headroom"]
        text = f"{headroom:.3g}" if "tau_liftoff" not in spread else _plus_minus(headroom, spread["tau_liftoff"]["sd"])
        label = "torque headroom, bound − τ_nf [N·m]" + (" (±1 sd)" if "tau_liftoff" in spread else "")
        rows[label] = text if headroom >= 0 else f"{text} (the bound is below τ_nf: no lift-off)"
        if solved:
            rows["time at the torque bound [s]"] = limits["time_at_torque_bound_s"]
    if solved and limits["phi_ddot_max"] is not None:
        rows["time at the |φ̈| bound [s]"] = limits["time_at_phi_ddot_bound_s"]
    if solved:
        rows["t_final at --tf-max"] = (f"yes: the bound {limits['tf_max']:g} s is active" if limits["tf_at_bound"]
                                       else f"no (below {limits['tf_max']:g} s)")
    return rows


@app.command()
def liftoff(
    preset_name: Optional[str] = PRESET, params_file: Optional[Path] = PARAMS,
    mass: Optional[float] = MASS, stature: Optional[float] = STATURE, bmi: Optional[float] = BMI,
    offset: Optional[float] = OFFSET,
    slope: Optional[float] = typer.Option(None, "--slope", help="ground slope [rad], + up the direction of "
                                          "travel (1:12 is 0.0831); the lift-off ends held still on it"),
    method: str = typer.Option("hermite-simpson", help="trapezoidal | hermite-simpson | radau"),
    nodes: Optional[int] = typer.Option(None, help="mesh intervals N (100; with --curb-height: 40 per phase "
                                        "on the rear wheels)"),
    tf_max: float = typer.Option(5.0, "--tf-max", help="upper bound on the final time [s]"),
    fixed_tf: bool = typer.Option(False, "--fixed-tf", help="tf = tf-max instead of free"),
    torque_max: Optional[float] = typer.Option(None, "--torque-max", help="|τ| bound [N·m]"),
    phi_ddot_max: Optional[float] = typer.Option(None, "--phi-ddot-max", help="|φ̈| bound [rad/s²]"),
    replay: bool = typer.Option(
        False, "--replay", help="also replay the optimum in the exact hybrid simulator (1 ms samples, ~1 s) and "
        "check its bounds between the nodes (ocp.replay)"),
    friction: Optional[float] = typer.Option(
        None, "--friction", help="ground friction coefficient μ: |F_t| ≤ μ·N at the rear wheels at every sample "
        "(rigid lift-off; without it the peak traction ratio is reported, not bounded)"),
    curb_height: Optional[float] = typer.Option(
        None, "--curb-height", help="carry the casters over a curb this high [m] (with --curb-distance)"),
    curb_distance: Optional[float] = typer.Option(
        None, "--curb-distance", help="gap from the casters' leading point to the curb face at the start [m]"),
    clearance: Optional[float] = typer.Option(
        None, "--clearance", help="least height of the casters above the curb top over its face [m] (0.02)"),
    approach_speed: Optional[float] = typer.Option(
        None, "--approach-speed", help="speed at the start of the run-up to the curb [m/s] (0: at rest)"),
    push_torque: Optional[float] = typer.Option(
        None, "--push-torque", help="the user's push on the hand rims while the rear wheels climb the curb, "
        "beside the motor [N·m] (0: the motor alone)"),
    model: str = typer.Option("rigid", "--model", help="rigid (one upper body, today's) | trunk (the HAT "
                              "moves at the hip, co-optimised with the motor)"),
    hip_torque_max: Optional[float] = typer.Option(
        None, "--hip-torque-max", help="the user's hip torque bound [N·m] (--model trunk; assumed 50)"),
    trunk_range: Optional[str] = typer.Option(
        None, "--trunk-range", help="MIN:MAX trunk angle [rad] relative to the frame; MIN is the backrest "
        "(--model trunk; assumed 0:0.52); A:A holds the trunk at A (the locked solve)"),
    hip_rate_max: Optional[float] = typer.Option(
        None, "--hip-rate-max", help="bound on the hip torque's rate |dτ_h/dt| [N·m/s] (--model trunk; assumed "
        "250)"),
    free_hip_rate: bool = typer.Option(False, "--free-hip-rate", help="no bound on the hip torque's rate: the "
                                       "idealised user whose torque may step (--model trunk)"),
    hip_weight: Optional[float] = typer.Option(
        None, "--hip-weight", help="weight of the user's ∫τ_h² beside the motor's ∫τ² [-] (--model trunk; 0.01)"),
    objective: str = typer.Option("effort", "--objective", help="effort (∫τ²) | peak (largest |τ|)"),
    users: Optional[list[str]] = typer.Option(
        None, "--users", help="NAME=LOW:HIGH, repeatable: one open-loop pattern for a box of users (T = --tf-max "
        "fixed; every user's ∫τ² is the same, so mean = worst)"),
    scenarios: int = typer.Option(8, "--scenarios", help="--users: S users (a grid when S = n^d)"),
    uncertainty: Optional[Path] = UNCERTAINTY,
    out: Optional[Path] = typer.Option(None, "--out", help="output folder (wheeliekit-out/liftoff; with --json, files only when --out is given)"),
    as_json: bool = JSON,
):
    """Minimum-effort lift-off (seed 000 paper §3.1): trajectory CSV and HTML page; --model trunk
    lets the user's trunk help the motor; --users one pattern for a box of users; --curb-height with
    --curb-distance carries the casters over a curb."""
    from wheeliekit.errors import UnknownNameError
    from wheeliekit.ocp.liftoff import LiftoffOptions, LiftoffProblem
    from wheeliekit.params.validation import validated

    if model not in ("rigid", "trunk"):
        raise UnknownNameError("model", model, ["rigid", "trunk"])
    curb = {"curb_height": curb_height, "curb_distance": curb_distance, "clearance": clearance,
            "approach_speed": approach_speed, "push_torque": push_torque}
    rigid_only = [name for name, given in (("--curb-height", curb_height is not None), ("--model trunk", model != "rigid"),
                                           ("--objective peak", objective == "peak"), ("--users", bool(users)))
                  if given]
    replay_refused = [name for name in rigid_only if name not in ("--curb-height", "--objective peak")
                      or (name == "--objective peak" and curb_height is None)]
    if replay and replay_refused:
        raise ConfigError(f"--replay goes with the rigid lift-off or a curb, not {', '.join(replay_refused)}")
    traction_refused = [name for name in rigid_only if name not in ("--curb-height", "--model trunk",
                                                                    "--objective peak")]
    if friction is not None and traction_refused:
        raise ConfigError(f"--friction goes with one lift-off or a curb, not {', '.join(traction_refused)} "
                          "(one pattern for a box of users does not bound traction yet)")
    if uncertainty is not None and rigid_only:
        raise ConfigError(f"--uncertainty goes with the rigid minimum-effort lift-off, not {', '.join(rigid_only)}")
    if any(v is not None for v in curb.values()):
        if slope is not None:
            raise ConfigError("--slope does not go with a curb: the curb ascent is on level ground")
        if objective not in ("effort", "peak"):
            raise UnknownNameError("objective", objective, ["effort", "peak"])
        return _curb(preset_name, params_file, mass, stature, bmi, offset, curb, method, nodes, tf_max, fixed_tf,
                     torque_max, phi_ddot_max, model, objective, users, hip_torque_max, trunk_range, hip_rate_max,
                     free_hip_rate, hip_weight, friction, replay, out, as_json)
    nodes = 100 if nodes is None else nodes
    if objective not in ("effort", "peak"):
        raise UnknownNameError("objective", objective, ["effort", "peak"])
    trunk_given = [name for name, value in (("--hip-torque-max", hip_torque_max), ("--trunk-range", trunk_range),
                                            ("--hip-rate-max", hip_rate_max), ("--hip-weight", hip_weight),
                                            ("--free-hip-rate", free_hip_rate or None))
                   if value is not None]
    if model == "rigid" and trunk_given:
        raise ConfigError(f"{', '.join(trunk_given)} need{'s' if len(trunk_given) == 1 else ''} --model trunk")
    if hip_weight is not None and not 0.0 <= hip_weight <= 100.0:
        raise ConfigError(f"--hip-weight = {hip_weight} is not allowed; expected a number in [0, 100]")
    params = _params(preset_name, params_file, mass, stature, bmi, offset)
    if slope is not None:
        params = params.replace(slope=slope)
    common = {"method": method, "nodes": nodes, "tf_max": tf_max, "free_tf": not fixed_tf,
              "tf_min": min(0.5, tf_max), "torque_max": torque_max, "phi_ddot_max": phi_ddot_max}
    if users:
        return _liftoff_robust(params, users, scenarios, model, objective, validated(LiftoffOptions, common),
                               out, as_json)
    if model == "trunk" or objective == "peak":
        weight = {"hip_weight": hip_weight} if hip_weight is not None else {}
        weight |= {"friction": friction} if friction is not None else {}
        return _trunk_liftoff(params, model, objective, _trunk_limits(hip_torque_max, trunk_range, hip_rate_max, free_hip_rate),
                              {**common, **weight}, out, as_json)
    options = validated(LiftoffOptions, {**common, **({"friction": friction} if friction is not None else {})})
    unc = _uncertainty(uncertainty, params_file, params)
    out = _outputs(out, as_json, "liftoff")
    problem = LiftoffProblem(options)
    with err_console.status(f"solving lift-off ({method}, N = {nodes})", spinner="dots"):
        result = problem.solve(params)
    spread = {}
    if unc is not None and result.success:
        from wheeliekit.uncertainty.outcomes import liftoff_torque_uncertainty, liftoff_uncertainty

        with err_console.status("propagating the parameters' uncertainty", spinner="dots"):
            spread = {**liftoff_uncertainty(problem, params, result, unc),
                      **liftoff_torque_uncertainty(params, unc)}
    from wheeliekit.ocp.liftoff import liftoff_limits

    limits = liftoff_limits(result, params)
    checked = None
    if replay and result.success:
        from wheeliekit.ocp.replay import replay_liftoff

        with err_console.status("replaying the optimum in the exact simulator", spinner="dots"):
            checked = replay_liftoff(result, params)
    given = _given_user(mass, stature, bmi, offset)
    origin = f"params file {params_file.name}" if params_file is not None else "preset"
    files = {}
    if out is not None:
        from wheeliekit.models.trunk import compose_trunk
        from wheeliekit.reports.writers import write_liftoff

        files = write_liftoff(result, out, drawing=compose_trunk(params).points, params=params, given=given,
                              origin=origin, uncertainty={**spread, **unc.to_dict()} if spread else None)
    written = {f"written: {k}": v for k, v in files.items()}
    title = _liftoff_title(params, params_file, given)
    if as_json:
        extra = {"uncertainty": {**spread, **unc.to_dict()}} if spread else {}
        _print_json({**result.to_dict(), "preset": params.name, "solved_for": title.removeprefix("Lift-off, "),
                     **limits, **extra, **({"replay": checked.to_dict()} if checked else {}), "outputs": files})
    elif result.success:
        shown = {"J [N²·s]": result.J, "peak torque [N·m]": result.peak_torque, "t_final [s]": result.t_final}
        if spread:
            shown = {label + " (±1 sd)": _plus_minus(spread[k]["value"], spread[k]["sd"])
                     for label, k in zip(shown, ("J", "peak_torque", "t_final"))}
        if limits["time_at_torque_bound_s"]:
            label = next(k for k in shown if k.startswith("peak torque"))
            shown[label] = f"{shown[label]:.6g} (at the bound)" if spread == {} else f"{shown[label]} (at the bound)"
        if limits["tf_at_bound"]:
            label = next(k for k in shown if k.startswith("t_final"))
            shown[label] = f"{shown[label]:.6g} (at --tf-max)" if spread == {} else f"{shown[label]} (at --tf-max)"
        out_console.print(_kv_table(title, {
            "status": result.message, **shown, **_limit_rows(limits, spread), "rise time [s]": result.rise_time,
            "wheel angle at tf [rad]": result.wheel_angle_final,
            "travel R·θ(tf) [m]": limits["travel_m"],
            "peak traction |F_t|/N": (f"{result.peak_traction_ratio:.3g}" + (f" (μ = {friction:g})" if friction
                                                                             else " (no friction bound)")),
            "phi0 [rad]": result.phi0,
            **({"exact replay (1 ms samples)": (
                f"holds: largest φ error {checked.worst['tracking']:.2g} rad, every bound met" if checked.ok
                else "DOES NOT HOLD: " + ", ".join(checked.failed) + " (see the JSON's replay)")} if checked else {}),
            **({"uncertain parameters": ", ".join(f"{n} ± {s:.3g}" for n, s in zip(unc.names, unc.sigma))}
               if spread else {}),
            "solve time [s]": result.solve_time_s, **written}))
    else:  # the last iterate is not a result: no J, rise time or peak torque
        out_console.print(_kv_table(f"{title}: no solution", {
            "status": result.message, "J, peak torque, rise time": "no solution",
            **_limit_rows(limits, {}, solved=False),
            "iterations": result.iterations, "phi0 [rad]": result.phi0,
            "solve time [s]": result.solve_time_s, **written}))
    if not result.success:  # the solver failed, the input was fine: exit code 1, not 2
        raise typer.Exit(1)


def _curb(preset_name, params_file, mass, stature, bmi, offset, curb, method, nodes, tf_max, fixed_tf, torque_max,
          phi_ddot_max, model, objective, users, hip_torque_max, trunk_range, hip_rate_max, free_hip_rate,
          hip_weight, friction, replay, out, as_json):
    """liftoff --curb-height H --curb-distance D: the casters carried over a curb (ocp/curb.py), then the
    rear wheels up it (ocp.curb.rear_climb_after)."""
    from wheeliekit.models import compose
    from wheeliekit.models.curb_climb import rear_climb_torque_of
    from wheeliekit.ocp.curb import CurbOptions, CurbProblem, smallest_motor_for_curb
    from wheeliekit.params.validation import validated
    from wheeliekit.reports.writers import write_curb

    if (curb["curb_height"] is None) != (curb["curb_distance"] is None):
        raise ConfigError("--curb-height and --curb-distance go together: give both")
    if curb["curb_height"] is None:
        given = [f"--{k.replace('_', '-')}" for k in ("clearance", "approach_speed", "push_torque")
                 if curb[k] is not None]
        raise ConfigError(f"{', '.join(given)} need{'s' if len(given) == 1 else ''} --curb-height and --curb-distance")
    refused = [name for name, value in (("--model trunk", model != "rigid" or None), ("--users", users or None),
                                         ("--fixed-tf", fixed_tf or None), ("--hip-torque-max", hip_torque_max),
                                         ("--trunk-range", trunk_range), ("--hip-rate-max", hip_rate_max),
                                         ("--free-hip-rate", free_hip_rate or None), ("--hip-weight", hip_weight))
               if value is not None]
    if refused:
        raise ConfigError(f"--curb-height does not go with {', '.join(refused)}")
    push = curb.pop("push_torque") or 0.0
    if not (math.isfinite(push) and 0.0 <= push <= 500.0):
        raise ConfigError(f"--push-torque = {push} is not allowed; expected a torque in [0, 500] N·m")
    params = _params(preset_name, params_file, mass, stature, bmi, offset)
    given = {k: v for k, v in curb.items() if v is not None}
    options = validated(CurbOptions, {"method": method, "tf_max": tf_max, "torque_max": torque_max,
                                      "phi_ddot_max": phi_ddot_max, "objective": objective, "friction": friction,
                                      **given,
                                      **({"nodes": nodes} if nodes is not None else {})})
    body = compose(params)
    climb = rear_climb_torque_of(body, options.curb_height)  # refuses a curb at or above the rear axle
    out = _outputs(out, as_json, "liftoff")
    problem = CurbProblem(options)
    with err_console.status(f"solving the curb ascent ({method}, N = {options.nodes} per phase)", spinner="dots"):
        result = problem.solve(params)
    bound = None
    if not result.success and options.torque_max is not None:
        with err_console.status("bisecting the torque bound", spinner="dots"):
            bound = smallest_motor_for_curb(params, problem=problem, low=options.torque_max)
    extra = {"rear_climb_torque": climb, "torque_max": options.torque_max}
    rear = None
    if result.success:
        from wheeliekit.ocp.curb import curb_recovery, rear_climb_after

        extra["recovery"] = curb_recovery(result, params, options.torque_max).to_dict()
        rear = rear_climb_after(result, params, options.torque_max, push)
        extra["rear_climb"] = {**rear.to_dict(), "push_torque": push}
        extra["whole_chair_mounted"] = bool(extra["recovery"]["recovered"] and rear.mounted)
        if replay:
            from wheeliekit.ocp.replay import replay_curb

            with err_console.status("replaying the ascent in the exact simulator", spinner="dots"):
                extra["replay"] = replay_curb(result, params).to_dict()
    who = _liftoff_title(params, params_file, _given_user(mass, stature, bmi, offset)).removeprefix("Lift-off, ")
    files = {}
    if out is not None:
        from wheeliekit.models.trunk import compose_trunk

        files = write_curb(result, out, who, compose_trunk(params).points, extra.get("recovery"), climb, rear)
    if bound is not None:
        extra["smallest_torque_max"] = bound.torque_max
    if as_json:
        _print_json({**result.to_dict(), **extra, "preset": params.name, "solved_for": who, "outputs": files})
    elif result.success:
        out_console.print(_kv_table(f"Curb ascent, {who}: the casters carried over, then the rear wheels' climb", {
            "status": result.message, "curb height / distance [m]": f"{options.curb_height:g} / {options.curb_distance:g}",
            "J [N²·s]": result.J, "peak torque [N·m]": result.peak_torque,
            "torque bound [N·m]": options.torque_max if options.torque_max is not None else "none",
            "time at the face [s]": result.time_at_face, "t_final [s]": result.t_final,
            "least caster clearance over the face [m]": result.clearance_min,
            "peak traction |F_t|/N at the rear wheels": result.peak_traction_ratio,
            "rear wheels' quasi-static climb torque [N·m]": climb,
            "after it, the paper's balancing law": (f"{extra['recovery']['reason']} (roll-back "
                                                    f"{extra['recovery']['rollback']:.3f} m)"),
            "rear wheels up the step": (f"{rear.reason}: {rear.speed_at_edge:.2f} m/s at the edge, "
                                        f"{rear.final_speed:.2f} m/s at the end"
                                        + (f", the user pushing {push:g} N·m" if push else "")),
            "whole chair on the curb": "yes" if extra["whole_chair_mounted"] else "no",
            **({"exact replay (1 ms samples)": (
                "holds: every bound met between the nodes" if extra["replay"]["ok"]
                else "DOES NOT HOLD: " + ", ".join(extra["replay"]["failed"]) + " (see the JSON's replay)")}
               if "replay" in extra else {}),
            "solve time [s]": result.solve_time_s, **{f"written: {k}": v for k, v in files.items()}}))
    if result.success:
        return
    grip = f" with --friction {friction:g}" if friction is not None else ""
    if bound is None:
        sys.stderr.write(f"wheeliekit: no trajectory carries the casters over this curb{grip} "
                         f"({_one_line(result.message)})\n")
    elif bound.torque_max is None:
        sys.stderr.write(f"wheeliekit: the casters cannot clear this curb at --torque-max {options.torque_max:g} "
                         f"N·m{grip}, nor at any bound up to {bound.high:g} N·m\n")
    else:
        sys.stderr.write(f"wheeliekit: the casters cannot clear this curb at --torque-max {options.torque_max:g} "
                         f"N·m{grip}; the smallest bound that can is {bound.torque_max:.1f} N·m\n")
    raise typer.Exit(1)


def _liftoff_robust(params, users, scenarios, model, objective, options, out, as_json):
    from wheeliekit.ocp.robust_liftoff import robust_liftoff
    from wheeliekit.ocp.robust_tuning import scenario_points

    if model != "rigid" or objective != "effort":
        raise ConfigError("--users needs --model rigid and --objective effort")
    box = _users_box(users, params)
    scenario_points(box, scenarios)  # validates S before any work
    out = _outputs(out, as_json, "liftoff")
    with err_console.status(f"one pattern for {scenarios} users", spinner="dots"):
        result = robust_liftoff(box, scenarios, options.nodes, options.tf_max, options.torque_max, base=params)
    files = {}
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        files = {"scenarios": str(out / "scenarios.csv"), "pattern": str(out / "pattern.csv")}
        from wheeliekit.files import replacing

        for table, path in ((result.to_frame(), files["scenarios"]), (result.pattern, files["pattern"])):
            with replacing(path) as partial:
                table.to_csv(partial, index=False)
    if as_json:
        _print_json({**result.to_dict(), "preset": params.name, "outputs": files})
    else:
        out_console.print(_kv_table(f"One lift-off pattern for {scenarios} users", {
            "status": result.message, "J (every user) [N²·s]": result.J, "peak torque [N·m]": result.peak_torque,
            "regret max / mean [%]": f"{result.regret_max:.1f} / {result.regret_mean:.1f}", **files}))
    if not result.success:
        raise typer.Exit(1)


@app.command("liftoff-torque")
def liftoff_torque_cmd(
    preset_name: Optional[str] = PRESET, params_file: Optional[Path] = PARAMS,
    mass: Optional[float] = MASS, stature: Optional[float] = STATURE, bmi: Optional[float] = BMI,
    offset: Optional[float] = OFFSET,
    slope: Optional[float] = typer.Option(None, "--slope", help="ground slope [rad], + up the direction of "
                                          "travel (1:12 is 0.0831)"),
    map_: bool = typer.Option(False, "--map", help="also the stature × offset map (Fig. 35)"),
    map_bmi: float = typer.Option(25.0, "--map-bmi", help="BMI of the map's users [kg/m²]"),
    trunk_lean: Optional[float] = typer.Option(
        None, "--trunk-lean", help="also τ_nf with the trunk held at this angle [rad] relative to the frame "
        "(< 0: leaned back)"),
    out: Path = typer.Option(Path("wheeliekit-out/liftoff-torque"), "--out",
                             help="output folder for --map"),
    uncertainty: Optional[Path] = UNCERTAINTY,
    as_json: bool = JSON,
):
    """Lift-off torque and acceleration (eqs 62, 42) of the user and chair (beside paper Table 1 for the
    paper's own user only); --map for Fig. 35 (with a trunk-lean section); --trunk-lean for the trunk
    held leaned."""
    import numpy as np

    from wheeliekit.models.liftoff_torque import liftoff_torque, liftoff_torque_map
    from wheeliekit.params.presets import DEFAULT_PRESET
    from wheeliekit.reports.writers import write_torque_map
    from wheeliekit.robustness.trunk_fitting import lean_liftoff_torque, lean_torque_table

    params = _params(preset_name, params_file, mass, stature, bmi, offset)
    if slope is not None:
        params = params.replace(slope=slope)
    if not 15.0 <= map_bmi <= 45.0:
        raise ConfigError(f"--map-bmi = {map_bmi} is not allowed; expected a number in [15, 45] kg/m²")
    if trunk_lean is not None and not -1.2 <= trunk_lean <= 1.5:
        raise ConfigError(f"--trunk-lean = {trunk_lean} is not allowed; expected an angle in [-1.2, 1.5] rad")
    unc = _uncertainty(uncertainty, params_file, params)
    out = _out_dir(out)
    nominal = liftoff_torque(params)
    payload = {**nominal.to_dict(), "slope": params.slope}
    if unc is not None:
        from wheeliekit.uncertainty.outcomes import liftoff_torque_uncertainty

        payload["uncertainty"] = {**liftoff_torque_uncertainty(params, unc), **unc.to_dict()}
    if trunk_lean is not None:
        payload["trunk_lean"] = lean_liftoff_torque(params, trunk_lean).to_dict()
    if map_:
        with err_console.status("computing the lift-off torque map", spinner="dots"):
            torque_map = liftoff_torque_map(params, bmi=map_bmi)
            leans = np.radians(np.arange(-20.0, 10.01, 2.5))
            lean = lean_torque_table(params, leans if trunk_lean is None else np.append(leans, trunk_lean),
                                     offsets=sorted({params.user.offset, 0.0, 0.05}))
        payload["map"] = {"torque_per_5cm": torque_map.torque_per_offset(0.05),
                          "bmi": map_bmi, "points": len(torque_map.frame),
                          "outputs": write_torque_map(torque_map, nominal, out, {
                              k: v for k, v in params.describe().set_index("name")["value"].items()}, lean,
                              payload.get("uncertainty"))}
    given = _given_user(mass, stature, bmi, offset) + (["slope"] if slope is not None else [])
    paper_user = params_file is None and not given and preset_name in (None, DEFAULT_PRESET)
    if as_json:
        # paper Table 1 is the paper's user: beside any other user it would compare two people
        _print_json({**payload, "solved_for": _liftoff_title(params, params_file, given).removeprefix("Lift-off, "),
                     **({"table1": nominal.beside_table1().to_dict(orient="records")} if paper_user else {})})
        return
    if paper_user:
        _print_frame(nominal.beside_table1())
    else:
        out_console.print(_kv_table(_liftoff_title(params, params_file, given).replace("Lift-off", "Lift-off torque", 1)
                                    + (f" on a slope of {params.slope:+.4g} rad" if params.slope else ""), {
            "lift-off torque τ_nf [N·m] (eq 62)": nominal.tau_liftoff,
            "acceleration at lift-off x_nf [m/s²] (eq 42)": nominal.accel_liftoff,
            "upper body's mass Mc, user + frame [kg]": nominal.M_user_frame,
            "mass accelerated, Mc + Mr [kg]": nominal.M_total,
            "centre of mass ahead of the axle dx_cg [m]": nominal.dx_cg,
            "centre of mass above the ground h_cg [m]": nominal.h_cg}))
    if unc is not None:
        spread = payload["uncertainty"]
        out_console.print(_kv_table("With the parameters' uncertainty (first order, ±1 sd)", {
            "τ_nf [N·m]": _plus_minus(spread["tau_liftoff"]["value"], spread["tau_liftoff"]["sd"]),
            "x_nf [m/s²]": _plus_minus(spread["accel_liftoff"]["value"], spread["accel_liftoff"]["sd"]),
            "uncertain parameters": ", ".join(f"{n} ± {s:.3g}" for n, s in zip(unc.names, unc.sigma))}))
    if trunk_lean is not None:
        lt = payload["trunk_lean"]
        out_console.print(_kv_table(f"Trunk held at {trunk_lean:g} rad ({math.degrees(trunk_lean):.1f}°)", {
            "τ_nf [N·m]": lt["tau_liftoff"], "τ_nf upright [N·m]": lt["tau_upright"],
            "change [N·m]": lt["tau_change"], "x_nf [m/s²]": lt["accel_liftoff"],
            "hip torque to hold it at lift-off [N·m]": lt["hold_torque"]}))
    if map_:
        out_console.print(_kv_table("Map", {"τ_nf per +5 cm offset [N·m]": payload["map"]["torque_per_5cm"],
                                            **payload["map"]["outputs"]}))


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


@app.command()
def tune(
    preset_name: Optional[str] = PRESET, params_file: Optional[Path] = PARAMS,
    mass: Optional[float] = MASS, stature: Optional[float] = STATURE, bmi: Optional[float] = BMI,
    offset: Optional[float] = OFFSET,
    nodes: int = typer.Option(100, help="mesh intervals N"),
    horizon: float = typer.Option(5.0, help="cost horizon: the rise [s]"),
    settle_time: float = typer.Option(4.0, "--settle-time", help="states settled from here [s]"),
    torque_max: Optional[float] = typer.Option(None, "--torque-max", help="|τ| bound [N·m]"),
    users: Optional[list[str]] = typer.Option(
        None, "--users", help="NAME=LOW:HIGH, repeatable (e.g. user.mass=60:90): one K for a box of users"),
    scenarios: int = typer.Option(27, "--scenarios", help="--users: S users (a grid when S = n^d, else a Latin hypercube)"),
    objective: str = typer.Option("mean", "--objective", help="--users: mean | worst (epigraph) effort"),
    population: int = typer.Option(0, "--population", help="--users: also the success rate over this many "
                                   "random users of the box and of the box widened ×1.5 and ×2 (batch simulator)"),
    sensor: bool = typer.Option(False, "--sensor", help="--users: also the φ-sensor offset study (±0.01…±0.10 rad, "
                                "gain ×0.8/1/1.2) for the paper's, the nominal tuned and the robust K"),
    out: Optional[Path] = typer.Option(None, "--out", help="--users: write robust_tuning.html (the regret "
                                       "map) and scenarios.csv here"),
    replay: bool = typer.Option(
        False, "--replay", help="also run the tuned loop in the exact hybrid simulator (1 ms samples) and check "
        "the settling neighbourhood and torque bound between the nodes (ocp.replay)"),
    as_json: bool = JSON,
):
    """Tune the state-feedback gains by optimal control (paper §3.2) for a user and chair; --users for
    one K over a box of users (regret against each user's own K, and the paper's K)."""
    from wheeliekit.models import compose
    from wheeliekit.ocp.gain_tuning import TuningOptions, tune_gains
    from wheeliekit.params.validation import validated

    params = _params(preset_name, params_file, mass, stature, bmi, offset)
    options = validated(TuningOptions, {"nodes": nodes, "horizon": horizon,
                                        "settle_time": settle_time, "torque_max": torque_max})
    if users:
        if replay:
            raise ConfigError("--replay checks one user's tuned gains: not with --users")
        return _tune_robust(params, users, scenarios, objective, options, as_json, population, sensor, out)
    if population or sensor or out is not None:
        raise ConfigError("--population, --sensor and --out need --users")
    with err_console.status("tuning K (closed-loop collocation)", spinner="dots"):
        result = tune_gains(compose(params), options)
    payload = {**result.to_dict(), "preset": params.name, "J_paper_published": 1000.2}
    checked = None
    if replay and result.success:
        from wheeliekit.ocp.replay import replay_tuning

        with err_console.status("replaying the tuned loop in the exact simulator", spinner="dots"):
            checked = replay_tuning(result, params)
        payload["replay"] = checked.to_dict()
    if as_json:
        _print_json(payload)
        return
    out_console.print(_kv_table(f"Tuned gains, {params.name}", {
        "status": result.message, "K": ", ".join(f"{k:.5g}" for k in result.K),
        "J tuned [N²·s]": result.J, "J open loop [N²·s]": result.J_open,
        "J tuned / J open": result.J / result.J_open,
        "J with the paper's K [N²·s]": result.J_paper, "paper's J (published) [N²·s]": 1000.2,
        **({"exact replay (1 ms samples)": "holds: settled and within the bound between the nodes" if checked.ok
            else "DOES NOT HOLD: " + ", ".join(checked.failed) + " (see the JSON's replay)"} if checked else {})}))


def _tune_robust(params, users, scenarios, objective, options, as_json, population=0, sensor=False, out=None):
    from wheeliekit.ocp.robust_tuning import OBJECTIVES, robust_tune

    box = _users_box(users, params)
    if objective not in OBJECTIVES:
        raise ConfigError(f"--objective {objective!r} is not allowed; expected mean or worst")
    if not 0 <= population <= 200_000:
        raise ConfigError(f"--population = {population} is not allowed; expected an integer in [0, 200000]")
    if out is not None:
        out = _out_dir(out)
    with err_console.status(f"tuning one K for {scenarios} users ({objective})", spinner="dots"):
        result = robust_tune(box, scenarios, objective, options, base=params)
    extra = {}
    if population or sensor:
        from wheeliekit.control.wheelie import PAPER_K
        from wheeliekit.models import compose
        from wheeliekit.ocp.gain_tuning import tune_gains
        with err_console.status("tuning K for the nominal user", spinner="dots"):
            gains = {"paper": PAPER_K, "tuned": tune_gains(compose(params), options).K, "robust": result.K}
        if population:
            from wheeliekit.robustness.population import success_rates
            with err_console.status(f"simulating {population} users × 3 regions × 3 laws", spinner="dots"):
                pop = success_rates(gains, box, population, (1.0, 1.5, 2.0), base=params,
                                    torque_max=options.torque_max)
            extra["population"] = pop.to_dict()
        if sensor:
            from wheeliekit.robustness.sensor_error import sensor_error_study
            with err_console.status("φ-sensor offset runs", spinner="dots"):
                extra["sensor"] = sensor_error_study(compose(params), gains,
                                                     torque_max=options.torque_max).to_dict()
    if out is not None:
        from wheeliekit.reports.robust_pages import write_robust_tuning
        extra["outputs"] = write_robust_tuning(result, out, extra.get("population"), extra.get("sensor"))
    if as_json:
        _print_json({**result.to_dict(), "preset": params.name, **extra})
    else:
        out_console.print(_kv_table(f"One K for {scenarios} users, {objective} effort", {
            "status": result.message, "K": ", ".join(f"{k:.5g}" for k in result.K),
            "J mean / worst [N²·s]": f"{result.J_mean:.1f} / {result.J_worst:.1f}",
            "paper's K: J mean / worst [N²·s]": f"{result.J_mean_paper:.1f} / {result.J_worst_paper:.1f}",
            "paper's K meets the constraints on": f"{result.paper_settled} of {scenarios} users",
            "regret max / mean [%]": f"{result.regret_max:.2f} / {result.regret_mean:.2f}",
            "solve time [s]": result.solve_time_s}))
        if "population" in extra:
            import pandas as pd
            _print_frame(pd.DataFrame(extra["population"]["rows"]))
        if "sensor" in extra:
            out_console.print(_kv_table("Tolerated φ-sensor offset [rad]", extra["sensor"]["tolerated_offset"]))
        if "outputs" in extra:
            out_console.print(_kv_table("Written", extra["outputs"]))
    if not result.success:
        raise typer.Exit(1)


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


sweep_app = typer.Typer(**TYPER, help="Durable, resumable parameter sweeps.")
app.add_typer(sweep_app, name="sweep")


SCHEDULER_ADDRESS = re.compile(r"^(tcp|tls|ws|wss|ucx)://(\[[0-9a-fA-F:]+\]|[A-Za-z0-9._-]+):(\d{1,5})$")


def _check_scheduler(address: str) -> None:
    """A Dask scheduler address is SCHEME://HOST:PORT (scheme tcp, tls, ws, wss or ucx)."""
    match = SCHEDULER_ADDRESS.match(address)
    if not match or not 1 <= int(match.group(3)) <= 65535:
        raise ConfigError(f"--scheduler {address!r} is not allowed; expected tcp://HOST:PORT "
                          "(port 1–65535), e.g. tcp://127.0.0.1:8786")


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread like Ctrl-C's KeyboardInterrupt, so a run stops the same way."""


def _terminate(signum, frame) -> None:
    raise _Terminated()


def _resume_line(exc: KeyboardInterrupt, spec_file: str, out: Path, workers: int | None,
                 scheduler: str | None, as_json: bool) -> str:
    """The one line an interrupted `sweep run` prints: the signal, the points the store keeps and
    the command (this invocation's, quoted for a POSIX shell, with --resume) that runs the rest."""
    from wheeliekit.sweeps.store import Store

    args = ["wheeliekit", "sweep", "run", spec_file, "--out", str(out)]
    args += ["--workers", str(workers)] if workers is not None else []
    args += ["--scheduler", scheduler] if scheduler else []
    args += ["--json"] if as_json else []
    command = " ".join(shlex.quote(a) for a in [*args, "--resume"])
    kept = "no point is stored yet"
    if Store.exists(out):
        try:
            store = Store(out)
            try:
                counts = store.counts()
            finally:
                store.close()
            kept = f"{counts['done'] + counts['failed']} of {counts['total']} points are kept in {out}"
        except sqlite3.Error:  # the store cannot be read now: its points are still there
            kept = f"the finished points are kept in {out}"
    name = "SIGTERM" if isinstance(exc, _Terminated) else "SIGINT"
    return _plain(f"wheeliekit: interrupted ({name}): {kept}; resume with: {command}")


def _resumable(command):
    """`sweep run` stopped by Ctrl-C (SIGINT) or SIGTERM: what finished stays committed, one line
    on stderr says how many points are kept and how to resume; exit code 130 (SIGINT) or 143."""
    @functools.wraps(command)
    def run(**kwargs):
        main_thread = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGTERM, _terminate) if main_thread else None
        try:
            return command(**kwargs)
        except KeyboardInterrupt as exc:
            from wheeliekit.sweeps.executors import settle_pools

            settle_pools()  # the discarded pools' threads end before the exit hooks run
            sys.stderr.write(_resume_line(exc, kwargs["spec_file"], kwargs["out"], kwargs["workers"],
                                          kwargs["scheduler"], kwargs["as_json"]) + "\n")
            raise typer.Exit(143 if isinstance(exc, _Terminated) else 130) from None
        finally:
            if main_thread:
                signal.signal(signal.SIGTERM, previous)
    return run


@contextlib.contextmanager
def _stage_progress(command: str):
    """A ``progress(stage, done, total)`` for a long computation: on a terminal a spinner showing the
    stage (and done/total when counted); off one (a pipe, a log) progress_lines.LineProgress's lines."""
    if err_console.is_terminal:
        with err_console.status(command, spinner="dots") as status:
            yield lambda stage, done, total: status.update(f"{command}: {stage}" + (f" {done}/{total}" if total else ""))
        return
    from wheeliekit.progress_lines import LineProgress

    with LineProgress(command) as lines:
        yield lines


class _Bar:
    """A rich progress bar's task, or, off a terminal, LineProgress lines of the same counts: ``update``
    takes the bar's ``completed`` and its text fields."""

    def __init__(self, bar, task, lines, description: str, total: int):
        self.bar, self.task, self.lines, self.description, self.total, self.done = bar, task, lines, description, total, 0
        self.fields = {}

    def update(self, completed: int | None = None, **fields) -> None:
        if self.bar is not None:
            self.bar.update(self.task, **({"completed": completed} if completed is not None else {}), **fields)
            return
        self.done = self.done if completed is None else completed
        self.fields.update(fields)
        self.lines.update(self.description, self.done, self.total, " ".join(str(v) for v in self.fields.values()))


@contextlib.contextmanager
def _counted_progress(command: str, description: str, total: int, *columns, **fields):
    """A progress bar of ``total`` steps (rich, ``columns`` after its defaults, ``fields`` its text)
    on a terminal; off one, LineProgress lines ("COMMAND: DESCRIPTION, FIELDS DONE/TOTAL"). Yields a
    _Bar."""
    if err_console.is_terminal:
        from rich.progress import Progress

        with Progress(*Progress.get_default_columns(), *columns, console=err_console, transient=True) as bar:
            yield _Bar(bar, bar.add_task(description, total=total, **fields), None, description, total)
        return
    from wheeliekit.progress_lines import LineProgress

    with LineProgress(command) as lines:
        handle = _Bar(None, None, lines, description, total)
        handle.fields.update(fields)
        yield handle


@contextlib.contextmanager
def _sweep_bar(*columns):
    """A progress bar on stderr that an interrupt removes: the interrupt's one line replaces it; off a
    terminal, where a bar shows nothing, its ``lines`` (progress_lines.LineProgress) are the progress
    (``lines`` is None on a terminal)."""
    from rich.progress import Progress

    if not err_console.is_terminal:
        from wheeliekit.progress_lines import LineProgress

        with Progress(*columns, console=err_console, disable=True) as bar, LineProgress("sweep run") as lines:
            bar.lines = lines
            yield bar
        return
    with Progress(*columns, console=err_console) as bar:
        bar.lines = None
        try:
            yield bar
        except KeyboardInterrupt:
            bar.live.transient = True
            bar.live.stop()
            bar.disable = True  # Progress.stop would end a non-terminal's output with an empty line
            raise


@sweep_app.command("run")
@_resumable
def sweep_run(
    spec_file: str = typer.Argument(..., help="a study file (TOML) or a shipped study's name "
                                              "(see `wheeliekit studies`)"),
    out: Path = typer.Option(..., "--out", help="study folder (holds study.sqlite and exports)"),
    workers: Optional[int] = typer.Option(None, "--workers", help="local processes (default: all cores)"),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Dask scheduler, tcp://HOST:PORT"),
    resume: bool = typer.Option(False, "--resume", help="run only the points the folder lacks"),
    as_json: bool = JSON,
):
    """Run a study; every finished point is committed; exports are written at the end. Ctrl-C or
    SIGTERM keeps what finished and prints the command that resumes."""
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeRemainingColumn

    from wheeliekit.reports.sweep_pages import export_study
    from wheeliekit.sweeps import run_study
    from wheeliekit.sweeps.runner import check_folder
    from wheeliekit.sweeps.shipped import resolve_spec

    if workers is not None and scheduler:
        raise ConfigError("give --workers or --scheduler, not both")
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers = {workers} is not allowed; expected an integer ≥ 1")
    if scheduler:
        _check_scheduler(scheduler)
    spec = resolve_spec(spec_file)
    _out_dir(out)
    check_folder(spec, out, resume)  # a refused folder: its one line, and no progress bar before it
    columns = [TextColumn("{task.description}", markup=False), BarColumn(), MofNCompleteColumn(),
               TextColumn("failed {task.fields[failed]}"), TextColumn("{task.fields[rate]:.1f} pt/s"),
               TimeRemainingColumn()]
    with _sweep_bar(*columns) as bar:
        task = bar.add_task(_plain(spec.name), total=None, failed=0, rate=0.0)
        started = {}

        def progress(done, failed, total):
            import time as _t
            now = _t.perf_counter()
            started.setdefault("t", (now, done + failed))
            t0, n0 = started["t"]
            rate = (done + failed - n0) / (now - t0) if now > t0 else 0.0
            if bar.lines is not None:
                bar.lines.update("points", done + failed, total or 0, f"failed {failed}, {rate:.1f} pt/s")
            else:
                bar.update(task, completed=done + failed, total=total, failed=failed, rate=rate)

        summary = run_study(spec, out, workers, scheduler, resume, progress, spec_file=spec_file)
    files = export_study(out)
    payload = {**summary.to_dict(), "outputs": files}
    if as_json:
        _print_json(payload)
        return
    shown = {k: v for k, v in payload.items() if k != "stages"}  # the time split: in --json
    out_console.print(_kv_table(f"Study {spec.name}", shown | {"outputs": ", ".join(files.values())}))


@app.command()
def studies(
    show: Optional[str] = typer.Option(None, "--show", help="print one shipped study's TOML "
                                       "(a template: wheeliekit studies --show quick > mine.toml)"),
    as_json: bool = JSON,
):
    """The studies shipped with wheeliekit: name, description, number of points."""
    from wheeliekit.sweeps.shipped import STUDY_COLUMNS, controller_notes, describe_shipped, load_shipped, shipped_text

    if show is not None:
        text = shipped_text(show)
        sys.stdout.write(text + ("" if text.endswith("\n") else "\n") + "\n" + controller_notes(load_shipped(show)))
        return
    rows = describe_shipped()
    if as_json:
        _print_json({"studies": rows, "columns": {k: {"unit": u, "meaning": m} for k, (u, m) in STUDY_COLUMNS.items()}})
        return
    table = Table(title="Shipped studies (wheeliekit sweep run NAME --out DIR)")
    for column in ("name", "points", "task", "description"):
        table.add_column(column, justify="right" if column == "points" else "left")
    for r in rows:
        table.add_row(_safe(r["name"]), str(r["points"]), _safe(f"{r['plant']}/{r['task']}"), _safe(r["description"]))
    out_console.print(table)


@sweep_app.command("status")
def sweep_status(out: Path = typer.Argument(..., help="study folder"), as_json: bool = JSON):
    """Points done, failed and missing in a study folder, and whether a coordinator runs it now."""
    from wheeliekit.sweeps import study_status

    status = study_status(out)
    if as_json:
        _print_json(status)
        return
    running = status.pop("running")
    status["running"] = (f"yes: host {running['host']}, pid {running['pid']}, since {running['since']}"
                         if running else "no")
    out_console.print(_kv_table(f"Study {status['name']}", status))


@sweep_app.command("export")
def sweep_export(out: Path = typer.Argument(..., help="study folder"),
                 map_metric: Optional[str] = typer.Option(
                     None, "--map", help="the metric the heat map and summary.csv show (default: the "
                     "study's [report] map, else the first metric that varies)"),
                 as_json: bool = JSON):
    """Write results.csv, results.parquet, summary.csv and results.html from the store."""
    from wheeliekit.reports.sweep_pages import export_study
    from wheeliekit.sweeps import study_status

    study_status(out)  # refuses a folder without a study
    files = export_study(out, map_metric)
    if as_json:
        _print_json(files)
        return
    out_console.print(_kv_table("Exported", files))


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


def _discrete_law_period(controller: str, discrete: float | None) -> None:
    """Refuse the discrete sliding mode without its sampling period: a discrete law is designed for
    one Ts, which the user states (--discrete)."""
    if controller == "dsmc" and discrete is None:
        raise ConfigError("--controller dsmc is a discrete law: give its sampling period, --discrete TS [s] "
                          "(the thesis's is 0.02)")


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
    curbs: Optional[bool] = typer.Option(None, "--curbs/--no-curbs", help="search the highest curb per offset, "
                                         "casters over and whole chair (about 4 s an offset; on with --curb); "
                                         "without it casters_over_m and max_curb_m are empty"),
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
    from wheeliekit.reports.trunk_pages import write_trunk_fitting
    from wheeliekit.robustness.fitting import TIPPING_MARGIN_DEG, fitting_table
    from wheeliekit.robustness.trunk_fitting import trunk_design_table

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
    if curb is not None and curbs is False:
        raise ConfigError("--curb needs the curb search (drop --no-curbs)")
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
                              min_rear_stability=min_rear_stability, min_ramp=ramp, curbs=curbs,
                              min_curb=curb, approach_distance=approach_distance, push_torque=push_torque,
                              tipping_margin=TIPPING_MARGIN_DEG if tipping_margin is None else tipping_margin,
                              workers=workers or (min(4, os.cpu_count() or 1) if curbs else 1))
    if unc is not None:
        from dataclasses import replace

        from wheeliekit.uncertainty.outcomes import fitting_probabilities

        table = replace(table, frame=fitting_probabilities(table, base, unc))
    files = write_fitting(table, out)
    design = None
    if trunk:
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


@app.command()
def reproduce(
    out: Path = typer.Option(Path("wheeliekit-out/reproduce"), "--out", help="report folder"),
    workers: Optional[int] = typer.Option(None, "--workers", help="processes for the table sweeps"),
    as_json: bool = JSON,
):
    """Recompute every published result of both seeds beside the published value (index.html)."""
    from wheeliekit.reports.reproduce import reproduce as run

    if workers is not None and workers < 1:
        raise ConfigError(f"--workers = {workers} is not allowed; expected an integer ≥ 1")
    out = _out_dir(out)
    if not err_console.is_terminal:  # a pipe or a log, where a spinner shows nothing: one line per stage,
        from wheeliekit.progress_lines import LineProgress  # and a heartbeat within a long one

        with LineProgress("reproducing", quiet_s=0.0) as lines:
            files = run(out, progress=lambda step: lines.update(step), workers=workers)
    else:
        with err_console.status("reproducing", spinner="dots") as status:
            files = run(out, progress=lambda step: status.update(f"reproducing: {step}"), workers=workers)
    if as_json:
        _print_json(files)
        return
    out_console.print(_kv_table("Reproduced", {"index": files["index"], "table": files["reproduction_csv"],
                                               "rows": files["rows"]}))


robust_app = typer.Typer(**TYPER, help="LMI certificates and robust / scheduled designs.")
app.add_typer(robust_app, name="robust")


def _box(items: list[str], option: str = "--box", example: str = "m4=60:120") -> dict:
    """NAME=LOW:HIGH items of a repeatable option → {NAME: (LOW, HIGH)}; each NAME at most once."""
    box, given = {}, {}
    for item in items:
        try:
            name, rng = item.split("=")
            lo, hi = (float(v) for v in rng.split(":"))
        except ValueError:
            raise ConfigError(f"{option} {item!r} is not allowed; expected NAME=LOW:HIGH, e.g. {example}") from None
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise ConfigError(f"{option} {item!r}: LOW and HIGH must be finite numbers")
        if not lo < hi:
            raise ConfigError(f"{option} {item!r}: LOW must be below HIGH")
        if name in box:
            raise ConfigError(f"{option} {name!r} is given twice ({given[name]!r} and {item!r}); "
                              "give one range per parameter")
        box[name], given[name] = (lo, hi), item
    return box


def _users_box(users: list[str], params) -> dict:
    """The --users box, refused before any work or output if an item is malformed, a name repeats,
    is not a parameter of ``params`` or has an end that parameter does not allow."""
    from wheeliekit.ocp.robust_tuning import check_user_box

    box = _box(users, "--users", "user.mass=60:90")
    try:
        check_user_box(box, params)
    except WheeliekitError as e:
        raise ConfigError(f"--users: {e}") from None
    return box


@robust_app.command("certify")
def robust_certify(
    controller: str = typer.Option("lqr", help="seed 001: pi | lqr | smc | dsmc | robust | scheduled; "
                                               "wheelie: paper | lqr | tuned"),
    mode: str = typer.Option("joystick", help="freerun | indoor | joystick (seed 001)"),
    plant: str = typer.Option("derived", help="derived | derived-fit (seed 001) | wheelie (seed 000)"),
    box: Optional[list[str]] = typer.Option(None, "--box", help="NAME=LOW:HIGH, repeatable; default "
                                            "m4=60:120 l4=0.3:0.4 (seed 001), user.mass=60:90 "
                                            "user.stature=1.6:1.9 user.offset=-0.05:0.1 (wheelie)"),
    points: int = typer.Option(4, help="grid points per parameter"),
    discrete: Optional[float] = typer.Option(None, "--discrete", help="seed 001: sampling period Ts [s]; "
                                             "a sampled law gets the discrete certificate AᵀPA − P ≺ 0"),
    region: bool = typer.Option(True, "--region/--no-region", help="also the saturation-aware region"),
    torque_max: float = typer.Option(100.0, "--torque-max", help="wheelie: motor torque bound [N·m]"),
    out: Optional[Path] = typer.Option(None, "--out", help="write certificate.json, systems.csv, certificate.html"),
    as_json: bool = JSON,
):
    """Common quadratic Lyapunov certificate over a parameter box and an invariant ellipsoid under the
    input bound, both verified in NumPy."""
    from wheeliekit.robustness.certification import certify_balance, certify_wheelie

    if plant not in ("derived", "derived-fit", "wheelie"):
        raise ConfigError(f"--plant {plant!r} is not allowed; expected derived, derived-fit or wheelie")
    parsed = _box(box) if box else None
    if not 2 <= points <= 12:
        raise ConfigError(f"--points = {points} is not allowed; expected an integer in [2, 12]")
    if torque_max <= 0:
        raise ConfigError(f"--torque-max = {torque_max} is not allowed; expected a number > 0 N·m")
    if out is not None:
        _out_dir(out)
    with err_console.status("solving the LMIs", spinner="dots"):
        if plant == "wheelie":
            run = certify_wheelie(controller, parsed, points, torque_max, region)
        else:
            run = certify_balance(controller, mode, plant, parsed, points, region, discrete)
    files = {}
    if out is not None:
        from wheeliekit.reports.certificate_pages import write_certification
        files = write_certification(run, out)
    payload = {**run.to_dict(), **({"files": files} if files else {})}
    if as_json:
        _print_json(payload)
        return
    out_console.print(_kv_table("Certificate", {k: str(v) for k, v in payload.items() if not isinstance(v, dict)}))


@robust_app.command("synthesize")
def robust_synthesize(
    mode: str = typer.Option("joystick", help="freerun | indoor | joystick"),
    plant: str = typer.Option("derived", help="derived | derived-fit"),
    kind: str = typer.Option("robust", help="robust (guaranteed cost over the box) | scheduled (on m4)"),
    as_json: bool = JSON,
):
    """A robust (LMI guaranteed-cost) or mass-scheduled controller; prints its gains."""
    from wheeliekit.control.balance_designs import design_balance

    if kind not in ("robust", "scheduled"):
        raise ConfigError(f"--kind {kind!r} is not allowed; expected robust or scheduled")
    with err_console.status(f"designing the {kind} controller", spinner="dots"):
        ctrl = design_balance(kind, mode, plant)
    payload = {"plant": plant, **ctrl.to_dict()}
    if as_json:
        _print_json(payload)
        return
    out_console.print(_kv_table(f"{kind} / {mode} / {plant}", {k: str(v) for k, v in payload.items()}))


@app.command()
def readings(as_json: bool = JSON):
    """J and τ_nf under each plausible reading of the seed's ambiguous quantities."""
    from wheeliekit.ocp.readings import reading_table

    with err_console.status("solving one lift-off per reading", spinner="dots"):
        table = reading_table()
    if as_json:
        _print_json({"readings": table.to_dict(orient="records")})
        return
    _print_frame(table.drop(columns=["meaning"]))


@app.command()
def calibrate(as_json: bool = JSON):
    """Recompute the calibrated upper-body inertia factor (reproduces J = 964.3 N²·s)."""
    from wheeliekit.ocp.calibration import calibrate_jc_scale
    from wheeliekit.params.presets import CALIBRATED_JC_SCALE

    with err_console.status("calibrating jc_scale", spinner="dots"):
        cal = calibrate_jc_scale()
    payload = {**cal.to_dict(), "preset_value": CALIBRATED_JC_SCALE}
    if as_json:
        _print_json(payload)
        return
    out_console.print(_kv_table("Calibration of reading.jc_scale", payload))


@app.command()
def convergence(nodes: int = typer.Option(50, help="coarse mesh N (and 2N)"),
                preset_name: Optional[str] = PRESET, as_json: bool = JSON):
    """Mesh-convergence report: J at N and 2N for each transcription."""
    from wheeliekit.models import compose
    from wheeliekit.ocp.convergence import mesh_convergence

    params = _params(preset_name, None, None, None, None, None)
    if not 4 <= nodes <= 2500:
        raise ConfigError(f"--nodes = {nodes} is not allowed; expected an integer in [4, 2500]")
    with err_console.status("solving at N and 2N", spinner="dots"):
        table = mesh_convergence(compose(params), nodes)
    if as_json:
        _print_json({"rows": table.to_dict(orient="records")})
        return
    _print_frame(table)


@app.command()
def measure(
    file: Optional[Path] = typer.Argument(None, help="measurement TOML (see --template)"),
    template: bool = typer.Option(False, "--template", help="print a commented measurement file and exit"),
    out: Path = typer.Option(Path("wheeliekit-out/measure"), "--out", help="output folder"),
    as_json: bool = JSON,
):
    """Raw chair measurements (load cell, plumb lines, oscillation periods) → params.toml with standard
    uncertainties, and a page showing each fit (seed 000 §3.3)."""
    from wheeliekit.measure.chair import load_measurements, measure as fit_all, template as measurement_template

    if template:
        sys.stdout.write(measurement_template())
        return
    if file is None:
        raise ConfigError("give a measurement file (wheeliekit measure FILE.toml), or --template for one")
    chair = fit_all(load_measurements(file))
    out = _out_dir(out)
    from wheeliekit.reports.measure_pages import write_measurements

    files = write_measurements(chair, out, str(file))
    if as_json:
        _print_json({**chair.to_dict(), "outputs": files})
        return
    out_console.print(_kv_table(f"Measured, {file.name}", {
        f"{name} [{e.unit}]": _plus_minus(e.value, e.sigma) for name, e in chair.estimates.items()}))
    out_console.print(_kv_table("Written", files))


@app.command("trial")
def trial(
    path: Path = typer.Argument(..., metavar="OUT.csv", help="the trial log to write (CSV, as `identify --log` reads)"),
    model: str = typer.Option("wheelie", "--model", help="wheelie (seed 000: lift-off and balance under the "
                              "paper's gains, with a dither) | balance (seed 001: a speed step under the LQR)"),
    preset_name: Optional[str] = PRESET, params_file: Optional[Path] = PARAMS,
    mass: Optional[float] = MASS, stature: Optional[float] = STATURE, bmi: Optional[float] = BMI,
    offset: Optional[float] = OFFSET,
    duration: Optional[float] = typer.Option(None, "--duration", help="trial length [s] (wheelie 6, balance 4)"),
    rate: float = typer.Option(100.0, "--rate", help="logging rate [Hz] (the balancing chair's loop runs at it)"),
    seed: int = typer.Option(0, "--seed", help="seed of the sensors' noise"),
    as_json: bool = JSON,
):
    """A synthetic trial with known parameters, logged as a chair's sensors would log it (the IMU's noise
    and registers, the encoders' counts, the drive's PWM steps): for trying `wheeliekit identify` on a
    chair and user whose truth you chose (wheeliekit.identify.synthetic)."""
    from wheeliekit.errors import UnknownNameError
    from wheeliekit.files import replacing

    if model not in ("wheelie", "balance"):
        raise UnknownNameError("model", model, ["wheelie", "balance"])
    duration = (6.0 if model == "wheelie" else 4.0) if duration is None else duration
    if not (math.isfinite(duration) and 0.5 <= duration <= 120.0):
        raise ConfigError(f"--duration = {duration} is not allowed; expected a length in [0.5, 120] s")
    if not (math.isfinite(rate) and 10.0 <= rate <= 2000.0):
        raise ConfigError(f"--rate = {rate} is not allowed; expected a rate in [10, 2000] Hz")
    if seed < 0:
        raise ConfigError(f"--seed = {seed} is not allowed; expected a whole number ≥ 0")
    if path.suffix.lower() != ".csv":
        raise ConfigError(f"{path}: the trial is written as CSV; name it *.csv")
    if path.is_dir() or not path.parent.is_dir():
        raise ConfigError(f"{path}: {'is a folder' if path.is_dir() else 'its folder does not exist'}")
    if model == "wheelie":
        from wheeliekit.identify.synthetic import wheelie_trial

        params = _params(preset_name, params_file, mass, stature, bmi, offset)
        make = functools.partial(wheelie_trial, params, duration=duration, rate=rate, seed=seed)
    else:
        from wheeliekit.identify.synthetic import balance_trial
        from wheeliekit.params.balance import prototype_preset
        from wheeliekit.params.toml_io import load_balance_params

        given = [n for n, v in (("--preset", preset_name), ("--mass", mass), ("--stature", stature), ("--bmi", bmi),
                                ("--offset", offset)) if v is not None]
        if given:
            raise ConfigError(f"{', '.join(given)}: the balancing chair's parameters come from --params (m4 = …)")
        params = load_balance_params(params_file) if params_file else prototype_preset()
        make = functools.partial(balance_trial, params, duration=duration, Ts=1.0 / rate, seed=seed)
    with err_console.status(f"simulating a {duration:g} s {model} trial at {rate:g} Hz", spinner="dots"):
        try:
            frame = make()
        except RuntimeError as exc:
            sys.stderr.write(f"wheeliekit: {_one_line(str(exc))}\n")
            raise typer.Exit(1)
    with replacing(path) as partial:
        frame.to_csv(partial, index=False)
    summary = {"path": str(path), "model": model, "rows": len(frame), "columns": list(frame.columns),
               "duration_s": duration, "rate_hz": rate, "seed": seed, "params": params.name}
    if model == "wheelie":
        user = params.user
        summary["user"] = f"{user.body_mass:.4g} kg, {user.stature:g} m, shoulder–axle offset {user.offset:+g} m"
    if as_json:
        _print_json(summary)
        return
    out_console.print(_kv_table(f"Synthetic {model} trial", summary))


@app.command()
def identify(
    log: Path = typer.Option(..., "--log", help="trial CSV: t [s] and any of the model's channels (wheelie: phi, "
                             "dphi, theta, dtheta [rad, rad/s], pitch [rad] (the IMU's), counts (the wheel "
                             "encoder's), tau [N·m] or current [A]; balance: v [m/s], omega, "
                             "dtheta3 [rad/s], theta3 [rad], V1, V2 [V]); empty cells: not sampled"),
    estimate: str = typer.Option(..., "--estimate", help="NAME[,NAME…] dotted parameters to estimate, e.g. "
                                 "chair.frame_inertia,user.offset (balance: m4,l4)"),
    model: str = typer.Option("wheelie", "--model", help="wheelie (seed 000, on the rear wheels) | balance "
                              "(seed 001, the balancing chair)"),
    preset_name: Optional[str] = PRESET,
    params_file: Optional[Path] = typer.Option(None, "--params", help="TOML parameter file: the starting values "
                                               "(wheelie: [user], [chair], [reading]; balance: top-level keys)"),
    torque_constant: Optional[float] = typer.Option(
        None, "--torque-constant", help="[N·m/A] at the wheel: turns a logged current into the torque"),
    counts_per_rev: Optional[float] = typer.Option(
        None, "--counts-per-rev", help="the wheel encoder's counts per wheel turn: turns a logged counts column into "
        "theta [rad]"),
    start: Optional[float] = typer.Option(None, "--start", help="use samples from this time on [s] (the wheelie: "
                                          "from lift-off; the model is the rear-wheel phase)"),
    from_liftoff: bool = typer.Option(False, "--from-liftoff", help="the wheelie's log begins on four wheels: "
                                      "leave out its samples before the lift-off, found from phi or pitch"),
    stop: Optional[float] = typer.Option(None, "--stop", help="use samples up to this time [s]"),
    noise: Optional[str] = typer.Option(None, "--noise", help="CH=SIGMA[,…]: a channel's known noise σ (its "
                                        "unit); default: estimated from the residuals"),
    input_hold: str = typer.Option("zoh", "--input-hold", help="zoh | foh: the logged input held until the next "
                                   "sample (a drive updated at the log's rate), or varying linearly between "
                                   "samples (applied continuously, or faster than logged)"),
    bootstrap: int = typer.Option(0, "--bootstrap", help="residual-bootstrap repeats that check the standard "
                                  "errors (0: none; 50 is a fair check)"),
    coverage: int = typer.Option(0, "--coverage", help="N trials made from the estimate (the fitted motion plus "
                                 "the residuals resampled) identified again: the 95 % intervals' empirical "
                                 "coverage and bias, intervals widened below 90 % (0: none; 50 is a fair check)"),
    seed: int = typer.Option(0, "--seed", help="seed of the bootstrap's and the coverage check's resampling"),
    out: Optional[Path] = typer.Option(None, "--out", help="output folder (wheeliekit-out/identify; with --json, "
                                       "files only when --out is given)"),
    as_json: bool = JSON,
):
    """Estimate parameters from a recorded trial by multiple-shooting least squares: estimates,
    standard errors, 95 % intervals, correlations, and a warning for what the trial cannot identify."""
    from wheeliekit.errors import UnknownNameError
    from wheeliekit.identify.log import read_log
    from wheeliekit.identify.models import MODELS
    from wheeliekit.identify.shooting import IdentifyOptions, identify as estimate_from

    if model not in MODELS:
        raise UnknownNameError("model", model, list(MODELS))
    trial_model = MODELS[model]()
    names = [n.strip() for n in estimate.split(",") if n.strip()]
    if not names or len(set(names)) != len(names):
        raise ConfigError(f"--estimate {estimate!r}: give one or more different names, comma-separated")
    if not 0 <= bootstrap <= 1000:
        raise ConfigError(f"--bootstrap = {bootstrap} is not allowed; expected a whole number in [0, 1000]")
    if torque_constant is not None and not 0.0 < torque_constant <= 1000.0:
        raise ConfigError(f"--torque-constant = {torque_constant} is not allowed; expected a number in (0, 1000] N·m/A")
    if counts_per_rev is not None and not 1.0 <= counts_per_rev <= 1e7:
        raise ConfigError(f"--counts-per-rev = {counts_per_rev} is not allowed; expected a number in [1, 1e7] counts")
    if from_liftoff and model != "wheelie":
        raise ConfigError("--from-liftoff finds the wheelie's lift-off; the balancing chair has no phases")
    if model == "wheelie":
        params = _params(preset_name, params_file, None, None, None, None)
    else:
        from wheeliekit.params.balance import prototype_preset
        from wheeliekit.params.toml_io import load_balance_params

        if preset_name:
            raise ConfigError("--preset names a wheelie parameter set; give the balancing chair's with --params")
        params = load_balance_params(params_file) if params_file else prototype_preset()
        if params_file:
            _uncertainty(None, params_file, params)
    for name in names:
        trial_model.value(params, name)  # an unknown or non-numeric name: one line, before reading the log
    given = {}
    for item in (noise.split(",") if noise else []):
        channel, _, value = item.partition("=")
        if channel.strip() not in trial_model.states:
            raise ConfigError(f"--noise {item!r}: {channel.strip()!r} is not a channel; choose one of "
                              f"{', '.join(trial_model.states)}")
        try:
            given[channel.strip()] = float(value)
        except ValueError:
            raise ConfigError(f"--noise {item!r}: {value!r} is not a number") from None
        if not given[channel.strip()] > 0:
            raise ConfigError(f"--noise {item!r}: σ must be > 0")
    if seed < 0:
        raise ConfigError(f"--seed = {seed} is not allowed; expected a whole number ≥ 0")
    if not 0 <= coverage <= 500:
        raise ConfigError(f"--coverage = {coverage} is not allowed; expected a whole number in [0, 500]")
    from wheeliekit.identify.shooting import INPUT_HOLDS
    if input_hold not in INPUT_HOLDS:
        from wheeliekit.errors import UnknownNameError
        raise UnknownNameError("input hold", input_hold, list(INPUT_HOLDS))
    for name, value in (("--start", start), ("--stop", stop)):
        if value is not None and not math.isfinite(value):
            raise ConfigError(f"{name} = {value} is not allowed; expected a time in seconds")
    if start is not None and stop is not None and start >= stop:
        raise ConfigError(f"--start {start:g} s is not before --stop {stop:g} s")
    whole = read_log(log, trial_model.channels, trial_model.inputs, trial_model.alternatives)
    trial = whole.window(start, stop)
    if trial.t.size < 2:
        raise ConfigError(f"{log}: {trial.t.size} sample(s) between --start and --stop; the log covers "
                          f"{whole.t[0]:g} to {whole.t[-1]:g} s")
    lifted = None
    if from_liftoff:
        from wheeliekit.identify.phases import liftoff

        first, lifted = liftoff(trial)
        sys.stderr.write(f"wheeliekit: lift-off at t = {lifted:g} s: {first} sample(s) on four wheels left out\n")
        trial = trial.window(lifted, None)
    if trial.t.size > MAX_IDENTIFY_SAMPLES:
        raise ConfigError(f"{log}: {trial.t.size} samples between --start and --stop; identify handles at most "
                          f"{MAX_IDENTIFY_SAMPLES} (its time and memory grow with the samples: about 0.6 ms and 12 kB "
                          "each at 1 kHz); choose the trial with --start/--stop")
    out = _outputs(out, as_json, "identify")
    with _stage_progress("identify") as progress:
        result = estimate_from(trial_model, params, trial, names,
                               IdentifyOptions(noise=given or None, bootstrap=bootstrap, seed=seed,
                                               input_hold=input_hold, coverage=coverage), torque_constant,
                               {"counts": 2 * math.pi / counts_per_rev} if counts_per_rev else None, progress)
    for warning in result.warnings:
        sys.stderr.write(f"wheeliekit: warning: {_one_line(warning)}\n")
    files = {}
    if out is not None:
        from wheeliekit.reports.identify_pages import write_identification

        units = {c: ch.unit for c, ch in trial_model.channels.items()}
        identified = trial_model.replace(params, list(result.names), list(result.values)) if result.success else None
        files = write_identification(result, out, units, str(log), identified)
    if as_json:
        _print_json({**result.to_dict(), **({"liftoff_s": lifted} if from_liftoff else {}), "outputs": files})
    else:
        rows = {f"{n}": f"{v:.6g} ± {s:.2g}  (95 %: {lo:.6g} … {hi:.6g})"
                for n, v, s, lo, hi in zip(result.names, result.values, result.se, result.low, result.high)}
        out_console.print(_kv_table(f"Identified from {log.name} ({result.observations} values)", {
            **rows, "noise σ": ", ".join(f"{c} {v:.3g}" for c, v in result.noise.items()),
            **{f"written: {k}": v for k, v in files.items()}}))
    if not result.success:
        sys.stderr.write("wheeliekit: the fit did not converge (IPOPT); the estimates are its last iterate\n")
        raise typer.Exit(1)


@app.command()
def params(preset_name: Optional[str] = PRESET, as_json: bool = JSON):
    """Every value of a preset with unit, meaning and source."""
    from wheeliekit.params import DEFAULT_PRESET, describe_preset, preset_names

    name = preset_name or DEFAULT_PRESET
    table = describe_preset(name)
    if as_json:
        _print_json({"preset": name, "presets": preset_names(),
                     "values": table.to_dict(orient="records")})
        return
    _print_frame(table)


# Typer ≥ 0.24 vendors its own click; catch the usage errors of whichever one parses.
_USAGE_ERRORS = tuple({click.exceptions.ClickException,
                       *(c for c in typer.BadParameter.__mro__ if c.__name__ == "ClickException")})
_ABORTS = tuple({click.exceptions.Abort, typer.Abort})


def _finite_floats(command) -> None:
    """Every float option and argument of every command refuses NaN and ±inf (one line, exit 2)."""
    for sub in getattr(command, "commands", {}).values():
        _finite_floats(sub)
    if command.callback is None or getattr(command.callback, "checks_finite", False):
        return
    flags = {p.name: (p.opts[0] if p.opts else p.name) for p in command.params}
    callback = command.callback

    @functools.wraps(callback)
    def checked(**kwargs):
        for name, value in kwargs.items():
            if isinstance(value, float) and not math.isfinite(value):
                raise ConfigError(f"{flags.get(name, name)} = {value} is not allowed; expected a finite number")
        return callback(**kwargs)
    checked.checks_finite = True
    command.callback = checked


def _one_line(text: object) -> str:
    return _plain(" ".join(str(text).split("\n")))


# pydantic's error types when Typer parses an option's number with pydantic (as 0.29 does); an older
# Typer leaves it to click, whose message _CLICK_NOT_NUMBER reads
_NOT_NUMBERS = {"float_parsing": "a number", "float_type": "a number", "int_parsing": "a whole number",
                "int_type": "a whole number", "int_from_float": "a whole number"}
_CLICK_NOT_NUMBER = re.compile(r"^(?P<value>'.*') is not a valid (?P<kind>float|integer)\.?$", re.S)


def _usage_message(exc) -> str:
    """A usage error's text; a value that is not a number names its option and repeats the value,
    e.g. "--mass: '82,5' is not a number"."""
    param = getattr(exc, "param", None)
    if param is None:
        return exc.format_message()
    opts = getattr(param, "opts", None) or [""]
    name = opts[0] if opts[0].startswith("-") else (getattr(param, "human_readable_name", None) or param.name)
    errors = getattr(exc.__cause__, "errors", None)
    first = errors()[0] if callable(errors) and errors() else {}
    if first.get("type") in _NOT_NUMBERS:
        return f"{name}: {str(first.get('input'))!r} is not {_NOT_NUMBERS[first['type']]}"
    match = _CLICK_NOT_NUMBER.match(str(getattr(exc, "message", "")))
    if match:
        return f"{name}: {match['value']} is not {'a number' if match['kind'] == 'float' else 'a whole number'}"
    return exc.format_message()


def main(argv: list[str] | None = None) -> int:
    """Entry point: user errors exit with code 2 and one line on stderr (1 for an interrupted run).

    ``argv``: the arguments after the program's name (None: the process's own). Returns
    the exit code: 0, 2 for a user or usage error, 1 for an interrupted run or an OS
    error (a full disk, a vanished folder), each with one line on stderr, 130 when
    aborted (Ctrl-C)."""
    command = typer.main.get_command(app)
    _finite_floats(command)
    try:
        code = command.main(args=argv, prog_name="wheeliekit", standalone_mode=False)
    except (*_ABORTS, KeyboardInterrupt):
        sys.stderr.write("wheeliekit: aborted\n")
        return 130
    except _USAGE_ERRORS as exc:
        if type(exc).__name__ == "NoArgsIsHelpError":  # `wheeliekit`, `wheeliekit sweep`: the help
            sys.stdout.write(exc.ctx.get_help() + "\n")
            return 0
        sys.stderr.write(f"wheeliekit: error: {_one_line(_usage_message(exc)) or type(exc).__name__}\n")
        return 2
    except WheeliekitError as exc:
        sys.stderr.write(f"wheeliekit: error: {_one_line(exc)}\n")
        return getattr(exc, "exit_code", 2)
    except OSError as exc:  # the disk filled, a folder vanished mid-run: one line, not a traceback
        sys.stderr.write(f"wheeliekit: error: {_one_line(exc.strerror or exc)}: {_one_line(exc.filename or '')}\n")
        return 1
    return code if isinstance(code, int) else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
