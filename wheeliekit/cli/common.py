"""What several commands share: the Typer ``app`` every command module registers on, the consoles, the
options every command spells the same (--preset, --params, --mass, --json, …), the parameters and
output folder they build from them, how they print (JSON, tables, frames) and how a long run shows
its progress on a terminal and off one. It imports no command module."""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
import unicodedata
from pathlib import Path

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from wheeliekit.errors import ConfigError, WheeliekitError

# rich_markup_mode=None: help text is plain, so units such as "[kg]" are not eaten as markup.
TYPER = {"no_args_is_help": True, "rich_markup_mode": None}
app = typer.Typer(add_completion=False, pretty_exceptions_enable=False, **TYPER,
                  help="Trajectory optimisation and robustness of wheelchairs on two wheels.")
out_console = Console()
err_console = Console(stderr=True)


def _version(value: bool) -> None:
    if value:
        from importlib.metadata import version

        sys.stdout.write(f"wheeliekit {version('wheeliekit')}\n")
        raise typer.Exit()


@app.callback()
def _root(version: bool = typer.Option(False, "--version", is_eager=True, callback=_version,
                                       help="print the version and exit")) -> None:
    """Trajectory optimisation and robustness of wheelchairs on two wheels."""


PRESET = typer.Option(None, "--preset", help="named parameter set (see `wheeliekit params`)")
PARAMS = typer.Option(None, "--params", help="TOML file with [user], [chair], [reading]")
MASS = typer.Option(None, "--mass", help="user mass [kg]")
STATURE = typer.Option(None, "--stature", help="user stature [m]")
BMI = typer.Option(None, "--bmi", help="body-mass index [kg/m²]; sets mass = BMI·stature²")
OFFSET = typer.Option(None, "--offset", help="shoulder–rear axle offset [m], shoulder forward > 0")
JSON = typer.Option(False, "--json", help="print exactly one JSON object on stdout")
UNCERTAINTY = typer.Option(None, "--uncertainty", help="TOML file with [uncertainty] \"name\" = sigma (in the "
                           "parameter's unit, or \"N%\"): each outcome's first-order standard deviation; added "
                           "to a --params file's own [uncertainty] table (a name in both: this file's)")


def _params(preset_name, params_file, mass, stature, bmi, offset):
    from wheeliekit.params import DEFAULT_PRESET, load_params, preset

    if preset_name and params_file:
        raise ConfigError("give --preset or --params, not both")
    base = load_params(params_file) if params_file else preset(preset_name or DEFAULT_PRESET)
    if params_file:  # its [uncertainty]/[correlation] are checked by every command, used or not
        _uncertainty(None, params_file, base)
    changes = {}
    if stature is not None:
        changes["user.stature"] = stature
    if offset is not None:
        changes["user.offset"] = offset
    if bmi is not None:  # a BMI replaces the preset's mass unless --mass is given too
        changes.update({"user.bmi": bmi, "user.mass": None})
    if mass is not None:
        changes["user.mass"] = mass
    return base.replace(**changes) if changes else base


def _uncertainty(uncertainty_file: Path | None, params_file: Path | None, params):
    """The --params file's own [uncertainty] table with --uncertainty's over it (each name it gives
    replaces the file's, with its correlations; ``uncertainty.spec.merged``), either alone, or None."""
    from wheeliekit.uncertainty import load_uncertainty, uncertainty_from_tables
    from wheeliekit.uncertainty.spec import merged

    own = None
    if params_file is not None:
        from wheeliekit.params.toml_io import read_toml

        own = uncertainty_from_tables(params, read_toml(params_file), str(params_file))
    added = load_uncertainty(uncertainty_file, params) if uncertainty_file is not None else None
    return merged(own, added)


def _plus_minus(value: float, sd: float) -> str:
    """``value ± sd`` as the pages show it (reports.uncertainty_section.plus_minus)."""
    from wheeliekit.reports.uncertainty_section import plus_minus

    return plus_minus(value, sd)


def _out_dir(out: Path) -> Path:
    """Refuse, before any work, an --out that is a file, lies under a file or cannot be written."""
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a folder")
    existing = next(p for p in [out, *out.absolute().parents] if p.exists())
    if not existing.is_dir():
        raise ConfigError(f"--out {out}: {existing} is a file, not a folder")
    try:  # os.access says yes to root on a read-only filesystem: make and remove an empty folder
        if not os.access(existing, os.W_OK | os.X_OK):
            raise PermissionError
        os.rmdir(tempfile.mkdtemp(prefix=".wheeliekit-probe-", dir=existing))
    except OSError:
        raise ConfigError(f"--out {out}: cannot write in {existing} (permission denied or read-only)") from None
    return out


def _outputs(out: Path | None, as_json: bool, default: str) -> Path | None:
    """The checked output folder of a command that writes files: ``--out`` when given, else
    wheeliekit-out/DEFAULT; with ``--json`` and no ``--out``, None: the JSON alone, nothing written."""
    if out is None:
        if as_json:
            return None
        out = Path("wheeliekit-out") / default
    return _out_dir(out)


def _plain(text: object) -> str:
    """User-supplied text made inert for a terminal: control characters (escape codes, newlines)
    shown as escapes, never sent as they are."""
    return "".join(c if unicodedata.category(c) != "Cc" else repr(c)[1:-1] for c in str(text))


def _one_line(text: object) -> str:
    return _plain(" ".join(str(text).split("\n")))


def _safe(text: object) -> str:
    """User-supplied text for a Rich console: inert control characters and escaped markup."""
    return escape(_plain(text))


def _print_json(obj) -> None:
    from wheeliekit.reports.json_text import dumps

    sys.stdout.write(dumps(obj) + "\n")


def _print_frame(frame) -> None:
    sys.stdout.write("\n".join(_plain(line) for line in frame.to_string(index=False).splitlines()) + "\n")


def _kv_table(title: str, rows: dict) -> Table:
    table = Table(title=_safe(title), show_header=False)
    for key, value in rows.items():
        text = f"{value:.6g}" if isinstance(value, float) else str(value)
        table.add_row(_safe(key), _safe(text))
    return table


def _trunk_range(text: str | None) -> dict:
    """MIN:MAX → {psi_min, psi_max} [rad]: the backrest (MIN ≤ 0) and the forward limit (MAX ≥ 0)."""
    if text is None:
        return {}
    example = ("expected MIN:MAX in rad, MIN in [-1.2, 0] (the backrest), MAX in [0, 1.5], e.g. 0:0.52, "
               "or A:A with A in [-1.2, 1.5] (the trunk held at A)")
    parts = text.split(":")
    try:
        low, high = (float(v) for v in parts) if len(parts) == 2 else (None, None)
    except ValueError:
        low = high = None
    if low is None or not (math.isfinite(low) and math.isfinite(high)):
        raise ConfigError(f"--trunk-range {text!r} is not allowed; {example}")
    held = low == high and -1.2 <= low <= 1.5
    if not (held or (-1.2 <= low <= 0.0 and 0.0 <= high <= 1.5)):
        raise ConfigError(f"--trunk-range {text!r}: {example}")
    return {"psi_min": low, "psi_max": high}


def _trunk_limits(hip_torque_max: float | None, trunk_range: str | None, hip_rate_max: float | None = None,
                  free_hip_rate: bool = False):
    """The user's trunk limits from the options (TrunkParams' assumed defaults where not given);
    free_hip_rate lifts the bound on the hip torque's rate."""
    from wheeliekit.params.trunk import TrunkParams
    from wheeliekit.params.validation import validated

    if hip_torque_max is not None and not 0.0 <= hip_torque_max <= 500.0:
        raise ConfigError(f"--hip-torque-max = {hip_torque_max} is not allowed; expected a number in [0, 500] N·m")
    if hip_rate_max is not None and free_hip_rate:
        raise ConfigError("--hip-rate-max and --free-hip-rate exclude each other")
    if hip_rate_max is not None and not 0.0 < hip_rate_max <= 1e5:
        raise ConfigError(f"--hip-rate-max = {hip_rate_max} is not allowed; expected a number in (0, 1e5] N·m/s")
    given = {"hip_torque_max": hip_torque_max} if hip_torque_max is not None else {}
    if hip_rate_max is not None or free_hip_rate:
        given["hip_rate_max"] = hip_rate_max
    return validated(TrunkParams, {**given, **_trunk_range(trunk_range)})


def _box(items: list[str], option: str = "--box", example: str = "m4=60:120") -> dict:
    """NAME=LOW:HIGH items of a repeatable option → {NAME: (LOW, HIGH)}; each NAME at most once."""
    box, given = {}, {}
    for item in items:
        try:
            name, rng = item.split("=")
            lo, hi = (float(v) for v in rng.split(":"))
        except ValueError:
            raise ConfigError(f"{option} {item!r} is not allowed; expected NAME=LOW:HIGH, e.g. {example}") from None
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise ConfigError(f"{option} {item!r}: LOW and HIGH must be finite numbers")
        if not lo < hi:
            raise ConfigError(f"{option} {item!r}: LOW must be below HIGH")
        if name in box:
            raise ConfigError(f"{option} {name!r} is given twice ({given[name]!r} and {item!r}); "
                              "give one range per parameter")
        box[name], given[name] = (lo, hi), item
    return box


def _users_box(users: list[str], params) -> dict:
    """The --users box, refused before any work or output if an item is malformed, a name repeats,
    is not a parameter of ``params`` or has an end that parameter does not allow."""
    from wheeliekit.ocp.robust_tuning import check_user_box

    box = _box(users, "--users", "user.mass=60:90")
    try:
        check_user_box(box, params)
    except WheeliekitError as e:
        raise ConfigError(f"--users: {e}") from None
    return box


def _discrete_law_period(controller: str, discrete: float | None) -> None:
    """Refuse the discrete sliding mode without its sampling period: a discrete law is designed for
    one Ts, which the user states (--discrete)."""
    if controller == "dsmc" and discrete is None:
        raise ConfigError("--controller dsmc is a discrete law: give its sampling period, --discrete TS [s] "
                          "(the thesis's is 0.02)")


@contextlib.contextmanager
def _stage_progress(command: str):
    """A ``progress(stage, done, total)`` for a long computation: on a terminal a spinner showing the
    stage (and done/total when counted); off one (a pipe, a log) progress_lines.LineProgress's lines."""
    if err_console.is_terminal:
        with err_console.status(command, spinner="dots") as status:
            yield lambda stage, done, total: status.update(f"{command}: {stage}" + (f" {done}/{total}" if total else ""))
        return
    from wheeliekit.progress_lines import LineProgress

    with LineProgress(command) as lines:
        yield lines


class _Bar:
    """A rich progress bar's task, or, off a terminal, LineProgress lines of the same counts: ``update``
    takes the bar's ``completed`` and its text fields."""

    def __init__(self, bar, task, lines, description: str, total: int):
        self.bar, self.task, self.lines, self.description, self.total, self.done = bar, task, lines, description, total, 0
        self.fields = {}

    def update(self, completed: int | None = None, **fields) -> None:
        if self.bar is not None:
            self.bar.update(self.task, **({"completed": completed} if completed is not None else {}), **fields)
            return
        self.done = self.done if completed is None else completed
        self.fields.update(fields)
        self.lines.update(self.description, self.done, self.total, " ".join(str(v) for v in self.fields.values()))


@contextlib.contextmanager
def _counted_progress(command: str, description: str, total: int, *columns, **fields):
    """A progress bar of ``total`` steps (rich, ``columns`` after its defaults, ``fields`` its text)
    on a terminal; off one, LineProgress lines ("COMMAND: DESCRIPTION, FIELDS DONE/TOTAL"). Yields a
    _Bar."""
    if err_console.is_terminal:
        from rich.progress import Progress

        with Progress(*Progress.get_default_columns(), *columns, console=err_console, transient=True) as bar:
            yield _Bar(bar, bar.add_task(description, total=total, **fields), None, description, total)
        return
    from wheeliekit.progress_lines import LineProgress

    with LineProgress(command) as lines:
        handle = _Bar(None, None, lines, description, total)
        handle.fields.update(fields)
        yield handle
