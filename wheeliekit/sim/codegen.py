"""Compile a CasADi Function to native code once per machine and load it.

The generated C source is hashed (with the compiler and its flags); the shared library is kept in
a content-addressed cache, so a second process — a sweep worker, the next command — loads it in
milliseconds instead of compiling again. Writes go to a temporary name and are renamed into place,
so concurrent processes never load a half-written library. A load marks the library as used; each
new compile removes the libraries unused for ``MAX_AGE_DAYS`` and the leftovers of killed compiles.
"""

from __future__ import annotations

import hashlib
import os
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


def _source(name: str, functions: list[ca.Function], flags: tuple[str, ...] = FLAGS) -> tuple[str, Path]:
    """The C source of ``functions`` in one file and the cached library it compiles to with ``flags``."""
    with tempfile.TemporaryDirectory() as tmp:
        gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        for f in functions:
            gen.add(f)
        gen.generate(tmp + os.sep)
        source = Path(tmp, f"{name}.c").read_text()
    key = hashlib.sha256("\n".join([source, compiler(), *flags]).encode()).hexdigest()[:20]
    return source, cache_dir() / f"{name}-{key}.so"


def compiled_library(name: str, functions: list[ca.Function], flags: tuple[str, ...] = FLAGS) -> list[ca.Function]:
    """``functions`` (distinct names) generated into one C file, compiled with ``flags`` into one
    library (or found in the cache: keyed by the source, the compiler and the flags) and loaded; ``name``
    names the file and the library (and the announcement of a compile)."""
    source, library = _source(name, functions, flags)
    folder = library.parent
    if not library.exists():
        if announce is not None:
            announce(name)
        stem = library.with_name(f"{library.stem}.{os.getpid()}")
        c_file, partial = Path(f"{stem}.c"), Path(f"{stem}.so.part")  # per process: two workers
        # compiling the same code never share a file
        c_file.write_text(source)
        done = subprocess.run([compiler(), *flags, str(c_file), "-o", str(partial), "-lm"],
                              capture_output=True, text=True)
        c_file.unlink(missing_ok=True)
        if done.returncode != 0:
            partial.unlink(missing_ok=True)
            raise RuntimeError(f"compiling {name} failed: {done.stderr.strip()[:500]}")
        os.replace(partial, library)
        evict(folder)
    else:
        machine_cache.touch(library)
    return [ca.external(f.name(), str(library)) for f in functions]


def evict(folder: Path, max_age_days: float = MAX_AGE_DAYS) -> list[Path]:
    """Remove the libraries of ``folder`` unused for ``max_age_days`` and any partial compile older
    than a day (a killed process's); return what was removed."""
    return machine_cache.evict(folder, (".so",), max_age_days)
