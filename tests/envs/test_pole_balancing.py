"""PoleBalancing's physics by hand, its failure limits, rewards and time limit."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.classic_control.cartpole import CartPoleEnv

import rlci  # noqa: F401 - registers the environments
from rlci.envs import PoleBalancingEnv
from rlci.envs.pole_balancing import cart_pole_step

THETA_LIMIT = math.radians(12.0)


def hand_euler_step(
    x: float, x_dot: float, theta: float, theta_dot: float, f: float
) -> list[float]:
    """Sutton & Barto's cart-pole, one Euler step, transcribed with scalars (g, M, m, l, tau)."""
    g, big_m, m, half, tau = 9.8, 1.0, 0.1, 0.5, 0.02
    temp = (f + m * half * theta_dot**2 * math.sin(theta)) / (big_m + m)
    theta_acc = (g * math.sin(theta) - math.cos(theta) * temp) / (
        half * (4.0 / 3.0 - m * math.cos(theta) ** 2 / (big_m + m))
    )
    x_acc = temp - m * half * theta_acc * math.cos(theta) / (big_m + m)
    return [
        x + tau * x_dot,
        x_dot + tau * x_acc,
        theta + tau * theta_dot,
        theta_dot + tau * theta_acc,
    ]


def test_first_push_from_rest_by_hand() -> None:
    # From rest, F = +10 N: temp = 10 / 1.1; theta_acc = -temp / (0.5 (4/3 - 0.1/1.1));
    # x_acc = temp - 0.05 theta_acc / 1.1; Euler moves the velocities only.
    temp = 10.0 / 1.1
    theta_acc = -temp / (0.5 * (4.0 / 3.0 - 0.1 / 1.1))
    x_acc = temp - 0.05 * theta_acc / 1.1
    assert theta_acc == pytest.approx(-14.634146341463415, rel=1e-12)
    assert x_acc == pytest.approx(9.75609756097561, rel=1e-12)
    env = PoleBalancingEnv()
    obs, info = env.reset(seed=0)
    np.testing.assert_array_equal(obs, np.zeros(4))  # at rest at the origin
    assert info == {"failed": False}
    obs, reward, terminated, truncated, info = env.step(1)
    np.testing.assert_allclose(obs, [0.0, 0.02 * x_acc, 0.0, 0.02 * theta_acc], rtol=1e-13)
    assert (reward, terminated, truncated, info) == (1.0, False, False, {"failed": False})


def test_push_left_mirrors_push_right() -> None:
    env = PoleBalancingEnv()
    env.reset(seed=0)
    right, *_ = env.step(1)
    env.reset(seed=0)
    left, *_ = env.step(0)
    np.testing.assert_allclose(left, -right, rtol=1e-15)


def test_euler_steps_match_a_scalar_transcription() -> None:
    rng = np.random.default_rng(4)
    states = rng.uniform([-2, -2, -0.2, -3], [2, 2, 0.2, 3], size=(20, 4))
    pushes = rng.choice([-10.0, 10.0], size=20)
    params = PoleBalancingEnv().params
    got = cart_pole_step(states, pushes, params)
    want = np.array([hand_euler_step(*s, f) for s, f in zip(states, pushes, strict=True)])
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-15)


def test_trajectory_matches_gymnasium_cartpole_physics() -> None:
    """Same equations and constants as Gymnasium's CartPole (whose start state we set)."""
    ours = PoleBalancingEnv()
    theirs = CartPoleEnv()
    ours.reset(seed=0)
    theirs.reset(seed=0)
    theirs.state = np.zeros(4)
    actions = [1, 1, 0, 1, 0, 0, 1, 0, 1, 1, 0, 0, 0, 1, 1]
    for action in actions:
        obs, *_ = ours.step(action)
        theirs.step(action)
        np.testing.assert_allclose(obs, np.asarray(theirs.state, dtype=np.float64), rtol=1e-12)


@pytest.mark.parametrize(
    ("state", "fails"),
    [
        ([2.39, 0.0, 0.0, 0.0], False),
        ([2.41, 0.0, 0.0, 0.0], True),
        ([-2.41, 0.0, 0.0, 0.0], True),
        ([0.0, 0.0, THETA_LIMIT - 1e-3, 0.0], False),
        ([0.0, 0.0, THETA_LIMIT + 1e-3, 0.0], True),
        ([0.0, 0.0, -THETA_LIMIT - 1e-3, 0.0], True),
    ],
)
def test_failure_limits(state: list[float], fails: bool) -> None:
    # With x_dot = theta_dot = 0, one Euler step leaves x and theta unchanged.
    env = PoleBalancingEnv()
    env.reset(seed=0)
    env.unwrapped._task.state[0] = state  # type: ignore[attr-defined]
    obs, reward, terminated, truncated, info = env.step(1)
    assert obs[0] == state[0] and obs[2] == state[2]
    assert terminated is fails and info["failed"] is fails and truncated is False
    assert reward == 1.0  # +1 on the failing step too


def test_constant_push_fails_and_return_is_balancing_time() -> None:
    env = gym.make("rlci/PoleBalancing-v0")
    env.reset(seed=0)
    steps, total = 0, 0.0
    terminated = truncated = False
    while not (terminated or truncated):
        _, reward, terminated, truncated, info = env.step(1)
        steps += 1
        total += float(reward)
    assert terminated and not truncated and info["failed"]
    assert total == steps
    assert abs(env.unwrapped._task.state[0, 2]) > THETA_LIMIT  # type: ignore[attr-defined]
    assert 5 <= steps <= 15  # a constant push tips the pole in a few tenths of a second


def balancing_action(obs: np.ndarray) -> int:
    """Push towards the lean (a crude controller that balances for a while)."""
    return int(obs[2] + 0.5 * obs[3] + 0.01 * obs[0] + 0.1 * obs[1] > 0)


def test_time_limit_truncates_without_failure() -> None:
    env = gym.make("rlci/PoleBalancing-v0", max_episode_steps=80)
    obs, _ = env.reset(seed=0)
    for t in range(80):
        obs, _, terminated, truncated, info = env.step(balancing_action(obs))
        assert not terminated and not info["failed"]
        assert truncated is (t == 79)
    envs = gym.make_vec(
        "rlci/PoleBalancing-v0", num_envs=2, vectorization_mode="vector_entry_point",
        max_episode_steps=80,
    )  # fmt: skip
    obs, _ = envs.reset(seed=0)
    for t in range(80):
        actions = np.array([balancing_action(o) for o in obs])
        obs, _, terminated, truncated, info = envs.step(actions)
        assert not terminated.any() and not info["failed"].any()
        assert truncated.tolist() == [t == 79] * 2


def test_random_start_option() -> None:
    env = PoleBalancingEnv(start_noise=0.05)
    starts = np.array([env.reset(seed=s)[0] for s in range(200)])
    assert np.all(np.abs(starts) <= 0.05)
    assert np.all(starts.std(axis=0) > 0.02)  # uniform on [-0.05, 0.05]: sd 0.029
