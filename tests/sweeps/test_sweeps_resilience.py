"""A study survives what goes wrong around it: a killed worker, a chunk that kills every worker, a lost
Dask scheduler, a second coordinator, Ctrl-C and SIGTERM; and a huge sampled study streams its points."""

import hashlib
import itertools
import json
import os
import re
import shlex
import signal
import socket
import sqlite3
import subprocess
import sys
import time
import tracemalloc

import numpy as np
import pandas as pd
import pytest
from scipy.stats import qmc

from wheeliekit.cli import main
from wheeliekit.errors import ConfigError, RunInterrupted
from wheeliekit.sweeps import count_points, executors, expand, load_spec, run_study, store as store_module, study_status
from wheeliekit.sweeps.points import _samples
from wheeliekit.sweeps.results import results_frame
from wheeliekit.sweeps.spec import StudySpec
from wheeliekit.sweeps.store import Heartbeat, Store
from wheeliekit.sweeps.worker import evaluate_chunk

CLI = [sys.executable, "-m", "wheeliekit", "sweep", "run"]

# These tests stop a run midway, so its points must take time: push-50N runs point by point on the
# exact simulator (~0.2 s a point); initial-tilt would go through the batch simulator, where the 24
# points finish (≈ 50 pt/s) before a worker can be killed or a second coordinator started.
BALANCE_STUDY = """
[study]
name = "tilt"
plant = "balance"
task = "scenario"
controllers = ["lqr", "pi"]
modes = ["indoor"]
scenario = "push-50N"
metrics = ["stable", "max_abs_theta3"]
chunk = 3
[[axes]]
name = "m4"
grid = { start = 60.0, stop = 120.0, num = 6 }
[[axes]]
name = "l4"
values = [0.3, 0.4]
"""
BALANCE_POINTS = 2 * 6 * 2
LONG_M4_POINTS = 30  # the interrupted run's m4 grid

TORQUE_STUDY = """
[study]
name = "torque-grid"
plant = "wheelie"
task = "liftoff-torque"
controllers = ["paper"]
chunk = 4
[[axes]]
name = "user.stature"
grid = { start = 1.6, stop = 1.9, num = 7 }
[[axes]]
name = "user.offset"
values = [-0.05, 0.0, 0.05, 0.1]
"""


def write(tmp_path, text, name="study.toml"):
    f = tmp_path / name
    f.write_text(text)
    return f


def comparable(out):
    frame, _ = results_frame(out)
    return frame[[c for c in frame.columns if not c.startswith("run_")]]


def committed(out) -> int:
    try:
        with sqlite3.connect(out / "study.sqlite", timeout=5) as db:
            return db.execute("SELECT COUNT(*) FROM results").fetchone()[0]
    except sqlite3.OperationalError:  # not created yet
        return 0


def _default_sigint():
    """In the child before exec: SIGINT's default disposition. An ignored SIGINT is inherited across
    exec — a test run started in the background by a shell (`&`) ignores it, and so would the run."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def wait_for_points(out, n, proc, timeout=120):
    """Wait until ``n`` points are committed in ``out`` while ``proc`` runs."""
    deadline = time.time() + timeout
    while time.time() < deadline and proc.poll() is None:
        if (out / "study.sqlite").exists() and committed(out) >= n:
            return True
        time.sleep(0.1)
    return False


def stop(*procs):
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
        p.wait()


# 1. Local workers that die --------------------------------------------------------------------------

def test_a_killed_worker_costs_a_retry_and_the_study_equals_an_uninterrupted_run(tmp_path):
    psutil = pytest.importorskip("psutil")
    spec_file = write(tmp_path, BALANCE_STUDY)
    out = tmp_path / "killed"
    proc = subprocess.Popen(CLI + [str(spec_file), "--out", str(out), "--workers", "2"], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        assert wait_for_points(out, 3, proc)
        workers = psutil.Process(proc.pid).children()
        assert len(workers) == 2 and committed(out) < BALANCE_POINTS
        os.kill(workers[0].pid, signal.SIGKILL)
        _, err = proc.communicate(timeout=120)
    finally:
        stop(proc)
    assert proc.returncode == 0, err
    assert "a worker process died" in err and "Traceback" not in err
    run_study(load_spec(spec_file), tmp_path / "clean", workers=2)
    pd.testing.assert_frame_equal(comparable(out), comparable(tmp_path / "clean"))


def _poisoned_evaluate_chunk(spec_json, points):
    """evaluate_chunk, but the chunk holding point $POISON_POINT kills its worker process."""
    if any(p["point_id"] == os.environ.get("POISON_POINT") for p in points):
        os.kill(os.getpid(), signal.SIGKILL)
    return evaluate_chunk(spec_json, points)


def test_a_chunk_that_kills_every_worker_is_stored_failed_and_the_rest_done(tmp_path, monkeypatch, capfd,
                                                                            caplog):
    spec = load_spec(write(tmp_path, TORQUE_STUDY))
    run_study(spec, tmp_path / "clean", workers=1)  # before the patch: one worker runs in this process
    points = list(expand(spec))
    poisoned = {p.point_id for p in points[8:12]}  # chunk = 4: the third chunk holds points[9]
    monkeypatch.setenv("POISON_POINT", points[9].point_id)
    monkeypatch.setattr(executors, "evaluate_chunk", _poisoned_evaluate_chunk)
    summary = run_study(spec, tmp_path / "poisoned", workers=2)
    assert (summary.done, summary.failed) == (len(points) - 4, 4)
    frame, clean = comparable(tmp_path / "poisoned"), comparable(tmp_path / "clean")
    failed = frame[frame["status"] == "failed"]
    assert set(failed["point_id"]) == poisoned
    assert (failed["error"] == "worker process died (attempt 3 of 3)").all()
    done = frame["status"] == "done"
    pd.testing.assert_frame_equal(frame[done].reset_index(drop=True),
                                  clean[clean["point_id"].isin(frame["point_id"][done])].reset_index(drop=True))
    assert "a worker process died" in caplog.text and "Traceback" not in capfd.readouterr().err


# 2. A lost Dask scheduler ---------------------------------------------------------------------------

def test_a_lost_dask_scheduler_ends_the_run_in_one_line_and_resume_completes_it(tmp_path):
    pytest.importorskip("distributed")
    spec_file = write(tmp_path, BALANCE_STUDY)
    out, address_file = tmp_path / "dask", tmp_path / "scheduler.json"
    quiet = dict(start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    scheduler = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                  "--port", "0", "--no-dashboard", "--scheduler-file", str(address_file)], **quiet)
    procs = [scheduler]
    try:
        procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", "--scheduler-file",
                                       str(address_file), "--host", "127.0.0.1", "--nworkers", "1",
                                       "--nthreads", "1", "--no-dashboard"], **quiet))
        deadline, address = time.time() + 30, None
        while address is None and time.time() < deadline:
            try:
                address = json.loads(address_file.read_text())["address"]
            except (OSError, ValueError, KeyError):  # not written (whole) yet
                time.sleep(0.1)
        assert address.startswith("tcp://127.0.0.1:")
        run = subprocess.Popen(CLI + [str(spec_file), "--out", str(out), "--scheduler", address],
                               start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        procs.append(run)
        assert wait_for_points(out, 3, run)
        os.killpg(scheduler.pid, signal.SIGKILL)
        _, err = run.communicate(timeout=60)
    finally:
        stop(*procs)
    partial = committed(out)
    assert 3 <= partial < BALANCE_POINTS, partial
    lines = err.strip().splitlines()
    errors = [line for line in lines if line.startswith("wheeliekit: error:")]
    assert run.returncode == RunInterrupted.exit_code == 1, err
    assert len(errors) == 1 and errors[0] == lines[-1], err
    assert f"lost the Dask scheduler at {address}" in errors[0]
    assert f"{partial} of {BALANCE_POINTS} points are committed" in errors[0]
    assert "resume with: wheeliekit sweep run " in errors[0] and errors[0].endswith(f" --out {out} --resume")
    assert "Traceback" not in err and "distributed" not in err and len(lines) <= 3, err
    summary = run_study(load_spec(spec_file), out, workers=2, resume=True)
    assert summary.skipped == partial and summary.done == summary.total == BALANCE_POINTS


# 3. One coordinator per study -----------------------------------------------------------------------

def test_a_second_coordinator_is_refused_and_a_killed_ones_lock_blocks_nothing(tmp_path, capsys):
    psutil = pytest.importorskip("psutil")
    spec_file = write(tmp_path, BALANCE_STUDY)
    out = tmp_path / "o"
    first = subprocess.Popen(CLI + [str(spec_file), "--out", str(out), "--workers", "1"], start_new_session=True,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        assert wait_for_points(out, 1, first)
        code = main(["sweep", "run", str(spec_file), "--out", str(out), "--resume", "--workers", "1"])
        err = capsys.readouterr().err
        running = study_status(out)["running"]  # status names the live coordinator
        with sqlite3.connect(out / "study.sqlite") as db:
            holder = db.execute("SELECT host, pid FROM lock").fetchone()
        os.killpg(first.pid, signal.SIGKILL)
        while psutil.Process(first.pid).status() != psutil.STATUS_ZOMBIE:  # dead, not reaped yet
            time.sleep(0.05)
        summary = run_study(load_spec(spec_file), out, workers=2, resume=True)  # at once: no waiting
    finally:
        stop(first)
    assert code == 2
    errors = [line for line in err.splitlines() if line.startswith("wheeliekit: error:")]
    assert len(errors) == 1 and "being run by another coordinator" in errors[0], err
    assert f"host {socket.gethostname()}, pid {first.pid}, since " in errors[0]
    assert holder == (socket.gethostname(), first.pid)  # the refused one took nothing
    assert running["host"] == socket.gethostname() and running["pid"] == first.pid
    assert study_status(out)["running"] is None  # finished: nobody runs it
    assert summary.skipped >= 1 and summary.done == summary.total == BALANCE_POINTS
    with sqlite3.connect(out / "study.sqlite") as db:
        assert db.execute("SELECT COUNT(*) FROM lock").fetchone()[0] == 0  # released at the end


def test_lock_liveness_other_host_by_heartbeat_same_host_by_process(tmp_path, monkeypatch):
    psutil = pytest.importorskip("psutil")
    store = Store(tmp_path)
    now, me, host = time.time(), os.getpid(), socket.gethostname()
    born = psutil.Process(me).create_time()

    def hold(**row):
        with store.db:
            store.db.execute("INSERT OR REPLACE INTO lock VALUES (1, :host, :pid, :born, :started, :heartbeat)",
                             {"host": host, "pid": me, "born": born, "started": now, "heartbeat": now, **row})

    hold(host="elsewhere", pid=4321)
    with pytest.raises(ConfigError, match="host elsewhere, pid 4321"):
        store.lock()
    hold(born=born - 100.0)  # our pid, but born earlier: a dead coordinator's pid reused
    assert store.holder() is None
    hold()
    assert store.holder()["pid"] == me
    hold(host="elsewhere", pid=4321, heartbeat=now - 2 * store_module.STALE_S)
    mine = store.lock()
    monkeypatch.setattr(store_module, "HEARTBEAT_S", 0.05)
    beat = Heartbeat(store, mine)
    beat.start()
    time.sleep(0.5)
    beat.stop()
    (heartbeat,) = store.db.execute("SELECT heartbeat FROM lock").fetchone()
    assert heartbeat > mine["heartbeat"]
    store.unlock(mine)
    assert store.db.execute("SELECT COUNT(*) FROM lock").fetchone()[0] == 0
    store.close()


# 4. Interrupts --------------------------------------------------------------------------------------

INTERRUPTED = re.compile(r"^wheeliekit: interrupted \((SIGINT|SIGTERM)\): (\d+) of (\d+) points are kept in (.+); "
                         r"resume with: (wheeliekit sweep run .+)$")


@pytest.mark.parametrize("signum, code, to_group", [(signal.SIGINT, 130, True), (signal.SIGTERM, 143, False)],
                         ids=["sigint-to-the-group", "sigterm-to-the-coordinator"])
def test_an_interrupted_run_keeps_its_points_says_so_in_one_line_and_its_command_resumes(tmp_path, signum, code,
                                                                                       to_group):
    """Ctrl-C reaches the whole process group, the workers too; SIGTERM here the coordinator alone."""
    psutil = pytest.importorskip("psutil")
    # 120 points, not the 24 of the other tests: on a quiet machine 24 finished (10 pt/s) between the
    # third committed point and the signal
    spec_file = write(tmp_path, BALANCE_STUDY.replace("num = 6", f"num = {LONG_M4_POINTS}"))
    out = tmp_path / "study out"  # a space: the printed command quotes it
    proc = subprocess.Popen(CLI + [str(spec_file), "--out", str(out), "--workers", "2"], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, preexec_fn=_default_sigint)
    try:
        assert wait_for_points(out, 3, proc)
        workers = psutil.Process(proc.pid).children()
        (os.killpg if to_group else os.kill)(proc.pid, signum)
        _, err = proc.communicate(timeout=60)
    finally:
        stop(proc)
    kept = committed(out)
    assert proc.returncode == code, err
    lines = [x for x in err.splitlines() if not x.startswith("wheeliekit: sweep run: ")]  # progress lines
    assert len(lines) == 1, err
    match = INTERRUPTED.match(lines[0])
    assert match, lines[0]
    total = BALANCE_POINTS // 6 * LONG_M4_POINTS
    assert (match[1], int(match[2]), int(match[3]), match[4]) == (signum.name, kept, total, str(out))
    assert 3 <= kept < total  # stopped mid-run, every finished point still in the store
    assert psutil.wait_procs(workers, timeout=30)[1] == []  # the coordinator took its workers with it
    command = shlex.split(match[5])
    assert command == ["wheeliekit", "sweep", "run", str(spec_file), "--out", str(out), "--workers", "2", "--resume"]
    resumed = subprocess.run([sys.executable, "-m", *command], capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    status = study_status(out)
    assert status["done"] + status["failed"] == status["total"] == total and status["running"] is None
    assert (out / "results.html").exists()


# 5. Streaming samples -------------------------------------------------------------------------------

def sampled(method, n):
    return StudySpec.model_validate({
        "name": "s", "plant": "wheelie", "task": "liftoff-torque",
        "axes": [{"name": "user.offset", "values": [0.0, 0.05]}],
        "sampling": {"method": method, "n": n, "seed": 7,
                     "ranges": {"user.mass": [55.0, 100.0], "user.stature": [1.6, 1.9]}}})


def one_shot_samples(spec):
    """The samples as drawn before streaming: all n at once."""
    s = spec.sampling
    names = list(s.ranges)
    if s.method == "random":
        unit = np.random.default_rng(s.seed).random((s.n, len(names)))
    elif s.method == "lhs":
        unit = qmc.LatinHypercube(d=len(names), seed=s.seed).random(s.n)
    else:
        unit = qmc.Sobol(d=len(names), scramble=True, seed=s.seed).random(s.n)
    values = qmc.scale(unit, [s.ranges[n][0] for n in names], [s.ranges[n][1] for n in names])
    return [{n: round(float(v), 12) for n, v in zip(names, row)} for row in values]


# sha256 of the concatenated point ids of sampled(method, 5000), from the one-shot implementation
IDS_BEFORE_STREAMING = {"random": "bcd322a12f4b753f", "sobol": "5ee13a0c2c5fc8d8", "lhs": "29100feb4aa90f77"}


@pytest.mark.filterwarnings("ignore:The balance properties of Sobol")
@pytest.mark.parametrize("method", ["random", "sobol", "lhs"])
def test_streamed_samples_and_ids_equal_the_one_shot_draw(method):
    spec = sampled(method, 5000)  # more than one block of 4096
    assert list(_samples(spec)) == one_shot_samples(spec)
    points = list(expand(spec))
    assert len(points) == count_points(spec) == 2 * 5000
    assert [p.inputs["user.mass"] for p in points[5000:]] == [p.inputs["user.mass"] for p in points[:5000]]
    ids = hashlib.sha256("".join(p.point_id for p in points).encode()).hexdigest()[:16]
    assert ids == IDS_BEFORE_STREAMING[method]


@pytest.mark.filterwarnings("ignore:The balance properties of Sobol")
def test_a_ten_million_point_sobol_study_streams_its_first_points():
    spec = sampled("sobol", 10_000_000)
    assert count_points(spec) == 2 * 10_000_000
    tracemalloc.start()
    try:
        start = time.perf_counter()
        first = list(itertools.islice(expand(spec), 10_000))
        elapsed = time.perf_counter() - start
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert first[0].inputs == {"controller": "lqr", "scenario": None, "user.offset": 0.0,
                               **one_shot_samples(sampled("sobol", 1))[0]}
    assert elapsed < 10.0 and peak < 100e6, (elapsed, peak)


def test_a_chunk_dask_gave_up_on_is_stored_failed_and_the_others_pass_through():
    """KilledWorker (the chunk's workers died as often as the scheduler allows) → failed points,
    not the end of the run; a finished chunk's results are returned unchanged."""
    distributed = pytest.importorskip("distributed")
    from types import SimpleNamespace

    class Future:
        def __init__(self, value=None, error=None):
            self.value, self.error = value, error

        def result(self):
            if self.error:
                raise self.error
            return self.value

    chunk = [{"point_id": "a", "inputs": {}}, {"point_id": "b", "inputs": {}}]
    killed = distributed.KilledWorker("evaluate_chunk-1", SimpleNamespace(address="tcp://10.0.0.7:4000"), 3)
    failed = executors.dask_result(Future(error=killed), chunk)
    assert [r["point_id"] for r in failed] == ["a", "b"] and {r["status"] for r in failed} == {"failed"}
    assert failed[0]["error"] == "Dask workers died running this chunk (KilledWorker; the last was tcp://10.0.0.7:4000)"
    done = [{"point_id": "a", "status": "done"}]
    assert executors.dask_result(Future(value=done), chunk) is done
    with pytest.raises(OSError):  # a lost scheduler still ends the run (RunInterrupted upstream)
        executors.dask_result(Future(error=OSError("connection lost")), chunk)


def test_a_pool_that_misses_its_dead_worker_is_found_stuck_and_a_slow_live_one_is_waited_for(monkeypatch):
    """CPython 3.11 can leave a killed worker's futures pending for ever; _wait reports that pool
    stuck after two checks, and keeps waiting while the workers live."""
    import concurrent.futures
    import threading
    from types import SimpleNamespace

    monkeypatch.setattr(executors, "WATCH_S", 0.05)
    never = concurrent.futures.Future()
    dead_pool = SimpleNamespace(_processes={1: SimpleNamespace(exitcode=-9)})
    assert executors._wait(dead_pool, {never}, concurrent.futures.FIRST_COMPLETED) == (set(), True)
    slow = concurrent.futures.Future()
    threading.Timer(0.3, slow.set_result, args=([],)).start()
    live_pool = SimpleNamespace(_processes={1: SimpleNamespace(exitcode=None)})
    assert executors._wait(live_pool, {slow}, concurrent.futures.ALL_COMPLETED) == ({slow}, False)
