"""Finite input gives finite output or a named ValueError, over the whole float range and
for alpha down to the smallest positive float (issue 21, defects 5 and 6)."""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rlci import stats
from rlci.stats._quantile import normal_critical_value

FLOAT_MAX = float(np.finfo(np.float64).max)
TINY_ALPHAS = [5e-324, 1e-320, 1e-300, 1e-100]
AGGREGATES = [
    stats.aggregate_mean,
    stats.aggregate_median,
    stats.aggregate_iqm,
    stats.aggregate_optimality_gap,
]


@pytest.mark.parametrize("aggregate", AGGREGATES, ids=lambda f: f.__name__)
@pytest.mark.parametrize(
    "scores",
    [np.r_[np.arange(29.0), 9e307], np.full(30, FLOAT_MAX), np.r_[np.full(15, -FLOAT_MAX), 1.0]],
    ids=["one-huge", "all-max", "all-minus-max"],
)
def test_aggregates_of_huge_finite_scores_are_finite(aggregate, scores):
    result = aggregate(scores.reshape(-1, 1), n_resamples=200, rng=1)
    values = [result.estimate, result.low, result.high]
    assert all(np.isfinite(v).all() for v in values), result
    assert result.low <= result.estimate <= result.high


def test_the_critical_value_is_finite_down_to_the_smallest_float():
    assert normal_critical_value(0.05) == 1.959963984540054 - 4.440892098500626e-16
    assert normal_critical_value(1e-300) == pytest.approx(37.0657878807721, rel=1e-12)
    assert normal_critical_value(5e-324) == pytest.approx(38.4854083355673, rel=1e-12)
    z = [normal_critical_value(a) for a in np.logspace(-323, -0.31, 400)]
    assert all(math.isfinite(v) for v in z) and z == sorted(z, reverse=True)
    with pytest.raises(ValueError, match=r"alpha must be in \(0, 1\); got 0.0"):
        normal_critical_value(0.0)


@pytest.mark.parametrize("alpha", TINY_ALPHAS)
def test_tiny_alpha_is_a_finite_interval_or_a_named_refusal(alpha):
    x = np.random.default_rng(0).standard_normal(100)
    half = normal_critical_value(alpha) * np.std(x, ddof=1) / math.sqrt(x.size)
    normal, hac = stats.normal_interval(x, alpha=alpha), stats.hac_interval(x, alpha=alpha)
    assert float(normal.high - normal.center) == pytest.approx(half, rel=1e-12)
    assert np.isfinite([hac.low, hac.high]).all() and hac.high - hac.center > 0.5 * half
    with pytest.raises(ValueError, match=r"alpha=.* is too small to resample"):
        stats.bootstrap_interval(x, alpha=alpha, rng=1)
    with pytest.raises(ValueError, match=r"alpha must be in \[1e-12, 1 - 1e-12\] for the ideal"):
        stats.bootstrap_interval(x, alpha=alpha, n_resamples=None)
    with pytest.raises(ValueError, match=r"alpha=.* is too small to resample"):
        stats.aggregate_mean(x.reshape(-1, 1), alpha=alpha, rng=1)
    with pytest.raises(ValueError, match=r"alpha must be in \[1e-12"):
        stats.fixed_b_interval(x, alpha=alpha)
    assert stats.min_resamples(alpha) > 10**90  # an exact int, never ZeroDivisionError


def _check(call) -> None:
    """``call()`` returns finite endpoints or raises a ValueError that names its input."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            warnings.filterwarnings("ignore", "samples:.*constant", RuntimeWarning)
            result = call()
    except ValueError as err:
        assert re.search(r"alpha|n_resamples|block_length|samples|scores", str(err)), err
        return
    values = [getattr(result, name) for name in ("low", "high") if hasattr(result, name)]
    values += [getattr(result, name) for name in ("estimate",) if hasattr(result, name)]
    assert all(np.isfinite(v).all() for v in values), result


_MAGNITUDE = st.integers(min_value=-300, max_value=300)
_ALPHA = st.one_of(
    st.floats(min_value=1e-300, max_value=0.5),
    st.integers(min_value=-300, max_value=-1).map(lambda e: 10.0**e),
)


@st.composite
def _series(draw, min_size: int = 8, max_size: int = 40) -> np.ndarray:
    """Finite values spread over up to 600 orders of magnitude, signs mixed."""
    n = draw(st.integers(min_value=min_size, max_value=max_size))
    seed = draw(st.integers(min_value=0, max_value=2**32 - 1))
    rng = np.random.default_rng(seed)
    low, high = sorted((draw(_MAGNITUDE), draw(_MAGNITUDE)))
    exponents = rng.uniform(low, high, n)
    values = rng.choice([-1.0, 1.0], n) * 10.0**exponents
    return np.clip(values, -FLOAT_MAX, FLOAT_MAX)


_FAST = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@_FAST
@given(x=_series(), alpha=_ALPHA)
def test_closed_form_intervals_are_finite_or_refused(x, alpha):
    _check(lambda: stats.normal_interval(x, alpha=alpha))
    _check(lambda: stats.hac_interval(x, alpha=alpha))


@_FAST
@given(x=_series(), alpha=_ALPHA, method=st.sampled_from(["basic", "percentile", "studentized"]))
def test_the_bootstrap_is_finite_or_refused(x, alpha, method):
    _check(lambda: stats.bootstrap_interval(x, alpha=alpha, n_resamples=200, method=method, rng=0))


@settings(max_examples=15, deadline=None)
@given(x=_series(), alpha=_ALPHA)
def test_the_ideal_bootstrap_is_finite_or_refused(x, alpha):
    _check(lambda: stats.bootstrap_interval(x, alpha=alpha, n_resamples=None))


@settings(max_examples=4, deadline=None)
@given(x=_series(max_size=20), alpha=st.sampled_from([1e-300, 1e-13, 0.05]))
def test_fixed_b_is_finite_or_refused(x, alpha):
    _check(lambda: stats.fixed_b_interval(x, alpha=alpha))


@_FAST
@given(
    x=_series(),
    alpha=_ALPHA,
    aggregate=st.sampled_from(AGGREGATES),
)
def test_aggregates_are_finite_or_refused(x, alpha, aggregate):
    _check(lambda: aggregate(x.reshape(-1, 1), alpha=alpha, n_resamples=100, rng=0))


def test_bad_sizes_and_complex_weights_are_named():
    with pytest.raises(ValueError, match=r"n must be a positive window length; got -1"):
        stats.paper_block_length(-1)
    with pytest.raises(TypeError, match=r"n must be an integer window length; got float"):
        stats.paper_block_length(2.5)
    with pytest.raises(ValueError, match=r"scores is empty .* got shape \(0, 5, 3\)"):
        stats.aggregate_iqm(np.empty((0, 5, 3)), rng=1)
    estimator = stats.GlobalWindowEstimator(n_runs=1, n_weights=2, window=10, rng=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ComplexWarning: refused before the conversion
        with pytest.raises(TypeError, match=r"theta must be real weights; got complex128"):
            estimator.push(np.array([[1 + 2j, 1.0]]))
