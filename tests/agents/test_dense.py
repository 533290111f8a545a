"""Dense-feature Sarsa(lambda) and the global-window (section 4.1) bounds."""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym
import numpy as np
import pytest

from rlci.agents import (
    BootstrapUCB,
    ConfidenceLambda,
    DenseSarsaLambda,
    EpsilonGreedy,
    NormalUCB,
    SarsaLambda,
    train,
)
from rlci.features import DenseFeatures, TileCoder
from rlci.stats import normal_interval

MakeVec = Callable[..., gym.vector.VectorEnv]


def one_hot_tiles(coder: TileCoder) -> DenseFeatures:
    def phi(obs: np.ndarray) -> np.ndarray:
        out = np.zeros((obs.shape[0], coder.num_features))
        np.put_along_axis(out, coder.indices(obs), 1.0, axis=1)
        return out

    return DenseFeatures(phi, coder.num_features)


def test_dense_equals_tile_sarsa_on_one_hot_features() -> None:
    rng = np.random.default_rng(3)
    coder = TileCoder([0.0, 0.0], [1.0, 1.0], num_tilings=4, tiles_per_dim=3)
    sparse = SarsaLambda(
        coder,
        3,
        n_runs=2,
        alpha=0.4,
        gamma=0.9,
        lam=0.8,
        traces="accumulating",
        trace_cutoff=0.0,
        initial_value=2.0,
    )
    dense = DenseSarsaLambda(
        one_hot_tiles(coder), 3, n_runs=2, alpha=0.1, gamma=0.9, lam=0.8, initial_value=0.5
    )
    for _ in range(80):
        o, o2 = rng.uniform(0, 1, (2, 2)), rng.uniform(0, 1, (2, 2))
        a, a2 = rng.integers(0, 3, 2), rng.integers(0, 3, 2)
        r, term = rng.normal(size=2), rng.random(2) < 0.1
        for agent in (sparse, dense):
            agent.update(o, a, r, o2, a2, term)
            agent.begin_episode(term)
    np.testing.assert_allclose(dense.weights, sparse.weights, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(dense.q_values(o), sparse.q_values(o), rtol=1e-12)


@pytest.mark.filterwarnings("ignore:samples.*constant:RuntimeWarning")  # unvisited actions
def test_global_window_bounds_are_normal_intervals_of_q_windows(make_chain_vec: MakeVec) -> None:
    features = DenseFeatures(lambda x: np.column_stack([np.ones(len(x)), x[:, 0]]), 2)
    agent = DenseSarsaLambda(
        features,
        2,
        n_runs=2,
        policy=NormalUCB(window=10, min_history=3),
        alpha=0.1,
        lam=0.5,
        gamma=0.9,
        seed=1,
    )
    estimator = agent.policy_estimator
    pushed: list[np.ndarray] = []
    original = estimator.push
    estimator.push = lambda theta: (pushed.append(np.array(theta)), original(theta))[1]
    train(agent, make_chain_vec(2, max_steps=10), 4)
    o = np.array([[0.3], [0.6]])
    phi = features.features(o)
    window = np.array(pushed[-10:]).reshape(10, 2, 2, 2)  # (time, run, action, feature)
    q_windows = np.einsum("trad,rd->rat", window, phi)
    expected = normal_interval(q_windows).high
    np.testing.assert_allclose(agent.upper_bounds(o), expected, rtol=1e-12)
    assert len(pushed) > 10


@pytest.mark.parametrize("lam", [0.9, ConfidenceLambda(BootstrapUCB(window=10, n_resamples=50))])
def test_dense_agent_trains(make_chain_vec: MakeVec, lam: object) -> None:
    features = DenseFeatures(lambda x: np.column_stack([np.ones(len(x)), x[:, 0], x[:, 0] ** 2]), 3)
    agent = DenseSarsaLambda(
        features, 2, n_runs=2, policy=EpsilonGreedy(0.1), alpha=0.05, lam=lam, gamma=0.9, seed=0
    )  # type: ignore[arg-type]
    result = train(agent, make_chain_vec(2, max_steps=15), 6)
    assert np.all(np.isin(result.outcomes, ["end", "timeout"]))
    assert np.all((agent.lam_t >= 0) & (agent.lam_t <= 1))


def test_dense_validation() -> None:
    features = DenseFeatures(lambda x: x, 1)
    with pytest.raises(ValueError, match=r"traces must be one of \('accumulating',\)"):
        DenseSarsaLambda(features, 2, traces="replacing")
    with pytest.raises(ValueError, match=r"traces must be one of \('accumulating',\)"):
        SarsaLambda(features, 2, traces="replacing")
    with pytest.raises(TypeError, match=r"features must be a rlci\.features\.DenseFeatures"):
        DenseSarsaLambda(TileCoder([0.0], [1.0]), 2)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="function must be callable"):
        DenseFeatures(3, 1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"num_features must be an integer in \[1, inf\); got 0"):
        DenseFeatures(lambda x: x, 0)
    with pytest.raises(ValueError, match=r"function must return shape \(1, 2\)"):
        DenseFeatures(lambda x: x, 2).features([[0.5]])
    with pytest.raises(ValueError, match="non-finite"):
        DenseFeatures(lambda x: x + np.inf, 1).features([[0.0]])
    with pytest.raises(TypeError, match="tiles needs a tile coding"):
        SarsaLambda(features, 2).tiles([[0.5]])
