"""The job transport: what goes to a worker (:class:`Job`) and what comes back.

A :class:`Job` is (setting, run indices, episodes, seed) plus the experiment's job
function; it is pickled to a process or a Dask worker, where ``job.fn(job)`` runs. Run
``r`` of a job draws all its randomness from ``rlci._rng.run_seed_sequence(job.seed, r)``
(spawn further streams from it for env, agent and bootstrap), so results do not depend
on the batching, the executor or the machine: this is what makes the serial,
process-pool and Dask runners bitwise identical and a resumed run equal to an
uninterrupted one.

The job function. ``job_fn(job: Job) -> JobResult`` must be a module-level function (it
is pickled by reference), pure (its output depends only on the job) and free of I/O:
the runner, not the job, writes to the results store. It returns :class:`JobResult`:

- ``records``: a table in columnar form, ``{column name: 1-D array}``, all columns of one
  length; RL experiments use one row per (run, episode) with columns ``run``,
  ``episode`` and their metrics (``steps``, ``return``, ``outcome`` ...); the coverage
  experiment uses one row per replication. Values are numbers (int, float, bool) or
  short strings.
- ``trajectories``: a few :class:`Trajectory` objects (positions of one episode), to
  draw on the room in the report.
- ``diverged``: the runs whose weights became non-finite. A job with diverged runs is
  stored with its records and status ``"diverged"``, which counts as a failure. The
  diverged runs' records stay in the store (with finite placeholders for the episodes
  never run) but every analysis leaves those runs out and the report says how many were
  excluded: a diverged run says nothing about how well the method learns, and its
  placeholders would bias the means. Float columns must not hold NaN (SQLite would
  store NULL): :meth:`JobResult.from_arrays` refuses them.

A job that raises is recorded by the runner with its traceback and does not stop the
other jobs.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TypeAlias

import numpy as np

from rlci.experiments._schema import INT64_MAX
from rlci.experiments.setting import Setting


@dataclass(frozen=True)
class Trajectory:
    """The positions visited in one episode of one run (for drawing on the room).

    ``positions`` has shape (T, obs_dim) (``(x, y)`` for the navigation tasks);
    ``outcome`` is how the episode ended (the env's ``info["goal"]`` or ``"timeout"``).
    """

    run: int
    episode: int
    positions: np.ndarray
    outcome: str = ""


@dataclass(frozen=True)
class JobResult:
    """What a job function returns: records to store, a few trajectories, diverged runs.

    ``records`` maps column names to 1-D arrays of one common length (see the module
    docstring); build with :meth:`JobResult.from_arrays` to have that checked.
    """

    records: Mapping[str, np.ndarray]
    trajectories: tuple[Trajectory, ...] = ()
    diverged: tuple[int, ...] = ()

    @classmethod
    def from_arrays(
        cls,
        records: Mapping[str, Any],
        trajectories: tuple[Trajectory, ...] = (),
        diverged: tuple[int, ...] = (),
    ) -> JobResult:
        """A result whose columns are checked: 1-D, one length, numeric, bool or str."""
        columns = {name: np.asarray(values) for name, values in records.items()}
        lengths = {name: col.shape for name, col in columns.items()}
        if any(len(shape) != 1 for shape in lengths.values()):
            raise ValueError(f"records columns must be 1-D; got shapes {lengths!r}")
        if len({shape[0] for shape in lengths.values()}) > 1:
            raise ValueError(f"records columns must have one length; got {lengths!r}")
        for name, col in columns.items():
            if col.dtype.kind not in "biufU":
                raise TypeError(f"records column {name!r} has unsupported dtype {col.dtype}")
            if col.dtype.kind == "u" and col.size and int(col.max()) > INT64_MAX:
                raise ValueError(
                    f"records column {name!r} holds {int(col.max())}, beyond the results "
                    "store's signed 64-bit integers"
                )
            # SQLite stores a NaN as NULL: a NaN would silently become a missing value.
            if col.dtype.kind == "f" and bool(np.isnan(col).any()):
                raise ValueError(
                    f"records column {name!r} contains NaN at rows "
                    f"{np.flatnonzero(np.isnan(col))[:5].tolist()!r}; fill or "
                    "drop them in the job function (SQLite stores NaN as NULL)"
                )
        return cls(columns, tuple(trajectories), tuple(int(r) for r in diverged))

    @property
    def n_rows(self) -> int:
        """Number of rows of the records table."""
        return 0 if not self.records else int(next(iter(self.records.values())).shape[0])


JobFunction: TypeAlias = "Callable[[Job], JobResult]"
"""A module-level, pure function from a job to its result."""


def config_digest(identity: Mapping[str, Any]) -> str:
    """The id of a configuration: 16 hex digits of the SHA-256 of its sorted JSON.

    ``identity`` is :meth:`~rlci.experiments.Experiment.config` without its list of job
    keys (they follow from the rest, and each names the configuration).
    """
    text = json.dumps(dict(identity), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def job_key(
    setting: Mapping[str, Any], runs: Sequence[int], episodes: int, seed: int, config: str = ""
) -> str:
    """``<setting id>/runs=<first>-<last>@<digest>``: a job's key in the results store.

    The digest covers the setting (its JSON form), the runs, episodes and seed and, when
    ``config`` is given, the configuration's id. A key without ``config`` is the content
    key of stores written before jobs were keyed by their configuration (schema 2).
    """
    content: dict[str, Any] = {
        "setting": dict(setting),
        "runs": list(runs),
        "episodes": episodes,
        "seed": seed,
    }
    if config:
        content["config"] = config
    digest = hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()
    return f"{setting['id']}/runs={runs[0]}-{runs[-1]}@{digest[:12]}"


@dataclass(frozen=True)
class Job:
    """One unit of work: a setting, a contiguous batch of run indices, episodes and seed.

    ``fn`` is the experiment's job function; ``job.fn(job)`` runs it. Run ``r`` draws its
    randomness from ``rlci._rng.run_seed_sequence(seed, r)`` only.
    """

    setting: Setting
    runs: tuple[int, ...]
    episodes: int
    seed: int
    fn: JobFunction
    config: str = ""

    @property
    def experiment(self) -> str:
        """Name of the experiment."""
        return self.setting.experiment

    @property
    def id(self) -> str:
        """Human-readable id, e.g. ``exploration/bootstrap_ucb/window=100/runs=0-9``."""
        return f"{self.setting.id}/runs={self.runs[0]}-{self.runs[-1]}"

    @property
    def key(self) -> str:
        """The job's key in the store: the id plus a digest of its contents and its
        configuration (:func:`job_key`).

        A job belongs to one configuration (``config``, the digest
        :meth:`~rlci.experiments.Experiment.config_id`): the same command run again finds
        its jobs done and skips them, and a run of another configuration (other runs,
        episodes, seed, settings) stores its jobs beside the earlier ones, never over them.
        """
        return job_key(self.setting.to_json(), self.runs, self.episodes, self.seed, self.config)

    def run_seed_sequences(self) -> list[np.random.SeedSequence]:
        """The SeedSequence of each run of the job, in the order of ``runs``."""
        from rlci._rng import run_seed_sequence

        return [run_seed_sequence(self.seed, run) for run in self.runs]


__all__ = ["Job", "JobFunction", "JobResult", "Trajectory", "config_digest", "job_key"]
