"""`tune`: the state-feedback gains tuned by optimal control, for one user or one K for a box of users."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from wheeliekit.cli.common import (BMI, JSON, MASS, OFFSET, PARAMS, PRESET, STATURE, _kv_table, _out_dir, _params,
                                   _print_frame, _print_json, _users_box, app, err_console, out_console)
from wheeliekit.errors import ConfigError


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
