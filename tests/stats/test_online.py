import inspect

import numpy as np
import pytest

from rlci.stats import (
    GlobalWindowEstimator,
    SparseWeightEstimator,
    bootstrap_interval,
    draw_plan,
    normal_interval,
)


def _run_generators(seed, n_runs):
    return [np.random.default_rng(c) for c in np.random.SeedSequence(seed).spawn(n_runs)]


# --------------------------------------------------------------------------- global (4.1)


def _pushed(estimator, thetas):
    for theta in thetas:
        estimator.push(theta)
    return estimator


def test_global_window_is_phi_times_last_w_weights_in_time_order():
    rng = np.random.default_rng(0)
    thetas = rng.standard_normal((130, 2, 6))  # wraps the ring of w = 50
    phi = rng.random((2, 3, 6))
    est = _pushed(GlobalWindowEstimator(2, 6, window=50, rng=7), thetas)
    ci = est.interval(phi)
    gens = _run_generators(7, 2)
    for r in range(2):
        q = np.einsum("kd,td->kt", phi[r], thetas[-50:, r])  # (K, 50), oldest first
        plan = draw_plan(50, 4, 1000, rng=gens[r])  # round(50^(1/3)) = 4
        expected = bootstrap_interval(q, plan=plan)
        np.testing.assert_allclose(ci.high[r], expected.high, rtol=1e-10)
        np.testing.assert_allclose(ci.low[r], expected.low, rtol=1e-10)
        np.testing.assert_allclose(ci.center[r], q.mean(axis=-1), rtol=1e-12)
    np.testing.assert_array_equal(est.upper(phi).shape, (2, 3))


def test_global_partial_window_uses_the_rule_for_its_length():
    rng = np.random.default_rng(1)
    thetas = rng.standard_normal((27, 1, 4))
    phi = rng.random((1, 2, 4))
    ci = _pushed(GlobalWindowEstimator(1, 4, rng=3), thetas).interval(phi)
    q = np.einsum("kd,td->kt", phi[0], thetas[:, 0])
    plan = draw_plan(27, 3, 1000, rng=_run_generators(3, 1)[0])
    np.testing.assert_allclose(ci.high[0], bootstrap_interval(q, plan=plan).high, rtol=1e-10)


def test_global_before_min_history_is_unvisited():
    phi = np.ones((2, 1, 3))
    est = GlobalWindowEstimator(2, 3, min_history=5, rng=0)
    assert np.all(est.upper(phi) == np.inf) and np.all(est.interval(phi).low == -np.inf)
    est = GlobalWindowEstimator(2, 3, min_history=5, unvisited=0.5, rng=0)
    est.push(np.ones((2, 3)))
    ci = est.interval(phi)
    np.testing.assert_allclose(ci.center, 3.0)
    np.testing.assert_allclose(ci.high, 3.5)


@pytest.mark.parametrize("method", ["basic", "studentized", "normal"])
def test_global_run_results_do_not_depend_on_other_runs(method):
    rng = np.random.default_rng(2)
    thetas = rng.standard_normal((120, 5, 4))
    phi = rng.random((5, 3, 4))
    five = _pushed(GlobalWindowEstimator(5, 4, method=method, rng=11), thetas)
    one = _pushed(GlobalWindowEstimator(1, 4, method=method, rng=11), thetas[:, :1])
    for _ in range(3):  # successive calls draw successive plans from each run's stream
        np.testing.assert_array_equal(five.upper(phi)[:1], one.upper(phi[:1]))


def test_global_normal_method_is_normal_interval():
    rng = np.random.default_rng(3)
    thetas = rng.standard_normal((60, 1, 3))
    phi = rng.random((1, 2, 3))
    ci = _pushed(GlobalWindowEstimator(1, 3, method="normal", rng=0), thetas).interval(phi)
    expected = normal_interval(np.einsum("kd,td->kt", phi[0], thetas[:, 0]))
    np.testing.assert_allclose(ci.high[0], expected.high, rtol=1e-12)


def test_global_plan_refresh_reuses_the_plan():
    rng = np.random.default_rng(4)
    thetas = rng.standard_normal((100, 1, 3))
    phi = rng.random((1, 2, 3))
    fresh = _pushed(GlobalWindowEstimator(1, 3, rng=0), thetas)
    assert not np.array_equal(fresh.upper(phi), fresh.upper(phi))
    reused = _pushed(GlobalWindowEstimator(1, 3, plan_refresh=2, rng=0), thetas)
    first, second, third = (reused.upper(phi) for _ in range(3))
    assert np.array_equal(first, second) and not np.array_equal(second, third)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"n_runs": 0}, ValueError, r"n_runs must be an integer in \[1, inf\); got 0"),
        ({"n_weights": 2.0}, TypeError, r"n_weights must be an integer; got float 2.0"),
        ({"window": 1}, ValueError, r"window must be an integer in \[2, inf\); got 1"),
        ({"alpha": 2.0}, ValueError, r"alpha must be in \(0, 0.5\] .*; got 2.0"),
        ({"alpha": 0.95}, ValueError, r"did you mean confidence_level=0.95\?"),
        ({"alpha": 0.1, "confidence_level": 0.9}, ValueError, r"give alpha or confidence_level"),
        ({"method": "bca"}, ValueError, r"method must be one of .*'normal'\); got 'bca'"),
        ({"n_resamples": 10}, ValueError, r"n_resamples must be at least 27 .* got 10"),
        ({"min_history": 200}, ValueError, r"min_history must be in \[2, window=100\]; got 200"),
        ({"block_length": 20}, ValueError, r"block_length must be None, 'auto' or an integer"),
        ({"unvisited": -1.0}, ValueError, r"unvisited must be 'inf', 'value' or a float >= 0"),
        ({"unvisited": "big"}, ValueError, r"unvisited must be .* got 'big'"),
        ({"plan_refresh": 0}, ValueError, r"plan_refresh must be an integer in \[1, inf\); got 0"),
        ({"min_history": 1}, ValueError, r"min_history must be an integer in \[2, inf\); got 1"),
        ({"rng": [np.random.default_rng()]}, ValueError, r"n_runs=2 numpy Generators"),
    ],
)
@pytest.mark.parametrize("cls", [GlobalWindowEstimator, SparseWeightEstimator])
def test_estimator_settings_validation(cls, kwargs, error, match):
    arguments = {"n_runs": 2, "n_weights": 3} | kwargs
    with pytest.raises(error, match=match):
        cls(**arguments)


def test_global_call_validation():
    est = GlobalWindowEstimator(2, 3, rng=0)
    with pytest.raises(ValueError, match=r"theta must have shape \(n_runs, n_weights\)=\(2, 3\)"):
        est.push(np.ones((3, 2)))
    with pytest.raises(ValueError, match=r"theta must be finite"):
        est.push(np.full((2, 3), np.nan))
    with pytest.raises(ValueError, match=r"phi must have shape \(n_runs=2, K, n_weights=3\)"):
        est.interval(np.ones((2, 3)))
    with pytest.raises(ValueError, match=r"phi must be finite"):
        est.upper(np.full((2, 1, 3), np.inf))


# --------------------------------------------------------------------------- sparse (4.2)


def test_sparse_history_is_the_last_w_changed_values():
    rng = np.random.default_rng(5)
    est = SparseWeightEstimator(1, 3, window=40, rng=9)
    values = rng.standard_normal(75)
    for v in values:  # weight 1 changes each step; weight 0 gets an unchanged value
        est.record([0, 0], [1, 0], [v, 0.0])
    ci = est.interval(np.array([[1]]))
    plan = draw_plan(40, 3, 1000, rng=_run_generators(9, 1)[0])
    expected = bootstrap_interval(values[-40:], plan=plan)
    assert ci.high[0, 0] == pytest.approx(float(expected.high), rel=1e-10)
    assert ci.low[0, 0] == pytest.approx(float(expected.low), rel=1e-10)
    assert ci.center[0, 0] == pytest.approx(values[-40:].mean())
    assert est.history_length([0, 0, 0], [0, 1, 2]).tolist() == [0, 40, 0]


@pytest.mark.parametrize(("partial", "used"), [("exact", 12), ("grid", 10)])
def test_sparse_partial_histories_grouped_by_length_with_their_rule(partial, used):
    rng = np.random.default_rng(6)
    est = SparseWeightEstimator(1, 4, window=30, min_history=10, partial=partial, rng=4)
    short, full = rng.standard_normal(12), rng.standard_normal(35)
    for t in range(35):
        est.record([0], [2], [full[t]])
        if t < 12:
            est.record([0], [0], [short[t]])
    high = est.upper(np.array([0, 2]).reshape(1, 2))
    gen = _run_generators(4, 1)[0]
    # lengths in ascending order; "grid" uses the last 10 of 12 values (grid 10, 15, 23, 30)
    plan_short = draw_plan(used, 2, 1000, rng=gen)
    plan_full = draw_plan(30, 3, 1000, rng=gen)
    expected = bootstrap_interval(short[-used:], plan=plan_short)
    assert high[0, 0] == pytest.approx(float(expected.high))
    assert high[0, 1] == pytest.approx(float(bootstrap_interval(full[-30:], plan=plan_full).high))


def test_history_grid():
    from rlci.stats._online import history_grid

    assert history_grid(10, 100) == (10, 15, 23, 35, 53, 80, 100)
    assert history_grid(2, 5) == (2, 3, 5)
    assert history_grid(7, 7) == (7,)


def test_sparse_unvisited_policies():
    initial = np.array([[1.0, 2.0, 3.0]])
    for unvisited, low, high in [
        ("inf", [-np.inf] * 3, [np.inf] * 3),
        ("value", [1.0, 5.0, 3.0], [1.0, 5.0, 3.0]),
        (0.25, [0.75, 4.75, 2.75], [1.25, 5.25, 3.25]),
    ]:
        est = SparseWeightEstimator(1, 3, unvisited=unvisited, initial=initial, rng=0)
        est.record([0, 0], [1, 1], [4.0, 5.0])  # two changes < min_history: still unvisited
        ci = est.interval(np.array([[0, 1, 2]]))
        np.testing.assert_array_equal(ci.low[0], low)
        np.testing.assert_array_equal(ci.high[0], high)
        np.testing.assert_array_equal(ci.center[0], [1.0, 5.0, 3.0])
        assert not np.isnan(ci.low).any()


def test_sparse_record_skips_unchanged_values_and_keeps_order_of_duplicates():
    est = SparseWeightEstimator(1, 2, window=10, min_history=3, rng=0)
    est.record([0, 0, 0, 0], [0, 0, 1, 0], [0.0, 1.0, 0.0, 2.0])  # 0.0 = initial: no change
    assert est.history_length([0, 0], [0, 1]).tolist() == [2, 0]
    est.record([0], [0], [2.0])  # unchanged
    est.record([0], [0], [3.0])
    ci = est.interval(np.array([[0]]))
    assert ci.center[0, 0] == pytest.approx(2.0)  # mean of 1, 2, 3


def test_sparse_bounds_are_cached_until_the_weight_changes():
    rng = np.random.default_rng(7)
    est = SparseWeightEstimator(1, 2, window=20, plan_refresh=1, rng=1)
    for v in rng.standard_normal((30, 2)):
        est.record([0, 0], [0, 1], v)
    first = est.upper(np.array([[0, 1]]))
    again = est.upper(np.array([[0, 1]]))  # plan refreshed, weights unchanged: cached
    np.testing.assert_array_equal(first, again)
    est.record([0], [1], [10.0])
    changed = est.upper(np.array([[0, 1]]))
    assert changed[0, 0] == first[0, 0] and changed[0, 1] != first[0, 1]


@pytest.mark.parametrize("method", ["basic", "percentile", "studentized", "normal"])
@pytest.mark.parametrize("block_length", [None, "auto"])
def test_sparse_run_results_do_not_depend_on_other_runs(method, block_length):
    kwargs = {"window": 30, "method": method, "block_length": block_length, "rng": 3}
    kwargs["partial"] = "exact" if block_length is None else "grid"
    five = SparseWeightEstimator(5, 20, plan_refresh=3, **kwargs)
    one = SparseWeightEstimator(1, 20, plan_refresh=3, **kwargs)
    rng = np.random.default_rng(8)
    runs = np.repeat(np.arange(5), 6)
    for _ in range(40):
        weights = rng.integers(0, 20, size=(5, 6))
        values = rng.standard_normal((5, 6))
        queries = rng.integers(0, 20, size=(5, 2, 5))
        five.record(runs, weights.ravel(), values.ravel())
        one.record(runs[:6], weights[0], values[0])  # run 0 sees the same data
        np.testing.assert_array_equal(five.upper(queries)[:1], one.upper(queries[:1]))
    assert np.isfinite(one.upper(queries[:1])).any()


def test_sparse_pool_grows_beyond_its_initial_capacity():
    est = SparseWeightEstimator(2, 500, window=10, min_history=2, rng=0)
    for step in range(3):
        est.record(np.repeat([0, 1], 500), np.tile(np.arange(500), 2), np.full(1000, step + 1.0))
    ci = est.interval(np.tile(np.arange(500), (2, 1)))
    np.testing.assert_allclose(ci.center, 2.0)
    assert np.isfinite(ci.high).all()


def test_sparse_normal_method_is_normal_interval_of_the_history():
    rng = np.random.default_rng(9)
    est = SparseWeightEstimator(1, 1, window=25, method="normal", rng=0)
    values = rng.standard_normal(25)
    for v in values:
        est.record([0], [0], [v])
    assert est.upper(np.array([0]))[0] == pytest.approx(float(normal_interval(values).high))


def test_sparse_call_validation():
    est = SparseWeightEstimator(2, 3, rng=0)
    with pytest.raises(ValueError, match=r"1-D of equal length; got shapes \(2,\), \(1,\), \(2,\)"):
        est.record([0, 1], [0], [1.0, 2.0])
    with pytest.raises(ValueError, match=r"run_idx must be in \[0, 2\); got values 0..2"):
        est.record([0, 2], [0, 0], [1.0, 2.0])
    with pytest.raises(ValueError, match=r"weight_idx must be in \[0, 3\); got values -1..0"):
        est.record([0, 0], [-1, 0], [1.0, 2.0])
    with pytest.raises(TypeError, match=r"run_idx must be an integer array; got dtype float64"):
        est.record([0.0], [0], [1.0])
    with pytest.raises(ValueError, match=r"values must be finite"):
        est.record([0], [0], [np.nan])
    with pytest.raises(
        ValueError, match=r"weight_idx must have shape \(n_runs=2, ...\); got \(3,\)"
    ):
        est.upper(np.array([0, 1, 2]))
    with pytest.raises(ValueError, match=r"weight_idx must be in \[0, 3\); got values 0..3"):
        est.upper(np.array([[0], [3]]))
    with pytest.raises(TypeError, match=r"weight_idx must be an integer array"):
        est.interval(np.zeros((2, 1)))
    with pytest.raises(ValueError, match=r"initial must broadcast to \(2, 3\)"):
        SparseWeightEstimator(2, 3, initial=np.zeros(4))
    with pytest.raises(ValueError, match=r"initial must be finite"):
        SparseWeightEstimator(2, 3, initial=np.inf)
    with pytest.raises(ValueError, match=r"partial must be one of \('grid', 'exact'\); got 'all'"):
        SparseWeightEstimator(2, 3, partial="all")


def test_sparse_width_refresh_recentres_between_bootstraps():
    rng = np.random.default_rng(10)
    history = list(rng.standard_normal(30))
    est = SparseWeightEstimator(1, 1, window=20, width_refresh=3, rng=2)
    exact = SparseWeightEstimator(1, 1, window=20, rng=2)
    for v in history:
        est.record([0], [0], [v])
        exact.record([0], [0], [v])
    query = np.array([0])
    first = est.interval(query)
    assert first.high[0] == exact.upper(query)[0]
    for step, v in enumerate([5.0, -2.0, 1.0]):
        history.append(v)
        est.record([0], [0], [v])
        ci = est.interval(query)
        assert ci.center[0] == pytest.approx(np.mean(history[-20:]))
        if step < 2:  # re-centred: same width
            assert ci.high[0] - ci.low[0] == pytest.approx(first.high[0] - first.low[0])
            assert ci.high[0] - ci.center[0] == pytest.approx(first.high[0] - first.center[0])
        else:  # third change: bootstrapped again
            assert ci.high[0] - ci.low[0] != pytest.approx(first.high[0] - first.low[0])
    with pytest.raises(ValueError, match=r"width_refresh must be an integer in \[1, inf\); got 0"):
        SparseWeightEstimator(1, 1, width_refresh=0)


@pytest.mark.parametrize("method", ["basic", "percentile", "studentized"])
def test_global_stacked_path_with_reused_plans_matches_bootstrap_interval(method):
    rng = np.random.default_rng(12)
    thetas = rng.standard_normal((60, 3, 5))
    phi = rng.random((3, 8, 5))  # 8 queries per run: the batched-matmul path
    est = _pushed(
        GlobalWindowEstimator(3, 5, window=40, method=method, plan_refresh=5, rng=2), thetas
    )
    first, second = est.interval(phi), est.interval(phi)
    gens = _run_generators(2, 3)
    for r in range(3):
        q = np.einsum("kd,td->kt", phi[r], thetas[-40:, r])
        plan = draw_plan(40, 3, 1000, rng=gens[r])
        expected = bootstrap_interval(q, plan=plan, method=method)
        np.testing.assert_allclose(first.high[r], expected.high, rtol=1e-10)
        np.testing.assert_allclose(first.low[r], expected.low, rtol=1e-10)
    np.testing.assert_array_equal(first.high, second.high)  # the plan is reused


def test_both_estimators_take_the_shared_settings_with_the_same_defaults():
    # The two signatures repeat the shared settings (each class documents its own
    # parameters); IntervalSettings validates them once. Their defaults must not drift apart.
    shared = ("window", "alpha", "block_length", "n_resamples", "method", "min_history",
              "unvisited")  # fmt: skip
    dense = inspect.signature(GlobalWindowEstimator).parameters
    sparse = inspect.signature(SparseWeightEstimator).parameters
    for name in shared:
        assert dense[name].default == sparse[name].default, name
        assert dense[name].kind is sparse[name].kind is inspect.Parameter.KEYWORD_ONLY
