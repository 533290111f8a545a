"""What "diverged" means, in one place, and the input train and update refuse."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import rlci  # noqa: F401 - registers the tasks
from rlci.agents import BootstrapUCB, EpsilonGreedy, Greedy, NormalUCB, SarsaLambda, train
from rlci.agents.sarsa import diverged_rows
from rlci.features import TileCoder

MakeEnv = Callable[..., gym.Env[np.ndarray, int]]
MakeVec = Callable[..., gym.vector.VectorEnv]


def test_diverged_rows_is_the_definition() -> None:
    q = np.array([[0.0, 1.0], [np.inf, 0.0], [np.nan, 0.0], [1e308, -1e308]])
    np.testing.assert_array_equal(diverged_rows(finite=[q]), [False, True, True, False])
    ucb = np.array([[np.inf, 0.0], [0.0, -np.inf], [np.nan, 1.0], [1.0, 2.0]])
    np.testing.assert_array_equal(diverged_rows(upper=[ucb]), [False, True, True, False])
    delta = np.array([0.0, 0.0, 0.0, np.nan])
    both = diverged_rows(finite=[q, delta], upper=[ucb])
    np.testing.assert_array_equal(both, [False, True, True, True])
    assert diverged_rows(finite=[np.zeros((0, 3))]).shape == (0,)


def _probe_obs(n_runs: int) -> np.ndarray:
    return np.tile([[0.5, 0.5]], (n_runs, 1))


@pytest.mark.parametrize(
    "policy",
    [NormalUCB(window=20), BootstrapUCB(window=20, n_resamples=100)],
    ids=["normal", "bootstrap"],
)
def test_huge_initial_values_never_leave_a_run_acting_on_nan(policy: Any) -> None:
    env = gym.make_vec("rlci/FlashingGoal-v0", num_envs=2, vectorization_mode="vector_entry_point")
    agent = SarsaLambda.for_env(env, policy=policy, alpha=0.5, initial_value=1e308, seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the estimator's own overflow
        result = train(agent, env, 2)
        bounds = agent.upper_bounds(_probe_obs(2))
    for r in range(2):
        if result.diverged[r]:
            assert result.outcomes[r, result.diverged_episode[r]] == "diverged"
        else:  # a run that goes on has usable bounds
            assert not np.isnan(bounds[r]).any() and np.isfinite(agent.weights[r]).all()
    np.testing.assert_array_equal(result.diverged, agent.diverged)


def test_a_nan_bound_marks_its_run_diverged_and_freezes_it() -> None:
    env = gym.make_vec("rlci/FlashingGoal-v0", num_envs=2, vectorization_mode="vector_entry_point")
    agent = SarsaLambda.for_env(
        env, num_tilings=4, tiles_per_dim=6, policy=NormalUCB(window=20), alpha=0.5, seed=1
    )
    estimator = agent.policy_estimator
    upper, calls = estimator._upper_unchecked, [0]  # the agent's entry point

    def broken_for_run_1(idx: Any, rows: Any) -> Any:
        out = upper(idx, rows)
        calls[0] += 1
        if calls[0] > 30:
            out[np.asarray(rows) == 1] = np.nan
        return out

    estimator._upper_unchecked = broken_for_run_1
    frozen: list[np.ndarray] = []
    # the wrapper hides the task, so train drives the agent from Python, through the patch
    result = train(
        agent,
        gym.vector.VectorWrapper(env),
        3,
        on_episode=lambda *_: frozen.append(agent.weights[1].copy()),
    )
    assert result.diverged.tolist() == [False, True]
    assert result.diverged_episode[1] == 0 and result.outcomes[1, 0] == "diverged"
    assert list(result.outcomes[0]) != ["diverged"] * 3
    assert frozen and all(np.array_equal(w, frozen[0]) for w in frozen)


def test_a_non_finite_q_value_marks_its_run_diverged() -> None:
    coder = TileCoder([0.0], [1.0], num_tilings=2, tiles_per_dim=4)
    agent = SarsaLambda(coder, 2, n_runs=2, policy=Greedy(), alpha=0.1, seed=0)
    agent.weights[1, 1, :] = 1e308  # finite weights whose sum, Q(s, 1), overflows
    o = np.full((2, 1), 0.3)
    with np.errstate(over="ignore"):
        diverged = agent.update(o, [0, 0], [1.0, 1.0], o, [0, 0], [False, False])
    np.testing.assert_array_equal(diverged, [False, True])
    np.testing.assert_array_equal(agent.diverged, [False, True])
    acting = SarsaLambda(coder, 2, n_runs=2, policy=EpsilonGreedy(0.0), seed=0)
    acting.weights[0, 0, :] = 1e308
    with np.errstate(over="ignore"):
        acting.act(o)
    np.testing.assert_array_equal(acting.diverged, [True, False])


class NaNAfter(gym.Wrapper[np.ndarray, int, np.ndarray, int]):
    """Returns a NaN observation from the ``k``-th step on."""

    def __init__(self, env: gym.Env[np.ndarray, int], k: int) -> None:
        super().__init__(env)
        self.k, self.t = k, 0

    def step(self, action: int) -> Any:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.t += 1
        return (
            (np.full_like(obs, np.nan) if self.t >= self.k else obs),
            reward,
            terminated,
            truncated,
            info,
        )


def test_train_refuses_nan_observations_and_tracked_pairs(make_chain: MakeEnv) -> None:
    coder = TileCoder([0.0], [1.0], num_tilings=1, tiles_per_dim=4)
    agent = SarsaLambda(coder, 2, seed=0)
    with pytest.raises(ValueError, match=r"env\.step returned a NaN observation for run 0"):
        train(agent, NaNAfter(make_chain(), 3), 2)
    with pytest.raises(ValueError, match=r"track_q obs must not contain NaN; got \[nan\]"):
        train(SarsaLambda(coder, 2), make_chain(), 1, track_q=([np.nan], 0))
    with pytest.raises(TypeError, match=r"track_q action must be an integer; got 1\.0"):
        train(SarsaLambda(coder, 2), make_chain(), 1, track_q=([0.5], 1.0))


def test_update_refuses_float_action_indices() -> None:
    coder = TileCoder([0.0], [1.0], num_tilings=1, tiles_per_dim=4)
    agent = SarsaLambda(coder, 2, n_runs=2)
    o = np.full((2, 1), 0.3)
    with pytest.raises(TypeError, match=r"a_t must hold integer action indices; got \[0, 1\.7\]"):
        agent.update(o, [0, 1.7], [0.0, 0.0], o, [0, 0], [False, False])
    with pytest.raises(TypeError, match="a_tp1 must hold integer action indices"):
        agent.update(o, [0, 1], [0.0, 0.0], o, np.array([0.0, 1.0]), [False, False])
    np.testing.assert_array_equal(agent.weights, 0.0)
