import math

import numpy as np
import pytest

from rlci.stats import TRACE_METHODS, ValueTrace, bootstrap_interval, normal_interval


def _stream(seed, steps, shape):
    """A drifting, autocorrelated stream of value estimates, step on the first axis."""
    rng = np.random.default_rng(seed)
    return 1.0 + np.cumsum(rng.standard_normal((steps, *shape)), axis=0) * 0.1


def _child(seed, run):
    """Run ``run``'s stream: child ``run`` spawned from the seed."""
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(run + 1)[run])


@pytest.mark.parametrize("steps", [30, 50, 137])  # partial, exactly full, wrapped around
@pytest.mark.parametrize("method", ["basic", "percentile", "studentized"])
def test_interval_is_bootstrap_interval_on_the_last_window(steps, method):
    stream = _stream(1, steps, (3,))
    trace = ValueTrace(50, 3, method=method, n_resamples=200, rng=7)
    for q_t in stream:
        trace.push(q_t)
    window = np.ascontiguousarray(stream[-50:].T)  # (K, n), oldest first
    np.testing.assert_array_equal(trace.values(), window)
    expected = bootstrap_interval(window, method=method, n_resamples=200, rng=_child(7, 0))
    ci = trace.interval()
    np.testing.assert_array_equal(ci.low, expected.low)
    np.testing.assert_array_equal(ci.high, expected.high)
    np.testing.assert_array_equal(ci.center, expected.center)
    assert trace.n_samples == min(steps, 50)
    assert trace.n_pushes == steps


def test_each_run_has_its_own_stream_and_run_zero_equals_a_single_trace():
    stream = _stream(2, 120, (4, 2))  # R = 4 runs, K = 2 queries
    batch = ValueTrace(40, 2, n_runs=4, n_resamples=100, rng=3)
    single = ValueTrace(40, 2, n_resamples=100, rng=3)
    for q_t in stream:
        batch.push(q_t)
        single.push(q_t[0])
    ci = batch.interval()
    assert ci.low.shape == (4, 2)
    for run in range(4):
        window = np.ascontiguousarray(stream[-40:, run].T)
        expected = bootstrap_interval(window, n_resamples=100, rng=_child(3, run))
        np.testing.assert_array_equal(ci.low[run], expected.low)
        np.testing.assert_array_equal(ci.high[run], expected.high)
    alone = single.interval()
    np.testing.assert_array_equal(alone.low, ci.low[0])
    np.testing.assert_array_equal(alone.high, ci.high[0])


def test_a_generator_rng_spawns_the_run_streams():
    stream = _stream(3, 30, (2, 1))
    from_generator = ValueTrace(20, 1, n_runs=2, n_resamples=100, rng=np.random.default_rng(5))
    for q_t in stream:
        from_generator.push(q_t)
    children = np.random.default_rng(5).spawn(2)
    ci = from_generator.interval()
    for run in range(2):
        expected = bootstrap_interval(
            np.ascontiguousarray(stream[-20:, run].T), n_resamples=100, rng=children[run]
        )
        np.testing.assert_array_equal(ci.high[run], expected.high)


def test_each_call_draws_a_fresh_plan():
    trace = ValueTrace(30, 1, n_resamples=100, rng=0)
    for q_t in _stream(4, 30, (1,)):
        trace.push(q_t)
    first, second = trace.interval(), trace.interval()
    assert float(first.high[0]) != float(second.high[0])
    assert float(first.center[0]) == float(second.center[0])


def test_normal_method_is_the_normal_interval_of_the_window():
    stream = _stream(5, 70, (3,))
    trace = ValueTrace(25, 3, method="normal", alpha=0.1)
    for q_t in stream:
        trace.push(q_t)
    expected = normal_interval(np.ascontiguousarray(stream[-25:].T), alpha=0.1)
    np.testing.assert_array_equal(trace.interval().low, expected.low)
    np.testing.assert_array_equal(trace.interval().high, expected.high)


@pytest.mark.parametrize(
    ("unvisited", "half_width"), [("inf", math.inf), ("value", 0.0), (2.5, 2.5)]
)
def test_too_little_history_gives_the_unvisited_interval(unvisited, half_width):
    trace = ValueTrace(100, 2, min_history=5, unvisited=unvisited, rng=0)
    ci = trace.interval()  # no push yet: centred at 0
    np.testing.assert_array_equal(ci.center, [0.0, 0.0])
    np.testing.assert_array_equal(ci.high, [half_width, half_width])
    np.testing.assert_array_equal(ci.low, [-half_width, -half_width])
    for q_t in ([1.0, 4.0], [3.0, 4.0], [2.0, 4.0], [6.0, 4.0]):
        trace.push(q_t)
    ci = trace.interval()  # 4 < min_history = 5 values: around their mean
    np.testing.assert_array_equal(ci.center, [3.0, 4.0])
    np.testing.assert_array_equal(ci.high - ci.center, [half_width, half_width])
    trace.push([0.0, 4.0])
    ci = trace.interval()  # 5 values: the bootstrap; a constant window has zero width
    assert np.isfinite(ci.high).all()
    assert float(ci.low[1]) == float(ci.high[1]) == 4.0


def test_default_min_history_is_ten_or_the_window():
    assert ValueTrace(100, 1).min_history == 10
    assert ValueTrace(4, 1).min_history == 4


def test_upper_is_the_high_end():
    stream = _stream(6, 60, (2,))
    a, b = ValueTrace(30, 2, rng=9), ValueTrace(30, 2, rng=9)
    for q_t in stream:
        a.push(q_t)
        b.push(q_t)
    np.testing.assert_array_equal(a.upper(), b.interval().high)


def test_values_are_a_copy_in_time_order():
    trace = ValueTrace(3, 1)
    for value in (1.0, 2.0, 3.0, 4.0, 5.0):
        trace.push([value])
    window = trace.values()
    np.testing.assert_array_equal(window, [[3.0, 4.0, 5.0]])
    window[0, 0] = -1.0
    np.testing.assert_array_equal(trace.values(), [[3.0, 4.0, 5.0]])


def test_methods_constant():
    assert TRACE_METHODS == ("basic", "percentile", "studentized", "normal")


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"window": 1}, ValueError, r"window must be an integer in \[2, inf\); got 1"),
        ({"window": 10.0}, TypeError, r"window must be an integer; got float"),
        ({"n_queries": 0}, ValueError, r"n_queries must be an integer in \[1, inf\); got 0"),
        ({"n_runs": 0}, ValueError, r"n_runs must be an integer in \[1, inf\); got 0"),
        ({"n_runs": "2"}, TypeError, r"n_runs must be an integer; got str"),
        ({"alpha": 1.0}, ValueError, r"alpha must be in \(0, 0.5\] \(1 - confidence level"),
        ({"alpha": 0.9}, ValueError, r"got 0.9: did you mean confidence_level=0.9\?"),
        ({"method": "bca"}, ValueError, r"method must be one of \('basic', 'percentile'"),
        ({"n_resamples": 5}, ValueError, r"n_resamples must be at least 27 for alpha=0.05 .*5"),
        ({"min_history": 1}, ValueError, r"min_history must be an integer in \[2, inf\); got 1"),
        ({"min_history": 21}, ValueError, r"min_history must be in \[2, window=20\]; got 21"),
        ({"block_length": 6}, ValueError, r"an integer in \[1, min_history // 2 = 5\] .*got 6"),
        ({"block_length": 0}, ValueError, r"an integer in \[1, min_history // 2 = 5\] .*got 0"),
        ({"block_length": 2.0}, TypeError, r"block_length must be an integer, 'auto' or None"),
        ({"block_length": "paper"}, ValueError, r"block_length must be an int, 'auto' or None"),
        ({"unvisited": -1.0}, ValueError, r"unvisited must be 'inf', 'value' or a float >= 0"),
        ({"unvisited": "nan"}, ValueError, r"unvisited must be 'inf', .* got 'nan'"),
        ({"unvisited": True}, TypeError, r"unvisited must be 'inf', 'value' or a float >= 0"),
        ({"unvisited": None}, TypeError, r"unvisited must be 'inf', 'value' or a float >= 0"),
        ({"rng": 1.5}, TypeError, r"rng must be None, an int or a numpy SeedSequence"),
    ],
)
def test_constructor_validation(kwargs, error, match):
    arguments = {"window": 20, "n_queries": 3} | kwargs
    with pytest.raises(error, match=match):
        ValueTrace(**arguments)


@pytest.mark.parametrize(
    ("n_runs", "q", "error", "match"),
    [
        (None, [1.0, 2.0], ValueError, r"q must have shape \(3,\) .* got \(2,\)"),
        (2, [1.0, 2.0, 3.0], ValueError, r"q must have shape \(2, 3\) .* got \(3,\)"),
        (None, [1.0, np.nan, 2.0], ValueError, r"q must be finite; got nan"),
        (None, ["a", "b", "c"], TypeError, r"q must be an array of real numbers"),
        (None, [1j, 0.0, 0.0], TypeError, r"q must be real, not complex"),
    ],
)
def test_push_validation(n_runs, q, error, match):
    trace = ValueTrace(20, 3, n_runs=n_runs)
    with pytest.raises(error, match=match):
        trace.push(q)
    assert trace.n_pushes == 0  # a refused push changes nothing
