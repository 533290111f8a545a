"""TabularUCB: bootstrap UCB for a tabular agent of one's own."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from rlci.agents import TabularUCB
from rlci.stats import SparseWeightEstimator


def test_bounds_are_the_estimators_for_the_pairs_flat_index():
    ucb = TabularUCB(5, 3, rng=0)
    twin = SparseWeightEstimator(1, 15, window=20, min_history=3, rng=0)
    values = np.random.default_rng(1).normal(size=12)
    for v in values:
        ucb.record(2, 1, v)
        twin.record([0], [2 * 3 + 1], [v])
    np.testing.assert_array_equal(ucb.upper(2), twin.upper(np.array([[6, 7, 8]]))[0])
    assert np.isfinite(ucb(2, 1)) and ucb(2, 0) == np.inf
    ci = ucb.interval(2)
    assert ci.low.shape == (3,) and ci.low[1] < ci.center[1] < ci.high[1]


def test_hashable_states_get_rows_in_the_order_first_seen():
    ucb = TabularUCB(2, 2)
    assert [ucb.row("b"), ucb.row((0, 1)), ucb.row("b")] == [0, 1, 0]
    with pytest.raises(ValueError, match="more than n_states=2 distinct states"):
        ucb.row("c")
    with pytest.raises(ValueError, match=r"state must be in \[0, 2\); got 5"):
        ucb.row(5)
    with pytest.raises(ValueError, match=r"action must be an integer in \[0, 2\); got 2"):
        ucb.record(0, 2, 1.0)


def test_ties_are_broken_by_the_agents_generator():
    ucb = TabularUCB(1, 4)
    first = [ucb.act(0, np.random.default_rng(s)) for s in range(40)]
    assert set(first) == {0, 1, 2, 3}  # all +inf: uniform among the actions
    assert first == [ucb.act(0, np.random.default_rng(s)) for s in range(40)]
    with pytest.raises(TypeError, match="rng must be a numpy Generator"):
        ucb.act(0, 3)  # type: ignore[arg-type]


def _q_learning(explore: str, seed: int, episodes: int) -> np.ndarray:
    """Returns of tabular Q-learning on CliffWalking, epsilon-greedy or TabularUCB."""
    env = gym.make("CliffWalking-v1", max_episode_steps=500)
    n_states, n_actions = env.observation_space.n, env.action_space.n
    q = np.zeros((n_states, n_actions))
    rng = np.random.default_rng(seed)
    ucb = TabularUCB(n_states, n_actions, rng=seed + 1)

    def act(s: int) -> int:
        if explore == "ucb":
            return ucb.act(s, rng)
        if rng.random() < 0.1:
            return int(rng.integers(n_actions))
        best = np.flatnonzero(q[s] == q[s].max())
        return int(best[rng.integers(best.size)])

    returns = []
    for _ in range(episodes):
        s, _ = env.reset(seed=int(rng.integers(2**31)))
        done, total = False, 0.0
        while not done:
            a = act(s)
            s_next, r, terminated, truncated, _ = env.step(a)
            target = r + (0.0 if terminated else 0.99 * q[s_next].max())
            q[s, a] += 0.5 * (target - q[s, a])
            ucb.record(s, a, q[s, a])
            total += r
            s, done = s_next, terminated or truncated
        returns.append(total)
    return np.asarray(returns)


def test_a_tabular_agent_with_tabular_ucb_learns_as_well_as_epsilon_greedy():
    ucb = _q_learning("ucb", 0, 100)[-30:].mean()
    greedy = _q_learning("epsilon", 0, 100)[-30:].mean()
    assert ucb >= greedy and ucb >= -20.0  # the shortest path is -13
