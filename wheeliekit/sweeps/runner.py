"""Run a study: expand, skip what the store holds, execute the rest, commit point by point.

One coordinator per study folder: the store's lock refuses a second one while the first lives.
"""

from __future__ import annotations

import itertools
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from wheeliekit.errors import ConfigError, RunInterrupted
from wheeliekit.sweeps.executors import DaskExecutor, LocalExecutor
from wheeliekit.sweeps.points import count_points, expand
from wheeliekit.sweeps.spec import StudySpec
from wheeliekit.sweeps.store import Heartbeat, Store

Progress = Callable[[int, int, int], None]  # (done, failed, total)


@dataclass(frozen=True)
class RunSummary:
    total: int
    done: int
    failed: int
    skipped: int  # found in the store (resume)
    computed: int
    wall_s: float
    executor: str

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def check_folder(spec: StudySpec, out: Path, resume: bool) -> None:
    """Refuse a folder that another coordinator is running, that holds another study, or this one
    without --resume (writes nothing)."""
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a folder")
    if Store.exists(out):
        store = Store(out)
        try:
            store.refuse_if_running()
            meta = store.meta()
        finally:
            store.close()
        if meta.get("spec_hash") != spec.spec_hash:
            raise ConfigError(f"{out}: holds a different study ({meta.get('name', '?')}); use another --out")
        if not resume:
            raise ConfigError(f"{out}: already holds this study; add --resume to run the missing points")


def _chunk_size(spec: StudySpec, pending: int, workers: int) -> int:
    if spec.chunk:
        return spec.chunk
    return max(1, min(32, pending // max(1, 8 * workers)))


def run_study(spec: StudySpec, out: str | Path, workers: int | None = None,
              scheduler: str | None = None, resume: bool = False,
              progress: Progress | None = None, spec_file: str | Path | None = None) -> RunSummary:
    """Run (or resume) ``spec`` into ``out``; every finished point is committed before it counts.

    ``spec_file`` only names the spec in the resume hint of RunInterrupted (a lost Dask scheduler)."""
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
        return _run(spec, out, executor, store, total, progress, spec_file)
    finally:
        if heartbeat:
            heartbeat.stop()
        if mine:
            store.unlock(mine)
        store.close()
        executor.close()


def _run(spec: StudySpec, out: Path, executor, store: Store, total: int, progress: Progress | None,
         spec_file: str | Path | None) -> RunSummary:
    """The run proper, under the lock: claim the folder, skip what is committed, run the rest."""
    spec_json = spec.model_dump_json()
    store.claim(spec.spec_hash, json.dumps(json.loads(spec_json), sort_keys=True), total)
    done_before = store.done_ids()
    seq_of, inputs_of = {}, {}

    def pending():
        for seq, point in enumerate(expand(spec)):
            if point.point_id in done_before:
                continue
            seq_of[point.point_id], inputs_of[point.point_id] = seq, point.inputs
            yield {"point_id": point.point_id, "inputs": point.inputs}

    n_pending = total - len(done_before)
    size = _chunk_size(spec, n_pending, getattr(executor, "workers", 2))
    chunks = iter(lambda it=pending(): list(itertools.islice(it, size)), [])
    start, computed = time.perf_counter(), 0
    counts = store.counts()
    if progress:
        progress(counts["done"], counts["failed"], total)
    try:
        for results in executor.map_chunks(spec_json, chunks):
            store.commit(seq_of, inputs_of, results)
            for r in results:
                seq_of.pop(r["point_id"], None)
                inputs_of.pop(r["point_id"], None)
            computed += len(results)
            counts["done"] += sum(r["status"] == "done" for r in results)
            counts["failed"] += sum(r["status"] == "failed" for r in results)
            if progress:
                progress(counts["done"], counts["failed"], total)
    except RunInterrupted as exc:
        final = store.counts()
        raise RunInterrupted(f"{exc}; {final['done'] + final['failed']} of {total} points are committed in "
                             f"{out}; resume with: wheeliekit sweep run {spec_file or 'SPEC'} --out {out} "
                             "--resume") from None
    final = store.counts()
    return RunSummary(total, final["done"], final["failed"], len(done_before), computed,
                      time.perf_counter() - start, executor.describe())


def study_status(out: str | Path) -> dict:
    out = Path(out)
    if not Store.exists(out):
        raise ConfigError(f"{out}: no study here (no {out / 'study.sqlite'})")
    store = Store(out)
    try:
        meta = store.meta()
        return {"name": meta.get("name"), "spec_hash": meta.get("spec_hash"), **store.counts()}
    finally:
        store.close()
