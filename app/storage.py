"""SQLite storage: one file under the data directory, WAL, schema migrated by the app.

Each write is its own transaction and committed at once, so a killed server loses
nothing that was acknowledged.
"""

from __future__ import annotations

import json
import sqlite3
import threading
import time
from pathlib import Path

DB_NAME = "dualhoist.sqlite3"

# Append-only: migration i brings the schema from version i to i + 1.
MIGRATIONS = [
    """
    CREATE TABLE shaper_designs (
        name TEXT PRIMARY KEY,
        created REAL NOT NULL,
        params TEXT NOT NULL,      -- the design request that made it (JSON)
        times TEXT NOT NULL,       -- JSON list, s
        amplitudes TEXT NOT NULL,  -- JSON list
        spec TEXT
    );
    """,
]


class Store:
    """Thread-safe access to the project's SQLite file."""

    def __init__(self, data_dir: str | Path) -> None:
        self.dir = Path(data_dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.path = self.dir / DB_NAME
        self._lock = threading.Lock()
        self._db = sqlite3.connect(self.path, check_same_thread=False, isolation_level=None)
        self._db.row_factory = sqlite3.Row
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=NORMAL")
        self._db.execute("PRAGMA foreign_keys=ON")
        self._migrate()

    def _migrate(self) -> None:
        with self._lock:
            self._db.execute("CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL)")
            row = self._db.execute("SELECT version FROM schema_version").fetchone()
            version = row[0] if row else 0
            if row is None:
                self._db.execute("INSERT INTO schema_version VALUES (0)")
            for i in range(version, len(MIGRATIONS)):
                self._db.execute("BEGIN")
                for stmt in MIGRATIONS[i].split(";"):
                    if stmt.strip():
                        self._db.execute(stmt)
                self._db.execute("UPDATE schema_version SET version = ?", (i + 1,))
                self._db.execute("COMMIT")

    @property
    def version(self) -> int:
        return self._db.execute("SELECT version FROM schema_version").fetchone()[0]

    def close(self) -> None:
        with self._lock:
            self._db.close()

    # -- shaper designs --------------------------------------------------------------
    def save_design(
        self, name: str, params: dict, times: list, amplitudes: list, spec: str | None
    ) -> None:
        if not name or len(name) > 100:
            raise ValueError("name: give 1-100 characters")
        with self._lock:
            self._db.execute(
                "INSERT OR REPLACE INTO shaper_designs VALUES (?, ?, ?, ?, ?, ?)",
                (
                    name,
                    time.time(),
                    json.dumps(params),
                    json.dumps(list(times)),
                    json.dumps(list(amplitudes)),
                    spec,
                ),
            )

    def design(self, name: str) -> dict | None:
        with self._lock:
            row = self._db.execute(
                "SELECT * FROM shaper_designs WHERE name = ?", (name,)
            ).fetchone()
        return None if row is None else _design_row(row)

    def designs(self) -> list[dict]:
        with self._lock:
            rows = self._db.execute("SELECT * FROM shaper_designs ORDER BY name").fetchall()
        return [_design_row(r) for r in rows]

    def delete_design(self, name: str) -> bool:
        with self._lock:
            cur = self._db.execute("DELETE FROM shaper_designs WHERE name = ?", (name,))
        return cur.rowcount > 0


def _design_row(row: sqlite3.Row) -> dict:
    return {
        "name": row["name"],
        "created": row["created"],
        "params": json.loads(row["params"]),
        "times": json.loads(row["times"]),
        "amplitudes": json.loads(row["amplitudes"]),
        "spec": row["spec"],
    }
