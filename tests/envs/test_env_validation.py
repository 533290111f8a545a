"""Every validation branch of the env constructors, actions, seeds and call order."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import error

import rlci  # noqa: F401 - registers the environments
from rlci.envs import (
    FlashingGoalEnv,
    FlashingGoalVectorEnv,
    MovingGoalEnv,
    PoleBalancingEnv,
    PoleBalancingVectorEnv,
)

VALUE_ERRORS: list[tuple[type, dict[str, Any], str]] = [
    (FlashingGoalEnv, {"step_size": 0.0}, r"step_size must be in \(0\.0, inf\); got 0\.0"),
    (FlashingGoalEnv, {"step_size": 2.0}, r"step_size must be smaller than the room; got 2\.0"),
    (
        FlashingGoalEnv,
        {"step_size": float("nan")},
        r"step_size must be a finite real number; got nan",
    ),
    (FlashingGoalEnv, {"noise_prob": 1.5}, r"noise_prob must be in \[0\.0, 1\.0\]; got 1\.5"),
    (FlashingGoalEnv, {"noise_scale": -0.1}, r"noise_scale must be in \[0\.0, inf\); got -0\.1"),
    (
        FlashingGoalEnv,
        {"room_high": (0.0, 1.0)},
        r"room_high must exceed room_low .* \(0\.0, 1\.0\)",
    ),
    (
        FlashingGoalEnv,
        {"room_low": (0.0, 0.0, 0.0)},
        r"room_low must be a pair .*\(0\.0, 0\.0, 0\.0\)",
    ),
    (FlashingGoalEnv, {"start": (1.5, 0.5)}, r"start must lie in the room .*\(1\.5, 0\.5\)"),
    (
        FlashingGoalEnv,
        {"start": (0.65, 0.2)},
        r"start .* must lie outside the small goal; got start=\(0\.65, 0\.2\)",
    ),
    (FlashingGoalEnv, {"start_noise": -1.0}, r"start_noise must be in \[0\.0, inf\); got -1\.0"),
    (FlashingGoalEnv, {"start_noise": 0.5}, r"start \(\+- start_noise=0\.5\) must lie outside"),
    (
        FlashingGoalEnv,
        {"small_goal_radius": 0.0},
        r"small_goal_radius must be in \(0\.0, inf\); got 0\.0",
    ),
    (
        FlashingGoalEnv,
        {"flashing_goal_center": (2.0, 0.5)},
        r"flashing_goal_center must lie in the room .*\(2\.0, 0\.5\)",
    ),
    (
        FlashingGoalEnv,
        {"flashing_goal_center": (0.7, 0.2)},
        r"the small goal and the flashing goal must not overlap; "
        r"got centres \(0\.65, 0\.15\) and \(0\.7, 0\.2\)",
    ),
    (FlashingGoalEnv, {"flashing_rewards": ()}, r"flashing_rewards must not be empty; got \(\)"),
    (
        FlashingGoalEnv,
        {"flashing_rewards": (1.0, float("inf"))},
        r"flashing_rewards must be a finite real number; got inf",
    ),
    (FlashingGoalEnv, {"gamma": 1.01}, r"gamma must be in \[0\.0, 1\.0\]; got 1\.01"),
    (
        FlashingGoalEnv,
        {"render_mode": "human"},
        r"render_mode must be None or one of \['rgb_array'\]; got 'human'",
    ),
    (
        MovingGoalEnv,
        {"new_goal_center": (0.15, 0.85)},
        r"the old goal and the new goal must not overlap",
    ),
    (
        MovingGoalEnv,
        {"max_move_steps": 5},
        r"new_goal_center must be within max_move_steps=5 steps of goal_center; "
        r"got \(0\.85, 0\.85\), 7\.0 steps",
    ),
    (
        MovingGoalEnv,
        {"step_size": 0.01},
        r"new_goal_center must be within max_move_steps=50\.0 steps .* 70\.0 steps",
    ),
    (
        MovingGoalEnv,
        {"move_after_episodes": -1},
        r"move_after_episodes must be an integer in \[0, inf\); got -1",
    ),
    (MovingGoalEnv, {"goal_radius": -0.1}, r"goal_radius must be in \(0\.0, inf\); got -0\.1"),
    (
        MovingGoalEnv,
        {"goal_reward": float("nan")},
        r"goal_reward must be a finite real number; got nan",
    ),
    (MovingGoalEnv, {"start_noise": -0.1}, r"start_noise must be in \[0\.0, inf\); got -0\.1"),
    (MovingGoalEnv, {"noise_scale": -0.1}, r"noise_scale must be in \[0\.0, inf\); got -0\.1"),
    (
        MovingGoalEnv,
        {"goal_center": (0.5, float("inf"))},
        r"goal_center must be finite; got \(0\.5, inf\)",
    ),
    (PoleBalancingEnv, {"gravity": 0.0}, r"gravity must be in \(0\.0, inf\); got 0\.0"),
    (PoleBalancingEnv, {"cart_mass": -1.0}, r"cart_mass must be in \(0\.0, inf\); got -1\.0"),
    (PoleBalancingEnv, {"pole_mass": 0}, r"pole_mass must be in \(0\.0, inf\); got 0"),
    (PoleBalancingEnv, {"half_length": 0.0}, r"half_length must be in \(0\.0, inf\); got 0\.0"),
    (PoleBalancingEnv, {"force": -10.0}, r"force must be in \(0\.0, inf\); got -10\.0"),
    (PoleBalancingEnv, {"tau": 0.0}, r"tau must be in \(0\.0, inf\); got 0\.0"),
    (PoleBalancingEnv, {"x_threshold": 0.0}, r"x_threshold must be in \(0\.0, inf\); got 0\.0"),
    (
        PoleBalancingEnv,
        {"theta_threshold_degrees": 90.0},
        r"theta_threshold_degrees must be in \(0\.0, 90\.0\); got 90\.0",
    ),
    (PoleBalancingEnv, {"start_noise": 0.3}, r"start_noise must be in \[0, 0\.2094\) .*; got 0\.3"),
    (PoleBalancingEnv, {"x_dot_bound": 0.0}, r"x_dot_bound must be in \(0\.0, inf\); got 0\.0"),
    (
        PoleBalancingEnv,
        {"theta_dot_bound": -1.0},
        r"theta_dot_bound must be in \(0\.0, inf\); got -1\.0",
    ),
    (
        PoleBalancingEnv,
        {"render_mode": "rgb_array"},
        r"render_mode must be None or one of \[\]; got 'rgb_array'",
    ),
    (FlashingGoalVectorEnv, {"num_envs": 0}, r"num_envs must be an integer in \[1, inf\); got 0"),
    (
        FlashingGoalVectorEnv,
        {"max_episode_steps": 0},
        r"max_episode_steps must be an integer in \[1, inf\); got 0",
    ),
    (PoleBalancingVectorEnv, {"tau": -0.02}, r"tau must be in \(0\.0, inf\); got -0\.02"),
]

TYPE_ERRORS: list[tuple[type, dict[str, Any], str]] = [
    (FlashingGoalEnv, {"step_size": "0.1"}, r"step_size must be a real number; got str '0\.1'"),
    (FlashingGoalEnv, {"noise_prob": True}, r"noise_prob must be a real number; got bool True"),
    (FlashingGoalEnv, {"start": "ab"}, r"start must be a pair of floats \(x, y\); got 'ab'"),
    (
        FlashingGoalEnv,
        {"flashing_rewards": 5.0},
        r"flashing_rewards must be a sequence of floats; got 5\.0",
    ),
    (
        MovingGoalEnv,
        {"move_after_episodes": 1.5},
        r"move_after_episodes must be an integer; got float 1\.5",
    ),
    (PoleBalancingEnv, {"gamma": None}, r"gamma must be a real number; got NoneType None"),
    (FlashingGoalVectorEnv, {"num_envs": 2.0}, r"num_envs must be an integer; got float 2\.0"),
    (
        FlashingGoalVectorEnv,
        {"max_episode_steps": "100"},
        r"max_episode_steps must be an integer or None; got str '100'",
    ),
]


def _ids(cases: list[tuple[type, dict[str, Any], str]]) -> list[str]:
    return [f"{cls.__name__}-{next(iter(kw))}-{i}" for i, (cls, kw, _) in enumerate(cases)]


@pytest.mark.parametrize(("cls", "kwargs", "message"), VALUE_ERRORS, ids=_ids(VALUE_ERRORS))
def test_constructor_value_errors(cls: type, kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        cls(**kwargs)


@pytest.mark.parametrize(("cls", "kwargs", "message"), TYPE_ERRORS, ids=_ids(TYPE_ERRORS))
def test_constructor_type_errors(cls: type, kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(TypeError, match=message):
        cls(**kwargs)


def test_gymnasium_make_passes_constants_through_validation() -> None:
    with pytest.raises(ValueError, match=r"noise_prob must be in \[0\.0, 1\.0\]; got -0\.5"):
        gym.make("rlci/FlashingGoal-v0", noise_prob=-0.5)
    with pytest.raises(ValueError, match=r"gravity must be in \(0\.0, inf\); got -9\.8"):
        gym.make_vec("rlci/PoleBalancing-v0", num_envs=2, vectorization_mode="vector_entry_point",
                     gravity=-9.8)  # fmt: skip


def test_single_action_validation() -> None:
    env = FlashingGoalEnv()
    with pytest.raises(error.ResetNeeded):
        env.step(0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must be in \[0, 4\); got 4"):
        env.step(4)
    with pytest.raises(TypeError, match=r"action must be an integer in \[0, 4\); got 1\.0"):
        env.step(1.0)  # type: ignore[arg-type]
    for ok in (np.int64(1), np.array(2), 3):
        env.step(ok)


def test_vector_action_validation() -> None:
    envs = PoleBalancingVectorEnv(num_envs=3)
    with pytest.raises(error.ResetNeeded):
        envs.step(np.zeros(3, dtype=np.int64))
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions must have shape \(3,\); got shape \(2,\)"):
        envs.step(np.zeros(2, dtype=np.int64))
    with pytest.raises(ValueError, match=r"actions must be in \[0, 2\); got array\(\[0, 2, 1\]\)"):
        envs.step(np.array([0, 2, 1]))
    with pytest.raises(TypeError, match="actions must be an integer array; got dtype float64"):
        envs.step(np.zeros(3))
    envs.step([0, 1, 1])  # a list of ints is fine


def test_vector_seed_and_reset_mask_validation() -> None:
    envs = FlashingGoalVectorEnv(num_envs=2)
    with pytest.raises(ValueError, match=r"seed must have length num_envs=2; got length 3"):
        envs.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match=r"seed must be a non-negative integer; got -1"):
        envs.reset(seed=-1)
    with pytest.raises(
        ValueError, match=r"seed must hold non-negative ints or None; got \[1, 'a'\]"
    ):
        envs.reset(seed=[1, "a"])  # type: ignore[list-item]
    with pytest.raises(TypeError, match=r"seed must be None, an int or a list of ints; got 'ab'"):
        envs.reset(seed="ab")  # type: ignore[arg-type]
    with pytest.raises(error.ResetNeeded, match="first reset"):
        envs.reset(options={"reset_mask": np.array([True, False])})
    envs.reset(seed=[None, 4])
    with pytest.raises(TypeError, match=r"options\['reset_mask'\] must be a numpy bool array"):
        envs.reset(options={"reset_mask": [True, False]})
    with pytest.raises(ValueError, match=r"options\['reset_mask'\] must have shape \(2,\)"):
        envs.reset(options={"reset_mask": np.ones(3, dtype=bool)})
    with pytest.raises(ValueError, match="must select at least one sub-env"):
        envs.reset(options={"reset_mask": np.zeros(2, dtype=bool)})
    assert len(envs.sub_env_rngs) == 2


def test_vector_env_without_time_limit_never_truncates() -> None:
    envs = FlashingGoalVectorEnv(num_envs=2, max_episode_steps=None)
    assert envs.max_episode_steps is None
    with pytest.raises(error.ResetNeeded, match="after the first reset"):
        envs.sub_env_rngs  # noqa: B018 - the property raises
    envs.reset(seed=0)
    for _ in range(300):  # into the south wall, past the registered limit of 200
        _, _, terminated, truncated, _ = envs.step(np.array([1, 1]))
        assert not truncated.any() and not terminated.any()
    assert envs.layout == FlashingGoalEnv().layout
    with pytest.warns(UserWarning, match="render_mode"):
        assert envs.render() is None
