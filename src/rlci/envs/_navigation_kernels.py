"""The dynamics of the two navigation tasks (FlashingGoal, MovingGoal) as numba kernels.

One row (copy) of ``state`` at a time, as :mod:`rlci.envs._kernels` dispatches them; the
column and parameter indices below are the layouts that module's docstring describes.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rlci._jit import compiled
from rlci._typing import FloatArray, IntArray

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


@compiled(inline="always")
def _clip(value: float, low: float, high: float) -> float:
    """``np.clip`` of one float: ``min(max(value, low), high)``, with numpy's comparisons."""
    v = value if value > low else low
    return v if v < high else high


@compiled(inline="always")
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


@compiled(inline="always")
def _in_disc(x: float, y: float, cx: float, cy: float, radius: float) -> bool:
    """Whether (x, y) lies in the disc: ``(x - cx)^2 + (y - cy)^2 <= radius^2``."""
    ox = x - cx
    oy = y - cy
    return ox * ox + oy * oy <= radius * radius


@compiled(inline="always")
def _navigation_move(params: FloatArray, state: FloatArray, row: int, action: int, u: Any) -> None:
    """Move copy ``row`` by ``action`` with the noise of ``u[0:3]``, in place."""
    x, y = move(
        state[row, X], state[row, Y], action, u[0], u[1], u[2],
        params[STEP_SIZE], params[NOISE_PROB], params[NOISE_SCALE],
        params[LOW_X], params[LOW_Y], params[HIGH_X], params[HIGH_Y],
    )  # fmt: skip
    state[row, X] = x
    state[row, Y] = y


@compiled(inline="always")
def _navigation_reset(params: FloatArray, state: FloatArray, row: int, u: Any) -> None:
    """Copy ``row`` at the start plus jitter ``start_noise * (2 u - 1)`` (clipped); no goal."""
    noise = params[START_NOISE]
    jitter_x = noise * (2.0 * u[0] - 1.0)
    jitter_y = noise * (2.0 * u[1] - 1.0)
    state[row, X] = _clip(params[START_X] + jitter_x, params[LOW_X], params[HIGH_X])
    state[row, Y] = _clip(params[START_Y] + jitter_y, params[LOW_Y], params[HIGH_Y])
    state[row, GOAL] = 0.0


@compiled(inline="always")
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


@compiled(inline="always")
def _moving_goal_reset(
    params: FloatArray, state: FloatArray, row: int, u: Any, restarted: bool
) -> None:
    """MovingGoal: episode ``episode + 1`` (1 after a seeded reset), at the start."""
    if restarted:
        state[row, EPISODE] = 0.0
    state[row, EPISODE] += 1.0
    _navigation_reset(params, state, row, u)


@compiled(inline="always")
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
