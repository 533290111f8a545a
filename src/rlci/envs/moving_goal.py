"""MovingGoal: navigation whose goal is teleported after 150 episodes (paper, section 6.3).

``rlci/MovingGoal-v0``, the room in which the new goal mirrors the old one; the paper's
reading, the new goal beyond the old one, is :mod:`rlci.envs.moving_goal_v1`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from rlci import _registration
from rlci._typing import BoolArray, FloatArray
from rlci._validation import check_int, check_probability, check_real
from rlci.envs import _kernels, _navigation_kernels
from rlci.envs import _navigation as nav
from rlci.envs._core import TaskEnv, UInt8Array
from rlci.envs._vector_env import TaskVectorEnv
from rlci.envs.rendering import trajectory_rgb

GOAL_NAMES: tuple[str, ...] = ("none", "old", "new")
"""Values of ``info["goal"]``: "old" is the original goal region, "new" the teleported one."""

_GOAL_NAMES = np.array(GOAL_NAMES, dtype=object)

MAX_EPISODE_STEPS = _registration.MAX_EPISODE_STEPS["rlci/MovingGoal-v0"]
"""Registered time limit (``max_episode_steps``) of ``rlci/MovingGoal-v0``."""
MOVE_AFTER_EPISODES = 150
"""Default ``move_after_episodes``: the goal moves after this many episodes (section 6.3)."""


@dataclass(frozen=True)
class MovingGoalParams:
    """The validated constants of MovingGoal (see :class:`MovingGoalEnv`)."""

    room_low: tuple[float, float]
    room_high: tuple[float, float]
    step_size: float
    noise_prob: float
    noise_scale: float
    start: tuple[float, float]
    start_noise: float
    goal_center: tuple[float, float]
    new_goal_center: tuple[float, float]
    goal_radius: float
    step_reward: float
    goal_reward: float
    old_goal_reward: float
    move_after_episodes: int
    max_move_steps: float
    gamma: float


def _moving_goal_iv(
    room_low: object,
    room_high: object,
    step_size: object,
    noise_prob: object,
    noise_scale: object,
    start: object,
    start_noise: object,
    goal_center: object,
    new_goal_center: object,
    goal_radius: object,
    step_reward: object,
    goal_reward: object,
    old_goal_reward: object,
    move_after_episodes: object,
    max_move_steps: object,
    gamma: object,
) -> MovingGoalParams:
    """Validate the constructor arguments of MovingGoal."""
    low, high, step = nav.room_iv(room_low, room_high, step_size)
    start_point = nav.point_iv(start, "start")
    nav.inside_iv(start_point, "start", low, high)
    jitter = nav.non_negative(start_noise, "start_noise")
    old = nav.point_iv(goal_center, "goal_center")
    new = nav.point_iv(new_goal_center, "new_goal_center")
    nav.inside_iv(old, "goal_center", low, high)
    nav.inside_iv(new, "new_goal_center", low, high)
    radius = nav.positive(goal_radius, "goal_radius")
    regions = [("old goal", old, radius), ("new goal", new, radius)]
    nav.disjoint_iv(regions)
    nav.start_outside_iv(start_point, jitter, regions)
    limit = nav.positive(max_move_steps, "max_move_steps")
    # Moves are N/S/E/W, so "within 50 steps" is a city-block distance in steps.
    move_steps = (abs(new[0] - old[0]) + abs(new[1] - old[1])) / step
    if move_steps > limit:
        raise ValueError(
            f"new_goal_center must be within max_move_steps={max_move_steps!r} steps of "
            f"goal_center; got {new!r}, {move_steps:.1f} steps from {old!r}"
        )
    move_after = check_int(move_after_episodes, "move_after_episodes", minimum=0)
    noise = nav.non_negative(noise_scale, "noise_scale")
    return MovingGoalParams(
        room_low=low,
        room_high=high,
        step_size=step,
        noise_prob=check_probability(noise_prob, "noise_prob"),
        noise_scale=noise,
        start=start_point,
        start_noise=jitter,
        goal_center=old,
        new_goal_center=new,
        goal_radius=radius,
        step_reward=check_real(step_reward, "step_reward"),
        goal_reward=check_real(goal_reward, "goal_reward"),
        old_goal_reward=check_real(old_goal_reward, "old_goal_reward"),
        move_after_episodes=move_after,
        max_move_steps=limit,
        gamma=check_probability(gamma, "gamma"),
    )


def moving_goal_layout(params: MovingGoalParams, goal_moved: bool) -> nav.RoomLayout:
    """The room, start and goal regions of MovingGoal before or after the move."""
    regions: tuple[nav.Region, ...]
    if not goal_moved:
        regions = (nav.Region("goal", params.goal_center, params.goal_radius, (60, 170, 80)),)
    else:
        regions = (
            nav.Region("old goal", params.goal_center, params.goal_radius, (170, 170, 170)),
            nav.Region("new goal", params.new_goal_center, params.goal_radius, (60, 170, 80)),
        )
    return nav.RoomLayout(params.room_low, params.room_high, params.start, regions)


class MovingGoalTask(nav.RoomTask):
    """B copies of MovingGoal: positions (B, 2), episode counts and the last goal code.

    ``state`` columns (:mod:`rlci.envs._kernels`): x, y, the goal code (index into
    :data:`GOAL_NAMES`) and the episode number. Every reset starts episode ``episode + 1``
    (episode 1 after a seeded reset); the goal has moved once ``episode >
    move_after_episodes``. Before the move only the original region is a goal, paying
    ``goal_reward``; after it, the new region pays ``goal_reward`` and the original region
    still ends the episode but pays ``old_goal_reward``.
    """

    task_code: ClassVar[int] = _kernels.MOVING_GOAL
    outcome_names: ClassVar[tuple[str, ...]] = GOAL_NAMES[1:]

    params: MovingGoalParams

    def __init__(self, params: MovingGoalParams, batch_size: int) -> None:
        super().__init__(_kernels.moving_goal_params(params), params, batch_size)

    @property
    def episode(self) -> npt.NDArray[np.int64]:
        """Each copy's current episode number (0 before the first reset)."""
        return self.state[:, _navigation_kernels.EPISODE].astype(np.int64)

    @property
    def goal_moved(self) -> BoolArray:
        """Whether each copy's goal has moved: ``episode > move_after_episodes``."""
        moved: BoolArray = self.episode > self.params.move_after_episodes
        return moved

    def info(self) -> dict[str, npt.NDArray[Any]]:
        """``goal`` ("new", "old", "none") and ``goal_moved`` (bool) per copy."""
        return {"goal": _GOAL_NAMES[self.goal], "goal_moved": self.goal_moved}

    def render_row(self, row: int, trajectory: FloatArray | None) -> UInt8Array:
        """The room with copy ``row``'s goals, agent (and path)."""
        layout = moving_goal_layout(self.params, bool(self.goal_moved[row]))
        paths = [] if trajectory is None else [trajectory]
        return trajectory_rgb(layout, paths, agent=self.position[row])


_METADATA: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 10}


def _extra_metadata(params: MovingGoalParams) -> dict[str, Any]:
    """The task metadata every MovingGoal env carries: what ``SarsaLambda.for_env`` reads
    (``tiling_bounds`` for the tile coder, ``gamma``) and the report labels with."""
    return {
        "tiling_bounds": (list(params.room_low), list(params.room_high)),
        "gamma": params.gamma,
        "action_names": list(nav.ACTION_NAMES),
    }


class MovingGoalEnv(TaskEnv):
    r"""Navigation to a goal that is teleported after 150 episodes (paper, section 6.3).

    ## Description
    A tracking task. The agent pays -1 per step to reach a terminal goal region worth +10.
    After ``move_after_episodes`` = 150 episodes the goal is teleported to a new place
    within ``max_move_steps`` = 50 steps of the old one: from then on the new region pays
    +10 and the old region still ends the episode but pays 0, a "safe" goal that is now
    worse. An agent that has converged to the old goal must notice the change and
    re-explore; the paper runs it with epsilon = 0, so that only the optimism of the values
    (optimistic initialisation, or an upper confidence bound) drives exploration.

    The environment counts its own episodes: every ``reset()`` starts the next one, and a
    reset with an explicit ``seed`` starts a new experiment (episode 1, goal not moved), so
    that the same seed always gives the same task. Episodes 1 to 150 use the old goal,
    episode 151 on the new one. ``info["goal_moved"]`` says which, at reset and every step.

    Geometry (defaults; the paper gives none, so these are our choice):

    - the room is [0, 1] x [0, 1]; one step moves 0.1;
    - start (0.5, 0.1), the middle of the south wall;
    - old goal: disc of radius 0.12 around (0.15, 0.85), the north-west corner, 10 steps
      from the start (3 W, 7 N);
    - new goal: the same disc around (0.85, 0.85), the north-east corner, 10 steps from the
      start and 7 steps from the old goal.

    Why: the paper's new goal is "better" and "near the first goal to better guide it".
    Mirroring the old goal about the start's axis makes it exactly as far from the start,
    so after the move it is worth 10 more per episode, and close to the old one (7 steps;
    the paper's bound of 50 steps holds, as it does anywhere in this small room). A good
    path of 10 steps keeps the 30 runs x hundreds of episodes cheap. No grid point of the
    noiseless moves lies on a goal border.

    ## Action Space
    ``Discrete(4)``: 0 = N (+y), 1 = S (-y), 2 = E (+x), 3 = W (-x), each a move of
    ``step_size``, perturbed with probability ``noise_prob`` (10%) by uniform noise on
    [-``noise_scale``, ``noise_scale``] in x and y, as in FlashingGoal (the paper does not
    describe this task's dynamics; we reuse section 6.1's). Walls clip the position.

    ## Observation Space
    ``Box(room_low, room_high, (2,), float64)``:

    | Num | Observation | Min | Max | Unit       |
    |-----|-------------|-----|-----|------------|
    | 0   | x position  | 0   | 1   | room units |
    | 1   | y position  | 0   | 1   | room units |

    ``metadata["tiling_bounds"]`` is the room; ``metadata["gamma"]`` is 1.0 (the paper's
    cost-to-goal setting).

    ## Rewards
    ``step_reward`` (-1) per step that does not end in a goal; ``goal_reward`` (+10) on
    entering the goal (before the move, the old region; after it, the new one);
    ``old_goal_reward`` (0) on entering the old region after the move.

    ## Starting State
    ``start`` (0.5, 0.1) plus uniform jitter on [-``start_noise``, ``start_noise``] (default 0).

    ## Episode End
    - Termination: the agent enters the goal region or, after the move, either region;
      ``info["goal"]`` is "old" or "new" (the region entered), "none" otherwise.
    - Truncation: after ``max_episode_steps`` steps, from the registry: 200 for
      ``rlci/MovingGoal-v0`` (20 times the good path; a random walk reaches the goal within
      it about half the time; with -1 per step it also caps how much an early, optimistic,
      wandering episode costs the time budget).

    ## Arguments
    ``gymnasium.make("rlci/MovingGoal-v0", render_mode="rgb_array", **constants)`` with the
    keyword arguments ``room_low``, ``room_high``, ``step_size``, ``noise_prob``,
    ``noise_scale``, ``start``, ``start_noise``, ``goal_center``, ``new_goal_center``,
    ``goal_radius``, ``step_reward``, ``goal_reward``, ``old_goal_reward``,
    ``move_after_episodes``, ``max_move_steps``, ``gamma``. The vector form,
    :class:`MovingGoalVectorEnv`, comes from ``gymnasium.make_vec(...,
    vectorization_mode="vector_entry_point")``; each of its sub-envs counts its own episodes.

    ## Version History
    - v0: first version.
    """

    metadata: dict[str, Any] = _METADATA

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        room_low: tuple[float, float] = (0.0, 0.0),
        room_high: tuple[float, float] = (1.0, 1.0),
        step_size: float = 0.1,
        noise_prob: float = 0.1,
        noise_scale: float = 0.1,
        start: tuple[float, float] = (0.5, 0.1),
        start_noise: float = 0.0,
        goal_center: tuple[float, float] = (0.15, 0.85),
        new_goal_center: tuple[float, float] = (0.85, 0.85),
        goal_radius: float = 0.12,
        step_reward: float = -1.0,
        goal_reward: float = 10.0,
        old_goal_reward: float = 0.0,
        move_after_episodes: int = MOVE_AFTER_EPISODES,
        max_move_steps: float = 50.0,
        gamma: float = 1.0,
    ) -> None:
        params = _moving_goal_iv(
            room_low, room_high, step_size, noise_prob, noise_scale, start, start_noise,
            goal_center, new_goal_center, goal_radius, step_reward, goal_reward,
            old_goal_reward, move_after_episodes, max_move_steps, gamma,
        )  # fmt: skip
        self.params = params
        self._batch = MovingGoalTask(params, 1)
        super().__init__(
            self._batch,
            observation_space=nav.room_space(params.room_low, params.room_high),
            n_actions=len(nav.ACTION_NAMES),
            render_mode=render_mode,
            extra_metadata=_extra_metadata(params),
        )

    @property
    def episode(self) -> int:
        """The number of the current episode (1 after the first or a seeded reset)."""
        return int(self._batch.episode[0])

    @property
    def goal_moved(self) -> bool:
        """Whether the goal has moved in the current episode."""
        return bool(self._batch.goal_moved[0])

    @property
    def layout(self) -> nav.RoomLayout:
        """The room and the goal regions of the current episode, for drawing."""
        return moving_goal_layout(self.params, self.goal_moved)

    def layout_for(self, goal_moved: bool) -> nav.RoomLayout:
        """The room and goal regions before (False) or after (True) the move."""
        return moving_goal_layout(self.params, bool(goal_moved))


class MovingGoalVectorEnv(TaskVectorEnv):
    """``num_envs`` independent copies of :class:`MovingGoalEnv`, stepped in one compiled call.

    Same constants and dynamics as :class:`MovingGoalEnv` (the same functions compute
    both); each sub-env counts its own episodes (so with autoreset, a sub-env whose
    episodes are short sees its goal move earlier in wall-clock steps). Gymnasium 1.x vector
    semantics: next-step autoreset, the time limit ``max_episode_steps`` applied here, info
    ``{"goal": array of str, "goal_moved": bool array}`` with their ``_key`` masks.
    Sub-env ``i`` of ``reset(seed=s)`` behaves exactly like ``MovingGoalEnv`` reset with
    ``seed=s + i``.

    Parameters
    ----------
    num_envs : int
        Number of sub-envs (independent runs).
    max_episode_steps : int or None
        Time limit per episode (the registry passes 200); None for none.
    render_mode : {None, "rgb_array"}
        ``render()`` then returns one RGB array per sub-env.
    **constants
        The keyword arguments of :class:`MovingGoalEnv`.
    """

    metadata: dict[str, Any] = {**TaskVectorEnv.metadata, **_METADATA}  # noqa: RUF012

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = MAX_EPISODE_STEPS,
        render_mode: str | None = None,
        **constants: Any,
    ) -> None:
        template = MovingGoalEnv(**constants)
        self.params = template.params
        self._batch = self._init_as_copies(
            template, MovingGoalTask, self.params, num_envs=num_envs,
            max_episode_steps=max_episode_steps, render_mode=render_mode,
        )  # fmt: skip

    @property
    def episode(self) -> npt.NDArray[np.int64]:
        """Each sub-env's current episode number, (num_envs,)."""
        return self._batch.episode

    def layout_for(self, goal_moved: bool) -> nav.RoomLayout:
        """The room and goal regions before (False) or after (True) the move."""
        return moving_goal_layout(self.params, bool(goal_moved))
