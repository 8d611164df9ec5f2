"""Deterministic expansion of a study into points with stable ids.

Order: controllers × the task's outer combinations (the chair's modes × conditions) × axes grid
(row-major) × samples; a task that fixes its own points (balance/limits: the table's cells) gives
them itself. A point's id is a hash of its inputs alone, so the same spec gives the same ids in any
run, on any machine.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass
from typing import Iterator

import numpy as np
from scipy.stats import qmc

from wheeliekit.sweeps.registry import task_of
from wheeliekit.sweeps.spec import StudySpec


@dataclass(frozen=True)
class Point:
    """One point of a study: its stable id and its inputs."""

    point_id: str
    """16 hex digits of the sha256 of ``inputs`` (``point_id(inputs)``)."""
    inputs: dict
    """Controller, scenario, the task's outer inputs (mode, condition) and each parameter or input
    value; or the cell of a task that fixes its own points (balance/limits)."""

    def to_dict(self) -> dict:
        """The point as one flat dict: point_id and the inputs."""
        return {"point_id": self.point_id, **self.inputs}


def point_id(inputs: dict) -> str:
    """16 hex digits of the sha256 of the inputs as sorted, compact JSON."""
    canon = json.dumps(inputs, sort_keys=True, separators=(",", ":"), default=float)
    return hashlib.sha256(canon.encode()).hexdigest()[:16]


def _samples(spec: StudySpec) -> Iterator[dict]:
    """The samples, lazily in blocks of 4096 rows: the random and Sobol generators continue their
    sequence across draws, so the points equal a one-shot draw; LHS is drawn at once (its strata need
    all n) but kept as one array, never as n dicts."""
    s = spec.sampling
    if s is None:
        yield {}
        return
    names = list(s.ranges)
    lo = np.array([s.ranges[n][0] for n in names])
    hi = np.array([s.ranges[n][1] for n in names])
    block = 4096
    if s.method == "lhs":
        lhs = qmc.LatinHypercube(d=len(names), seed=s.seed).random(s.n)
        blocks = (lhs[i:i + block] for i in range(0, s.n, block))
    elif s.method == "random":
        rng = np.random.default_rng(s.seed)
        blocks = (rng.random((min(block, s.n - i), len(names))) for i in range(0, s.n, block))
    else:
        sobol = qmc.Sobol(d=len(names), scramble=True, seed=s.seed)
        if s.n > block and s.n & (s.n - 1):  # scipy warns on the first draw only, which is 2**12 here
            import warnings
            warnings.warn("The balance properties of Sobol' points require n to be a power of 2.",
                          stacklevel=2)
        blocks = (sobol.random(min(block, s.n - i)) for i in range(0, s.n, block))
    for unit in blocks:
        for row in qmc.scale(unit, lo, hi).tolist():
            yield {n: round(v, 12) for n, v in zip(names, row)}


def count_points(spec: StudySpec) -> int:
    """How many points ``expand(spec)`` yields (computed, not expanded, unless the task fixes its points)."""
    task = task_of(spec)
    cells = task.cells(spec)
    if cells is not None:
        return sum(1 for _ in cells)
    outer = len(spec.controllers) * len(task.outer(spec))
    grid = int(np.prod([len(a.points()) for a in spec.axes])) if spec.axes else 1
    return outer * grid * (spec.sampling.n if spec.sampling else 1)


def expand(spec: StudySpec) -> Iterator[Point]:
    """Every point of the study ``spec``, lazily, in the deterministic order."""
    task = task_of(spec)
    cells = task.cells(spec)
    if cells is not None:
        for inputs in cells:
            yield Point(point_id(inputs), inputs)
        return
    outer = task.outer(spec)
    grids = [a.points() for a in spec.axes]
    names = [a.name for a in spec.axes]
    for controller, extra in itertools.product(spec.controllers, outer):
        for combo in itertools.product(*grids):
            for sample in _samples(spec):  # re-drawn per combination: same samples, no list
                inputs = {"controller": controller, "scenario": spec.scenario, **extra,
                          **dict(zip(names, combo)), **sample}
                yield Point(point_id(inputs), inputs)
