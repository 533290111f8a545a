"""The continuous sample quantile of Algorithm 1 (lines 8-10) from two order statistics.

Algorithm 1 line 9 writes, for the lower quantile level beta = alpha/2,

    j = floor(B*alpha/2 + (alpha+2)/6),   r = B*alpha/2 + (alpha+2)/6 - j,
    T*_beta = (1 - r) T*_(j) + r T*_(j+1)      (1-based order statistics, line 10)

and (alpha+2)/6 = (beta+1)/3 = m, the "m = (beta+1)/3" of section 3.2. So the position of the
beta-quantile among the sorted resample statistics is the real number ``x = B*beta + m``,
``j = floor(x)`` and ``r = x - j``: Hyndman and Fan's (1996) type 8 ("median-unbiased",
``numpy.quantile(..., method="median_unbiased")``). Section 3.2 prints the same rule with the
``+ m`` misplaced (``j = floor(n beta) + m``, which is not an integer); we implement the
consistent form of Algorithm 1 and use the same rule, with its own m = (p+1)/3, for the
upper level p = 1 - beta. The two positions are symmetric: x(beta) + x(1 - beta) = B + 1.

Edges. The quantile exists only if both order statistics do: j >= 1 requires
``B*beta + (beta+1)/3 >= 1`` (equivalently ``B >= (2 - beta) / (3 beta)``, 27 for alpha = 0.05);
by the symmetry this also gives x(1 - beta) <= B. If x(1 - beta) == B exactly, then r = 0 and
T*_(B) alone is used (we take j = B - 1, r = 1, the same value). Nothing is clipped silently:
too few resamples is a ValueError raised by the callers' validators (and again by
:func:`quantile_rule`, so the helper cannot fall back to index -1, the maximum).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from fractions import Fraction
from statistics import NormalDist
from typing import Literal

import numpy as np
import numpy.typing as npt

from rlci._typing import FloatArray


@dataclass(frozen=True)
class QuantileRule:
    """0-based order-statistic indices and weights of the beta and 1 - beta quantiles."""

    lower_index: int
    lower_weight: float
    upper_index: int
    upper_weight: float


def quantile_position(n_resamples: int, probability: float) -> float:
    """1-based position ``B p + (p + 1)/3`` of the p-quantile (Algorithm 1 line 9)."""
    return n_resamples * probability + (probability + 1.0) / 3.0


@functools.lru_cache(maxsize=64)
def min_resamples(alpha: float) -> int:
    """The smallest B for which the alpha/2 and 1 - alpha/2 quantiles exist (j >= 1).

    That is the smallest B with ``B beta + (beta + 1)/3 >= 1``, beta = alpha/2. For an
    alpha so small that B passes 2^52 (alpha below about 3e-16), where floats no longer
    count by one, it is computed exactly in rational arithmetic (a Python int, huge).
    """
    beta = alpha / 2.0
    ratio = (2.0 - beta) / (3.0 * beta) if beta > 0.0 else math.inf
    if not ratio < 2.0**52:  # B + 1 would round to B: the float loop below could not end
        exact = Fraction(alpha) / 2
        n_resamples = max(1, math.ceil((2 - exact) / (3 * exact)) - 1)
        while n_resamples * exact + (exact + 1) / 3 < 1:
            n_resamples += 1
        return n_resamples
    n_resamples = max(1, math.ceil(ratio) - 1)
    while quantile_position(n_resamples, beta) < 1.0:
        n_resamples += 1
    return n_resamples


_TAIL_ALPHA = 1e-6
"""Below this alpha, 1 - alpha/2 loses digits in a float: z comes from log(alpha/2)."""


def normal_critical_value(
    alpha: float, *, route: Literal["statistics", "scipy"] = "statistics"
) -> float:
    """z_{1-alpha/2}, the standard normal's upper alpha/2 quantile, for any alpha in (0, 1).

    Finite for every alpha down to the smallest positive float (z is about 38.5 at
    alpha = 5e-324): below :data:`_TAIL_ALPHA` it is ``-ndtri_exp(log(alpha) - log 2)``,
    the lower-tail quantile of log(alpha/2), since 1 - alpha/2 rounds towards 1 and
    alpha/2 itself can underflow. Above, ``route`` names the computation of
    ``Phi^-1(1 - alpha/2)`` each caller has always used (``statistics.NormalDist`` or
    ``scipy.stats.norm.ppf``; they differ in the last bit), so results stay bit for bit.
    """
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"alpha must be in (0, 1); got {alpha!r}")
    if alpha < _TAIL_ALPHA:
        from scipy.special import ndtri_exp

        return float(-ndtri_exp(math.log(alpha) - math.log(2.0)))
    if route == "scipy":
        from scipy.stats import norm

        return float(norm.ppf(1.0 - alpha / 2.0))
    return NormalDist().inv_cdf(1.0 - alpha / 2.0)


def _index_and_weight(position: float, n_resamples: int) -> tuple[int, float]:
    """0-based index i and weight r so that the quantile is (1 - r) T[i] + r T[i + 1]."""
    j = math.floor(position)
    if j < 1:  # T_(0) does not exist; index -1 would silently take the maximum
        raise ValueError(
            f"n_resamples={n_resamples!r} is too few: the quantile position {position!r} "
            f"lies below the first order statistic (see min_resamples)"
        )
    if j >= n_resamples:  # position == B exactly: T_(B) alone
        return n_resamples - 2, 1.0
    return j - 1, position - j


@functools.lru_cache(maxsize=64)
def quantile_rule(n_resamples: int, alpha: float) -> QuantileRule:
    """The type-8 rule of Algorithm 1 for the alpha/2 and 1 - alpha/2 quantiles of B values."""
    beta = alpha / 2.0
    lower = _index_and_weight(quantile_position(n_resamples, beta), n_resamples)
    upper = _index_and_weight(quantile_position(n_resamples, 1.0 - beta), n_resamples)
    return QuantileRule(lower[0], lower[1], upper[0], upper[1])


def _lerp(below: FloatArray, above: FloatArray, weight: float, fallback: FloatArray) -> FloatArray:
    """(1 - r) a + r b, exact at r = 0 and r = 1 and NaN-free for infinite a, b.

    Equal infinities give that infinity; a = -inf next to b = +inf (only possible for
    degenerate studentized resamples) gives ``fallback``, the wider of the two.
    """
    if weight == 0.0:
        return below
    if weight == 1.0:
        return above
    with np.errstate(invalid="ignore"):
        mixed = (1.0 - weight) * below + weight * above
    return np.where(below == above, below, np.where(np.isnan(mixed), fallback, mixed))


def _lerp_float(below: float, above: float, weight: float, fallback: float) -> float:
    """:func:`_lerp` for Python floats."""
    if weight == 0.0 or below == above:
        return below
    if weight == 1.0:
        return above
    mixed = (1.0 - weight) * below + weight * above
    return fallback if math.isnan(mixed) else mixed


_FEW_ROWS = 4
"""Up to this many rows, rows are partitioned one by one with all four kth at once."""


def _select_generic(
    values: npt.NDArray[np.floating], rule: QuantileRule
) -> tuple[FloatArray, FloatArray]:
    """Quantiles by a multi-kth partition of each row (few rows, or overlapping pairs)."""
    lo, hi = rule.lower_index, rule.upper_index
    kth = sorted({lo, lo + 1, hi, hi + 1})
    low, high = np.empty(values.shape[0]), np.empty(values.shape[0])
    for k, row in enumerate(values):
        part = np.partition(row, kth)
        a, b, c, d = (float(part[i]) for i in (lo, lo + 1, hi, hi + 1))
        low[k] = _lerp_float(a, b, rule.lower_weight, a)
        high[k] = _lerp_float(c, d, rule.upper_weight, d)
    return low, high


def select_quantiles(
    values: npt.NDArray[np.floating], rule: QuantileRule
) -> tuple[FloatArray, FloatArray]:
    """The beta and 1 - beta quantiles of each row of ``values`` (K, B), which it reorders.

    Only four order statistics are needed, so the rows are partitioned in place, never
    sorted: once at the upper index (the next value up is the minimum of the ~B*beta values
    above it), then the part below it at the lower index + 1 (the value below is the maximum
    of the ~B*beta values below). Two single-kth partitions are several times faster in
    numpy than one partition with four kth values.
    """
    lo, hi = rule.lower_index, rule.upper_index
    if values.shape[0] <= _FEW_ROWS or hi - lo < 2:
        # One multi-kth partition per row: fastest for a few rows (numpy's 2-D multi-kth
        # partition is the slow one), and correct when the index pairs overlap.
        return _select_generic(values, rule)
    values.partition(hi, axis=-1)
    upper_a = values[:, hi].astype(np.float64)
    upper_b = values[:, hi + 1 :].min(axis=-1).astype(np.float64)
    below = values[:, :hi]
    below.partition(lo + 1, axis=-1)
    lower_b = below[:, lo + 1].astype(np.float64)
    lower_a = below[:, : lo + 1].max(axis=-1).astype(np.float64)
    return (
        _lerp(lower_a, lower_b, rule.lower_weight, lower_a),
        _lerp(upper_a, upper_b, rule.upper_weight, upper_b),
    )
