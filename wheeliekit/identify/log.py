"""A recorded trial (CSV) read and checked: time ``t`` [s] and the model's channels, any sampling
rate, gaps allowed; a bad log is a ConfigError naming the file, the column and the row.

An empty cell means "not sampled at that instant" (a channel logged at a lower rate); a written
``nan``/``inf`` is a sensor fault and refused. Each channel's values must lie in the range its unit
allows (an angle logged in degrees, a time in milliseconds are caught by that).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wheeliekit.errors import ConfigError


@dataclass(frozen=True)
class Channel:
    """A log column: its unit and the largest magnitude a value in that unit can have."""

    unit: str
    limit: float


@dataclass(frozen=True)
class TrialLog:
    """A checked trial: times ``t`` [s] (strictly increasing) and ``columns`` name → values (NaN
    where not sampled), in the units of the model's channels; ``source`` the file."""

    t: np.ndarray
    columns: dict[str, np.ndarray]
    source: str

    def window(self, start: float | None, stop: float | None) -> "TrialLog":
        """The samples with start ≤ t ≤ stop [s] (None: no bound), times kept as logged."""
        keep = np.ones(self.t.size, bool)
        if start is not None:
            keep &= self.t >= start
        if stop is not None:
            keep &= self.t <= stop
        return TrialLog(self.t[keep], {k: v[keep] for k, v in self.columns.items()}, self.source)

    def observations(self, names) -> int:
        """How many values of the channels ``names`` were sampled."""
        return int(sum(np.isfinite(self.columns[n]).sum() for n in names if n in self.columns))


MAX_LOG_BYTES = 32_000_000  # a larger log is refused before it is read (a minute at 1 kHz is ~4 MB)


def _shown(text: str, limit: int = 120) -> str:
    """``text`` as an error message quotes it: at most ``limit`` characters."""
    return text if len(text) <= limit else f"{text[:limit]}… ({len(text)} characters)"


def read_log(path: str | Path, channels: dict[str, Channel], inputs: tuple[str, ...],
             alternatives: dict[str, str] | None = None) -> TrialLog:
    """Read and check a trial CSV with a ``t`` column and any of ``channels`` (name → Channel);
    every name of ``inputs`` must be given (or its alternative column of ``alternatives``, e.g. a
    motor current for a torque) at every sample, since the inputs are replayed as logged. Columns
    that are not channels are refused (a typo would otherwise be ignored)."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_LOG_BYTES:
            raise ConfigError(f"{path}: {size / 1e6:.0f} MB; a trial log of at most {MAX_LOG_BYTES / 1e6:.0f} MB "
                              "is read (cut it to the trial first)")
        with path.open(newline="", encoding="utf-8-sig") as handle:  # a byte-order mark is dropped
            rows = list(csv.reader(handle))
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not UTF-8 text; a trial log is a CSV file") from None
    rows = [r for r in rows if any(cell.strip() for cell in r)]
    if not rows:
        raise ConfigError(f"{path}: empty; a trial log needs a header row with t and the logged channels")
    header = [h.strip() for h in rows[0]]
    if "t" not in header:
        raise ConfigError(f"{path}: no column t (time [s]); the header is {_shown(', '.join(header))}")
    alternatives = alternatives or {}
    known = {"t", *channels, *alternatives.values()}
    unknown = [h for h in header if h not in known]
    if unknown:
        raise ConfigError(f"{path}: unknown column {_shown(repr(unknown[0]))}; known: {', '.join(sorted(known))}")
    if len(set(header)) != len(header):
        twice = next(h for h in header if header.count(h) > 1)
        raise ConfigError(f"{path}: the column {twice} appears twice in the header")
    if len(rows) < 2:
        raise ConfigError(f"{path}: a header and no samples; a trial log needs a row per sample below it")
    data = {h: np.full(len(rows) - 1, np.nan) for h in header}
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise ConfigError(f"{path}: row {i} has {len(row)} cells, the header {len(header)}")
        for h, cell in zip(header, row):
            cell = cell.strip()
            if not cell:
                continue
            try:
                value = float(cell)
            except ValueError:
                raise ConfigError(f"{path}: row {i}, column {h}: {cell!r} is not a number") from None
            if not math.isfinite(value):
                raise ConfigError(f"{path}: row {i}, column {h}: {cell} (a sensor fault?); leave the cell empty "
                                  "where a channel was not sampled")
            data[h][i - 2] = value
    t = data.pop("t")
    if np.isnan(t).any():
        raise ConfigError(f"{path}: row {int(np.flatnonzero(np.isnan(t))[0]) + 2}: t is empty; every row needs a time")
    steps = np.diff(t)
    if steps.size and (steps <= 0).any():
        k = int(np.flatnonzero(steps <= 0)[0])
        raise ConfigError(f"{path}: t is not increasing at row {k + 3} ({t[k + 1]:g} s after {t[k]:g} s)")
    if steps.size and float(np.median(steps)) > 1.0:
        raise ConfigError(f"{path}: t advances {float(np.median(steps)):g} per sample; t is in seconds (is it "
                          "in milliseconds?)")
    for name, values in data.items():
        channel = channels.get(name) or channels[next(k for k, v in alternatives.items() if v == name)]
        if name in alternatives.values():
            continue
        big = np.nanmax(np.abs(values)) if np.isfinite(values).any() else 0.0
        if big > channel.limit:
            raise ConfigError(f"{path}: column {name} reaches {big:g}, beyond {channel.limit:g} {channel.unit}; "
                              f"{name} is in {channel.unit}")
    for name in inputs:
        column = name if name in data else alternatives.get(name)
        if column not in data:
            wanted = " or ".join(c for c in (name, alternatives.get(name)) if c)
            raise ConfigError(f"{path}: no column {wanted}: the inputs are replayed as logged")
        missing = np.isnan(data[column])
        if missing.any():
            raise ConfigError(f"{path}: row {int(np.flatnonzero(missing)[0]) + 2}: {column} is empty; the input "
                              "must be logged at every sample")
    return TrialLog(t, data, str(path))
