"""SQLite storage: one file under the data directory, WAL, schema migrated by the app.

Each write is its own transaction and committed at once, so a killed server loses
nothing that was acknowledged.
"""

from __future__ import annotations

import copy
import json
import os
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
    """
    CREATE TABLE participants (
        id TEXT PRIMARY KEY,
        created REAL NOT NULL,
        notes TEXT DEFAULT ''
    );
    CREATE TABLE studies (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        created REAL NOT NULL,
        protocol TEXT NOT NULL,   -- protocol name
        definition TEXT NOT NULL, -- the protocol as run (JSON), with its seed
        seed INTEGER NOT NULL
    );
    CREATE TABLE trials (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        study_id INTEGER REFERENCES studies(id),
        participant_id TEXT REFERENCES participants(id),
        number INTEGER NOT NULL,
        practice INTEGER NOT NULL DEFAULT 0,
        status TEXT NOT NULL,     -- running, done, aborted
        started REAL NOT NULL,    -- wall clock
        setting TEXT NOT NULL,    -- shaped / unshaped
        pendant_mode TEXT NOT NULL,
        distance_m REAL NOT NULL,
        payload_mass REAL NOT NULL,
        completion_time_s REAL,
        collisions INTEGER,
        button_pushes INTEGER,
        max_sway_deg REAL,
        final_sway_deg REAL,
        path_length_m REAL,
        details TEXT              -- JSON: pushes per button, shapers, configuration, notes
    );
    CREATE TABLE events (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        trial_id INTEGER NOT NULL REFERENCES trials(id),
        sim_time REAL NOT NULL,
        wall_time REAL NOT NULL,
        source TEXT NOT NULL,
        action TEXT NOT NULL,
        axis TEXT, direction INTEGER, unit TEXT, detail TEXT
    );
    CREATE INDEX trials_by_study ON trials(study_id);
    CREATE INDEX events_by_trial ON events(trial_id);
    """,
    """
    ALTER TABLE trials ADD COLUMN owner TEXT;  -- 'pid:start ticks' of the process running it
    """,
    """
    CREATE TABLE trial_records (
        trial_id INTEGER PRIMARY KEY REFERENCES trials(id),
        columns TEXT NOT NULL,  -- JSON list: app.live.record.RECORD_COLUMNS as written
        rows INTEGER NOT NULL,
        data BLOB NOT NULL      -- zlib of the float64 rows (app.live.record.pack)
    );
    """,
    """
    ALTER TABLE trials ADD COLUMN crane INTEGER NOT NULL DEFAULT 1;  -- serve --cranes: which
    """,
]


def _process_start(pid: int) -> str | None:
    """The process's start time in clock ticks since boot (/proc), None if it is gone."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return None


def _owner_alive(owner: str | None) -> bool:
    """Is the process that wrote 'pid:start' still the same live process?"""
    if not owner:
        return False
    pid, _, start = owner.partition(":")
    try:
        pid_n = int(pid)
        os.kill(pid_n, 0)
    except (ValueError, ProcessLookupError):
        return False
    except PermissionError:
        pass  # alive, another user's
    return start in ("", _process_start(pid_n))  # a reused pid has another start time


OWNER = f"{os.getpid()}:{_process_start(os.getpid()) or ''}"


class Store:
    """Thread-safe access to the project's SQLite file.

    Opening it marks the trials left `running` by a process that is gone as aborted,
    whichever command opens it (serve, study run, report, ...).
    """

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
        self.aborted_at_open = self.abort_stale()

    crane = 1  # the station whose trials this handle writes (serve --cranes)

    def for_crane(self, crane: int) -> Store:
        """This database for station `crane`: the same file, connection and lock, with
        the crane written into every trial it starts."""
        if not (isinstance(crane, int) and crane >= 1):
            raise ValueError(f"crane: a station number from 1, got {crane!r}")
        view = copy.copy(self)
        view.crane = crane
        return view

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

    # -- studies and trials ----------------------------------------------------------
    def add_participant(self, pid: str, notes: str = "") -> None:
        with self._lock:
            self._db.execute(
                "INSERT OR IGNORE INTO participants VALUES (?, ?, ?)", (pid, time.time(), notes)
            )

    def add_study(self, protocol: str, definition: dict, seed: int) -> int:
        with self._lock:
            cur = self._db.execute(
                "INSERT INTO studies (created, protocol, definition, seed) VALUES (?, ?, ?, ?)",
                (time.time(), protocol, json.dumps(definition), seed),
            )
            return int(cur.lastrowid)

    def start_trial(self, row: dict) -> int:
        """Insert a running trial (so a crash leaves a trace), return its id."""
        cols = (
            "study_id",
            "participant_id",
            "number",
            "practice",
            "status",
            "started",
            "setting",
            "pendant_mode",
            "distance_m",
            "payload_mass",
            "owner",
            "crane",
        )
        row = {**row, "owner": OWNER, "crane": self.crane}
        with self._lock:
            self._db.execute(
                "INSERT OR IGNORE INTO participants VALUES (?, ?, '')",
                (row["participant_id"], time.time()),
            )
            cur = self._db.execute(
                f"INSERT INTO trials ({', '.join(cols)}) VALUES ({', '.join('?' * len(cols))})",
                tuple(row[c] for c in cols),
            )
            return int(cur.lastrowid)

    def finish_trial(
        self, trial_id: int, result: dict, events: list[dict],
        record: tuple[list[str], int, bytes] | None = None,
    ) -> None:  # fmt: skip
        """Results, the event log and the motion record (columns, rows, packed data) in
        one transaction, committed at once."""
        with self._lock:
            self._db.execute("BEGIN")
            self._db.execute(
                "UPDATE trials SET status=?, completion_time_s=?, collisions=?, button_pushes=?,"
                " max_sway_deg=?, final_sway_deg=?, path_length_m=?, details=? WHERE id=?",
                (
                    result["status"],
                    result.get("completion_time_s"),
                    result.get("collisions"),
                    result.get("button_pushes"),
                    result.get("max_sway_deg"),
                    result.get("final_sway_deg"),
                    result.get("path_length_m"),
                    json.dumps(result.get("details", {})),
                    trial_id,
                ),
            )
            self._db.executemany(
                "INSERT INTO events (trial_id, sim_time, wall_time, source, action, axis,"
                " direction, unit, detail) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [
                    (
                        trial_id,
                        e["sim_time"],
                        e["wall_time"],
                        e["source"],
                        e["action"],
                        e.get("axis", ""),
                        e.get("direction", 0),
                        e.get("unit", ""),
                        e.get("detail", ""),
                    )
                    for e in events
                ],
            )
            if record is not None:
                cols, n, data = record
                self._db.execute(
                    "INSERT OR REPLACE INTO trial_records VALUES (?, ?, ?, ?)",
                    (trial_id, json.dumps(list(cols)), int(n), data),
                )
            self._db.execute("COMMIT")

    def record(self, trial_id: int) -> tuple[list[str], int, bytes] | None:
        """A trial's motion record as stored (columns, rows, packed data), or None."""
        with self._lock:
            r = self._db.execute(
                "SELECT columns, rows, data FROM trial_records WHERE trial_id = ?", (trial_id,)
            ).fetchone()
        return None if r is None else (json.loads(r["columns"]), int(r["rows"]), bytes(r["data"]))

    def abort_stale(self) -> int:
        """Mark trials whose process is gone (killed mid-trial) aborted; returns how many."""
        with self._lock:
            rows = self._db.execute("SELECT id, owner FROM trials WHERE status='running'")
            stale = [r["id"] for r in rows.fetchall() if not _owner_alive(r["owner"])]
            for trial_id in stale:
                self._db.execute(
                    "UPDATE trials SET status='aborted',"
                    " details=json_object('reason', 'its process stopped mid-trial')"
                    " WHERE id=? AND status='running'",
                    (trial_id,),
                )
            return len(stale)

    def trials(self, study_id: int | None = None) -> list[dict]:
        q, args = "SELECT * FROM trials", ()
        if study_id is not None:
            q, args = q + " WHERE study_id = ?", (study_id,)
        with self._lock:
            rows = self._db.execute(q + " ORDER BY id", args).fetchall()
        out = []
        for r in rows:
            d = dict(r)
            d["details"] = json.loads(d["details"]) if d["details"] else {}
            out.append(d)
        return out

    def events(self, trial_id: int | None = None) -> list[dict]:
        q, args = "SELECT * FROM events", ()
        if trial_id is not None:
            q, args = q + " WHERE trial_id = ?", (trial_id,)
        with self._lock:
            return [dict(r) for r in self._db.execute(q + " ORDER BY id", args).fetchall()]

    def studies(self) -> list[dict]:
        with self._lock:
            rows = self._db.execute("SELECT * FROM studies ORDER BY id").fetchall()
        return [{**dict(r), "definition": json.loads(r["definition"])} for r in rows]


def _design_row(row: sqlite3.Row) -> dict:
    return {
        "name": row["name"],
        "created": row["created"],
        "params": json.loads(row["params"]),
        "times": json.loads(row["times"]),
        "amplitudes": json.loads(row["amplitudes"]),
        "spec": row["spec"],
    }
