"""The ideal block bootstrap: exact routes against enumeration, accuracy against Monte Carlo."""

from __future__ import annotations

import bisect
import itertools
import math

import numpy as np
import pytest

from rlci.stats import bootstrap_interval, paper_block_length
from rlci.stats._ideal_convolution import convolution_quantiles
from rlci.stats._ideal_kernels import _standardise
from rlci.stats._ideal_saddlepoint import normal_quantile, saddlepoint_quantile
from rlci.stats._saddlepoint import (
    EXACT_MAX_MULTISETS,
    SKEW_LIMIT,
    ideal_quantiles,
    ideal_resample_mean_quantiles,
)


def standardised(means: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """scale (K,) and standardised block means (K, N) of each row (the kernels' own)."""
    rows = [_standardise(row.copy()) for row in means]
    return np.array([r[1] for r in rows]), np.stack([r[2] for r in rows])


def block_means(windows: np.ndarray, block_length: int) -> np.ndarray:
    """Means of every overlapping block of each row, by a plain loop."""
    n = windows.shape[-1]
    return np.stack(
        [windows[:, k : k + block_length].mean(axis=-1) for k in range(n - block_length + 1)],
        axis=-1,
    )


def enumerated_quantile(values: list[float], n_blocks: int, p: float) -> float:
    """F^{-1}(p) of the mean of M iid uniform picks, over all N^M ordered picks (a loop).

    Where F(x) = p exactly (a flat), the midpoint of x and the next atom.
    """
    means = sorted(sum(pick) / n_blocks for pick in itertools.product(values, repeat=n_blocks))
    atoms = sorted(set(means))
    total = len(means)
    for k, x in enumerate(atoms):
        below_or_at = bisect.bisect_right(means, x)
        if below_or_at >= p * total * (1.0 - 1e-12):
            if abs(below_or_at - p * total) <= 1e-9 * total and k + 1 < len(atoms):
                return 0.5 * (x + atoms[k + 1])
            return x
    return atoms[-1]


def ar1(rows: int, n: int, rng: np.random.Generator, phi: float = 0.6) -> np.ndarray:
    """Stationary AR(1) windows."""
    noise = rng.standard_normal((rows, n + 50))
    x = np.empty_like(noise)
    x[:, 0] = noise[:, 0] / math.sqrt(1.0 - phi * phi)
    for t in range(1, n + 50):
        x[:, t] = phi * x[:, t - 1] + noise[:, t]
    return x[:, 50:]


WINDOW_KINDS = {
    "ar1": ar1,
    "skewed": lambda rows, n, rng: rng.exponential(size=(rows, n)) ** 2,
    "heavy": lambda rows, n, rng: rng.standard_t(2, size=(rows, n)),
}


def monte_carlo_quantiles(
    means: np.ndarray, n_blocks: int, n_resamples: int, alpha: float, rng: np.random.Generator
) -> np.ndarray:
    """(K, 2) type-8 alpha/2 and 1 - alpha/2 quantiles of n_resamples resample means."""
    rows, n_values = means.shape
    sums = np.empty((rows, n_resamples))
    step = 25_000
    for start in range(0, n_resamples, step):
        size = min(step, n_resamples - start)
        picks = rng.integers(0, n_values, size=(size, n_blocks))
        flat = (np.arange(size)[:, None] * n_values + picks).ravel()
        counts = np.bincount(flat, minlength=size * n_values).reshape(size, n_values)
        sums[:, start : start + size] = means @ counts.T.astype(np.float64)
    levels = [alpha / 2.0, 1.0 - alpha / 2.0]
    return np.quantile(sums / n_blocks, levels, axis=-1, method="median_unbiased").T


# --------------------------------------------------------------------------- exact routes


@pytest.mark.parametrize(
    ("values", "n_blocks", "p"),
    [
        ([0.0, 1.0, 3.0], 2, 0.025),
        ([0.0, 1.0, 3.0], 2, 0.975),
        ([0.0, 1.0, 3.0], 2, 1.0 / 9.0),  # F = 1/9 exactly at the minimum: a flat
        ([0.0, 1.0, 3.0], 2, 3.0 / 9.0),  # a flat after the atom 0.5
        ([2.0, -1.0, 0.5, 4.0], 3, 0.1),
        ([2.0, -1.0, 0.5, 4.0], 3, 0.9),
        ([1.0, 1.0, 2.0], 3, 0.5),  # tied block means
        ([5.0, -5.0, 0.0, 0.1, 0.2, 7.0], 1, 0.3),  # M = 1: the empirical quantile
    ],
)
def test_exact_route_matches_enumeration_of_every_ordered_pick(values, n_blocks, p):
    means = np.array([values])
    got = ideal_resample_mean_quantiles(means, n_blocks, np.array([p]))[0, 0]
    assert got == pytest.approx(enumerated_quantile(values, n_blocks, p), abs=1e-12)


def test_exact_route_covers_the_short_windows_of_the_paper_rule():
    # n = 10, l = 2: N = 9, M = 5, 1287 multisets.
    assert math.comb(9 + 5 - 1, 5) <= EXACT_MAX_MULTISETS
    rng = np.random.default_rng(0)
    x = rng.standard_normal((3, 10))
    means = block_means(x, 2)
    low, high = ideal_quantiles(means, 5, 0.05)
    for k in range(3):
        values = list(means[k])
        assert low[k] == pytest.approx(enumerated_quantile(values, 5, 0.025), abs=1e-12)
        assert high[k] == pytest.approx(enumerated_quantile(values, 5, 0.975), abs=1e-12)


@pytest.mark.parametrize("p", [1.0 / 9.0**5, 0.025, 0.1, 0.4])
def test_exact_route_with_tied_block_means_matches_enumeration(p):
    # Lattice block means (many tied atoms, flats of F): N = 9, M = 5. The lower
    # quantiles here sort only the first atoms; 1/9^5 is a flat at the minimum.
    values = [0.0, 1.0, 1.0, 2.0, 2.0, 2.0, 1.0, 3.0, 2.0]
    got = ideal_resample_mean_quantiles(np.array([values]), 5, np.array([p]))[0, 0]
    assert got == pytest.approx(enumerated_quantile(values, 5, p), abs=1e-12)


def test_grid_convolution_agrees_with_enumeration():
    rng = np.random.default_rng(1)
    means = rng.standard_t(2, size=(4, 8))
    scale, standard = standardised(means)
    probabilities = np.array([0.025, 0.5, 0.975])
    exact = ideal_resample_mean_quantiles(means, 4, probabilities)  # C(11, 4) = 330
    on_grid = np.empty((4, 3))
    for k in range(4):
        convolution_quantiles(standard[k], 4, probabilities, on_grid[k])
    grid = means.mean(axis=-1)[:, None] + scale[:, None] * on_grid
    width = exact[:, 2] - exact[:, 0]
    # A discrete distribution of 330 atoms against its continuous grid version: within
    # a lattice gap or so.
    assert np.all(np.abs(grid - exact) <= 0.05 * width[:, None])


# --------------------------------------------------------------------------- properties


def test_location_scale_equivariance_for_any_finite_magnitude():
    rng = np.random.default_rng(2)
    means = block_means(ar1(20, 60, rng), 4)
    low, high = ideal_quantiles(means, 15, 0.05)
    for shift, scale in [(1e6, 1.0), (0.0, 1e200), (-3.0, 1e-200), (0.0, -2.0)]:
        moved_low, moved_high = ideal_quantiles(shift + scale * means, 15, 0.05)
        if scale < 0:  # a reflection swaps the tails
            moved_low, moved_high = moved_high, moved_low
        expected_low, expected_high = shift + scale * low, shift + scale * high
        tolerance = 1e-9 * abs(scale) * (high - low).max() + 1e-12 * abs(shift)
        assert np.allclose(moved_low, expected_low, rtol=0, atol=tolerance)
        assert np.allclose(moved_high, expected_high, rtol=0, atol=tolerance)
        assert np.all(np.isfinite(moved_low)) and np.all(np.isfinite(moved_high))


def test_constant_windows_keep_zero_width_at_their_value():
    means = np.array([[3.25] * 40, [-1e300] * 40, [0.0] * 40])
    low, high = ideal_quantiles(means, 10, 0.05)
    assert np.array_equal(low, means[:, 0]) and np.array_equal(high, means[:, 0])


def test_quantiles_are_ordered_and_inside_the_block_means():
    rng = np.random.default_rng(3)
    for kind, make in WINDOW_KINDS.items():
        means = block_means(make(200, 100, rng), 5)
        quantiles = ideal_resample_mean_quantiles(means, 20, np.array([0.01, 0.2, 0.5, 0.9]))
        assert np.all(np.diff(quantiles, axis=-1) > 0.0), kind
        assert np.all(quantiles[:, 0] > means.min(axis=-1)), kind
        assert np.all(quantiles[:, -1] < means.max(axis=-1)), kind


def test_a_window_gets_the_same_quantiles_alone_as_in_a_batch():
    rng = np.random.default_rng(4)
    means = block_means(np.concatenate([make(30, 80, rng) for make in WINDOW_KINDS.values()]), 4)
    low, high = ideal_quantiles(means, 20, 0.1)
    for k in range(0, means.shape[0], 7):
        one_low, one_high = ideal_quantiles(means[k : k + 1], 20, 0.1)
        assert one_low[0] == pytest.approx(low[k], rel=1e-12, abs=1e-12)
        assert one_high[0] == pytest.approx(high[k], rel=1e-12, abs=1e-12)


def test_saddlepoint_reports_the_roots_it_cannot_find():
    # One outlying block mean far on one side: below the bulk, r* never reaches the
    # lower quantile's z, so the saddlepoint must say so and leave the row to the grid.
    standard = standardised(np.array([[0.0] * 95 + [60.0]]))[1][0]
    rho_3 = np.mean(standard**3) / math.sqrt(20)
    assert abs(rho_3) > SKEW_LIMIT  # and the dispatcher would not even try it
    assert math.isnan(saddlepoint_quantile(standard, 20, rho_3 / 6.0, normal_quantile(0.025)))


def test_saddlepoint_root_is_a_root_of_the_tail_formula():
    rng = np.random.default_rng(5)
    means = block_means(ar1(5, 100, rng), 5)
    standard = standardised(means)[1]
    rho_3 = np.mean(standard**3, axis=-1) / math.sqrt(20)
    z = normal_quantile(0.05)
    quantile = [saddlepoint_quantile(standard[k], 20, rho_3[k] / 6.0, z) for k in range(5)]
    assert not np.isnan(quantile).any()
    for k in range(5):
        # Solve K'(theta) = x by bisection and check Phi(r*) = p there, independently.
        c = standard[k]
        lo, hi = -5.0, 5.0
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            weights = np.exp(mid * c)
            if (weights @ c) / weights.sum() < quantile[k]:
                lo = mid
            else:
                hi = mid
        theta = 0.5 * (lo + hi)
        weights = np.exp(theta * c)
        kappa = math.log(weights.mean())
        mean = (weights @ c) / weights.sum()
        variance = (weights @ c**2) / weights.sum() - mean**2
        w = math.copysign(math.sqrt(2 * 20 * (theta * mean - kappa)), theta)
        u = theta * math.sqrt(20 * variance)
        r_star = w + math.log(u / w) / w
        assert 0.5 * math.erfc(-r_star / math.sqrt(2.0)) == pytest.approx(0.05, abs=1e-7)


def test_repeated_windows_in_a_call_get_the_quantiles_of_their_first_copy():
    rng = np.random.default_rng(12)
    windows = np.concatenate([make(6, 40, rng) for make in WINDOW_KINDS.values()])
    windows[0] = 2.5  # a constant window
    windows[1, :3] += 40.0  # a lumpy one (an early jump), for the grid convolution
    means = block_means(windows, 3)
    probabilities = np.array([0.025, 0.975])
    distinct = ideal_resample_mean_quantiles(means, 13, probabilities)
    picks = rng.permutation(np.repeat(np.arange(means.shape[0]), 3))
    repeated = ideal_resample_mean_quantiles(means[picks], 13, probabilities)
    assert np.array_equal(repeated, distinct[picks])
    # the same block means with another M are another window
    mixed = ideal_resample_mean_quantiles(means[[2, 2]], np.array([13, 1]), probabilities)
    assert np.array_equal(mixed[0], distinct[2])
    assert np.array_equal(mixed[1], ideal_resample_mean_quantiles(means[2:3], 1, probabilities)[0])


def test_windows_of_several_lengths_in_one_call_match_one_length_at_a_time():
    rng = np.random.default_rng(10)
    lengths = [10, 15, 23, 35, 53, 80, 100, 100, 15]
    rows = [ar1(1, n, rng)[0] if k % 3 else rng.standard_t(2, n) for k, n in enumerate(lengths)]
    rows[4] = np.full(53, 1.5)  # a constant window among them
    blocks = [paper_block_length(n) for n in lengths]
    means = [block_means(x[None, :], b)[0] for x, b in zip(rows, blocks, strict=True)]
    padded = np.zeros((len(rows), max(m.size for m in means)))
    for k, m in enumerate(means):
        padded[k, : m.size] = m
        padded[k, m.size :] = 1e6  # ignored beyond each row's own N
    n_values = np.array([m.size for m in means])
    n_blocks = np.array([n // b for n, b in zip(lengths, blocks, strict=True)])
    probabilities = np.array([0.025, 0.3, 0.975])
    together = ideal_resample_mean_quantiles(padded, n_blocks, probabilities, n_values=n_values)
    for k, m in enumerate(means):
        alone = ideal_resample_mean_quantiles(m[None, :], int(n_blocks[k]), probabilities)[0]
        assert np.allclose(together[k], alone, rtol=0, atol=1e-9 * max(1.0, np.ptp(m)))


# --------------------------------------------------------------------------- accuracy


# The paper's rule already gives l = 5 at n = 100; l = 10 there adds a case with M = 10.
ACCURACY_SETTINGS = [(n, paper_block_length(n)) for n in (10, 15, 23, 35, 53, 80, 100)] + [
    (100, 10)
]


@pytest.mark.slow
@pytest.mark.parametrize(("n", "block_length"), ACCURACY_SETTINGS)
def test_ideal_is_closer_to_the_ideal_bootstrap_than_algorithm_1_with_1000_resamples(
    n, block_length
):
    """Median endpoint error <= 1/5 of B = 1000's (1/2 at n = 10); p99 no worse.

    Errors in units of the reference interval's width, against 200,000 resamples per window
    (one plan per setting), over AR(1), skewed and heavy-tailed windows pooled.
    """
    rng = np.random.default_rng(20_000 + 100 * n + block_length)
    alpha, n_blocks = 0.05, n // block_length
    windows = np.concatenate([make(40, n, rng) for make in WINDOW_KINDS.values()])
    means = block_means(windows, block_length)
    reference = monte_carlo_quantiles(means, n_blocks, 200_000, alpha, rng)
    width = (reference[:, 1] - reference[:, 0])[:, None]
    ideal = np.stack(ideal_quantiles(means, n_blocks, alpha), axis=-1)
    resampled = bootstrap_interval(
        windows, alpha=alpha, block_length=block_length, method="percentile", rng=rng
    )
    b1000 = np.stack([resampled.low, resampled.high], axis=-1)
    ideal_error = np.abs(ideal - reference) / width
    b1000_error = np.abs(b1000 - reference) / width
    ratio = 0.5 if n == 10 else 0.2
    assert np.median(ideal_error) <= ratio * np.median(b1000_error)
    assert np.quantile(ideal_error, 0.99) <= np.quantile(b1000_error, 0.99)


# --------------------------------------------------------------------------- bootstrap_interval


def test_ideal_interval_is_the_kernel_s_quantiles_reflected_or_shifted():
    rng = np.random.default_rng(6)
    x = ar1(6, 100, rng)
    mean = x.mean(axis=-1)
    t_low, t_high = ideal_quantiles(block_means(x - mean[:, None], 5), 20, 0.1)
    basic = bootstrap_interval(x, alpha=0.1, n_resamples=None)
    percentile = bootstrap_interval(x, alpha=0.1, n_resamples=None, method="percentile")
    assert np.allclose(basic.low, mean - t_high, rtol=0, atol=1e-12)
    assert np.allclose(basic.high, mean - t_low, rtol=0, atol=1e-12)
    assert np.allclose(percentile.low, mean + t_low, rtol=0, atol=1e-12)
    assert np.allclose(percentile.high, mean + t_high, rtol=0, atol=1e-12)
    assert np.array_equal(basic.center, mean)


def test_ideal_interval_over_a_batch_axis_and_auto_block_lengths():
    from rlci.stats import auto_block_lengths

    rng = np.random.default_rng(7)
    x = ar1(6, 80, rng, phi=0.8).reshape(2, 3, 80)
    for rule in (None, 3, "auto"):
        batch = bootstrap_interval(x, n_resamples=None, block_length=rule)
        assert batch.high.shape == (2, 3)
        for i, j in itertools.product(range(2), range(3)):
            length = rule
            if rule == "auto":
                length = int(auto_block_lengths(x[i, j]))
            one = bootstrap_interval(x[i, j], n_resamples=None, block_length=length)
            assert float(one.high) == pytest.approx(float(batch.high[i, j]), abs=1e-12)
            assert float(one.low) == pytest.approx(float(batch.low[i, j]), abs=1e-12)


def test_ideal_interval_uses_no_random_numbers():
    x = np.random.default_rng(8).standard_normal((4, 50))
    a = bootstrap_interval(x, n_resamples=None, rng=1)
    b = bootstrap_interval(x, n_resamples=None, rng=2)
    assert np.array_equal(a.low, b.low) and np.array_equal(a.high, b.high)


def test_ideal_interval_of_constant_and_huge_windows():
    x = np.array([[2.5] * 30, [1e300] * 30])
    with pytest.warns(RuntimeWarning, match=r"2 of 2 window\(s\) are constant"):
        ci = bootstrap_interval(x, n_resamples=None)
    assert np.array_equal(ci.low, x[:, 0]) and np.array_equal(ci.high, x[:, 0])
    y = np.random.default_rng(9).standard_normal(30)
    small = bootstrap_interval(y, n_resamples=None)
    huge = bootstrap_interval(y * 1e250, n_resamples=None)
    assert float(huge.high) == pytest.approx(1e250 * float(small.high), rel=1e-9)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"method": "studentized"}, r"method='studentized' has no ideal form"),
        ({"plan": "a plan"}, r"n_resamples=None \(the ideal bootstrap\) uses no resampling plan"),
    ],
)
def test_ideal_interval_refuses_what_it_cannot_do(kwargs, match):
    from rlci.stats import draw_plan

    if "plan" in kwargs:
        kwargs = {"plan": draw_plan(20, 3, 100, rng=np.random.default_rng(0))}
    with pytest.raises(ValueError, match=match):
        bootstrap_interval(np.arange(20.0), n_resamples=None, **kwargs)
