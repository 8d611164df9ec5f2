"""The machine cache heals itself: a cached native library that is empty, random, truncated or
another's is never loaded but rebuilt, with one line on stderr and the same answer; a read-only cache
is read; a process's scratch folder is removed when it exits."""

import json
import os
import shutil
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _run(cache, *args):
    env = {**os.environ, "WHEELIEKIT_CACHE": str(cache), "PYTHONPATH": ROOT,
           "WHEELIEKIT_NATIVE_OCP": "1"}  # the suite keeps the OCPs' kernels SX: these runs compile them
    return subprocess.run([sys.executable, "-m", "wheeliekit", *args], capture_output=True, text=True, env=env,
                          timeout=300)


def _libraries(cache, prefix):
    return sorted(p for p in (cache / next(d for d in os.listdir(cache) if d.startswith("casadi-"))).iterdir()
                  if p.name.startswith(prefix) and p.suffix == ".so")


def _damage(kind: str, library, other) -> None:
    data = library.read_bytes()
    if kind == "empty":
        library.write_bytes(b"")
    elif kind == "random":
        library.write_bytes(os.urandom(len(data)))
    elif kind == "truncated":  # half a library: mapping it would SIGBUS the process
        library.write_bytes(data[: len(data) // 2])
    elif kind == "foreign":  # a whole library of other code, under this one's name
        shutil.copyfile(other, library)
    elif kind == "foreign, sealed":  # ... with its own seal too: the key does not match
        shutil.copyfile(other, library)
        shutil.copyfile(f"{other}.seal", f"{library}.seal")
    elif kind == "seal lost":
        os.unlink(f"{library}.seal")


@pytest.fixture(scope="module")
def filled(tmp_path_factory):
    """A cache holding the lift-off's kernel and, as the foreign library, another problem's."""
    cache = tmp_path_factory.mktemp("cache")
    first = _run(cache, "liftoff", "--json")
    assert first.returncode == 0, first.stderr
    assert _run(cache, "tune", "--json").returncode == 0
    return cache, json.loads(first.stdout)["J"]


@pytest.mark.parametrize("kind", ["empty", "random", "truncated", "foreign", "foreign, sealed", "seal lost"])
def test_a_damaged_library_is_rebuilt_and_the_answer_is_the_same(filled, tmp_path, kind):
    source, J = filled
    cache = tmp_path / "cache"
    shutil.copytree(source, cache)
    (library,) = _libraries(cache, "liftoff-")
    (other,) = _libraries(cache, "gain_tuning-")
    whole = library.read_bytes()
    _damage(kind, library, other)
    run = _run(cache, "liftoff", "--json")
    assert run.returncode == 0, run.stderr[-800:]
    assert json.loads(run.stdout)["J"] == pytest.approx(J, rel=1e-9)
    said = [line for line in run.stderr.splitlines() if "rebuilding it" in line]
    assert len(said) == 1 and "liftoff" in said[0], run.stderr
    assert ("has no seal" if kind == "seal lost" else "is damaged") in said[0]
    assert library.read_bytes() == whole  # rebuilt: the same bytes as the first compile
    again = _run(cache, "liftoff", "--json")  # and trusted from then on
    assert again.returncode == 0 and "rebuilding" not in again.stderr and "compiling" not in again.stderr


def test_a_read_only_cache_is_read_and_nothing_is_written_to_it(tmp_path, monkeypatch):
    """The cache's folder cannot be written (monkeypatched: root writes anywhere): its sealed library is
    loaded without compiling, and a library it lacks is compiled into the process's scratch folder."""
    import casadi as ca

    from wheeliekit import machine_cache
    from wheeliekit.sim import codegen

    monkeypatch.setenv(machine_cache.CACHE_ENV, str(tmp_path))
    codegen.cache_dir.cache_clear()
    compiles = []
    monkeypatch.setattr(codegen, "announce", compiles.append)
    try:
        x = ca.SX.sym("x")
        tag = f"{os.getpid()}_{id(tmp_path)}"
        assert float(codegen.compiled(ca.Function(f"ro_{tag}", [x], [3 * x]))(2.0)) == 6.0
        assert len(compiles) == 1
        folder = codegen.cache_dir()
        before = sorted(os.listdir(folder))
        scratch = machine_cache.scratch("read-only-test")
        monkeypatch.setattr(machine_cache, "writable_folder", lambda kind: scratch)
        assert float(codegen.compiled(ca.Function(f"ro_{tag}", [x], [3 * x]))(2.0)) == 6.0
        assert len(compiles) == 1  # read, not recompiled
        assert float(codegen.compiled(ca.Function(f"ro2_{tag}", [x], [4 * x]))(2.0)) == 8.0
        assert len(compiles) == 2 and sorted(os.listdir(folder)) == before
        assert any(p.name.startswith(f"ro2_{tag}") for p in scratch.iterdir())
    finally:
        codegen.cache_dir.cache_clear()


def test_a_scratch_folder_is_removed_when_its_process_exits():
    code = "from wheeliekit import machine_cache; p = machine_cache.scratch('x'); (p / 'f').write_text('1'); print(p)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": ROOT})
    path = done.stdout.strip()
    assert done.returncode == 0 and path and not os.path.exists(path)
