"""The results store: one SQLite database, ``results.sqlite``, in the output folder.

Tables (WAL journal, so a reader such as ``rlci report`` never blocks the runner):

``configs``
    One row per distinct experiment configuration (``config_id`` is a digest of it):
    the full configuration as JSON, recorded before the first job runs (CleanRL's
    habit), with the rlci, Python and numpy versions.
``sessions``
    One row per ``rlci run`` invocation: its configuration, executor, command line,
    host and pid, start and end time, how many jobs it finished or lost, its ``state``
    (``running``, ``finished`` or ``interrupted``: a session whose process died without
    closing it, e.g. by SIGKILL, is closed as interrupted by the next run) and a
    ``heartbeat`` (the last time it claimed or stored a job).
``jobs``
    One row per finished job: its ``key`` (unique; see
    :attr:`rlci.experiments.jobs.Job.key`: it names the job's configuration, so a run
    of another configuration stores its jobs beside the earlier ones), the
    ``config_id`` it belongs to, experiment, setting id and setting as JSON, the run
    indices and seed, episodes, ``status`` (``done``, ``diverged`` or ``failed``), start
    time, seconds, worker, rlci version, traceback of a failure and the diverged runs.
``records``
    The jobs' record tables in long ("tidy") form: one row per (job, row, column) with
    the value in SQLite's dynamic typing; for RL experiments a row of a job's table is
    one episode of one run. Example::

        SELECT r.value FROM records r JOIN jobs j USING (job_id)
        WHERE j.setting_id = 'exploration/bootstrap_ucb/window=100' AND r.name = 'steps';
``record_columns``
    The same values packed one column of one job per row (:mod:`._columns`), written in
    the same transaction: what :meth:`ResultsStore.load` reads.
``trajectories``
    A few trajectories per job: run, episode, outcome and the positions as JSON.
``claims``
    The jobs a live session is running: one row per job key, taken in a transaction
    just before the job is submitted and removed when it is stored, so two runs on one
    folder split the jobs. A claim of a dead session is taken over: one whose heartbeat
    (refreshed every :data:`HEARTBEAT_SECONDS` by the running session, see
    :class:`Heartbeat`) is older than :data:`CLAIM_LEASE_SECONDS`, whatever its pid
    says (a pid is reused), or, on this host, whose process is gone.

Each finished job (its ``jobs`` row, records and trajectories) is written in ONE
transaction, so a run killed at any moment, SIGKILL included, loses only the jobs that
were in flight; resuming skips every job whose key has status ``done`` or ``diverged``
(both are deterministic; a ``failed`` job is retried). A file is trusted only if it is
an rlci store that passes ``PRAGMA quick_check`` (see :mod:`._schema`).
"""

from __future__ import annotations

import json
import os
import platform
import socket
import sqlite3
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rlci import __version__
from rlci.experiments._columns import packed_rows
from rlci.experiments._migrate import migrate
from rlci.experiments._schema import (
    DB_NAME,
    DONE_STATUSES,
    SCHEMA_VERSION,
    DamagedStore,
    NotAStore,
    check_integrity,
    schema_version,
)
from rlci.experiments._sessions import (
    _BUSY_SECONDS,
    CLAIM_LEASE_SECONDS,
    HEARTBEAT_SECONDS,
    Claim,
    Claims,
    Heartbeat,
    Holder,
    close_dead_sessions,
    worker_name,
)
from rlci.experiments._store_reading import StoreReader
from rlci.experiments.experiment import Experiment
from rlci.experiments.jobs import JobResult
from rlci.experiments.setting import Setting

__all__ = [
    "CLAIM_LEASE_SECONDS",
    "DB_NAME",
    "DONE_STATUSES",
    "HEARTBEAT_SECONDS",
    "Claim",
    "DamagedStore",
    "Heartbeat",
    "Holder",
    "JobRecord",
    "NotAStore",
    "ResultsStore",
    "db_path",
    "worker_name",
]


@dataclass(frozen=True)
class JobRecord:
    """What a finished (or failed) job's row holds, as the runner hands it to the store."""

    key: str
    experiment: str
    setting: Setting
    runs: tuple[int, ...]
    seed: int
    episodes: int
    status: str
    started_at: float
    seconds: float
    worker: str
    traceback: str | None
    result: JobResult | None
    config_id: str = ""


def db_path(out_dir: str | os.PathLike[str]) -> Path:
    """Path of the database in ``out_dir``."""
    return Path(out_dir) / DB_NAME


class ResultsStore(Claims, StoreReader):
    """The SQLite results store of one output folder (see the module docstring).

    Open with :meth:`open` (creates the folder and schema) or :meth:`open_existing`
    (for the report: FileNotFoundError if there is no database). Either refuses a file
    that is not an rlci store (:class:`NotAStore`, before writing anything) or fails
    SQLite's integrity check (:class:`DamagedStore`). Use as a context manager, or call
    :meth:`close`.
    """

    def __init__(self, connection: sqlite3.Connection, path: Path) -> None:
        self._db = connection
        self.path = path

    @classmethod
    def open(cls, out_dir: str | os.PathLike[str]) -> ResultsStore:
        """Open (creating if needed) ``out_dir/results.sqlite``, migrated to this schema."""
        path = db_path(out_dir)
        path.parent.mkdir(parents=True, exist_ok=True)
        db = sqlite3.connect(path, isolation_level=None, timeout=_BUSY_SECONDS)
        try:
            version = schema_version(db, path)
            if version is not None:
                check_integrity(db, path)
            _configure(db)
            store = cls(db, path)
            with store._transaction():
                migrate(db, schema_version(db, path))
        except BaseException:
            db.close()
            raise
        return store

    @classmethod
    def open_existing(cls, out_dir: str | os.PathLike[str]) -> ResultsStore:
        """Open an existing store to read it (FileNotFoundError naming the path otherwise).

        A store in a folder this process cannot write (a read-only mount, an archive) is
        opened immutable: SQLite then needs no ``-shm`` file and takes no lock. Its
        ``-wal`` must then be empty (a store is checkpointed when its last run closes);
        a store with un-checkpointed transactions there is refused by name. A writable
        store of an older schema is migrated first (one transaction, see
        :mod:`._migrate`); a read-only one is read as it is.
        """
        path = db_path(out_dir)
        if not path.is_file():
            raise FileNotFoundError(
                f"no results database at {str(path)!r}; run an experiment "
                "first (rlci run EXPERIMENT --out DIR)"
            )
        read_only = _read_only(path)
        db = _connect_immutable(path) if read_only else _connect(path)
        try:
            version = schema_version(db, path)
            if version is None:
                raise NotAStore(f"{str(path)!r} is an empty database, not an rlci results store")
            check_integrity(db, path)
            store = cls(db, path)
            if not read_only:
                _configure(db)
                if version < SCHEMA_VERSION:
                    with store._transaction():
                        migrate(db, schema_version(db, path))
        except BaseException:
            db.close()
            raise
        return store

    def close(self) -> None:
        """Close the connection."""
        self._db.close()

    def __enter__(self) -> ResultsStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @contextmanager
    def _transaction(self) -> Iterator[sqlite3.Connection]:
        """BEGIN IMMEDIATE ... COMMIT (ROLLBACK on error)."""
        self._db.execute("BEGIN IMMEDIATE")
        try:
            yield self._db
        except BaseException:
            self._db.execute("ROLLBACK")
            raise
        self._db.execute("COMMIT")

    # ------------------------------------------------------------------ sessions

    def record_config(
        self, experiment: Experiment, *, executor: str, argv: Sequence[str]
    ) -> tuple[str, int]:
        """Record the configuration (once) and open a session; returns (config_id, session).

        Sessions of dead processes (killed before they could close, e.g. by SIGKILL)
        are closed first as ``interrupted``, and their claims released.
        """
        config_id = experiment.config_id()
        now = time.time()
        with self._transaction() as db:
            close_dead_sessions(db, now)
            db.execute(
                "INSERT OR IGNORE INTO configs VALUES (?, ?, ?, ?, ?, ?, ?)",
                (
                    config_id,
                    experiment.name,
                    json.dumps(experiment.config(), sort_keys=True),
                    __version__,
                    platform.python_version(),
                    np.__version__,
                    now,
                ),
            )
            cursor = db.execute(
                "INSERT INTO sessions (config_id, experiment, executor, argv, host, started_at,"
                " pid, state, heartbeat) VALUES (?, ?, ?, ?, ?, ?, ?, 'running', ?)",
                (
                    config_id,
                    experiment.name,
                    executor,
                    json.dumps(list(argv)),
                    socket.gethostname(),
                    now,
                    os.getpid(),
                    now,
                ),
            )
        assert cursor.lastrowid is not None  # sqlite always sets it after an INSERT
        return config_id, cursor.lastrowid

    # ------------------------------------------------------------------ claims

    def done_keys(self, keys: Sequence[str]) -> set[str]:
        """The keys among ``keys`` whose job is done or diverged (skipped on resume)."""
        done = {
            row[0]
            for row in self._db.execute("SELECT key FROM jobs WHERE status IN ('done', 'diverged')")
        }
        return done.intersection(keys)

    def diverged_jobs(self, keys: Sequence[str]) -> dict[str, list[int]]:
        """The keys among ``keys`` stored as diverged, with their diverged runs."""
        wanted = set(keys)
        out: dict[str, list[int]] = {}
        for key, diverged in self._db.execute(
            "SELECT key, diverged FROM jobs WHERE status = 'diverged'"
        ):
            if key in wanted:
                try:
                    runs = json.loads(diverged)
                except ValueError:
                    runs = []
                out[key] = [int(r) for r in runs] if isinstance(runs, list) else []
        return out

    # ------------------------------------------------------------------ jobs

    def write_job(self, record: JobRecord, *, session_id: int | None = None) -> None:
        """Write one job's row, records and trajectories in ONE transaction (and release
        its claim)."""
        result = record.result
        diverged = list(result.diverged) if result is not None else []
        with self._transaction() as db:
            db.execute("DELETE FROM jobs WHERE key = ?", (record.key,))
            cursor = db.execute(
                "INSERT INTO jobs (key, experiment, setting_id, setting, runs, seed, episodes,"
                " status, started_at, seconds, worker, rlci_version, traceback, diverged,"
                " session_id, config_id) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    record.key,
                    record.experiment,
                    record.setting.id,
                    json.dumps(record.setting.to_json(), sort_keys=True),
                    json.dumps(list(record.runs)),
                    record.seed,
                    record.episodes,
                    record.status,
                    record.started_at,
                    record.seconds,
                    record.worker,
                    __version__,
                    record.traceback,
                    json.dumps(diverged),
                    session_id,
                    record.config_id or None,
                ),
            )
            job_id = cursor.lastrowid
            assert job_id is not None  # sqlite always sets it after an INSERT
            db.execute("DELETE FROM claims WHERE key = ?", (record.key,))
            if session_id is not None:
                db.execute(
                    "UPDATE sessions SET heartbeat = ? WHERE session_id = ?",
                    (time.time(), session_id),
                )
            if result is None:
                return
            for name, values in result.records.items():
                db.executemany(
                    "INSERT INTO records (job_id, name, row, value) VALUES (?, ?, ?, ?)",
                    ((job_id, name, row, value) for row, value in enumerate(values.tolist())),
                )
            db.executemany(
                "INSERT INTO record_columns VALUES (?, ?, ?, ?)",
                packed_rows(job_id, result.records),
            )
            db.executemany(
                "INSERT INTO trajectories VALUES (?, ?, ?, ?, ?)",
                (
                    (
                        job_id,
                        t.run,
                        t.episode,
                        t.outcome,
                        json.dumps(np.asarray(t.positions, dtype=np.float64).tolist()),
                    )
                    for t in result.trajectories
                ),
            )


def _read_only(path: Path) -> bool:
    """Whether the store's folder or file cannot be written by this process."""
    return not (os.access(path.parent, os.W_OK) and os.access(path, os.W_OK))


def _connect(path: Path) -> sqlite3.Connection:
    """A read-write connection in autocommit mode."""
    return sqlite3.connect(path, isolation_level=None, timeout=_BUSY_SECONDS)


def _connect_immutable(path: Path) -> sqlite3.Connection:
    """A connection to a store on read-only media (``immutable=1``: no -shm, no locks)."""
    wal = path.with_name(path.name + "-wal")
    if wal.exists() and wal.stat().st_size > 0:
        raise DamagedStore(
            f"{str(path)!r} is read-only and its write-ahead log {wal.name} still holds "
            "transactions; copy the folder to writable storage and read it there"
        )
    uri = f"{path.resolve().as_uri()}?immutable=1"
    return sqlite3.connect(uri, uri=True, isolation_level=None)


def _configure(db: sqlite3.Connection) -> None:
    """Autocommit (explicit transactions), WAL, foreign keys on."""
    db.execute("PRAGMA journal_mode=WAL")
    # NORMAL is durable against a killed process (only an OS crash can lose the last commit).
    db.execute("PRAGMA synchronous=NORMAL")
    db.execute("PRAGMA foreign_keys=ON")
