"""The record of one evaluated point, as every task and executor returns it to the runner."""

from __future__ import annotations

import os
import socket
import time


def record(point_id: str, status: str, metrics: dict, error: str, wall_s: float,
           worker: str | None = None) -> dict:
    """One point's result: its ``point_id``, ``status`` "done" or "failed", its ``metrics`` (name →
    value), the one-line ``error`` of a failed point, ``wall_s`` [s] spent on it, the host, the
    ``worker`` (this process's id unless given) and the UNIX time [s] it finished."""
    return {"point_id": point_id, "status": status, "metrics": metrics, "error": error, "wall_s": wall_s,
            "host": socket.gethostname(), "worker": str(os.getpid()) if worker is None else worker,
            "finished": time.time()}


def error_text(exc: BaseException) -> str:
    """The exception ``exc`` as one line, "Type: message" (the first line of the message)."""
    return f"{type(exc).__name__}: {exc}".splitlines()[0]
