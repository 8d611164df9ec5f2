"""Which module holds each command, so that a command line imports only the module of the command it
invokes (`liftoff --json` starts without the other commands' modules); help, the version, no command or
an unknown one load them all, so the help lists every command and an unknown one is refused as before."""

from __future__ import annotations

import typer

from wheeliekit.cli.common import app

# command (or command group) → its module in wheeliekit.cli, in the order `wheeliekit --help` lists them
COMMANDS = {
    "liftoff": "liftoff", "liftoff-torque": "liftoff", "stability": "fitting", "dynamic-stability": "dynamic",
    "tune": "tune",
    "design": "controllers", "reproduce-designs": "controllers", "export-controller": "controllers",
    "studies": "sweeps", "fitting": "fitting", "reproduce": "reproduce", "readings": "reproduce",
    "calibrate": "reproduce", "convergence": "reproduce", "measure": "parameters", "trial": "identify",
    "identify": "identify", "params": "parameters", "simulate": "simulate", "sweep": "sweeps", "robust": "robust",
    "dynamic-balance": "dynamic_balance",
}


def load(argv: list[str]) -> typer.Typer:
    """The app with the command ``argv`` invokes registered: its first argument names the command
    (the root's only options, --help and --version, take no value, so an option first means no
    command); anything else loads every command (load_all)."""
    module = COMMANDS.get(argv[0]) if argv else None
    if module is None:
        return load_all()
    _import(module)
    return app


def _import(module: str) -> None:
    """Import wheeliekit.cli.MODULE, which registers its commands on the app. By ``__import__``, not
    importlib.import_module, so that ``python -X importtime`` lists it (it times only the former)."""
    __import__(f"wheeliekit.cli.{module}")


def _name(info) -> str:
    """A registered command's name as Typer gives it: its own, else its function's with - for _."""
    return info.name or info.callback.__name__.lower().replace("_", "-")


def load_all() -> typer.Typer:
    """The app with every command registered, in the order of COMMANDS (the help's, whatever order the
    modules were imported in)."""
    for module in dict.fromkeys(COMMANDS.values()):
        _import(module)
    order = {name: i for i, name in enumerate(COMMANDS)}
    app.registered_commands.sort(key=lambda info: order.get(_name(info), len(order)))
    app.registered_groups.sort(key=lambda info: order.get(info.name, len(order)))
    return app
