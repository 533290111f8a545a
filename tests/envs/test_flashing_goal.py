"""FlashingGoal's moves, goals, reward distribution and episode ends."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy import stats

import rlci  # noqa: F401 - registers the environments
from rlci.envs import FlashingGoalEnv
from rlci.envs._navigation import move
from rlci.envs.flashing_goal import flashing_goal_step

N, S, E, W = 0, 1, 2, 3


def walk(env: gym.Env, actions: list[int]) -> list[tuple]:
    """Step through ``actions``; the (obs, reward, terminated, truncated, info) of each."""
    return [env.step(a) for a in actions]


def test_noiseless_moves_by_hand() -> None:
    env = FlashingGoalEnv(noise_prob=0.0)
    obs, info = env.reset(seed=0)
    np.testing.assert_allclose(obs, [0.15, 0.15])
    assert info == {"goal": "none"}
    expected = {N: [0.15, 0.25], S: [0.15, 0.05], E: [0.25, 0.15], W: [0.05, 0.15]}
    for action, position in expected.items():
        env.reset(seed=0)
        obs, reward, terminated, truncated, info = env.step(action)
        np.testing.assert_allclose(obs, position, rtol=1e-15)
        assert (reward, terminated, truncated, info) == (0.0, False, False, {"goal": "none"})


def test_walls_stop_the_agent() -> None:
    env = FlashingGoalEnv(noise_prob=0.0)
    env.reset(seed=0)
    steps = walk(env, [S, S, S, W, W, W])
    np.testing.assert_allclose(steps[-1][0], [0.0, 0.0])
    np.testing.assert_allclose(steps[1][0], [0.15, 0.0])


def test_small_goal_is_four_steps_east_and_pays_one() -> None:
    env = FlashingGoalEnv(noise_prob=0.0)
    env.reset(seed=0)
    steps = walk(env, [E, E, E, E])
    assert [s[2] for s in steps] == [False, False, False, True]
    _, reward, terminated, truncated, info = steps[-1]
    assert (reward, terminated, truncated, info) == (1.0, True, False, {"goal": "small"})


def test_flashing_goal_is_thirteen_steps_away() -> None:
    env = FlashingGoalEnv(noise_prob=0.0)
    env.reset(seed=0)
    steps = walk(env, [N] * 7 + [E] * 6)
    assert [s[2] for s in steps].index(True) == 12
    _, reward, _, truncated, info = steps[-1]
    assert info == {"goal": "flashing"} and not truncated
    assert reward in {100.0, -100.0, 5.0, -5.0, 50.0}


def test_small_goal_is_nearer_the_start() -> None:
    p = FlashingGoalEnv().params
    near = math.dist(p.start, p.small_goal_center) - p.small_goal_radius
    far = math.dist(p.start, p.flashing_goal_center) - p.flashing_goal_radius
    assert near < far / 2


def test_flashing_reward_picks_each_value_for_a_fifth_of_the_uniforms() -> None:
    params = FlashingGoalEnv().params
    at_goal = np.tile([0.85, 0.75], (5, 1))  # one step south of the centre: N enters
    u = np.zeros((5, 4))
    u[:, 0] = 0.99  # no perturbation
    u[:, 3] = (np.arange(5) + 0.5) / 5
    _, reward, code = flashing_goal_step(at_goal, np.full(5, N), u, params)
    assert reward.tolist() == [100.0, -100.0, 5.0, -5.0, 50.0]
    assert code.tolist() == [2] * 5


def test_flashing_reward_distribution_is_uniform_with_mean_ten() -> None:
    """Seeded: 3,000 visits of the flashing goal; chi-square against uniform over 5 values."""
    envs = gym.make_vec(
        "rlci/FlashingGoal-v0",
        num_envs=100,
        vectorization_mode="vector_entry_point",
        start=(0.85, 0.6),
        noise_prob=0.0,
    )
    envs.reset(seed=2024)
    rewards = []
    for _ in range(60):  # a 3-step cycle: north, north into the goal, then the reset step
        _, reward, _terminated, _, info = envs.step(np.full(100, N))
        rewards.extend(reward[info["goal"] == "flashing"].tolist())
    values, counts = np.unique(rewards, return_counts=True)
    assert values.tolist() == [-100.0, -5.0, 5.0, 50.0, 100.0]
    assert counts.sum() == 2000
    assert stats.chisquare(counts).pvalue > 1e-3
    # Mean 10, sd 63.3 per visit: the mean of 2,000 is within 4.5 standard errors.
    assert abs(np.mean(rewards) - 10.0) < 4.5 * np.std([100, -100, 5, -5, 50]) / math.sqrt(2000)


def test_perturbation_rate_and_range() -> None:
    """10% of moves are perturbed, by uniform noise within one step in x and y."""
    rng = np.random.default_rng(7)
    n = 20_000
    position = np.full((n, 2), 0.5)
    u = rng.random((n, 3))
    new = move(
        position, np.full(n, E), u, step_size=0.1, noise_prob=0.1, noise_scale=0.1,
        low=np.zeros(2), high=np.ones(2),
    )  # fmt: skip
    offset = new - [0.6, 0.5]
    perturbed = np.any(offset != 0.0, axis=1)
    assert stats.binomtest(int(perturbed.sum()), n, 0.1).pvalue > 1e-3
    assert np.all(np.abs(offset) <= 0.1)
    # The noise is uniform on [-0.1, 0.1]: its sd is 0.1 / sqrt(3).
    assert np.std(offset[perturbed, 1]) == pytest.approx(0.1 / math.sqrt(3), rel=0.05)


def test_env_perturbation_rate_from_its_own_stream() -> None:
    envs = gym.make_vec(
        "rlci/FlashingGoal-v0", num_envs=50, vectorization_mode="vector_entry_point"
    )
    envs.reset(seed=9)
    perturbed = 0
    for _ in range(40):
        envs.reset()
        obs, *_ = envs.step(np.full(50, N))
        perturbed += int(np.sum(np.any(np.abs(obs - [0.15, 0.25]) > 1e-12, axis=1)))
    assert stats.binomtest(perturbed, 2000, 0.1).pvalue > 1e-3


def test_time_limit_truncates_and_terminated_stays_false() -> None:
    env = gym.make("rlci/FlashingGoal-v0")
    env.reset(seed=0)
    for t in range(200):  # bumping into the south wall never reaches a goal
        _, reward, terminated, truncated, info = env.step(S)
        assert not terminated and reward == 0.0 and info["goal"] == "none"
        assert truncated is (t == 199)


def test_vector_autoreset_step_returns_reset_values() -> None:
    envs = gym.make_vec(
        "rlci/FlashingGoal-v0", num_envs=2, vectorization_mode="vector_entry_point",
        noise_prob=0.0,
    )  # fmt: skip
    envs.reset(seed=0)
    for _ in range(3):
        envs.step(np.array([E, N]))
    obs, reward, terminated, truncated, info = envs.step(np.array([E, N]))
    assert terminated.tolist() == [True, False] and reward.tolist() == [1.0, 0.0]
    assert info["goal"].tolist() == ["small", "none"] and info["_goal"].all()
    obs, reward, terminated, truncated, info = envs.step(np.array([E, N]))
    np.testing.assert_allclose(obs[0], [0.15, 0.15])  # reset; the action was ignored
    assert reward[0] == 0.0 and not terminated[0] and not truncated[0]
    assert info["goal"][0] == "none"
    np.testing.assert_allclose(obs[1], [0.15, 0.65])  # the other sub-env kept going


def test_discount_and_step_reward_variant() -> None:
    env = gym.make("rlci/FlashingGoal-v0", step_reward=-1.0, gamma=1.0, noise_prob=0.0)
    assert env.metadata["gamma"] == 1.0
    env.reset(seed=0)
    assert env.step(N)[1] == -1.0


def test_goal_on_the_last_allowed_step_is_terminated_and_truncated() -> None:
    """As Gymnasium's TimeLimit: both flags, and the vector env agrees."""
    env = gym.make("rlci/FlashingGoal-v0", max_episode_steps=4, noise_prob=0.0)
    env.reset(seed=0)
    *_, (_, reward, terminated, truncated, info) = walk(env, [E, E, E, E])
    assert (reward, terminated, truncated, info["goal"]) == (1.0, True, True, "small")
    envs = gym.make_vec(
        "rlci/FlashingGoal-v0",
        num_envs=1,
        vectorization_mode="vector_entry_point",
        max_episode_steps=4,
        noise_prob=0.0,
    )
    envs.reset(seed=0)
    for _ in range(4):
        _, reward, terminated, truncated, info = envs.step(np.array([E]))
    assert (reward[0], terminated[0], truncated[0], info["goal"][0]) == (1.0, True, True, "small")


@settings(max_examples=60, deadline=None)
@given(
    position=arrays(np.float64, (8, 2), elements=st.floats(0.0, 1.0)),
    actions=arrays(np.intp, 8, elements=st.integers(0, 3)),
    u=arrays(np.float64, (8, 3), elements=st.floats(0.0, 1.0, exclude_max=True)),
    noise_prob=st.floats(0.0, 1.0),
)
def test_moves_stay_in_the_room_and_within_a_step_plus_noise(
    position: np.ndarray, actions: np.ndarray, u: np.ndarray, noise_prob: float
) -> None:
    new = move(
        position, actions, u, step_size=0.1, noise_prob=noise_prob, noise_scale=0.05,
        low=np.zeros(2), high=np.ones(2),
    )  # fmt: skip
    assert np.all((new >= 0.0) & (new <= 1.0))
    assert np.all(np.abs(new - position) <= 0.1 + 0.05 + 1e-12)
    unperturbed = u[:, 0] >= noise_prob
    expected = np.clip(position + 0.1 * np.array([[0, 1], [0, -1], [1, 0], [-1, 0]])[actions], 0, 1)
    np.testing.assert_array_equal(new[unperturbed], expected[unperturbed])
