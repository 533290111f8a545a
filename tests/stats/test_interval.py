import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from stats_oracles import basic_interval, percentile_interval, studentized_interval

from rlci.stats import (
    BOOTSTRAP_METHODS,
    Interval,
    ResamplingPlan,
    auto_block_lengths,
    bootstrap_interval,
    draw_plan,
    normal_interval,
)

ORACLES = {
    "basic": basic_interval,
    "percentile": percentile_interval,
    "studentized": studentized_interval,
}


def _windows(seed, shape):
    """Dependent, skewed windows (random-walk drift plus exponential noise)."""
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.standard_normal(shape), axis=-1) * 0.3 + rng.exponential(1.0, shape)


# --------------------------------------------------------------------------- oracles


@pytest.mark.parametrize("method", BOOTSTRAP_METHODS)
@pytest.mark.parametrize(("n", "block_length", "n_resamples"), [(100, 5, 1000), (37, 3, 101)])
def test_agrees_with_loop_oracle_given_the_same_plan(method, n, block_length, n_resamples):
    windows = _windows(1, (7, n))  # 7 windows: the matmul path
    plan = draw_plan(n, block_length, n_resamples, rng=np.random.default_rng(2))
    ci = bootstrap_interval(windows, plan=plan, method=method, alpha=0.1)
    for k, q in enumerate(windows):
        low, high = ORACLES[method](q, plan.starts, block_length, 0.1)
        assert ci.low[k] == pytest.approx(low, rel=1e-11, abs=1e-11)
        assert ci.high[k] == pytest.approx(high, rel=1e-11, abs=1e-11)
        assert ci.center[k] == pytest.approx(q.mean(), rel=1e-13)


@pytest.mark.parametrize("method", BOOTSTRAP_METHODS)
def test_single_window_gather_path_agrees_with_oracle(method):
    q = _windows(3, 100)
    plan = draw_plan(100, 5, 1000, rng=np.random.default_rng(4))
    ci = bootstrap_interval(q, plan=plan, method=method)
    low, high = ORACLES[method](q, plan.starts, 5, 0.05)
    assert float(ci.low) == pytest.approx(low, rel=1e-11)
    assert float(ci.high) == pytest.approx(high, rel=1e-11)


def test_high_is_algorithm_1_get_upper_confidence():
    q = _windows(5, 100)
    plan = draw_plan(100, 5, 1000, rng=np.random.default_rng(6))
    t_star = np.sort([np.mean(np.concatenate([q[k : k + 5] for k in row])) for row in plan.starts])
    j = math.floor(1000 * 0.05 / 2 + (0.05 + 2) / 6)
    r = 1000 * 0.05 / 2 + (0.05 + 2) / 6 - j
    upper = 2 * q.mean() - ((1 - r) * t_star[j - 1] + r * t_star[j])
    assert float(bootstrap_interval(q, plan=plan).high) == pytest.approx(upper, rel=1e-12)


def test_plan_with_leading_axis_resamples_each_row_with_its_own_plan():
    windows = _windows(7, (3, 4, 50))
    plan = draw_plan(50, 4, 200, rng=np.random.default_rng(8), n_plans=3)
    ci = bootstrap_interval(windows, plan=plan)
    for r in range(3):
        own = ResamplingPlan(50, 4, plan.starts[r])
        expected = bootstrap_interval(windows[r], plan=own)
        np.testing.assert_allclose(ci.high[r], expected.high, rtol=1e-13)
        np.testing.assert_allclose(ci.low[r], expected.low, rtol=1e-13)


def test_normal_interval_closed_form():
    q = _windows(9, (2, 30))
    ci = normal_interval(q, alpha=0.1)
    half = 1.6448536269514722 * q.std(axis=-1, ddof=1) / math.sqrt(30)
    np.testing.assert_allclose(ci.high, q.mean(axis=-1) + half, rtol=1e-12)
    np.testing.assert_allclose(ci.low, q.mean(axis=-1) - half, rtol=1e-12)


# --------------------------------------------------------------------------- properties


@pytest.mark.parametrize("method", BOOTSTRAP_METHODS)
@pytest.mark.parametrize("value", [0.1, -3.7, 1e6])
def test_constant_window_gives_zero_width(method, value):
    with pytest.warns(RuntimeWarning, match=r"2 of 2 window\(s\) are constant"):
        ci = bootstrap_interval(np.full((2, 100), value), method=method, rng=0)
    assert np.array_equal(ci.low, ci.high)
    assert np.array_equal(ci.center, np.full(2, value))
    with pytest.warns(RuntimeWarning, match=r"1 of 1 window\(s\) are constant"):
        ci = normal_interval(np.full(100, value))
    assert float(ci.low) == float(ci.high) == value


@settings(max_examples=30, deadline=None)
@given(
    shift=st.floats(-1e4, 1e4),
    scale=st.floats(1e-3, 1e3) | st.floats(-1e3, -1e-3),
    method=st.sampled_from(BOOTSTRAP_METHODS),
)
def test_shift_and_scale_equivariance(shift, scale, method):
    q = _windows(10, (3, 60))
    plan = draw_plan(60, 4, 300, rng=np.random.default_rng(11))
    ci = bootstrap_interval(q, plan=plan, method=method)
    moved = bootstrap_interval(shift + scale * q, plan=plan, method=method)
    low, high = (ci.low, ci.high) if scale > 0 else (ci.high, ci.low)
    tol = 1e-9 * (abs(shift) + abs(scale) * np.abs(q).max())
    np.testing.assert_allclose(moved.low, shift + scale * low, rtol=0, atol=tol)
    np.testing.assert_allclose(moved.high, shift + scale * high, rtol=0, atol=tol)
    np.testing.assert_allclose(moved.center, shift + scale * ci.center, rtol=0, atol=tol)


@pytest.mark.parametrize("method", BOOTSTRAP_METHODS)
def test_batch_equals_row_by_row(method):
    windows = _windows(12, (2, 3, 80))
    plan = draw_plan(80, 4, 500, rng=np.random.default_rng(13))
    ci = bootstrap_interval(windows, plan=plan, method=method)
    assert ci.low.shape == ci.high.shape == ci.center.shape == (2, 3)
    for index in np.ndindex(2, 3):
        one = bootstrap_interval(windows[index], plan=plan, method=method)
        assert one.high.shape == ()
        assert ci.high[index] == pytest.approx(float(one.high), rel=1e-12)
        assert ci.low[index] == pytest.approx(float(one.low), rel=1e-12)


def test_many_windows_cross_chunk_boundaries_consistently():
    windows = _windows(14, (2100, 40))  # > 2 chunks of 1024 rows
    plan = draw_plan(40, 3, 100, rng=np.random.default_rng(15))
    ci = bootstrap_interval(windows, plan=plan)
    for k in (0, 1023, 1024, 2099):
        low, high = basic_interval(windows[k], plan.starts, 3, 0.05)
        assert ci.low[k] == pytest.approx(low, rel=1e-11)
        assert ci.high[k] == pytest.approx(high, rel=1e-11)


def test_same_seed_same_interval_and_generators_are_consumed():
    q = _windows(16, (4, 100))
    a = bootstrap_interval(q, rng=42)
    b = bootstrap_interval(q, rng=42)
    assert np.array_equal(a.high, b.high) and np.array_equal(a.low, b.low)
    gen = np.random.default_rng(42)
    c = bootstrap_interval(q, rng=gen)
    d = bootstrap_interval(q, rng=gen)
    assert np.array_equal(a.high, c.high)
    assert not np.array_equal(c.high, d.high)


def test_default_block_length_is_round_cube_root():
    q = _windows(17, 100)
    expected = bootstrap_interval(q, plan=draw_plan(100, 5, 1000, rng=np.random.default_rng(3)))
    assert float(bootstrap_interval(q, rng=3).high) == float(expected.high)
    tiny = _windows(18, 2)  # round(2^(1/3)) = 1
    expected = bootstrap_interval(tiny, plan=draw_plan(2, 1, 1000, rng=np.random.default_rng(3)))
    assert float(bootstrap_interval(tiny, rng=3).high) == float(expected.high)


def test_auto_groups_windows_by_block_length():
    rng = np.random.default_rng(19)
    white = rng.standard_normal((1, 200))
    persistent = np.cumsum(rng.standard_normal((1, 200)), axis=-1)
    windows = np.concatenate([white, persistent])
    lengths = auto_block_lengths(windows)
    assert lengths[0] < lengths[1]
    ci = bootstrap_interval(windows, block_length="auto", rng=20)
    gen = np.random.default_rng(20)  # groups in ascending l, one plan each
    for k in np.argsort(lengths):
        plan = draw_plan(200, int(lengths[k]), 1000, rng=gen)
        assert ci.high[k] == pytest.approx(float(bootstrap_interval(windows[k], plan=plan).high))


def test_result_is_a_frozen_float64_dataclass():
    ci = bootstrap_interval([1.0, 2.0, 4.0, 3.0, 5.0], rng=0)
    assert isinstance(ci, Interval)
    assert ci.low.dtype == ci.high.dtype == ci.center.dtype == np.float64
    assert float(ci.width) == float(ci.high) - float(ci.low)
    with pytest.raises(AttributeError):
        ci.low = ci.high  # type: ignore[misc]


def test_results_and_plans_compare_by_identity_without_raising():
    # A generated field-wise __eq__ would compare arrays and raise on their truth value.
    windows = _windows(21, (3, 40))
    first, second = normal_interval(windows), normal_interval(windows)
    assert first == first and first != second
    plan = draw_plan(40, 3, 30, rng=np.random.default_rng(0))
    assert plan == plan and plan != draw_plan(40, 3, 30, rng=np.random.default_rng(0))


def test_studentized_degenerate_resamples_are_refused_never_infinite_nor_nan():
    # Two block values only: many resamples pick one block M times and have sigma* = 0.
    q = np.array([0.0, 0.0, 1.0, 1.0])
    for method in ("basic", "percentile"):
        ci = bootstrap_interval(q, block_length=2, n_resamples=50, method=method, rng=0)
        assert np.isfinite([ci.low, ci.high]).all()
        assert ci.low <= ci.center <= ci.high
    with pytest.raises(ValueError, match=r"samples: the studentized bootstrap has no finite"):
        bootstrap_interval(q, block_length=2, n_resamples=50, method="studentized", rng=0)


# --------------------------------------------------------------------------- validation


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (
            {"samples": [1.0, np.nan, 2.0]},
            r"samples must be finite; got nan at index \(1,\) of shape \(3,\)",
        ),
        ({"samples": [1.0, np.inf, 2.0]}, r"samples must be finite; got inf at index \(1,\)"),
        ({"samples": [1.0]}, r"at least 2 samples .* got shape \(1,\)"),
        ({"samples": 3.0}, r"at least 2 samples .* got shape \(\)"),
        ({"samples": np.zeros((3, 0))}, r"at least 2 samples .* got shape \(3, 0\)"),
        ({"alpha": 0.0}, r"alpha must be in \(0, 0.5\] .*; got 0.0"),
        ({"alpha": 1.0}, r"alpha must be in \(0, 0.5\] .*; got 1.0"),
        ({"alpha": float("nan")}, r"alpha must be a finite .*; got nan"),
        ({"alpha": -0.5}, r"alpha must be in \(0, 0.5\] .*; got -0.5"),
        ({"block_length": 0}, r"block_length must be in \[1, n=10\]; got 0"),
        ({"block_length": 11}, r"block_length must be in \[1, n=10\]; got 11"),
        ({"block_length": 2.5}, r"block_length must be an integer, 'auto' or None; got float 2.5"),
        ({"block_length": "long"}, r"block_length must be an int, 'auto' or None; got 'long'"),
        ({"n_resamples": 26}, r"n_resamples must be at least 27 for alpha=0.05.* got 26"),
        ({"n_resamples": 200, "alpha": 0.001}, r"at least 1333 for alpha=0.001.* got 200"),
        ({"method": "bca"}, r"method must be one of \('basic', .*\); got 'bca'"),
        ({"plan": "plan"}, r"plan must be a ResamplingPlan; got str"),
        ({"rng": -1}, r"rng must be a non-negative integer seed; got -1"),
        ({"rng": "seed"}, r"rng must be None, an int seed"),
        ({"n_resamples": 100.0}, r"n_resamples must be an integer; got float 100.0"),
        ({"alpha": "0.05"}, r"alpha must be a real number; got str '0.05'"),
        ({"samples": [["a", "b"]]}, r"samples must be an array of real numbers"),
    ],
)
def test_validation(kwargs, match):
    arguments = {"samples": np.arange(10.0)} | kwargs
    type_errors = ("an integer", "real number", "got str", "None, an int", "array of")
    error = TypeError if any(text in match for text in type_errors) else ValueError
    with pytest.raises(error, match=match):
        bootstrap_interval(**arguments)


@pytest.mark.parametrize(
    ("plan_kwargs", "samples_shape", "extra", "match"),
    [
        ((20, 2, 100), (3, 10), {}, r"plan is for windows of n=20; samples have n=10"),
        ((10, 2, 100), (3, 10), {"block_length": 3}, r"must be None or the plan's 2.* got 3"),
        ((10, 2, 20), (3, 10), {}, r"n_resamples must be at least 27 .* got 20"),
    ],
)
def test_plan_validation(plan_kwargs, samples_shape, extra, match):
    plan = draw_plan(*plan_kwargs, rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match=match):
        bootstrap_interval(np.ones(samples_shape), plan=plan, **extra)


def test_plan_leading_axis_must_match_samples():
    plan = draw_plan(10, 2, 100, rng=np.random.default_rng(0), n_plans=4)
    with pytest.raises(ValueError, match=r"leading axis of 4 needs samples of shape \(4, ..., n\)"):
        bootstrap_interval(np.ones((3, 10)), plan=plan)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"samples": [1.0, np.nan]}, ValueError, r"samples must be finite"),
        ({"samples": [1.0]}, ValueError, r"at least 2 samples"),
        ({"alpha": 1.5}, ValueError, r"alpha must be in \(0, 0.5\] .*; got 1.5"),
        ({"alpha": "0.05"}, TypeError, r"alpha must be a real number; got str '0.05'"),
    ],
)
def test_normal_validation(kwargs, error, match):
    with pytest.raises(error, match=match):
        normal_interval(**({"samples": np.arange(5.0)} | kwargs))


@pytest.mark.parametrize("scale", [1e-300, 1e300])
@pytest.mark.parametrize("method", [*BOOTSTRAP_METHODS, "normal"])
def test_extreme_magnitudes_neither_overflow_nor_underflow(scale, method):
    q = _windows(21, (2, 100))

    def interval(x):
        if method == "normal":
            return normal_interval(x)
        return bootstrap_interval(x, method=method, rng=5)

    small, big = interval(q), interval(q * scale)  # RuntimeWarnings are errors here
    np.testing.assert_allclose(big.low / scale, small.low, rtol=1e-12)
    np.testing.assert_allclose(big.high / scale, small.high, rtol=1e-12)


@pytest.mark.parametrize(
    ("args", "kwargs", "error", "match"),
    [
        ((10, 20, 100), {}, ValueError, r"block_length must be in \[1, n=10\]; got 20"),
        ((10, 0, 100), {}, ValueError, r"block_length must be an integer in \[1, inf\); got 0"),
        ((10, 2.0, 100), {}, TypeError, r"block_length must be an integer; got float 2.0"),
        ((0, 1, 100), {}, ValueError, r"n must be an integer in \[2, inf\); got 0"),
        ((10, 2, 0), {}, ValueError, r"n_resamples must be an integer in \[1, inf\); got 0"),
        ((10, 2, 100), {"rng": 0}, TypeError, r"rng must be a numpy.random.Generator; got int 0"),
        ((10, 2, 100), {"n_plans": 0}, ValueError, r"n_plans must be an integer in \[1, inf\)"),
    ],
)
def test_draw_plan_validation(args, kwargs, error, match):
    arguments = {"rng": np.random.default_rng(0)} | kwargs
    with pytest.raises(error, match=match):
        draw_plan(*args, **arguments)
