"""The wheeliekit command line: each command parses, calls one library function, prints/writes.

One module per command group (wheeliekit.cli.commands says which holds each command), what they share
in wheeliekit.cli.common, the exit codes and one-line errors in wheeliekit.cli.errors. ``main`` imports
only the invoked command's module and returns its exit code; ``run``, the installed program, ends the
process with it; ``app``, asked for by name, has every command registered."""

from wheeliekit.cli.errors import main, run

__all__ = ["app", "main", "run"]


def __getattr__(name: str):
    """``app``: the Typer application with every command registered (commands.load_all)."""
    if name == "app":
        from wheeliekit.cli.commands import load_all

        return load_all()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
