"""One engine for the single and the vector form of every rlci task.

A task is written once: its dynamics as numba kernels (:mod:`rlci.envs._kernels`) acting
on the state of one copy, a row of a :class:`BatchTask`'s ``state`` array (batch axis
first), driven by the actions and a block of uniform random numbers per copy. The task
owns no randomness: :class:`TaskEnv` (a ``gymnasium.Env``, ``B = 1``) and
:class:`rlci.envs._vector_env.TaskVectorEnv` (a ``gymnasium.vector.VectorEnv``,
``B = num_envs``) draw the
uniforms, each copy from its own Generator, with :func:`draw_uniforms`, in the same order,
and call the same kernels (a compiled caller can too, see
:func:`rlci.envs._kernels.compiled_form`). So sub-environment ``i`` of a
vector env seeded with ``seed`` behaves exactly like a single env seeded with ``seed + i``,
step for step and across automatic resets (what Gymnasium's ``SyncVectorEnv`` does), and
the dynamics cannot drift apart between the two forms.
"""

from __future__ import annotations

import abc
from collections.abc import Sequence
from typing import Any, ClassVar, SupportsFloat

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import error, spaces

from rlci._typing import BoolArray, FloatArray
from rlci.envs import _kernels

UInt8Array = npt.NDArray[np.uint8]


def draw_uniforms(rng: np.random.Generator, n: int) -> FloatArray:
    """The ``n`` uniforms on [0, 1) one copy of a task consumes in one reset or step."""
    if n == 0:
        return np.empty(0, dtype=np.float64)
    return rng.random(n)


class BatchTask(abc.ABC):
    """The state of ``batch_size`` copies of a task, as the arrays its kernels act on.

    A subclass names its task (``task_code``, see :mod:`rlci.envs._kernels`), packs its
    constants into ``param_vector`` and keeps every copy's state in ``state`` (B, S), which
    only the kernels change; it adds named views of the columns and the info dict.
    """

    task_code: ClassVar[int]
    """The task's code in :mod:`rlci.envs._kernels`."""
    outcome_names: ClassVar[tuple[str, ...]]
    """What an outcome code ``k >= 0`` of :func:`rlci.envs._kernels.outcome_row` means."""

    def __init__(self, param_vector: FloatArray, batch_size: int) -> None:
        self.batch_size = batch_size
        self.param_vector = param_vector
        self.state = np.zeros((batch_size, _kernels.STATE_DIM[self.task_code]), dtype=np.float64)

    @property
    def n_reset_uniforms(self) -> int:
        """Uniforms one copy consumes per reset."""
        return _kernels.N_RESET_UNIFORMS[self.task_code]

    @property
    def n_step_uniforms(self) -> int:
        """Uniforms one copy consumes per step."""
        return _kernels.N_STEP_UNIFORMS[self.task_code]

    @property
    def obs_dim(self) -> int:
        """Length of one observation."""
        return _kernels.OBS_DIM[self.task_code]

    def reset_rows(self, rows: BoolArray, u: FloatArray, restarted: BoolArray) -> None:
        """Start a new episode in the copies ``rows``; ``u`` (B, n_reset_uniforms).

        ``restarted`` marks the copies reset with an explicit seed (a new experiment).
        """
        _kernels.reset_rows(self.task_code, self.param_vector, self.state, rows, u, restarted)

    def observation(self) -> FloatArray:
        """The current observations, (B, obs_dim), a new array."""
        out = np.empty((self.batch_size, self.obs_dim), dtype=np.float64)
        _kernels.observe_rows(self.task_code, self.param_vector, self.state, out)
        return out

    def outcomes(self) -> npt.NDArray[np.int64]:
        """Each copy's outcome code now (-1: none; else an index into ``outcome_names``)."""
        out = np.empty(self.batch_size, dtype=np.int64)
        _kernels.outcome_rows(self.task_code, self.param_vector, self.state, out)
        return out

    @abc.abstractmethod
    def info(self) -> dict[str, npt.NDArray[Any]]:
        """Every info key with its per-copy values, arrays of shape (B,)."""

    def render_row(self, row: int, trajectory: FloatArray | None) -> UInt8Array:
        """An RGB image (H, W, 3) of copy ``row``; tasks without rendering raise."""
        raise NotImplementedError(f"{type(self).__name__} has no rendering")


def render_mode_iv(render_mode: str | None, render_modes: Sequence[str]) -> str | None:
    """Check ``render_mode`` against the modes an environment declares."""
    if render_mode is not None and render_mode not in render_modes:
        raise ValueError(
            f"render_mode must be None or one of {list(render_modes)}; got {render_mode!r}"
        )
    return render_mode


def _single_action_iv(action: object, n_actions: int) -> int:
    """Validate one discrete action (an int, numpy integer or 0-d integer array)."""
    array = np.asarray(action)
    if array.shape != () or not np.issubdtype(array.dtype, np.integer):
        raise TypeError(f"action must be an integer in [0, {n_actions}); got {action!r}")
    value = int(array)
    if not 0 <= value < n_actions:
        raise ValueError(f"action must be in [0, {n_actions}); got {action!r}")
    return value


class TaskEnv(gym.Env[FloatArray, np.int64]):
    """A single copy of a :class:`BatchTask` as a ``gymnasium.Env`` (batch of one).

    Time limits are not applied here: they come from the registry (``max_episode_steps``,
    Gymnasium's ``TimeLimit`` wrapper), so ``truncated`` is always False at this level.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 - Gymnasium's convention

    def __init__(
        self,
        task: BatchTask,
        *,
        observation_space: spaces.Box,
        n_actions: int,
        render_mode: str | None,
        extra_metadata: dict[str, Any],
    ) -> None:
        self._task = task
        # A float64 Box holds float64 arrays; Gymnasium's Box type is wider than that.
        self.observation_space = observation_space  # type: ignore[assignment]
        self.action_space = spaces.Discrete(n_actions)
        self.render_mode = render_mode_iv(render_mode, self.metadata["render_modes"])
        self.metadata = {**type(self).metadata, **extra_metadata}
        self._observation_box = observation_space
        self._extra_metadata = extra_metadata
        self._n_actions = n_actions
        # What a compiled caller needs (see _compiled_form): steps since the reset, and
        # whether the last step ended the episode.
        self._elapsed = np.zeros(1, dtype=np.int64)
        self._autoreset = np.zeros(1, dtype=np.bool_)
        self._needs_reset = True
        self._trajectory: list[FloatArray] = []

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[FloatArray, dict[str, Any]]:
        """Start an episode; a seed re-creates ``self.np_random`` (and restarts the task)."""
        super().reset(seed=seed)
        task = self._task
        u = draw_uniforms(self.np_random, task.n_reset_uniforms)
        _kernels.reset_row(task.task_code, task.param_vector, task.state, 0, u, seed is not None)
        self._elapsed[0] = 0
        self._autoreset[0] = False
        self._needs_reset = False
        observation = self._observation()
        self._trajectory = [observation] if self.render_mode is not None else []
        return observation, self._single_info()

    def step(
        self, action: np.int64 | int
    ) -> tuple[FloatArray, SupportsFloat, bool, bool, dict[str, Any]]:
        """One step of the task (see the class docstring for the dynamics)."""
        if self._needs_reset:
            raise error.ResetNeeded("Cannot call step() before reset()")
        a = _single_action_iv(action, self._n_actions)
        task = self._task
        u = draw_uniforms(self.np_random, task.n_step_uniforms)
        reward, terminated = _kernels.step_row(
            task.task_code, task.param_vector, task.state, 0, a, u
        )
        self._elapsed[0] += 1
        self._autoreset[0] = terminated
        observation = self._observation()
        if self.render_mode is not None:
            self._trajectory.append(observation)
        return observation, float(reward), bool(terminated), False, self._single_info()

    def render(self) -> UInt8Array | None:
        """The room with the goals, this episode's path and the agent, as an RGB array."""
        if self.render_mode is None:
            gym.logger.warn("render() called with render_mode=None; pass render_mode='rgb_array'")
            return None
        path = np.asarray(self._trajectory, dtype=np.float64) if self._trajectory else None
        return self._task.render_row(0, path)

    def _observation(self) -> FloatArray:
        """The copy's observation, a new array."""
        task = self._task
        out = np.empty(task.obs_dim, dtype=np.float64)
        _kernels.observe_row(task.task_code, task.param_vector, task.state, 0, out)
        return out

    def _single_info(self) -> dict[str, Any]:
        """The task's info for the one copy, as plain Python values."""
        return {key: values.tolist()[0] for key, values in self._task.info().items()}

    def _compiled_form(self) -> _kernels.CompiledEnv:
        """This env's arrays for the kernels (see :func:`rlci.envs._kernels.compiled_form`)."""
        if self._needs_reset:
            raise error.ResetNeeded("compiled_form needs an env that has been reset")
        return compiled_env(self._task, self._elapsed, self._autoreset, 0, (self.np_random,))


def compiled_env(
    task: BatchTask,
    elapsed: npt.NDArray[np.int64],
    autoreset: BoolArray,
    max_steps: int,
    generators: tuple[np.random.Generator, ...],
) -> _kernels.CompiledEnv:
    """The kernels' view of ``task`` and an env's bookkeeping arrays (no copies)."""
    return _kernels.CompiledEnv(
        task_code=task.task_code,
        params=task.param_vector,
        state=task.state,
        elapsed=elapsed,
        autoreset=autoreset,
        max_steps=max_steps,
        generators=generators,
        n_step_uniforms=task.n_step_uniforms,
        n_reset_uniforms=task.n_reset_uniforms,
        obs_dim=task.obs_dim,
        outcome_names=task.outcome_names,
    )
