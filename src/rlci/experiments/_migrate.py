"""Bringing a results store of an older schema to this one, in the caller's transaction.

Version 1 to 2 adds the sessions' pid, state and heartbeat (the claims table is new).
Version 2 to 3 keys every job by its configuration: each configuration gets the id
:meth:`~rlci.experiments.Experiment.config_id` gives it now (a digest of the recorded
configuration without its job list), each of its jobs the key :func:`~.jobs.job_key`
gives with that id, and a job that several configurations shared (same setting, runs,
episodes and seed) is copied, with its records and trajectories, so that each
configuration holds its own. It also packs every job's records columns
(:mod:`._columns`). A configuration that cannot be parsed is left as it is, for the
reader to report as damaged. A migration runs completely or not at all.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Callable
from typing import Any

from rlci.experiments._columns import pack_job_columns
from rlci.experiments._schema import SCHEMA_VERSION, create_schema
from rlci.experiments.jobs import config_digest, job_key

_JOB_FIELDS = (
    "experiment, setting_id, setting, runs, seed, episodes, status, started_at, seconds,"
    " worker, rlci_version, traceback, diverged, session_id"
)
"""The ``jobs`` columns a copy of a shared job takes over unchanged."""


def _add_column(db: sqlite3.Connection, table: str, column: str, declaration: str) -> None:
    """``ALTER TABLE table ADD COLUMN column declaration`` unless it is there."""
    present = {row[1] for row in db.execute(f"PRAGMA table_info({table})")}
    if column not in present:
        db.execute(f"ALTER TABLE {table} ADD COLUMN {column} {declaration}")


def _to_2(db: sqlite3.Connection) -> None:
    """Sessions get a pid, a state and a heartbeat."""
    for column, declaration in (("pid", "INTEGER"), ("state", "TEXT"), ("heartbeat", "REAL")):
        _add_column(db, "sessions", column, declaration)


def _rekeyed_jobs(config: dict[str, Any], old_id: str, new_id: str) -> dict[str, str]:
    """Key of schema 2 (or with ``old_id``) -> key with ``new_id``, for every job the
    configuration expands to."""
    runs, per_job = config["runs"], config["runs_per_job"]
    episodes, seed = config["episodes"], config["seed"]
    keys = {}
    for setting in config["settings"]:
        for start in range(0, runs, per_job):
            batch = list(range(start, min(start + per_job, runs)))
            new = job_key(setting, batch, episodes, seed, new_id)
            for old_config in ("", old_id):
                keys[job_key(setting, batch, episodes, seed, old_config)] = new
    return keys


def _parsed(text: str) -> dict[str, Any] | None:
    """A recorded configuration with the fields a job list follows from, or None."""
    try:
        config = json.loads(text)
    except ValueError:
        return None
    needed = {"runs": int, "runs_per_job": int, "episodes": int, "seed": int, "settings": list}
    if not isinstance(config, dict) or not isinstance(config.get("jobs"), list):
        return None
    if not all(isinstance(config.get(name), kind) for name, kind in needed.items()):
        return None
    if config["runs_per_job"] < 1 or not all(isinstance(s, dict) for s in config["settings"]):
        return None
    return config


def _copy_job(db: sqlite3.Connection, job_id: int, key: str, config_id: str) -> None:
    """A copy of job ``job_id`` (row, records, trajectories) under ``key``/``config_id``."""
    cursor = db.execute(
        f"INSERT INTO jobs (key, config_id, {_JOB_FIELDS}) "
        f"SELECT ?, ?, {_JOB_FIELDS} FROM jobs WHERE job_id = ?",
        (key, config_id, job_id),
    )
    copy = cursor.lastrowid
    db.execute(
        "INSERT INTO records SELECT ?, name, row, value FROM records WHERE job_id = ?",
        (copy, job_id),
    )
    db.execute(
        "INSERT INTO trajectories SELECT ?, run, episode, outcome, positions "
        "FROM trajectories WHERE job_id = ? ORDER BY rowid",
        (copy, job_id),
    )


def _rekey_configs(db: sqlite3.Connection) -> None:
    """Every configuration under its current id, every job under its configuration."""
    job_ids = dict(db.execute("SELECT key, job_id FROM jobs"))
    current: dict[int, str] = {}  # job_id -> its key once a configuration took it
    configs = db.execute("SELECT * FROM configs ORDER BY created_at, config_id").fetchall()
    for old_id, experiment, text, *rest in configs:
        config = _parsed(text)
        if config is None:
            continue
        new_id = config_digest({k: v for k, v in config.items() if k != "jobs"})
        keys = _rekeyed_jobs(config, old_id, new_id)
        old_keys = [str(k) for k in config["jobs"]]
        if new_id != old_id:
            new_config = {**config, "jobs": [keys.get(k, k) for k in old_keys]}
            db.execute(
                "INSERT OR IGNORE INTO configs VALUES (?, ?, ?, ?, ?, ?, ?)",
                (new_id, experiment, json.dumps(new_config, sort_keys=True), *rest),
            )
            db.execute("UPDATE sessions SET config_id = ? WHERE config_id = ?", (new_id, old_id))
            db.execute("DELETE FROM configs WHERE config_id = ?", (old_id,))
        for old in old_keys:
            job_id, new = job_ids.get(old), keys.get(old, old)
            if job_id is None or current.get(job_id) == new:
                continue
            if job_id in current:  # shared with a configuration rekeyed before
                _copy_job(db, job_id, new, new_id)
                continue
            db.execute(
                "UPDATE jobs SET key = ?, config_id = ? WHERE job_id = ?", (new, new_id, job_id)
            )
            current[job_id] = new


def _to_3(db: sqlite3.Connection) -> None:
    """Jobs keyed by their configuration; records columns packed."""
    _add_column(db, "jobs", "config_id", "TEXT")
    create_schema(db)
    _rekey_configs(db)
    db.execute("DELETE FROM claims")  # claims name the old keys; no live session holds them
    packed = {row[0] for row in db.execute("SELECT DISTINCT job_id FROM record_columns")}
    for (job_id,) in db.execute("SELECT job_id FROM jobs ORDER BY job_id").fetchall():
        if job_id not in packed:
            pack_job_columns(db, job_id)


_STEPS: dict[int, Callable[[sqlite3.Connection], None]] = {1: _to_2, 2: _to_3}
"""The step that brings a store of schema version ``v`` to ``v + 1``."""


def migrate(db: sqlite3.Connection, version: int | None) -> None:
    """Create the schema (``version`` None) or bring it from ``version`` to the current one.

    Runs inside the caller's transaction, so a store is migrated completely or not at all.
    """
    for step in range(version or SCHEMA_VERSION, SCHEMA_VERSION):
        _STEPS[step](db)
    create_schema(db)
