"""Live sessions and their claims: the half of the results store that splits the work.

A session is one ``rlci run``; it claims each job just before submitting it, so two runs
on one folder split the jobs (see :mod:`rlci.experiments.store` for the tables). A
claim of a dead session is taken over: one whose heartbeat (refreshed every
:data:`HEARTBEAT_SECONDS` by the running session's :class:`Heartbeat`) is older than
:data:`CLAIM_LEASE_SECONDS`, whatever its pid says (a pid is reused), or, on this host,
whose process is gone.
"""

from __future__ import annotations

import os
import socket
import sqlite3
import threading
import time
from collections.abc import Sequence
from contextlib import AbstractContextManager
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, TypeAlias

Claim: TypeAlias = Literal["claimed", "done", "taken"]
"""What :meth:`Claims.claim` found: the job is now ours, already stored, or being run by
another live session."""

CLAIM_LEASE_SECONDS = 600.0
"""How long a claim holds without a heartbeat, on any host and whatever its pid says."""

HEARTBEAT_SECONDS = 30.0
"""How often a running session refreshes its heartbeat (:class:`Heartbeat`): twenty
beats per lease, so a busy machine or a long transaction never lets a live claim lapse."""

_BUSY_SECONDS = 30.0
"""How long a connection waits for another writer's transaction to end."""


@dataclass(frozen=True)
class Holder:
    """A live session holding claims another run waits for (what the wait names)."""

    session_id: int
    host: str
    pid: int | None
    heartbeat: float | None
    n_jobs: int

    def describe(self, now: float) -> str:
        """``session S (host H, pid P, heartbeat T s ago; taken over in U s)``."""
        beat = self.heartbeat if self.heartbeat is not None else now
        age = max(0.0, now - beat)
        left = max(0.0, CLAIM_LEASE_SECONDS - age)
        return (
            f"{self.n_jobs} job(s) claimed by session {self.session_id} (host {self.host}, "
            f"pid {self.pid}, last heartbeat {age:.0f} s ago; taken over if it stays silent "
            f"for {left:.0f} s more)"
        )


class Heartbeat:
    """A thread that refreshes the heartbeat of ``session_ids`` every ``seconds``.

    It keeps a session's claims alive while its jobs run, however long one takes: the
    runner's own thread is busy in the job (serial executor) or waiting for a worker.
    It writes through its own connection; a beat that cannot get the database (another
    writer holds it longer than the busy timeout) is skipped, the next one retries.
    """

    def __init__(
        self, path: Path, session_ids: Sequence[int], seconds: float = HEARTBEAT_SECONDS
    ) -> None:
        self._path = path
        self._ids = tuple(session_ids)
        self._seconds = seconds
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="rlci-heartbeat", daemon=True)

    def __enter__(self) -> Heartbeat:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=_BUSY_SECONDS + self._seconds)

    def _run(self) -> None:
        """Beat until stopped."""
        db = sqlite3.connect(self._path, isolation_level=None, timeout=_BUSY_SECONDS)
        try:
            while not self._stop.wait(self._seconds):
                try:
                    db.executemany(
                        "UPDATE sessions SET heartbeat = ? "
                        "WHERE session_id = ? AND finished_at IS NULL",
                        [(time.time(), sid) for sid in self._ids],
                    )
                except sqlite3.Error:
                    continue
        finally:
            db.close()


def _alive(
    host: str, pid: int | None, finished_at: float | None, heartbeat: float | None, now: float
) -> bool:
    """Whether a session may still be running.

    A session is dead once closed, or once its heartbeat (refreshed every
    :data:`HEARTBEAT_SECONDS` while it runs) is older than :data:`CLAIM_LEASE_SECONDS`,
    whatever its pid says: a pid is reused by unrelated processes, so a live process
    with that pid proves nothing. On this host a session whose process is gone (signal
    0) is dead at once, without waiting for the lease.
    """
    if finished_at is not None:
        return False
    if heartbeat is None or not now - heartbeat < CLAIM_LEASE_SECONDS:
        return False
    if host != socket.gethostname():
        return True
    if pid is None:  # a session of an rlci without pids cannot be asked
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    return True


def close_dead_sessions(db: sqlite3.Connection, now: float) -> None:
    """Close every unfinished session whose process is gone, as ``interrupted``."""
    rows = db.execute(
        "SELECT session_id, host, pid, heartbeat FROM sessions WHERE finished_at IS NULL"
    ).fetchall()
    for session_id, host, pid, heartbeat in rows:
        if _alive(host, pid, None, heartbeat, now):
            continue
        db.execute(
            "UPDATE sessions SET state = 'interrupted', finished_at = MAX(started_at, "
            "COALESCE((SELECT MAX(started_at + seconds) FROM jobs WHERE session_id = ?), 0)),"
            " n_done = (SELECT COUNT(*) FROM jobs WHERE session_id = ? AND status = 'done'),"
            " n_failed = (SELECT COUNT(*) FROM jobs WHERE session_id = ? AND status != 'done')"
            " WHERE session_id = ?",
            (session_id, session_id, session_id, session_id),
        )
        db.execute("DELETE FROM claims WHERE session_id = ?", (session_id,))


def worker_name() -> str:
    """``host:pid`` of the current process (recorded per job)."""
    return f"{socket.gethostname()}:{os.getpid()}"


class Claims:
    """The sessions-and-claims half of :class:`~rlci.experiments.store.ResultsStore`."""

    _db: sqlite3.Connection

    def _transaction(self) -> AbstractContextManager[sqlite3.Connection]:
        """BEGIN IMMEDIATE ... COMMIT: given by the store."""
        raise NotImplementedError

    def finish_session(
        self, session_id: int, *, n_done: int, n_failed: int, interrupted: bool = False
    ) -> None:
        """Close a session with its end time, counts and state; release its claims."""
        state = "interrupted" if interrupted else "finished"
        with self._transaction() as db:
            db.execute(
                "UPDATE sessions SET finished_at = ?, n_done = ?, n_failed = ?, state = ? "
                "WHERE session_id = ?",
                (time.time(), n_done, n_failed, state, session_id),
            )
            db.execute("DELETE FROM claims WHERE session_id = ?", (session_id,))

    def claim(self, key: str, session_id: int) -> Claim:
        """Claim the job ``key`` for ``session_id`` unless it is done or another live
        session holds it (one claim per job, so concurrent runs split the work)."""
        now = time.time()
        with self._transaction() as db:
            done = db.execute(
                "SELECT 1 FROM jobs WHERE key = ? AND status IN ('done', 'diverged')", (key,)
            ).fetchone()
            if done:
                return "done"
            holder = db.execute(
                "SELECT s.session_id, s.host, s.pid, s.finished_at, s.heartbeat "
                "FROM claims c JOIN sessions s USING (session_id) WHERE c.key = ?",
                (key,),
            ).fetchone()
            if holder is not None and holder[0] != session_id:
                _, host, pid, finished_at, heartbeat = holder
                if _alive(host, pid, finished_at, heartbeat, now):
                    return "taken"
            db.execute("INSERT OR REPLACE INTO claims VALUES (?, ?, ?)", (key, session_id, now))
            db.execute("UPDATE sessions SET heartbeat = ? WHERE session_id = ?", (now, session_id))
        return "claimed"

    def holders(self, keys: Sequence[str]) -> list[Holder]:
        """The live sessions holding claims on any of ``keys``, with their job counts."""
        now = time.time()
        wanted = set(keys)
        counts: dict[int, int] = {}
        info: dict[int, tuple[str, int | None, float | None, float | None]] = {}
        for key, session_id, host, pid, finished_at, heartbeat in self._db.execute(
            "SELECT c.key, s.session_id, s.host, s.pid, s.finished_at, s.heartbeat "
            "FROM claims c JOIN sessions s USING (session_id)"
        ):
            if key in wanted and _alive(host, pid, finished_at, heartbeat, now):
                counts[session_id] = counts.get(session_id, 0) + 1
                info[session_id] = (host, pid, heartbeat, finished_at)
        return [
            Holder(sid, info[sid][0], info[sid][1], info[sid][2], counts[sid])
            for sid in sorted(counts)
        ]
