"""The training loop: a batched agent against a (vector) Gymnasium env, per-episode records.

:func:`train` steps all R runs together, one sub-env per run, until every run has finished
``n_episodes`` episodes, and returns a frozen :class:`TrainResult` of (R, n_episodes) arrays.

Semantics the loop fixes (where Gymnasium leaves a choice):

- **Autoreset.** Vector envs use Gymnasium's NEXT_STEP autoreset: the ``step`` after a
  terminal or truncated step resets that sub-env (its action is ignored; reward 0). The loop
  never learns across that step: the transition into the reset observation is skipped, the
  run's traces are cleared, and its next action is chosen in the new first observation.
  A single ``gymnasium.Env`` is wrapped in a one-env ``SyncVectorEnv`` (same semantics).
- **Terminated vs truncated.** ``terminated`` ends the return (Q(terminal) = 0);
  ``truncated`` (a time limit) bootstraps from Q(s', a') and then starts a new episode.
- **Outcome** of an episode, in this order: the env's ``info["goal"]`` at the last step if
  present and not ``"none"`` (rlci's navigation tasks); ``"failed"`` if ``info["failed"]``
  (pole balancing); ``"terminated"`` for any other terminal step; ``"timeout"`` on truncation.
  A run that diverges gets ``"diverged"`` for the episode it diverged in and every later one.
- **Finished runs.** A run that has completed its ``n_episodes`` (or diverged) stops learning
  and recording; its sub-env keeps stepping (a vector env steps all sub-envs together) but
  nothing of it reaches the agent's weights or the result. So run ``r``'s records are the same
  whatever other runs share the batch. Its policy bounds are not computed either (its idle
  actions are random tie-breaks; it still consumes its uniforms in lockstep), so a step
  costs in proportion to the runs still running. The records of a ``train`` call are the
  same as when every run's bounds were computed; on a *later* ``train`` call of the same
  agent, a run that had finished early resumes with its own plan schedule (the estimator
  counts the calls that queried that run), not one advanced by the idle steps.
- **Returns** are undiscounted sums of rewards; ``steps`` counts the env steps of the episode.
- **Seeds.** The env is reset once, at the start, with ``agent.env_seeds()`` (one seed per
  run, from the run's SeedSequence); automatic resets continue each sub-env's own stream.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt

from rlci._typing import BoolArray, FloatArray, IntArray
from rlci._validation import check_bool, is_int, show
from rlci.agents._compiled_train import can_compile, train_compiled
from rlci.agents._results import (
    Bookkeeping,
    EpisodeSummary,
    EpisodeTrajectory,
    TrainResult,
    observations_iv,
)
from rlci.agents._train_progress import episode_bar
from rlci.agents._trainable import TrainableAgent, missing_members
from rlci.envs._vector_env import TaskVectorEnv

__all__ = ["EpisodeSummary", "EpisodeTrajectory", "TrainResult", "TrainableAgent", "train"]


def _info_values(info: dict[str, Any], key: str, n: int) -> npt.NDArray[Any] | None:
    """info[key] as an array (n,) with entries outside its ``_key`` mask set to None."""
    if key not in info:
        return None
    values = np.asarray(info[key], dtype=object).reshape(n).copy()
    mask = np.asarray(info.get(f"_{key}", np.ones(n, dtype=bool)), dtype=bool).reshape(n)
    values[~mask] = None
    return values


def episode_outcomes(info: dict[str, Any], terminated: BoolArray, rows: IntArray) -> list[str]:
    """Outcome strings of the episodes of ``rows`` that ended this step (module docstring)."""
    n = terminated.shape[0]
    goal = _info_values(info, "goal", n)
    failed = _info_values(info, "failed", n)
    outcomes = []
    for r in rows:
        if goal is not None and goal[r] is not None and str(goal[r]) != "none":
            outcomes.append(str(goal[r]))
        elif failed is not None and failed[r] is not None and bool(failed[r]):
            outcomes.append("failed")
        elif terminated[r]:
            outcomes.append("terminated")
        else:
            outcomes.append("timeout")
    return outcomes


def _as_vector_env(env: Any, n_runs: int) -> gym.vector.VectorEnv:
    """``env`` itself if a VectorEnv with ``n_runs`` sub-envs; a one-env SyncVectorEnv if an Env."""
    if isinstance(env, gym.vector.VectorEnv):
        if env.num_envs != n_runs:
            raise ValueError(
                f"env must have num_envs == agent.n_runs ({n_runs}); got num_envs={env.num_envs}"
            )
        mode = env.metadata.get("autoreset_mode", gym.vector.AutoresetMode.NEXT_STEP)
        if mode != gym.vector.AutoresetMode.NEXT_STEP:
            raise ValueError(f"env must use NEXT_STEP autoreset; got autoreset_mode={mode!r}")
        return env
    if isinstance(env, gym.Env):
        if n_runs != 1:
            raise ValueError(
                f"a single (non-vector) env serves one run; agent.n_runs={n_runs}: "
                f"pass gymnasium.make_vec(..., num_envs={n_runs})"
            )
        return gym.vector.SyncVectorEnv([lambda: env])
    raise TypeError(f"env must be a gymnasium Env or VectorEnv; got {env!r}")


@dataclass(frozen=True)
class _TrainArgs:
    """Validated arguments of :func:`train`."""

    env: gym.vector.VectorEnv
    n_episodes: int
    record_episodes: frozenset[int]
    track_obs: FloatArray | None
    track_action: int


def _train_iv(
    agent: Any, env: Any, n_episodes: Any, record_episodes: Any, track_q: Any
) -> _TrainArgs:
    """Validate the arguments of :func:`train`."""
    if not isinstance(agent, TrainableAgent):
        raise TypeError(
            f"agent must be a SarsaLambda or have the members of rlci.agents.TrainableAgent "
            f"(it lacks {', '.join(missing_members(agent))}); got {show(agent)}"
        )
    if isinstance(n_episodes, bool) or not isinstance(n_episodes, (int, np.integer)):
        raise TypeError(f"n_episodes must be an int; got {n_episodes!r}")
    if n_episodes < 1:
        raise ValueError(f"n_episodes must be >= 1; got {n_episodes!r}")
    vec = _as_vector_env(env, agent.n_runs)
    episodes = frozenset(int(e) for e in record_episodes)
    if any(not 0 <= e < n_episodes for e in episodes):
        raise ValueError(f"record_episodes must be in [0, {n_episodes}); got {record_episodes!r}")
    track_obs, track_action = None, 0
    if track_q is not None:
        obs, action = track_q
        track_obs = np.asarray(obs, dtype=np.float64).reshape(1, -1)
        if np.isnan(track_obs).any():
            raise ValueError(f"track_q obs must not contain NaN; got {show(obs)}")
        if not is_int(action):
            raise TypeError(f"track_q action must be an integer; got {show(action)}")
        track_action = int(action)
        if not 0 <= track_action < agent.n_actions:
            raise ValueError(f"track_q action must be in [0, {agent.n_actions}); got {action!r}")
    return _TrainArgs(vec, int(n_episodes), episodes, track_obs, track_action)


class _Recorder:
    """Trajectories of the asked-for episodes and the tracked Q values."""

    def __init__(
        self,
        agent: TrainableAgent,
        episodes: frozenset[int],
        track_obs: FloatArray | None,
        track_action: int,
    ) -> None:
        self.episodes = episodes
        self.open: dict[int, tuple[list[FloatArray], list[int], list[float]]] = {}
        self.done: list[EpisodeTrajectory] = []
        self.q: list[list[float]] | None = None
        self._q_rep: Any = None
        self._q_action = track_action
        if track_obs is not None:
            self._q_rep = agent.encode(np.repeat(track_obs, agent.n_runs, axis=0))
            self.q = [[] for _ in range(agent.n_runs)]

    def start(self, rows: IntArray, episode: npt.NDArray[np.int64], obs: FloatArray) -> None:
        """Begin recording the episodes starting now in ``rows`` if they are asked for."""
        if not self.episodes:
            return
        for r in rows:
            if int(episode[r]) in self.episodes:
                self.open[int(r)] = ([obs[r].copy()], [], [])

    def step(self, rows: IntArray, obs: FloatArray, actions: IntArray, rewards: FloatArray) -> None:
        """Append the step just taken by the learning ``rows``."""
        if not self.open:
            return
        for r in rows:
            if int(r) in self.open:
                positions, acts, rews = self.open[int(r)]
                positions.append(obs[r].copy())
                acts.append(int(actions[r]))
                rews.append(float(rewards[r]))

    def close(
        self,
        rows: IntArray,
        run_ids: Sequence[int],
        episode: npt.NDArray[np.int64],
        outcomes: Sequence[str],
    ) -> None:
        """Finish the recorded episodes of ``rows`` (``episode`` before incrementing)."""
        if not self.open:
            return
        for r, outcome in zip(rows, outcomes, strict=True):
            if int(r) in self.open:
                positions, acts, rews = self.open.pop(int(r))
                self.done.append(
                    EpisodeTrajectory(
                        run_ids[r],
                        int(episode[r]),
                        np.asarray(positions),
                        np.asarray(acts, dtype=np.intp),
                        np.asarray(rews),
                        outcome,
                    )
                )

    def track(self, agent: TrainableAgent, rows: IntArray) -> None:
        """Q_t(s, a) of the tracked pair, after this step's update, for the learning rows."""
        if self.q is None:
            return
        values = agent.q_values(self._q_rep)[rows, self._q_action]
        for r, v in zip(rows, values, strict=True):
            self.q[r].append(float(v))


def _train_python(
    agent: TrainableAgent,
    args: _TrainArgs,
    book: Bookkeeping,
    on_episode: Callable[[EpisodeSummary], None] | None,
) -> tuple[list[EpisodeTrajectory], list[list[float]] | None]:
    """The loop of :func:`train` driven from Python: any env, any agent.

    Returns the recorded trajectories and the tracked Q values.
    """
    vec = args.env
    recorder = _Recorder(agent, args.record_episodes, args.track_obs, args.track_action)
    all_rows = np.arange(agent.n_runs, dtype=np.intp)

    obs, _ = vec.reset(seed=agent.env_seeds())  # type: ignore[arg-type]  # list: one per env
    obs = observations_iv(obs, "reset")
    encoded = agent.encode(obs)
    agent.begin_episode()
    recorder.start(all_rows, book.episode, obs)
    actions = agent.act(encoded)
    resetting = np.zeros(agent.n_runs, dtype=bool)
    while book.running.any():
        obs_tp1, reward, terminated, truncated, info = vec.step(actions)
        obs_tp1 = observations_iv(obs_tp1, "step")
        reward = np.asarray(reward, dtype=np.float64)
        terminated = np.asarray(terminated, dtype=bool)
        truncated = np.asarray(truncated, dtype=bool)
        encoded_tp1 = agent.encode(obs_tp1)
        learn = book.running & ~resetting
        # Finished runs need no bounds; the autoreset step teaches nothing.
        actions_tp1, newly_diverged = agent.step(
            encoded, actions, reward, encoded_tp1, terminated, learning=learn, acting=book.running
        )
        rows = np.flatnonzero(learn)
        book.ep_steps[rows] += 1
        book.ep_return[rows] += reward[rows]
        recorder.step(rows, obs_tp1, actions, reward)
        recorder.track(agent, np.flatnonzero(learn & ~agent.diverged))
        if newly_diverged.any():
            gone = np.flatnonzero(newly_diverged)
            recorder.close(gone, agent.run_ids, book.episode, ["diverged"] * gone.size)
            book.abandon(gone, agent.restarts)
            if on_episode is not None:
                for r in gone:
                    on_episode(book.summary(int(r), int(book.diverged_episode[r]), agent.run_ids))
        ended = np.flatnonzero(learn & ~newly_diverged & (terminated | truncated))
        if ended.size:
            outcomes = episode_outcomes(info, terminated, ended)
            recorder.close(ended, agent.run_ids, book.episode, outcomes)
            book.close(ended, outcomes, agent.restarts)
            agent.begin_episode(ended)
            if on_episode is not None:
                for r in ended:
                    on_episode(book.summary(int(r), int(book.episode[r]) - 1, agent.run_ids))
        # The sub-envs that ended now are reset by the next step: record their new first
        # observation then (see ``resetting``).
        if resetting.any():
            starting = np.flatnonzero(resetting & book.running)
            recorder.start(starting, book.episode, obs_tp1)
        resetting = terminated | truncated
        encoded, actions = encoded_tp1, actions_tp1

    return recorder.done, recorder.q


def train(
    agent: TrainableAgent,
    env: Any,
    n_episodes: int,
    *,
    record_episodes: Sequence[int] = (),
    track_q: tuple[npt.ArrayLike, int] | None = None,
    on_episode: Callable[[EpisodeSummary], None] | None = None,
    progress: bool = False,
) -> TrainResult:
    """Train ``agent`` on ``env`` until every run has finished ``n_episodes`` episodes.

    Parameters
    ----------
    agent : SarsaLambda or TrainableAgent
        R runs: a :class:`rlci.agents.SarsaLambda`, or any agent with the members of
        :class:`TrainableAgent` (trained in the Python loop; the compiled loop needs a
        SarsaLambda's arrays).
    env : gymnasium VectorEnv with ``num_envs == R`` (NEXT_STEP autoreset), or an Env if R = 1
        Episodes must end (a time limit: rlci's tasks register one).
    n_episodes : int
        Episodes per run.
    record_episodes : sequence of int, default ()
        Episode indices whose trajectories (observations, actions, rewards) are kept, for
        every run (e.g. ``(0, n_episodes - 1)`` to draw the first and last paths).
    track_q : (obs, action), optional
        A fixed state-action pair whose Q_t(s, a) is recorded after every learning step of
        every run (the coverage study's real Sarsa traces).
    on_episode : callable(EpisodeSummary), optional
        Called after each finished episode with its :class:`EpisodeSummary` (run, episode,
        steps, return, outcome), e.g. for a progress bar or a live plot; also for the
        episode a run diverged in (outcome "diverged").
    progress : bool, default False
        Show a tqdm bar on stderr over the R x ``n_episodes`` episodes (finished episodes
        of all runs, with an ETA); off a terminal it is redrawn every 30 s.

    Returns
    -------
    TrainResult
        Frozen per-run per-episode arrays (see its docstring and the module docstring).
    """
    args = _train_iv(agent, env, n_episodes, record_episodes, track_q)
    vec = args.env
    book = Bookkeeping(agent.n_runs, args.n_episodes)
    q_track = None
    bar = None
    if check_bool(progress, "progress"):
        on_episode, bar = episode_bar(agent.n_runs, args.n_episodes, on_episode)
    try:
        if can_compile(agent, vec, args.track_obs is not None):
            assert isinstance(vec, TaskVectorEnv)
            done = train_compiled(agent, vec, book, args.record_episodes, on_episode)
        else:
            done, q_track = _train_python(agent, args, book, on_episode)
    finally:
        if bar is not None:
            bar.close()
    return TrainResult(
        run_ids=np.asarray(agent.run_ids, dtype=np.intp),
        steps=book.steps,
        returns=book.returns,
        outcomes=book.outcomes,
        diverged=agent.diverged.copy(),
        diverged_episode=book.diverged_episode,
        trajectories=tuple(sorted(done, key=lambda t: (t.run, t.episode))),
        q_track=None if q_track is None else tuple(np.asarray(q) for q in q_track),
        restarts=book.restarts,
    )
