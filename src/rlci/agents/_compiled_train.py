""":func:`rlci.agents.train` on one of rlci's own tasks, with the loop compiled.

Where the env is an rlci task (:func:`rlci.envs._compiled_form.compiled_form`), the features a
:class:`rlci.features.TileCoder`, lambda fixed and the policy acts on Q or on per-weight
bounds that need no resampling plans (the ideal bootstrap, the normal interval), the whole
loop runs in :func:`rlci.agents._loop.run_steps`: the records, trajectories, divergence and
random streams are those of the Python loop, bit for bit (the env's and the policy's
uniforms are drawn in the same blocks from the same Generators; the env's are settled
back to where sequential draws leave them). Python only refills the random numbers, grows
buffers and reports closed episodes.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol, TypeGuard, cast

import numpy as np
import numpy.typing as npt

from rlci._rng import UniformBlocks
from rlci._typing import FloatArray, IntArray
from rlci.agents import _loop
from rlci.agents._bounds import GlobalWindowBounds, PerWeightBounds
from rlci.agents._kernels import RECORD_CHANGES, RECORD_NONE, RECORD_VISITS
from rlci.agents._linear import DenseValues, SparseValues
from rlci.agents._results import Bookkeeping, EpisodeSummary, EpisodeTrajectory, observations_iv
from rlci.agents._streams import RunUniforms
from rlci.agents._trainable import TrainableAgent
from rlci.agents.lambda_tuning import ConfidenceLambda
from rlci.agents.policies import Policy
from rlci.envs._compiled_form import compiled_form
from rlci.envs._vector_env import TaskVectorEnv
from rlci.features import Representation, TileCoder
from rlci.stats import SparseWeightEstimator
from rlci.stats._sparse_common import NORMAL_METHOD

_MAX_STEPS = 4096
"""Batch steps per compiled call: Python regains control (a KeyboardInterrupt) this often."""
_ENV_BLOCK = 4096
"""Uniforms per sub-env drawn at a time for the env's dynamics (rows are refilled together
once any runs short, each with less than half a block left, so that refills are rare)."""
_IDLE_RESETS = 8
"""For a task that draws only at resets: a sub-env's block covers this many times the
resets of its run's episodes (a finished run's sub-env goes on resetting while it idles)."""


class CompilableAgent(TrainableAgent, Protocol):
    """A :class:`TrainableAgent` whose own arrays the compiled loop runs on in place (those of
    :class:`rlci.agents.SarsaLambda`): a tile coder, a sparse value store, the policy's
    stream of uniforms and kernel parameters, and the interval bounds it acts on."""

    @property
    def features(self) -> Representation: ...
    @property
    def policy(self) -> Policy: ...
    @property
    def lam(self) -> float | ConfidenceLambda: ...
    @property
    def gamma(self) -> float: ...
    @property
    def _values(self) -> SparseValues | DenseValues: ...
    @property
    def _uniforms(self) -> RunUniforms: ...
    @property
    def _policy_bounds(self) -> PerWeightBounds | GlobalWindowBounds | None: ...
    @property
    def _policy_params(self) -> FloatArray: ...
    @property
    def _k(self) -> int: ...


_COMPILED_STATE: tuple[str, ...] = (
    "features", "policy", "lam", "gamma", "_values", "_uniforms", "_policy_bounds",
    "_policy_params", "_k",
)  # fmt: skip
"""What :class:`CompilableAgent` adds to :class:`TrainableAgent`."""


def can_compile(agent: TrainableAgent, env: Any, tracking: bool) -> TypeGuard[CompilableAgent]:
    """Whether this agent can train on this env in the compiled loop (module docstring): a
    capability of the agent's state, whatever its class."""
    if not all(hasattr(agent, name) for name in _COMPILED_STATE):
        return False
    compilable = cast(CompilableAgent, agent)
    if tracking or isinstance(compilable.lam, ConfidenceLambda):
        return False
    values = compilable._values
    if not isinstance(compilable.features, TileCoder) or not isinstance(values, SparseValues):
        return False
    if compilable.policy.needs_bounds and _planless_estimator(compilable) is None:
        return False
    return isinstance(env, TaskVectorEnv)


def _planless_estimator(agent: CompilableAgent) -> SparseWeightEstimator | None:
    """The policy's per-weight estimator if its bounds need no resampling plans (the ideal
    bootstrap or the normal interval, on the compiled query path) and no restarts."""
    bounds = agent._policy_bounds
    if not isinstance(bounds, PerWeightBounds) or bounds.restart is not None:
        return None
    estimator = bounds.estimator
    query = estimator._query
    if query is None or not (query.ideal or query.method == NORMAL_METHOD):
        return None
    return estimator


def bounds_args(estimator: SparseWeightEstimator | None) -> tuple[Any, ...]:
    """The ``bounds`` tuple of :func:`rlci.agents._loop.run_steps`: the estimator's arrays
    (histories, cached bounds, call counts) and query constants; placeholders of the same
    types without an estimator (one compiled version of the loop serves both)."""
    if estimator is None:
        estimator = _PLACEHOLDER
    s, q, pool = estimator.settings, estimator._query, estimator._pool
    assert q is not None
    return (
        s.n_weights, estimator._fresh, estimator._low, estimator._high, estimator._center,
        estimator._calls, pool.history, pool.filled, pool.slot, pool.current, pool.since,
        np.array([pool._n_slots], dtype=np.int64), q.grid, q.block_lengths, q.scales, q.picks,
        q.pick_offsets, q.n_resamples, q.lower_index, float(q.lower_weight), q.upper_index,
        float(q.upper_weight), q.method, float(s.half_width), float(q.z), float(q.z_low),
        float(q.z_high), float(s.alpha), bool(q.ideal), s.window, s.min_history,
        estimator._width_refresh,
    )  # fmt: skip


_PLACEHOLDER = SparseWeightEstimator(1, 1, window=2, min_history=2, method="normal")


class _Trajectories:
    """The recorded episodes' buffers of the compiled loop (R, C + 1, D), (R, C), (R, C)."""

    def __init__(self, n_runs: int, n_episodes: int, episodes: frozenset[int], obs_dim: int):
        self.recorded = np.zeros(n_episodes, dtype=np.bool_)
        self.recorded[sorted(episodes)] = True
        self.is_open = np.zeros(n_runs, dtype=np.bool_)
        self.opened = np.zeros(n_runs, dtype=np.int64)
        self.length = np.zeros(n_runs, dtype=np.int64)
        capacity = 256 if episodes else 0
        self.obs = np.zeros((n_runs, capacity + 1, obs_dim))
        self.actions = np.zeros((n_runs, capacity), dtype=np.intp)
        self.rewards = np.zeros((n_runs, capacity))
        self.done: list[EpisodeTrajectory] = []

    def grow(self) -> None:
        """Double the capacity."""
        capacity = self.actions.shape[1]
        n_runs, _, obs_dim = self.obs.shape
        self.obs = np.concatenate([self.obs, np.zeros((n_runs, capacity, obs_dim))], axis=1)
        self.actions = np.concatenate([self.actions, np.zeros_like(self.actions)], axis=1)
        self.rewards = np.concatenate([self.rewards, np.zeros_like(self.rewards)], axis=1)

    def start(self, episode: npt.NDArray[np.int64], obs: FloatArray) -> None:
        """Open the first episode of every run if it is recorded."""
        for r in range(self.is_open.size):
            if self.recorded[episode[r]]:
                self.is_open[r], self.opened[r], self.length[r] = True, episode[r], 0
                self.obs[r, 0] = obs[r]

    def close(self, r: int, run_id: int, outcome: str) -> None:
        """Finish run ``r``'s open trajectory."""
        if not self.is_open[r]:
            return
        n = int(self.length[r])
        self.done.append(
            EpisodeTrajectory(
                run_id,
                int(self.opened[r]),
                self.obs[r, : n + 1].copy(),
                self.actions[r, :n].astype(np.intp),
                self.rewards[r, :n].copy(),
                outcome,
            )
        )
        self.is_open[r] = False

    def kernel_args(self, report: bool) -> tuple[Any, ...]:
        """The ``record`` tuple of :func:`rlci.agents._loop.run_steps`."""
        return (
            self.recorded, self.is_open, self.opened, self.length, self.obs, self.actions,
            self.rewards, report,
        )  # fmt: skip


def train_compiled(
    agent: CompilableAgent,
    env: TaskVectorEnv,
    book: Bookkeeping,
    episodes: frozenset[int],
    on_episode: Callable[[EpisodeSummary], None] | None,
) -> list[EpisodeTrajectory]:
    """Run :func:`rlci.agents.train`'s loop compiled; returns the recorded trajectories."""
    values = agent._values
    assert isinstance(values, SparseValues) and isinstance(agent.features, TileCoder)
    n_runs = agent.n_runs
    obs, _ = env.reset(seed=agent.env_seeds())
    obs = observations_iv(obs, "reset")
    form = compiled_form(env)  # after the reset, which seeds the sub-envs' Generators
    assert form is not None
    encoded = agent.encode(obs)
    agent.begin_episode()
    trajectories = _Trajectories(n_runs, book.n_episodes, episodes, obs.shape[1])
    trajectories.start(book.episode, obs)
    actions = agent.act(encoded)

    names = (*form.outcome_names, "terminated", "timeout", "diverged")
    codes = np.full(book.outcomes.shape, -1, dtype=np.int64)
    tiles = np.ascontiguousarray(encoded.features, dtype=np.intp)
    step = (
        obs.copy(), tiles, actions.astype(np.intp), np.zeros(n_runs, dtype=np.bool_),
        np.zeros(n_runs, dtype=np.int64),
    )  # fmt: skip
    # A task that draws only at resets (PoleBalancing) needs few uniforms per episode; the
    # sub-envs of finished runs keep stepping, and resetting, until the last run finishes.
    need = form.n_reset_uniforms * book.n_episodes * _IDLE_RESETS
    block = _ENV_BLOCK if form.n_step_uniforms else max(1, min(_ENV_BLOCK, need))
    blocks = UniformBlocks(form.generators, block)
    uniforms = agent._uniforms
    position = np.array([uniforms.position], dtype=np.int64)
    coder = agent.features.kernel_args()
    estimator = _planless_estimator(agent) if agent.policy.needs_bounds else None
    record_mode = RECORD_NONE
    if estimator is not None:
        assert isinstance(agent._policy_bounds, PerWeightBounds)
        visits = agent._policy_bounds.history == "visits"
        record_mode = RECORD_VISITS if visits else RECORD_CHANGES
    settings = values.kernel_settings(agent.gamma, record_mode)
    assert not isinstance(agent.lam, ConfidenceLambda)  # can_compile refused it
    lam = float(agent.lam)
    report = on_episode is not None
    bounds = bounds_args(estimator)
    while True:
        traces = values.traces
        status = _loop.run_steps(
            (form.task_code, form.params, form.state, form.elapsed, form.autoreset,
             form.max_steps, blocks.buffer, blocks.position),
            coder,
            (agent.policy.code, agent._policy_params, uniforms.buffer, position, agent._k,
             lam, settings, values.flat_weights, traces.values, traces.position, traces.slots,
             traces.used, agent.diverged),
            (book.episode, book.ep_steps, book.ep_return, book.steps, book.returns, codes,
             book.diverged_episode, book.n_episodes, len(form.outcome_names)),
            trajectories.kernel_args(report),
            step,
            bounds,
            record_mode,
            _MAX_STEPS,
        )  # fmt: skip
        uniforms.position = int(position[0])
        if estimator is not None:
            estimator._pool._n_slots = int(bounds[11][0])
        if status == _loop.DONE:
            break
        if status == _loop.NEED_POLICY_UNIFORMS:
            uniforms.ensure(agent._k)
            position[0] = uniforms.position
        elif status == _loop.NEED_ENV_UNIFORMS:
            blocks.refill(blocks.remaining < blocks.length // 2)
        elif status == _loop.GROW_TRACES:
            traces.grow()
        elif status == _loop.GROW_TRAJECTORIES:
            trajectories.grow()
        elif status == _loop.GROW_HISTORIES:
            assert estimator is not None
            pool = estimator._pool
            pool._grow(pool._n_slots + agent.n_runs * traces.slots.shape[1])
            bounds = bounds_args(estimator)  # the pool's arrays are new
        elif status == _loop.EVENTS:
            _report(agent, book, codes, names, step[4], trajectories, on_episode)
            bounds = bounds_args(estimator)  # as the callbacks left the estimator
    blocks.settle()
    _outcome_names(book, codes, names, np.ones(codes.shape, dtype=np.bool_))
    return trajectories.done


def _outcome_names(
    book: Bookkeeping, codes: npt.NDArray[np.int64], names: tuple[str, ...], where: Any
) -> None:
    """Write the outcome strings of the coded entries ``where`` into the bookkeeping."""
    coded = where & (codes >= 0)
    book.outcomes[coded] = np.asarray(names)[codes[coded]]


def _report(
    agent: CompilableAgent,
    book: Bookkeeping,
    codes: npt.NDArray[np.int64],
    names: tuple[str, ...],
    closed: IntArray,
    trajectories: _Trajectories,
    on_episode: Callable[[EpisodeSummary], None] | None,
) -> None:
    """Close the trajectories and report the episodes closed on the last batch step: the
    diverged runs first, then the ended ones, as the Python loop does."""
    _outcome_names(book, codes, names, np.ones(codes.shape, dtype=np.bool_))
    for kind in (_loop.CLOSED_DIVERGED, _loop.CLOSED_ENDED):
        for r in np.flatnonzero(closed == kind):
            if kind == _loop.CLOSED_DIVERGED:
                episode = int(book.diverged_episode[r])
            else:
                episode = int(book.episode[r]) - 1
            trajectories.close(int(r), agent.run_ids[int(r)], str(book.outcomes[r, episode]))
            if on_episode is not None:
                on_episode(book.summary(int(r), episode, agent.run_ids))
