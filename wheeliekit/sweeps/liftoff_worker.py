"""The lift-off task's state in one process (a sweep worker, or the coordinator before the fork).

Each process builds the lift-off NLP once per set of options (``problem``; the local pool's
``warm_up`` builds it before forking, so its workers inherit it) and keeps, per study, the last
``RECENT`` points it solved. A point restarts IPOPT from the nearest of those (in the study's swept
parameters, each divided by its range; LiftoffProblem.solve's primal–dual warm start); if that
fails it is solved again cold, so a failed warm start never decides a point's outcome. The sweep
order (grid row-major, chunks of neighbouring points) makes the nearest point usually the previous.
"""

from __future__ import annotations

import numpy as np

RECENT = 64  # solved points kept per study and process
STUDIES = 8  # studies a long-lived (Dask) worker keeps solved points of
_PROBLEMS: dict = {}  # options JSON → LiftoffProblem
_SOLVED: dict = {}  # spec hash → _Recent
builds = 0  # LiftoffProblem constructions in this process (tests count them)


def problem(options=None):
    """This process's LiftoffProblem for ``options`` (default LiftoffOptions), built on first use,
    warm-start solver included."""
    global builds
    from wheeliekit.ocp import LiftoffOptions, LiftoffProblem
    options = options or LiftoffOptions()
    key = options.model_dump_json()
    if key not in _PROBLEMS:
        built = LiftoffProblem(options)
        built.warm_solver  # noqa: B018 — built now, so forked workers inherit it too
        _PROBLEMS[key] = built
        builds += 1
    return _PROBLEMS[key]


class _Recent:
    """The last solved points of one study: their swept values (scaled to the study's box) and results."""

    def __init__(self, spec):
        ranges = {a.name: (min(a.points()), max(a.points())) for a in spec.axes}
        if spec.sampling is not None:
            ranges.update(spec.sampling.ranges)
        self.names = list(ranges)
        self.low = np.array([ranges[n][0] for n in self.names], dtype=float)
        span = np.array([ranges[n][1] - ranges[n][0] for n in self.names], dtype=float)
        self.span = np.where(span > 0, span, 1.0)
        self.coords: list[np.ndarray] = []
        self.results: list = []

    def coord(self, values: dict) -> np.ndarray:
        return (np.array([float(values.get(n, lo)) for n, lo in zip(self.names, self.low)]) - self.low) / self.span

    def nearest(self, c: np.ndarray):
        if not self.results:
            return None
        d = np.linalg.norm(np.asarray(self.coords) - c, axis=1)
        return self.results[int(np.argmin(d))]

    def add(self, c: np.ndarray, result) -> None:
        self.coords.append(c)
        self.results.append(result)
        if len(self.results) > RECENT:
            del self.coords[0], self.results[0]


def _recent(spec) -> _Recent:
    key = spec.spec_hash
    if key not in _SOLVED:
        if len(_SOLVED) >= STUDIES:
            _SOLVED.pop(next(iter(_SOLVED)))
        _SOLVED[key] = _Recent(spec)
    return _SOLVED[key]


def solve_point(spec, params, values: dict):
    """The lift-off (a LiftoffResult) of one point of the study ``spec`` (``params``: its
    WheelieParams; ``values``: its swept values), warm-started from the nearest point this process
    solved for ``spec`` (distance over its axes and sampling ranges, each divided by its range), cold
    when that fails (the restart gives up after ocp.core.WARM_MAX_ITER iterations); iterations and
    solve_time_s count both attempts."""
    prob, recent = problem(), _recent(spec)
    c = recent.coord(values)
    result = prob.solve(params, warm_start=recent.nearest(c), fallback="cold")
    if result.success:
        recent.add(c, result)
    return result
