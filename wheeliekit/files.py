"""Output files written whole or not at all.

Every file a command writes goes to a hidden temporary name beside it (``.<name>.<pid>.partial``),
is flushed to disk, and is renamed onto its name only when complete: a process killed while writing
leaves the previous file (or none) and at most a ``.partial`` leftover that no reader opens, never a
half-written file under the real name.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

PARTIAL_SUFFIX = ".partial"


def partial_path(path: str | Path) -> Path:
    """The temporary name ``path`` is written under before it is renamed into place."""
    path = Path(path)
    return path.with_name(f".{path.name}.{os.getpid()}{PARTIAL_SUFFIX}")


@contextlib.contextmanager
def replacing(path: str | Path) -> Iterator[Path]:
    """Yield the temporary path to write ``path``'s content to; when the block ends without an error,
    the file is flushed and renamed onto ``path`` (atomic on one file system); on an error it is removed
    and ``path`` is left as it was."""
    path = Path(path)
    partial = partial_path(path)
    try:
        yield partial
        with open(partial, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(partial, path)
    finally:
        partial.unlink(missing_ok=True)


def write_text(path: str | Path, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` in ``encoding`` whole or not at all (``replacing``); returns ``path``
    as a Path."""
    with replacing(path) as partial:
        partial.write_text(text, encoding=encoding)
    return Path(path)


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` whole or not at all (``replacing``); returns ``path`` as a Path."""
    with replacing(path) as partial:
        partial.write_bytes(data)
    return Path(path)
