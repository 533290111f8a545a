"""UCB policies on the stats estimators, and confidence-tuned lambda."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rlci.agents import (
    BootstrapUCB,
    ConfidenceLambda,
    DenseSarsaLambda,
    Greedy,
    NormalUCB,
    RestartOnChange,
    SarsaLambda,
    normalized_lambda,
    train,
)
from rlci.agents.lambda_tuning import smooth, tuned_lambda
from rlci.features import DenseFeatures, TileCoder
from rlci.stats import SparseWeightEstimator

MakeVec = Callable[..., gym.vector.VectorEnv]


def spy_on_records(estimator: SparseWeightEstimator) -> list[tuple[np.ndarray, ...]]:
    """Keep a copy of the arguments of every recording (``record`` and the agent's unchecked
    entry point, which ``record`` calls too)."""
    calls: list[tuple[np.ndarray, ...]] = []
    original = estimator._record_unchecked

    def record(run_idx: Any, weight_idx: Any, values: Any) -> None:
        calls.append((np.array(run_idx), np.array(weight_idx), np.array(values)))
        original(run_idx, weight_idx, values)

    estimator._record_unchecked = record  # type: ignore[method-assign]
    return calls


def random_updates(agent: SarsaLambda, n_steps: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    d = agent.features.low.size
    for _ in range(n_steps):
        o, o2 = rng.uniform(0, 1, (agent.n_runs, d)), rng.uniform(0, 1, (agent.n_runs, d))
        a, a2 = agent.act(o), agent.act(o2)
        term = rng.random(agent.n_runs) < 0.05
        agent.update(o, a, rng.normal(1.0, 2.0, agent.n_runs), o2, a2, term)
        agent.begin_episode(term)


@pytest.mark.parametrize(
    "policy",
    [
        NormalUCB(window=20, history="changes"),
        BootstrapUCB(window=20, n_resamples=100, history="changes"),
    ],
)
def test_the_estimator_sees_every_weight_change(policy: Any) -> None:
    coder = TileCoder([0.0, 0.0], [1.0, 1.0], num_tilings=4, tiles_per_dim=4)
    agent = SarsaLambda(
        coder, 3, n_runs=2, policy=policy, alpha=0.4, lam=0.7, gamma=0.9, initial_value=1.0
    )
    assert agent.policy_estimator is not None
    calls = spy_on_records(agent.policy_estimator)
    random_updates(agent, 150, seed=0)
    last: dict[tuple[int, int], float] = {}
    for runs, weights, values in calls:
        last.update(
            zip(zip(runs.tolist(), weights.tolist(), strict=True), values.tolist(), strict=True)
        )
    flat = agent.weights.reshape(2, -1)
    changed = np.argwhere(flat != 1.0 / 4)
    assert len(changed) > 50
    for r, i in changed:
        assert last[(int(r), int(i))] == flat[r, i]
    assert set(last) == {(int(r), int(i)) for r, i in changed}


def test_normal_ucb_is_the_sum_of_per_weight_bounds_over_active_tiles() -> None:
    coder = TileCoder([0.0, 0.0], [1.0, 1.0], num_tilings=4, tiles_per_dim=4)
    agent = SarsaLambda(
        coder, 2, n_runs=2, policy=NormalUCB(window=10, min_history=3), alpha=0.5, lam=0.5
    )
    assert agent.policy_estimator is not None
    calls = spy_on_records(agent.policy_estimator)
    random_updates(agent, 200, seed=1)
    replay = SparseWeightEstimator(
        2, 2 * coder.num_features, window=10, min_history=3, method="normal"
    )
    for call in calls:
        replay.record(*call)
    o = np.array([[0.3, 0.6], [0.8, 0.1]])
    tiles = coder.indices(o)
    idx = np.arange(2)[None, :, None] * coder.num_features + tiles[:, None, :]
    expected = replay.upper(idx).sum(axis=-1)
    np.testing.assert_allclose(agent.upper_bounds(o), expected, rtol=1e-12)
    assert np.isfinite(expected).any()


def test_bootstrap_ucb_trains_on_a_chain(make_chain_vec: MakeVec) -> None:
    coder = TileCoder([0.0], [1.0], num_tilings=1, tiles_per_dim=4)
    agent = SarsaLambda(
        coder,
        2,
        n_runs=2,
        policy=BootstrapUCB(window=10, n_resamples=100),
        alpha=0.5,
        lam=0.5,
        gamma=0.9,
        seed=2,
    )
    result = train(agent, make_chain_vec(2, max_steps=20), 15)
    assert np.all(result.outcomes[:, -3:] == "end")
    assert np.isfinite(agent.upper_bounds(np.full((2, 1), 0.125))).all()


# ------------------------------------------------------------------ confidence-tuned lambda

reals = st.floats(allow_nan=True, allow_infinity=True, width=64)


@settings(max_examples=300, deadline=None)
@given(ucb=reals, center=reals)
def test_normalized_lambda_is_in_the_unit_interval_and_never_nan(ucb: float, center: float) -> None:
    lam = normalized_lambda(np.array([ucb]), np.array([center]))
    assert lam.shape == (1,)
    assert 0.0 <= lam[0] <= 1.0


@settings(max_examples=100, deadline=None)
@given(
    ucb=st.one_of(st.just(0.0), st.floats(1e-100, 1e100), st.floats(-1e100, -1e-100)),
    center=st.one_of(st.just(0.0), st.floats(1e-100, 1e100), st.floats(-1e100, -1e-100)),
    k=st.floats(1e-3, 1e3),  # magnitudes away from underflow: k * x is not rounded to 0
)
def test_normalized_lambda_is_scale_free(ucb: float, center: float, k: float) -> None:
    a = normalized_lambda(np.array([ucb]), np.array([center]))
    b = normalized_lambda(np.array([k * ucb]), np.array([k * center]))
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)


def test_normalized_lambda_values() -> None:
    ucb = np.array([np.inf, 0.0, 3.0, 1.0, 2.0, 4.0, -1.0, 5.0, np.nan])
    center = np.array([1.0, 0.0, 1.0, 2.0, 1.0, -1.0, -3.0, np.inf, 0.0])
    # inf -> 1; 0/0 -> 0; h=2,|c|=1 -> 2/3; ucb < c -> 0; h = |c| -> 1/2; h=5,|c|=1 -> 5/6;
    # h=2, |c|=3 -> 0.4; non-finite centre -> 1; NaN bound -> 1.
    np.testing.assert_allclose(
        normalized_lambda(ucb, center), [1, 0, 2 / 3, 0, 0.5, 5 / 6, 0.4, 1, 1]
    )
    # Larger bound, same centre: more uncertain, larger lambda.
    grid = normalized_lambda(np.linspace(1, 10, 50), np.ones(50))
    assert np.all(np.diff(grid) > 0)


def test_smooth_and_tuned_lambda_skip_infinite_bounds() -> None:
    np.testing.assert_allclose(
        smooth(np.array([np.nan, 2.0, 2.0]), np.array([1.0, np.inf, 4.0]), 0.1), [1.0, 2.0, 2.2]
    )
    ucb_bar, center_bar = np.array([np.nan, 3.0, 3.0]), np.array([np.nan, 1.0, 1.0])
    u, c, lam = tuned_lambda(
        ucb_bar, center_bar, np.array([np.inf, np.inf, 5.0]), np.array([0.0, 0.0, 1.0]), 0.5
    )
    np.testing.assert_array_equal(lam[:2], [1.0, 1.0])  # an infinite bound: lambda = 1 ...
    np.testing.assert_array_equal(u[:2], [np.nan, 3.0])  # ... and the averages are kept
    np.testing.assert_array_equal(c[:2], [np.nan, 1.0])
    assert u[2] == 4.0 and c[2] == 1.0 and lam[2] == pytest.approx(3 / 4)  # h = 3, |c| = 1


@pytest.mark.parametrize(
    "interval", [NormalUCB(window=10), BootstrapUCB(window=10, n_resamples=100)]
)
def test_confidence_lambda_in_the_agent(interval: Any) -> None:
    coder = TileCoder([0.0, 0.0], [1.0, 1.0], num_tilings=4, tiles_per_dim=3)
    agent = SarsaLambda(
        coder,
        2,
        n_runs=3,
        policy=Greedy(),
        lam=ConfidenceLambda(interval),
        alpha=0.3,
        gamma=0.95,
        initial_value=5.0,
    )
    rng = np.random.default_rng(0)
    seen = []
    for _ in range(300):
        o, o2 = rng.uniform(0, 1, (3, 2)), rng.uniform(0, 1, (3, 2))
        agent.update(
            o, agent.act(o), rng.normal(size=3), o2, agent.act(o2), np.zeros(3, dtype=bool)
        )
        seen.append(agent.lam_t.copy())
    lams = np.array(seen)
    assert np.all((lams >= 0) & (lams <= 1))
    assert np.all(lams[0] == 1.0)  # no history yet: the unvisited bound is +inf
    assert (lams[-50:] < 1).mean() > 0.2  # histories fill up: intervals become finite


def test_confidence_lambda_validation() -> None:
    with pytest.raises(TypeError, match="interval must be BootstrapUCB or NormalUCB"):
        ConfidenceLambda("bootstrap")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"smoothing must be in \(0\.0, 1\.0\]; got 0"):
        ConfidenceLambda(smoothing=0)
    with pytest.raises(TypeError, match=r"smoothing must be a real number; got str '0\.1'"):
        ConfidenceLambda(smoothing="0.1")  # type: ignore[arg-type]


def test_visits_history_records_only_the_weights_of_the_updated_pair() -> None:
    coder = TileCoder([0.0, 0.0], [1.0, 1.0], num_tilings=4, tiles_per_dim=4)
    agents = {
        history: SarsaLambda(
            coder,
            3,
            n_runs=2,
            alpha=0.4,
            lam=0.7,
            gamma=0.9,
            policy=NormalUCB(window=20, history=history),
            initial_value=1.0,
            seed=3,
        )
        for history in ("changes", "visits")
    }
    recorded: dict[str, list[set[tuple[int, int]]]] = {}
    pairs: list[set[tuple[int, int]]] = []
    rng = np.random.default_rng(0)
    steps = [
        (rng.uniform(0, 1, (2, 2)), rng.uniform(0, 1, (2, 2)), rng.normal(1.0, 2.0, 2))
        for _ in range(60)
    ]
    for history, agent in agents.items():
        assert agent.policy_estimator is not None
        calls = spy_on_records(agent.policy_estimator)
        for t, (o, o2, r) in enumerate(steps):
            a = np.array([t % 3, (t + 1) % 3])
            agent.update(o, a, r, o2, a, np.zeros(2, dtype=bool))
            if history == "visits":
                tiles = agent.tiles(o)
                pairs.append(
                    {
                        (run, int(a[run]) * agent.num_features + int(tile))
                        for run in range(2)
                        for tile in tiles[run]
                    }
                )
        recorded[history] = [set(zip(c[0].tolist(), c[1].tolist(), strict=True)) for c in calls]
    # Both agents learn the same (history only changes what the estimator is told).
    np.testing.assert_array_equal(agents["changes"].weights, agents["visits"].weights)
    visits, changes = recorded["visits"], recorded["changes"]
    assert len(visits) == len(changes) == len(steps)
    for step, (seen, allowed, every) in enumerate(zip(visits, pairs, changes, strict=True)):
        assert seen <= allowed, f"step {step}: recorded weights outside (s_t, a_t)"
        assert seen == allowed & every, f"step {step}: a changed weight of (s_t, a_t) missed"
    assert sum(len(c - v) for c, v in zip(changes, visits, strict=True)) > 100  # trace tails


def test_history_is_validated_and_dense_features_ignore_it() -> None:
    with pytest.raises(
        ValueError, match=r"history must be one of \('changes', 'visits'\); got 'all'"
    ):
        BootstrapUCB(history="all")  # type: ignore[arg-type]
    assert BootstrapUCB().history == NormalUCB().history == "visits"
    features = DenseFeatures(lambda x: np.column_stack([np.ones(len(x)), x[:, 0]]), 2)
    # Section 4.1 pushes whole weight vectors: the history rule does not apply.
    obs = np.array([[0.3]])
    agents = [
        DenseSarsaLambda(features, 2, policy=NormalUCB(history=h), seed=1)
        for h in ("visits", "changes")
    ]
    for agent in agents:
        agent.update(obs, [0], [1.0], obs, [1], [False])
    np.testing.assert_array_equal(agents[0].weights, agents[1].weights)
    with pytest.raises(ValueError, match=r"restart applies to per-weight"):
        DenseSarsaLambda(features, 2, policy=NormalUCB(restart=RestartOnChange()))
