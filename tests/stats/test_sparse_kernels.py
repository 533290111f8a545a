"""The compiled kernels of the sparse-weight estimator against rlci 0.2.0's numpy code.

The scripted sequence of ``sparse_scenario.py`` was run by the numpy implementation (rlci
0.2.0) and its bounds stored; the kernels must give the same bounds up to the summation
order of the resample sums (1e-12 of the interval width; the normal interval, centres,
constant and unvisited intervals exactly) and leave every run's Generator in the same state.
"""

from __future__ import annotations

import gzip
import json
import pickle

import numpy as np
import pytest
import sparse_scenario as scenario

from rlci._jit import pairwise_sum
from rlci.stats import SparseWeightEstimator, level_shift_test
from rlci.stats import _sparse_ideal_kernel as ideal_kernel
from rlci.stats import _sparse_level_shift_kernels as level_shift_kernels
from rlci.stats._change import forecast_statistic
from rlci.stats._histories import Histories
from rlci.stats._sparse_common import einsum_dot
from rlci.stats._sparse_history_kernels import NEVER
from rlci.stats._sparse_resample_kernels import order_statistics, picks_from_counts

WIDTH_TOLERANCE = 1e-12
"""Largest |kernel - numpy| bound, as a fraction of the interval width."""


def _assert_matches(result: dict[str, object], prefix: str) -> None:
    expected = np.load(scenario.EXPECTED)
    bounds, widths = expected[f"{prefix}/bounds"], expected[f"{prefix}/widths"]
    got = np.asarray(result["bounds"])
    assert got.shape == bounds.shape
    finite = np.isfinite(bounds) & np.isfinite(widths)
    np.testing.assert_array_equal(got[~finite], bounds[~finite])  # unvisited: +-inf
    error = np.abs(got[finite] - bounds[finite])
    assert np.all(error <= WIDTH_TOLERANCE * widths[finite]), error.max()
    assert json.loads(str(result["generators"])) == json.loads(
        str(expected[f"{prefix}/generators"])
    )


@pytest.mark.parametrize("name", list(scenario.CONFIGS))
def test_scripted_sequence_matches_the_numpy_implementation(name: str) -> None:
    est = scenario.make(name)
    assert est._query is not None or name == "basic-refresh1"
    _assert_matches(scenario.drive(est), name)


def test_a_state_written_by_the_numpy_implementation_resumes() -> None:
    with gzip.open(scenario.STATE, "rb") as file:
        state = pickle.load(file)
    est = scenario.make(scenario.RESUMED)
    est.set_state(state)
    _assert_matches(scenario.drive(est, seed=1, steps=60), "resumed")


@pytest.mark.parametrize("plan_refresh", [7, 1])
def test_the_numpy_path_and_the_kernels_agree_at_the_paper_setting(plan_refresh: int) -> None:
    # B = 1000, w = 100, all grid lengths, several runs: kernels against the numpy path
    # of the same build (``_query = None``), call by call. With plan_refresh=1, grid
    # lengths with few dirty rows take the numpy path in turn, the others the kernels.
    compiled, numpy_path = (
        SparseWeightEstimator(4, 40, rng=3, plan_refresh=plan_refresh) for _ in "ab"
    )
    numpy_path._query = None
    rng = np.random.default_rng(1)
    level = rng.standard_normal((4, 40))
    for _ in range(160):
        runs = np.repeat(np.arange(4), 10)
        weights = rng.integers(0, 40, 40)
        level[runs, weights] += 0.2 * rng.standard_normal(40)
        for est in (compiled, numpy_path):
            est.record(runs, weights, level[runs, weights])
        idx = rng.integers(0, 40, (4, 3, 5))
        a, b = compiled.interval(idx), numpy_path.interval(idx)
        np.testing.assert_array_equal(a.center, b.center)
        finite = np.isfinite(b.high)
        width = (b.high - b.low)[finite]
        for x, y in ((a.low, b.low), (a.high, b.high)):
            np.testing.assert_array_equal(x[~finite], y[~finite])
            error = np.abs(x[finite] - y[finite])
            assert np.all(error <= WIDTH_TOLERANCE * width)
    assert finite.sum() > 40
    assert compiled.state()["plans"]["generators"] == numpy_path.state()["plans"]["generators"]


@pytest.mark.skipif(not ideal_kernel.AVAILABLE, reason="no rlci.stats._ideal_kernels")
@pytest.mark.parametrize(
    "kwargs",
    [{}, {"method": "percentile"}, {"partial": "exact"}, {"width_refresh": 3}, {"block_length": 3}],
)
def test_the_compiled_ideal_bootstrap_agrees_with_the_numpy_path(kwargs: dict[str, object]) -> None:
    # the ideal kernel is bitwise bootstrap_interval's per window; the numpy path of the
    # estimator sums zero-padded rows of mixed lengths: centres and bounds to round-off
    compiled, numpy_path = (
        SparseWeightEstimator(3, 30, window=60, n_resamples=None, rng=2, **kwargs) for _ in "ab"
    )
    assert compiled._query is not None and compiled._query.ideal
    numpy_path._query = None
    rng = np.random.default_rng(0)
    level = rng.standard_normal((3, 30))
    for step in range(120):
        runs, weights = rng.integers(0, 3, 40), rng.integers(0, 30, 40)
        level[runs, weights] += 0.2 * rng.standard_normal(40)
        values = level[runs, weights].copy()
        values[weights == 1] *= 1e-35  # extreme: every bound of such a call in full
        values[weights == 0] = 1.5
        for est in (compiled, numpy_path):
            est.record(runs, weights, values)
        idx = rng.integers(0, 30, (3, 8))
        if step % 3 == 0:  # upper only: low NaN in the cache, unless a window is extreme
            a, b = compiled.upper(idx), numpy_path.upper(idx)
            np.testing.assert_array_equal(np.isfinite(a), np.isfinite(b))
            continue
        x, y = compiled.interval(idx), numpy_path.interval(idx)
        width = y.high - y.low
        finite = np.isfinite(width)
        for u, v in ((x.low, y.low), (x.high, y.high), (x.center, y.center)):
            np.testing.assert_array_equal(u[~finite], v[~finite])
            assert np.all(np.abs(u[finite] - v[finite]) <= 1e-13 * width[finite] + 1e-300)


# --------------------------------------------------------------------------- histories


def _record_transcribed(pool: dict[str, np.ndarray], keys: np.ndarray, vals: np.ndarray) -> None:
    """rlci 0.2.0's ``Histories.record`` in plain Python: compare with the values before
    the call, append in the given order, new rows in order of first change."""
    before = pool["current"].copy()
    for key, value in zip(keys.tolist(), vals.tolist(), strict=True):
        if value == before[key]:
            continue
        if pool["slot"][key] < 0:
            pool["slot"][key] = pool["n_slots"][0]
            pool["n_slots"][0] += 1
        row = pool["slot"][key]
        pool["history"][row, pool["filled"][row] % pool["history"].shape[1]] = value
        pool["filled"][row] += 1
        pool["current"][key] = value
        if pool["since"][key] < NEVER:
            pool["since"][key] += 1
        pool["fresh"][key] = False


def test_record_appends_in_order_compares_with_the_values_before_and_grows() -> None:
    rng = np.random.default_rng(4)
    current = np.zeros((2, 40))
    pool = Histories(current.copy(), 6)
    pool.history = np.zeros((3, 6))  # a tiny pool: record must grow it
    pool.filled = np.zeros(3, dtype=np.int64)
    fresh = np.ones(80, dtype=np.bool_)
    plain = {
        "current": current.ravel().copy(),
        "slot": np.full(80, -1),
        "history": np.zeros((80, 6)),
        "filled": np.zeros(80, dtype=np.int64),
        "since": np.full(80, NEVER, dtype=np.int64),
        "fresh": np.ones(80, dtype=np.bool_),
        "n_slots": np.zeros(1, dtype=np.int64),
    }
    pool.since.ravel()[:5] = 0  # bootstrapped once: counted up
    plain["since"][:5] = 0
    for _ in range(30):
        keys = rng.integers(0, 80, 25)
        keys[3:6] = keys[2]  # a key thrice: appended in order
        vals = rng.integers(0, 3, 25).astype(float)  # many entries equal the current value
        vals[4] = plain["current"][keys[2]]  # equal to the value before the call: skipped
        changed = pool.record(keys, vals, fresh)
        assert changed == int((vals != plain["current"][keys]).sum())
        _record_transcribed(plain, keys, vals)
        n = pool._n_slots
        assert n == plain["n_slots"][0]
        np.testing.assert_array_equal(pool.current.ravel(), plain["current"])
        np.testing.assert_array_equal(pool.slot.ravel(), plain["slot"])
        np.testing.assert_array_equal(pool.history[:n], plain["history"][:n])
        np.testing.assert_array_equal(pool.filled[:n], plain["filled"][:n])
        np.testing.assert_array_equal(pool.since.ravel(), plain["since"])
        np.testing.assert_array_equal(fresh, plain["fresh"])
    assert pool.history.shape[0] > 3


def test_windows_and_forget_kernels() -> None:
    pool = Histories(np.zeros((2, 3)), 5)
    fresh = np.ones((2, 3), dtype=np.bool_)
    for v in range(1, 13):
        pool.record(np.array([1, 4]), np.array([v, -v], dtype=float), fresh.ravel())
    slots, filled = pool.filled_of(np.array([0, 1, 1]), np.array([1, 1, 2]))
    assert slots.tolist() == [0, 1, -1] and filled.tolist() == [12, 12, 0]
    np.testing.assert_array_equal(
        pool.windows(slots[:2], filled[:2], 4), [[9, 10, 11, 12], [-9, -10, -11, -12]]
    )
    fresh[...] = True
    pool.forget(np.array([1]), fresh)
    assert pool.filled[:2].tolist() == [12, 0] and not pool.history[1].any()
    assert fresh.tolist() == [[True] * 3, [False] * 3]


# --------------------------------------------------------------------------- pieces


def test_sums_in_numpy_order_are_bitwise_numpys() -> None:
    rng = np.random.default_rng(5)
    for n in [*range(1, 140), 255, 256, 257, 1000, 1031]:
        x = rng.standard_normal(n) * 10.0 ** rng.uniform(-8, 8) + rng.standard_normal()
        y = rng.standard_normal(n)
        assert pairwise_sum(x, 0, n) == x.sum()
        assert einsum_dot(x, 0, y, 0, n) == np.einsum("i,i->", x, y)
    z = rng.standard_normal(60)
    assert pairwise_sum(z, 7, 40) == z[7:47].sum()
    assert einsum_dot(z, 1, z, 3, 50) == np.einsum("...i,...i->...", z[1:51], z[3:53])


@pytest.mark.parametrize("lower, upper", [(24, 974), (0, 997), (5, 6), (300, 500)])
def test_order_statistics_are_those_of_a_sort(lower: int, upper: int) -> None:
    rng = np.random.default_rng(6)
    draws = [
        rng.standard_normal(1000),
        rng.standard_cauchy(1000),
        rng.exponential(size=1000) ** 3,  # skewed: the threshold misses, the full scan runs
        rng.integers(0, 4, 1000).astype(float),  # ties
        np.sort(rng.standard_normal(1000))[::-1].copy(),
    ]
    for values in draws:
        ordered = np.sort(values)
        for z in (1.6, 0.0, 5.0):
            got = order_statistics(values, lower, upper, z, z, np.empty((4, 1000)))
            assert got == (ordered[lower], ordered[lower + 1], ordered[upper], ordered[upper + 1])


def test_picks_follow_the_count_matrix() -> None:
    rng = np.random.default_rng(7)
    starts = rng.integers(0, 30, (12, 50))  # (M, B)
    counts_t = np.zeros((30, 50))
    np.add.at(counts_t, (starts, np.arange(50)), 1.0)
    picks = np.empty((50, 12), dtype=np.int32)
    picks_from_counts(counts_t, picks)
    np.testing.assert_array_equal(picks, np.sort(starts.T, axis=1))


def test_forecast_statistic_kernel_is_bitwise_level_shift_tests() -> None:
    rng = np.random.default_rng(8)
    for n, recent in [(10, 5), (30, 5), (31, 3), (100, 5), (100, 20), (137, 1), (200, 5)]:
        x = np.cumsum(rng.standard_normal((30, n)), axis=-1) * 10.0 ** rng.uniform(-4, 4, (30, 1))
        x[0] = 2.0  # constant: t = 0
        x[1, : n - recent] = 1.0  # constant reference, a recent departure: t = +-inf
        x[2] = np.arange(n)  # an exact trend
        expected = forecast_statistic(x, recent)
        got = np.array([level_shift_kernels.forecast_statistic(row, n, recent) for row in x])
        np.testing.assert_array_equal(got, expected)


def test_level_shift_is_level_shift_test_on_each_history() -> None:
    est = SparseWeightEstimator(2, 5, window=60, method="normal", rng=0)
    rng = np.random.default_rng(9)
    for step in range(70):
        keep = rng.random(10) < 0.8
        values = rng.normal(2.0, 0.1, 10) - 3.0 * (step > 64) * (np.arange(10) % 3 == 0)
        est.record(np.repeat([0, 1], 5)[keep], np.tile(np.arange(5), 2)[keep], values[keep])
    runs, weights = np.repeat([0, 1], 5), np.tile(np.arange(5), 2)
    for alpha, min_length in ((1e-4, 30), (0.01, 56), (0.2, 8)):
        alarm = est.level_shift(runs, weights, recent=3, alpha=alpha, min_length=min_length)
        n = est.history_length(runs, weights)
        slots, filled = est._pool.filled_of(runs, weights)
        for k in range(10):
            if n[k] < min_length:
                assert not alarm[k]
                continue
            window = est._pool.windows(slots[k : k + 1], filled[k : k + 1], int(n[k]))
            assert alarm[k] == level_shift_test(window, recent=3, alpha=alpha).alarm[0]
    assert alarm.any() and not alarm.all()
