"""The wheelie's phases in a log: the samples on four wheels (phase 1, casters down) before the lift-off,
which the rear-wheel model cannot fit, found from the logged angle.

On four wheels the frame rests at its attitude (φ = φ0, pitch = 0) whatever the torque; at lift-off it
starts to tip back. The rest level is the angle's median over the samples before it first falls
``LIFTOFF_DROP`` noise σ (at least ``MIN_DROP`` rad, and two quantisation steps) below it; the lift-off
sample is the first of the run of samples, ending there, that lie more than two σ below the rest level.
"""

from __future__ import annotations

import numpy as np

from wheeliekit.errors import ConfigError
from wheeliekit.identify.diagnostics import quantum, second_difference_scatter
from wheeliekit.identify.log import TrialLog

LIFTOFF_DROP = 5.0  # noise σ below the rest level that says the frame has tipped back
MIN_DROP = 0.002  # rad: the smallest such drop (a quiet IMU)
ANGLES = ("phi", "pitch")  # the channels that show the frame's attitude


def liftoff(log: TrialLog) -> tuple[int, float]:
    """(index, time [s]) of the first sample of ``log`` on the rear wheels alone, the samples before it
    being on four wheels (module docstring); the angle is ``phi`` or, if not logged, ``pitch``. A log
    with neither, or whose angle never falls off its starting level, is a ConfigError."""
    column = next((c for c in ANGLES if c in log.columns and np.isfinite(log.columns[c]).sum() >= 3), None)
    if column is None:
        raise ConfigError(f"{log.source}: finding the lift-off needs the frame's angle: log phi or pitch")
    rows = np.flatnonzero(np.isfinite(log.columns[column]))
    a = log.columns[column][rows]
    sigma = second_difference_scatter(a)
    drop = max(LIFTOFF_DROP * sigma, MIN_DROP, 2.0 * quantum(a))
    rest = float(np.median(a[:min(10, a.size)]))
    for _ in range(2):  # the rest level from the samples before the first drop, then the drop again
        fallen = np.flatnonzero(a < rest - drop)
        if fallen.size == 0 or fallen[0] == 0:
            raise ConfigError(f"{log.source}: no lift-off: {column} never falls {drop:.3g} rad below its "
                              f"starting level {rest:.4g} rad (does the log begin on four wheels?)")
        rest = float(np.median(a[:fallen[0]]))
    k = int(fallen[0])
    while k > 0 and a[k - 1] < rest - 2.0 * sigma:
        k -= 1
    index = int(rows[k])
    return index, float(log.t[index])
