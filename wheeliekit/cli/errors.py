"""How the command line ends: user and usage errors as one line on stderr and exit code 2, aborts
130, OS errors 1; every float option refuses NaN and ±inf. ``main`` runs a command and returns its code;
``run``, the installed program's entry point, ends the process with it."""

from __future__ import annotations

import atexit
import functools
import math
import os
import re
import sys

import click
import typer

from wheeliekit.cli.commands import load
from wheeliekit.cli.common import _one_line
from wheeliekit.errors import ConfigError, WheeliekitError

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
    aborted (Ctrl-C). Only the invoked command's module is imported (wheeliekit.cli.commands)."""
    command = typer.main.get_command(load(sys.argv[1:] if argv is None else argv))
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


def run() -> None:
    """The installed program: ``main`` on the process's arguments, then the process ends with its code.

    The exit handlers run (``atexit``: every registered clean-up, weakref finalisers, temporary folders)
    and stdout and stderr are flushed; the interpreter's own teardown, which frees every imported
    module one by one (pandas, pyarrow, CasADi: about 0.2 s of a short command), is skipped."""
    code = main()
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe (`wheeliekit … | head`) or stream
            code = code or 1
    os._exit(code)
