"""Exploration rules: seeded frequencies against their closed forms (binomial tolerances)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from rlci.agents import BootstrapUCB, EpsilonGreedy, Greedy, NormalUCB, Softmax, Uniform
from rlci.agents.policies import argmax_random_ties, select_actions, uniforms_per_step

N = 20_000


def draws(policy: object, values: np.ndarray, seed: int = 0) -> np.ndarray:
    """N action choices of one state, each with fresh uniforms."""
    rng = np.random.default_rng(seed)
    k = uniforms_per_step(policy, values.shape[-1])  # type: ignore[arg-type]
    many = np.broadcast_to(values, (N, values.shape[-1]))
    return select_actions(policy, many, rng.random((N, k)))  # type: ignore[arg-type]


def assert_frequency(chosen: np.ndarray, action: int, p: float) -> None:
    """Binomial test at level 1e-4 that ``action`` is chosen with probability ``p``."""
    count = int(np.sum(chosen == action))
    assert stats.binomtest(count, chosen.size, p).pvalue > 1e-4, (count, chosen.size, p)


def test_epsilon_greedy_frequencies() -> None:
    chosen = draws(EpsilonGreedy(0.2), np.array([0.0, 1.0, 0.5, -1.0]))
    assert_frequency(chosen, 1, 0.8 + 0.2 / 4)
    assert_frequency(chosen, 3, 0.2 / 4)


def test_ties_are_broken_uniformly() -> None:
    chosen = draws(Greedy(), np.array([1.0, 3.0, 3.0, 3.0]))
    assert not np.any(chosen == 0)
    for a in (1, 2, 3):
        assert_frequency(chosen, a, 1 / 3)
    inf = draws(BootstrapUCB(), np.array([np.inf, 0.0, np.inf]))
    assert_frequency(inf, 0, 0.5)
    assert not np.any(inf == 1)


def test_softmax_matches_boltzmann_probabilities() -> None:
    values = np.array([1.0, 2.0, 0.0])
    p = np.exp(values / 0.7) / np.exp(values / 0.7).sum()
    chosen = draws(Softmax(0.7), values)
    for a in range(3):
        assert_frequency(chosen, a, float(p[a]))
    # No overflow for huge values (it subtracts the max).
    big = draws(Softmax(1e-3), np.array([1e6, 1e6 + 1]))
    assert np.all(big == 1)


def test_uniform_policy() -> None:
    chosen = draws(Uniform(), np.array([5.0, 0.0, 0.0, 0.0, 0.0]))
    for a in range(5):
        assert_frequency(chosen, a, 0.2)


def test_argmax_random_ties_batched() -> None:
    values = np.array([[1.0, 2.0], [3.0, 3.0]])
    u = np.array([[0.9, 0.1], [0.2, 0.8]])
    np.testing.assert_array_equal(argmax_random_ties(values, u), [1, 1])


def test_validation() -> None:
    with pytest.raises(ValueError, match=r"epsilon must be in \[0\.0, 1\.0\]; got 1.5"):
        EpsilonGreedy(1.5)
    with pytest.raises(TypeError, match="epsilon must be a real number"):
        EpsilonGreedy("0.1")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"temperature must be in \(0\.0, inf\); got 0"):
        Softmax(0)
    with pytest.raises(TypeError, match="temperature must be a real number"):
        Softmax(None)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"window must be an integer in \[2, inf\); got 1"):
        BootstrapUCB(window=1)
    with pytest.raises(ValueError, match=r"alpha must be in \(0, 0\.5\] .*; got 1"):
        NormalUCB(alpha=1)
    with pytest.raises(ValueError, match=r"min_history must be an integer in \[2, inf\)"):
        NormalUCB(min_history=1)
    with pytest.raises(ValueError, match=r"unvisited must be .* a float >= 0; got -1\.0"):
        BootstrapUCB(unvisited=-1.0)
    with pytest.raises(ValueError, match=r"unvisited must be 'inf', 'value' .*; got 'x'"):
        BootstrapUCB(unvisited="x")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="unvisited must be 'inf', 'value' or a float >= 0"):
        BootstrapUCB(unvisited=None)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"window must be an integer; got float 10\.0"):
        NormalUCB(window=10.0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="method must be one of"):
        BootstrapUCB(method="bca")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"n_resamples must be at least 27 for alpha=0.05"):
        BootstrapUCB(n_resamples=0)
    with pytest.raises(ValueError, match=r"an integer in \[1, min_history // 2 = 5\]"):
        BootstrapUCB(window=20, block_length=11)
    with pytest.raises(ValueError, match=r"min_history must be in \[2, window=5\]; got 10"):
        NormalUCB(window=5)
    assert BootstrapUCB(block_length="auto").block_length == "auto"


def test_bootstrap_ucb_with_the_ideal_bootstrap_validates_its_method_and_precision():
    assert BootstrapUCB(n_resamples=None).n_resamples is None
    with pytest.raises(ValueError, match=r"method='studentized' has no ideal form"):
        BootstrapUCB(n_resamples=None, method="studentized")
    with pytest.raises(ValueError, match=r"the ideal bootstrap \(n_resamples=None\) has none"):
        BootstrapUCB(n_resamples=None, precision="float32")


def test_ucb_policies_carry_their_validated_interval_settings():
    from rlci.agents import ConfidenceLambda, ucb_policy
    from rlci.stats import IntervalSettings

    policy = BootstrapUCB(window=40, confidence_level=0.9, n_resamples=None, unvisited=1)
    assert policy == BootstrapUCB(window=40, alpha=0.1, n_resamples=None, unvisited=1)
    assert repr(policy).startswith("BootstrapUCB(window=40, alpha=0.1, min_history=10,")
    assert policy.interval == IntervalSettings(
        window=40, alpha=0.1, n_resamples=None, unvisited=1.0
    )
    assert NormalUCB(history="changes").interval.method == "normal"
    assert NormalUCB(history="changes").interval.history == "changes"
    settings = IntervalSettings(method="percentile", window=30, min_history=6, block_length=3)
    assert ucb_policy(settings).interval == settings
    assert ConfidenceLambda.from_settings(settings).settings == settings
    with pytest.raises(ValueError, match=r"alpha is 1 - confidence level .*confidence_level=0.9"):
        NormalUCB(alpha=0.9)
    with pytest.raises(ValueError, match=r"give alpha or confidence_level, not both"):
        NormalUCB(alpha=0.1, confidence_level=0.9)
    with pytest.raises(ValueError, match=r"method must be one of \('basic', 'percentile', "):
        BootstrapUCB(method="normal")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"NormalUCB needs method 'normal'; got 'basic'"):
        NormalUCB.from_settings(IntervalSettings())
