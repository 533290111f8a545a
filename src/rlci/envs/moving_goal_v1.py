"""MovingGoal-v1: the paper's tracking room, the new goal beyond the old one (section 6.3).

The task of :mod:`rlci.envs.moving_goal` in the other reading of its room: only the
geometry (:data:`V1_CONSTANTS`) differs from ``rlci/MovingGoal-v0``.
"""

from __future__ import annotations

from typing import Any

from rlci import _registration
from rlci.envs.moving_goal import MovingGoalEnv, MovingGoalVectorEnv

MAX_EPISODE_STEPS = _registration.MAX_EPISODE_STEPS["rlci/MovingGoal-v1"]
"""Registered time limit (``max_episode_steps``) of ``rlci/MovingGoal-v1`` (as v0)."""

V1_CONSTANTS: dict[str, Any] = {
    "start": (0.1, 0.1),
    "goal_center": (0.45, 0.45),
    "new_goal_center": (0.75, 0.75),
}
"""The constants in which ``rlci/MovingGoal-v1`` differs from v0 (the rest are shared)."""


class MovingGoalV1Env(MovingGoalEnv):
    r"""The paper's tracking room: the new goal lies beyond the old one (section 6.3).

    ## Description
    The task of :class:`MovingGoalEnv` (-1 per step, +10 at the terminal goal; after
    ``move_after_episodes`` = 150 episodes the goal is teleported, the new region pays +10
    and the old region still ends the episode but pays 0) in the room section 6.3
    describes: "the agent learns to go to a goal and then another, better goal becomes
    available (near the first goal to better guide it to the next goal)", "within 50 steps
    of the previous goal". This is shaping by successive approximations: the first goal is
    a waypoint on the way to the second.

    Geometry (the paper gives no coordinates; these follow its words):

    - the room is [0, 1] x [0, 1]; one step moves 0.1;
    - start (0.1, 0.1), near the south-west corner;
    - old goal: disc of radius 0.12 around (0.45, 0.45), the middle of the room, 6 steps
      from the start (3 E, 3 N to (0.4, 0.4));
    - new goal: the same disc around (0.75, 0.75), on the same heading beyond the old one,
      12 steps from the start (6 E, 6 N to (0.7, 0.7)) and 6 steps (city-block, centre to
      centre) from the old goal.

    Why:

    - *Better although farther.* After the move, the shortest return to the new goal is
      11 x (-1) + 10 = -1 and to the old one 5 x (-1) + 0 = -5: the new goal is worth 4
      more per episode. Any detour of fewer than 10 extra steps keeps it better; 6 extra
      steps leave a margin for the 10% motion noise.
    - *Near the old goal, to guide the agent to it.* The way the agent has learned leads
      towards the new goal: from (0.3, 0.3), two steps before the old region on the way
      to it, the new goal is 8 steps away, so following the old way costs nothing. The
      old goal, still terminal, blocks the straight continuation, so every shortest path
      from there passes beside the old region (for example 3 N along its west side, then
      4 E, 1 N). The 6 steps between the goals are far inside the paper's bound of 50 (a
      bound which in this small room holds anywhere).
    - No grid point of the noiseless moves lies on a goal border, and both paths are short
      enough for 30 runs x hundreds of episodes to stay cheap.

    :class:`MovingGoalEnv` (``rlci/MovingGoal-v0``) is the other reading, kept unchanged:
    the new goal is the old one mirrored, exactly as far from the start.

    ## Action Space
    ``Discrete(4)``: 0 = N (+y), 1 = S (-y), 2 = E (+x), 3 = W (-x), each a move of
    ``step_size``, perturbed with probability ``noise_prob`` (10%) by uniform noise on
    [-``noise_scale``, ``noise_scale``] in x and y (section 6.1's dynamics, as in v0).
    Walls clip the position.

    ## Observation Space
    ``Box(room_low, room_high, (2,), float64)``:

    | Num | Observation | Min | Max | Unit       |
    |-----|-------------|-----|-----|------------|
    | 0   | x position  | 0   | 1   | room units |
    | 1   | y position  | 0   | 1   | room units |

    ``metadata["tiling_bounds"]`` is the room; ``metadata["gamma"]`` is 1.0.

    ## Rewards
    ``step_reward`` (-1) per step that does not end in a goal; ``goal_reward`` (+10) on
    entering the goal (before the move the old region, the new region being ordinary
    floor; after it the new one); ``old_goal_reward`` (0) on entering the old region after
    the move.

    ## Starting State
    ``start`` (0.1, 0.1) plus uniform jitter on [-``start_noise``, ``start_noise``]
    (default 0).

    ## Episode End
    - Termination: the agent enters the goal region or, after the move, either region;
      ``info["goal"]`` is "old" or "new" (the region entered), "none" otherwise.
    - Truncation: after ``max_episode_steps`` steps, from the registry: 200 for
      ``rlci/MovingGoal-v1`` (as v0).

    ## Arguments
    ``gymnasium.make("rlci/MovingGoal-v1", render_mode="rgb_array", **constants)`` with the
    keyword arguments of :class:`MovingGoalEnv`; ``start``, ``goal_center`` and
    ``new_goal_center`` default to the geometry above (:data:`V1_CONSTANTS`). The vector
    form is :class:`MovingGoalV1VectorEnv`.

    ## Version History
    - v1: the paper's room: the new goal beyond the old one, farther from the start.
    - v0: the new goal mirrors the old one (:class:`MovingGoalEnv`).
    """

    def __init__(self, render_mode: str | None = None, **constants: Any) -> None:
        super().__init__(render_mode, **{**V1_CONSTANTS, **constants})


class MovingGoalV1VectorEnv(MovingGoalVectorEnv):
    """``num_envs`` independent copies of :class:`MovingGoalV1Env`, stepped in one compiled call.

    The vector form of ``rlci/MovingGoal-v1``: :class:`MovingGoalVectorEnv` with the
    geometry of :data:`V1_CONSTANTS` as its defaults (same parameters and semantics).
    """

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = MAX_EPISODE_STEPS,
        render_mode: str | None = None,
        **constants: Any,
    ) -> None:
        super().__init__(num_envs, max_episode_steps, render_mode, **{**V1_CONSTANTS, **constants})
