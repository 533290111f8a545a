"""Extreme values and degenerate settings: finite data never give NaN, overflow or a crash.

RuntimeWarnings are errors in the test configuration, so every call below also proves that
no overflow or invalid operation happened on the way.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from stats_oracles import ar1

from rlci.stats import (
    BOOTSTRAP_METHODS,
    GlobalWindowEstimator,
    SparseWeightEstimator,
    auto_block_lengths,
    bootstrap_interval,
    draw_plan,
    normal_interval,
    optimal_block_length,
)

FLOAT_MAX = np.finfo(np.float64).max
NEAR_MAX = np.array([1e308, 1e308, 1e308, 1.7e308])


def _assert_sound(interval, finite=True):
    """No NaN anywhere; bounds finite (if asked) and around the centre."""
    low, high, center = (np.asarray(a) for a in (interval.low, interval.high, interval.center))
    assert not (np.isnan(low).any() or np.isnan(high).any() or np.isnan(center).any())
    assert np.isfinite(center).all()
    if finite:
        assert np.isfinite(low).all() and np.isfinite(high).all()
    assert (low <= high).all()


@pytest.mark.parametrize("method", ["basic", "percentile"])
def test_values_near_the_float_maximum(method):
    ci = bootstrap_interval(NEAR_MAX, method=method, block_length=1, rng=0)
    _assert_sound(ci)
    assert float(ci.center) == pytest.approx(1.175e308, rel=1e-15)
    assert float(ci.low) <= float(ci.center) <= float(ci.high)
    if method == "percentile":  # quantiles of resample means stay within the data
        assert 1e308 <= float(ci.low) <= float(ci.high) <= 1.7e308


def test_studentized_near_the_float_maximum_is_never_nan_nor_infinite():
    # Ties make many resamples degenerate (sigma* = 0): an infinite end is refused by name.
    with pytest.raises(ValueError, match="studentized bootstrap has no finite bound"):
        bootstrap_interval(NEAR_MAX, method="studentized", block_length=1, rng=0)


def test_normal_near_the_float_maximum():
    ci = normal_interval(NEAR_MAX)
    _assert_sound(ci)
    assert float(ci.center) == pytest.approx(1.175e308, rel=1e-15)


def test_endpoints_beyond_the_float_range_are_clamped():
    y = np.array([1.7e308, -1.7e308] * 10)
    for method in ("basic", "percentile"):
        ci = bootstrap_interval(y, method=method, block_length=1, rng=1)
        _assert_sound(ci)
        assert -FLOAT_MAX <= float(ci.low) <= float(ci.high) <= FLOAT_MAX
    _assert_sound(normal_interval(y))


@pytest.mark.filterwarnings("ignore:samples.*constant:RuntimeWarning")
@settings(max_examples=40, deadline=None)
@given(
    values=st.lists(
        st.floats(min_value=-FLOAT_MAX, max_value=FLOAT_MAX, allow_nan=False),
        min_size=4,
        max_size=30,
    ),
    method=st.sampled_from(BOOTSTRAP_METHODS),
)
def test_any_finite_input_gives_no_nan(values, method):
    try:
        ci = bootstrap_interval(values, method=method, n_resamples=99, rng=2)
    except ValueError as err:  # a degenerate studentized window, refused by name
        assert method == "studentized" and "no finite bound" in str(err)
    else:
        _assert_sound(ci)
    _assert_sound(normal_interval(values))


@pytest.mark.parametrize("scale", [1e-300, 1e-170, 1e100, 1e160, 1e300])
def test_auto_block_length_is_scale_free(scale):
    y = ar1(np.random.default_rng(3), 4, 400, 0.8)
    lengths = auto_block_lengths(y)
    assert (lengths > 1).all()  # strongly dependent: the rule picks long blocks
    np.testing.assert_array_equal(auto_block_lengths(scale * y), lengths)
    np.testing.assert_allclose(optimal_block_length(scale * y), optimal_block_length(y))
    ci = bootstrap_interval(scale * y, method="studentized", block_length="auto", rng=0)
    _assert_sound(ci)


@pytest.mark.parametrize("method", BOOTSTRAP_METHODS)
def test_block_lengths_leaving_one_block_are_refused(method):
    y = ar1(np.random.default_rng(4), 1, 200, 0.5)[0]
    for length in (101, 199, 200):
        with pytest.raises(ValueError, match=r"leaves fewer than two blocks .* n // 2 = 100"):
            bootstrap_interval(y, block_length=length, method=method, rng=0)
    ci = bootstrap_interval(y, block_length=100, method=method, rng=0)
    _assert_sound(ci)
    assert float(ci.width) > 0.0


def test_block_length_beyond_the_window_names_both_limits():
    with pytest.raises(ValueError, match=r"must be in \[1, n=10\]; got 11 .* n // 2 = 5"):
        bootstrap_interval(np.arange(10.0), block_length=11)


def test_draw_plan_refuses_one_block():
    with pytest.raises(ValueError, match=r"block_length=6 leaves fewer than two blocks"):
        draw_plan(10, 6, 100, rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match=r"n must be an integer in \[2, inf\); got 1"):
        draw_plan(1, 1, 100, rng=np.random.default_rng(0))


@pytest.mark.parametrize("cls", [GlobalWindowEstimator, SparseWeightEstimator])
def test_estimators_refuse_one_block_histories(cls):
    with pytest.raises(ValueError, match=r"integer in \[1, min_history // 2 = 5\]"):
        cls(1, 2, min_history=10, block_length=6)
    cls(1, 2, min_history=10, block_length=5)


@pytest.mark.parametrize(
    ("samples", "error", "match"),
    [
        ([10**400, 1, 2], ValueError, r"samples holds an integer too large for a float"),
        ([1 + 2j, 3, 4], TypeError, r"samples must be real, not complex"),
        (np.array([1 + 2j, 3, 4]), TypeError, r"samples must be real, not complex"),
    ],
)
def test_normal_interval_refuses_huge_integers_and_complex(samples, error, match):
    with pytest.raises(error, match=match):
        normal_interval(samples)
    with pytest.raises(error, match=match):
        bootstrap_interval(samples, rng=0)


def _extreme_values(rng, size):
    return rng.choice([-1.0, 1.0], size) * rng.uniform(0.5e308, 1.7e308, size)


@pytest.mark.parametrize("method", ["basic", "percentile", "studentized", "normal"])
@pytest.mark.parametrize("width_refresh", [1, 3])
def test_sparse_estimator_with_extreme_histories(method, width_refresh):
    rng = np.random.default_rng(5)
    est = SparseWeightEstimator(
        2, 3, window=30, min_history=5, n_resamples=100, method=method,
        width_refresh=width_refresh, unvisited=1e308, rng=6,
    )  # fmt: skip
    for _ in range(40):
        est.record([0, 0, 1], [0, 1, 2], _extreme_values(rng, 3))
        ci = est.interval(np.array([[0, 1, 2], [0, 1, 2]]))
        _assert_sound(ci, finite=method != "studentized")


@pytest.mark.parametrize("method", ["basic", "percentile", "studentized", "normal"])
def test_global_estimator_with_extreme_weights(method):
    rng = np.random.default_rng(7)
    est = GlobalWindowEstimator(
        1, 2, window=30, min_history=5, n_resamples=100, method=method, unvisited=1e308, rng=8
    )
    phi = np.array([[[1.0, 0.0], [0.0, 1.0]]])
    for _ in range(40):
        est.push(_extreme_values(rng, 2)[None, :])
        _assert_sound(est.interval(phi), finite=method != "studentized")


def test_global_estimator_with_no_queries():
    est = GlobalWindowEstimator(2, 3, min_history=2, rng=0)
    empty = est.interval(np.zeros((2, 0, 3)))
    assert empty.low.shape == empty.high.shape == empty.center.shape == (2, 0)
    for _ in range(5):
        est.push(np.ones((2, 3)))
    assert est.upper(np.zeros((2, 0, 3))).shape == (2, 0)


@pytest.mark.parametrize("method", ["basic", "percentile", "normal"])
def test_global_estimator_when_q_itself_overflows(method):
    # theta . phi of finite weights and features beyond the float range: the bounds are
    # computed in scaled units and clamped to the largest finite float, never inf or NaN.
    rng = np.random.default_rng(9)
    est = GlobalWindowEstimator(1, 2, window=30, min_history=5, n_resamples=100, method=method)
    phi = np.array([[[1.5, 1.5]]])
    for _ in range(30):
        est.push(rng.uniform(1.0e308, 1.7e308, (1, 2)))
    ci = est.interval(phi)
    _assert_sound(ci)
    assert float(ci.low[0, 0]) == float(ci.high[0, 0]) == float(ci.center[0, 0]) == FLOAT_MAX
