"""PoleBalancing: Sutton and Barto's cart-pole, as in RL-Library (paper, section 6.2)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from rlci import _registration
from rlci._typing import BoolArray, FloatArray
from rlci._validation import check_probability, check_real
from rlci.envs import _kernels, _pole_kernels
from rlci.envs import _navigation as nav
from rlci.envs._core import BatchTask, TaskEnv
from rlci.envs._vector_env import TaskVectorEnv

MAX_EPISODE_STEPS = _registration.MAX_EPISODE_STEPS["rlci/PoleBalancing-v0"]
"""Registered time limit (``max_episode_steps``) of ``rlci/PoleBalancing-v0``: 20 s."""


@dataclass(frozen=True)
class PoleBalancingParams:
    """The validated constants of PoleBalancing (see :class:`PoleBalancingEnv`)."""

    gravity: float
    cart_mass: float
    pole_mass: float
    half_length: float
    force: float
    tau: float
    x_threshold: float
    theta_threshold_degrees: float
    start_noise: float
    x_dot_bound: float
    theta_dot_bound: float
    gamma: float

    @property
    def theta_threshold(self) -> float:
        """The failure angle in radians."""
        return math.radians(self.theta_threshold_degrees)


def _pole_balancing_iv(
    gravity: object,
    cart_mass: object,
    pole_mass: object,
    half_length: object,
    force: object,
    tau: object,
    x_threshold: object,
    theta_threshold_degrees: object,
    start_noise: object,
    x_dot_bound: object,
    theta_dot_bound: object,
    gamma: object,
) -> PoleBalancingParams:
    """Validate the constructor arguments of PoleBalancing."""
    positives = {
        name: nav.positive(value, name)
        for name, value in (
            ("gravity", gravity),
            ("cart_mass", cart_mass),
            ("pole_mass", pole_mass),
            ("half_length", half_length),
            ("force", force),
            ("tau", tau),
            ("x_threshold", x_threshold),
            ("x_dot_bound", x_dot_bound),
            ("theta_dot_bound", theta_dot_bound),
        )
    }
    degrees = check_real(
        theta_threshold_degrees, "theta_threshold_degrees",
        low=0.0, high=90.0, low_open=True, high_open=True,
    )  # fmt: skip
    noise = check_real(start_noise, "start_noise")
    limit = min(positives["x_threshold"], math.radians(degrees))
    if not 0.0 <= noise < limit:
        raise ValueError(
            f"start_noise must be in [0, {limit:.4g}) (inside the failure limits); "
            f"got {start_noise!r}"
        )
    return PoleBalancingParams(
        **positives,
        theta_threshold_degrees=degrees,
        start_noise=noise,
        gamma=check_probability(gamma, "gamma"),
    )


def cart_pole_step(state: FloatArray, push: FloatArray, params: PoleBalancingParams) -> FloatArray:
    """One Euler step of the cart-pole, ``state`` (B, 4) = (x, x_dot, theta, theta_dot).

    ``push`` (B,) is the force on the cart in N. The equations of motion (frictionless
    cart and pole; Barto, Sutton and Anderson 1983, as corrected by Florian 2007 and coded
    in Sutton's pole-balancing and RL-Library's CartPole) are the env's own kernel,
    :func:`rlci.envs._pole_kernels.cart_pole_euler`: with M the cart mass, m the pole mass, l the
    half-length and g gravity::

        temp        = (F + m l theta_dot**2 sin(theta)) / (M + m)
        theta_acc   = (g sin(theta) - cos(theta) temp) / (l (4/3 - m cos(theta)**2 / (M + m)))
        x_acc       = temp - m l theta_acc cos(theta) / (M + m)

    then explicit Euler with step tau: positions move with the *old* velocities,
    ``x += tau x_dot``, ``x_dot += tau x_acc`` (and the same for theta).
    """
    result: FloatArray = _pole_kernels.cart_pole_euler_rows(
        _kernels.pole_balancing_params(params),
        np.ascontiguousarray(state, dtype=np.float64),
        np.ascontiguousarray(push, dtype=np.float64),
    )
    return result


class PoleBalancingTask(BatchTask):
    """B copies of the cart-pole: states (B, 4) = (x, x_dot, theta, theta_dot).

    Push left (action 0) or right (action 1); +1 for every step, the failing one too. A
    copy has failed when the cart left the track (|x| > x_threshold) or the pole fell
    (|theta| > theta_threshold), a function of its state.
    """

    task_code: ClassVar[int] = _kernels.POLE_BALANCING
    outcome_names: ClassVar[tuple[str, ...]] = ("failed",)

    def __init__(self, params: PoleBalancingParams, batch_size: int) -> None:
        super().__init__(_kernels.pole_balancing_params(params), batch_size)
        self.params = params

    @property
    def failed(self) -> BoolArray:
        """Whether each copy has failed (False at reset: the start is inside the limits)."""
        failed: BoolArray = self.outcomes() == 0
        return failed

    def info(self) -> dict[str, npt.NDArray[Any]]:
        """``failed``: whether the episode ended by failure (bool per copy)."""
        return {"failed": self.failed}


def _observation_space(params: PoleBalancingParams) -> spaces.Box:
    """x and theta within twice the failure limits (failing states included), free velocities."""
    high = np.array([2 * params.x_threshold, np.inf, 2 * params.theta_threshold, np.inf])
    return spaces.Box(-high, high, dtype=np.float64)


def _extra_metadata(params: PoleBalancingParams) -> dict[str, Any]:
    """The task metadata every PoleBalancing env carries: what ``SarsaLambda.for_env`` reads
    (``tiling_bounds`` for the tile coder, ``gamma``) and the report labels with."""
    high = [params.x_threshold, params.x_dot_bound, params.theta_threshold, params.theta_dot_bound]
    return {
        "tiling_bounds": ([-h for h in high], high),
        "gamma": params.gamma,
        "action_names": ["push left", "push right"],
    }


_METADATA: dict[str, Any] = {"render_modes": []}


class PoleBalancingEnv(TaskEnv):
    r"""Sutton and Barto's pole balancing, as in RL-Library (paper, section 6.2).

    ## Description
    A pole is hinged to a cart on a frictionless track; the agent pushes the cart left or
    right to keep the pole upright and the cart on the track. The paper uses it to compare
    fixed values of Sarsa's lambda with lambda tuned by confidence, because Sarsa is
    sensitive to lambda here. The balancing time is the number of steps of an episode.

    ## Action Space
    ``Discrete(2)``: 0 pushes the cart left with ``force`` = 10 N, 1 pushes it right.

    ## Observation Space
    ``Box(-high, high, (4,), float64)`` with high = (4.8, inf, 24 deg, inf):

    | Num | Observation           | Failure at      | Tiling bounds   | Unit  |
    |-----|-----------------------|-----------------|-----------------|-------|
    | 0   | cart position x       | abs(x) > 2.4    | [-2.4, 2.4]     | m     |
    | 1   | cart velocity x_dot   | -               | [-3.0, 3.0]     | m/s   |
    | 2   | pole angle theta      | abs > 12 deg    | [-0.2094, 0.2094] | rad |
    | 3   | pole angular velocity | -               | [-3.5, 3.5]     | rad/s |

    theta is 0 upright and positive clockwise (the pole leaning right, towards +x).
    ``metadata["tiling_bounds"]`` holds the failure limits for x and theta and, for the
    velocities, ``x_dot_bound`` = 3.0 m/s and ``theta_dot_bound`` = 3.5 rad/s (our choice:
    in 20,000 episodes of random pushes from rest, the largest speeds before failure were
    3.4 m/s and 3.1 rad/s, 99.9% of steps under 1.9 m/s and 2.5 rad/s; a tile coder clips
    the rare larger values).

    ## Rewards
    +1 on every step of the episode, the failing step included, as the paper says; so the
    return of an episode is its balancing time. ``metadata["gamma"]`` is 1.0.

    ## Starting State
    At rest at the origin, (0, 0, 0, 0), as in Sutton and Barto and RL-Library. With
    ``start_noise`` > 0 each component starts uniform on [-start_noise, start_noise]
    (Gymnasium's CartPole uses 0.05).

    ## Episode End
    - Termination: ``abs(x) > x_threshold`` (2.4 m) or ``abs(theta) >
      theta_threshold_degrees`` (12 deg), checked after the step; ``info["failed"]`` is
      then True (it is False on every other step and at reset).
    - Truncation: after ``max_episode_steps`` steps (the cap on balancing time), from the
      registry: 1,000 steps (20 s of simulated time) for ``rlci/PoleBalancing-v0``. Our
      choice: the paper does not give its cap. 1,000 steps separate a learner that balances
      from one that does not, while 30 runs x 13 lambda settings x the episodes of the study
      stay within the time budget even when most episodes reach the cap. Pass
      ``max_episode_steps=...`` to ``gymnasium.make`` / ``make_vec`` for another cap.

    ## Arguments
    ``gymnasium.make("rlci/PoleBalancing-v0", **constants)``, every constant a keyword:
    ``gravity`` (9.8 m/s^2), ``cart_mass`` (1.0 kg), ``pole_mass`` (0.1 kg),
    ``half_length`` (0.5 m, half the pole's length), ``force`` (10.0 N), ``tau`` (0.02 s,
    the Euler step), ``x_threshold`` (2.4 m), ``theta_threshold_degrees`` (12 deg),
    ``start_noise`` (0), ``x_dot_bound`` (3.0 m/s), ``theta_dot_bound`` (3.5 rad/s),
    ``gamma`` (1.0). The vector form, :class:`PoleBalancingVectorEnv`, comes from
    ``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``. No rendering.

    ## Differences from Gymnasium's CartPole-v1
    The same physics and constants (Euler integration, the same equations); but here the
    cart starts at rest at the origin (Gymnasium: uniform on [-0.05, 0.05]^4), observations
    are float64 (Gymnasium: float32), the time limit is 1,000 steps (Gymnasium: 500),
    ``info["failed"]`` tells failure from the time limit, ``metadata`` carries the tiling
    bounds and the discount, every constant is an argument, and there is no rendering
    (Gymnasium's needs pygame).

    ## Version History
    - v0: first version.
    """

    metadata: dict[str, Any] = _METADATA

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        gravity: float = 9.8,
        cart_mass: float = 1.0,
        pole_mass: float = 0.1,
        half_length: float = 0.5,
        force: float = 10.0,
        tau: float = 0.02,
        x_threshold: float = 2.4,
        theta_threshold_degrees: float = 12.0,
        start_noise: float = 0.0,
        x_dot_bound: float = 3.0,
        theta_dot_bound: float = 3.5,
        gamma: float = 1.0,
    ) -> None:
        params = _pole_balancing_iv(
            gravity, cart_mass, pole_mass, half_length, force, tau, x_threshold,
            theta_threshold_degrees, start_noise, x_dot_bound, theta_dot_bound, gamma,
        )  # fmt: skip
        self.params = params
        super().__init__(
            PoleBalancingTask(params, 1),
            observation_space=_observation_space(params),
            n_actions=2,
            render_mode=render_mode,
            extra_metadata=_extra_metadata(params),
        )


class PoleBalancingVectorEnv(TaskVectorEnv):
    """``num_envs`` independent copies of :class:`PoleBalancingEnv`, in one compiled call.

    Same constants and dynamics as :class:`PoleBalancingEnv` (the same functions compute
    both); Gymnasium 1.x vector semantics (next-step autoreset, the time limit
    ``max_episode_steps`` applied here, info ``{"failed": bool array, "_failed": mask}``).
    Sub-env ``i`` of ``reset(seed=s)`` behaves exactly like ``PoleBalancingEnv`` reset with
    ``seed=s + i`` (only the optional random start uses the generator).

    Parameters
    ----------
    num_envs : int
        Number of sub-envs (independent runs).
    max_episode_steps : int or None
        Time limit per episode (the registry passes 1,000); None for none.
    render_mode : None
        No rendering.
    **constants
        The keyword arguments of :class:`PoleBalancingEnv`.
    """

    metadata: dict[str, Any] = {**TaskVectorEnv.metadata, **_METADATA}  # noqa: RUF012

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = MAX_EPISODE_STEPS,
        render_mode: str | None = None,
        **constants: Any,
    ) -> None:
        template = PoleBalancingEnv(**constants)
        self.params = template.params
        self._init_as_copies(
            template, PoleBalancingTask, self.params, num_envs=num_envs,
            max_episode_steps=max_episode_steps, render_mode=render_mode,
        )  # fmt: skip
