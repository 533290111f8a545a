"""Compiled kernel of the sparse-weight estimator's bounds: one route per class of dirty weight.

:func:`compute_bounds` serves the classes of :mod:`rlci.stats._sparse_dirty_kernels`: the
``unvisited`` interval of a short history, the closed-form normal interval, a bound moved
with its history's mean (re-centring), or the moving-block bootstrap of its last grid
length values, whose block sums it hands to
:func:`rlci.stats._sparse_resample_kernels.resample_bounds`.
"""

from __future__ import annotations

import math

import numpy as np

from rlci._jit import compiled, pairwise_sum
from rlci.stats._sparse_common import clamped, einsum_dot, needs_rescale, power_of_two_scale
from rlci.stats._sparse_dirty_kernels import NORMAL, RECENTRE, SHORT, grid_floor
from rlci.stats._sparse_history_kernels import window_into
from rlci.stats._sparse_resample_kernels import resample_bounds


@compiled
def _window_mean(x: np.ndarray, length: int, scratch: np.ndarray) -> float:
    """:func:`rlci.stats._core.window_mean` of x[:length] (huge windows scaled first)."""
    mean = pairwise_sum(x, 0, length) / length
    if math.isfinite(mean):
        return mean
    peak = 0.0
    for t in range(length):
        peak = max(peak, abs(x[t]))
    scale = power_of_two_scale(peak)
    for t in range(length):
        scratch[t] = x[t] / scale
    return pairwise_sum(scratch, 0, length) / length * scale


@compiled
def _moved(before: float, old_center: float, center: float) -> float:
    """A bound shifted by center - old_center; where that overflows, by quarters (clamped)."""
    after = before + (center - old_center)
    if not math.isfinite(after) and math.isfinite(before):
        quarter = center / 4.0 + (before / 4.0 - old_center / 4.0)
        after = clamped(quarter * 4.0, math.isfinite(quarter))
    return after


@compiled
def _normal_into(
    history: np.ndarray, row: int, n: int, z: float, scratch: np.ndarray
) -> tuple[float, float, float]:
    """(low, high, center) of ``CachedBounds._normal`` for one ring row holding n values."""
    window = history.shape[1]
    peak = 0.0
    for t in range(window):
        peak = max(peak, abs(history[row, t]))
    scale = power_of_two_scale(peak)
    for t in range(window):
        scratch[t] = history[row, t] / scale
    mean = pairwise_sum(scratch, 0, window) / n
    for t in range(window):
        scratch[t] = scratch[t] - mean if t < n else 0.0
    sd = math.sqrt(einsum_dot(scratch, 0, scratch, 0, window) / (n - 1))
    half = z * sd / math.sqrt(n)
    low = mean - half
    high = mean + half
    return (
        clamped(low * scale, math.isfinite(low)),
        clamped(high * scale, math.isfinite(high)),
        mean * scale,
    )


@compiled
def compute_bounds(
    keys: np.ndarray,
    classes: np.ndarray,
    skip: np.ndarray,
    n_weights: int,
    history: np.ndarray,
    filled: np.ndarray,
    slot: np.ndarray,
    current: np.ndarray,
    since: np.ndarray,
    fresh: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    center: np.ndarray,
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
    half_width: float,
    z: float,
    z_low: float,
    z_high: float,
) -> np.ndarray:
    """Bounds of the classified dirty keys into the cache; the entries left to Python.

    Bootstraps of grid index g with ``skip[g]`` (computed in Python before this call) are
    not touched; windows whose centred peak needs a power-of-two rescaling (rare) are
    returned, not computed. Run r's picks of grid index g are the (B, M) block at
    ``picks[pick_offsets[g] + r B M]``; ``z_low`` and ``z_high`` are the selection's
    thresholds (:func:`order_statistics`).
    """
    window = history.shape[1]
    slot_f = slot.ravel()
    current_f = current.ravel()
    since_f = since.ravel()
    fresh_f = fresh.ravel()
    low_f, high_f, center_f = low.ravel(), high.ravel(), center.ravel()
    x = np.empty(window)
    scratch = np.empty(window)
    left = np.empty(keys.size, dtype=np.int64)
    n_left = 0
    # bootstraps to resample: their entry, window mean and block sums
    boot = np.empty(keys.size, dtype=np.int64)
    boot_mean = np.empty(keys.size)
    boot_sums = np.empty((keys.size, window))
    n_boot = 0
    for k in range(keys.size):
        key = keys[k]
        c = classes[k]
        row = slot_f[key]
        if c == SHORT:  # the unvisited interval: current value +- half_width
            value = current_f[key]
            finite = math.isfinite(half_width)
            low_f[key] = clamped(value - half_width, finite)
            high_f[key] = clamped(value + half_width, finite)
            center_f[key] = value
        elif c == NORMAL:
            bounds = _normal_into(history, row, min(filled[row], window), z, scratch)
            low_f[key] = bounds[0]
            high_f[key] = bounds[1]
            center_f[key] = bounds[2]
        elif c == RECENTRE:
            length = grid[grid_floor(grid, min(filled[row], window))]
            window_into(x, history, row, filled[row], length)
            mean = _window_mean(x, length, scratch)
            old = center_f[key]
            low_f[key] = _moved(low_f[key], old, mean)
            high_f[key] = _moved(high_f[key], old, mean)
            center_f[key] = mean
        elif skip[c]:
            continue
        else:
            length = grid[c]
            window_into(x, history, row, filled[row], length)
            mean = pairwise_sum(x, 0, length) / length
            extreme, constant = extreme_or_constant(x, length, mean)
            if extreme:
                left[n_left] = k
                n_left += 1
                continue
            since_f[key] = 0
            if constant:
                low_f[key] = x[0]
                high_f[key] = x[0]
                center_f[key] = x[0]
            else:  # (the ideal-bootstrap seam: ideal_window_interval(x[:length], ...) here)
                _block_sums_into(boot_sums[n_boot], x, mean, length, block_lengths[c])
                boot[n_boot] = k
                boot_mean[n_boot] = mean
                n_boot += 1
        fresh_f[key] = True
    resample_bounds(
        boot[:n_boot], boot_mean, boot_sums, keys, classes, n_weights, low_f, high_f,
        center_f, grid, block_lengths, scales, picks, pick_offsets, n_resamples, lower_index,
        lower_weight, upper_index, upper_weight, method, z_low, z_high,
    )  # fmt: skip
    return left[:n_left]


@compiled
def extreme_or_constant(x: np.ndarray, length: int, mean: float) -> tuple[bool, bool]:
    """Whether x[:length] centred needs a power-of-two rescaling, and whether it is constant.

    Extreme: the peak |x - mean| outside (2^-100, 2^100) and not 0, or a NaN difference
    (an overflowed mean; ``np.max`` propagates it), as the numpy fused path decides.
    """
    peak = 0.0
    undefined = False
    constant = True
    for t in range(length):
        gap = abs(x[t] - mean)
        if math.isnan(gap):
            undefined = True
        elif gap > peak:
            peak = gap
        constant = constant and x[t] == x[0]
    return undefined or needs_rescale(peak), constant


@compiled
def _block_sums_into(out: np.ndarray, x: np.ndarray, mean: float, length: int, block: int) -> None:
    """Block sums of the centred x[:length] into out[:length - block + 1] (_core.block_sums).

    From the sequential cumulative sum (np.cumsum), differenced in place from the top.
    """
    running = 0.0
    for t in range(length):
        running += x[t] - mean
        out[t] = running
    for j in range(length - block, 0, -1):
        out[j + block - 1] -= out[j - 1]
    for j in range(length - block + 1):
        out[j] = out[j + block - 1]
