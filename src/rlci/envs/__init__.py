"""The paper's three tasks as Gymnasium environments, single and natively vectorised.

Importing :mod:`rlci.envs` registers them with Gymnasium (so does ``import rlci``, see
:mod:`rlci`), by string entry points:

- ``rlci/FlashingGoal-v0`` (section 6.1): :class:`FlashingGoalEnv` and
  :class:`FlashingGoalVectorEnv`;
- ``rlci/MovingGoal-v1`` (section 6.3, the paper's room: the new goal beyond the old one):
  :class:`MovingGoalV1Env` and :class:`MovingGoalV1VectorEnv`;
- ``rlci/MovingGoal-v0`` (the new goal mirrors the old one, as far from the start):
  :class:`MovingGoalEnv` and :class:`MovingGoalVectorEnv`;
- ``rlci/PoleBalancing-v0`` (section 6.2): :class:`PoleBalancingEnv` and
  :class:`PoleBalancingVectorEnv`.

Use ``gymnasium.make(id)`` for one environment and ``gymnasium.make_vec(id, num_envs=N,
vectorization_mode="vector_entry_point")`` for N independent copies stepped in one compiled
call (sub-env ``i`` of ``reset(seed=s)`` is the single env reset with ``seed=s + i``).
Every env has ``metadata["tiling_bounds"]`` (the box a tile coder should cover) and
``metadata["gamma"]`` (the task's discount). The navigation tasks render to RGB arrays;
:func:`trajectory_rgb` and :func:`plot_trajectory` draw trajectories on their room.

Examples
--------
>>> import gymnasium as gym
>>> import rlci
>>> envs = gym.make_vec(
...     "rlci/FlashingGoal-v0", num_envs=30, vectorization_mode="vector_entry_point"
... )
>>> obs, info = envs.reset(seed=0)
>>> obs.shape
(30, 2)
>>> obs, reward, terminated, truncated, info = envs.step(envs.action_space.sample())
>>> sorted(info)
['_goal', 'goal']
"""

from rlci._registration import ENV_IDS, register_envs
from rlci.envs._navigation import ACTION_NAMES, Region, RoomLayout
from rlci.envs.flashing_goal import FlashingGoalEnv, FlashingGoalVectorEnv
from rlci.envs.moving_goal import MovingGoalEnv, MovingGoalVectorEnv
from rlci.envs.moving_goal_v1 import MovingGoalV1Env, MovingGoalV1VectorEnv
from rlci.envs.pole_balancing import PoleBalancingEnv, PoleBalancingVectorEnv
from rlci.envs.rendering import plot_trajectory, trajectory_rgb

register_envs()

__all__ = [
    "ACTION_NAMES",
    "ENV_IDS",
    "FlashingGoalEnv",
    "FlashingGoalVectorEnv",
    "MovingGoalEnv",
    "MovingGoalV1Env",
    "MovingGoalV1VectorEnv",
    "MovingGoalVectorEnv",
    "PoleBalancingEnv",
    "PoleBalancingVectorEnv",
    "Region",
    "RoomLayout",
    "plot_trajectory",
    "register_envs",
    "trajectory_rgb",
]
