"""The dynamics of rlci's tasks as numba kernels: the one implementation of every task.

Each task keeps the state of its ``B`` copies in one float64 array ``state (B, S)`` and its
constants in one float64 vector ``params (P,)``; a task is named by an integer code
(:data:`FLASHING_GOAL`, :data:`MOVING_GOAL`, :data:`POLE_BALANCING`). The kernels act on one
row (one copy) at a time and dispatch on the code with an if-chain, so that they compile
once and are cached across processes (a kernel that took the dynamics as a function
argument would be recompiled in every process). The randomness comes in as uniforms on
[0, 1), drawn in Python from each copy's own Generator: a reset of one copy consumes
:data:`N_RESET_UNIFORMS` ``[code]`` of them, a step :data:`N_STEP_UNIFORMS` ``[code]``.

:class:`rlci.envs._core.TaskEnv` and :class:`rlci.envs._vector_env.TaskVectorEnv` step through
these kernels; :func:`rlci.envs._compiled_form.compiled_form` hands the same arrays, as a
:class:`CompiledEnv`, to a caller (the agents' compiled training loop) that runs
:func:`vector_step` many times inside one compiled call.

The tasks' own kernels are in :mod:`rlci.envs._navigation_kernels` and
:mod:`rlci.envs._pole_kernels`, and each task's module packs its constants
(:func:`rlci.envs.flashing_goal.flashing_goal_params` and its twins); this module dispatches
on the code. Layouts (column and parameter indices are those modules' constants):

- navigation state: ``x, y, goal`` (goal code: 0 none, else an index + 1 into the task's
  outcome names) and, for MovingGoal, ``episode`` (1 after the first or a seeded reset);
- navigation params: room ``low (x, y)``, ``high (x, y)``, ``step_size``, ``noise_prob``,
  ``noise_scale``, ``start (x, y)``, ``start_noise``, then the task's goals and rewards;
- cart-pole state: ``x, x_dot, theta, theta_dot`` (failure is a function of it);
- cart-pole params: ``gravity, cart_mass, pole_mass, half_length, force, tau,
  x_threshold, theta_threshold`` (radians) and ``start_noise``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from rlci._jit import compiled
from rlci._typing import BoolArray, FloatArray, IntArray
from rlci.envs._navigation_kernels import (
    GOAL,
    X,
    Y,
    _flashing_goal_step,
    _moving_goal_reset,
    _moving_goal_step,
    _navigation_reset,
)
from rlci.envs._pole_kernels import _pole_balancing_reset, _pole_balancing_step, _pole_failed

FLASHING_GOAL = 0
"""Task code of FlashingGoal (``rlci/FlashingGoal-v0``)."""
MOVING_GOAL = 1
"""Task code of MovingGoal (``rlci/MovingGoal-v0`` and ``-v1``, which differ in constants)."""
POLE_BALANCING = 2
"""Task code of PoleBalancing (``rlci/PoleBalancing-v0``)."""

N_RESET_UNIFORMS = (2, 2, 4)
"""Uniforms one copy consumes per reset, by task code (the start jitter)."""
N_STEP_UNIFORMS = (4, 3, 0)
"""Uniforms one copy consumes per step, by task code (the move noise; FlashingGoal's reward)."""
STATE_DIM = (3, 4, 4)
"""Columns of ``state``, by task code."""
OBS_DIM = (2, 2, 4)
"""Length of an observation, by task code."""


# ----------------------------------------------------------------------------- dispatch


@compiled(inline="always")
def reset_row(
    code: int, params: FloatArray, state: FloatArray, row: int, u: Any, restarted: bool
) -> None:
    """Start a new episode in copy ``row`` from ``u`` (N_RESET_UNIFORMS[code] uniforms).

    ``restarted`` marks a reset with an explicit seed (a new experiment: MovingGoal counts
    episodes from 1 again).
    """
    if code == FLASHING_GOAL:
        _navigation_reset(params, state, row, u)
    elif code == MOVING_GOAL:
        _moving_goal_reset(params, state, row, u, restarted)
    else:
        _pole_balancing_reset(params, state, row, u)


@compiled(inline="always")
def step_row(
    code: int, params: FloatArray, state: FloatArray, row: int, action: int, u: Any
) -> tuple[float, bool]:
    """Advance copy ``row`` by ``action`` (valid for the task) with ``u``; (reward, terminated)."""
    if code == FLASHING_GOAL:
        return _flashing_goal_step(params, state, row, action, u)
    if code == MOVING_GOAL:
        return _moving_goal_step(params, state, row, action, u)
    return _pole_balancing_step(params, state, row, action)


@compiled(inline="always")
def observe_row(code: int, params: FloatArray, state: FloatArray, row: int, out: Any) -> None:
    """Write copy ``row``'s observation (OBS_DIM[code] floats) to ``out``."""
    if code == POLE_BALANCING:
        for j in range(4):
            out[j] = state[row, j]
    else:
        out[0] = state[row, X]
        out[1] = state[row, Y]


@compiled(inline="always")
def outcome_row(code: int, params: FloatArray, state: FloatArray, row: int) -> int:
    """What info says of copy ``row`` now: -1 for nothing, else an index into outcome names.

    Navigation: ``info["goal"]`` as the goal's index (-1 for "none"); PoleBalancing: 0
    ("failed") when ``info["failed"]`` is True.
    """
    if code == POLE_BALANCING:
        return 0 if _pole_failed(params, state, row) else -1
    return int(state[row, GOAL]) - 1


@compiled
def reset_rows(
    code: int,
    params: FloatArray,
    state: FloatArray,
    rows: BoolArray,
    u: FloatArray,
    restarted: BoolArray,
) -> None:
    """:func:`reset_row` for every copy in ``rows``, row ``i`` from ``u[i]``."""
    n = N_RESET_UNIFORMS[code]
    for row in range(state.shape[0]):
        if rows[row]:
            reset_row(code, params, state, row, u[row, :n], restarted[row])


@compiled
def observe_rows(code: int, params: FloatArray, state: FloatArray, out: FloatArray) -> None:
    """Every copy's observation into ``out`` (B, OBS_DIM[code])."""
    for row in range(state.shape[0]):
        observe_row(code, params, state, row, out[row])


@compiled
def step_rows(
    code: int,
    params: FloatArray,
    state: FloatArray,
    actions: IntArray,
    u: FloatArray,
    reward_out: FloatArray,
    terminated_out: BoolArray,
) -> None:
    """:func:`step_row` for every copy, row ``i`` with ``actions[i]`` and ``u[i]``."""
    n = N_STEP_UNIFORMS[code]
    for row in range(state.shape[0]):
        reward_out[row], terminated_out[row] = step_row(
            code, params, state, row, actions[row], u[row, :n]
        )


@compiled
def vector_step(
    code: int,
    params: FloatArray,
    state: FloatArray,
    elapsed: npt.NDArray[np.int64],
    autoreset: BoolArray,
    max_steps: int,
    actions: IntArray,
    u: FloatArray,
    u_pos: npt.NDArray[np.int64],
    obs_out: FloatArray,
    reward_out: FloatArray,
    terminated_out: BoolArray,
    truncated_out: BoolArray,
    outcome_out: npt.NDArray[np.int64],
) -> bool:
    """One step of a vector env (``TaskVectorEnv.step``): next-step autoreset, time limit.

    A copy flagged in ``autoreset`` is reset instead (its action ignored; reward 0, both
    flags False, elapsed 0); every other copy is stepped, ``elapsed += 1`` and truncated
    once ``elapsed >= max_steps`` (``max_steps <= 0``: no limit). ``autoreset`` becomes
    ``terminated | truncated``. Copy ``i`` reads its uniforms from ``u[i, u_pos[i]:]`` and
    advances ``u_pos[i]`` by what it used. If some copy has too few uniforms left, returns
    False and changes nothing (refill ``u`` and call again); else True.

    Arrays, B copies: ``state`` (B, S), ``elapsed`` int64 (B,) and ``autoreset`` bool (B,)
    are updated in place; ``actions`` int64 (B,) must be valid actions of the task (not
    checked here); ``u`` float64 (B, L) with L >= max(N_STEP_UNIFORMS[code],
    N_RESET_UNIFORMS[code]); ``u_pos`` int64 (B,); the outputs ``obs_out`` float64
    (B, OBS_DIM[code]), ``reward_out`` float64, ``terminated_out`` / ``truncated_out`` bool
    and ``outcome_out`` int64 (B,) (:func:`outcome_row`) are overwritten row by row.
    """
    width = u.shape[1]
    n_reset = N_RESET_UNIFORMS[code]
    n_step = N_STEP_UNIFORMS[code]
    for row in range(state.shape[0]):
        need = n_reset if autoreset[row] else n_step
        if u_pos[row] + need > width:
            return False
    for row in range(state.shape[0]):
        p = u_pos[row]
        if autoreset[row]:
            reset_row(code, params, state, row, u[row, p : p + n_reset], False)
            u_pos[row] = p + n_reset
            elapsed[row] = 0
            reward_out[row] = 0.0
            terminated_out[row] = False
            truncated_out[row] = False
            autoreset[row] = False
        else:
            reward, terminated = step_row(
                code, params, state, row, actions[row], u[row, p : p + n_step]
            )
            u_pos[row] = p + n_step
            elapsed[row] += 1
            truncated = max_steps > 0 and elapsed[row] >= max_steps
            reward_out[row] = reward
            terminated_out[row] = terminated
            truncated_out[row] = truncated
            autoreset[row] = terminated or truncated
        observe_row(code, params, state, row, obs_out[row])
        outcome_out[row] = outcome_row(code, params, state, row)
    return True


@dataclass(frozen=True)
class CompiledEnv:
    """An rlci env as the arrays its kernels act on (views of the env's own arrays).

    Running :func:`vector_step` on these fields, with uniforms drawn from ``generators``
    (see :class:`rlci._rng.UniformBlocks`, then ``settle()``), leaves the Python env exactly
    as if its ``step`` had been called with the same actions.

    Attributes
    ----------
    task_code : int
        The task (:data:`FLASHING_GOAL`, :data:`MOVING_GOAL`, :data:`POLE_BALANCING`).
    params : ndarray of float64, shape (P,)
        The task's constants.
    state : ndarray of float64, shape (B, S)
        The state of every copy (the env's own array, changed in place).
    elapsed : ndarray of int64, shape (B,)
        Steps taken in the current episode of each copy.
    autoreset : ndarray of bool, shape (B,)
        The copies whose episode ended on the last step (the next step resets them).
    max_steps : int
        The time limit (0: none).
    generators : tuple of numpy Generator
        Copy ``i``'s Generator (the env's own object; valid until a seeded reset).
    n_step_uniforms, n_reset_uniforms : int
        Uniforms a copy consumes per step and per reset.
    obs_dim : int
        Length of one observation.
    outcome_names : tuple of str
        What an outcome code ``k >= 0`` of :func:`outcome_row` means (``info["goal"]`` is
        ``outcome_names[k]``, or ``info["failed"]`` is True for "failed"); -1 is none.
    """

    task_code: int
    params: FloatArray
    state: FloatArray
    elapsed: npt.NDArray[np.int64]
    autoreset: BoolArray
    max_steps: int
    generators: tuple[np.random.Generator, ...]
    n_step_uniforms: int
    n_reset_uniforms: int
    obs_dim: int
    outcome_names: tuple[str, ...]


@compiled
def outcome_rows(
    code: int, params: FloatArray, state: FloatArray, out: npt.NDArray[np.int64]
) -> None:
    """Every copy's :func:`outcome_row` into ``out`` (B,)."""
    for row in range(state.shape[0]):
        out[row] = outcome_row(code, params, state, row)
