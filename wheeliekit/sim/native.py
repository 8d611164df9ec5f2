"""Compile C sources with the system compiler at run time and load them with ctypes.

No Python extension is built: the sources (generated controllers, the appendix-C firmware) are
written to a per-process temporary folder, compiled to a shared library, and loaded. One library
per distinct source text and flags, kept for the life of the process; the folder is removed when
the process that made it exits.
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from functools import lru_cache
from pathlib import Path

STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")


def compiler() -> str:
    """$CC, else cc, else gcc."""
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        raise RuntimeError("no C compiler found (set CC): compiling C code needs one")
    return cc


@lru_cache(maxsize=None)
def _folder() -> Path:
    folder, owner = Path(tempfile.mkdtemp(prefix="wheeliekit-native-")), os.getpid()
    atexit.register(_remove, folder, owner)
    return folder


def _remove(folder: Path, owner: int) -> None:
    """Remove the folder at exit, in the process that made it only (not in forked children)."""
    if os.getpid() == owner:
        shutil.rmtree(folder, ignore_errors=True)


@contextlib.contextmanager
def _objects(files: dict[str, str], flags, extra):
    """Write ``files`` (name → text) to a temporary folder and compile each ``.c`` to ``NAME.o``;
    yields (folder, the compiler's messages per .c); RuntimeError with them when one fails."""
    with tempfile.TemporaryDirectory(dir=_folder()) as tmp:
        for name, text in files.items():
            Path(tmp, name).write_text(text, encoding="utf-8")
        messages = {}
        for name in (n for n in files if n.endswith(".c")):
            done = subprocess.run([compiler(), *flags, *extra, "-c", name, "-o", name + ".o"],
                                  cwd=tmp, capture_output=True, text=True)
            messages[name] = done.stderr
            if done.returncode != 0:
                raise RuntimeError(f"compiling {name} failed: {done.stderr.strip()[:2000]}")
        yield Path(tmp), messages


def compile_check(files: dict[str, str], flags=STRICT_FLAGS, extra=()) -> str:
    """Compile every ``.c`` of ``files`` (name → text, headers alongside) to an object file with the options
    ``flags`` and then ``extra``; return the compiler's messages; raise RuntimeError with them when it fails
    (warnings fail under -Werror)."""
    with _objects(files, flags, extra) as (_, messages):
        return "".join(messages.values())


def undefined_symbols(files: dict[str, str], flags=STRICT_FLAGS, extra=()) -> list[str]:
    """Symbols the objects of ``files`` (name → text), compiled with ``flags`` and ``extra`` as ``compile_check``
    does, need from outside (libc, libm…): empty for a bare-metal build."""
    nm = shutil.which("nm")
    if nm is None:
        raise RuntimeError("nm not found: cannot list undefined symbols")
    found = []
    with _objects(files, flags, extra) as (tmp, messages):
        for name in messages:
            out = subprocess.run([nm, "-u", name + ".o"], cwd=tmp, capture_output=True, text=True,
                                 check=True).stdout
            found += [line.split()[-1] for line in out.splitlines() if line.strip()]
    return found


def load(files: dict[str, str], flags=("-std=c99", "-O2"), libs=()) -> ctypes.CDLL:
    """Compile ``files`` (name → text) with the options ``flags`` into one shared library linked with ``libs``
    (e.g. -lm) and load it (cached per text, options and compiler)."""
    key = hashlib.sha256(repr((sorted(files.items()), flags, libs, compiler())).encode()).hexdigest()[:20]
    return _load(key, tuple(sorted(files.items())), tuple(flags), tuple(libs))


@lru_cache(maxsize=64)
def _load(key: str, files: tuple, flags: tuple, libs: tuple) -> ctypes.CDLL:
    folder = _folder() / key
    folder.mkdir(exist_ok=True)
    for name, text in files:
        (folder / name).write_text(text, encoding="utf-8")
    sources = [name for name, _ in files if name.endswith(".c")]
    library = folder / "lib.so"
    done = subprocess.run([compiler(), *flags, "-fPIC", "-shared", *sources, "-o", str(library), *libs],
                          cwd=folder, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"compiling {', '.join(sources)} failed: {done.stderr.strip()[:2000]}")
    return ctypes.CDLL(str(library))
