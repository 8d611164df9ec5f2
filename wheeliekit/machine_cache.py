"""The machine's cache folder: compiled work kept between processes (native libraries, LMI problems).

Everything here is derived data — it can be removed at any time and is rebuilt on the next use. The
folder is $WHEELIEKIT_CACHE, else $XDG_CACHE_HOME/wheeliekit (~/.cache/wheeliekit), with one
subfolder per producer and version (``casadi-3.7.2``, ``cvxpy-1.9.4``) so that an upgrade never loads
what an older version wrote. Writes go to a per-process temporary name and are renamed into place,
so concurrent processes never read a half-written file.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

CACHE_ENV = "WHEELIEKIT_CACHE"  # overrides the cache folder
MAX_AGE_DAYS = 30  # a cached file unused this long is removed by the next write of its kind
PARTIAL_AGE_DAYS = 1.0  # a temporary file this old is a killed process's leftover


def folder(kind: str) -> Path:
    """The cache subfolder ``kind`` (e.g. ``"casadi-3.7.2"``), created if needed; a fresh temporary
    folder when the machine's cache cannot be written (read-only home)."""
    base = os.environ.get(CACHE_ENV)
    if base is None:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "wheeliekit"
    path = Path(base) / kind
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".probe-{os.getpid()}"
        probe.write_text("")
        probe.unlink()
        return path
    except OSError:
        return Path(tempfile.mkdtemp(prefix=f"wheeliekit-{kind}-"))


def write_atomically(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a per-process temporary file renamed into place; an
    unwritable cache is not an error (the work is simply redone next time)."""
    partial = path.with_name(f"{path.name}.{os.getpid()}.part")
    try:
        partial.write_bytes(data)
        os.replace(partial, path)
    except OSError:
        partial.unlink(missing_ok=True)


def touch(path: Path) -> None:
    """Mark the cached file ``path`` as used: its modification time becomes now, which
    keeps it from eviction; a missing or unwritable file is not an error."""
    try:
        os.utime(path)
    except OSError:
        pass


def evict(path: Path, suffixes: tuple[str, ...], max_age_days: float = MAX_AGE_DAYS) -> list[Path]:
    """Remove the files of folder ``path`` ending in one of ``suffixes`` unused for ``max_age_days``,
    and temporary files (``.part``, ``.c``) older than a day; return what was removed."""
    now, removed = time.time(), []
    for item in path.iterdir():
        limit = max_age_days if item.suffix in suffixes else PARTIAL_AGE_DAYS
        try:
            if item.suffix in (*suffixes, ".part", ".c") and now - item.stat().st_mtime > limit * 86400.0:
                item.unlink()
                removed.append(item)
        except OSError:  # removed by another process meanwhile
            continue
    return removed
