import subprocess
import sys
import time

SCRIPT = """
import sys, time
import casadi as ca
from wheeliekit.sim.codegen import compiled
x = ca.SX.sym("x", 8)
y = x
for k in range(200):  # enough code that the compilers overlap
    y = ca.sin(y + k) * ca.cos(ca.vertcat(y[1:], y[0]))
f = ca.Function("codegen_race_{tag}", [x], [ca.sum1(y) * {tag}.0])
time.sleep(max(0.0, float(sys.argv[1]) - time.time()))
print(float(compiled(f)(ca.DM.ones(8) * 0.5)))
"""


def test_processes_compiling_the_same_code_at_once_all_load_it(tmp_path):
    """Sweep workers compile the same batch code at the same moment: each writes its own files."""
    tag = int(time.time() * 1000) % 100000
    start = time.time() + 2.0
    env = {"WHEELIEKIT_CACHE": str(tmp_path)}
    import os
    procs = [subprocess.Popen([sys.executable, "-c", SCRIPT.format(tag=tag), str(start)],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              env={**os.environ, **env}) for _ in range(4)]
    results = [p.communicate(timeout=120) for p in procs]
    assert all(p.returncode == 0 for p in procs), [err[-300:] for _, err in results]
    assert len({out.strip() for out, _ in results}) == 1


def test_a_compile_evicts_libraries_unused_for_a_month_and_keeps_the_others(tmp_path, monkeypatch):
    import os

    import casadi as ca

    from wheeliekit.sim import codegen
    monkeypatch.setenv(codegen.CACHE_ENV, str(tmp_path))
    codegen.cache_dir.cache_clear()
    try:
        folder = codegen.cache_dir()
        month = time.time() - 31 * 86400.0
        old, recent, partial = folder / "old-0.so", folder / "recent-0.so", folder / "x-1.123.so.part"
        for path in (old, recent, partial):
            path.write_text("")
        os.utime(old, (month, month))
        os.utime(partial, (time.time() - 2 * 86400.0,) * 2)
        x = ca.SX.sym("x")
        f = codegen.compiled(ca.Function(f"evict_{os.getpid()}_{int(time.time() * 1e6)}", [x], [2 * x]))
        assert float(f(3.0)) == 6.0
        assert not old.exists() and not partial.exists() and recent.exists()
    finally:
        codegen.cache_dir.cache_clear()
