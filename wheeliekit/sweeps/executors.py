"""Executors: a local process pool (default) or a Dask distributed cluster, behind one interface.

``map_chunks`` submits chunks with a bounded number in flight and yields each chunk's results as it
finishes, so a 100,000-point study never holds more than a window of pending work in memory.
"""

from __future__ import annotations

import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Iterable, Iterator

from wheeliekit.errors import ConfigError
from wheeliekit.sweeps.tasks import evaluate_chunk, warm_up


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


class LocalExecutor:
    def __init__(self, workers: int | None = None):
        self.workers = workers or default_workers()
        if self.workers < 1:
            raise ConfigError(f"--workers = {self.workers} is not allowed; expected an integer ≥ 1")

    def describe(self) -> str:
        return f"local pool, {self.workers} worker{'s' if self.workers > 1 else ''}"

    def map_chunks(self, spec_json: str, chunks: Iterable[list[dict]]) -> Iterator[list[dict]]:
        if self.workers == 1:  # no pool: same code path, same results
            for chunk in chunks:
                yield evaluate_chunk(spec_json, chunk)
            return
        warm_up(spec_json)  # fork-started workers inherit the built models
        with ProcessPoolExecutor(self.workers) as pool:
            yield from _windowed(lambda c: pool.submit(evaluate_chunk, spec_json, c), chunks,
                                 2 * self.workers, lambda fs: wait(fs, return_when=FIRST_COMPLETED)[0])


class DaskExecutor:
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
        self.n_workers = max(1, len(self.client.scheduler_info().get("workers", {})))

    def describe(self) -> str:
        return f"Dask cluster at {self.address}, {self.n_workers} workers"

    def map_chunks(self, spec_json: str, chunks: Iterable[list[dict]]) -> Iterator[list[dict]]:
        from distributed import wait as dwait
        try:
            yield from _windowed(lambda c: self.client.submit(evaluate_chunk, spec_json, c, pure=False),
                                 chunks, 2 * self.n_workers, lambda fs: dwait(fs, return_when="FIRST_COMPLETED").done)
        finally:
            self.client.close()


def _windowed(submit, chunks, window: int, wait_some) -> Iterator[list[dict]]:
    pending = set()
    for chunk in chunks:
        pending.add(submit(chunk))
        if len(pending) >= window:
            done = wait_some(pending)
            for f in done:
                pending.discard(f)
                yield f.result()
    while pending:
        done = wait_some(pending)
        for f in done:
            pending.discard(f)
            yield f.result()
