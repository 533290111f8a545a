"""Compiled kernels of the sparse-weight estimator: its histories, its query path, its detector.

The estimator of section 4.2 is called once per agent step with a few hundred changed
weights and about a thousand queried ones; as numpy calls on arrays of tens of elements
that is per-call overhead. These numba kernels do the same arithmetic in loops:

- the history pool (:class:`rlci.stats._histories.Histories`): appends, lengths, windows,
  forgetting;
- the query path: which queried weights are dirty, which (run, grid length) plans they
  need, and their bounds (the ``unvisited`` interval of short histories, the closed-form
  normal interval, re-centring, and the moving-block bootstrap on the history grid with
  the type-8 quantile rule of :mod:`rlci.stats._quantile`);
- :func:`rlci.stats.level_shift_test`'s statistic for one window.

Bit-for-bit rules. Means are numpy's pairwise sums (:func:`rlci._jit.pairwise_sum`), sums of
squares are numpy's einsum order (:func:`einsum_dot`), cumulative sums are sequential as
in ``np.cumsum``: so windows, means, block sums, the normal interval and the level-shift
statistic are those of the numpy code bit for bit. The resample sums are gathered from
each plan's picks in ascending block order (:func:`picks_from_counts`): the same numbers
as the count-matrix product up to the summation order of BLAS (last bits).

Random numbers never enter a kernel: plans are drawn in Python (``PlanCache``) between
:func:`classify_dirty` (which plans a call needs) and :func:`compute_bounds`.
"""

from __future__ import annotations

import math

import numpy as np

from rlci._jit import compiled, pairwise_sum

NEVER = np.int32(np.iinfo(np.int32).max)
"""``since`` of a weight never bootstrapped (as in :mod:`rlci.stats._histories`)."""

SAFE_MAGNITUDE = 2.0**100
"""As :data:`rlci.stats._core.SAFE_MAGNITUDE`: centred peaks outside (2^-100, 2^100) rescale."""

FLOAT_MAX = float(np.finfo(np.float64).max)

SHORT = -1
"""Class of an entry whose history is shorter than ``min_history``: the unvisited interval."""
RECENTRE = -2
"""Class of an entry moved with its history's mean (``width_refresh`` > 1)."""
NORMAL = -3
"""Class of an entry given the closed-form normal interval."""

BASIC, PERCENTILE, NORMAL_METHOD = 0, 1, 2
"""Method codes of :func:`compute_bounds`."""


# --------------------------------------------------------------------------- numpy's sums


@compiled
def einsum_dot(a: np.ndarray, lo_a: int, b: np.ndarray, lo_b: int, n: int) -> float:
    """sum a[lo_a + i] b[lo_b + i] in the order of ``np.einsum("...i,...i->...")``.

    numpy's baseline (SSE2) sum of products: two lanes, four vectors per step, each step
    accumulated from the last vector to the first; the tail in pairs; the lanes added last.
    """
    acc0 = 0.0
    acc1 = 0.0
    i = 0
    while n - i >= 8:
        p = lo_a + i
        q = lo_b + i
        s0 = a[p + 6] * b[q + 6] + acc0
        s1 = a[p + 7] * b[q + 7] + acc1
        s0 = a[p + 4] * b[q + 4] + s0
        s1 = a[p + 5] * b[q + 5] + s1
        s0 = a[p + 2] * b[q + 2] + s0
        s1 = a[p + 3] * b[q + 3] + s1
        acc0 = a[p] * b[q] + s0
        acc1 = a[p + 1] * b[q + 1] + s1
        i += 8
    while i < n:
        acc0 = a[lo_a + i] * b[lo_b + i] + acc0
        if i + 1 < n:
            acc1 = a[lo_a + i + 1] * b[lo_b + i + 1] + acc1
        i += 2
    total: float = 0.0 + (acc0 + acc1)
    return total


# --------------------------------------------------------------------------- magnitudes


@compiled
def power_of_two_scale(peak: float) -> float:
    """2^e with peak / 2^e in [0.5, 1), e at most 1023 (_core.power_of_two_scale)."""
    exponent = math.frexp(peak)[1]
    return math.ldexp(1.0, min(exponent, 1023))


@compiled
def clamped(total: float, finite: bool) -> float:
    """``total`` clipped to +-FLOAT_MAX if ``finite`` (_core.times_scale, plus_offset)."""
    if not finite:
        return total
    if total > FLOAT_MAX:
        return FLOAT_MAX
    if total < -FLOAT_MAX:
        return -FLOAT_MAX
    return total


@compiled
def needs_rescale(peak: float) -> bool:
    """A centred peak outside (2^-100, 2^100) and not 0, or not finite (_core.needs_rescale)."""
    ordinary = peak <= SAFE_MAGNITUDE and (peak >= 1.0 / SAFE_MAGNITUDE or peak == 0.0)
    return not ordinary


@compiled
def lerp(below: float, above: float, weight: float, fallback: float) -> float:
    """(1 - r) a + r b as :func:`rlci.stats._quantile._lerp` (exact at r = 0, 1; NaN-free)."""
    if weight == 0.0:
        return below
    if weight == 1.0:
        return above
    mixed = (1.0 - weight) * below + weight * above
    if below == above:
        return below
    if math.isnan(mixed):
        return fallback
    return mixed


# --------------------------------------------------------------------------- histories


@compiled
def record_values(
    current: np.ndarray,
    slot: np.ndarray,
    since: np.ndarray,
    fresh: np.ndarray,
    history: np.ndarray,
    filled: np.ndarray,
    n_slots: int,
    keys: np.ndarray,
    vals: np.ndarray,
) -> tuple[int, int]:
    """Append the values that differ from the current ones, in order; (changed, rows used).

    ``current``, ``slot``, ``since`` and ``fresh`` are flat (R * n_weights). An entry is a
    change if it differs from the weight's value *before* the call (a key listed twice is
    compared twice with that value, as the numpy rounds did). If the pool has too few
    free rows nothing is changed and (-1, rows needed) is returned: grow and call again.
    """
    m = keys.size
    window = history.shape[1]
    changed = np.empty(m, dtype=np.bool_)
    needed = 0
    for i in range(m):
        key = keys[i]
        changed[i] = vals[i] != current[key]
        if changed[i] and slot[key] == -1:
            slot[key] = -2  # counted once; restored below
            needed += 1
    for i in range(m):
        if slot[keys[i]] == -2:
            slot[keys[i]] = -1
    if n_slots + needed > history.shape[0]:
        return -1, n_slots + needed
    count = 0
    for i in range(m):
        if not changed[i]:
            continue
        key = keys[i]
        row = slot[key]
        if row < 0:
            row = n_slots
            n_slots += 1
            slot[key] = row
        f = filled[row]
        history[row, f % window] = vals[i]
        filled[row] = f + 1
        current[key] = vals[i]
        if since[key] < NEVER:
            since[key] += 1
        fresh[key] = False
        count += 1
    return count, n_slots


@compiled
def filled_of(
    slot: np.ndarray, filled: np.ndarray, keys: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Pool rows (-1: none) and values received of flat keys."""
    rows = np.empty(keys.size, dtype=np.int64)
    counts = np.zeros(keys.size, dtype=np.int64)
    for i in range(keys.size):
        rows[i] = slot[keys[i]]
        if rows[i] >= 0:
            counts[i] = filled[rows[i]]
    return rows, counts


@compiled
def windows_of(
    history: np.ndarray, slots: np.ndarray, filled: np.ndarray, length: int
) -> np.ndarray:
    """The last ``length`` values of each history row (K, length), oldest first."""
    window = history.shape[1]
    out = np.empty((slots.size, length))
    for k in range(slots.size):
        start = filled[k] - length
        for t in range(length):
            out[k, t] = history[slots[k], (start + t) % window]
    return out


@compiled
def forget_runs(
    slot: np.ndarray,
    history: np.ndarray,
    filled: np.ndarray,
    since: np.ndarray,
    fresh: np.ndarray,
    runs: np.ndarray,
) -> None:
    """Zero the rows and counts of every history of ``runs``; mark their weights stale."""
    for r in runs:
        for j in range(slot.shape[1]):
            row = slot[r, j]
            if row >= 0:
                history[row, :] = 0.0
                filled[row] = 0
            since[r, j] = NEVER
            fresh[r, j] = False


# --------------------------------------------------------------------------- query path


@compiled
def dirty_keys(
    idx: np.ndarray,
    rows: np.ndarray,
    n_weights: int,
    fresh: np.ndarray,
    low: np.ndarray,
    stale_nan_low: bool,
    calls: np.ndarray,
) -> np.ndarray:
    """Count a call for each run of ``rows``; the sorted distinct dirty keys of ``idx`` (Q, P).

    Row q of ``idx`` belongs to run ``rows[q]``. A key is dirty if it is not fresh (or,
    with ``stale_nan_low``, its cached ``low`` is NaN: the ideal bootstrap's upper-only).
    """
    fresh_f = fresh.ravel()
    low_f = low.ravel()
    keys = np.empty(idx.size, dtype=np.int64)
    n = 0
    for q in range(idx.shape[0]):
        r = rows[q]
        calls[r] += 1
        for p in range(idx.shape[1]):
            key = r * n_weights + idx[q, p]
            if not fresh_f[key] or (stale_nan_low and math.isnan(low_f[key])):
                keys[n] = key
                n += 1
    found = np.sort(keys[:n])
    distinct = 0
    for i in range(n):
        if i == 0 or found[i] != found[i - 1]:
            found[distinct] = found[i]
            distinct += 1
    return found[:distinct]


@compiled
def gather(values: np.ndarray, idx: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """values[rows[q], idx[q, p]] as (Q, P)."""
    out = np.empty(idx.shape)
    for q in range(idx.shape[0]):
        for p in range(idx.shape[1]):
            out[q, p] = values[rows[q], idx[q, p]]
    return out


@compiled
def grid_floor(grid: np.ndarray, n: int) -> int:
    """Index of the largest grid length <= n (n >= grid[0])."""
    g = 0
    while g + 1 < grid.size and grid[g + 1] <= n:
        g += 1
    return g


@compiled
def classify_dirty(
    keys: np.ndarray,
    n_weights: int,
    slot: np.ndarray,
    filled: np.ndarray,
    since: np.ndarray,
    low: np.ndarray,
    window: int,
    min_history: int,
    grid: np.ndarray,
    width_refresh: int,
    normal: bool,
    recentre_needs_low: bool,
    n_runs: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each dirty key's class and the plans the call needs: (class (K,), need (G, R), sizes (G,)).

    Class: SHORT, NORMAL, RECENTRE, or the grid index g >= 0 of a bootstrap of its last
    grid[g] values; ``need[g, r]``: run r has a bootstrap of grid length g in this call;
    ``sizes[g]``: how many.
    """
    slot_f = slot.ravel()
    since_f = since.ravel()
    low_f = low.ravel()
    classes = np.empty(keys.size, dtype=np.int64)
    need = np.zeros((grid.size, n_runs), dtype=np.bool_)
    sizes = np.zeros(grid.size, dtype=np.int64)
    for k in range(keys.size):
        key = keys[k]
        row = slot_f[key]
        n = min(filled[row], window) if row >= 0 else 0
        if n < min_history:
            classes[k] = SHORT
        elif normal:
            classes[k] = NORMAL
        elif since_f[key] < width_refresh and not (recentre_needs_low and math.isnan(low_f[key])):
            classes[k] = RECENTRE
        else:
            g = grid_floor(grid, n)
            classes[k] = g
            need[g, key // n_weights] = True
            sizes[g] += 1
    return classes, need, sizes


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
def window_into(out: np.ndarray, history: np.ndarray, row: int, filled: int, length: int) -> None:
    """The last ``length`` values of ring ``row`` into out[:length], oldest first."""
    window = history.shape[1]
    start = (filled - length) % window
    head = min(length, window - start)  # up to the end of the ring, then from its start
    ring = history[row]
    for t in range(head):
        out[t] = ring[start + t]
    for t in range(head, length):
        out[t] = ring[t - head]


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
    _resample_bounds(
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
def _resample_bounds(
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


# --------------------------------------------------------------------------- level shift


@compiled
def forecast_statistic(x: np.ndarray, n: int, recent: int) -> float:
    """t of :func:`rlci.stats._change.forecast_statistic` for the window x[:n], bit for bit
    (on the window divided by a power of two near its largest magnitude, as there)."""
    peak = 0.0
    for i in range(n):
        peak = max(peak, abs(x[i]))
    x = x[:n] / power_of_two_scale(peak)
    k = n - recent
    z_bar = pairwise_sum(x, 0, k - 1) / (k - 1)
    y_bar = pairwise_sum(x, 1, k - 1) / (k - 1)
    zc = np.empty(k - 1)
    yc = np.empty(k - 1)
    for i in range(k - 1):
        zc[i] = x[i] - z_bar
        yc[i] = x[i + 1] - y_bar
    s_zz = einsum_dot(zc, 0, zc, 0, k - 1)
    flat = s_zz == 0.0
    safe_zz = 1.0 if flat else s_zz
    b = 0.0 if flat else einsum_dot(zc, 0, yc, 0, k - 1) / safe_zz
    for i in range(k - 1):
        yc[i] = yc[i] - b * zc[i]  # the residuals
    s2 = einsum_dot(yc, 0, yc, 0, k - 1) / (k - 3)
    b_tilde = b + (1.0 + 3.0 * b) / (k - 1)
    if b_tilde < -1.0:
        b_tilde = -1.0
    elif b_tilde > 1.0:
        b_tilde = 1.0
    a_tilde = y_bar - b_tilde * z_bar
    errors = np.empty(recent)
    for i in range(recent):
        errors[i] = x[k + i] - (a_tilde + b_tilde * x[k - 1 + i])
    total = pairwise_sum(errors, 0, recent)
    lever = 0.0
    if not flat:
        gap = pairwise_sum(x, k - 1, recent) - recent * z_bar
        lever = gap * gap / safe_zz
    scale = math.sqrt(s2 * (recent + recent**2 / (k - 1) + lever))
    if scale > 0.0:
        t = total / scale
    elif total > 0.0:
        t = np.inf
    elif total < 0.0:
        t = -np.inf
    else:
        t = np.nan  # sign(0) * inf, or NaN: replaced below where total == 0
    if scale == 0.0 and total == 0.0:
        t = 0.0
    return t


@compiled
def level_shift_alarms(
    history: np.ndarray,
    slot: np.ndarray,
    filled: np.ndarray,
    keys: np.ndarray,
    recent: int,
    min_length: int,
    critical: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """("less" alarm, t) of each key's last min(n, w) values; never for n < min_length.

    ``critical[n]`` is Student's t critical value for a window of n (df = n - recent - 3).
    Untested keys get t = NaN.
    """
    window = history.shape[1]
    slot_f = slot.ravel()
    x = np.empty(window)
    alarm = np.zeros(keys.size, dtype=np.bool_)
    stats = np.full(keys.size, np.nan)
    for k in range(keys.size):
        row = slot_f[keys[k]]
        if row < 0:
            continue
        n = min(filled[row], window)
        if n < min_length:
            continue
        window_into(x, history, row, filled[row], n)
        stats[k] = forecast_statistic(x, n, recent)
        alarm[k] = stats[k] < critical[n]
    return alarm, stats
