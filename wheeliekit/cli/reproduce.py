"""The seed's published numbers: `reproduce` (every result beside its published value), `readings`,
`calibrate` and `convergence`."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from wheeliekit.cli.common import (JSON, PRESET, _kv_table, _out_dir, _params, _print_frame, _print_json, app,
                                   err_console, out_console)
from wheeliekit.errors import ConfigError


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
