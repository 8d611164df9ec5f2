"""`dynamic-balance`: the self-balancing chair's start-and-stop battery on slopes (seed 001), scored 0–3 in the
spirit of ISO 7176-2 (robustness.dynamic_balance)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer

from wheeliekit.cli.common import JSON, _outputs, _print_frame, _print_json, app, err_console
from wheeliekit.errors import ConfigError


def _names(text: str, option: str, allowed: tuple[str, ...]) -> tuple[str, ...]:
    """A comma-separated list of names, each one of ``allowed``, none twice (ConfigError otherwise)."""
    names = tuple(n.strip() for n in text.split(","))
    for n in names:
        if n not in allowed:
            raise ConfigError(f"{option} {n!r} is not allowed; expected a comma-separated list of {', '.join(allowed)}")
    if len(set(names)) != len(names):
        raise ConfigError(f"{option} {text!r} names one twice")
    return names


def _slopes(text: str, limit: float) -> tuple[float, ...]:
    """Comma-separated slopes [deg], each a finite number with |slope| ≤ ``limit`` (ConfigError otherwise)."""
    out = []
    for item in text.split(","):
        try:
            value = float(item)
        except ValueError:
            raise ConfigError(f"--slopes: {item.strip()!r} is not a number; expected degrees, e.g. 0,3,6,10") from None
        if not math.isfinite(value) or abs(value) > limit:
            raise ConfigError(f"--slopes: {item.strip()} is not allowed; expected a finite slope in "
                              f"[-{limit:g}, {limit:g}] deg")
        out.append(value)
    if len(set(out)) != len(out):
        raise ConfigError(f"--slopes {text!r} names one slope twice")
    return tuple(out)


@app.command("dynamic-balance")
def dynamic_balance(
    controllers: str = typer.Option("pi,lqr,smc,robust", help="comma-separated: pi, lqr, smc, robust"),
    modes: str = typer.Option("freerun,indoor,joystick", help="comma-separated: freerun, indoor, joystick"),
    slopes: str = typer.Option("0,3,6,10", help="comma-separated slopes [deg], uphill > 0, each within ±30"),
    out: Optional[Path] = typer.Option(None, "--out", help="write dynamic_balance.csv (+ columns), .json and .html "
                                       "here (default wheeliekit-out/dynamic-balance; with --json, only if given)"),
    as_json: bool = JSON,
):
    """Start and stop on slopes: each controller × mode × slope commanded to full speed (0.5 m/s) and back to
    zero on the self-balancing chair, scored 3 no lift, 2 a transient lift, 1 a lift that persists, 0 a tip."""
    from wheeliekit.robustness.dynamic_balance import CONTROLLERS, MAX_SLOPE_DEG, MODES, run_battery

    chosen = _names(controllers, "--controllers", CONTROLLERS)
    chosen_modes = _names(modes, "--modes", MODES)
    angles = _slopes(slopes, MAX_SLOPE_DEG)
    folder = _outputs(out, as_json, "dynamic-balance")
    with err_console.status(f"simulating {len(chosen) * len(chosen_modes) * len(angles)} runs", spinner="dots"):
        battery = run_battery(chosen, chosen_modes, angles)
    written = {}
    if folder is not None:
        from wheeliekit.reports.dynamic_balance_pages import write_dynamic_balance
        written = write_dynamic_balance(battery, folder)
    if as_json:
        _print_json({"rows": battery.table.to_dict(orient="records"), **({"files": written} if written else {})})
        return
    _print_frame(battery.table[["controller", "mode", "slope_deg", "score", "peak_pitch_rad", "peak_voltage_V",
                                "reason"]])
