"""The interface every sweep task implements, and the per-chunk context it computes in.

A task is one (plant, task) pair of a study, e.g. balance/scenario or wheelie/liftoff. It declares
the controllers it accepts, its inputs beyond parameters (``inputs``), its metric columns (name →
(unit, meaning)), its checks of a spec (``validate`` at parse time, ``check_values`` on the values),
how the study expands (``outer``, ``cells``) and what a chunk of points computes (``evaluate``,
``run``), and what the local pool builds before it forks (``warm_up``). Spec, points, registry,
worker and executors only call these methods; they never test the plant or task themselves.
"""

from __future__ import annotations

import os
import time
import traceback
from dataclasses import dataclass
from typing import Callable, Iterable

from wheeliekit.errors import ParameterError
from wheeliekit.sweeps.designs import cached, is_cached
from wheeliekit.sweeps.records import error_text, record

LIMIT_METRICS = ("limit", "limit_censored", "limit_evaluations", "stable_at_low", "stable_at_high")
LIMIT_COLUMNS = {  # the limit search of any task whose run reports "stable"; "limit" is named per spec
    "limit_evaluations": ("-", "simulations the bisection used"),
    "limit_censored": ("-", "upper: stable at the search's high end (the limit is at least that); "
                            "lower: unstable at its low end (at most that); empty: a result"),
}


@dataclass(frozen=True)
class Input:
    """A point input that is not a parameter of the plant (an axis, sampling range or base value).

    ``default``: its value when the study gives none; ``unit`` and ``meaning``: its column in the
    column dictionary; ``check(value)``: raises ParameterError for a value that is not allowed
    (None: any value, unchecked)."""

    default: float | None
    unit: str
    meaning: str
    check: Callable[[float], None] | None = None


class Context:
    """Per-chunk state of one task on one spec: the spec, its task, the base parameters and the
    designs it asks for (from the process's design cache); ``design_s`` [s]: time spent designing.

    Parameters: ``spec`` — the StudySpec; ``task`` — its Task; ``spec_json`` — the spec's JSON (the
    design cache's key; default ``spec.model_dump_json()``)."""

    def __init__(self, spec, task: "Task", spec_json: str | None = None):
        self.spec, self.task = spec, task
        self.base = task.base_params(spec)
        self.spec_json = spec_json if spec_json is not None else spec.model_dump_json()
        self.design_s = 0.0
        self.memo: dict = {}  # per-chunk objects a task builds once (a scenario, ...)

    def design(self, key: tuple, build: Callable[[], object]):
        """``build()``, once per process for this spec and ``key`` (the shared design cache keeps it;
        a failed design is not kept). Returns the design."""
        memo = ("law", self.spec_json, *key)
        if is_cached(memo):
            return cached(memo, build)
        start = time.perf_counter()
        try:
            return cached(memo, build)
        finally:
            self.design_s += time.perf_counter() - start

    def controller(self, name: str, mode: str | None):
        """The task's controller ``name`` (in operating ``mode``, or None), designed once per process."""
        return self.design((name, mode), lambda: self.task.design(self.spec, name, mode, self.base))

    def once(self, name: str, build: Callable[[], object]):
        """``build()`` once per context under ``name`` (chunk-local objects, not designs)."""
        if name not in self.memo:
            self.memo[name] = build()
        return self.memo[name]

    def params(self, inputs: dict, extra: dict | None = None):
        """The plant's parameters at a point: base values, the point's parameter inputs and ``extra``
        (a limit search's value), validated (ParameterError names the field)."""
        names = set(self.spec.parameter_names())
        values = {**self.spec.base, **{k: v for k, v in inputs.items() if k in names}, **(extra or {})}
        return self.task.with_values(self.spec, self.base, values)


class Task:
    """One (plant, task) of a study. Subclasses set the class attributes and override what differs.

    Class attributes: ``plant`` and ``name`` (the spec's plant and task); ``controllers`` (the names
    the spec may list); ``own_controllers`` (True when they are the task's, not the plant's).

    Wherever a method takes them, ``spec`` is the study's StudySpec, ``base`` the plant's parameters
    (``base_params``) and ``ctx`` the chunk's Context."""

    plant: str = ""
    name: str = ""
    controllers: tuple[str, ...] = ()
    own_controllers: bool = False
    meanings: dict[str, str] = {}  # each name in controllers → what it is (registry.controller_meanings)

    # --- declarations --------------------------------------------------------------------------
    def chunk_size(self, spec) -> int | None:
        """Points per chunk that suit this task when ``spec`` sets no ``chunk`` (a batch engine wants
        wide lanes); None: the runner's default (small chunks, tapered at the end)."""
        return None

    def inputs(self, spec) -> dict[str, Input]:
        """The point inputs this task accepts beyond parameters for ``spec``: name → Input."""
        return {}

    def metrics(self, spec) -> tuple[str, ...]:
        """The metric names one point of ``spec`` records without a limit search."""
        return ()

    def metric_names(self, spec) -> tuple[str, ...]:
        """The metric names one point of ``spec`` records (a limit search records LIMIT_METRICS)."""
        return LIMIT_METRICS if spec.limit is not None else self.metrics(spec)

    def columns(self, spec) -> dict[str, tuple[str, str]]:
        """This task's entries of the column dictionary for ``spec`` (its metrics and, where they
        have their own, its inputs): name → (unit, meaning); with a limit search, its columns."""
        return limit_columns(spec) if spec.limit is not None else {}

    # --- validation ----------------------------------------------------------------------------
    def validate(self, spec) -> None:
        """Check the spec's plant- and task-specific fields; raises ValueError (one line). May fill
        defaults on ``spec`` (the scenario)."""
        self.check_modes(spec)
        self.check_scenario(spec)

    def check_modes(self, spec) -> None:
        """Check the operating modes and speed conditions of ``spec`` (a plant without modes refuses
        them); raises ValueError."""
        if spec.modes:
            raise ValueError("modes: only balance studies have modes")

    def check_scenario(self, spec) -> None:
        """Check the scenario of ``spec`` (a task with scenarios fills in its default); raises ValueError."""

    def check_layout(self, spec) -> None:
        """Check how ``spec`` gives its points: ``[[axes]]`` or ``[sampling]`` unless the task fixes them;
        raises ValueError."""
        if not spec.axes and spec.sampling is None:
            raise ValueError("a study needs [[axes]] or [sampling]")

    def check_options(self, spec) -> None:
        """Check the options of ``spec`` that only some tasks accept (empty_chair, firmware); raises
        ValueError."""
        if spec.empty_chair:
            raise ValueError("empty_chair: a balance study without a user cannot also set or search m4")
        if spec.firmware is not None:
            raise ValueError("firmware: only balance studies with task = \"scenario\" run the firmware")

    def uses_robust_k(self, spec) -> bool:
        """Whether ``spec`` tunes a robust K over its robust_box (so robust_* may be given)."""
        return False

    def check_robust(self, spec) -> None:
        """Check the robust_* fields of ``spec`` beyond being allowed at all (raises ValueError)."""

    def check_values(self, spec, base) -> None:
        """Check the values of ``spec`` beyond each value alone, on the plant's ``base`` parameters
        (raises ParameterError)."""

    # --- parameters ----------------------------------------------------------------------------
    def base_params(self, spec):
        """The plant's base parameters for ``spec`` (before the study's base values)."""
        raise NotImplementedError

    def replace(self, spec, base, values: dict):
        """``base`` (the plant's parameters for ``spec``) with the parameter ``values`` (name → value)
        set, validated (ParameterError names the field)."""
        raise NotImplementedError

    def with_values(self, spec, base, values: dict):
        """``base`` (the plant's parameters for ``spec``) with the named ``values`` set; the task's
        inputs (``inputs``) are checked and left out. Returns the parameters (``base`` itself when
        only inputs are given); raises ParameterError naming a field or input."""
        own = self.inputs(spec)
        values = dict(values)
        for name in [k for k in values if k in own]:
            value = values.pop(name)
            if own[name].check is not None:
                own[name].check(float(value))
        if not values:
            return base
        return self.replace(spec, base, values)

    def design(self, spec, name: str, mode: str | None, base):
        """Design controller ``name`` of ``spec`` (in operating ``mode``, or None) on the parameters
        ``base``; deterministic, cached by Context. Returns the controller."""
        raise NotImplementedError(f"{self.plant}/{self.name} designs no controllers")

    # --- expansion -----------------------------------------------------------------------------
    def outer(self, spec) -> list[dict]:
        """The inputs each controller of ``spec`` is crossed with before the axes (modes,
        conditions): one dict per combination, in expansion order."""
        return [{}]

    def cells(self, spec) -> Iterable[dict] | None:
        """The points' inputs when the task fixes its own points for ``spec`` (no axes): None expands
        the axes."""
        return None

    def summary(self, frame):
        """The study's summary table of ``frame`` (results_frame's, one row per point) when the task
        lays it out itself; None: the default pivot."""
        return None

    def outcome_map(self, spec) -> tuple[str, dict[str, str]] | None:
        """(metric, category → colour) when a metric of ``spec`` is a category the page maps over the
        axes (``reports.sweep_charts.outcome_chart``); None: none is."""
        return None

    # --- evaluation ----------------------------------------------------------------------------
    def warm_up(self, spec, ctx: Context) -> None:
        """Build what forked workers of ``spec`` should inherit (models, and designs through ``ctx``,
        the coordinator's Context); a failing design is left to the points, which record it."""

    def run(self, ctx: Context, inputs: dict, extra: dict | None = None) -> dict:
        """One point's metrics, name → value, in ``ctx`` (the chunk's Context): ``inputs`` are the
        point's (``Point.inputs``), ``extra`` the values a limit search sets on top of them."""
        raise NotImplementedError

    def point(self, ctx: Context, inputs: dict) -> dict:
        """One point's metrics from its ``inputs`` in ``ctx``: ``run``, or the spec's limit search by
        bisection over ``run``'s "stable" (``robustness.limits.bisect_limit``)."""
        lim = ctx.spec.limit
        if lim is None:
            return self.run(ctx, inputs)
        from wheeliekit.robustness.limits import bisect_limit
        found = bisect_limit(lambda value: bool(self.run(ctx, inputs, {lim.name: value}).get("stable")),
                             lim.low, lim.high, lim.tol)
        d = found.to_dict()
        censored = "upper" if d["stable_at_high"] else "lower" if not d["stable_at_low"] else ""  # as the tables
        return {"limit": d["limit"], "limit_censored": censored, "limit_evaluations": d["evaluations"],
                "stable_at_low": d["stable_at_low"], "stable_at_high": d["stable_at_high"]}

    def evaluate(self, ctx: Context, chunk: list[dict], keep: tuple[str, ...]) -> list[dict]:
        """The records (``records.record``) of a ``chunk`` of points ({point_id, inputs}) in ``ctx``
        (the chunk's Context), keeping the metrics ``keep``; a failing point is recorded as failed
        with its reason, never raised."""
        out = []
        for p in chunk:
            start = time.perf_counter()
            try:
                metrics = self.point(ctx, p["inputs"])
                status, error = "done", ""
                metrics = {k: metrics.get(k) for k in keep}
            except Exception as exc:  # a failing point is recorded, never fatal to the study
                status, error, metrics = "failed", error_text(exc), {}
                if os.environ.get("WHEELIEKIT_DEBUG"):
                    traceback.print_exc()
            out.append(record(p["point_id"], status, metrics, error, time.perf_counter() - start))
        return out


def limit_columns(spec) -> dict[str, tuple[str, str]]:
    """The column dictionary of a limit search's metrics (the searched name from ``spec.limit``)."""
    return {"limit": ("as the searched quantity", f"largest stable {spec.limit.name}" if spec.limit else ""),
            **LIMIT_COLUMNS}


def shared_records(chunk: list[dict], found: list, keep: tuple[str, ...], wall_s: float) -> list[dict]:
    """Records of the points of ``chunk`` ({point_id, inputs}) computed together, keeping the metrics
    ``keep``: ``found[i]`` is point i's metrics or its exception; each point gets ``wall_s`` [s] (the
    shared call's time divided by the points)."""
    out = []
    for p, r in zip(chunk, found):
        failed = isinstance(r, Exception)
        out.append(record(p["point_id"], "failed" if failed else "done",
                          {} if failed else {k: r.get(k) for k in keep}, error_text(r) if failed else "",
                          wall_s))
    return out


def finite(name: str, value: float) -> None:
    """Raise ParameterError naming ``name`` unless ``value`` is a finite number."""
    import math
    if not math.isfinite(value):
        raise ParameterError(name, value, "a finite number")


def in_range(name: str, low: float, high: float, unit: str, low_open: bool = False) -> Callable[[float], None]:
    """An Input's check: ParameterError naming ``name`` unless the value is finite and in [low, high]
    (``low_open``: (low, high]), in ``unit``."""
    def check(value: float) -> None:
        finite(name, value)
        if not (low < value if low_open else low <= value) or value > high:
            raise ParameterError(name, value, f"a value in {'(' if low_open else '['}{low:g}, {high:g}] {unit}")
    return check


__all__ = ["LIMIT_COLUMNS", "LIMIT_METRICS", "Context", "Input", "Task", "finite", "in_range", "limit_columns",
           "shared_records"]
