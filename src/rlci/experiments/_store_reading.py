"""Reading the results store: what ``rlci report``, the analyses and the data frames get.

A folder holds any number of configurations of each experiment (each ``rlci run`` with
other runs, episodes, seed or parameters records one); :meth:`StoreReader.configs` lists
them in the order they were first run and :meth:`StoreReader.load` reads one (by
default the latest), checked row by row (:mod:`._store_checks`).
"""

from __future__ import annotations

import json
import math
import sqlite3
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rlci.experiments._columns import column_array, unpacked
from rlci.experiments._config_diff import short_id
from rlci.experiments._schema import DONE_STATUSES, DamagedStore
from rlci.experiments._store_checks import StoredJob, checked_config, checked_job, is_int
from rlci.experiments.jobs import Trajectory
from rlci.experiments.setting import Setting
from rlci.experiments.types import ExperimentData, SettingData


class StoreReader:
    """The reading half of :class:`~rlci.experiments.store.ResultsStore`."""

    _db: sqlite3.Connection
    path: Path

    def experiments(self) -> list[str]:
        """Experiments with a recorded session, in order of first appearance."""
        rows = self._db.execute(
            "SELECT experiment, MIN(started_at) FROM sessions GROUP BY experiment "
            "ORDER BY MIN(started_at)"
        )
        return [row[0] for row in rows]

    def configs(self, experiment: str) -> list[tuple[str, dict[str, Any]]]:
        """(config_id, config) of every configuration of ``experiment`` with a session,
        in the order of their first sessions.

        Each configuration is checked (:func:`checked_config`): a store edited by hand
        gives one DamagedStore error naming the configuration, not a KeyError later.
        """
        rows = self._db.execute(
            "SELECT c.config_id, c.config FROM sessions s JOIN configs c USING (config_id)"
            " WHERE s.experiment = ? GROUP BY c.config_id"
            " ORDER BY MIN(s.started_at), MIN(s.session_id)",
            (experiment,),
        ).fetchall()
        return [(cid, checked_config(text, cid, experiment, self.path)) for cid, text in rows]

    def latest_config(self, experiment: str) -> tuple[str, dict[str, Any]] | None:
        """(config_id, config) of the experiment's most recent session, or None."""
        row = self._db.execute(
            "SELECT c.config_id, c.config FROM sessions s JOIN configs c USING (config_id)"
            " WHERE s.experiment = ? ORDER BY s.started_at DESC, s.session_id DESC LIMIT 1",
            (experiment,),
        ).fetchone()
        if row is None:
            return None
        return row[0], checked_config(row[1], row[0], experiment, self.path)

    def find_config(self, experiment: str, prefix: str) -> tuple[str, dict[str, Any]] | None:
        """The configuration of ``experiment`` whose id starts with ``prefix``, or None
        (ValueError if several do)."""
        found = [(cid, c) for cid, c in self.configs(experiment) if cid.startswith(prefix)]
        if len(found) > 1:
            shown = ", ".join(short_id(cid) for cid, _ in found)
            raise ValueError(f"config {prefix!r} names several configurations ({shown})")
        return found[0] if found else None

    def elapsed_seconds(self, config_id: str) -> float:
        """Wall time of the sessions of one configuration (unfinished ones up to their last job)."""
        total = 0.0
        for session_id, started, finished in self._db.execute(
            "SELECT session_id, started_at, finished_at FROM sessions WHERE config_id = ?",
            (config_id,),
        ).fetchall():
            if finished is None:
                last = self._db.execute(
                    "SELECT MAX(started_at + seconds) FROM jobs WHERE session_id = ?", (session_id,)
                ).fetchone()[0]
                finished = last if last is not None else started
            total += max(0.0, finished - started)
        return total

    def wall_seconds(self) -> float:
        """Wall time covered by all recorded sessions: the union of their intervals, so
        experiments run side by side in one pool (``rlci reproduce``) count once."""
        spans = []
        for session_id, started, finished in self._db.execute(
            "SELECT session_id, started_at, finished_at FROM sessions"
        ).fetchall():
            if finished is None:
                last = self._db.execute(
                    "SELECT MAX(started_at + seconds) FROM jobs WHERE session_id = ?", (session_id,)
                ).fetchone()[0]
                finished = last if last is not None else started
            spans.append((float(started), max(float(started), float(finished))))
        total, end = 0.0, -math.inf
        for start, stop in sorted(spans):
            if stop > end:
                total += stop - max(start, end)
                end = stop
        return total

    def job_rows(self, experiment: str | None = None) -> list[dict[str, Any]]:
        """Every job row (optionally of one experiment) as dicts, in job_id order."""
        query = "SELECT * FROM jobs" + (" WHERE experiment = ?" if experiment else "")
        cursor = self._db.execute(query + " ORDER BY job_id", (experiment,) if experiment else ())
        names = [d[0] for d in cursor.description]
        return [dict(zip(names, row, strict=True)) for row in cursor]

    def job_records(self, job_id: int) -> dict[str, np.ndarray]:
        """One job's records table as columns (DamagedStore if they are not one table)."""
        columns: dict[str, list[Any]] = {}
        rows: dict[str, list[int]] = {}
        for name, row, value in self._db.execute(
            "SELECT name, row, value FROM records WHERE job_id = ? ORDER BY name, row", (job_id,)
        ):
            columns.setdefault(name, []).append(value)
            rows.setdefault(name, []).append(row)
        lengths = {len(values) for values in columns.values()}
        for name, indices in rows.items():
            if indices != list(range(len(indices))) or len(lengths) > 1:
                raise self._damaged(job_id, f"its records column {name!r} is not a full column")
            if any(isinstance(v, bytes) for v in columns[name]):
                raise self._damaged(job_id, f"its records column {name!r} holds bytes")
        return {name: column_array(values) for name, values in columns.items()}

    def job_trajectories(self, job_id: int, runs: tuple[int, ...] = ()) -> tuple[Trajectory, ...]:
        """One job's stored trajectories (DamagedStore for positions that are not numbers,
        or a run outside ``runs`` when given)."""
        out = []
        for run, episode, outcome, positions in self._db.execute(
            "SELECT run, episode, outcome, positions FROM trajectories WHERE job_id = ?"
            " ORDER BY rowid",
            (job_id,),
        ):
            try:
                points = np.asarray(json.loads(positions), dtype=np.float64)
            except (ValueError, TypeError) as err:
                raise self._damaged(job_id, f"a trajectory's positions: {err}") from None
            if points.ndim != 2 or not np.isfinite(points).all():
                raise self._damaged(job_id, "a trajectory's positions are not finite points")
            if not is_int(run) or not is_int(episode) or (runs and run not in runs):
                raise self._damaged(job_id, f"a trajectory of run {run!r} is not of its runs")
            out.append(Trajectory(run, episode, points, str(outcome)))
        return tuple(out)

    def _damaged(self, job_id: int, reason: str) -> DamagedStore:
        """DamagedStore naming the job ``job_id`` and ``reason``."""
        key = self._db.execute("SELECT key FROM jobs WHERE job_id = ?", (job_id,)).fetchone()
        shown = key[0] if key else job_id
        return DamagedStore(
            f"{str(self.path)!r}: job {str(shown)[:80]!r} is not valid ({reason}); "
            "was the store edited by hand?"
        )

    def packed_records(self, job_ids: Sequence[int]) -> dict[int, dict[str, np.ndarray]]:
        """The packed records columns of the jobs that have them (:mod:`._columns`)."""
        out: dict[int, dict[str, np.ndarray]] = {}
        tables = {row[0] for row in self._db.execute("SELECT name FROM sqlite_master")}
        if "record_columns" not in tables:  # a schema-2 store on read-only media
            return out
        ids = sorted(set(job_ids))
        rows: list[tuple[int, str, str, bytes]] = []
        for start in range(0, len(ids), 500):  # SQLite limits the parameters of a query
            chunk = ids[start : start + 500]
            rows += self._db.execute(
                "SELECT job_id, name, kind, data FROM record_columns WHERE job_id IN "
                f"({', '.join('?' * len(chunk))}) ORDER BY job_id, name",
                chunk,
            ).fetchall()
        for job_id, name, kind, data in rows:
            try:
                out.setdefault(job_id, {})[name] = unpacked(kind, data)
            except (ValueError, TypeError) as err:
                raise self._damaged(job_id, f"its packed column {name!r}: {err}") from None
        for job_id, columns in out.items():
            if len({column.size for column in columns.values()}) > 1:
                raise self._damaged(job_id, "its packed columns differ in length")
        return out

    def load(
        self, experiment: str, config_id: str | None = None, *, trajectories: bool = True
    ) -> ExperimentData | None:
        """The data of one configuration of the experiment (None if it was never run).

        Parameters
        ----------
        experiment : str
            The experiment's name.
        config_id : str, optional
            The configuration's id or a unique prefix of it (default: the configuration of
            the experiment's latest session). ValueError if the experiment has none such.
        trajectories : bool
            Whether to read the stored trajectories (the report draws them; the data
            frames do not need them).
        """
        if config_id is None:
            found = self.latest_config(experiment)
            if found is None:
                return None
        else:
            found = self.find_config(experiment, config_id)
            if found is None:
                raise ValueError(
                    f"experiment {experiment!r} has no configuration {config_id!r} in "
                    f"{str(self.path)!r}"
                )
        config_id, config = found
        order = list(config["jobs"])
        wanted = set(order)
        rows = {
            row["key"]: checked_job(row, experiment, self.path)
            for row in self.job_rows(experiment)
            if row["key"] in wanted
        }
        by_setting: dict[str, list[StoredJob]] = {}
        for key in order:
            if key in rows and rows[key].status in DONE_STATUSES:
                by_setting.setdefault(rows[key].setting.id, []).append(rows[key])
        packed = self.packed_records([job.job_id for jobs in by_setting.values() for job in jobs])
        settings = []
        for setting_json in config["settings"]:
            jobs = by_setting.get(setting_json["id"], [])
            if jobs:
                setting = Setting.from_json(setting_json)
                settings.append(self._setting_data(setting, jobs, packed, trajectories))
        failed_or_diverged = tuple(k for k in order if k in rows and rows[k].status != "done")
        missing = tuple(k for k in order if k not in rows)
        compute = sum(
            rows[k].seconds for k in order if k in rows and rows[k].status in DONE_STATUSES
        )
        versions: dict[str, set[str]] = {}
        for jobs in by_setting.values():
            for job in jobs:
                versions.setdefault(job.setting.id, set()).add(job.rlci_version)
        mixed = {sid: tuple(sorted(v)) for sid, v in versions.items() if len(v) > 1}
        return ExperimentData(
            experiment,
            config,
            tuple(settings),
            self.elapsed_seconds(config_id),
            failed_or_diverged,
            missing,
            compute,
            mixed,
            tuple(k for k in order if k in rows and rows[k].status == "diverged"),
            config_id,
        )

    def load_all(self, experiment: str, *, trajectories: bool = True) -> list[ExperimentData]:
        """:meth:`load` of every configuration of ``experiment``, first run first."""
        out = []
        for config_id, _ in self.configs(experiment):
            data = self.load(experiment, config_id, trajectories=trajectories)
            assert data is not None  # the configuration was just listed
            out.append(data)
        return out

    def _setting_data(
        self,
        setting: Setting,
        jobs: list[StoredJob],
        packed: dict[int, dict[str, np.ndarray]],
        trajectories: bool,
    ) -> SettingData:
        """Concatenate the records of a setting's jobs (in run order).

        The columns are the union over the jobs (a job written by another rlci version
        may lack one or have one more): a column a job lacks is missing there (NaN, or
        None for text), never a KeyError and never a column dropped. A job's packed
        columns are read where it has them, its ``records`` rows otherwise.
        """
        jobs = sorted(jobs, key=lambda job: job.runs[0])
        parts = [packed.get(job.job_id) or self.job_records(job.job_id) for job in jobs]
        names = list(dict.fromkeys(name for part in parts for name in part))
        records = {name: _union_column(parts, name) for name in names}
        diverged = tuple(r for job in jobs for r in job.diverged)
        kept = tuple(
            t
            for job in (jobs if trajectories else [])
            for t in self.job_trajectories(job.job_id, job.runs)
            if t.run not in diverged
        )
        # n_runs counts the runs the analysis keeps: diverged runs are excluded.
        n_runs = sum(len(job.runs) for job in jobs) - len(set(diverged))
        seconds = sum(job.seconds for job in jobs)
        return SettingData(setting, records, kept, n_runs, diverged, seconds)


def _union_column(parts: list[dict[str, np.ndarray]], name: str) -> np.ndarray:
    """Column ``name`` of every part, a part without it filled with missing values."""
    if all(name in part for part in parts):
        return np.concatenate([part[name] for part in parts])
    text = any(name in part and part[name].dtype.kind in "USO" for part in parts)
    pieces = []
    for part in parts:
        if name in part:
            pieces.append(part[name].astype(object) if text else part[name])
            continue
        n_rows = len(next(iter(part.values()))) if part else 0
        pieces.append(np.full(n_rows, None, dtype=object) if text else np.full(n_rows, math.nan))
    return np.concatenate(pieces) if pieces else np.empty(0)
