"""A run reports where its time went (RunSummary.stages), consistently; a controller is designed once
per process, not once per chunk; the last chunks of a multi-worker run shrink. No timings asserted."""

import math

import pytest

from wheeliekit.control import balance_designs
from wheeliekit.sweeps import designs as design_cache, load_spec, run_study
from wheeliekit.sweeps.runner import _chunked
from wheeliekit.sweeps.store import Store

STUDY = """
[study]
name = "stages"
plant = "balance"
task = "scenario"
controllers = ["lqr"]
modes = ["indoor"]
scenario = "initial-tilt"
metrics = ["stable", "max_abs_theta3"]
chunk = 1
[[axes]]
name = "m4"
grid = { start = 70.0, stop = 110.0, num = 3 }
"""

COORDINATOR = ("warm_up_s", "pool_start_s", "wait_s", "commit_s", "shutdown_s", "other_s")
WORKERS = ("chunk_setup_s", "design_s", "compute_s")


@pytest.fixture
def spec(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text(STUDY)
    return load_spec(path)


@pytest.fixture
def designs(monkeypatch):
    """A fresh per-process design memo, and a count of the designs made in this process."""
    monkeypatch.setattr(design_cache, "CACHE", design_cache.DesignCache())
    calls = []
    real = balance_designs.design_balance

    def counted(*args, **kwargs):
        calls.append(args[:2])
        return real(*args, **kwargs)

    monkeypatch.setattr(balance_designs, "design_balance", counted)
    return calls


def _consistent(summary, workers: int):
    st = summary.stages
    assert set(COORDINATOR + WORKERS) | {"startup_s", "worker_s", "worker_cpu_s", "idle_s", "tail_s", "span_s",
                                         "chunks", "chunk_size", "workers_used"} <= set(st)
    assert all(v >= 0 for v in st.values())
    assert math.isclose(sum(st[k] for k in COORDINATOR), summary.wall_s, rel_tol=1e-9, abs_tol=1e-9)
    assert math.isclose(sum(st[k] for k in WORKERS), st["worker_s"], rel_tol=1e-9, abs_tol=1e-9)
    assert 1 <= st["workers_used"] <= workers and st["chunks"] >= 1
    assert st["tail_s"] <= st["span_s"] and st["idle_s"] <= st["workers_used"] * st["span_s"]
    d = summary.to_dict()
    assert {"total", "done", "failed", "skipped", "computed", "wall_s", "executor"} <= set(d) and d["stages"] == st


def _rows(out):
    store = Store(out)
    try:
        return [(r[0], r[3], r[4]) for r in store.rows()]  # point_id, status, metrics
    finally:
        store.close()


def test_one_worker_splits_its_time_and_designs_once_across_chunks(tmp_path, spec, designs):
    summary = run_study(spec, tmp_path / "one", workers=1)
    assert summary.done == summary.total == 3
    _consistent(summary, 1)
    assert summary.stages["chunks"] == 3  # 3 points, one per chunk (chunk = 1)
    assert designs == [("lqr", "indoor")]  # one design for the three chunks
    assert summary.stages["warm_up_s"] == summary.stages["pool_start_s"] == 0.0  # no pool


def test_two_workers_inherit_the_design_and_store_the_same_results(tmp_path, spec, designs):
    one = run_study(spec, tmp_path / "one", workers=1)
    design_cache.clear()
    designs.clear()
    two = run_study(spec, tmp_path / "two", workers=2)
    _consistent(two, 2)
    assert designs == [("lqr", "indoor")]  # in warm_up, before the fork
    assert two.stages["design_s"] == 0.0  # the workers designed nothing
    assert one.done == two.done == 3 and _rows(tmp_path / "one") == _rows(tmp_path / "two")


def test_the_last_chunks_shrink_only_for_several_workers_without_a_fixed_chunk():
    sizes = [len(c) for c in _chunked(iter(range(100)), 6, 100, 2, taper=True)]
    assert sum(sizes) == 100 and sizes == sorted(sizes, reverse=True) and max(sizes) == 6 and sizes[-1] == 1
    assert [len(c) for c in _chunked(iter(range(10)), 4, 10, 2, taper=False)] == [4, 4, 2]
    assert list(_chunked(iter(()), 4, 0, 2, taper=True)) == []
