"""`robust certify` (LMI certificates over a parameter box) and `robust synthesize` (robust or scheduled
designs)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from wheeliekit.cli.common import JSON, TYPER, _box, _kv_table, _out_dir, _print_json, app, err_console, out_console
from wheeliekit.errors import ConfigError

robust_app = typer.Typer(**TYPER, help="LMI certificates and robust / scheduled designs.")
app.add_typer(robust_app, name="robust")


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
