"""Deterministic expansion of a study into points with stable ids.

Order: controllers × modes × conditions (outer) × axes grid (row-major) × samples. A point's id
is a hash of its inputs alone, so the same spec gives the same ids in any run, on any machine.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import numpy as np
from scipy.stats import qmc

from wheeliekit.errors import ConfigError, ParameterError
from wheeliekit.sweeps.spec import BALANCE_INITIAL, StudySpec


@dataclass(frozen=True)
class Point:
    point_id: str
    inputs: dict  # controller, mode, condition, scenario and each parameter value

    def to_dict(self) -> dict:
        return {"point_id": self.point_id, **self.inputs}


def point_id(inputs: dict) -> str:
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


def _limit_points(spec: StudySpec) -> Iterator[Point]:
    from wheeliekit.robustness.balance_limits import limit_cases
    for controller, mode in itertools.product(spec.controllers, spec.modes):
        for cell in limit_cases(spec.table, mode):
            inputs = {"controller": controller, "mode": mode, "table": spec.table,
                      "condition": cell["condition"], "quantity": cell["quantity"]}
            yield Point(point_id(inputs), inputs)


def count_points(spec: StudySpec) -> int:
    if spec.task == "limits":
        return sum(1 for _ in _limit_points(spec))
    outer = len(spec.controllers) * max(1, len(spec.modes)) * (len(spec.conditions) if spec.plant == "balance" else 1)
    grid = int(np.prod([len(a.points()) for a in spec.axes])) if spec.axes else 1
    return outer * grid * (spec.sampling.n if spec.sampling else 1)


def expand(spec: StudySpec) -> Iterator[Point]:
    """Every point of the study, lazily, in the deterministic order."""
    if spec.task == "limits":
        yield from _limit_points(spec)
        return
    modes = spec.modes or [None]
    conditions = spec.conditions if spec.plant == "balance" else [None]
    grids = [a.points() for a in spec.axes]
    names = [a.name for a in spec.axes]
    for controller, mode, condition in itertools.product(spec.controllers, modes, conditions):
        for combo in itertools.product(*grids):
            for sample in _samples(spec):  # re-drawn per combination: same samples, no list
                inputs = {"controller": controller, "scenario": spec.scenario,
                          **({"mode": mode} if mode else {}),
                          **({"condition": condition} if condition else {}),
                          **dict(zip(names, combo)), **sample}
                yield Point(point_id(inputs), inputs)


def validate_names(spec: StudySpec, path: Path | str = "spec") -> None:
    """Every swept or fixed parameter exists and each value (and range end) is allowed."""
    from wheeliekit.sweeps.tasks import base_params, with_values

    base = base_params(spec)
    candidates = {name: [value] for name, value in spec.base.items()}
    for axis in spec.axes:
        candidates.setdefault(axis.name, []).extend(axis.points())
    for name, (lo, hi) in (spec.sampling.ranges.items() if spec.sampling else []):
        candidates.setdefault(name, []).extend([lo, hi])
    for name, values in candidates.items():
        for value in values:
            try:
                with_values(spec, base, {name: value})
            except ParameterError as exc:
                raise ConfigError(f"{path}: {exc}") from None
    from wheeliekit.sweeps import robust_tasks
    try:
        robust_tasks.validate(spec, base, with_values)
    except ParameterError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    if spec.limit is not None:
        name = spec.limit.name
        if not (spec.plant == "balance" and name in BALANCE_INITIAL):
            for value in (spec.limit.low, spec.limit.high):
                try:
                    with_values(spec, base, {name: value})
                except ParameterError as exc:
                    raise ConfigError(f"{path}: limit: {exc}") from None
    from wheeliekit.sweeps.tasks import metric_names

    known = metric_names(spec)
    for m in spec.metrics:
        if m not in known:
            raise ConfigError(f"{path}: metrics: {m!r} is not recorded by {spec.plant}/{spec.task}; "
                              f"expected some of {', '.join(known)}")
