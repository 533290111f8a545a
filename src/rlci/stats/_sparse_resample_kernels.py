"""Compiled kernels of the sparse-weight estimator's bootstrap: resample sums and their quantiles.

The moving-block bootstrap of the query path
(:func:`rlci.stats._sparse_bounds_kernels.compute_bounds`) on the history grid: each plan's
picks in ascending block order (:func:`picks_from_counts`), the resample sums of CHUNK
windows at a time (:func:`resample_bounds`), and the two pairs of order statistics that
the type-8 quantile rule of :mod:`rlci.stats._quantile` interpolates
(:func:`order_statistics`), selected without sorting.
"""

from __future__ import annotations

import math

import numpy as np

from rlci._jit import compiled
from rlci.stats._sparse_common import BASIC, lerp


@compiled
def picks_from_counts(counts_t: np.ndarray, out: np.ndarray) -> None:
    """The picks (B, M) of a plan from its transposed counts (N, B), ascending per resample.

    Resample b picks block k ``counts_t[k, b]`` times; summing its picks in this order
    depends on the counts only, so a plan restored from its stored counts sums the same.
    """
    n_starts, n_resamples = counts_t.shape
    m = np.zeros(n_resamples, dtype=np.int64)
    for k in range(n_starts):
        for b in range(n_resamples):
            for _ in range(int(counts_t[k, b])):
                out[b, m[b]] = k
                m[b] += 1


@compiled
def _select_pair(buffers: np.ndarray, row: int, count: int, k: int) -> tuple[float, float]:
    """The k-th and (k + 1)-th smallest (0-based) of buffers[row, :count].

    Quickselect with three-way partitions (below, equal to, above a median-of-three pivot)
    written without branches on the values (counts advance by comparisons), so its cost
    does not depend on mispredictions; rows 2 and 3 of ``buffers`` are its scratch, and
    ``row`` (0 or 1) is overwritten. The middle part always holds the pivot, so every
    pass shrinks the part searched.
    """
    current, spare_a, spare_b = row, 2, 3
    above_min = np.inf  # the smallest value known to lie above the part searched
    n = count
    while True:
        values = buffers[current]
        a, b, c = values[0], values[n // 2], values[n - 1]
        pivot = max(min(a, b), min(max(a, b), c))
        less, more = buffers[spare_a], buffers[spare_b]
        n_less = 0
        n_more = 0
        for i in range(n):
            v = values[i]
            less[n_less] = v
            more[n_more] = v
            n_less += v < pivot
            n_more += v > pivot
        n_equal = n - n_less - n_more
        if k < n_less:
            above_min = pivot
            current, spare_a = spare_a, current
            n = n_less
        elif k < n_less + n_equal:
            if k + 1 < n_less + n_equal:
                return pivot, pivot
            following = above_min
            for i in range(n_more):
                following = min(following, more[i])
            return pivot, following
        else:
            k -= n_less + n_equal
            current, spare_b = spare_b, current
            n = n_more


@compiled
def order_statistics(
    sums: np.ndarray,
    lower_index: int,
    upper_index: int,
    z_low: float,
    z_high: float,
    buffers: np.ndarray,
) -> tuple[float, float, float, float]:
    """The order statistics lo, lo + 1, hi, hi + 1 (0-based) of ``sums`` (B,).

    Exact whatever the values: if at least lo + 2 values are <= t, for any t, the lo + 2
    smallest are among them. t is the mean - ``z_low`` standard deviations of every 8th
    value (about three times lo + 2 candidates for normal-looking sums); when too few
    fall below it, all B values are the candidates. Likewise above with ``z_high``.
    ``buffers`` (4, B) is scratch.
    """
    n = sums.size
    total = 0.0
    squares = 0.0
    for b in range(0, n, 8):
        total += sums[b]
        squares += sums[b] * sums[b]
    sampled = (n + 7) // 8
    mean = total / sampled
    sd = math.sqrt(max(squares / sampled - mean * mean, 0.0))
    low_edge = mean - z_low * sd
    high_edge = mean + z_high * sd
    below, above = buffers[0], buffers[1]
    n_below = 0
    n_above = 0
    for b in range(n):
        v = sums[b]
        below[n_below] = v
        above[n_above] = v
        n_below += v <= low_edge
        n_above += v >= high_edge
    if n_below < lower_index + 2:
        below[:n] = sums
        n_below = n
    if n_above < n - upper_index:
        above[:n] = sums
        n_above = n
    low_a, low_b = _select_pair(buffers, 0, n_below, lower_index)
    # the value at position hi of all n is at position n_above - (n - hi) of those above
    high_a, high_b = _select_pair(buffers, 1, n_above, n_above - (n - upper_index))
    return low_a, low_b, high_a, high_b


CHUNK = 16
"""Windows of one (run, grid length) resampled together: their block sums side by side, so
each pick of the plan is one contiguous load of CHUNK values (a (B, CHUNK) sum buffer)."""


@compiled
def _resample_sums(
    blocks: np.ndarray,
    rows: np.ndarray,
    picks: np.ndarray,
    start: int,
    n_blocks: int,
    out: np.ndarray,
) -> None:
    """out[q, b] = sum over m of blocks[rows[q], picks[start + b M + m]], m ascending.

    Four (or two) windows share each pick load; their running sums stay in registers.
    """
    n_resamples = out.shape[1]
    q = 0
    while q + 4 <= rows.size:
        s0, s1, s2, s3 = (
            blocks[rows[q]],
            blocks[rows[q + 1]],
            blocks[rows[q + 2]],
            blocks[rows[q + 3]],
        )
        for b in range(n_resamples):
            a0 = a1 = a2 = a3 = 0.0
            base = start + b * n_blocks
            for m in range(n_blocks):
                j = np.uint32(picks[base + m])
                a0 += s0[j]
                a1 += s1[j]
                a2 += s2[j]
                a3 += s3[j]
            out[q, b] = a0
            out[q + 1, b] = a1
            out[q + 2, b] = a2
            out[q + 3, b] = a3
        q += 4
    if q + 2 <= rows.size:
        s0, s1 = blocks[rows[q]], blocks[rows[q + 1]]
        for b in range(n_resamples):
            a0 = a1 = 0.0
            base = start + b * n_blocks
            for m in range(n_blocks):
                j = np.uint32(picks[base + m])
                a0 += s0[j]
                a1 += s1[j]
            out[q, b] = a0
            out[q + 1, b] = a1
        q += 2
    while q < rows.size:
        s0 = blocks[rows[q]]
        for b in range(n_resamples):
            a0 = 0.0
            base = start + b * n_blocks
            for m in range(n_blocks):
                a0 += s0[np.uint32(picks[base + m])]
            out[q, b] = a0
        q += 1


@compiled
def resample_bounds(
    boot: np.ndarray,
    boot_mean: np.ndarray,
    boot_sums: np.ndarray,
    keys: np.ndarray,
    classes: np.ndarray,
    n_weights: int,
    low_f: np.ndarray,
    high_f: np.ndarray,
    center_f: np.ndarray,
    grid: np.ndarray,
    block_lengths: np.ndarray,
    scales: np.ndarray,
    picks: np.ndarray,
    pick_offsets: np.ndarray,
    n_resamples: int,
    lower_index: int,
    lower_weight: float,
    upper_index: int,
    upper_weight: float,
    method: int,
    z_low: float,
    z_high: float,
) -> None:
    """The bootstrap bounds of the windows ``boot`` (rows of ``boot_sums``) from their block sums.

    Windows of one run and grid length are resampled CHUNK at a time with that run's plan.
    """
    n_boot = boot.size
    group = np.empty(n_boot, dtype=np.int64)
    for i in range(n_boot):
        k = boot[i]
        group[i] = (keys[k] // n_weights) * grid.size + classes[k]
    order = np.argsort(group * n_boot + np.arange(n_boot))  # groups contiguous
    sums = np.empty((CHUNK, n_resamples))
    buffers = np.empty((4, n_resamples))
    i = 0
    while i < n_boot:
        first = boot[order[i]]
        c = classes[first]
        run = keys[first] // n_weights
        e = 1
        while e < CHUNK and i + e < n_boot and group[order[i + e]] == group[order[i]]:
            e += 1
        m_blocks = grid[c] // block_lengths[c]
        start = pick_offsets[c] + run * n_resamples * m_blocks
        _resample_sums(boot_sums, order[i : i + e], picks, start, m_blocks, sums)
        for q in range(e):
            a, b_, c_, d = order_statistics(
                sums[q], lower_index, upper_index, z_low, z_high, buffers
            )
            t_low = lerp(a, b_, lower_weight, a) * scales[c]
            t_high = lerp(c_, d, upper_weight, d) * scales[c]
            key = keys[boot[order[i + q]]]
            mean = boot_mean[order[i + q]]
            if method == BASIC:
                low_f[key] = mean + -t_high
                high_f[key] = mean + -t_low
            else:
                low_f[key] = mean + t_low
                high_f[key] = mean + t_high
            center_f[key] = mean
        i += e
