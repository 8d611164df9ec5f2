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
import tempfile
from functools import lru_cache
from pathlib import Path

import casadi as ca

from wheeliekit import machine_cache
from wheeliekit.machine_cache import CACHE_ENV, MAX_AGE_DAYS  # noqa: F401 — the settings, named here too
from wheeliekit.sim.native import compiler

FLAGS = ("-O3", "-fno-math-errno", "-fno-semantic-interposition", "-fPIC", "-shared")


@lru_cache(maxsize=None)
def cache_dir() -> Path:
    """The machine cache's folder for this CasADi version (``machine_cache.folder``)."""
    return machine_cache.folder(f"casadi-{ca.__version__}")


def compiled(f: ca.Function) -> ca.Function:
    """``f`` as native code: generated, compiled (or found in the cache) and loaded."""
    name = f.name()
    with tempfile.TemporaryDirectory() as tmp:
        gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        gen.add(f)
        gen.generate(tmp + os.sep)
        source = Path(tmp, f"{name}.c").read_text()
    cc = compiler()
    key = hashlib.sha256("\n".join([source, cc, *FLAGS]).encode()).hexdigest()[:20]
    folder = cache_dir()
    library = folder / f"{name}-{key}.so"
    if not library.exists():
        stem = folder / f"{name}-{key}.{os.getpid()}"
        c_file, partial = Path(f"{stem}.c"), Path(f"{stem}.so.part")  # per process (with_suffix
        # would drop the pid, and two workers compiling the same code would share one file)
        c_file.write_text(source)
        done = subprocess.run([cc, *FLAGS, str(c_file), "-o", str(partial), "-lm"],
                              capture_output=True, text=True)
        c_file.unlink(missing_ok=True)
        if done.returncode != 0:
            partial.unlink(missing_ok=True)
            raise RuntimeError(f"compiling {name} failed: {done.stderr.strip()[:500]}")
        os.replace(partial, library)
        evict(folder)
    else:
        machine_cache.touch(library)
    return ca.external(name, str(library))


def evict(folder: Path, max_age_days: float = MAX_AGE_DAYS) -> list[Path]:
    """Remove the libraries of ``folder`` unused for ``max_age_days`` and any partial compile older
    than a day (a killed process's); return what was removed."""
    return machine_cache.evict(folder, (".so",), max_age_days)
