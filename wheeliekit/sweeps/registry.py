"""The task registry: (plant, task) → the Task object that runs it.

Every task is one module under ``wheeliekit.sweeps.tasks`` defining ``TASK``; ``TASKS`` below lists
them, and is the one place a new task is registered. The order of ``TASKS`` is the order the
plants and their tasks are offered in (and named in error messages).
"""

from __future__ import annotations

from wheeliekit.sweeps.tasks.balance_limits import TASK as BALANCE_LIMITS
from wheeliekit.sweeps.tasks.balance_simulate import TASK as BALANCE_SIMULATE
from wheeliekit.sweeps.tasks.base import Task
from wheeliekit.sweeps.tasks.wheelie_block import TASK as WHEELIE_BLOCK
from wheeliekit.sweeps.tasks.wheelie_curb import TASK as WHEELIE_CURB
from wheeliekit.sweeps.tasks.wheelie_dynamic import TASK as WHEELIE_DYNAMIC
from wheeliekit.sweeps.tasks.wheelie_liftoff import TASK as WHEELIE_LIFTOFF
from wheeliekit.sweeps.tasks.wheelie_robust_tune import TASK as WHEELIE_ROBUST_TUNE
from wheeliekit.sweeps.tasks.wheelie_simulate import TASK as WHEELIE_SIMULATE
from wheeliekit.sweeps.tasks.wheelie_stability import TASK as WHEELIE_STABILITY
from wheeliekit.sweeps.tasks.wheelie_torque import TASK as WHEELIE_TORQUE

TASKS: tuple[Task, ...] = (
    WHEELIE_SIMULATE,     # wheelie/scenario (seed000, rise, sensor-offset, ramp)
    WHEELIE_LIFTOFF,      # wheelie/liftoff
    WHEELIE_TORQUE,       # wheelie/liftoff-torque
    WHEELIE_ROBUST_TUNE,  # wheelie/robust-tune
    WHEELIE_STABILITY,    # wheelie/stability
    WHEELIE_CURB,         # wheelie/curb
    WHEELIE_DYNAMIC,      # wheelie/dynamic-stability
    WHEELIE_BLOCK,        # wheelie/downhill-block
    BALANCE_SIMULATE,     # balance/scenario (and the appendix-C firmware in the loop)
    BALANCE_LIMITS,       # balance/limits
)
REGISTRY: dict[tuple[str, str], Task] = {(t.plant, t.name): t for t in TASKS}
PLANTS: tuple[str, ...] = tuple(dict.fromkeys(t.plant for t in TASKS))


def task_names(plant: str) -> tuple[str, ...]:
    """The tasks of ``plant`` (e.g. "wheelie"), in registration order."""
    return tuple(name for p, name in REGISTRY if p == plant)


def lookup(plant: str, task: str) -> Task:
    """The Task of ``plant``/``task``; ValueError (one line, naming the allowed tasks) if none."""
    try:
        return REGISTRY[(plant, task)]
    except KeyError:
        raise ValueError(f"task = {task!r} is not allowed for plant {plant!r}; "
                         f"expected one of {', '.join(task_names(plant))}") from None


def task_of(spec) -> Task:
    """The Task that runs the StudySpec ``spec`` (its plant and task); ValueError if none."""
    return lookup(spec.plant, spec.task)


def controller_meanings(spec, only_listed: bool = False) -> dict[str, str]:
    """What each controller name means for ``spec``'s task: name → one line, in the task's order;
    every name the task accepts, or with ``only_listed`` those the study lists."""
    task = task_of(spec)
    names = [c for c in task.controllers if c in spec.controllers] if only_listed else task.controllers
    return {name: task.meanings.get(name, "") for name in names}
