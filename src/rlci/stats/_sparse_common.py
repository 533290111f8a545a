"""What the sparse-weight estimator's compiled kernels share: numpy's sums, magnitudes, codes.

The estimator of section 4.2 is called once per agent step with a few hundred changed
weights and about a thousand queried ones; as numpy calls on arrays of tens of elements
that is per-call overhead. Numba kernels do the same arithmetic in loops:

- the history pool (:class:`rlci.stats._histories.Histories`): appends, lengths, windows,
  forgetting (:mod:`rlci.stats._sparse_history_kernels`);
- the query path: which queried weights are dirty and which (run, grid length) plans they
  need (:mod:`rlci.stats._sparse_dirty_kernels`), and their bounds
  (:mod:`rlci.stats._sparse_bounds_kernels`: the ``unvisited`` interval of short
  histories, the closed-form normal interval, re-centring, and the moving-block bootstrap
  on the history grid, resampled in :mod:`rlci.stats._sparse_resample_kernels` with the
  type-8 quantile rule of :mod:`rlci.stats._quantile`);
- :func:`rlci.stats.level_shift_test`'s statistic for one window
  (:mod:`rlci.stats._sparse_level_shift_kernels`).

Bit-for-bit rules. Means are numpy's pairwise sums (:func:`rlci._jit.pairwise_sum`), sums of
squares are numpy's einsum order (:func:`einsum_dot`), cumulative sums are sequential as
in ``np.cumsum``: so windows, means, block sums, the normal interval and the level-shift
statistic are those of the numpy code bit for bit. The resample sums are gathered from
each plan's picks in ascending block order
(:func:`rlci.stats._sparse_resample_kernels.picks_from_counts`): the same numbers as the
count-matrix product up to the summation order of BLAS (last bits).

Random numbers never enter a kernel: plans are drawn in Python (``PlanCache``) between
:func:`rlci.stats._sparse_dirty_kernels.classify_dirty` (which plans a call needs) and
:func:`rlci.stats._sparse_bounds_kernels.compute_bounds`.
"""

from __future__ import annotations

import math

import numpy as np

from rlci._jit import compiled

SAFE_MAGNITUDE = 2.0**100
"""As :data:`rlci.stats._core.SAFE_MAGNITUDE`: centred peaks outside (2^-100, 2^100) rescale."""

FLOAT_MAX = float(np.finfo(np.float64).max)


BASIC, PERCENTILE, NORMAL_METHOD = 0, 1, 2
"""Method codes of :func:`rlci.stats._sparse_bounds_kernels.compute_bounds`."""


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
