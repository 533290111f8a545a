"""The ideal (B -> infinity) block bootstrap, compiled (numba): the one implementation.

:func:`ideal_window_interval` is :func:`rlci.stats.bootstrap_interval` with
``n_resamples=None`` for one window, for other kernels to call: the same centring and
power-of-two rescaling (:mod:`rlci.stats._core`), the same standardisation of the block
means and the same three routes, rules and constants (described in
:mod:`rlci.stats._saddlepoint`, whose batch functions loop :func:`rows_quantiles`). This
module standardises the block means and chooses the route (:func:`quantiles_into`); each
route is a module of its own:

- exact (:mod:`rlci.stats._ideal_exact`), when C(N + M - 1, M) <= EXACT_MAX_MULTISETS:
  the quantile of the multinomial distribution over multisets, with the midpoint on flats
  of F, by a walk over the multisets in increasing order of their sums;
- the grid convolution (:mod:`rlci.stats._ideal_convolution`), when |rho_3| > SKEW_LIMIT
  or a saddlepoint root is not found;
- the Lugannani-Rice saddlepoint (r* form, :mod:`rlci.stats._ideal_saddlepoint`)
  otherwise, by the same safeguarded Newton iteration (same start, brackets, step limits,
  tolerance and final step in x).

Against the numpy code of 0.2.0 (tests/stats/ideal_reference.py, the tests' oracle): the
window mean (numpy's pairwise sum), centring, block means, the rescaling and the normal
quantile (CPython's AS241) are transcribed in the same order and are bitwise the same.
The rest agrees to round-off, not bitwise: sums of squares and moments here are plain
loops where numpy's einsum sums by SIMD lanes with fused multiply-adds; the exact route's
atoms are sums built along the walk where numpy multiplied by BLAS; exponentials come
from libm where numpy has its own SIMD routine; and the convolution uses a radix-2 FFT
of its own where numpy used pocketfft at a 2^a 3^b 5^c length. Measured over AR(1),
lognormal, t2 and few-extreme-block windows of n = 10..100 (some 40,000 intervals): at
most 3e-14 of the interval's width on the exact route, 1e-14 on the saddlepoint and
1.2e-13 on the grid.
"""

from __future__ import annotations

import math

import numpy as np

from rlci._jit import compiled, pairwise_sum
from rlci._typing import FloatArray
from rlci.stats._core import FLOAT_MAX, HUGE_MAGNITUDE, SAFE_MAGNITUDE
from rlci.stats._ideal_convolution import convolution_quantiles
from rlci.stats._ideal_exact import exact_quantile
from rlci.stats._ideal_saddlepoint import normal_quantile, saddlepoint_quantile

EXACT_MAX_MULTISETS = 4096
"""Largest C(N + M - 1, M) for which the distribution of T* is enumerated exactly."""

SKEW_LIMIT = 0.7
"""Windows whose resample mean has |skewness| = |mean(c^3)| / sqrt(M) above this (c the
standardised block means) take the grid convolution instead of the saddlepoint: there a few
extreme block means make the distribution lumpy (picked 0, 1, 2, ... times), which the
saddlepoint smooths over by up to several per cent of the interval width."""

_SAFE_SQUARES_LOW, _SAFE_SQUARES_HIGH = 2.0**-900, 2.0**900
"""Sums of squared deviations in this range are standardised without a prescale."""

ROUTE_DEGENERATE = 0
"""Constant window, or block means all equal: T* is a point, the interval has zero width."""
ROUTE_EXACT = 1
"""The quantiles come from the exact multinomial distribution of the multisets."""
ROUTE_SADDLEPOINT = 2
"""The quantiles come from the Lugannani-Rice saddlepoint."""
ROUTE_CONVOLUTION = 3
"""The quantiles come from the M-fold convolution on a grid."""

METHOD_BASIC = 0
"""``method`` code of the basic interval: (2 mean - T*_{1-alpha/2}, 2 mean - T*_{alpha/2})."""
METHOD_PERCENTILE = 1
"""``method`` code of the percentile interval: (T*_{alpha/2}, T*_{1-alpha/2})."""


_jit = compiled(error_model="numpy")  # IEEE division (inf, NaN), as numpy


# --------------------------------------------------------------------------- arithmetic


@_jit
def _power_of_two(peak: float) -> float:
    """2^e with peak / 2^e in [0.5, 1), e at most 1023 (:func:`power_of_two_scale`)."""
    return math.ldexp(1.0, min(math.frexp(peak)[1], 1023))


@_jit
def _needs_rescale(peak: float) -> bool:
    """|x - mean| peaks outside (2^-100, 2^100) and not 0, or not finite (:func:`needs_rescale`)."""
    ordinary = (peak <= SAFE_MAGNITUDE) and ((peak >= 1.0 / SAFE_MAGNITUDE) or (peak == 0.0))
    return not ordinary


@_jit
def _times_scale(value: float, scale: float) -> float:
    """value * scale, finite values clamped to +-FLOAT_MAX (:func:`times_scale`)."""
    product = value * scale
    if math.isfinite(value):
        return min(max(product, -FLOAT_MAX), FLOAT_MAX)
    return product


@_jit
def _plus_offset(mean: float, offset: float) -> float:
    """mean + offset, finite offsets clamped to +-FLOAT_MAX (:func:`plus_offset`)."""
    total = mean + offset
    if math.isfinite(offset):
        return min(max(total, -FLOAT_MAX), FLOAT_MAX)
    return total


# --------------------------------------------------------------------------- standardising


@_jit
def _block_means(centred: FloatArray, block_length: int) -> FloatArray:
    """Means of the N = n - l + 1 overlapping blocks, from sequential cumulative sums (as
    np.cumsum); ``centred`` is overwritten by its cumulative sums."""
    n = centred.size
    cums = centred
    for i in range(1, n):
        cums[i] += cums[i - 1]
    means = np.empty(n - block_length + 1)
    means[0] = cums[block_length - 1] / block_length
    for j in range(1, n - block_length + 1):
        means[j] = (cums[j + block_length - 1] - cums[j - 1]) / block_length
    return means


@_jit
def _standardise(means: FloatArray) -> tuple[float, float, FloatArray]:
    """centre, scale and (b - centre) / scale (zeros when scale is 0), as _standardise."""
    count = means.size
    centre = pairwise_sum(means, 0, count) / count
    deviations = means - centre
    squares = 0.0
    for j in range(count):
        squares += deviations[j] * deviations[j]
    prescale = 1.0
    if not (squares > _SAFE_SQUARES_LOW and squares < _SAFE_SQUARES_HIGH):
        peak = np.max(np.abs(deviations))
        if peak > 0.0:
            prescale = math.ldexp(1.0, math.frexp(peak)[1])
        deviations /= prescale
        squares = 0.0
        for j in range(count):
            squares += deviations[j] * deviations[j]
    sd = math.sqrt(squares / count)
    if sd > 0.0:
        deviations /= sd
        return centre, sd * prescale, deviations
    return centre, 0.0, deviations


@_jit
def _multiset_count_at_most(n_values: int, n_blocks: int, limit: int) -> bool:
    """C(N + M - 1, M) <= limit, by C(N - 1 + k, k) for k = 1..M (it only grows)."""
    count = 1
    for k in range(1, n_blocks + 1):
        count = count * (n_values - 1 + k) // k
        if count > limit:
            return False
    return True


# --------------------------------------------------------------------------- the routes


@_jit
def quantiles_into(
    block_means: FloatArray, n_blocks: int, probabilities: FloatArray, out: FloatArray
) -> int:
    """out[k] = the probabilities[k] quantile of T*, the mean of M iid picks among the block
    means; returns the route (ROUTE_*).

    Parameters
    ----------
    block_means : float64[::1], shape (N,)
        The block means of one window (finite; the callers centre and rescale the window
        first, so their magnitude is moderate).
    n_blocks : int
        M >= 1, the picks per resample.
    probabilities : float64[::1], shape (P,)
        Levels in (0, 1); a NaN level is skipped (NaN out) and plays no part in the route.
    out : float64[::1], shape (P,)
        Written in place.

    Returns
    -------
    int
        The route, chosen as in :mod:`rlci.stats._saddlepoint`: exact when C(N + M - 1, M)
        <= :data:`EXACT_MAX_MULTISETS`; else the grid convolution when |rho_3| >
        :data:`SKEW_LIMIT` or when the saddlepoint finds no root for some level; else the
        saddlepoint.
    """
    n_values = block_means.size
    centre, scale, c = _standardise(block_means)
    n_levels = probabilities.size
    if not scale > 0.0:
        for k in range(n_levels):
            out[k] = centre if probabilities[k] == probabilities[k] else np.nan
        return ROUTE_DEGENERATE
    route = ROUTE_CONVOLUTION
    if _multiset_count_at_most(n_values, n_blocks, EXACT_MAX_MULTISETS):
        ordered = np.sort(c)
        for k in range(n_levels):
            p = probabilities[k]
            # from the nearer tail: the walk visits about min(p, 1 - p) of the multisets
            out[k] = exact_quantile(ordered, n_blocks, p, p > 0.5) if p == p else np.nan
        route = ROUTE_EXACT
    else:
        third = 0.0
        for j in range(n_values):
            third += c[j] * c[j] * c[j]
        rho_3 = third / n_values / math.sqrt(n_blocks)
        if not abs(rho_3) > SKEW_LIMIT:
            route = ROUTE_SADDLEPOINT
            for k in range(n_levels):
                p = probabilities[k]
                if p == p:
                    out[k] = saddlepoint_quantile(c, n_blocks, rho_3 / 6.0, normal_quantile(p))
                    if out[k] != out[k]:
                        route = ROUTE_CONVOLUTION
                else:
                    out[k] = np.nan
        if route == ROUTE_CONVOLUTION:
            convolution_quantiles(c, n_blocks, probabilities, out)
    for k in range(n_levels):
        out[k] = centre + scale * out[k]
    return route


@_jit
def resample_mean_quantiles(
    block_means: FloatArray, n_blocks: int, p_low: float, p_high: float
) -> tuple[float, float, int]:
    """The p_low and p_high quantiles of T* and the route (:func:`quantiles_into`; NaN
    skips a level)."""
    levels = np.empty(2)
    levels[0], levels[1] = p_low, p_high
    out = np.empty(2)
    route = quantiles_into(block_means, n_blocks, levels, out)
    return out[0], out[1], route


@_jit
def rows_quantiles(
    block_means: FloatArray, n_values: np.ndarray, n_blocks: np.ndarray, probabilities: FloatArray
) -> FloatArray:
    """Quantiles (K, P) of T* for each row k of ``block_means`` (K, W), which holds its
    ``n_values[k]`` block means first, with ``n_blocks[k]`` picks (:func:`quantiles_into`)."""
    rows = block_means.shape[0]
    out = np.empty((rows, probabilities.size))
    for k in range(rows):
        quantiles_into(block_means[k, : n_values[k]], n_blocks[k], probabilities, out[k])
    return out


@_jit
def ideal_window_interval_route(
    window: FloatArray, block_length: int, alpha: float, method: int, need_low: bool
) -> tuple[float, float, float, int]:
    """:func:`ideal_window_interval` and the route (ROUTE_*) that decided its quantiles."""
    n = window.size
    if block_length < 1 or block_length > n:
        raise ValueError("block_length must be in [1, n] (the window's length)")
    if method != METHOD_BASIC and method != METHOD_PERCENTILE:
        raise ValueError("method must be 0 (basic) or 1 (percentile)")
    first = window[0]
    constant = True
    peak = 0.0
    for i in range(n):
        constant = constant and window[i] == first
        peak = max(peak, abs(window[i]))
    if constant:
        return first, first, first, ROUTE_DEGENERATE
    # windows with huge values are divided by a power of two first (exact), so no sum or
    # difference overflows; the endpoints are multiplied back (clamped to the float range)
    outer = _power_of_two(peak) if peak >= HUGE_MAGNITUDE else 1.0
    values = window / outer if outer != 1.0 else window
    mean = pairwise_sum(values, 0, n) / n
    centred = np.empty(n)
    inner_peak = 0.0
    for i in range(n):
        centred[i] = values[i] - mean
        inner_peak = max(inner_peak, abs(centred[i]))
    rescaled = _needs_rescale(inner_peak)
    inner = _power_of_two(inner_peak) if rescaled else 1.0
    if rescaled:
        centred /= inner
    means = _block_means(centred, block_length)
    # basic's high is mean - T*_{alpha/2}, its low mean - T*_{1-alpha/2}; percentile's
    # are T* itself
    p_low, p_high = alpha / 2.0, 1.0 - alpha / 2.0
    if not need_low:
        if method == METHOD_BASIC:
            p_high = np.nan
        else:
            p_low = np.nan
    t_low, t_high, route = resample_mean_quantiles(means, n // block_length, p_low, p_high)
    if method == METHOD_BASIC:
        low_offset, high_offset = -t_high, -t_low
    else:
        low_offset, high_offset = t_low, t_high
    if rescaled:
        low = _plus_offset(mean, _times_scale(low_offset, inner))
        high = _plus_offset(mean, _times_scale(high_offset, inner))
    else:
        low = mean + low_offset
        high = mean + high_offset
    if outer != 1.0:
        low = _times_scale(low, outer)
        high = _times_scale(high, outer)
        mean = mean * outer
    return low, high, mean, route


@_jit
def ideal_window_interval(
    window: FloatArray, block_length: int, alpha: float, method: int, need_low: bool
) -> tuple[float, float, float]:
    """low, high, center of the ideal (B -> infinity) block-bootstrap interval of one window.

    Parameters
    ----------
    window : float64[::1], shape (n,)
        The samples, oldest first (finite, n >= 2).
    block_length : int
        l in [1, n]; M = floor(n / l) blocks per resample, N = n - l + 1 block means.
    alpha : float
        In (0, 1): the quantiles T*_{alpha/2} and T*_{1-alpha/2}.
    method : int
        0 (:data:`METHOD_BASIC`): (2 mean - T*_{1-alpha/2}, 2 mean - T*_{alpha/2});
        1 (:data:`METHOD_PERCENTILE`): (T*_{alpha/2}, T*_{1-alpha/2}).
    need_low : bool
        False computes only the quantile of ``high`` and returns NaN for ``low`` (a
        constant window still gets its value).

    Returns
    -------
    (low, high, center) : floats
        Bitwise ``bootstrap_interval(window, n_resamples=None, block_length=l, ...)``'s
        endpoints and mean (the same kernels on the same numbers). Without ``need_low`` the
        route is chosen on the one quantile computed, as the sparse estimator's upper
        bounds do (where the other quantile's saddlepoint root is not found, the full
        interval takes the grid convolution and this bound the saddlepoint)."""
    low, high, center, _ = ideal_window_interval_route(
        window, block_length, alpha, method, need_low
    )
    return low, high, center
