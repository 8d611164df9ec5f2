"""The durable store: one SQLite file in the output folder; a point counts as done once committed.

WAL journal, one writer (the coordinating process); INSERT OR IGNORE keeps every point exactly once
even if a point is computed twice (a worker died after finishing it, a resume raced it).
"""

from __future__ import annotations

import json
import sqlite3
import time
from pathlib import Path

from wheeliekit.errors import ConfigError

STORE_NAME = "study.sqlite"
SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS results (
    point_id TEXT PRIMARY KEY, seq INTEGER NOT NULL, inputs TEXT NOT NULL, status TEXT NOT NULL,
    metrics TEXT NOT NULL, error TEXT NOT NULL, wall_s REAL, host TEXT, worker TEXT, finished REAL);
"""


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
        return (Path(folder) / STORE_NAME).exists()

    def meta(self) -> dict:
        return dict(self.db.execute("SELECT key, value FROM meta"))

    def claim(self, spec_hash: str, spec_json: str, total: int) -> None:
        """Bind the folder to a study; a folder holding another study is refused."""
        meta = self.meta()
        if meta and meta.get("spec_hash") != spec_hash:
            raise ConfigError(f"{self.path.parent}: holds a different study "
                              f"({meta.get('name', '?')}, {meta.get('spec_hash')}); use another --out")
        if not meta:
            name = json.loads(spec_json)["name"]
            with self.db:
                self.db.executemany("INSERT INTO meta VALUES (?, ?)", [
                    ("spec_hash", spec_hash), ("spec", spec_json), ("name", name),
                    ("total", str(total)), ("created", str(time.time()))])

    def done_ids(self) -> set[str]:
        return {row[0] for row in self.db.execute("SELECT point_id FROM results")}

    def commit(self, seq_of: dict, inputs_of: dict, results: list[dict]) -> None:
        with self.db:
            self.db.executemany(
                "INSERT OR IGNORE INTO results VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [(r["point_id"], seq_of[r["point_id"]], json.dumps(inputs_of[r["point_id"]]), r["status"],
                  json.dumps(r["metrics"]), r["error"], r["wall_s"], r["host"], r["worker"],
                  r["finished"]) for r in results])

    def counts(self) -> dict:
        rows = dict(self.db.execute("SELECT status, COUNT(*) FROM results GROUP BY status"))
        total = int(self.meta().get("total", 0))
        return {"done": rows.get("done", 0), "failed": rows.get("failed", 0),
                "total": total, "missing": total - rows.get("done", 0) - rows.get("failed", 0)}

    def rows(self):
        return self.db.execute("SELECT point_id, seq, inputs, status, metrics, error, wall_s, host, "
                               "worker, finished FROM results ORDER BY point_id")

    def close(self) -> None:
        self.db.close()
