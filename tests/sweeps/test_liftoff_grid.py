"""Lift-off studies: one NLP per worker process, each point warm-started from the nearest solved one,
the same optimum as a cold solve."""

import json

import pytest

from wheeliekit.ocp import LiftoffProblem
from wheeliekit.params import preset
from wheeliekit.sweeps import liftoff_worker, load_spec, run_study
from wheeliekit.sweeps.results import results_frame

GRID_STUDY = """
[study]
name = "liftoff-grid"
plant = "wheelie"
task = "liftoff"
controllers = ["paper"]
chunk = 3
[[axes]]
name = "user.mass"
grid = { start = 60.0, stop = 110.0, num = 3 }
[[axes]]
name = "user.offset"
grid = { start = -0.02, stop = 0.10, num = 3 }
"""


@pytest.fixture
def spec(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text(GRID_STUDY)
    return load_spec(path)


@pytest.fixture(scope="module")
def cold():
    problem = LiftoffProblem()
    return {(m, o): problem.solve(preset().replace(**{"user.mass": m, "user.offset": o})).J
            for m in (60.0, 85.0, 110.0) for o in (-0.02, 0.04, 0.10)}


@pytest.fixture
def fresh(monkeypatch):
    """No problem built in this process yet; each construction is logged with its process id."""
    monkeypatch.setattr(liftoff_worker, "_PROBLEMS", {})
    monkeypatch.setattr(liftoff_worker, "_SOLVED", {})
    monkeypatch.setattr(liftoff_worker, "builds", 0)


def _check(frame, cold):
    assert len(frame) == 9 and (frame["status"] == "done").all() and frame["solver_success"].astype(bool).all()
    for _, row in frame.iterrows():
        assert row["J"] == pytest.approx(cold[(row["user.mass"], row["user.offset"])], rel=1e-6)
    assert (frame["solver_start"] == "warm").sum() >= 7  # the first point of each worker is cold


def test_one_worker_builds_the_problem_once_and_warm_starts(spec, tmp_path, cold, fresh):
    summary = run_study(spec, tmp_path / "one", workers=1)  # three chunks in this process
    assert summary.done == 9 and liftoff_worker.builds == 1
    frame, _ = results_frame(tmp_path / "one")
    _check(frame, cold)
    assert list(frame.sort_values("seq")["solver_start"]) == ["cold"] + ["warm"] * 8


def test_two_workers_inherit_the_problem_built_before_the_fork(spec, tmp_path, cold, fresh, monkeypatch):
    log = tmp_path / "builds.txt"
    original = LiftoffProblem.__init__

    def logged(self, *args, **kwargs):
        import os
        with open(log, "a") as f:
            f.write(json.dumps(os.getpid()) + "\n")
        original(self, *args, **kwargs)

    monkeypatch.setattr(LiftoffProblem, "__init__", logged)  # forked workers inherit the patch
    import os
    summary = run_study(spec, tmp_path / "two", workers=2)
    assert summary.done == 9
    assert log.read_text().split() == [str(os.getpid())]  # built once, by the coordinator's warm_up
    frame, _ = results_frame(tmp_path / "two")
    _check(frame, cold)


def test_the_nearest_solved_point_is_measured_in_the_box_of_swept_values(spec):
    recent = liftoff_worker._Recent(spec)
    assert recent.names == ["user.mass", "user.offset"]
    assert recent.nearest(recent.coord({"user.mass": 60.0, "user.offset": 0.0})) is None
    recent.add(recent.coord({"user.mass": 60.0, "user.offset": 0.10}), "a")  # 0 and 1 in the box
    recent.add(recent.coord({"user.mass": 85.0, "user.offset": -0.02}), "b")  # 0.5 and 0
    # 10 kg is a fifth of the mass range, 0.06 m half the offset range: b is nearer in the box
    assert recent.nearest(recent.coord({"user.mass": 75.0, "user.offset": 0.04})) == "b"
    for k in range(liftoff_worker.RECENT):
        recent.add(recent.coord({"user.mass": 110.0, "user.offset": 0.1}), k)
    assert len(recent.results) == liftoff_worker.RECENT and "a" not in recent.results


@pytest.mark.slow
def test_the_100_point_benchmark_study_converges_everywhere_with_cold_optima(tmp_path, fresh):
    path = tmp_path / "study.toml"  # the box of benchmarks/liftoff_grid_bench.py, 10 × 10
    path.write_text(GRID_STUDY.replace("num = 3", "num = 10").replace("chunk = 3\n", ""))
    summary = run_study(load_spec(path), tmp_path / "grid", workers=2)
    frame, _ = results_frame(tmp_path / "grid")
    assert summary.done == 100 and frame["solver_success"].astype(bool).all()
    problem = LiftoffProblem()
    for _, row in frame.iterrows():
        cold_J = problem.solve(preset().replace(**{"user.mass": row["user.mass"],
                                                   "user.offset": row["user.offset"]})).J
        assert row["J"] == pytest.approx(cold_J, rel=1e-6)
    assert (frame["solver_start"] == "warm").sum() >= 98
