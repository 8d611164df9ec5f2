"""The durable store: one SQLite file in the output folder; a point counts as done once committed.

WAL journal, one writer (the coordinating process); INSERT OR IGNORE keeps every point exactly once
even if a point is computed twice (a worker died after finishing it, a resume raced it).

One coordinator at a time: ``lock`` records host, pid, start and heartbeat in the ``lock`` table; a
second coordinator is refused while the holder lives (same host: its pid runs and is the same process;
other host: its heartbeat, refreshed every 10 s, is under a minute old). A killed holder blocks nothing.
"""

from __future__ import annotations

import json
import os
import socket
import sqlite3
import threading
import time
from pathlib import Path

from wheeliekit.errors import ConfigError

STORE_NAME = "study.sqlite"
SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS results (
    point_id TEXT PRIMARY KEY, seq INTEGER NOT NULL, inputs TEXT NOT NULL, status TEXT NOT NULL,
    metrics TEXT NOT NULL, error TEXT NOT NULL, wall_s REAL, host TEXT, worker TEXT, finished REAL);
CREATE TABLE IF NOT EXISTS lock (
    id INTEGER PRIMARY KEY CHECK (id = 1), host TEXT NOT NULL, pid INTEGER NOT NULL, born REAL,
    started REAL NOT NULL, heartbeat REAL NOT NULL);
"""
HEARTBEAT_S = 10.0  # how often a coordinator refreshes its lock
STALE_S = 60.0  # a lock from another host without a heartbeat for this long is free

# A fork (the local pool's workers) must not happen while the heartbeat thread is inside SQLite: the
# child would inherit SQLite's global mutex held and deadlock on its first free(). Forks wait for it.
_FORK_GUARD = threading.Lock()
os.register_at_fork(before=_FORK_GUARD.acquire, after_in_parent=_FORK_GUARD.release,
                    after_in_child=_FORK_GUARD.release)


class Store:
    """Results of one study in ``folder/study.sqlite``."""

    def __init__(self, folder: str | Path):
        self.path = Path(folder) / STORE_NAME
        self.db = sqlite3.connect(self.path, timeout=60)
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("PRAGMA synchronous=NORMAL")
        self.db.executescript(SCHEMA)

    @staticmethod
    def exists(folder: str | Path) -> bool:
        """Whether ``folder`` holds a study store."""
        return (Path(folder) / STORE_NAME).exists()

    def meta(self) -> dict:
        """The study's metadata: spec_hash, spec (JSON), name, total, created."""
        return dict(self.db.execute("SELECT key, value FROM meta"))

    def claim(self, spec_hash: str, spec_json: str, total: int) -> None:
        """Bind the folder to the study ``spec_hash`` (StudySpec.spec_hash) of ``total`` points; a
        folder holding another study is refused (ConfigError). The same study's stored spec is
        replaced by ``spec_json`` (its ``[report]``, outside the hash, may have changed)."""
        meta = self.meta()
        if meta and meta.get("spec_hash") != spec_hash:
            raise ConfigError(f"{self.path.parent}: holds a different study "
                              f"({meta.get('name', '?')}, {meta.get('spec_hash')}); use another --out")
        if meta and meta.get("spec") != spec_json:
            with self.db:
                self.db.execute("UPDATE meta SET value = ? WHERE key = 'spec'", (spec_json,))
        if not meta:
            name = json.loads(spec_json)["name"]
            with self.db:
                self.db.executemany("INSERT INTO meta VALUES (?, ?)", [
                    ("spec_hash", spec_hash), ("spec", spec_json), ("name", name),
                    ("total", str(total)), ("created", str(time.time()))])

    def committed_seqs(self, total: int):
        """Which expansion positions 0 … ``total`` − 1 are committed (done or failed): a boolean array
        of ``total`` bytes, however many points the store holds (a set of their ids would take about
        100 bytes a point)."""
        import numpy as np

        committed = np.zeros(total, dtype=bool)
        cursor = self.db.execute("SELECT seq FROM results")
        while batch := cursor.fetchmany(100_000):
            seqs = np.fromiter((row[0] for row in batch), dtype=np.int64, count=len(batch))
            committed[seqs[(seqs >= 0) & (seqs < total)]] = True
        return committed

    def commit(self, seq_of: dict, inputs_of: dict, results: list[dict]) -> None:
        """Commit the point records ``results`` (``records.record``) in one transaction (``seq_of``,
        ``inputs_of``: point_id → expansion position, inputs); a point already stored is kept as it
        was."""
        with self.db:
            self.db.executemany(
                "INSERT OR IGNORE INTO results VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [(r["point_id"], seq_of[r["point_id"]], json.dumps(inputs_of[r["point_id"]]), r["status"],
                  json.dumps(r["metrics"]), r["error"], r["wall_s"], r["host"], r["worker"],
                  r["finished"]) for r in results])

    def counts(self) -> dict:
        """Points done, failed, in the study (total) and not yet stored (missing)."""
        rows = dict(self.db.execute("SELECT status, COUNT(*) FROM results GROUP BY status"))
        total = int(self.meta().get("total", 0))
        return {"done": rows.get("done", 0), "failed": rows.get("failed", 0),
                "total": total, "missing": total - rows.get("done", 0) - rows.get("failed", 0)}

    def rows(self):
        """Every stored point as (point_id, seq, inputs, status, metrics, error, wall_s, host,
        worker, finished), by point_id."""
        return self.db.execute("SELECT point_id, seq, inputs, status, metrics, error, wall_s, host, "
                               "worker, finished FROM results ORDER BY point_id")

    def holder(self) -> dict | None:
        """The live coordinator holding this study's lock, if any."""
        row = self.db.execute("SELECT host, pid, born, started, heartbeat FROM lock").fetchone()
        holder = dict(zip(("host", "pid", "born", "started", "heartbeat"), row)) if row else None
        return holder if holder and _alive(holder) else None

    def refuse_if_running(self) -> None:
        """Raise ConfigError naming the live coordinator holding the study, if any."""
        holder = self.holder()
        if holder:
            since = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(holder["started"]))
            raise ConfigError(f"{self.path.parent}: this study is being run by another coordinator "
                              f"(host {holder['host']}, pid {holder['pid']}, since {since}); "
                              "wait for it to finish or stop it")

    def lock(self) -> dict:
        """Take the study's lock atomically; ConfigError names a live holder. Returns our lock."""
        now, pid = time.time(), os.getpid()
        mine = {"host": socket.gethostname(), "pid": pid, "born": _born(pid), "started": now, "heartbeat": now}
        self.db.execute("BEGIN IMMEDIATE")
        try:
            self.refuse_if_running()
            self.db.execute("INSERT OR REPLACE INTO lock VALUES (1, :host, :pid, :born, :started, :heartbeat)", mine)
            self.db.commit()
        except BaseException:
            self.db.rollback()
            raise
        return mine

    def unlock(self, mine: dict) -> None:
        """Release the lock ``mine`` (from ``lock``) if it is still ours."""
        with self.db:
            self.db.execute("DELETE FROM lock WHERE host = :host AND pid = :pid AND started = :started", mine)

    def close(self) -> None:
        """Close the database connection."""
        self.db.close()


class Heartbeat(threading.Thread):
    """Refreshes a held lock's heartbeat every HEARTBEAT_S seconds, on its own connection, until stopped.

    Parameters: ``store`` — the Store whose file holds the lock; ``mine`` — the lock (``Store.lock``'s)."""

    def __init__(self, store: Store, mine: dict):
        super().__init__(name="wheeliekit-heartbeat", daemon=True)
        self.path, self.mine, self.stopped = store.path, mine, threading.Event()

    def run(self) -> None:
        """The thread's loop: refresh the heartbeat every HEARTBEAT_S [s] until stopped."""
        with _FORK_GUARD:
            db = sqlite3.connect(self.path, timeout=5)
        try:
            while not self.stopped.wait(HEARTBEAT_S):
                with _FORK_GUARD:
                    try:
                        with db:
                            db.execute("UPDATE lock SET heartbeat = ? WHERE host = ? AND pid = ? AND started = ?",
                                       (time.time(), self.mine["host"], self.mine["pid"], self.mine["started"]))
                    except sqlite3.OperationalError:  # busy: try again at the next beat
                        pass
        finally:
            with _FORK_GUARD:
                db.close()

    def stop(self) -> None:
        """Stop the thread and wait for it."""
        self.stopped.set()
        self.join()


def _born(pid: int) -> float | None:
    """The process's start time (guards against a reused pid), if psutil can tell."""
    try:
        import psutil
        return psutil.Process(pid).create_time()
    except Exception:  # no psutil, no such process or no access
        return None


def _alive(holder: dict) -> bool:
    """Another host: its heartbeat is fresh. This host: the pid runs, is no zombie and (psutil
    permitting) started when the holder did, so a reused pid does not count."""
    if holder["host"] != socket.gethostname():
        return time.time() - holder["heartbeat"] < STALE_S
    try:
        os.kill(holder["pid"], 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        pass
    try:
        import psutil
        process = psutil.Process(holder["pid"])
        if process.status() == psutil.STATUS_ZOMBIE:  # killed, not yet reaped
            return False
        return holder["born"] is None or abs(process.create_time() - holder["born"]) < 1.0
    except Exception:  # no psutil, or it cannot tell: the pid runs
        return True
