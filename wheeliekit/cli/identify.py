"""`trial` (a synthetic trial with known parameters, logged as a chair's sensors would) and `identify`
(parameters estimated from a recorded trial)."""

from __future__ import annotations

import functools
import math
import sys
from pathlib import Path
from typing import Optional

import typer

from wheeliekit.cli.common import (BMI, JSON, MASS, OFFSET, PARAMS, PRESET, STATURE, _kv_table, _one_line, _outputs,
                                   _params, _print_json, _stage_progress, _uncertainty, app, err_console, out_console)
from wheeliekit.errors import ConfigError

MAX_IDENTIFY_SAMPLES = 120_000  # a log's samples identify fits at once: 60,000 (1 kHz) take 33 s and 0.75 GB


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
