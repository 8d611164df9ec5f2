"""Validated parameter sets with units and sources; presets; anthropometry."""

from wheeliekit.params.anthropometry import SeatedUser, seated_user
from wheeliekit.params.presets import DEFAULT_PRESET, describe_preset, preset, preset_names
from wheeliekit.params.toml_io import load_params
from wheeliekit.params.wheelie import Chair, Reading, User, WheelieParams

__all__ = ["Chair", "DEFAULT_PRESET", "Reading", "SeatedUser", "User", "WheelieParams",
           "describe_preset", "load_params", "preset", "preset_names", "seated_user"]
