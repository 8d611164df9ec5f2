"""What the coasting runs accept: the seed-000 chair coasting (τ = 0) down a slope at a speed, off a step
(``robustness.step_down``) or into a block (``robustness.downhill_block``), and the battery's manoeuvres
built on them (``robustness.dynamic_stability``)."""

from __future__ import annotations

import math

from wheeliekit.errors import ConfigError

SPEED_LIMIT = 6.0
"""The fastest approach [m/s] a coasting run accepts (20 km/h = 5.56 m/s)."""
SLOPE_LIMIT_DEG = 20.0
"""The steepest downhill [°] a coasting run accepts."""
DEPTH_LIMIT = 0.3
"""The deepest step [m] a step-down run accepts (and below the rear wheels' radius)."""


def check_coasting(slope_deg: float, speed: float) -> None:
    """Refuse, with a one-line ConfigError, a ``slope_deg`` [°] outside [0, SLOPE_LIMIT_DEG] (a downhill's
    magnitude) or a ``speed`` [m/s] not in (0, SPEED_LIMIT]."""
    if not (math.isfinite(slope_deg) and 0.0 <= slope_deg <= SLOPE_LIMIT_DEG):
        raise ConfigError(f"slope {slope_deg}° is not allowed; expected a downhill magnitude in "
                          f"[0, {SLOPE_LIMIT_DEG:g}] °")
    if not (math.isfinite(speed) and 0.0 < speed <= SPEED_LIMIT):
        raise ConfigError(f"speed {speed} m/s is not allowed; expected a speed in (0, {SPEED_LIMIT:g}] m/s")
