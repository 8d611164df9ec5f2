"""Run a study: expand, skip what the store holds, execute the rest, commit point by point.

One coordinator per study folder: the store's lock refuses a second one while the first lives.
"""

from __future__ import annotations

import itertools
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from wheeliekit.errors import ConfigError, RunInterrupted
from wheeliekit.sweeps.executors import DaskExecutor, LocalExecutor
from wheeliekit.sweeps.points import count_points, expand
from wheeliekit.sweeps.registry import task_of
from wheeliekit.sweeps.spec import StudySpec
from wheeliekit.sweeps.store import Heartbeat, Store

Progress = Callable[[int, int, int], None]  # (done, failed, total)


@dataclass(frozen=True)
class RunSummary:
    """What a run did (``run_study``'s result)."""

    total: int
    """Points in the study."""
    done: int
    """Points done in the store (this run and earlier ones)."""
    failed: int
    """Points failed in the store (this run and earlier ones)."""
    skipped: int
    """Points found in the store already (resume), not run again."""
    computed: int
    """Points computed by this run."""
    wall_s: float
    """The coordinator's wall time of the execution, from the executor's start (its warm-up included)
    to the last commit [s]; the startup before it is the stage ``startup_s``."""
    executor: str
    """The executor, in one line (its ``describe()``)."""
    stages: dict = field(default_factory=dict)
    """Where the time went: its ``*_s`` entries [s] (startup, warm-up, pool start, waiting, commits,
    shutdown, other; the workers' setup, design, compute, CPU, idle and tail time and their span) and
    the counts ``chunks``, ``chunk_size`` and ``workers_used``."""

    def to_dict(self) -> dict:
        """The summary as a plain dict (for --json)."""
        return dict(self.__dict__)


def check_folder(spec: StudySpec, out: Path, resume: bool) -> None:
    """Refuse the folder ``out`` when it is not a folder, another coordinator is running it, it holds
    a study other than ``spec``, or it holds this one and ``resume`` is False (writes nothing;
    ConfigError)."""
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a folder")
    if Store.exists(out):
        store = Store(out)
        try:
            store.refuse_if_running()
            meta = store.meta()
        finally:
            store.close()
        if not meta:  # a store stopped before its study was bound to it holds nothing
            return
        if meta.get("spec_hash") != spec.spec_hash:
            raise ConfigError(f"{out}: holds a different study ({meta.get('name', '?')}); use another --out")
        if not resume:
            raise ConfigError(f"{out}: already holds this study; add --resume to run the missing points")


REMOTE_CHUNK = (32, 1024)  # points a chunk on a cluster: a task's round trip costs the coordinator ~15 ms


def _chunk_size(spec: StudySpec, pending: int, workers: int, remote: bool = False) -> tuple[int, bool]:
    """Points per chunk and whether the last chunks taper: the spec's ``chunk``; else the task's own
    size (a batch engine's), at most an equal share per worker; else up to 32, tapered — on a cluster
    (``remote``) an eighth of each worker's share, between REMOTE_CHUNK's bounds, so that the
    coordinator's round trip per chunk does not bound the study's rate."""
    if spec.chunk:
        return spec.chunk, False
    preferred = task_of(spec).chunk_size(spec)
    if preferred:
        return max(1, min(preferred, -(-pending // max(1, workers)))), False
    if remote:
        low, high = REMOTE_CHUNK
        return max(1, min(high, max(low, pending // max(1, 8 * workers)))), workers > 1
    return max(1, min(32, pending // max(1, 8 * workers))), workers > 1


def _chunked(points, size: int, pending: int, workers: int, taper: bool):
    """Chunks of ``size`` points; with ``taper`` (several workers, no spec.chunk) the last ones
    shrink to about remaining / (2 × workers), down to one point, so the workers finish together
    instead of one waiting out the other's last full chunk (measured: 0.4–0.7 s of a 7–9 s run)."""
    remaining = pending
    while True:
        n = max(1, min(size, -(-remaining // (2 * workers)))) if taper else size
        chunk = list(itertools.islice(points, n))
        if not chunk:
            return
        remaining -= len(chunk)
        yield chunk


def run_study(spec: StudySpec, out: str | Path, workers: int | None = None,
              scheduler: str | None = None, resume: bool = False,
              progress: Progress | None = None, spec_file: str | Path | None = None) -> RunSummary:
    """Run (or resume) ``spec`` into the folder ``out``; every finished point is committed before it
    counts. Returns the RunSummary.

    ``workers``: processes of the local pool (None: every core this process may run on; 1: no pool);
    ``scheduler``: a Dask scheduler's address (tcp://HOST:PORT) to run on instead; ``resume``: run
    the missing points of a folder that already holds this study; ``progress(done, failed, total)``:
    called at the start and after each committed chunk; ``spec_file`` only names the spec in the
    resume hint of RunInterrupted (a lost Dask scheduler)."""
    entered = time.perf_counter()
    out = Path(out)
    check_folder(spec, out, resume)
    executor = DaskExecutor(scheduler) if scheduler else LocalExecutor(workers)
    out.mkdir(parents=True, exist_ok=True)
    total = count_points(spec)
    store, mine, heartbeat = Store(out), None, None
    try:
        mine = store.lock()  # atomic: of two coordinators that both passed check_folder, one runs
        heartbeat = Heartbeat(store, mine)
        heartbeat.start()
        return _run(spec, out, executor, store, total, progress, spec_file, entered)
    finally:
        if heartbeat:
            heartbeat.stop()
        if mine:
            store.unlock(mine)
        store.close()
        executor.close()


def _run(spec: StudySpec, out: Path, executor, store: Store, total: int, progress: Progress | None,
         spec_file: str | Path | None, entered: float | None = None) -> RunSummary:
    """The run proper, under the lock: claim the folder, skip what is committed, run the rest."""
    spec_json = spec.model_dump_json()
    store.claim(spec.spec_hash, json.dumps(json.loads(spec_json), sort_keys=True), total)
    committed = store.committed_seqs(total)  # by expansion position: a byte a point, not a set of ids
    n_before = int(committed.sum())
    seq_of, inputs_of = {}, {}

    def pending():
        for seq, point in enumerate(expand(spec)):
            if committed[seq]:
                continue
            seq_of[point.point_id], inputs_of[point.point_id] = seq, point.inputs
            yield {"point_id": point.point_id, "inputs": point.inputs}

    n_pending = total - n_before
    workers = executor.workers
    size, taper = _chunk_size(spec, n_pending, workers, remote=isinstance(executor, DaskExecutor))
    chunks = _chunked(pending(), size, n_pending, workers, taper=taper)
    start, computed = time.perf_counter(), 0
    startup = start - (entered if entered is not None else start)
    wait_s, commit_s, chunk_stats, ends = 0.0, 0.0, _ChunkTotals(), {}
    counts = store.counts()
    if progress:
        progress(counts["done"], counts["failed"], total)
    results_of, received = None, None  # received: results not yet committed
    try:
        results_of = iter(executor.map_chunks(spec_json, chunks))
        while True:
            t = time.perf_counter()
            results = received = next(results_of, None)
            wait_s += time.perf_counter() - t
            if results is None:
                break
            if results and "chunk" in results[0]:
                chunk_stats.add(results[0].pop("chunk"))
            for r in results:
                ends[r.get("worker", "")] = max(ends.get(r.get("worker", ""), 0.0), r.get("finished", 0.0))
            t = time.perf_counter()
            store.commit(seq_of, inputs_of, results)
            received = None
            commit_s += time.perf_counter() - t
            for r in results:
                seq_of.pop(r["point_id"], None)
                inputs_of.pop(r["point_id"], None)
            computed += len(results)
            counts["done"] += sum(r["status"] == "done" for r in results)
            counts["failed"] += sum(r["status"] == "failed" for r in results)
            if progress:
                progress(counts["done"], counts["failed"], total)
    except KeyboardInterrupt:  # Ctrl-C (and SIGTERM under the CLI): keep what arrived, stop the workers
        if received:  # committed once: INSERT OR IGNORE keeps a point already stored as it was
            store.commit(seq_of, inputs_of, received)
        if results_of is not None:
            results_of.close()
        raise
    except RunInterrupted as exc:
        final = store.counts()
        raise RunInterrupted(f"{exc}; {final['done'] + final['failed']} of {total} points are committed in "
                             f"{out}; resume with: wheeliekit sweep run {spec_file or 'SPEC'} --out {out} "
                             "--resume") from None
    final = store.counts()
    wall = time.perf_counter() - start
    stages = _stages(wall, startup, wait_s, commit_s, getattr(executor, "stats", {}), chunk_stats, ends, size)
    return RunSummary(total, final["done"], final["failed"], n_before, computed, wall,
                      executor.describe(), stages)


class _ChunkTotals:
    """The workers' chunk statistics summed as they arrive (a run of a million points has tens of
    thousands of chunks: their records are not kept): count, wall, setup, design and CPU seconds, the
    workers seen and the first chunk's start."""

    def __init__(self):
        self.count, self.wall_s, self.setup_s, self.design_s, self.cpu_s = 0, 0.0, 0.0, 0.0, 0.0
        self.workers, self.started = set(), float("inf")

    def add(self, chunk: dict) -> None:
        """Count one chunk's statistics (worker.evaluate_chunk's "chunk" entry)."""
        self.count += 1
        self.wall_s += chunk["wall_s"]
        self.setup_s += chunk["setup_s"]
        self.design_s += chunk["design_s"]
        self.cpu_s += chunk.get("cpu_s", 0.0)
        self.workers.add(chunk["worker"])
        self.started = min(self.started, chunk["started"])


def _stages(wall: float, startup: float, wait_s: float, commit_s: float, executor_stats: dict,
            chunks: _ChunkTotals, ends: dict, size: int) -> dict:
    """Where a run's time went. The coordinator's wall_s is the sum of warm_up_s, pool_start_s,
    wait_s (waiting for results: with one worker, the points themselves), commit_s (inside
    store.commit), shutdown_s and other_s (bookkeeping, progress); startup_s (folder checks, lock,
    claim) comes before wall_s. The workers' side, summed over chunks: worker_s = chunk_setup_s +
    design_s + compute_s (worker_cpu_s: their CPU time; below worker_s when others share the cores);
    idle_s = workers × span − worker_s, span from the first chunk's start to the last chunk's end;
    tail_s: from the first worker's last result to the last worker's."""
    warm, pool, shut = (executor_stats.get(k, 0.0) for k in ("warm_up_s", "pool_start_s", "shutdown_s"))
    wait = max(0.0, wait_s - warm - pool - shut)
    worker, setup, design, workers = chunks.wall_s, chunks.setup_s, chunks.design_s, chunks.workers
    span = (max(ends.values()) - chunks.started) if chunks.count and ends else 0.0
    last = [ends[w] for w in workers if w in ends]
    return {"startup_s": startup, "warm_up_s": warm, "pool_start_s": pool, "wait_s": wait,
            "commit_s": commit_s, "shutdown_s": shut,
            "other_s": max(0.0, wall - warm - pool - wait - commit_s - shut),
            "chunks": chunks.count, "chunk_size": size, "workers_used": len(workers),
            "worker_s": worker, "worker_cpu_s": chunks.cpu_s, "chunk_setup_s": setup, "design_s": design,
            "compute_s": max(0.0, worker - setup - design), "span_s": span,
            "idle_s": max(0.0, len(workers) * span - worker),
            "tail_s": (max(last) - min(last)) if last else 0.0}


def study_status(out: str | Path) -> dict:
    """The study in folder ``out``: name, spec_hash, point counts (done, failed, total, missing) and
    the coordinator running it now (``running``: host, pid, since, heartbeat_s_ago [s]; None when no
    live coordinator holds the study); ConfigError when the folder holds no study."""
    out = Path(out)
    if not Store.exists(out):
        raise ConfigError(f"{out}: no study here (no {out / 'study.sqlite'})")
    store = Store(out)
    try:
        meta, holder = store.meta(), store.holder()
        running = None
        if holder:  # a live coordinator: where, since when, and its last heartbeat [s ago]
            running = {"host": holder["host"], "pid": holder["pid"],
                       "since": time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(holder["started"])),
                       "heartbeat_s_ago": round(time.time() - holder["heartbeat"], 1)}
        return {"name": meta.get("name"), "spec_hash": meta.get("spec_hash"), **store.counts(),
                "running": running}
    finally:
        store.close()
