"""Progress for a log: where a terminal would show a spinner or a bar, a pipe or a log file gets plain
lines on stderr — ``wheeliekit: COMMAND: STAGE DONE/TOTAL (ELAPSED s)`` — when a stage starts and then at
least every ``every_s`` seconds while it lasts (a heartbeat thread), none in a run's first
``quiet_s`` seconds, so a short command prints nothing and a long one shows it is alive."""

from __future__ import annotations

import sys
import threading
import time

QUIET_S = 3.0  # s: no line in a run's first seconds
EVERY_S = 5.0  # s: within a stage, a line at least this often (and at most every MIN_GAP_S)
MIN_GAP_S = 2.0  # s: the least time between two lines of one stage


class LineProgress:
    """Progress lines of ``command`` on ``stream`` (stderr): ``update(stage, done, total)`` reports the
    current stage and its count (total 0: not counted); used as a context manager it runs the
    heartbeat that repeats the current stage every ``every_s`` seconds [s] (default EVERY_S), after
    ``quiet_s`` [s] (default QUIET_S)."""

    def __init__(self, command: str, stream=None, quiet_s: float | None = None, every_s: float | None = None):
        self.command, self.stream = command, stream or sys.stderr
        self.quiet_s = QUIET_S if quiet_s is None else quiet_s
        self.every_s = EVERY_S if every_s is None else every_s
        self.started = time.monotonic()
        self.current = ("starting", 0, 0, "")
        self.last_stage, self.last_at = None, 0.0
        self._lock = threading.Lock()
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._beat, daemon=True)

    def __enter__(self) -> "LineProgress":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> bool:
        self._done.set()
        self._thread.join(timeout=1.0)
        return False

    def __call__(self, stage: str, done: int = 0, total: int = 0, note: str = "") -> None:
        """The same as ``update``: a progress callback."""
        self.update(stage, done, total, note)

    def update(self, stage: str, done: int = 0, total: int = 0, note: str = "") -> None:
        """Report ``stage`` with ``done`` of ``total`` (0: not counted) and a ``note`` shown after them
        (a rate, the failures; not part of the stage); a line if the stage is new or MIN_GAP_S has
        passed since the last, once the run is past its quiet seconds."""
        with self._lock:
            self.current = (stage, done, total, note)
            now = time.monotonic()
            if now - self.started >= self.quiet_s and (stage != self.last_stage or now - self.last_at >= MIN_GAP_S):
                self._line(now)

    def _line(self, now: float) -> None:
        stage, done, total, note = self.current
        counted = f" {done}/{total}" if total else ""
        print(f"wheeliekit: {self.command}: {stage}{counted}{', ' + note if note else ''} "
              f"({now - self.started:.0f} s)", file=self.stream, flush=True)
        self.last_stage, self.last_at = stage, now

    def _beat(self) -> None:
        while not self._done.wait(0.5):
            with self._lock:
                now = time.monotonic()
                if now - self.started >= self.quiet_s and now - self.last_at >= self.every_s:
                    self._line(now)
