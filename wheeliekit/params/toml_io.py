"""Load a user/chair parameter file (TOML) on top of a preset, validated field by field."""

from __future__ import annotations

import sys
from pathlib import Path

from wheeliekit.errors import ConfigError, ParameterError
from wheeliekit.params.presets import DEFAULT_PRESET, preset
from wheeliekit.params.validation import validated
from wheeliekit.params.wheelie import WheelieParams

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


# A params file a command writes (measure, identify) starts with this and ends with END_LINE, so that
# a truncated one — a write killed, a copy cut short — is refused, not read as the preset plus what
# survived.
GENERATED_PREFIX = "# wheeliekit params file"
END_LINE = "# end of wheeliekit params file"


def _merge(base: dict, override: dict) -> dict:
    out = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def read_toml(path: str | Path) -> dict:
    """Parse the TOML file at ``path``; a syntax error names the file and line."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text (byte 0x{exc.object[exc.start]:02x} at offset "
                          f"{exc.start}); TOML files are UTF-8") from None
    if text.startswith(GENERATED_PREFIX) and text.rstrip().rpartition("\n")[2].strip() != END_LINE:
        raise ConfigError(f"{path}: a file written by wheeliekit that stops before its last line "
                          f"'{END_LINE}' (truncated: a killed write or a partial copy); write it again, or "
                          "delete its first line to use what is left as your own file")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: TOML syntax error: {exc}") from None


def _parameters_only(data: dict) -> dict:
    """The parsed file without its [uncertainty] and [correlation] tables (a measured file's σ,
    which wheeliekit.uncertainty reads)."""
    return {key: value for key, value in data.items() if key not in ("uncertainty", "correlation")}


def load_params(path: str | Path) -> WheelieParams:
    """A WheelieParams from the TOML file at ``path`` whose optional ``preset`` key
    names the base set (default DEFAULT_PRESET); its name defaults to the file's stem.

    Example::

        preset = "agile2009-nominal"
        [user]
        stature = 1.82
        mass = 80
        [chair]
        frame_mass = 11.0
    """
    data = _parameters_only(read_toml(path))
    if not data:
        raise ConfigError(f"{path}: no parameters in the file (empty, or only [uncertainty]/[correlation]); "
                          "name a preset or set a value, e.g. [user] mass = 80")
    base_name = data.pop("preset", DEFAULT_PRESET)
    if not isinstance(base_name, str):
        raise ParameterError("preset", base_name, "a preset name", str(path))
    user = data.get("user")
    if isinstance(user, dict) and user.get("mass") is not None and user.get("bmi") is not None:
        raise ConfigError(f"{path}: [user] gives both mass = {user['mass']!r} and bmi = {user['bmi']!r}; give one "
                          "(a BMI sets the mass from the stature)")
    base = preset(base_name).model_dump()
    if isinstance(user, dict) and user.get("bmi") is not None:  # a BMI replaces the preset's mass
        base["user"]["mass"] = None
    data.setdefault("name", Path(path).stem)
    return validated(WheelieParams, _merge(base, data), source=str(path))


def load_balance_params(path: str | Path):
    """BalanceParams from the TOML file at ``path``: the prototype (Table 4.1) with the file's top-level keys
    (m4 = 95, l4 = 0.4, …) replaced, validated field by field; [uncertainty]/[correlation] tables
    are left to wheeliekit.uncertainty."""
    from wheeliekit.params.balance import BalanceParams, prototype_preset

    data = _parameters_only(read_toml(path))
    if not data:
        raise ConfigError(f"{path}: no parameters in the file (empty, or only [uncertainty]/[correlation]); "
                          "set a value, e.g. m4 = 95")
    return validated(BalanceParams, {**prototype_preset().model_dump(), **data}, source=str(path))


def _toml_value(value) -> str:
    """A TOML literal of a float, int, bool, string or list of them (strings as JSON strings, which are
    TOML basic strings)."""
    import json

    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(float(value)) if isinstance(value, float) else str(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML literal for {value!r}")


def params_toml_lines(params) -> list[str]:
    """Every field of the parameter set ``params`` (WheelieParams or BalanceParams) as TOML lines: the
    top-level values, then one table per nested group ([user], [chair], …); a field that is None (a
    mass the BMI gives) is left out, so that reading the lines back (``load_params``) gives the same set."""
    data = params.model_dump()
    top = [f"{k} = {_toml_value(v)}" for k, v in data.items() if v is not None and not isinstance(v, dict)]
    lines = list(top)
    for key, table in data.items():
        if isinstance(table, dict):
            if key == "user" and table.get("mass") is not None:  # a given mass is the user's; the BMI is not
                table = {k: v for k, v in table.items() if k != "bmi"}
            lines += ["", f"[{key}]", *[f"{k} = {_toml_value(v)}" for k, v in table.items() if v is not None]]
    return lines
