"""rlci 0.2.0's numpy implementation of the ideal (B -> infinity) block bootstrap: the oracle.

The library computes the ideal bootstrap by compiled kernels (:mod:`rlci.stats._ideal_kernels`);
this is the vectorised numpy code they replaced, kept unchanged (all windows of a batch at
once, the same routes and constants) so that tests can compare the kernels against it.
:func:`reference_interval` is ``bootstrap_interval(rows, n_resamples=None, ...)`` with it.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
from dataclasses import dataclass, fields
from statistics import NormalDist

import numpy as np

from rlci._typing import BoolArray, FloatArray, IntArray
from rlci.stats._core import Blocks, interval_rows

EXACT_MAX_MULTISETS = 4096
"""Largest C(N + M - 1, M) for which the distribution of T* is enumerated exactly."""

SKEW_LIMIT = 0.7
"""Windows whose resample mean has |skewness| = |mean(c^3)| / sqrt(M) above this (c the
standardised block means) take the grid convolution instead of the saddlepoint: there a few
extreme block means make the distribution lumpy (picked 0, 1, 2, ... times), which the
saddlepoint smooths over by up to several per cent of the interval width."""

_SAFE_SQUARES_LOW, _SAFE_SQUARES_HIGH = 2.0**-900, 2.0**900
"""Sums of squared deviations in this range are standardised without a prescale."""

_GRID_STEP = 0.02
"""Grid spacing of the convolution fallback, in standard deviations of the block means."""

_ROWS_PER_CHUNK = 1024
"""Windows per saddlepoint pass (bounds the (rows * P, N) temporaries)."""

_ENTRIES_PER_CHUNK = 1 << 22
"""Windows x (multisets or grid points) per exact or convolution pass (32 MB of float64)."""

_MAX_ITERATIONS = 8
"""Newton steps at most; the iteration typically converges in 2-3, and a root not found
by then goes to the grid convolution (it is then usually a lumpy distribution)."""

_TOLERANCE = 1e-2
"""|r*(t) - z| below which one last Newton step, taken in x, ends the search (z is a
standard-normal quantile; that step's error is of the order of this squared)."""

_SMALL_W = 1e-5
"""Below this |w|, r* uses its limit w + kappa_3 / (6 kappa_2^{3/2}) (0/0 otherwise)."""


def ideal_quantiles(
    block_means: FloatArray, n_blocks: int | IntArray, alpha: float
) -> tuple[FloatArray, FloatArray]:
    """The alpha/2 and 1 - alpha/2 quantiles of the ideal block-bootstrap resample mean.

    Parameters
    ----------
    block_means : ndarray of float64, shape (K, N)
        The N = n - l + 1 overlapping block means of each of K windows (finite).
    n_blocks : int or ndarray of int (K,)
        M = floor(n / l), the blocks per resample (>= 1), for all windows or per window.
    alpha : float
        In (0, 1); the two levels are alpha/2 and 1 - alpha/2.

    Returns
    -------
    (t_low, t_high) : ndarrays of float64, shape (K,)
        T*_{alpha/2} and T*_{1-alpha/2} of T* = (1/M) sum of M iid uniform picks from each
        row: the B -> infinity limit of Algorithm 1's lines 8-10 (see the module docstring
        for the method, the fallbacks and the convention at atoms).
    """
    probabilities = np.array([alpha / 2.0, 1.0 - alpha / 2.0])
    quantiles = ideal_resample_mean_quantiles(block_means, n_blocks, probabilities)
    return quantiles[:, 0], quantiles[:, 1]


def ideal_resample_mean_quantiles(
    block_means: FloatArray,
    n_blocks: int | IntArray,
    probabilities: FloatArray,
    n_values: IntArray | None = None,
) -> FloatArray:
    """Quantiles (K, P) of T* at each of P probabilities in (0, 1), for block means (K, N).

    ``n_values`` (K,), if given, holds each row's own number of block means: row k uses
    ``block_means[k, :n_values[k]]`` (windows of several lengths in one call, with
    ``n_blocks`` per row). The route per window: exact enumeration when C(N + M - 1, M) is
    at most :data:`EXACT_MAX_MULTISETS`; otherwise the saddlepoint, except for windows with
    a resample-mean skewness above :data:`SKEW_LIMIT` and for any root the saddlepoint does
    not find, which take the grid convolution.
    """
    rows, width = block_means.shape
    blocks = np.broadcast_to(np.asarray(n_blocks, dtype=np.intp), (rows,))
    counts = np.full(rows, width, np.intp) if n_values is None else n_values.astype(np.intp)
    if rows > 1 and _may_repeat(block_means, counts, blocks):
        # Windows often repeat within a call (tiles of several tilings updated together
        # share their histories): each distinct (block means, N, M) is solved once.
        keys = np.ascontiguousarray(
            np.concatenate([block_means, counts[:, None], blocks[:, None]], axis=-1)
        )
        row_bytes = keys.view(np.dtype((np.void, keys.dtype.itemsize * keys.shape[1])))
        _, first, where = np.unique(row_bytes.ravel(), return_index=True, return_inverse=True)
        if first.size < rows:
            distinct: FloatArray = _distinct_quantiles(
                block_means[first], blocks[first], probabilities, counts[first]
            )
            repeated: FloatArray = distinct[where.reshape(-1)]
            return repeated
    return _distinct_quantiles(block_means, blocks, probabilities, counts)


def _may_repeat(block_means: FloatArray, counts: IntArray, blocks: IntArray) -> bool:
    """False when no two rows can be equal: their fingerprints (a fixed linear form of each
    row, N and M) all differ. Equal rows have equal fingerprints, so a batch of distinct
    windows skips the row-by-row comparison."""
    form = np.cos(np.arange(block_means.shape[-1]) + 0.5)
    with np.errstate(over="ignore", invalid="ignore"):
        prints = np.einsum("ij,j->i", block_means, form) + np.pi * counts + np.e * blocks
    return bool(np.unique(prints).size < prints.size)


def _distinct_quantiles(
    block_means: FloatArray, blocks: IntArray, probabilities: FloatArray, counts: IntArray
) -> FloatArray:
    """:func:`ideal_resample_mean_quantiles` on rows with their own N (``counts``), M."""
    rows = block_means.shape[0]
    centre, scale, standard = _standardise(block_means, counts)
    out = np.zeros((rows, probabilities.size))  # constant windows: T* = centre
    varying = scale > 0.0
    exact = _exact_rows(counts, blocks, varying)
    for (n_values_, n_blocks_), members in exact.items():
        per_chunk = max(1, _ENTRIES_PER_CHUNK // _multiset_count(n_values_, n_blocks_))
        for start in range(0, members.size, per_chunk):
            part = members[start : start + per_chunk]
            out[part] = _exact_quantiles(standard[part, :n_values_], n_blocks_, probabilities)
    rest = varying.copy()
    for members in exact.values():
        rest[members] = False
    rho_3 = _third_moments(standard, counts) / np.sqrt(blocks)
    lumpy = rest & (np.abs(rho_3) > SKEW_LIMIT)
    hard = lumpy | _saddlepoint_rows(
        standard, counts, blocks, rho_3, rest & ~lumpy, out, probabilities
    )
    # By M: the transform length grows with M, so rows of a smaller M do not pay for the
    # largest one (the grid itself, and so each row's result, does not depend on the rest).
    for n_blocks in np.unique(blocks[hard]).tolist():
        chosen = np.flatnonzero(hard & (blocks == n_blocks))
        per_chunk = max(1, _ENTRIES_PER_CHUNK // (n_blocks * _grid_points(standard[chosen])))
        for start in range(0, chosen.size, per_chunk):
            part = chosen[start : start + per_chunk]
            out[part] = _convolution_quantiles(
                standard[part], counts[part], blocks[part], probabilities
            )
    result: FloatArray = centre[:, None] + scale[:, None] * out
    return result


def _exact_rows(
    counts: IntArray, blocks: IntArray, varying: BoolArray
) -> dict[tuple[int, int], IntArray]:
    """The rows of each (N, M) whose C(N + M - 1, M) multisets are few enough to enumerate."""
    codes = np.unique(counts[varying] * (int(blocks.max(initial=0)) + 1) + blocks[varying])
    exact: dict[tuple[int, int], IntArray] = {}
    for code in codes.tolist():
        n_values, n_blocks = divmod(code, int(blocks.max(initial=0)) + 1)
        if _multiset_count(n_values, n_blocks) <= EXACT_MAX_MULTISETS:
            exact[(n_values, n_blocks)] = np.flatnonzero(
                varying & (counts == n_values) & (blocks == n_blocks)
            )
    return exact


def _saddlepoint_rows(
    standard: FloatArray,
    counts: IntArray,
    blocks: IntArray,
    rho_3: FloatArray,
    selected: BoolArray,
    out: FloatArray,
    probabilities: FloatArray,
) -> BoolArray:
    """out[rows] by the saddlepoint for the ``selected`` rows; returns the rows unsolved.

    Rows go by chunks of similar N (sorted by it), each chunk trimmed to its widest row.
    """
    chosen = np.flatnonzero(selected)
    chosen = chosen[np.argsort(counts[chosen], kind="stable")]
    unsolved = np.zeros(standard.shape[0], dtype=bool)
    for start in range(0, chosen.size, _ROWS_PER_CHUNK):
        part = chosen[start : start + _ROWS_PER_CHUNK]
        width = int(counts[part].max())
        problem = _Problem.of(standard[part, :width], counts[part], blocks[part], rho_3[part])
        for k, p in enumerate(probabilities):
            out[part, k], solved = _saddlepoint_quantile(problem, float(p))
            unsolved[part] |= ~solved
    return unsolved


def _third_moments(standard: FloatArray, counts: IntArray) -> FloatArray:
    """mean_j c_j^3 per row over its own ``counts`` values (the rest are 0)."""
    third: FloatArray = np.einsum("ij,ij->i", standard * standard, standard) / counts
    return third


def _grid_points(standard: FloatArray) -> int:
    """Grid points per pick the convolution fallback needs for these rows (at least 2)."""
    spread = np.max(
        standard.max(axis=-1, initial=0.0) - standard.min(axis=-1, initial=0.0), initial=0.0
    )
    return int(spread / _GRID_STEP) + 2


def _standardise(
    block_means: FloatArray, counts: IntArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """centre, scale and (b - centre) / scale per row over its first ``counts`` values.

    The other entries of a row come out 0, as do all entries of rows with scale 0.
    """
    width = block_means.shape[-1]
    ragged = bool((counts != width).any())
    valid = np.arange(width) < counts[:, None] if ragged else None
    values = block_means if valid is None else np.where(valid, block_means, 0.0)
    centre = values.sum(axis=-1) / counts
    deviations = values - centre[:, None]
    if valid is not None:
        deviations *= valid
    with np.errstate(over="ignore"):
        squares = np.einsum("ij,ij->i", deviations, deviations)
    prescale = np.ones_like(centre)
    extreme = ~((squares > _SAFE_SQUARES_LOW) & (squares < _SAFE_SQUARES_HIGH))
    if extreme.any():
        # An exact power-of-two prescale keeps the squares finite and normal; all-zero rows
        # (constant windows) keep scale 0.
        peak = np.abs(deviations[extreme]).max(axis=-1, initial=0.0)
        prescale[extreme] = np.where(peak > 0.0, np.ldexp(1.0, np.frexp(peak)[1]), 1.0)
        deviations[extreme] /= prescale[extreme, None]
        squares[extreme] = np.einsum("ij,ij->i", deviations[extreme], deviations[extreme])
    sd = np.sqrt(squares / counts)
    deviations /= np.where(sd > 0.0, sd, 1.0)[:, None]
    scale: FloatArray = np.where(sd > 0.0, sd * prescale, 0.0)
    return centre, scale, deviations


# --------------------------------------------------------------------------- saddlepoint


@dataclass
class _Problem:
    """The root finds of one probability still running, one per window."""

    row: IntArray  # the window of each root find still running
    c: FloatArray  # (A, N) its standardised block means, 0-padded beyond its own N_k
    padding: FloatArray  # N - N_k: the padded zeros, each adding exp(0) = 1 to sum_j w_j
    n_values: FloatArray  # N_k
    n_blocks: FloatArray  # M_k
    skew: FloatArray  # rho_3 / 6 = mean(c^3) / (6 sqrt(M)), the limit of r* - w at 0
    theta: FloatArray  # current tilt (t = M theta)
    low: FloatArray  # bracket: r* < z is known at low ...
    high: FloatArray  # ... and r* > z at high

    @classmethod
    def of(
        cls, standard: FloatArray, counts: IntArray, blocks: IntArray, rho_3: FloatArray
    ) -> _Problem:
        """The problems of these rows before a probability is chosen (theta and brackets 0)."""
        rows = standard.shape[0]
        zeros = np.zeros(rows)
        return cls(
            np.arange(rows), standard, (standard.shape[-1] - counts).astype(np.float64),
            counts.astype(np.float64), blocks.astype(np.float64), rho_3 / 6.0,
            zeros, zeros, zeros,
        )  # fmt: skip

    def keep(self, mask: BoolArray) -> _Problem:
        """The problems where ``mask`` holds."""
        return _Problem(*(getattr(self, f.name)[mask] for f in fields(self)))


@dataclass(frozen=True)
class _Evaluation:
    """r*, its slope and the tilted cumulants kappa', kappa'' and kappa''' at each theta."""

    r_star: FloatArray
    slope: FloatArray
    mean: FloatArray
    variance: FloatArray
    cumulant3: FloatArray


def _evaluate(roots: _Problem) -> _Evaluation:
    """r*(theta), d r*/d theta and the tilted cumulants of each problem.

    With kappa(theta) = log mean_j exp(theta c_j) and K(t) = M kappa(t/M):
    w^2 = 2 M (theta kappa' - kappa), u = theta sqrt(M kappa''), r* = w + log(u/w) / w;
    with w' = M theta kappa'' / w and u' = sqrt(M kappa'') (1 + theta kappa''' / (2
    kappa'')), the slope is d r*/d theta = w' (1 - (1 + log(u/w)) / w^2) + u' / (u w).
    """
    theta, c, m = roots.theta, roots.c, roots.n_blocks
    weights = np.exp(theta[:, None] * c)
    # Padded zeros add exactly 1 each to the total and nothing to the moments. The real
    # part of the total is at least 1 (some c_j has the sign of theta or is 0), so the
    # subtraction loses no precision that matters.
    total = weights.sum(axis=-1) - roots.padding
    weights *= c  # now w_j c_j; no stored powers of c, so dropping finished rows is cheap
    mean = weights.sum(axis=-1) / total
    second = np.einsum("ij,ij->i", weights, c) / total
    weights *= c
    third = np.einsum("ij,ij->i", weights, c) / total
    variance = np.maximum(second - mean * mean, 0.0)
    cumulant3 = third - mean * (3.0 * second - 2.0 * mean * mean)
    kappa = np.log(total / roots.n_values)
    w_squared = np.maximum(2.0 * m * (theta * mean - kappa), 0.0)
    w = np.copysign(np.sqrt(w_squared), theta)
    root_variance = np.sqrt(m * variance)
    u = theta * root_variance
    small = np.abs(w) < _SMALL_W
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        log_ratio = np.log(u / w)
        r_star = np.where(small, w + roots.skew, w + log_ratio / w)
        dw = m * theta * variance / w
        du = root_variance + theta * m * cumulant3 / (2.0 * root_variance)
        slope = np.where(
            small, root_variance, dw * (1.0 - (1.0 + log_ratio) / w_squared) + du / (u * w)
        )
    return _Evaluation(r_star, slope, mean, variance, cumulant3)


def _newton_step(roots: _Problem, residual: FloatArray, slope: FloatArray) -> None:
    """Update the brackets and take a safeguarded Newton step (in place)."""
    theta = roots.theta
    # Where r* stops increasing (slope <= 0) the formula has left its valid range, where
    # the extreme atoms dominate: such points count as beyond the root, on their side of 0.
    invalid = ~(slope > 0.0) | ~np.isfinite(residual)
    below = np.where(invalid, theta < 0.0, residual < 0.0)
    roots.low = np.where(below, np.maximum(roots.low, theta), roots.low)
    roots.high = np.where(below, roots.high, np.minimum(roots.high, theta))
    with np.errstate(divide="ignore", invalid="ignore"):
        newton = theta - residual / slope
    # At most doubling |theta| (or 1/sqrt(M) from 0) per step.
    limit = np.maximum(np.abs(theta), 1.0 / np.sqrt(roots.n_blocks))
    newton = np.clip(newton, theta - limit, theta + limit)
    bounded = np.isfinite(roots.low) & np.isfinite(roots.high)
    outward = np.where(np.isfinite(roots.low), roots.low + limit, roots.high - limit)
    fallback = np.where(bounded, 0.5 * (roots.low + roots.high), outward)
    inside = ~invalid & (newton > roots.low) & (newton < roots.high)
    roots.theta = np.where(inside, newton, fallback)


def _first_tilt(z: float, skew: FloatArray, n_blocks: FloatArray) -> FloatArray:
    """The root of r* = z to second order: r* ~ w + rho_3 / 6 near 0, and with
    kappa(theta) ~ theta^2 / 2 + mean(c^3) theta^3 / 6, w ~ theta sqrt(M) (1 + mean(c^3)
    theta / 3); ``skew`` is rho_3 / 6 = mean(c^3) / (6 sqrt(M)).
    """
    shifted = (z - skew) / np.sqrt(n_blocks)
    start: FloatArray = shifted * (1.0 - 2.0 * skew * (z - skew))
    return start


def _saddlepoint_quantile(problem: _Problem, probability: float) -> tuple[FloatArray, BoolArray]:
    """The p-quantile (rows,) of the standardised T* by solving r*(theta) = Phi^{-1}(p).

    Returns the quantiles and a mask of the rows solved; an unsolved row (no root where r*
    increases, or no convergence) is left to the caller.
    """
    z = NormalDist().inv_cdf(probability)
    left = z < problem.skew  # r*(0) = rho_3 / 6: the root lies on the side of 0 where z is
    roots = dataclasses.replace(
        problem,
        theta=_first_tilt(z, problem.skew, problem.n_blocks),
        low=np.where(left, -np.inf, 0.0),
        high=np.where(left, 0.0, np.inf),
    )
    quantile = np.full(problem.row.size, np.nan)
    for _ in range(_MAX_ITERATIONS):
        if roots.row.size == 0:
            break
        at = _evaluate(roots)
        residual = at.r_star - z
        done = (np.abs(residual) < _TOLERANCE) & (at.slope > 0.0)
        # Near the root the last Newton step is exact to O(residual^2): take it in x
        # directly, x(theta + d) = kappa' + kappa'' d + kappa''' d^2 / 2, saving a pass.
        last = -residual[done] / at.slope[done]
        quantile[roots.row[done]] = at.mean[done] + last * (
            at.variance[done] + 0.5 * last * at.cumulant3[done]
        )
        _newton_step(roots, residual, at.slope)
        # A bracket shrunk to nothing without a root: r* jumps over z there.
        span = roots.high - roots.low
        stuck = ~done & (span <= 1e-12 * np.maximum(1.0, np.abs(roots.theta)))
        if done.any() or stuck.any():
            roots = roots.keep(~done & ~stuck)
    return quantile, ~np.isnan(quantile)


# --------------------------------------------------------------------------- convolution


def _fast_length(length: int) -> int:
    """The smallest 2^a 3^b 5^c >= length (a fast FFT size)."""
    best = 1 << max(0, (length - 1).bit_length())
    threes = 1
    while threes < best:
        fives = threes
        while fives < best:
            rest = -(-length // fives)  # ceil(length / fives)
            best = min(best, fives << max(0, (rest - 1).bit_length()))
            fives *= 5
        threes *= 3
    return best


def _convolution_quantiles(
    standard: FloatArray, counts: IntArray, blocks: IntArray, probabilities: FloatArray
) -> FloatArray:
    """Quantiles (rows, P) of the standardised T* from its distribution on a fine grid.

    Row k has its ``counts[k]`` block means first (the rest is ignored) and M =
    ``blocks[k]``. Each block mean's probability 1/N is split between the two nearest
    points of a grid of spacing h = :data:`_GRID_STEP` (in standard deviations of the block
    means), in proportion to its distance from them: the mean stays exact and a pick's
    variance grows by at most h^2/4. The M-fold convolution of that grid distribution is
    the M-th power of its discrete Fourier transform, zero-padded so that nothing wraps
    around. The quantile interpolates the distribution function linearly within a grid cell.
    """
    rows, width = standard.shape
    step = _GRID_STEP
    # The padding is 0, inside [min, max] of each row's standardised values (mean 0).
    lowest = standard.min(axis=-1, initial=0.0)
    position = (standard - lowest[:, None]) / step
    cell = np.floor(position).astype(np.intp)
    fraction = position - cell
    share = np.where(np.arange(width) < counts[:, None], 1.0 / counts[:, None], 0.0)
    n_grid = int(cell.max(initial=0)) + 2
    flat = (np.arange(rows)[:, None] * n_grid + cell).ravel()
    mass = np.bincount(flat, ((1.0 - fraction) * share).ravel(), rows * n_grid)
    mass += np.bincount(flat + 1, (fraction * share).ravel(), rows * n_grid)
    support = int(blocks.max(initial=1)) * (n_grid - 1) + 1
    size = _fast_length(support)
    spectrum = np.fft.rfft(mass.reshape(rows, n_grid), size, axis=-1)
    sums = np.fft.irfft(spectrum ** blocks[:, None], size, axis=-1)[:, :support]
    # Round-off leaves tiny negative masses far in the tails; they carry no information.
    cumulative = np.cumsum(np.maximum(sums, 0.0), axis=-1)
    cumulative /= cumulative[:, -1:]
    out = np.empty((rows, probabilities.size))
    every = np.arange(rows)
    for k, p in enumerate(probabilities):
        index = np.minimum((cumulative < p).sum(axis=-1), support - 1)
        above = cumulative[every, index]
        below = np.where(index > 0, cumulative[every, np.maximum(index - 1, 0)], 0.0)
        within = (p - below) / np.where(above > below, above - below, 1.0)
        # Grid point j carries the mass of the cell [j - 1/2, j + 1/2] (in units of h).
        out[:, k] = lowest + (index - 0.5 + within) * step / blocks
    return out


# --------------------------------------------------------------------------- exact


def _multiset_count(n_values: int, n_blocks: int) -> int:
    """C(N + M - 1, M): the number of multisets of M picks from N block means."""
    return math.comb(n_values + n_blocks - 1, n_blocks)


@functools.lru_cache(maxsize=32)
def _multisets(n_values: int, n_blocks: int) -> tuple[FloatArray, np.ndarray]:
    """Counts (C, N) of every multiset of M picks and its multinomial weight M!/prod c_j!.

    The weights are integers (int64) summing to N^M, so atoms' cumulative probabilities
    are compared exactly.
    """
    combos = np.array(
        list(itertools.combinations_with_replacement(range(n_values), n_blocks)), dtype=np.intp
    ).reshape(-1, n_blocks)
    counts = np.zeros((combos.shape[0], n_values))
    np.add.at(counts, (np.arange(combos.shape[0])[:, None], combos), 1.0)
    factorials = np.array([math.factorial(k) for k in range(n_blocks + 1)], dtype=np.int64)
    weights = math.factorial(n_blocks) // np.prod(
        factorials[counts.astype(np.intp)], axis=-1, dtype=np.int64
    )
    counts.setflags(write=False)
    weights.setflags(write=False)
    return counts, weights


def _exact_quantiles(standard: FloatArray, n_blocks: int, probabilities: FloatArray) -> FloatArray:
    """Quantiles (rows, P) of the standardised T* by enumerating its distribution.

    F^{-1}(p) = the smallest atom x with F(x) >= p; where F(x) = p exactly, the midpoint of
    x and the next atom (the B -> infinity behaviour of Algorithm 1's type-8 quantile).

    For p <= 1/2 only the atoms that can decide the quantile are sorted: whatever the block
    means, the h smallest atoms weigh at least the h smallest multinomial weights, so the
    first h + 1 order statistics (one partition, then a sort of those) hold the atom
    reached and the next one. The result is the full sort's: every atom below the (h+1)-th
    order statistic is among them, in the same stable order, and ties at that statistic
    only ever meet the search as equal values.
    """
    counts, weights = _multisets(standard.shape[-1], n_blocks)
    means = (standard @ counts.T) / n_blocks  # (rows, C)
    total = int(weights.sum())
    # Mass counts are integers: F(x) = p exactly only if p N^M is (numerically) one.
    tolerance = 1e-9 * total
    out = np.empty((standard.shape[0], probabilities.size))
    full: tuple[FloatArray, IntArray] | None = None
    for k, p in enumerate(probabilities):
        target = float(p) * total
        prefix = (
            _prefix_length(standard.shape[-1], n_blocks, target - tolerance) if p <= 0.5 else None
        )
        if prefix is None:
            if full is None:
                order = np.argsort(means, axis=-1, kind="stable")
                full = np.take_along_axis(means, order, axis=-1), np.cumsum(weights[order], axis=-1)
            atoms, cumulative = full
        else:
            candidates = np.argpartition(means, prefix - 1, axis=-1)[:, :prefix]
            candidates.sort(axis=-1)  # index order, so that the sort below is the stable one
            values = np.take_along_axis(means, candidates, axis=-1)
            within = np.argsort(values, axis=-1, kind="stable")
            atoms = np.take_along_axis(values, within, axis=-1)
            cumulative = np.cumsum(
                weights[np.take_along_axis(candidates, within, axis=-1)], axis=-1
            )
        out[:, k] = _exact_quantile(atoms, cumulative, target, tolerance, means.shape[-1] - 1)
    return out


def _prefix_length(n_values: int, n_blocks: int, threshold: float) -> int | None:
    """h + 1 for the least h whose h smallest weights sum to at least ``threshold`` (so
    that the p-quantile's atom is among the h smallest and the next atom is the (h+1)-th),
    or None when that is most of them anyway."""
    smallest = _ascending_weight_sums(n_values, n_blocks)
    h = int(np.searchsorted(smallest, threshold, side="left")) + 1
    return h + 1 if h + 1 < smallest.size // 2 else None


@functools.lru_cache(maxsize=32)
def _ascending_weight_sums(n_values: int, n_blocks: int) -> np.ndarray:
    """Partial sums of the multisets' multinomial weights taken in increasing order."""
    sums = np.cumsum(np.sort(_multisets(n_values, n_blocks)[1]))
    sums.setflags(write=False)
    return sums


def _exact_quantile(
    atoms: FloatArray, cumulative: np.ndarray, target: float, tolerance: float, last: int
) -> FloatArray:
    """The quantile at ``target`` mass from the sorted atoms (or their first ones) and
    their cumulative integer weights; ``last`` is the index of the largest atom of all."""
    end = atoms.shape[-1] - 1
    first = np.minimum((cumulative < target - tolerance).sum(axis=-1), end)
    value = np.take_along_axis(atoms, first[:, None], axis=-1)[:, 0]
    reached = np.take_along_axis(cumulative, first[:, None], axis=-1)[:, 0]
    following = np.take_along_axis(atoms, np.minimum(first + 1, end)[:, None], axis=-1)[:, 0]
    # On a flat of F (mass exactly p below and at x, and a distinct next atom): midpoint.
    flat = (np.abs(reached - target) <= tolerance) & (following > value) & (first < last)
    picked: FloatArray = np.where(flat, 0.5 * (value + following), value)
    return picked


# --------------------------------------------------------------------------- intervals


@dataclass(frozen=True)
class ReferenceIdeal:
    """The ideal bootstrap of 0.2.0 as a BootstrapDistribution (mean quantiles only)."""

    alpha: float

    def mean_quantiles(self, blocks: Blocks) -> tuple[FloatArray, FloatArray]:
        """T*_{alpha/2} and T*_{1-alpha/2} of the centred resample mean, (K,) each."""
        return ideal_quantiles(blocks.means, blocks.n_blocks, self.alpha)

    def studentized_quantiles(self, blocks: Blocks) -> tuple[FloatArray, FloatArray]:
        """Not available."""
        raise ValueError("no studentized ideal bootstrap")


def reference_interval(
    rows: FloatArray, block_length: int, alpha: float, method: str
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """low, high, center of windows (K, n) by 0.2.0's ideal bootstrap (interval_rows)."""
    rows = np.atleast_2d(np.asarray(rows, dtype=np.float64))
    n_blocks = rows.shape[-1] // block_length
    return interval_rows(rows, block_length, n_blocks, ReferenceIdeal(alpha), method)
