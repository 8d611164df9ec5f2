"""The machine's cache folder: compiled work kept between processes (native libraries, LMI problems).

Everything here is derived data — it can be removed at any time and is rebuilt on the next use. The
folder is $WHEELIEKIT_CACHE, else $XDG_CACHE_HOME/wheeliekit (~/.cache/wheeliekit), with one
subfolder per producer and version (``casadi-3.7.2``, ``cvxpy-1.9.4``) so that an upgrade never loads
what an older version wrote. Writes go to a per-process temporary name and are renamed into place,
so concurrent processes never read a half-written file. A cache that can be read but not written (a
shared, read-only one) is still read; what a process must write then goes to a scratch folder of its
own (``scratch``), removed when it exits. A cached file carries a seal beside it (``seal``: its size
and SHA-256, and the key it was made for) and is used only when the seal matches (``sealed``): a
truncated, damaged or foreign file is never loaded, but rebuilt.
"""

from __future__ import annotations

import atexit
import hashlib
import json
import os
import shutil
import tempfile
import time
from functools import lru_cache
from pathlib import Path

from wheeliekit import files

CACHE_ENV = "WHEELIEKIT_CACHE"  # overrides the cache folder
MAX_AGE_DAYS = 30  # a cached file unused this long is removed by the next write of its kind
PARTIAL_AGE_DAYS = 1.0  # a temporary file this old is a killed process's leftover
SEAL_SUFFIX = ".seal"
LEFTOVERS = (".part", ".partial", ".c")  # what a killed write or compile leaves behind  # beside a cached file: {"size", "sha256", "key"} of what was written


def folder(kind: str) -> Path:
    """The cache subfolder ``kind`` (e.g. ``"casadi-3.7.2"``), created if needed; when it cannot be
    made or read, the process's ``scratch`` folder. A folder that exists and can be read is returned
    even when it cannot be written (``writable_folder`` says where to write)."""
    base = os.environ.get(CACHE_ENV)
    if base is None:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "wheeliekit"
    path = Path(base) / kind
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        pass
    if path.is_dir() and os.access(path, os.R_OK | os.X_OK):
        return path
    return scratch(kind)


def writable_folder(kind: str) -> Path:
    """Where to write the cache subfolder ``kind``'s new files: the folder itself when a probe file can
    be written there, else the process's ``scratch`` folder."""
    path = folder(kind)
    probe = path / f".probe-{os.getpid()}"
    try:
        probe.write_text("")
        probe.unlink()
        return path
    except OSError:
        return scratch(kind)


@lru_cache(maxsize=None)
def scratch(kind: str) -> Path:
    """A temporary folder of this process for ``kind``, removed when the process exits."""
    path, owner = Path(tempfile.mkdtemp(prefix=f"wheeliekit-{kind}-")), os.getpid()
    atexit.register(_remove, path, owner)
    return path


def _remove(path: Path, owner: int) -> None:
    if os.getpid() == owner:  # not a forked child's exit
        shutil.rmtree(path, ignore_errors=True)


def digest(path: Path) -> str:
    """The SHA-256 of the file ``path`` (hex)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def seal(path: Path, key: str, place: Path | None = None) -> None:
    """Write the seal of the file ``path`` (made for ``key``), atomically, beside ``place`` — where the
    file will be cached (default: ``path`` itself)."""
    place = path if place is None else place
    data = {"size": path.stat().st_size, "sha256": digest(path), "key": key}
    write_atomically(place.with_name(place.name + SEAL_SUFFIX), json.dumps(data).encode())


def has_seal(path: Path) -> bool:
    """Whether the cached file ``path`` has a seal at all (a file an older version wrote has none)."""
    return path.with_name(path.name + SEAL_SUFFIX).exists()


def sealed(path: Path, key: str) -> bool:
    """Whether the cached file ``path`` is whole and the one made for ``key``: its seal exists, names
    ``key``, and gives its size and SHA-256 (read in full: nothing is mapped before it matches)."""
    try:
        data = json.loads(path.with_name(path.name + SEAL_SUFFIX).read_text())
        return (data.get("key") == key and data.get("size") == path.stat().st_size
                and data.get("sha256") == digest(path))
    except (OSError, ValueError, AttributeError):
        return False


def discard(path: Path) -> None:
    """Remove the cached file ``path`` and its seal (a file another process removed first is not an
    error, nor is a cache that cannot be written)."""
    for item in (path, path.with_name(path.name + SEAL_SUFFIX)):
        try:
            item.unlink(missing_ok=True)
        except OSError:
            pass


def write_atomically(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` whole or not at all (``files.write_bytes``); an unwritable cache is
    not an error (the work is simply redone next time)."""
    try:
        files.write_bytes(path, data)
    except OSError:
        pass


def touch(path: Path) -> None:
    """Mark the cached file ``path`` as used: its modification time becomes now, which
    keeps it from eviction; a missing or unwritable file is not an error."""
    try:
        os.utime(path)
    except OSError:
        pass


def evict(path: Path, suffixes: tuple[str, ...], max_age_days: float = MAX_AGE_DAYS) -> list[Path]:
    """Remove the files of folder ``path`` ending in one of ``suffixes`` unused for ``max_age_days``
    (with their seals), and temporary files (LEFTOVERS, a compile's ``.build-*`` folder) older
    than a day; return what was removed."""
    now, removed = time.time(), []
    for item in path.iterdir():
        limit = max_age_days if item.suffix in suffixes else PARTIAL_AGE_DAYS
        try:
            if item.name.startswith(".build-") and now - item.stat().st_mtime > PARTIAL_AGE_DAYS * 86400.0:
                shutil.rmtree(item, ignore_errors=True)  # a killed compile's folder
                removed.append(item)
            elif item.suffix in (*suffixes, *LEFTOVERS) and now - item.stat().st_mtime > limit * 86400.0:
                discard(item)
                removed.append(item)
        except OSError:  # removed by another process meanwhile
            continue
    return removed
