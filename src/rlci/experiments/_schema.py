"""The schema of the results store and the checks made before a file is trusted.

See :mod:`rlci.experiments.store` for what the tables hold. A file is used as a store
only if it is empty or already an rlci store (its ``meta`` table names a schema
version), and only after SQLite's ``PRAGMA quick_check`` finds it intact: a foreign
database is refused before anything is written into it, and a damaged store is
refused before a resume could trust its list of finished jobs.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

DB_NAME = "results.sqlite"
"""File name of the database inside the output folder."""

SCHEMA_VERSION = 3
"""Version 2 added the sessions' ``pid``, ``state`` and ``heartbeat`` and the claims;
version 3 keys every job by its configuration (``jobs.config_id``) and packs each job's
records columns (``record_columns``). See :mod:`._migrate`."""

INT64_MAX = 2**63 - 1
"""The largest integer SQLite stores (INTEGER is a signed 64-bit number)."""

SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS configs (
    config_id    TEXT PRIMARY KEY,
    experiment   TEXT NOT NULL,
    config       TEXT NOT NULL,
    rlci_version TEXT NOT NULL,
    python       TEXT NOT NULL,
    numpy        TEXT NOT NULL,
    created_at   REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS sessions (
    session_id  INTEGER PRIMARY KEY AUTOINCREMENT,
    config_id   TEXT NOT NULL REFERENCES configs(config_id),
    experiment  TEXT NOT NULL,
    executor    TEXT NOT NULL,
    argv        TEXT NOT NULL,
    host        TEXT NOT NULL,
    started_at  REAL NOT NULL,
    finished_at REAL,
    n_done      INTEGER NOT NULL DEFAULT 0,
    n_failed    INTEGER NOT NULL DEFAULT 0,
    pid         INTEGER,
    state       TEXT,
    heartbeat   REAL
);
CREATE TABLE IF NOT EXISTS jobs (
    job_id       INTEGER PRIMARY KEY AUTOINCREMENT,
    key          TEXT NOT NULL UNIQUE,
    experiment   TEXT NOT NULL,
    setting_id   TEXT NOT NULL,
    setting      TEXT NOT NULL,
    runs         TEXT NOT NULL,
    seed         INTEGER NOT NULL,
    episodes     INTEGER NOT NULL,
    status       TEXT NOT NULL CHECK (status IN ('done', 'diverged', 'failed')),
    started_at   REAL NOT NULL,
    seconds      REAL NOT NULL,
    worker       TEXT NOT NULL,
    rlci_version TEXT NOT NULL,
    traceback    TEXT,
    diverged     TEXT NOT NULL DEFAULT '[]',
    session_id   INTEGER REFERENCES sessions(session_id),
    config_id    TEXT
);
CREATE INDEX IF NOT EXISTS jobs_by_experiment ON jobs (experiment, status);
CREATE TABLE IF NOT EXISTS records (
    job_id INTEGER NOT NULL REFERENCES jobs(job_id) ON DELETE CASCADE,
    name   TEXT NOT NULL,
    row    INTEGER NOT NULL,
    value,
    PRIMARY KEY (job_id, name, row)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS record_columns (
    job_id INTEGER NOT NULL REFERENCES jobs(job_id) ON DELETE CASCADE,
    name   TEXT NOT NULL,
    kind   TEXT NOT NULL CHECK (kind IN ('int64', 'float64', 'bool', 'text')),
    data   BLOB NOT NULL,
    PRIMARY KEY (job_id, name)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS trajectories (
    job_id    INTEGER NOT NULL REFERENCES jobs(job_id) ON DELETE CASCADE,
    run       INTEGER NOT NULL,
    episode   INTEGER NOT NULL,
    outcome   TEXT NOT NULL,
    positions TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS claims (
    key        TEXT PRIMARY KEY,
    session_id INTEGER NOT NULL REFERENCES sessions(session_id),
    claimed_at REAL NOT NULL
);
"""

DONE_STATUSES = ("done", "diverged")
"""Statuses of jobs that are not run again on resume."""


class NotAStore(sqlite3.DatabaseError):
    """An SQLite file that is not an rlci results store (nothing was written into it)."""


class DamagedStore(sqlite3.DatabaseError):
    """An rlci results store that SQLite's integrity check or rlci's own checks reject."""


def schema_version(db: sqlite3.Connection, path: Path) -> int | None:
    """The store's schema version; None for an empty file; NotAStore for anything else."""
    tables = {row[0] for row in db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    if not tables:
        return None
    version = None
    if "meta" in tables:
        row = db.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
        version = row[0] if row else None
    if version is None or not str(version).isdigit():
        shown = ", ".join(sorted(tables))
        raise NotAStore(
            f"{str(path)!r} is an SQLite database but not an rlci results store (its "
            f"tables: {shown}); nothing was written to it: choose another --out folder"
        )
    if int(version) > SCHEMA_VERSION:
        raise NotAStore(
            f"{str(path)!r} was written by a newer rlci (schema {version}, this rlci "
            f"reads up to {SCHEMA_VERSION}); upgrade rlci to use it"
        )
    return int(version)


def check_integrity(db: sqlite3.Connection, path: Path) -> None:
    """Raise DamagedStore unless ``PRAGMA quick_check`` finds the file intact."""
    try:
        problems = [row[0] for row in db.execute("PRAGMA quick_check(5)")]
    except sqlite3.DatabaseError as err:
        problems = [str(err)]
    if problems != ["ok"]:
        raise DamagedStore(
            f"{str(path)!r} is damaged and is not trusted ({problems[0]}); move it away "
            "and rerun into a fresh folder (sqlite3's .recover may rescue its rows)"
        )


def create_schema(db: sqlite3.Connection) -> None:
    """Create every table and index not yet there and record :data:`SCHEMA_VERSION`."""
    for statement in SCHEMA.split(";"):
        if statement.strip():
            db.execute(statement)
    db.execute("INSERT OR REPLACE INTO meta VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),))
