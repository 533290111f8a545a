import math

import numpy as np
import pytest
from stats_oracles import algorithm1_quantile

from rlci.stats import min_resamples
from rlci.stats._quantile import quantile_position, quantile_rule, select_quantiles


@pytest.mark.parametrize("alpha", [0.01, 0.05, 0.1, 0.32, 0.9])
@pytest.mark.parametrize("n_resamples", [27, 100, 999, 1000])
def test_rule_is_numpy_median_unbiased_type_8(alpha, n_resamples):
    n_resamples = max(n_resamples, min_resamples(alpha))
    values = np.random.default_rng(n_resamples).standard_normal((3, n_resamples))
    low, high = select_quantiles(values.copy(), quantile_rule(n_resamples, alpha))
    expected = np.quantile(values, [alpha / 2, 1 - alpha / 2], axis=-1, method="median_unbiased")
    np.testing.assert_allclose(low, expected[0], rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(high, expected[1], rtol=1e-13, atol=1e-13)


def test_rule_is_algorithm_1_line_9():
    # beta = alpha/2 and m = (beta+1)/3 = (alpha+2)/6: B=1000, alpha=0.05 -> j=25, r=0.341666..
    rule = quantile_rule(1000, 0.05)
    assert rule.lower_index == 24  # 0-based j - 1
    assert rule.lower_weight == pytest.approx(0.025 * 1000 + 2.05 / 6 - 25)
    values = list(np.random.default_rng(0).permutation(1000).astype(float))
    low, _ = select_quantiles(np.array([values]), rule)
    assert low[0] == pytest.approx(algorithm1_quantile(sorted(values), 0.025), rel=1e-15)
    assert low[0] == pytest.approx(24 + (0.025 * 1000 + 2.05 / 6 - 25))


def test_positions_are_symmetric():
    for n_resamples in (27, 50, 1000):
        for alpha in (0.05, 0.2):
            total = quantile_position(n_resamples, alpha / 2) + quantile_position(
                n_resamples, 1 - alpha / 2
            )
            assert total == pytest.approx(n_resamples + 1)


@pytest.mark.parametrize("alpha", [0.001, 0.01, 0.05, 0.1, 0.5, 0.99])
def test_min_resamples_is_the_edge_where_j_reaches_1(alpha):
    b = min_resamples(alpha)
    assert math.floor(quantile_position(b, alpha / 2)) >= 1
    assert b == 1 or math.floor(quantile_position(b - 1, alpha / 2)) < 1
    assert quantile_position(b, 1 - alpha / 2) <= b + 1e-9  # == b up to rounding


def test_min_resamples_for_alpha_005_is_27():
    assert min_resamples(0.05) == 27


@pytest.mark.parametrize("alpha", [0.01, 0.05, 0.5])
def test_rule_refuses_too_few_resamples_instead_of_taking_the_maximum(alpha):
    # One resample short of min_resamples, j = 0: index j - 1 = -1 would be T_(B).
    too_few = min_resamples(alpha) - 1
    with pytest.raises(ValueError, match=rf"n_resamples={too_few}\b.*position"):
        quantile_rule(too_few, alpha)


def test_edge_where_positions_hit_1_and_b_uses_min_and_max():
    # alpha = 0.4, beta = 0.2, B = 3: x(0.2) = 0.6 + 0.4 = 1 and x(0.8) = 2.4 + 0.6 = 3 = B.
    assert min_resamples(0.4) == 3
    values = np.array([[5.0, -1.0, 2.0], [0.0, 0.0, 1.0]])
    low, high = select_quantiles(values.copy(), quantile_rule(3, 0.4))
    np.testing.assert_allclose(low, [-1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(high, [5.0, 1.0], atol=1e-12)


def test_infinite_values_never_give_nan():
    values = np.full((2, 30), -np.inf)
    values[1, 10:] = np.inf
    low, high = select_quantiles(values.copy(), quantile_rule(30, 0.05))
    assert not np.isnan(low).any() and not np.isnan(high).any()
    assert low[0] == -np.inf and high[1] == np.inf
