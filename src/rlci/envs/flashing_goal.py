"""FlashingGoal: the two-goal navigation task of the paper's exploration study (section 6.1)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from rlci import _registration
from rlci._typing import FloatArray, IntArray
from rlci._validation import check_probability, check_real
from rlci.envs import _kernels
from rlci.envs import _navigation as nav
from rlci.envs._core import TaskEnv, UInt8Array
from rlci.envs._vector_env import TaskVectorEnv
from rlci.envs.rendering import trajectory_rgb

GOAL_NAMES: tuple[str, ...] = ("none", "small", "flashing")
"""Values of ``info["goal"]``, indexed by the goal code used internally."""

_GOAL_NAMES = np.array(GOAL_NAMES, dtype=object)

MAX_EPISODE_STEPS = _registration.MAX_EPISODE_STEPS["rlci/FlashingGoal-v0"]
"""Registered time limit (``max_episode_steps``) of ``rlci/FlashingGoal-v0``."""


@dataclass(frozen=True)
class FlashingGoalParams:
    """The validated constants of FlashingGoal (see :class:`FlashingGoalEnv`)."""

    room_low: tuple[float, float]
    room_high: tuple[float, float]
    step_size: float
    noise_prob: float
    noise_scale: float
    start: tuple[float, float]
    start_noise: float
    small_goal_center: tuple[float, float]
    small_goal_radius: float
    small_goal_reward: float
    flashing_goal_center: tuple[float, float]
    flashing_goal_radius: float
    flashing_rewards: tuple[float, ...]
    step_reward: float
    gamma: float


def _flashing_goal_iv(
    room_low: object,
    room_high: object,
    step_size: object,
    noise_prob: object,
    noise_scale: object,
    start: object,
    start_noise: object,
    small_goal_center: object,
    small_goal_radius: object,
    small_goal_reward: object,
    flashing_goal_center: object,
    flashing_goal_radius: object,
    flashing_rewards: object,
    step_reward: object,
    gamma: object,
) -> FlashingGoalParams:
    """Validate the constructor arguments of FlashingGoal."""
    low, high, step = nav.room_iv(room_low, room_high, step_size)
    start_point = nav.point_iv(start, "start")
    nav.inside_iv(start_point, "start", low, high)
    jitter = nav.non_negative(start_noise, "start_noise")
    regions = []
    for label, center, radius in (
        ("small goal", small_goal_center, small_goal_radius),
        ("flashing goal", flashing_goal_center, flashing_goal_radius),
    ):
        name = label.replace(" ", "_")
        point = nav.point_iv(center, f"{name}_center")
        nav.inside_iv(point, f"{name}_center", low, high)
        regions.append((label, point, nav.positive(radius, f"{name}_radius")))
    nav.disjoint_iv(regions)
    nav.start_outside_iv(start_point, jitter, regions)
    if isinstance(flashing_rewards, (str, bytes)) or not isinstance(flashing_rewards, Sequence):
        raise TypeError(f"flashing_rewards must be a sequence of floats; got {flashing_rewards!r}")
    if len(flashing_rewards) == 0:
        raise ValueError(f"flashing_rewards must not be empty; got {flashing_rewards!r}")
    rewards = tuple(check_real(r, "flashing_rewards") for r in flashing_rewards)
    discount = check_probability(gamma, "gamma")
    noise = nav.non_negative(noise_scale, "noise_scale")
    return FlashingGoalParams(
        room_low=low,
        room_high=high,
        step_size=step,
        noise_prob=check_probability(noise_prob, "noise_prob"),
        noise_scale=noise,
        start=start_point,
        start_noise=jitter,
        small_goal_center=regions[0][1],
        small_goal_radius=regions[0][2],
        small_goal_reward=check_real(small_goal_reward, "small_goal_reward"),
        flashing_goal_center=regions[1][1],
        flashing_goal_radius=regions[1][2],
        flashing_rewards=rewards,
        step_reward=check_real(step_reward, "step_reward"),
        gamma=discount,
    )


def flashing_goal_step(
    position: FloatArray, actions: IntArray, u: FloatArray, params: FlashingGoalParams
) -> tuple[FloatArray, FloatArray, IntArray]:
    """One step of B agents: new positions, rewards and goal codes (index into GOAL_NAMES).

    ``u`` (B, 4): ``u[:, :3]`` drive the move (:func:`rlci.envs._navigation_kernels.move`),
    ``u[:, 3]`` picks the flashing reward, ``flashing_rewards[floor(u * K)]``, uniform over
    the K values. The small goal wins if a position were in both (they are disjoint). This
    runs the env's own kernel (:func:`rlci.envs._kernels.step_row`) on a batch of copies.
    """
    task = FlashingGoalTask(params, len(position))
    task.position[:] = position
    reward = np.empty(task.batch_size, dtype=np.float64)
    terminated = np.empty(task.batch_size, dtype=np.bool_)
    _kernels.step_rows(
        task.task_code, task.param_vector, task.state, np.asarray(actions, dtype=np.int64),
        np.ascontiguousarray(u, dtype=np.float64), reward, terminated,
    )  # fmt: skip
    return task.position.copy(), reward, task.goal


def flashing_goal_layout(params: FlashingGoalParams) -> nav.RoomLayout:
    """The room, start and goals of a FlashingGoal task, for drawing."""
    return nav.RoomLayout(
        low=params.room_low,
        high=params.room_high,
        start=params.start,
        regions=(
            nav.Region(
                "small goal", params.small_goal_center, params.small_goal_radius, (60, 170, 80)
            ),
            nav.Region(
                "flashing goal",
                params.flashing_goal_center,
                params.flashing_goal_radius,
                (240, 170, 30),
            ),
        ),
    )


class FlashingGoalTask(nav.RoomTask):
    """B copies of FlashingGoal: positions (B, 2) and the goal that ended each episode.

    ``state`` columns (:mod:`rlci.envs._kernels`): x, y and the goal code (index into
    :data:`GOAL_NAMES`); an episode ends in either goal.
    """

    task_code: ClassVar[int] = _kernels.FLASHING_GOAL
    outcome_names: ClassVar[tuple[str, ...]] = GOAL_NAMES[1:]

    params: FlashingGoalParams

    def __init__(self, params: FlashingGoalParams, batch_size: int) -> None:
        super().__init__(_kernels.flashing_goal_params(params), params, batch_size)

    def info(self) -> dict[str, npt.NDArray[Any]]:
        """``goal``: "small", "flashing" or "none" per copy."""
        return {"goal": _GOAL_NAMES[self.goal]}

    def render_row(self, row: int, trajectory: FloatArray | None) -> UInt8Array:
        """The room with copy ``row``'s agent (and path)."""
        paths = [] if trajectory is None else [trajectory]
        return trajectory_rgb(flashing_goal_layout(self.params), paths, agent=self.position[row])


_METADATA: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 10}


def _extra_metadata(params: FlashingGoalParams) -> dict[str, Any]:
    """The task metadata every FlashingGoal env carries: what ``SarsaLambda.for_env`` reads
    (``tiling_bounds`` for the tile coder, ``gamma``) and the report labels with."""
    return {
        "tiling_bounds": (list(params.room_low), list(params.room_high)),
        "gamma": params.gamma,
        "action_names": list(nav.ACTION_NAMES),
    }


class FlashingGoalEnv(TaskEnv):
    r"""Two-goal continuous navigation with a noisy "flashing" goal (paper, section 6.1).

    ## Description
    The agent moves in a square room, from a start near the lower-left corner, to one of
    two terminal goal regions: a *small goal* that pays 1.0 on every visit, near the start,
    and a *flashing goal* that pays a reward drawn uniformly from {100, -100, 5, -5, 50}
    (mean 10), farther away in the opposite corner. In expectation the flashing goal is far
    better (10 against 1, even discounted by gamma = 0.99 over the extra steps), but its
    rewards are noisy and it is farther, so a learner that stops exploring early settles for
    the small goal. That is the paper's test of confidence-based exploration.

    Geometry (defaults; the paper gives none, so these are our choice):

    - the room is [0, 1] x [0, 1]; one step moves 0.1 (so 10 steps cross the room);
    - start (0.15, 0.15);
    - small goal: disc of radius 0.12 around (0.65, 0.15), 4 steps east of the start;
    - flashing goal: disc of radius 0.12 around (0.85, 0.85), 13 steps away (6 E, 7 N).

    Why: the paper's intent is that the small goal is nearer the start than the flashing
    goal, which is "farther and noisy". The two discs have the same size, so distance and
    reward are the only differences, and they lie in different directions from the start,
    so the short path to the flashing goal need not cross the small goal. The room is small
    (a good path of 4 or 13 steps, a random walk reaches a goal in about a hundred steps)
    because the exploration study runs 30 runs x 200 episodes x every policy setting within
    the project's time budget. No grid point of the noiseless moves lies on a goal border,
    so floating-point rounding never decides an episode.

    ## Action Space
    ``Discrete(4)``: 0 = N (+y), 1 = S (-y), 2 = E (+x), 3 = W (-x). Each moves the agent
    ``step_size`` in that direction; with probability ``noise_prob`` (10%, as the paper says)
    the move is perturbed by uniform noise, independent in x and y, on
    [-``noise_scale``, ``noise_scale``] (default 0.1, one step: a visible perturbation that
    rarely derails a path). The walls stop the agent (positions are clipped to the room).

    ## Observation Space
    ``Box(room_low, room_high, (2,), float64)``:

    | Num | Observation | Min | Max | Unit       |
    |-----|-------------|-----|-----|------------|
    | 0   | x position  | 0   | 1   | room units |
    | 1   | y position  | 0   | 1   | room units |

    ``metadata["tiling_bounds"]`` is the room.

    ## Rewards
    ``small_goal_reward`` (1.0) on entering the small goal; one of ``flashing_rewards``
    (uniformly, each step a fresh draw) on entering the flashing goal; ``step_reward`` (0.0)
    on every other step. The task's discount is ``gamma`` = 0.99, in
    ``metadata["gamma"]``: the agent uses it (the env does not discount). The paper mentions
    a variant with -1 per step and gamma 1.0: ``step_reward=-1.0, gamma=1.0``.

    ## Starting State
    ``start`` (0.15, 0.15), plus uniform jitter on [-``start_noise``, ``start_noise``] in x and
    y (default 0: a fixed start, as in a classic navigation task).

    ## Episode End
    - Termination: the agent enters a goal region; ``info["goal"]`` is then "small" or
      "flashing" (it is "none" on every other step and at reset).
    - Truncation: after ``max_episode_steps`` steps, from the registry: 200 for
      ``rlci/FlashingGoal-v0`` (15 times the long good path, about twice the time a random
      walk needs to reach a goal; it bounds the cost of an episode of an agent that wanders).

    ## Arguments
    ``gymnasium.make("rlci/FlashingGoal-v0", render_mode="rgb_array", **constants)``, where
    every constant above is a keyword argument: ``room_low``, ``room_high``, ``step_size``,
    ``noise_prob``, ``noise_scale``, ``start``, ``start_noise``, ``small_goal_center``,
    ``small_goal_radius``, ``small_goal_reward``, ``flashing_goal_center``,
    ``flashing_goal_radius``, ``flashing_rewards``, ``step_reward``, ``gamma``. The vector
    form, :class:`FlashingGoalVectorEnv`, comes from ``gymnasium.make_vec(...,
    vectorization_mode="vector_entry_point")``. ``render()`` returns an RGB array of the room,
    the goals, this episode's path and the agent.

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
        start: tuple[float, float] = (0.15, 0.15),
        start_noise: float = 0.0,
        small_goal_center: tuple[float, float] = (0.65, 0.15),
        small_goal_radius: float = 0.12,
        small_goal_reward: float = 1.0,
        flashing_goal_center: tuple[float, float] = (0.85, 0.85),
        flashing_goal_radius: float = 0.12,
        flashing_rewards: Sequence[float] = (100.0, -100.0, 5.0, -5.0, 50.0),
        step_reward: float = 0.0,
        gamma: float = 0.99,
    ) -> None:
        params = _flashing_goal_iv(
            room_low, room_high, step_size, noise_prob, noise_scale, start, start_noise,
            small_goal_center, small_goal_radius, small_goal_reward, flashing_goal_center,
            flashing_goal_radius, flashing_rewards, step_reward, gamma,
        )  # fmt: skip
        self.params = params
        super().__init__(
            FlashingGoalTask(params, 1),
            observation_space=nav.room_space(params.room_low, params.room_high),
            n_actions=len(nav.ACTION_NAMES),
            render_mode=render_mode,
            extra_metadata=_extra_metadata(params),
        )

    @property
    def layout(self) -> nav.RoomLayout:
        """The room, start and goals, for :func:`rlci.envs.plot_trajectory` and friends."""
        return flashing_goal_layout(self.params)


class FlashingGoalVectorEnv(TaskVectorEnv):
    """``num_envs`` independent copies of :class:`FlashingGoalEnv`, stepped in one compiled call.

    Same constants and dynamics as :class:`FlashingGoalEnv` (the same functions compute
    both); Gymnasium 1.x vector semantics (next-step autoreset, the time limit
    ``max_episode_steps`` applied here, info ``{"goal": array of str, "_goal": mask}``).
    Sub-env ``i`` of ``reset(seed=s)`` behaves exactly like ``FlashingGoalEnv`` reset with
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
        The keyword arguments of :class:`FlashingGoalEnv`.
    """

    metadata: dict[str, Any] = {**TaskVectorEnv.metadata, **_METADATA}  # noqa: RUF012

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = MAX_EPISODE_STEPS,
        render_mode: str | None = None,
        **constants: Any,
    ) -> None:
        template = FlashingGoalEnv(**constants)
        self.params = template.params
        self._init_as_copies(
            template, FlashingGoalTask, self.params, num_envs=num_envs,
            max_episode_steps=max_episode_steps, render_mode=render_mode,
        )  # fmt: skip

    @property
    def layout(self) -> nav.RoomLayout:
        """The room, start and goals (shared by every sub-env)."""
        return flashing_goal_layout(self.params)
