"""Error types for people: each names what was wrong, the value given and what is allowed."""

from __future__ import annotations


class WheeliekitError(Exception):
    """Base of every error a user can cause; the CLI maps it to exit code 2 and one line."""


class ParameterError(WheeliekitError, ValueError):
    """A physical parameter is missing, non-physical or out of its allowed range.

    ``field`` names the parameter (a dotted name such as ``user.mass``, or an option),
    ``value`` is what was given, ``allowed`` says what is allowed, ``source`` where the
    value came from (a file; it opens the message) and ``message``, if given, replaces
    the text "``field`` = ``value`` is not allowed; expected ``allowed``". ``field``,
    ``value``, ``allowed`` and ``source`` stay on the error as attributes."""

    def __init__(self, field: str, value: object, allowed: str, source: str | None = None,
                 message: str | None = None):
        self.field, self.value, self.allowed, self.source = field, value, allowed, source
        where = f"{source}: " if source else ""
        text = message or f"{field} = {value!r} is not allowed; expected {allowed}"
        super().__init__(where + text)


class ConfigError(WheeliekitError, ValueError):
    """A configuration file cannot be read or parsed (names the file and, if known, the line)."""


class RunInterrupted(WheeliekitError):
    """A run stopped before its end (e.g. the Dask scheduler was lost); what it committed stays."""

    exit_code = 1


class UnknownNameError(WheeliekitError, KeyError):
    """A preset, method or other name is not one of the known choices.

    ``kind`` says what was looked up (``"preset"``, ``"scenario"``), ``name`` what was
    given and ``choices`` the known names, listed sorted in the message; all three stay
    on the error as attributes."""

    def __init__(self, kind: str, name: str, choices: list[str]):
        self.kind, self.name, self.choices = kind, name, choices
        super().__init__(f"unknown {kind} {name!r}; choose one of: {', '.join(sorted(choices))}")

    def __str__(self) -> str:  # KeyError would quote the message
        return self.args[0]
