"""The dynamics of rlci's tasks as numba kernels: the one implementation of every task.

Each task keeps the state of its ``B`` copies in one float64 array ``state (B, S)`` and its
constants in one float64 vector ``params (P,)``; a task is named by an integer code
(:data:`FLASHING_GOAL`, :data:`MOVING_GOAL`, :data:`POLE_BALANCING`). The kernels act on one
row (one copy) at a time and dispatch on the code with an if-chain, so that they compile
once and are cached across processes (a kernel that took the dynamics as a function
argument would be recompiled in every process). The randomness comes in as uniforms on
[0, 1), drawn in Python from each copy's own Generator: a reset of one copy consumes
:data:`N_RESET_UNIFORMS` ``[code]`` of them, a step :data:`N_STEP_UNIFORMS` ``[code]``.

:class:`rlci.envs._core.TaskEnv` and :class:`rlci.envs._core.TaskVectorEnv` step through
these kernels; :func:`compiled_form` hands the same arrays to a caller (the agents' compiled
training loop) that runs :func:`vector_step` many times inside one compiled call.

Layouts (column and parameter indices are the module constants below):

- navigation state: ``x, y, goal`` (goal code: 0 none, else an index + 1 into the task's
  outcome names) and, for MovingGoal, ``episode`` (1 after the first or a seeded reset);
- navigation params: room ``low (x, y)``, ``high (x, y)``, ``step_size``, ``noise_prob``,
  ``noise_scale``, ``start (x, y)``, ``start_noise``, then the task's goals and rewards;
- cart-pole state: ``x, x_dot, theta, theta_dot`` (failure is a function of it);
- cart-pole params: ``gravity, cart_mass, pole_mass, half_length, force, tau,
  x_threshold, theta_threshold`` (radians) and ``start_noise``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from rlci._jit import compiled
from rlci._typing import BoolArray, FloatArray, IntArray

if TYPE_CHECKING:
    from rlci.envs.flashing_goal import FlashingGoalParams
    from rlci.envs.moving_goal import MovingGoalParams
    from rlci.envs.pole_balancing import PoleBalancingParams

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

# Navigation state columns.
X, Y, GOAL, EPISODE = 0, 1, 2, 3
# Navigation params shared by both navigation tasks.
LOW_X, LOW_Y, HIGH_X, HIGH_Y = 0, 1, 2, 3
STEP_SIZE, NOISE_PROB, NOISE_SCALE = 4, 5, 6
START_X, START_Y, START_NOISE = 7, 8, 9
# FlashingGoal params.
SMALL_X, SMALL_Y, SMALL_RADIUS, SMALL_REWARD = 10, 11, 12, 13
FLASH_X, FLASH_Y, FLASH_RADIUS, FG_STEP_REWARD = 14, 15, 16, 17
N_FLASH_REWARDS, FLASH_REWARDS = 18, 19
# MovingGoal params.
OLD_X, OLD_Y, NEW_X, NEW_Y, GOAL_RADIUS = 10, 11, 12, 13, 14
MG_STEP_REWARD, GOAL_REWARD, OLD_GOAL_REWARD, MOVE_AFTER = 15, 16, 17, 18
# PoleBalancing params (its state columns are x, x_dot, theta, theta_dot).
GRAVITY, CART_MASS, POLE_MASS, HALF_LENGTH, FORCE, TAU = 0, 1, 2, 3, 4, 5
X_THRESHOLD, THETA_THRESHOLD, PB_START_NOISE = 6, 7, 8


def _navigation_params(
    room_low: tuple[float, float],
    room_high: tuple[float, float],
    step_size: float,
    noise_prob: float,
    noise_scale: float,
    start: tuple[float, float],
    start_noise: float,
) -> list[float]:
    """The params both navigation tasks start with (indices LOW_X to START_NOISE)."""
    return [*room_low, *room_high, step_size, noise_prob, noise_scale, *start, start_noise]


def flashing_goal_params(p: FlashingGoalParams) -> FloatArray:
    """FlashingGoal's constants as the kernels' ``params`` vector."""
    head = _navigation_params(
        p.room_low, p.room_high, p.step_size, p.noise_prob, p.noise_scale, p.start, p.start_noise
    )
    goals = [
        *p.small_goal_center, p.small_goal_radius, p.small_goal_reward,
        *p.flashing_goal_center, p.flashing_goal_radius, p.step_reward,
    ]  # fmt: skip
    rewards = [float(len(p.flashing_rewards)), *p.flashing_rewards]
    return np.array(head + goals + rewards, dtype=np.float64)


def moving_goal_params(p: MovingGoalParams) -> FloatArray:
    """MovingGoal's constants as the kernels' ``params`` vector."""
    head = _navigation_params(
        p.room_low, p.room_high, p.step_size, p.noise_prob, p.noise_scale, p.start, p.start_noise
    )
    goals = [
        *p.goal_center, *p.new_goal_center, p.goal_radius,
        p.step_reward, p.goal_reward, p.old_goal_reward, float(p.move_after_episodes),
    ]  # fmt: skip
    return np.array(head + goals, dtype=np.float64)


def pole_balancing_params(p: PoleBalancingParams) -> FloatArray:
    """PoleBalancing's constants as the kernels' ``params`` vector."""
    return np.array(
        [
            p.gravity, p.cart_mass, p.pole_mass, p.half_length, p.force, p.tau,
            p.x_threshold, p.theta_threshold, p.start_noise,
        ],
        dtype=np.float64,
    )  # fmt: skip


# ----------------------------------------------------------------------------- navigation


@compiled
def _clip(value: float, low: float, high: float) -> float:
    """``np.clip`` of one float: ``min(max(value, low), high)``, with numpy's comparisons."""
    v = value if value > low else low
    return v if v < high else high


@compiled
def move(
    x: float,
    y: float,
    action: int,
    u0: float,
    u1: float,
    u2: float,
    step_size: float,
    noise_prob: float,
    noise_scale: float,
    low_x: float,
    low_y: float,
    high_x: float,
    high_y: float,
) -> tuple[float, float]:
    """One move: the action's step (0 N +y, 1 S -y, 2 E +x, 3 W -x), perturbed if u0 < noise_prob.

    The perturbation is ``noise_scale * (2 u - 1)`` in x (u1) and y (u2), uniform on
    [-noise_scale, noise_scale]; the walls stop the agent (the position is clipped).
    """
    dx = 0.0
    dy = 0.0
    if action == 0:
        dy = step_size
    elif action == 1:
        dy = -step_size
    elif action == 2:
        dx = step_size
    else:
        dx = -step_size
    if u0 < noise_prob:
        dx = dx + noise_scale * (2.0 * u1 - 1.0)
        dy = dy + noise_scale * (2.0 * u2 - 1.0)
    return _clip(x + dx, low_x, high_x), _clip(y + dy, low_y, high_y)


@compiled
def _in_disc(x: float, y: float, cx: float, cy: float, radius: float) -> bool:
    """Whether (x, y) lies in the disc: ``(x - cx)^2 + (y - cy)^2 <= radius^2``."""
    ox = x - cx
    oy = y - cy
    return ox * ox + oy * oy <= radius * radius


@compiled
def _navigation_move(params: FloatArray, state: FloatArray, row: int, action: int, u: Any) -> None:
    """Move copy ``row`` by ``action`` with the noise of ``u[0:3]``, in place."""
    x, y = move(
        state[row, X], state[row, Y], action, u[0], u[1], u[2],
        params[STEP_SIZE], params[NOISE_PROB], params[NOISE_SCALE],
        params[LOW_X], params[LOW_Y], params[HIGH_X], params[HIGH_Y],
    )  # fmt: skip
    state[row, X] = x
    state[row, Y] = y


@compiled
def _navigation_reset(params: FloatArray, state: FloatArray, row: int, u: Any) -> None:
    """Copy ``row`` at the start plus jitter ``start_noise * (2 u - 1)`` (clipped); no goal."""
    noise = params[START_NOISE]
    jitter_x = noise * (2.0 * u[0] - 1.0)
    jitter_y = noise * (2.0 * u[1] - 1.0)
    state[row, X] = _clip(params[START_X] + jitter_x, params[LOW_X], params[HIGH_X])
    state[row, Y] = _clip(params[START_Y] + jitter_y, params[LOW_Y], params[HIGH_Y])
    state[row, GOAL] = 0.0


@compiled
def _flashing_goal_step(
    params: FloatArray, state: FloatArray, row: int, action: int, u: Any
) -> tuple[float, bool]:
    """FlashingGoal: move; the small goal pays its reward, the flashing goal a random one.

    The flashing reward is ``flashing_rewards[floor(u[3] K)]``, uniform over the K values;
    the small goal wins if a position were in both (they are disjoint).
    """
    _navigation_move(params, state, row, action, u)
    x, y = state[row, X], state[row, Y]
    small = _in_disc(x, y, params[SMALL_X], params[SMALL_Y], params[SMALL_RADIUS])
    flashing = _in_disc(x, y, params[FLASH_X], params[FLASH_Y], params[FLASH_RADIUS])
    k = int(params[N_FLASH_REWARDS])
    pick = min(int(u[3] * params[N_FLASH_REWARDS]), k - 1)
    if small:
        state[row, GOAL] = 1.0
        return params[SMALL_REWARD], True
    if flashing:
        state[row, GOAL] = 2.0
        return params[FLASH_REWARDS + pick], True
    state[row, GOAL] = 0.0
    return params[FG_STEP_REWARD], False


@compiled
def _moving_goal_reset(
    params: FloatArray, state: FloatArray, row: int, u: Any, restarted: bool
) -> None:
    """MovingGoal: episode ``episode + 1`` (1 after a seeded reset), at the start."""
    if restarted:
        state[row, EPISODE] = 0.0
    state[row, EPISODE] += 1.0
    _navigation_reset(params, state, row, u)


@compiled
def _moving_goal_step(
    params: FloatArray, state: FloatArray, row: int, action: int, u: Any
) -> tuple[float, bool]:
    """MovingGoal: move; before the move only the old region ends (goal_reward), after it
    the new region pays goal_reward and the old one ends the episode with old_goal_reward."""
    _navigation_move(params, state, row, action, u)
    x, y = state[row, X], state[row, Y]
    radius = params[GOAL_RADIUS]
    moved = state[row, EPISODE] > params[MOVE_AFTER]
    in_old = _in_disc(x, y, params[OLD_X], params[OLD_Y], radius)
    in_new = moved and _in_disc(x, y, params[NEW_X], params[NEW_Y], radius)
    if in_new:
        state[row, GOAL] = 2.0
        return params[GOAL_REWARD], True
    if in_old:
        state[row, GOAL] = 1.0
        return (params[OLD_GOAL_REWARD] if moved else params[GOAL_REWARD]), True
    state[row, GOAL] = 0.0
    return params[MG_STEP_REWARD], False


# ----------------------------------------------------------------------------- cart-pole


@compiled
def cart_pole_euler(
    params: FloatArray, x: float, x_dot: float, theta: float, theta_dot: float, push: float
) -> tuple[float, float, float, float]:
    """One Euler step of the frictionless cart-pole under force ``push`` (N).

    With M the cart mass, m the pole mass, l the half-length and g gravity (Barto, Sutton
    and Anderson 1983, as corrected by Florian 2007)::

        temp      = (F + m l theta_dot^2 sin(theta)) / (M + m)
        theta_acc = (g sin(theta) - cos(theta) temp) / (l (4/3 - m cos(theta)^2 / (M + m)))
        x_acc     = temp - m l theta_acc cos(theta) / (M + m)

    then explicit Euler with step tau: positions move with the *old* velocities.
    """
    pole_mass = params[POLE_MASS]
    half_length = params[HALF_LENGTH]
    tau = params[TAU]
    total_mass = params[CART_MASS] + pole_mass
    pole_moment = pole_mass * half_length
    cos_theta = math.cos(theta)
    sin_theta = math.sin(theta)
    temp = (push + pole_moment * (theta_dot * theta_dot) * sin_theta) / total_mass
    theta_acc = (params[GRAVITY] * sin_theta - cos_theta * temp) / (
        half_length * (4.0 / 3.0 - pole_mass * (cos_theta * cos_theta) / total_mass)
    )
    x_acc = temp - pole_moment * theta_acc * cos_theta / total_mass
    return (
        x + tau * x_dot,
        x_dot + tau * x_acc,
        theta + tau * theta_dot,
        theta_dot + tau * theta_acc,
    )


@compiled
def _pole_failed(params: FloatArray, state: FloatArray, row: int) -> bool:
    """The cart left the track (|x| > x_threshold) or the pole fell (|theta| > limit)."""
    off_track: bool = abs(state[row, 0]) > params[X_THRESHOLD]
    fallen: bool = abs(state[row, 2]) > params[THETA_THRESHOLD]
    return off_track or fallen


@compiled
def _pole_balancing_step(
    params: FloatArray, state: FloatArray, row: int, action: int
) -> tuple[float, bool]:
    """Push left (action 0) or right (1) with ``force``; +1 every step, the failing one too."""
    push = params[FORCE] if action == 1 else -params[FORCE]
    x, x_dot, theta, theta_dot = cart_pole_euler(
        params, state[row, 0], state[row, 1], state[row, 2], state[row, 3], push
    )
    state[row, 0] = x
    state[row, 1] = x_dot
    state[row, 2] = theta
    state[row, 3] = theta_dot
    return 1.0, _pole_failed(params, state, row)


@compiled
def _pole_balancing_reset(params: FloatArray, state: FloatArray, row: int, u: Any) -> None:
    """At rest at the origin plus ``start_noise * (2 u - 1)`` per component.

    The validated ``start_noise`` is inside the failure limits, so a reset never fails.
    """
    for j in range(4):
        state[row, j] = params[PB_START_NOISE] * (2.0 * u[j] - 1.0)


# ----------------------------------------------------------------------------- dispatch


@compiled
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


@compiled
def step_row(
    code: int, params: FloatArray, state: FloatArray, row: int, action: int, u: Any
) -> tuple[float, bool]:
    """Advance copy ``row`` by ``action`` (valid for the task) with ``u``; (reward, terminated)."""
    if code == FLASHING_GOAL:
        return _flashing_goal_step(params, state, row, action, u)
    if code == MOVING_GOAL:
        return _moving_goal_step(params, state, row, action, u)
    return _pole_balancing_step(params, state, row, action)


@compiled
def observe_row(code: int, params: FloatArray, state: FloatArray, row: int, out: Any) -> None:
    """Write copy ``row``'s observation (OBS_DIM[code] floats) to ``out``."""
    if code == POLE_BALANCING:
        for j in range(4):
            out[j] = state[row, j]
    else:
        out[0] = state[row, X]
        out[1] = state[row, Y]


@compiled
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


def compiled_form(env: object) -> CompiledEnv | None:
    """The arrays of an rlci env for the kernels; None for any other env (or a wrapped one).

    A :class:`rlci.envs._core.TaskVectorEnv` (what ``gymnasium.make_vec(id,
    vectorization_mode="vector_entry_point")`` returns, unwrapped) gives its copies, time
    limit and autoreset flags. A single :class:`rlci.envs._core.TaskEnv` gives one copy and
    no time limit (that is ``gymnasium.make``'s ``TimeLimit`` wrapper, so ``gymnasium.make``
    returns an env this function cannot see through); :func:`vector_step` on it steps it as
    a ``SyncVectorEnv`` over it would (an episode that ended is reset by the next step).
    The env must have been reset; build the form again after a seeded reset (which gives
    the copies new Generators).
    """
    # _core imports this module (its envs step through the kernels), so import it here.
    from rlci.envs._core import TaskEnv, TaskVectorEnv

    if isinstance(env, (TaskEnv, TaskVectorEnv)):
        return env._compiled_form()
    return None


@compiled
def move_rows(
    position: FloatArray,
    actions: IntArray,
    u: FloatArray,
    step_size: float,
    noise_prob: float,
    noise_scale: float,
    low: FloatArray,
    high: FloatArray,
) -> FloatArray:
    """:func:`move` of every row of ``position`` (B, 2) with ``actions`` (B,) and ``u`` (B, 3)."""
    out = np.empty_like(position)
    for row in range(position.shape[0]):
        out[row, 0], out[row, 1] = move(
            position[row, 0], position[row, 1], actions[row], u[row, 0], u[row, 1], u[row, 2],
            step_size, noise_prob, noise_scale, low[0], low[1], high[0], high[1],
        )  # fmt: skip
    return out


@compiled
def cart_pole_euler_rows(params: FloatArray, state: FloatArray, push: FloatArray) -> FloatArray:
    """:func:`cart_pole_euler` of every row of ``state`` (B, 4) under ``push`` (B,)."""
    out = np.empty_like(state)
    for row in range(state.shape[0]):
        out[row, 0], out[row, 1], out[row, 2], out[row, 3] = cart_pole_euler(
            params, state[row, 0], state[row, 1], state[row, 2], state[row, 3], push[row]
        )
    return out


@compiled
def outcome_rows(
    code: int, params: FloatArray, state: FloatArray, out: npt.NDArray[np.int64]
) -> None:
    """Every copy's :func:`outcome_row` into ``out`` (B,)."""
    for row in range(state.shape[0]):
        out[row] = outcome_row(code, params, state, row)
