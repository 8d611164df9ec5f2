"""Compile a CasADi Function to native code once per machine and load it.

The generated C source is hashed (with the compiler and its flags); the shared library is kept in
a content-addressed cache, so a second process — a sweep worker, the next command — loads it in
milliseconds instead of compiling again. Writes go to a temporary name and are renamed into place,
so concurrent processes never load a half-written library; each library is sealed
(``machine_cache.seal``: size, SHA-256 and the source key beside it) and loaded only when its seal
matches, so a damaged, truncated or foreign file is rebuilt (with one line on stderr) instead of
crashing the process that maps it. A read-only cache is read; a library it lacks is compiled into the
process's scratch folder. A load marks the library as used; each new compile removes the libraries
unused for ``MAX_AGE_DAYS`` and the leftovers of killed compiles.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from functools import lru_cache
from pathlib import Path

import casadi as ca

from wheeliekit import machine_cache
from wheeliekit.machine_cache import CACHE_ENV, MAX_AGE_DAYS  # noqa: F401 — the settings, named here too
from wheeliekit.sim.native import compiler

FLAGS = ("-O3", "-fno-math-errno", "-fno-semantic-interposition", "-fPIC", "-shared")
NATIVE_ENV = "WHEELIEKIT_NATIVE_OCP"  # "0": the optimal-control problems' kernels stay CasADi SX



def _say_compiling(name: str) -> None:
    """Tell stderr that the library ``name`` is being compiled for this machine (a first use takes seconds)."""
    sys.stderr.write(f"wheeliekit: compiling {name} for this machine (once; later runs load it)\n")


# called with a library's name just before it is compiled: a first use takes seconds, so it is said
announce = _say_compiling


def native_kernels() -> bool:
    """Whether optimal-control problems compile their kernels: a C compiler is found and
    $WHEELIEKIT_NATIVE_OCP is not "0"."""
    if os.environ.get(NATIVE_ENV, "1") == "0":
        return False
    try:
        compiler()
    except RuntimeError:
        return False
    return True


@lru_cache(maxsize=None)
def cache_dir() -> Path:
    """The machine cache's folder for this CasADi version (``machine_cache.folder``)."""
    return machine_cache.folder(f"casadi-{ca.__version__}")


def compiled(f: ca.Function) -> ca.Function:
    """``f`` as native code: generated, compiled (or found in the cache) and loaded."""
    return compiled_library(f.name(), [f])[0]


def _source(name: str, functions: list[ca.Function], flags: tuple[str, ...] = FLAGS) -> tuple[str, str]:
    """The C source of ``functions`` in one file and its key (the source, compiler and ``flags``)."""
    with tempfile.TemporaryDirectory() as tmp:
        gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        for f in functions:
            gen.add(f)
        gen.generate(tmp + os.sep)
        source = Path(tmp, f"{name}.c").read_text()
    return source, hashlib.sha256("\n".join([source, compiler(), *flags]).encode()).hexdigest()[:20]


def compiled_library(name: str, functions: list[ca.Function], flags: tuple[str, ...] = FLAGS) -> list[ca.Function]:
    """``functions`` (distinct names) generated into one C file, compiled with ``flags`` into one
    library (or found in the cache: keyed by the source, the compiler and the flags, and loaded only
    when its seal matches) and loaded; ``name`` names the file and the library (and the announcement
    of a compile). A cached library that is damaged, or that CasADi cannot load, is rebuilt."""
    source, key = _source(name, functions, flags)
    file_name = f"{name}-{key}.so"
    kind = f"casadi-{ca.__version__}"
    for place in dict.fromkeys((cache_dir(), machine_cache.writable_folder(kind))):
        library = place / file_name
        if not library.exists():
            continue
        if machine_cache.sealed(library, key):
            try:
                loaded = [ca.external(f.name(), str(library)) for f in functions]
            except RuntimeError:  # whole but not loadable here (a foreign build): rebuilt below
                loaded = None
            if loaded is not None:
                machine_cache.touch(library)
                return loaded
        why = "is damaged" if machine_cache.has_seal(library) else "has no seal (an older wheeliekit's)"
        sys.stderr.write(f"wheeliekit: the cached {name} library {library} {why}; rebuilding it\n")
        machine_cache.discard(library)
    library = _compile(name, source, key, machine_cache.writable_folder(kind) / file_name, flags)
    return [ca.external(f.name(), str(library)) for f in functions]


def _compile(name: str, source: str, key: str, library: Path, flags: tuple[str, ...]) -> Path:
    """Compile ``source`` into ``library`` (atomically, sealed for ``key``) and evict stale files. Each
    process builds in a folder of its own under the same file names, so that two processes compiling
    the same code make the same bytes (the compiler records the source's name)."""
    if announce is not None:
        announce(name)
    build = library.with_name(f".build-{library.stem}.{os.getpid()}")
    build.mkdir(exist_ok=True)
    try:
        c_file, built = build / f"{library.stem}.c", build / library.name
        c_file.write_text(source)
        done = subprocess.run([compiler(), *flags, str(c_file), "-o", str(built), "-lm"],
                              capture_output=True, text=True)
        if done.returncode != 0:
            raise RuntimeError(f"compiling {name} failed: {done.stderr.strip()[:500]}")
        machine_cache.seal(built, key, library)  # before it is in place: never a library without its seal
        os.replace(built, library)
    finally:
        shutil.rmtree(build, ignore_errors=True)
    evict(library.parent)
    return library


def evict(folder: Path, max_age_days: float = MAX_AGE_DAYS) -> list[Path]:
    """Remove the libraries of ``folder`` unused for ``max_age_days`` and any partial compile older
    than a day (a killed process's); return what was removed."""
    return machine_cache.evict(folder, (".so",), max_age_days)
