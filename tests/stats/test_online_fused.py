"""The sparse estimator's fast paths compute the same numbers as its general path."""

import numpy as np
import pytest

from rlci.stats import SparseWeightEstimator
from rlci.stats import _sparse_ideal_kernel as ideal_kernel


def _estimator(path: str, **kwargs):
    """ "general": the numpy per-length path; "fused": the numpy fused path; "compiled"."""
    est = SparseWeightEstimator(3, 12, window=30, rng=4, **kwargs)
    if path != "compiled":
        est._query = None  # the numpy paths
    if path == "general":
        est._fused = None  # force the per-length path of _bootstrap
    return est


def _scenario(est, seed):
    """Mixed history lengths, constant and extreme histories, duplicates; queries per step."""
    rng = np.random.default_rng(seed)
    out = []
    for step in range(60):
        m = 14
        runs = rng.integers(0, 3, m)
        weights = rng.integers(0, 12, m)
        values = rng.standard_normal(m)
        values[weights == 0] = 1.5  # weight 0: a constant history
        values[weights == 1] *= 1e-35  # weight 1: tiny values (rescaled general path)
        if step % 7 == 0:
            runs[1], weights[1] = runs[0], weights[0]  # a duplicate key, in order
        est.record(runs, weights, values)
        query = rng.integers(0, 12, (3, 2, 4))
        ci = est.interval(query)
        out.append((ci.low.copy(), ci.high.copy(), ci.center.copy()))
    return out


@pytest.mark.parametrize("method", ["basic", "percentile"])
@pytest.mark.parametrize("plan_refresh", [1, 5])
def test_fused_path_equals_general_path_bit_for_bit(method, plan_refresh):
    fused = _scenario(_estimator("fused", method=method, plan_refresh=plan_refresh), 1)
    general = _scenario(_estimator("general", method=method, plan_refresh=plan_refresh), 1)
    for a, b in zip(fused, general, strict=True):
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
    low, high, center = fused[-1]
    assert np.all(low <= center) and np.all(center <= high)


@pytest.mark.parametrize("method", ["basic", "percentile"])
@pytest.mark.parametrize("plan_refresh", [1, 5])
def test_compiled_path_equals_general_path_up_to_summation_order(method, plan_refresh):
    # the resample sums are summed in another order than BLAS's: the last bits only
    compiled = _scenario(_estimator("compiled", method=method, plan_refresh=plan_refresh), 1)
    general = _scenario(_estimator("general", method=method, plan_refresh=plan_refresh), 1)
    for (low, high, center), (g_low, g_high, g_center) in zip(compiled, general, strict=True):
        np.testing.assert_array_equal(center, g_center)
        width = g_high - g_low
        finite = np.isfinite(width)
        for x, y in ((low, g_low), (high, g_high)):
            np.testing.assert_array_equal(x[~finite], y[~finite])
            assert np.all(np.abs(x[finite] - y[finite]) <= 1e-12 * width[finite])


def test_fused_path_is_used_for_the_paper_setting():
    assert SparseWeightEstimator(1, 4)._fused is not None
    assert SparseWeightEstimator(1, 4, method="studentized")._fused is None
    assert SparseWeightEstimator(1, 4, partial="exact")._fused is None


def test_compiled_path_serves_the_paper_setting_and_normal():
    assert SparseWeightEstimator(1, 4)._query is not None
    assert SparseWeightEstimator(1, 4, method="normal")._query is not None
    for kwargs in (
        {"method": "studentized"},
        {"partial": "exact"},
        {"block_length": "auto"},
        {"n_resamples": None, "block_length": "auto"},
        {"precision": "float32"},
    ):
        assert SparseWeightEstimator(1, 4, **kwargs)._query is None, kwargs
    # the ideal bootstrap is compiled where the build has rlci.stats._ideal_kernels
    ideal = SparseWeightEstimator(1, 4, n_resamples=None)._query
    assert (ideal is not None) == ideal_kernel.AVAILABLE


def _filled(n_runs, seed=2):
    est = SparseWeightEstimator(n_runs, 6, window=20, plan_refresh=3, rng=11)
    rng = np.random.default_rng(seed)
    for _ in range(40):
        est.record(
            np.repeat(np.arange(n_runs), 6),
            np.tile(np.arange(6), n_runs),
            rng.standard_normal(6 * n_runs).round(3),
        )
    return est, rng


def test_a_run_skipped_with_runs_is_as_if_those_calls_never_happened():
    # Each run's plan schedule counts only the calls that queried it: querying runs 0 and 2
    # for 10 calls leaves run 1 exactly where a never-queried run 1 is.
    skipping, rng = _filled(3)
    queried, _ = _filled(3)
    query = np.arange(6).reshape(1, 6)
    for _ in range(10):
        sub = skipping.upper(np.repeat(query, 2, axis=0), runs=np.array([0, 2]))
        full = queried.upper(np.repeat(query, 3, axis=0))
        np.testing.assert_array_equal(sub, full[[0, 2]])
    values = rng.standard_normal(6)
    for est in (skipping, queried):
        est.record(np.ones(6, dtype=int), np.arange(6), values)
    fresh, _ = _filled(3)
    fresh.record(np.ones(6, dtype=int), np.arange(6), values)
    np.testing.assert_array_equal(
        skipping.upper(query, runs=np.array([1])), fresh.upper(query, runs=np.array([1]))
    )
    interval = skipping.interval(query, runs=np.array([1]))
    np.testing.assert_array_equal(interval.high, fresh.upper(query, runs=np.array([1])))


def test_runs_validation():
    est = SparseWeightEstimator(3, 6)
    with pytest.raises(ValueError, match=r"weight_idx must have shape \(len\(runs\)=2, ...\)"):
        est.upper(np.zeros((3, 2), dtype=int), runs=np.array([0, 1]))
    with pytest.raises(ValueError, match=r"runs must be strictly increasing"):
        est.upper(np.zeros((2, 2), dtype=int), runs=np.array([1, 0]))
    with pytest.raises(ValueError, match=r"runs must be strictly increasing"):
        est.upper(np.zeros((1, 2), dtype=int), runs=np.array([3]))
    with pytest.raises(TypeError, match=r"runs must be a 1-D integer array"):
        est.upper(np.zeros((1, 2), dtype=int), runs=np.array([0.5]))


def test_float32_products_stay_within_1e_5_of_the_spread():
    rng = np.random.default_rng(3)
    for scale in (1e-3, 1.0, 1e4):
        exact, single = (
            SparseWeightEstimator(3, 20, window=40, rng=8, precision=p)
            for p in ("float64", "float32")
        )
        for _ in range(60):
            runs = np.repeat(np.arange(3), 20)
            keep = rng.random(60) < 0.6
            values = (rng.standard_normal(60) * 0.2 + 5.0) * scale
            for est in (exact, single):
                est.record(runs[keep], np.tile(np.arange(20), 3)[keep], values[keep])
            query = rng.integers(0, 20, (3, 6))
            a, b = exact.interval(query), single.interval(query)
            np.testing.assert_array_equal(a.center, b.center)
            finite = np.isfinite(a.high)
            spread = (a.high - a.low)[finite]  # a multiple of max|x - mean| (~4 sd at n >= 10)
            for x, y in ((a.low, b.low), (a.high, b.high)):
                assert np.all(np.abs(x[finite] - y[finite]) <= 1e-5 * spread + 1e-12 * scale)
                np.testing.assert_array_equal(x[~finite], y[~finite])  # unvisited: +-inf
        assert finite.sum() > 10 and not np.array_equal(a.high, b.high)


def test_precision_validation():
    with pytest.raises(
        ValueError, match=r"precision must be one of \('float64', 'float32'\); got 'half'"
    ):
        SparseWeightEstimator(1, 4, precision="half")
    with pytest.raises(ValueError, match=r"precision='float32' needs method"):
        SparseWeightEstimator(1, 4, precision="float32", method="studentized")
