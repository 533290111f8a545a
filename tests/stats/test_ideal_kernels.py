"""The compiled ideal bootstrap against 0.2.0's numpy implementation (ideal_reference)."""

from __future__ import annotations

import math
from statistics import NormalDist
from types import SimpleNamespace

import numpy as np
import pytest
from ideal_reference import (
    EXACT_MAX_MULTISETS,
    SKEW_LIMIT,
    _multiset_count,
    _Problem,
    _standardise,
    _third_moments,
    reference_interval,
)
from ideal_reference import _convolution_quantiles as numpy_convolution
from ideal_reference import _saddlepoint_quantile as numpy_saddlepoint
from ideal_reference import ideal_resample_mean_quantiles as numpy_quantiles

from rlci._jit import pairwise_sum
from rlci.stats import SparseWeightEstimator, bootstrap_interval, paper_block_length
from rlci.stats._core import Blocks, needs_rescale, power_of_two_scale
from rlci.stats._ideal_convolution import convolution_quantiles
from rlci.stats._ideal_exact import exact_quantile
from rlci.stats._ideal_kernels import (
    METHOD_BASIC,
    METHOD_PERCENTILE,
    ROUTE_CONVOLUTION,
    ROUTE_DEGENERATE,
    ROUTE_EXACT,
    ROUTE_SADDLEPOINT,
    ideal_window_interval,
    ideal_window_interval_route,
    resample_mean_quantiles,
)
from rlci.stats._ideal_saddlepoint import normal_quantile, saddlepoint_quantile
from rlci.stats._saddlepoint import ideal_resample_mean_quantiles

METHODS = {"basic": METHOD_BASIC, "percentile": METHOD_PERCENTILE}
LENGTHS = (10, 11, 12, 15, 23, 35, 53, 80, 100)


def ar1(n: int, rng: np.random.Generator, phi: float = 0.6) -> np.ndarray:
    """A stationary AR(1) window."""
    noise = rng.standard_normal(n + 50)
    x = np.empty_like(noise)
    x[0] = noise[0] / math.sqrt(1.0 - phi * phi)
    for t in range(1, n + 50):
        x[t] = phi * x[t - 1] + noise[t]
    return x[50:]


def few_extreme_blocks(n: int, rng: np.random.Generator) -> np.ndarray:
    """Small noise with one value 3n away: the blocks holding it dominate T*."""
    x = 0.1 * rng.standard_normal(n)
    x[rng.integers(0, n)] += 3.0 * n
    return x


KINDS = {
    "ar1": ar1,
    "lognormal": lambda n, rng: rng.lognormal(size=n),
    "t2": lambda n, rng: rng.standard_t(2, size=n),
    "extreme": few_extreme_blocks,
}


def block_lengths(n: int) -> list[int]:
    """The paper's rule and a few fixed block lengths valid at n (l <= n // 2)."""
    return sorted({paper_block_length(n), 1, 2, 4, n // 2} & set(range(1, n // 2 + 1)))


def numpy_route(window: np.ndarray, block_length: int, alpha: float, need: tuple[int, ...]) -> int:
    """The route the numpy code takes for this window (its own steps, re-run one by one).

    ``need`` indexes (alpha/2, 1 - alpha/2): the quantiles computed.
    """
    if np.all(window == window[0]):
        return ROUTE_DEGENERATE
    centred = window[None] - window.mean()
    peak = np.abs(centred).max(axis=-1)
    if needs_rescale(peak)[0]:
        centred = centred / power_of_two_scale(peak)[:, None]
    n = window.size
    means = Blocks(centred, block_length, n // block_length).means
    counts = np.array([means.shape[-1]])
    _, scale, standard = _standardise(means, counts)
    m = n // block_length
    if not scale[0] > 0.0:
        return ROUTE_DEGENERATE
    if _multiset_count(means.shape[-1], m) <= EXACT_MAX_MULTISETS:
        return ROUTE_EXACT
    rho_3 = _third_moments(standard, counts) / math.sqrt(m)
    if abs(rho_3[0]) > SKEW_LIMIT:
        return ROUTE_CONVOLUTION
    problem = _Problem.of(standard, counts, np.array([m]), rho_3)
    levels = (alpha / 2.0, 1.0 - alpha / 2.0)
    solved = all(numpy_saddlepoint(problem, levels[k])[1][0] for k in need)
    return ROUTE_SADDLEPOINT if solved else ROUTE_CONVOLUTION


def numpy_interval(
    windows: np.ndarray, block_length: int, alpha: float = 0.05, method: str = "basic"
) -> SimpleNamespace:
    """low, high, center of 0.2.0's numpy ideal bootstrap (shape of windows[..., 0])."""
    low, high, center = reference_interval(windows, block_length, alpha, method)
    shape = np.shape(windows)[:-1]
    return SimpleNamespace(
        low=low.reshape(shape), high=high.reshape(shape), center=center.reshape(shape)
    )


def assert_close(got: float, expected: float, width: float) -> None:
    """Within 1e-12 of the interval's width, plus a few ulps of the endpoint itself (an
    endpoint far from 0 against a narrow interval rounds at its own magnitude)."""
    tolerance = 1e-12 * width + 4.0 * np.spacing(abs(expected))
    assert abs(got - expected) <= tolerance, (got, expected, width)


# --------------------------------------------------------------------------- against numpy


@pytest.mark.parametrize("n", LENGTHS)
def test_kernel_is_the_numpy_ideal_interval_on_every_kind_of_window(n):
    rng = np.random.default_rng(1000 + n)
    windows = np.stack([make(n, rng) for make in KINDS.values() for _ in range(4)])
    seen = set()
    for block_length in block_lengths(n):
        for alpha in (0.05, 0.1):
            routes = [numpy_route(w, block_length, alpha, (0, 1)) for w in windows]
            seen.update(routes)
            for method, code in METHODS.items():
                expected = numpy_interval(windows, block_length, alpha, method)
                for k, window in enumerate(windows):
                    low, high, center, route = ideal_window_interval_route(
                        window, block_length, alpha, code, True
                    )
                    assert route == routes[k], (block_length, alpha, k)
                    width = float(expected.high[k] - expected.low[k])
                    assert_close(low, float(expected.low[k]), width)
                    assert_close(high, float(expected.high[k]), width)
                    assert center == expected.center[k]
    assert {ROUTE_EXACT, ROUTE_SADDLEPOINT, ROUTE_CONVOLUTION} & seen


def test_every_route_is_taken_and_is_numpy_s():
    rng = np.random.default_rng(7)
    lumpy = few_extreme_blocks(100, rng)
    periodic = np.tile([1.0, 2.0], 20)  # l = 2: every block mean is 1.5, T* a point
    cases = {
        ROUTE_EXACT: (ar1(10, rng), 2),
        ROUTE_SADDLEPOINT: (ar1(100, rng), 5),
        ROUTE_CONVOLUTION: (lumpy, 5),
        ROUTE_DEGENERATE: (periodic, 2),
    }
    for route, (window, block_length) in cases.items():
        assert numpy_route(window, block_length, 0.05, (0, 1)) == route
        low, high, _, taken = ideal_window_interval_route(
            window, block_length, 0.05, METHOD_BASIC, True
        )
        assert taken == route
        expected = numpy_interval(window, block_length)
        width = float(expected.high - expected.low)
        assert_close(low, float(expected.low), width)
        assert_close(high, float(expected.high), width)
    assert ideal_window_interval(periodic, 2, 0.05, METHOD_BASIC, True) == (1.5, 1.5, 1.5)


def test_a_saddlepoint_root_not_found_sends_the_window_to_the_grid_as_numpy_does():
    # n = 12, l = 2 (N = 11, M = 6): one outlying value, not skewed enough to be flagged,
    # leaves the lower quantile without a saddlepoint root.
    rng = np.random.default_rng(11)
    found = 0
    for _ in range(400):
        window = 0.1 * rng.standard_normal(12)
        window[rng.integers(0, 12)] += 30.0
        one_each = [numpy_route(window, 2, 0.05, (k,)) for k in (0, 1)]
        if numpy_route(window, 2, 0.05, (0, 1)) != ROUTE_CONVOLUTION or (
            ROUTE_SADDLEPOINT not in one_each
        ):
            continue
        found += 1
        for code in METHODS.values():
            _, _, _, route = ideal_window_interval_route(window, 2, 0.05, code, True)
            assert route == ROUTE_CONVOLUTION
            # the upper bound alone is then the saddlepoint's where its own root is found
            _, _, _, alone = ideal_window_interval_route(window, 2, 0.05, code, False)
            assert alone == one_each[0 if code == METHOD_BASIC else 1]
        expected = numpy_interval(window, 2)
        low, high, _ = ideal_window_interval(window, 2, 0.05, METHOD_BASIC, True)
        width = float(expected.high - expected.low)
        assert_close(low, float(expected.low), width)
        assert_close(high, float(expected.high), width)
        if found == 3:
            break
    assert found >= 1


@pytest.mark.parametrize("method", ["basic", "percentile"])
def test_without_the_low_quantile_high_is_the_one_level_numpy_result(method):
    # The sparse estimator's upper bounds compute only the quantile they need, and route
    # on that quantile alone (a root not found for the other one does not matter).
    rng = np.random.default_rng(8)
    level = 0 if method == "basic" else 1
    for n in (10, 23, 53, 100):
        block_length = paper_block_length(n)
        for make in KINDS.values():
            window = make(n, rng)
            low, high, _, route = ideal_window_interval_route(
                window, block_length, 0.05, METHODS[method], False
            )
            assert math.isnan(low)
            assert route == numpy_route(window, block_length, 0.05, (level,))
            centred = window[None] - window.mean()
            means = Blocks(centred, block_length, n // block_length).means
            p = np.array([0.025 if level == 0 else 0.975])
            q = numpy_quantiles(means, n // block_length, p)[0, 0]
            expected = window.mean() - q if method == "basic" else window.mean() + q
            full = numpy_interval(window, block_length, 0.05, method)
            assert_close(high, expected, float(full.high - full.low))


@pytest.mark.parametrize("quantiles", ["library", "numpy"])
@pytest.mark.parametrize("method", ["basic", "percentile"])
def test_kernel_is_the_sparse_estimator_s_ideal_bound_of_each_history(
    method, quantiles, monkeypatch
):
    # "numpy": the sparse estimator's own ragged path with 0.2.0's numpy quantiles
    if quantiles == "numpy":
        monkeypatch.setattr(
            "rlci.stats._sparse_ideal.ideal_resample_mean_quantiles", numpy_quantiles
        )
    rng = np.random.default_rng(9)
    n_runs, n_weights = 2, 8
    changes = rng.integers(10, 110, size=(n_runs, n_weights))
    est = SparseWeightEstimator(n_runs, n_weights, n_resamples=None, method=method, partial="exact")
    history = [[[] for _ in range(n_weights)] for _ in range(n_runs)]
    for step in range(int(changes.max())):
        runs, weights = np.nonzero(changes > step)
        values = rng.lognormal(size=runs.size) + 0.02 * step
        est.record(runs, weights, values)
        for r, i, v in zip(runs, weights, values, strict=True):
            history[r][i].append(float(v))
    ci = est.interval(np.tile(np.arange(n_weights), (n_runs, 1)))
    for r in range(n_runs):
        for i in range(n_weights):
            values = np.array(history[r][i][-100:])
            block_length = paper_block_length(values.size)
            low, high, center = ideal_window_interval(
                values, block_length, 0.05, METHODS[method], True
            )
            width = float(ci.high[r, i] - ci.low[r, i])
            assert_close(low, float(ci.low[r, i]), width)
            assert_close(high, float(ci.high[r, i]), width)
            assert center == pytest.approx(float(ci.center[r, i]), rel=1e-15)


@pytest.mark.parametrize("method", ["basic", "percentile"])
def test_bootstrap_interval_is_the_kernel_window_by_window(method):
    # One implementation: the batch entry point runs the same kernels on the same numbers.
    rng = np.random.default_rng(10)
    for n in (10, 35, 100):
        windows = np.stack([make(n, rng) for make in KINDS.values() for _ in range(3)])
        for block_length in (paper_block_length(n), 2):
            ci = bootstrap_interval(
                windows, n_resamples=None, block_length=block_length, method=method
            )
            for k, window in enumerate(windows):
                got = ideal_window_interval(window, block_length, 0.05, METHODS[method], True)
                assert got == (ci.low[k], ci.high[k], ci.center[k])


def test_ragged_rows_match_numpy_s_ragged_quantiles():
    rng = np.random.default_rng(18)
    lengths = [10, 15, 23, 35, 53, 80, 100, 100, 15]
    rows = [ar1(n, rng) if k % 2 else few_extreme_blocks(n, rng) for k, n in enumerate(lengths)]
    blocks = [paper_block_length(n) for n in lengths]
    padded = np.zeros((len(rows), 100))
    for k, (x, b) in enumerate(zip(rows, blocks, strict=True)):
        means = np.convolve(x - x.mean(), np.ones(b) / b, mode="valid")
        padded[k, : means.size] = means
        padded[k, means.size :] = 1e6  # ignored beyond each row's own N
    n_values = np.array([n - b + 1 for n, b in zip(lengths, blocks, strict=True)])
    n_blocks = np.array([n // b for n, b in zip(lengths, blocks, strict=True)])
    levels = np.array([0.025, 0.3, 0.975])
    got = ideal_resample_mean_quantiles(padded, n_blocks, levels, n_values=n_values)
    expected = numpy_quantiles(padded, n_blocks, levels, n_values=n_values)
    width = expected[:, -1] - expected[:, 0]
    assert np.all(np.abs(got - expected) <= 1e-12 * width[:, None])


# --------------------------------------------------------------------------- magnitudes


@pytest.mark.parametrize("value", [0.0, -3.5, 1e-200, 1e200, -1e305, 5e-324])
def test_constant_windows_get_their_value_as_every_endpoint(value):
    window = np.full(17, value)
    for code in METHODS.values():
        for need_low in (True, False):
            low, high, center, route = ideal_window_interval_route(window, 3, 0.05, code, need_low)
            assert (low, high, center) == (value, value, value)
            assert route == ROUTE_DEGENERATE


@pytest.mark.parametrize("scale", [1e-200, 1e200, 1e305])
@pytest.mark.parametrize("n", [11, 35, 100])
def test_tiny_and_huge_windows_match_numpy_s_rescaled_arithmetic(scale, n):
    rng = np.random.default_rng(12)
    windows = np.stack([scale * make(n, rng) for make in KINDS.values()])
    block_length = paper_block_length(n)
    for method, code in METHODS.items():
        expected = numpy_interval(windows, block_length, 0.05, method)
        for k, window in enumerate(windows):
            low, high, center = ideal_window_interval(window, block_length, 0.05, code, True)
            width = float(expected.high[k] - expected.low[k])
            assert np.isfinite(low) and np.isfinite(high) and width > 0.0
            assert_close(low, float(expected.low[k]), width)
            assert_close(high, float(expected.high[k]), width)
            assert center == expected.center[k]


@pytest.mark.parametrize("offset", [1.0, 1e6, -1e200])
@pytest.mark.parametrize("spread", [1e-9, 1e-40, 1e-120])
def test_near_constant_windows_match_numpy(offset, spread):
    # A constant with a small perturbation: block means nearly tied, many tied atoms, and
    # (for the smallest spreads) centred values below 2^-100, which are rescaled.
    rng = np.random.default_rng(13)
    for n in (10, 35, 100):
        block_length = paper_block_length(n)
        window = np.full(n, offset)
        window[rng.integers(0, n, 3)] += offset * spread * rng.standard_normal(3)
        jitter = window.copy()
        jitter += offset * spread * 1e-3 * rng.standard_normal(n)
        for w in (window, jitter):
            if np.all(w == w[0]):
                continue
            for method, code in METHODS.items():
                expected = numpy_interval(w, block_length, 0.05, method)
                low, high, center = ideal_window_interval(w, block_length, 0.05, code, True)
                width = float(expected.high - expected.low)
                assert_close(low, float(expected.low), width)
                assert_close(high, float(expected.high), width)
                assert center == float(expected.center)


# --------------------------------------------------------------------------- the routes


LATTICE = [0.0, 1.0, 1.0, 2.0, 2.0, 2.0, 1.0, 3.0, 2.0]


@pytest.mark.parametrize(
    ("values", "n_blocks"),
    [
        (LATTICE, 5),  # tied block means, flats of F
        ([0.0, 1.0, 3.0], 2),
        ([2.0, -1.0, 0.5, 4.0], 3),
        ([5.0, -5.0, 0.0, 0.1, 0.2, 7.0], 1),
        (list(np.random.default_rng(3).standard_normal(60)), 2),
        (list(np.random.default_rng(4).lognormal(size=10)), 5),
    ],
)
def test_exact_walk_from_either_tail_is_numpy_s_exact_quantile(values, n_blocks):
    means = np.array([values])
    n_values = means.shape[-1]
    _, scale, standard = _standardise(means, np.array([n_values]))
    ordered = np.sort(standard[0])
    total = n_values**n_blocks
    # flats: F = k / N^M exactly at an atom, for small k; and ordinary levels
    levels = [1.0 / total, 2.0 / total, 0.025, 0.1, 1.0 / 3.0, 0.5, 0.7, 0.975, 1 - 1 / total]
    expected = numpy_quantiles(means, n_blocks, np.array(levels))[0]
    centre = means.mean()
    width = expected[-1] - expected[0]
    for p, want in zip(levels, expected, strict=True):
        for upper in (False, True):
            got = centre + scale[0] * exact_quantile(ordered, n_blocks, p, upper)
            assert abs(got - want) <= 1e-13 * width, (p, upper)


def test_exact_walk_finds_the_flat_midpoints_of_the_lattice():
    # F jumps exactly to 1/9^5 at the minimum (all picks the 0): a flat up to the next atom.
    ordered = np.sort(np.array(LATTICE))
    p = 1.0 / 9.0**5
    assert exact_quantile(ordered, 5, p, False) == pytest.approx(0.5 * (0.0 + 1.0 / 5.0))
    assert exact_quantile(ordered, 5, 1.0 - p, True) == pytest.approx(0.5 * (3.0 + 14.0 / 5.0))


def test_grid_convolution_kernel_is_numpy_s():
    rng = np.random.default_rng(14)
    for n_values, n_blocks in [(33, 11), (96, 20), (8, 4), (50, 1)]:
        means = rng.standard_t(2, size=(5, n_values))
        counts = np.full(5, n_values)
        _, _, standard = _standardise(means, counts)
        levels = np.array([0.025, 0.975])
        expected = numpy_convolution(standard, counts, np.full(5, n_blocks), levels)
        for k in range(5):
            got = np.empty(2)
            convolution_quantiles(standard[k].copy(), n_blocks, levels, got)
            width = expected[k, 1] - expected[k, 0]
            assert np.all(np.abs(got - expected[k]) <= 1e-12 * width)


def test_saddlepoint_kernel_is_numpy_s_and_fails_where_it_fails():
    rng = np.random.default_rng(15)
    means = np.concatenate([rng.standard_normal((20, 96)), rng.standard_t(2, (20, 96))])
    means[-1] = 0.0
    means[-1, 0] = 60.0  # one far block mean: no root for the lower quantile
    counts = np.full(40, 96)
    _, _, standard = _standardise(means, counts)
    rho_3 = _third_moments(standard, counts) / math.sqrt(20)
    problem = _Problem.of(standard, counts, np.full(40, 20), rho_3)
    for p in (0.025, 0.1, 0.95):
        expected, solved = numpy_saddlepoint(problem, p)
        z = normal_quantile(p)
        for k in range(40):
            got = saddlepoint_quantile(standard[k].copy(), 20, rho_3[k] / 6.0, z)
            assert math.isnan(got) == (not solved[k])
            if solved[k]:
                assert abs(got - expected[k]) <= 1e-13
    assert not numpy_saddlepoint(problem, 0.025)[1][-1]


def test_resample_mean_quantiles_skips_a_quantile_given_nan():
    means = np.random.default_rng(16).standard_normal(96)
    _, high, route = resample_mean_quantiles(means, 20, 0.025, 0.975)
    only_high = resample_mean_quantiles(means, 20, np.nan, 0.975)
    assert route == ROUTE_SADDLEPOINT and math.isnan(only_high[0])
    assert only_high[1] == high


# --------------------------------------------------------------------------- arithmetic


def test_pairwise_sum_and_normal_quantile_are_bitwise_numpy_s_and_cpython_s():
    rng = np.random.default_rng(17)
    for count in (1, 7, 8, 9, 100, 128, 129, 300, 1000, 4097):
        values = rng.standard_normal(count) * 10.0 ** rng.uniform(-5, 5, count)
        assert pairwise_sum(values, 0, count) == values.sum()
    for p in np.concatenate([rng.uniform(1e-9, 1 - 1e-9, 500), [0.025, 0.975, 0.05, 1e-300]]):
        assert normal_quantile(float(p)) == NormalDist().inv_cdf(float(p))


def test_kernel_refuses_a_block_length_or_method_it_cannot_do():
    window = np.arange(10.0)
    with pytest.raises(ValueError, match="block_length must be in"):
        ideal_window_interval(window, 11, 0.05, METHOD_BASIC, True)
    with pytest.raises(ValueError, match="block_length must be in"):
        ideal_window_interval(window, 0, 0.05, METHOD_BASIC, True)
    with pytest.raises(ValueError, match="method must be 0"):
        ideal_window_interval(window, 2, 0.05, 2, True)
