"""Reading the results store: what ``rlci report`` and the analyses get from it."""

from __future__ import annotations

import hashlib
import json
import math
import sqlite3
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rlci.experiments._schema import DONE_STATUSES, DamagedStore
from rlci.experiments.jobs import Trajectory
from rlci.experiments.setting import Setting
from rlci.experiments.types import ExperimentData, SettingData

_CONFIG_FIELDS: Mapping[str, type | tuple[type, ...]] = {
    "experiment": str,
    "quick": bool,
    "runs": int,
    "episodes": int,
    "seed": int,
    "runs_per_job": int,
    "settings": list,
    "jobs": list,
}
"""The fields of a recorded configuration the report reads, with their JSON types."""


def _checked_config(text: str, config_id: str, experiment: str, path: Path) -> dict[str, Any]:
    """A recorded configuration parsed and checked; DamagedStore naming what is wrong."""

    def damaged(reason: str) -> DamagedStore:
        return DamagedStore(
            f"{str(path)!r}: the recorded configuration {config_id} of experiment "
            f"{experiment!r} is not valid ({reason}); was the store edited by hand?"
        )

    try:
        config = json.loads(text)
    except ValueError as err:
        raise damaged(f"not JSON: {err}") from None
    if not isinstance(config, dict):
        raise damaged(f"a {type(config).__name__}, not an object")
    for name, kind in _CONFIG_FIELDS.items():
        if not isinstance(config.get(name), kind):
            raise damaged(f"{name!r} is missing or not a {getattr(kind, '__name__', kind)}")
    if not all(isinstance(key, str) for key in config["jobs"]):
        raise damaged("'jobs' must list job keys")
    try:
        for setting in config["settings"]:
            Setting.from_json(setting)
    except (KeyError, TypeError, ValueError, AttributeError) as err:
        raise damaged(f"a setting is malformed: {type(err).__name__}: {err}") from None
    return config


@dataclass(frozen=True)
class StoredJob:
    """A ``jobs`` row that :func:`_checked_job` accepted, its JSON fields parsed."""

    job_id: int
    key: str
    setting: Setting
    runs: tuple[int, ...]
    diverged: tuple[int, ...]
    status: str
    seconds: float
    rlci_version: str


def _job_key(setting: Setting, runs: list[int], episodes: int, seed: int) -> str:
    """The key :attr:`rlci.experiments.jobs.Job.key` gives these contents."""
    content = {"setting": setting.to_json(), "runs": runs, "episodes": episodes, "seed": seed}
    digest = hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()
    return f"{setting.id}/runs={runs[0]}-{runs[-1]}@{digest[:12]}"


def _is_int(value: Any) -> bool:
    """An integer that is not a bool."""
    return isinstance(value, int) and not isinstance(value, bool)


def _int_list(text: Any, name: str) -> list[int]:
    """A JSON list of non-negative integers, or ValueError naming ``name``."""
    try:
        value = json.loads(text) if isinstance(text, str) else None
    except ValueError:
        value = None
    if not isinstance(value, list) or not all(_is_int(v) and v >= 0 for v in value):
        raise ValueError(f"{name} is not a JSON list of run indices: {str(text)[:40]!r}")
    return value


def _job_reason(row: Mapping[str, Any], experiment: str) -> str | None:
    """Why a ``jobs`` row cannot be trusted, or None (the checks of :func:`_checked_job`)."""
    runs = _int_list(row["runs"], "runs")
    if not runs or runs != sorted(set(runs)):
        return f"runs must be increasing run indices; got {row['runs']!r}"
    diverged = _int_list(row["diverged"], "diverged")
    if not set(diverged) <= set(runs):
        return f"diverged runs {diverged} are not among its runs {runs}"
    for name in ("seed", "episodes"):
        if not _is_int(row[name]):
            return f"{name} is not an integer: {row[name]!r}"
    if row["status"] not in ("done", "diverged", "failed"):
        return f"unknown status {row['status']!r}"
    seconds = row["seconds"]
    if not isinstance(seconds, (int, float)) or not math.isfinite(seconds) or seconds < 0:
        return f"seconds is not a duration: {seconds!r}"
    try:
        setting = Setting.from_json(json.loads(row["setting"]))
    except (KeyError, TypeError, ValueError, AttributeError) as err:
        return f"its setting is malformed: {type(err).__name__}: {err}"
    if setting.experiment != experiment or row["experiment"] != experiment:
        return f"it belongs to experiment {setting.experiment!r}, not {experiment!r}"
    if setting.id != row["setting_id"]:
        return f"its setting_id {row['setting_id']!r} is not its setting's {setting.id!r}"
    if _job_key(setting, runs, row["episodes"], row["seed"]) != row["key"]:
        return "its key does not match its setting, runs, episodes and seed"
    return None


def _checked_job(row: Mapping[str, Any], experiment: str, path: Path) -> StoredJob:
    """A ``jobs`` row with every JSON field parsed and its key recomputed from them.

    One loader for every reader: a row edited by hand (bad JSON, a setting_id moved to
    another setting, diverged runs that are not its runs) is one DamagedStore line, not
    a KeyError later nor a job counted under a setting its key does not name.
    """
    try:
        reason = _job_reason(row, experiment)
    except ValueError as err:
        reason = str(err)
    if reason is not None:
        raise DamagedStore(
            f"{str(path)!r}: job {str(row.get('key'))[:80]!r} is not valid ({reason}); "
            "was the store edited by hand?"
        )
    return StoredJob(
        int(row["job_id"]),
        str(row["key"]),
        Setting.from_json(json.loads(row["setting"])),
        tuple(json.loads(row["runs"])),
        tuple(json.loads(row["diverged"])),
        str(row["status"]),
        float(row["seconds"]),
        str(row["rlci_version"]),
    )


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

    def latest_config(self, experiment: str) -> tuple[str, dict[str, Any]] | None:
        """(config_id, config) of the experiment's most recent session, or None.

        The configuration is checked (:func:`_checked_config`): a store edited by hand
        gives one DamagedStore error naming the configuration, not a KeyError later.
        """
        row = self._db.execute(
            "SELECT c.config_id, c.config FROM sessions s JOIN configs c USING (config_id)"
            " WHERE s.experiment = ? ORDER BY s.started_at DESC, s.session_id DESC LIMIT 1",
            (experiment,),
        ).fetchone()
        if row is None:
            return None
        return row[0], _checked_config(row[1], row[0], experiment, self.path)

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
        return {name: _column_array(values) for name, values in columns.items()}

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
            if not _is_int(run) or not _is_int(episode) or (runs and run not in runs):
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

    def load(self, experiment: str) -> ExperimentData | None:
        """The data of the experiment's latest configuration (None if never run)."""
        latest = self.latest_config(experiment)
        if latest is None:
            return None
        config_id, config = latest
        order = list(config["jobs"])
        wanted = set(order)
        rows = {
            row["key"]: _checked_job(row, experiment, self.path)
            for row in self.job_rows(experiment)
            if row["key"] in wanted
        }
        by_setting: dict[str, list[StoredJob]] = {}
        for key in order:
            if key in rows and rows[key].status in DONE_STATUSES:
                by_setting.setdefault(rows[key].setting.id, []).append(rows[key])
        settings = []
        for setting_json in config["settings"]:
            jobs = by_setting.get(setting_json["id"], [])
            if jobs:
                settings.append(self._setting_data(Setting.from_json(setting_json), jobs))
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
        )

    def _setting_data(self, setting: Setting, jobs: list[StoredJob]) -> SettingData:
        """Concatenate the records of a setting's jobs (in run order).

        The columns are the union over the jobs (a job written by another rlci version
        may lack one or have one more): a column a job lacks is missing there (NaN, or
        None for text), never a KeyError and never a column dropped.
        """
        jobs = sorted(jobs, key=lambda job: job.runs[0])
        parts = [self.job_records(job.job_id) for job in jobs]
        names = list(dict.fromkeys(name for part in parts for name in part))
        records = {name: _union_column(parts, name) for name in names}
        diverged = tuple(r for job in jobs for r in job.diverged)
        trajectories = tuple(
            t
            for job in jobs
            for t in self.job_trajectories(job.job_id, job.runs)
            if t.run not in diverged
        )
        # n_runs counts the runs the analysis keeps: diverged runs are excluded.
        n_runs = sum(len(job.runs) for job in jobs) - len(set(diverged))
        seconds = sum(job.seconds for job in jobs)
        return SettingData(setting, records, trajectories, n_runs, diverged, seconds)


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


def _column_array(values: list[Any]) -> np.ndarray:
    """A stored column as an array: float64 whenever it holds a float (a NULL becomes NaN)."""
    if any(isinstance(value, float) for value in values):
        return np.asarray([math.nan if v is None else v for v in values], dtype=np.float64)
    return np.asarray(values)
