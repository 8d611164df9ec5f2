"""Where a chair's parameters come from: `measure` (raw chair measurements → params.toml) and
`params` (a preset's every value)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Optional

import typer

from wheeliekit.cli.common import (JSON, PRESET, _kv_table, _out_dir, _plus_minus, _print_frame, _print_json, app,
                                   out_console)
from wheeliekit.errors import ConfigError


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
