"""Per-stage wall and CPU time of a long job, from its progress messages: each message starts a stage."""

from __future__ import annotations

import resource
import time
from typing import Callable


def cpu_s() -> float:
    """CPU seconds (user + system) of this process and of its children that have ended (workers)."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


class StageClock:
    """A progress callback that also times the stages: ``clock(step)`` ends the running stage and
    starts ``step`` (forwarded to ``progress``); ``finish()`` gives {stage: wall seconds} in order,
    and ``stage_cpu_s`` the CPU seconds of each (this process and the workers it waited for) — on a
    shared machine the CPU time is what the work costs, the wall time what it took."""

    def __init__(self, progress: Callable[[str], None] | None = None):
        self._progress = progress or (lambda step: None)
        self._stage: str | None = None
        self._start = self._cpu = 0.0
        self.stage_s: dict[str, float] = {}
        self.stage_cpu_s: dict[str, float] = {}

    def __call__(self, step: str) -> None:
        self._end()
        self._stage, self._start, self._cpu = step, time.perf_counter(), cpu_s()
        self._progress(step)

    def _end(self) -> None:
        if self._stage is not None:
            self.stage_s[self._stage] = self.stage_s.get(self._stage, 0.0) + time.perf_counter() - self._start
            self.stage_cpu_s[self._stage] = self.stage_cpu_s.get(self._stage, 0.0) + cpu_s() - self._cpu
            self._stage = None

    def finish(self) -> dict[str, float]:
        """End the running stage; {stage: wall seconds} in the order the stages started."""
        self._end()
        return dict(self.stage_s)
