"""The vector form of every rlci task: ``num_envs`` copies stepped in one compiled call.

:class:`TaskVectorEnv` is :class:`rlci.envs._core.TaskEnv`'s twin over a batch: the same
:class:`rlci.envs._core.BatchTask`, the same kernels, the same draws of uniforms per copy
(see :mod:`rlci.envs._core`), with Gymnasium 1.x's vector semantics.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, TypeVar

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import error, spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from rlci._typing import BoolArray, FloatArray, IntArray
from rlci._validation import check_int, is_int, show
from rlci.envs import _kernels
from rlci.envs._core import (
    BatchTask,
    TaskEnv,
    UInt8Array,
    compiled_env,
    draw_uniforms,
    render_mode_iv,
)

_TaskT = TypeVar("_TaskT", bound=BatchTask)
_ParamsT = TypeVar("_ParamsT")


def _vector_actions_iv(actions: object, num_envs: int, n_actions: int) -> IntArray:
    """Validate a batch of discrete actions, shape (num_envs,)."""
    array = np.asarray(actions)
    if not np.issubdtype(array.dtype, np.integer):
        raise TypeError(f"actions must be an integer array; got dtype {array.dtype} {actions!r}")
    if array.shape != (num_envs,):
        raise ValueError(f"actions must have shape ({num_envs},); got shape {array.shape}")
    if array.min() < 0 or array.max() >= n_actions:
        raise ValueError(f"actions must be in [0, {n_actions}); got {actions!r}")
    return array.astype(np.intp, copy=False)


def vector_iv(num_envs: object, max_episode_steps: object) -> tuple[int, int | None]:
    """Validate the batch size and time limit of a vector env."""
    n_copies = check_int(num_envs, "num_envs", minimum=1)
    if max_episode_steps is None:
        return n_copies, None
    if not is_int(max_episode_steps):
        raise TypeError(
            f"max_episode_steps must be an integer or None; got "
            f"{type(max_episode_steps).__name__} {show(max_episode_steps)}"
        )
    return n_copies, check_int(max_episode_steps, "max_episode_steps", minimum=1)


def _vector_seeds_iv(seed: int | Sequence[int | None] | None, num_envs: int) -> list[int | None]:
    """Per-sub-env seeds, as ``SyncVectorEnv`` builds them (an int ``s`` gives s, s+1, ...)."""
    if seed is None:
        return [None] * num_envs
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
        if seed < 0:
            raise ValueError(f"seed must be a non-negative integer; got {seed!r}")
        return [int(seed) + i for i in range(num_envs)]
    if isinstance(seed, (str, bytes)) or not isinstance(seed, Sequence):
        raise TypeError(f"seed must be None, an int or a list of ints; got {seed!r}")
    if len(seed) != num_envs:
        raise ValueError(f"seed must have length num_envs={num_envs}; got length {len(seed)}")
    seeds: list[int | None] = []
    for s in seed:
        if s is None:
            seeds.append(None)
        elif isinstance(s, (int, np.integer)) and not isinstance(s, (bool, np.bool_)) and s >= 0:
            seeds.append(int(s))  # numpy integers too (e.g. SeedSequence.generate_state)
        else:
            raise ValueError(f"seed must hold non-negative ints or None; got {seed!r}")
    return seeds


def _reset_mask_iv(options: dict[str, Any] | None, num_envs: int) -> BoolArray:
    """The sub-envs to reset: all, or ``options["reset_mask"]`` as in ``SyncVectorEnv``."""
    if options is None or "reset_mask" not in options:
        return np.ones(num_envs, dtype=np.bool_)
    mask = options["reset_mask"]
    if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_:
        raise TypeError(f"options['reset_mask'] must be a numpy bool array; got {mask!r}")
    if mask.shape != (num_envs,):
        raise ValueError(f"options['reset_mask'] must have shape ({num_envs},); got {mask.shape}")
    if not mask.any():
        raise ValueError(f"options['reset_mask'] must select at least one sub-env; got {mask!r}")
    return mask.copy()


class TaskVectorEnv(VectorEnv[FloatArray, IntArray, npt.NDArray[Any]]):
    """``num_envs`` copies of a :class:`BatchTask` stepped in one compiled call.

    Gymnasium 1.x semantics: next-step autoreset (the ``step`` after a sub-env terminates or
    truncates resets it, ignores its action and returns reward 0 and both flags False);
    the time limit is applied here (``max_episode_steps``, truncated=True once a sub-env has
    taken that many steps, as ``TimeLimit`` would); info is a dict of arrays with
    ``"_key"`` masks. Sub-env ``i`` owns its Generator: ``reset(seed=s)`` seeds it with
    ``s + i``, a list of seeds seeds each, ``None`` keeps the current ones.
    """

    metadata: dict[str, Any] = {  # noqa: RUF012 - Gymnasium's convention
        "render_modes": [],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        task: BatchTask,
        *,
        num_envs: int,
        max_episode_steps: int | None,
        observation_space: spaces.Box,
        n_actions: int,
        render_mode: str | None,
        extra_metadata: dict[str, Any],
    ) -> None:
        self._task = task
        self.num_envs = num_envs
        self.max_episode_steps = max_episode_steps
        self.single_observation_space = observation_space
        self.observation_space = batch_space(observation_space, num_envs)
        self.single_action_space = spaces.Discrete(n_actions)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.render_mode = render_mode_iv(render_mode, self.metadata["render_modes"])
        self.metadata = {**type(self).metadata, **extra_metadata}
        self._n_actions = n_actions
        self._rngs: list[np.random.Generator | None] = [None] * num_envs
        self._elapsed = np.zeros(num_envs, dtype=np.int64)
        self._autoreset = np.zeros(num_envs, dtype=np.bool_)
        self._all = np.ones(num_envs, dtype=np.bool_)
        self._needs_reset = True

    def _init_as_copies(
        self,
        template: TaskEnv,
        make_task: Callable[[_ParamsT, int], _TaskT],
        params: _ParamsT,
        *,
        num_envs: object,
        max_episode_steps: object,
        render_mode: str | None,
    ) -> _TaskT:
        """Initialise as ``num_envs`` copies of the single env ``template``; returns the task.

        The task is ``make_task(params, num_envs)`` with the template's validated
        ``params``; the observation space, the number of actions and the task metadata
        are the template's, so the vector form cannot drift from the single one.
        """
        n_copies, time_limit = vector_iv(num_envs, max_episode_steps)
        task = make_task(params, n_copies)
        TaskVectorEnv.__init__(
            self,
            task,
            num_envs=n_copies,
            max_episode_steps=time_limit,
            observation_space=template._observation_box,
            n_actions=template._n_actions,
            render_mode=render_mode,
            extra_metadata=template._extra_metadata,
        )
        return task

    @property
    def sub_env_rngs(self) -> tuple[np.random.Generator, ...]:
        """The Generator of each sub-env (after the first reset)."""
        if self._needs_reset:
            raise error.ResetNeeded("The sub-env generators exist after the first reset()")
        return tuple(rng for rng in self._rngs if rng is not None)

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[FloatArray, dict[str, Any]]:
        """Reset all sub-envs (or ``options["reset_mask"]``), seeded like ``SyncVectorEnv``."""
        seeds = _vector_seeds_iv(seed, self.num_envs)
        rows = _reset_mask_iv(options, self.num_envs)
        if self._needs_reset and not rows.all():
            raise error.ResetNeeded("The first reset() must reset every sub-env")
        if isinstance(seed, int):
            super().reset(seed=seed)
        restarted = np.zeros(self.num_envs, dtype=np.bool_)
        for i in np.flatnonzero(rows):
            if seeds[i] is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(seeds[i])
                restarted[i] = seeds[i] is not None
        u = self._draw(rows * self._task.n_reset_uniforms, self._task.n_reset_uniforms)
        self._task.reset_rows(rows, u, restarted)
        self._elapsed[rows] = 0
        self._autoreset[rows] = False
        self._needs_reset = False
        return self._task.observation(), self._vector_info(rows)

    def step(
        self, actions: IntArray
    ) -> tuple[FloatArray, FloatArray, BoolArray, BoolArray, dict[str, Any]]:
        """Step every sub-env; the ones that ended on the last step are reset instead."""
        if self._needs_reset:
            raise error.ResetNeeded("Cannot call step() before reset()")
        a = _vector_actions_iv(actions, self.num_envs, self._n_actions)
        task = self._task
        n = self.num_envs
        # Each copy draws what it uses, as a single env would: its reset's uniforms if its
        # episode ended on the last step, else its step's.
        counts = np.where(self._autoreset, task.n_reset_uniforms, task.n_step_uniforms)
        u = self._draw(counts, max(task.n_step_uniforms, task.n_reset_uniforms))
        observation = np.empty((n, task.obs_dim), dtype=np.float64)
        reward = np.empty(n, dtype=np.float64)
        terminated = np.empty(n, dtype=np.bool_)
        truncated = np.empty(n, dtype=np.bool_)
        outcome = np.empty(n, dtype=np.int64)
        done = _kernels.vector_step(
            task.task_code, task.param_vector, task.state, self._elapsed, self._autoreset,
            self._max_steps, a, u, np.zeros(n, dtype=np.int64),
            observation, reward, terminated, truncated, outcome,
        )  # fmt: skip
        assert done  # every copy was given exactly the uniforms it uses
        return observation, reward, terminated, truncated, self._vector_info(self._all)

    def render(self) -> tuple[UInt8Array, ...] | None:
        """One RGB array per sub-env (the room, the goals and the agent)."""
        if self.render_mode is None:
            gym.logger.warn("render() called with render_mode=None; pass render_mode='rgb_array'")
            return None
        return tuple(self._task.render_row(i, None) for i in range(self.num_envs))

    def _draw(self, counts: npt.NDArray[np.integer[Any]], width: int) -> FloatArray:
        """Uniforms (num_envs, width): row i's first ``counts[i]`` from sub-env i's Generator."""
        u = np.zeros((self.num_envs, width), dtype=np.float64)
        for i in np.flatnonzero(counts):
            rng = self._rngs[i]
            assert rng is not None  # every sub-env is seeded by the first reset
            u[i, : counts[i]] = draw_uniforms(rng, int(counts[i]))
        return u

    @property
    def _max_steps(self) -> int:
        """The time limit as the kernels take it (0: none)."""
        return 0 if self.max_episode_steps is None else self.max_episode_steps

    def _compiled_form(self) -> _kernels.CompiledEnv:
        """This env's arrays for the kernels (see :func:`rlci.envs._kernels.compiled_form`)."""
        generators = self.sub_env_rngs  # raises ResetNeeded before the first reset
        return compiled_env(self._task, self._elapsed, self._autoreset, self._max_steps, generators)

    def _vector_info(self, rows: BoolArray) -> dict[str, Any]:
        """Gymnasium's vector info: each key's per-sub-env values and its ``_key`` mask."""
        info: dict[str, Any] = {}
        for key, values in self._task.info().items():
            info[key] = values
            info[f"_{key}"] = rows.copy()
        return info
