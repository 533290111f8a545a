"""What :func:`rlci.agents.train` returns and the per-run counters it keeps while it runs."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from rlci._typing import BoolArray, FloatArray, IntArray
from rlci._validation import show

__all__ = ["Bookkeeping", "EpisodeSummary", "EpisodeTrajectory", "TrainResult", "observations_iv"]

OUTCOME_DTYPE = np.dtype("<U16")


@dataclass(frozen=True)
class EpisodeTrajectory:
    """The observations of one recorded episode of one run.

    ``positions`` (T + 1, obs_dim) holds the first observation and the observation after
    each of the T steps; ``actions`` and ``rewards`` (T,) the steps themselves.
    """

    run: int
    """The run's id (``agent.run_ids[r]``)."""
    episode: int
    positions: FloatArray
    actions: IntArray
    rewards: FloatArray
    outcome: str


@dataclass(frozen=True)
class EpisodeSummary:
    """The metrics of one finished episode, as :func:`train` passes them to ``on_episode``."""

    run: int
    """The run's index r in the batch (row of the result's arrays)."""
    run_id: int
    """The run's id (``agent.run_ids[r]``)."""
    episode: int
    """The episode's index within the run."""
    steps: int
    """Env steps of the episode."""
    episode_return: float
    """Undiscounted return of the episode."""
    outcome: str
    """How it ended (a goal name, "failed", "terminated", "timeout" or "diverged")."""


@dataclass(frozen=True)
class TrainResult:
    """Per-run, per-episode records of :func:`train` (rows: runs, columns: episodes).

    Attributes
    ----------
    run_ids : ndarray of int (R,)
        Global run ids (``agent.run_ids``).
    steps : ndarray of int64 (R, n_episodes)
        Env steps per episode (0 for episodes never run because the run diverged).
    returns : ndarray of float64 (R, n_episodes)
        Undiscounted return per episode (NaN for episodes never run).
    outcomes : ndarray of str (R, n_episodes)
        How each episode ended (module docstring: a goal name, "failed", "terminated",
        "timeout" or "diverged").
    diverged : ndarray of bool (R,)
        Runs whose weights became non-finite.
    diverged_episode : ndarray of int64 (R,)
        The episode a run diverged in, -1 if it did not.
    trajectories : tuple of EpisodeTrajectory
        The episodes asked for with ``record_episodes``, in (run, episode) order.
    q_track : tuple of ndarray, or None
        With ``track_q``: per run, Q_t(s, a) of the fixed pair after each of its learning
        steps (one value per learning step, the run's whole training, in time order).
    restarts : ndarray of int64 (R, n_episodes), or None
        Times the run's change detector fired during each episode (a UCB policy with
        ``restart``, :class:`rlci.agents.RestartOnChange`); zeros without one.
    """

    run_ids: IntArray
    steps: npt.NDArray[np.int64]
    returns: FloatArray
    outcomes: npt.NDArray[np.str_]
    diverged: BoolArray
    diverged_episode: npt.NDArray[np.int64]
    trajectories: tuple[EpisodeTrajectory, ...] = ()
    q_track: tuple[FloatArray, ...] | None = None
    restarts: npt.NDArray[np.int64] | None = None

    @property
    def n_runs(self) -> int:
        """R."""
        return int(self.steps.shape[0])

    @property
    def n_episodes(self) -> int:
        """Episodes per run."""
        return int(self.steps.shape[1])

    @property
    def total_steps(self) -> int:
        """Env steps taken by all runs (excluding steps of finished runs)."""
        return int(self.steps.sum())

    @property
    def records(self) -> dict[str, npt.NDArray[Any]]:
        """Columnar records, one row per (run, episode): run, episode, steps, return,
        outcome, and restarts (those of a change-detecting policy, else 0); a new dict of
        flat arrays on each access."""
        r, e = np.meshgrid(self.run_ids, np.arange(self.n_episodes), indexing="ij")
        restarts = np.zeros_like(self.steps) if self.restarts is None else self.restarts
        return {
            "run": r.ravel(),
            "episode": e.ravel(),
            "steps": self.steps.ravel(),
            "return": self.returns.ravel(),
            "outcome": self.outcomes.ravel(),
            "restarts": restarts.ravel(),
        }


@dataclass
class Bookkeeping:
    """Mutable per-run counters of the training loop (the result is frozen)."""

    n_runs: int
    n_episodes: int
    steps: npt.NDArray[np.int64] = field(init=False)
    returns: FloatArray = field(init=False)
    outcomes: npt.NDArray[np.str_] = field(init=False)
    episode: npt.NDArray[np.int64] = field(init=False)
    ep_steps: npt.NDArray[np.int64] = field(init=False)
    ep_return: FloatArray = field(init=False)
    diverged_episode: npt.NDArray[np.int64] = field(init=False)
    restarts: npt.NDArray[np.int64] = field(init=False)
    ep_start_restarts: npt.NDArray[np.int64] = field(init=False)

    def __post_init__(self) -> None:
        shape = (self.n_runs, self.n_episodes)
        self.steps = np.zeros(shape, dtype=np.int64)
        self.returns = np.full(shape, np.nan)
        self.outcomes = np.full(shape, "", dtype=OUTCOME_DTYPE)
        self.episode = np.zeros(self.n_runs, dtype=np.int64)
        self.ep_steps = np.zeros(self.n_runs, dtype=np.int64)
        self.ep_return = np.zeros(self.n_runs)
        self.diverged_episode = np.full(self.n_runs, -1, dtype=np.int64)
        self.restarts = np.zeros(shape, dtype=np.int64)
        self.ep_start_restarts = np.zeros(self.n_runs, dtype=np.int64)

    @property
    def running(self) -> BoolArray:
        """Runs still collecting episodes."""
        return self.episode < self.n_episodes

    def close(
        self, rows: IntArray, outcomes: Sequence[str], restarts: npt.NDArray[np.int64]
    ) -> None:
        """Store the current episode of ``rows`` with these outcomes, start the next.

        ``restarts`` (R,): the agent's running restart counts.
        """
        ep = self.episode[rows]
        self.restarts[rows, ep] = restarts[rows] - self.ep_start_restarts[rows]
        self.ep_start_restarts[rows] = restarts[rows]
        self.steps[rows, ep] = self.ep_steps[rows]
        self.returns[rows, ep] = self.ep_return[rows]
        self.outcomes[rows, ep] = outcomes
        self.episode[rows] += 1
        self.ep_steps[rows] = 0
        self.ep_return[rows] = 0.0

    def summary(self, r: int, episode: int, run_ids: Sequence[int]) -> EpisodeSummary:
        """The stored metrics of episode ``episode`` of run index ``r``."""
        return EpisodeSummary(
            run=r,
            run_id=int(run_ids[r]),
            episode=episode,
            steps=int(self.steps[r, episode]),
            episode_return=float(self.returns[r, episode]),
            outcome=str(self.outcomes[r, episode]),
        )

    def abandon(self, rows: IntArray, restarts: npt.NDArray[np.int64]) -> None:
        """Diverged runs: close the current episode as "diverged", mark the rest, stop."""
        self.diverged_episode[rows] = self.episode[rows]
        self.close(rows, ["diverged"] * rows.size, restarts)
        for r in rows:
            self.outcomes[r, self.episode[r] :] = "diverged"
        self.episode[rows] = self.n_episodes


def observations_iv(obs: Any, call: str) -> FloatArray:
    """The env's observations as float64 (R, D), refusing NaN (no feature can encode it)."""
    array = np.asarray(obs, dtype=np.float64)
    if np.isnan(array).any():
        run = int(np.argwhere(np.isnan(array))[0][0])
        raise ValueError(
            f"env.{call} returned a NaN observation for run {run}; got {show(array[run])}"
        )
    return array
