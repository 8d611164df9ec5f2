"""`liftoff` (the minimum-effort lift-off; with the trunk, for a box of users, over a curb) and
`liftoff-torque` (the closed-form lift-off torque and its map)."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Optional

import typer

from wheeliekit.cli.common import (BMI, JSON, MASS, OFFSET, PARAMS, PRESET, STATURE, UNCERTAINTY, _kv_table, _one_line,
                                   _out_dir, _outputs, _params, _plus_minus, _print_frame, _print_json, _trunk_limits,
                                   _uncertainty, _users_box, app, err_console, out_console)
from wheeliekit.errors import ConfigError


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
