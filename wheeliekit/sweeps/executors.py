"""Executors: a local process pool (default) or a Dask distributed cluster, behind one interface.

``map_chunks`` submits chunks with a bounded number in flight and yields each chunk's results as it
finishes, so a 100,000-point study never holds more than a window of pending work in memory.

A local worker that dies (SIGKILL, out of memory) costs only its chunks: the pool is rebuilt and the
chunks that were in flight are retried one at a time, each alone in a fresh process, so a chunk that
kills its worker every time is found; after ``ATTEMPTS`` tries its points come back failed. A pool
that misses a dead worker (its futures pending for ever) is found by a watchdog and treated the same.
A lost Dask scheduler ends the run with RunInterrupted (the committed chunks stay); a chunk Dask
gave up on (KilledWorker) comes back failed.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import concurrent.futures.process
import contextlib
import logging
import os
import signal
import time
from concurrent.futures import ALL_COMPLETED, FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Iterable, Iterator

from wheeliekit.errors import ConfigError, RunInterrupted
from wheeliekit.sweeps.records import record
from wheeliekit.sweeps.worker import evaluate_chunk, warm_up


ATTEMPTS = 3  # tries of a chunk whose worker process died, the first one included
WATCH_S = 5.0  # s between checks of a pool whose futures are slow to finish (see _wait)
log = logging.getLogger(__name__)


def default_workers() -> int:
    """The CPU cores this process may run on (its affinity; all cores where that is unknown)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def _worker_start() -> None:
    """A pool worker leaves SIGINT to its coordinator (Ctrl-C reaches the whole foreground process
    group; the coordinator commits what finished and stops the workers) and ends on SIGTERM (not by
    the handler of the coordinator it was forked from)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


class LocalExecutor:
    """A local process pool of ``workers`` processes (default: all cores); one worker runs the
    chunks in this process, without a pool."""

    def __init__(self, workers: int | None = None):
        self.workers = workers or default_workers()
        if self.workers < 1:
            raise ConfigError(f"--workers = {self.workers} is not allowed; expected an integer ≥ 1")
        # the coordinator's seconds in warm_up, starting the pool (first window) and shutting it down
        self.stats = {"warm_up_s": 0.0, "pool_start_s": 0.0, "shutdown_s": 0.0}

    def describe(self) -> str:
        """One line naming the executor, for the run's summary."""
        return f"local pool, {self.workers} worker{'s' if self.workers > 1 else ''}"

    def map_chunks(self, spec_json: str, chunks: Iterable[list[dict]]) -> Iterator[list[dict]]:
        """Evaluate ``chunks`` (lists of {point_id, inputs}) of the study ``spec_json`` (StudySpec as
        JSON): each chunk's records (``worker.evaluate_chunk``) as it finishes; a dead worker costs a
        retry of the chunks in flight."""
        if self.workers == 1:  # no pool: same code path, same results
            for chunk in chunks:
                yield evaluate_chunk(spec_json, chunk)
            return
        start = time.perf_counter()
        warm_up(spec_json)  # fork-started workers inherit the built models and designs
        self.stats["warm_up_s"] += time.perf_counter() - start
        chunks, window = iter(chunks), 2 * self.workers
        pending, unsent = {}, []  # future → chunk; a chunk a broken pool refused
        start = time.perf_counter()
        pool = ProcessPoolExecutor(self.workers, initializer=_worker_start)
        first = True
        try:
            while True:
                while len(pending) < window and (chunk := unsent.pop() if unsent else next(chunks, None)):
                    try:
                        pending[pool.submit(evaluate_chunk, spec_json, chunk)] = chunk
                    except BrokenProcessPool:
                        unsent.append(chunk)
                        break
                if first:  # the pool's processes start with the first submit
                    self.stats["pool_start_s"] += time.perf_counter() - start
                    first = False
                if not pending and not unsent:
                    return
                done, stuck = _wait(pool, pending, FIRST_COMPLETED) if pending else (set(), False)
                broken = stuck or bool(unsent) or any(_died(f) for f in done)
                if broken and not stuck:  # every future of a broken pool ends: collect the finished
                    done, stuck = _wait(pool, pending, ALL_COMPLETED)
                for f in [f for f in done if not _died(f)]:
                    pending.pop(f)
                    yield f.result()
                if broken:  # what is still pending died with its worker (or a stuck pool)
                    lost = list(pending.values())
                    pending.clear()
                    _discard(pool, stuck)
                    log.warning("wheeliekit: a worker process died (killed or out of memory); retrying "
                                "the %d chunk(s) in flight one at a time", len(lost))
                    for chunk in lost:
                        yield _alone(spec_json, chunk)
                    pool = ProcessPoolExecutor(self.workers, initializer=_worker_start)
        except BaseException:  # interrupted (Ctrl-C, SIGTERM) or closed early: the chunks in flight are dropped
            _discard(pool, stuck=True)
            raise
        finally:
            start = time.perf_counter()
            pool.shutdown(cancel_futures=True)
            self.stats["shutdown_s"] += time.perf_counter() - start

    def close(self) -> None:
        """Nothing to release: each map_chunks call shuts its own pool down."""
        pass


def _died(future) -> bool:
    return isinstance(future.exception(), BrokenProcessPool)


def _wait(pool, futures, return_when) -> tuple[set, bool]:
    """concurrent.futures.wait that also reports a pool stuck on a dead worker: (done, stuck).

    CPython's pool can miss a worker killed at an unlucky moment and leave its futures pending for
    ever (seen here under Python 3.11: gh-115642, gh-132969); a worker that has exited abnormally
    for two checks ``WATCH_S`` apart while nothing completes counts as stuck."""
    suspect = False
    while True:
        done, not_done = wait(futures, timeout=WATCH_S, return_when=return_when)
        if not not_done or (done and return_when == FIRST_COMPLETED):
            return done, False
        dead = _dead_worker(pool)
        if dead and suspect:
            return done, True
        suspect = dead


def _dead_worker(pool) -> bool:
    try:
        processes = list((getattr(pool, "_processes", None) or {}).values())
    except RuntimeError:  # the pool's manager thread changed it meanwhile: look again next time
        return False
    return any(p.exitcode not in (None, 0) for p in processes)


def _discard(pool, stuck: bool) -> None:
    """Shut a broken pool down; a stuck one's processes are killed and its threads not waited for."""
    if stuck:
        for p in list((getattr(pool, "_processes", None) or {}).values()):
            with contextlib.suppress(Exception):
                p.kill()
    pool.shutdown(wait=not stuck, cancel_futures=True)
    settle_pools()


def settle_pools(timeout: float = 5.0) -> None:
    """Wait (up to ``timeout`` [s] each) for the manager threads of process pools that were shut
    down, and take them out of concurrent.futures' exit hook: a thread that has closed its wakeup
    pipe would otherwise race the hook, which then writes to the closed pipe and prints a traceback
    after an interrupted run's last line."""
    registry = concurrent.futures.process._threads_wakeups
    for thread in list(registry.keys()):
        thread.join(timeout=timeout)
        if not thread.is_alive():
            registry.pop(thread, None)


def _alone(spec_json: str, chunk: list[dict]) -> list[dict]:
    """Retry a chunk whose worker died, alone in a fresh process; failed points if it dies every time."""
    for _ in range(ATTEMPTS - 1):
        solo = ProcessPoolExecutor(1, initializer=_worker_start)
        future = solo.submit(evaluate_chunk, spec_json, chunk)
        try:
            done, stuck = _wait(solo, {future}, ALL_COMPLETED)
        except BaseException:  # interrupted: the retry is dropped with its process
            _discard(solo, stuck=True)
            raise
        if done and not _died(future):
            solo.shutdown()
            return future.result()
        _discard(solo, stuck)
    return failed_chunk(chunk, f"worker process died (attempt {ATTEMPTS} of {ATTEMPTS})")


def failed_chunk(chunk: list[dict], error: str) -> list[dict]:
    """Every point of ``chunk`` as failed with ``error`` (a chunk no worker could finish)."""
    return [record(p["point_id"], "failed", {}, error, 0.0, worker="") for p in chunk]


def dask_result(future, chunk: list[dict]) -> list[dict]:
    """The results of ``chunk`` from its Dask ``future``; a chunk whose workers the cluster gave up on
    (KilledWorker: they died running it as often as the scheduler's allowed-failures) comes back as
    failed points."""
    from distributed import KilledWorker
    try:
        return future.result()
    except KilledWorker as exc:
        worker = getattr(getattr(exc, "last_worker", None), "address", "?")
        return failed_chunk(chunk, f"Dask workers died running this chunk (KilledWorker; the last was {worker})")


class DaskExecutor:
    """A Dask distributed cluster at scheduler ``address`` (tcp://HOST:PORT); ConfigError when it
    cannot connect."""

    def __init__(self, address: str):
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover
            raise ConfigError("--scheduler needs the 'distributed' package") from None
        try:
            self.client = Client(address, timeout="10s")
        except OSError as exc:
            raise ConfigError(f"--scheduler {address}: cannot connect ({exc})") from None
        self.address = address
        self.workers = max(1, len(self.client.scheduler_info().get("workers", {})))

    def describe(self) -> str:
        """One line naming the cluster and its workers, for the run's summary."""
        return f"Dask cluster at {self.address}, {self.workers} workers"

    def map_chunks(self, spec_json: str, chunks: Iterable[list[dict]]) -> Iterator[list[dict]]:
        """Evaluate ``chunks`` of the study ``spec_json`` (StudySpec as JSON) on the cluster, at most
        two per worker in flight: each chunk's records as it finishes; a lost scheduler raises
        RunInterrupted, in one line."""
        from distributed import wait as dwait
        with _quiet("distributed"):  # its reconnection errors and tracebacks would flood stderr
            try:
                yield from _windowed(lambda c: self.client.submit(evaluate_chunk, spec_json, c, pure=False),
                                     chunks, 2 * self.workers,
                                     lambda fs: dwait(fs, return_when="FIRST_COMPLETED").done, dask_result)
            except (OSError, TimeoutError, concurrent.futures.CancelledError, asyncio.CancelledError) as exc:
                raise RunInterrupted(f"lost the Dask scheduler at {self.address} ({type(exc).__name__})") from None
            finally:
                self.close()

    def close(self) -> None:
        """Close the client (a scheduler already gone is fine)."""
        try:
            self.client.close()
        except (OSError, TimeoutError):  # the scheduler is gone already
            pass


@contextlib.contextmanager
def _quiet(name: str):
    """Only CRITICAL records from logger ``name`` and its children (which may set their own levels)."""
    loggers = [logging.getLogger(name)] + [logger for key, logger in logging.root.manager.loggerDict.items()
                                           if key.startswith(name + ".") and isinstance(logger, logging.Logger)]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels):
            logger.setLevel(level)


def _windowed(submit, chunks, window: int, wait_some, result) -> Iterator[list[dict]]:
    """At most ``window`` chunks in flight; each chunk's ``result(future, chunk)`` as it finishes."""
    pending = {}  # future → chunk
    for chunk in chunks:
        pending[submit(chunk)] = chunk
        if len(pending) >= window:
            for f in wait_some(set(pending)):
                yield result(f, pending.pop(f))
    while pending:
        for f in wait_some(set(pending)):
            yield result(f, pending.pop(f))
