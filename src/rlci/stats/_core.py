"""The one moving-block-bootstrap core behind every interval of :mod:`rlci.stats`.

It owns the block sums, the endpoint map of each method, the handling of constant windows
and of extreme magnitudes. Every path (one call, a batch, per-run plans, the online
estimators, the sparse estimator's fused per-weight path) goes through
:func:`bootstrap_offsets` or :func:`interval_rows` with two strategies:

- a :data:`Resampler` (:mod:`rlci.stats._resample`) maps block values (K, N) to the (K, B)
  sums of each resample's M picks: how the B resamples of Algorithm 1 are drawn and summed;
- a :class:`BootstrapDistribution` turns blocks into the quantiles the endpoints need.
  :class:`MonteCarlo` is Algorithm 1: a resampler plus the type-8 quantile rule.

The engine seam
---------------
The basic and percentile endpoints depend on the blocks only through the alpha/2 and
1 - alpha/2 quantiles of the resample mean T*, centred at the window mean (the windows
are centred, and possibly rescaled by a power of two, before they reach a distribution).
Another way to evaluate that distribution (the ideal bootstrap, B -> infinity, by a
saddlepoint approximation from the block means) is one more :class:`BootstrapDistribution`
whose ``mean_quantiles(blocks)`` returns::

    quantiles(blocks.means, blocks.n_blocks, alpha) -> (T*_{alpha/2}, T*_{1-alpha/2})

with ``blocks.means`` the (K, N) block means of the centred windows (N = n - l + 1),
``blocks.n_blocks`` M = floor(n / l) blocks per resample, and the two (K,) quantiles of
the mean of M independent uniform picks among the N block means. Its
``studentized_quantiles`` may raise ValueError where it has no studentized form.
Everything else (centring, rescaling, constant windows, the endpoint map) is shared.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import Protocol, TypeAlias

import numpy as np
import numpy.typing as npt

from rlci._typing import BoolArray, FloatArray
from rlci.stats._quantile import QuantileRule, normal_critical_value, select_quantiles

SAFE_MAGNITUDE = 2.0**100
"""Centred windows with values in (2^-100, 2^100) are resampled unscaled (no overflow)."""

ROWS_PER_CHUNK = 1024
"""Windows per resampling + selection chunk: few BLAS calls (multi-threaded BLAS pays per
call under load), and a (chunk, B) block of resample means that stays small (8 MB at
B = 1000)."""

Pair: TypeAlias = tuple[FloatArray, FloatArray]


class Resampler(Protocol):
    """Maps block values (K, N) to the (K, B) sums of each resample's M picks.

    With ``out`` the sums are written there (and returned); without it the result may be a
    scratch buffer of the resampler, valid until the resampler has been called twice more.
    """

    def __call__(
        self, block_values: npt.NDArray[np.floating], out: npt.NDArray[np.floating] | None = None
    ) -> npt.NDArray[np.floating]: ...


def block_sums(centred: FloatArray, block_length: int) -> FloatArray:
    """Sums of every overlapping block of length l, (..., n - l + 1), from cumulative sums."""
    cums = np.cumsum(centred, axis=-1)
    sums = cums[..., block_length - 1 :].copy()
    sums[..., 1:] -= cums[..., : cums.shape[-1] - block_length]
    return sums


@dataclass(frozen=True, eq=False)
class Blocks:
    """The overlapping blocks of centred (possibly rescaled) windows (K, n)."""

    centred: FloatArray
    length: int
    n_blocks: int

    @cached_property
    def sums(self) -> FloatArray:
        """Block sums (K, N), N = n - l + 1."""
        return block_sums(self.centred, self.length)

    @cached_property
    def means(self) -> FloatArray:
        """Block means (K, N)."""
        means: FloatArray = self.sums / self.length
        return means


class BootstrapDistribution(Protocol):
    """How the bootstrap distribution of blocks is evaluated (the engine seam; see above)."""

    def mean_quantiles(self, blocks: Blocks) -> Pair:
        """T*_{alpha/2} and T*_{1-alpha/2} of the centred resample mean, (K,) each."""
        ...

    def studentized_quantiles(self, blocks: Blocks) -> Pair:
        """t*_{alpha/2} and t*_{1-alpha/2} of the studentized resample mean, (K,) each."""
        ...


@dataclass(frozen=True, eq=False)
class MonteCarlo:
    """Algorithm 1: B resamples through ``resample``, quantiles by the type-8 ``rule``."""

    resample: Resampler
    rule: QuantileRule

    def mean_quantiles(self, blocks: Blocks) -> Pair:
        """Quantiles of the resample means from the B resample sums of the block sums."""
        sums = self.resample(blocks.sums)
        # Order statistics commute with the positive scaling sum -> mean: scale four values.
        t_low, t_high = select_quantiles(sums, self.rule)
        scale = 1.0 / (blocks.n_blocks * blocks.length)
        return t_low * scale, t_high * scale

    def studentized_quantiles(self, blocks: Blocks) -> Pair:
        """Quantiles of t*_b = sqrt(M l) (mean*_b - E*mean*) / sigma*_b (see _studentized)."""
        m = blocks.n_blocks
        block_means = blocks.means
        centre_star = block_means.mean(axis=-1, keepdims=True)
        sums = self.resample(block_means)  # M mean*_b
        squares = self.resample(block_means**2)  # sum_m U*_m^2
        # t*_b = sqrt(M) (sums - M E*mean*) / sqrt(M squares - sums^2); sqrt(M) applied last.
        numerator = sums - m * centre_star
        np.multiply(squares, m, out=squares)
        np.subtract(squares, np.square(sums, out=sums), out=squares)
        denominator = np.sqrt(np.maximum(squares, 0.0, out=squares), out=squares)
        t_star = np.divide(numerator, denominator, out=sums, where=denominator > 0.0)
        degenerate = denominator == 0.0
        if degenerate.any():
            # A resample of M copies of one block has sigma* = 0: t* is +-inf (0 on centre).
            offsets = numerator[degenerate]
            t_star[degenerate] = np.where(offsets == 0.0, 0.0, np.copysign(np.inf, offsets))
        t_low, t_high = select_quantiles(t_star.astype(np.float64, copy=False), self.rule)
        return t_low * math.sqrt(m), t_high * math.sqrt(m)


# --------------------------------------------------------------------------- endpoint map


def reflected(t_low: FloatArray, t_high: FloatArray) -> Pair:
    """Basic (Algorithm 1): 2 mean - T*, so the offsets from the mean are -(T* - mean)."""
    return -t_high, -t_low


def shifted(t_low: FloatArray, t_high: FloatArray) -> Pair:
    """Percentile (Efron): T* itself, so the offsets from the mean are T* - mean."""
    return t_low, t_high


QUANTILE_ENDPOINTS: dict[str, Callable[[FloatArray, FloatArray], Pair]] = {
    "basic": reflected,
    "percentile": shifted,
}
"""Offsets of the endpoints from the window mean, from the centred resample-mean quantiles."""


def _from_mean_quantiles(method: str) -> Callable[[Blocks, BootstrapDistribution], Pair]:
    def endpoints(blocks: Blocks, distribution: BootstrapDistribution) -> Pair:
        return QUANTILE_ENDPOINTS[method](*distribution.mean_quantiles(blocks))

    return endpoints


def bartlett_variance(centred: FloatArray, block_length: int) -> FloatArray:
    """sigma-hat^2 = sum_{|k|<l} (1 - |k|/l) gamma_k: the long-run variance matching the MBB."""
    n = centred.shape[-1]
    variance = np.einsum("ij,ij->i", centred, centred) / n
    for lag in range(1, block_length):
        gamma = np.einsum("ij,ij->i", centred[:, lag:], centred[:, : n - lag]) / n
        variance += 2.0 * (1.0 - lag / block_length) * gamma
    clipped: FloatArray = np.maximum(variance, 0.0)
    return clipped


def _studentized(blocks: Blocks, distribution: BootstrapDistribution) -> Pair:
    """Block-studentized percentile-t (Goetze & Kuensch 1996; Lahiri 2003).

    t*_b = sqrt(M l) (mean*_b - E*mean*) / sigma*_b with the resample's own blockwise
    variance sigma*_b^2 = l M^-1 sum_m (U*_m - mean*_b)^2 (U*_m its M block means) and the
    MBB centring E*mean* = mean of all n - l + 1 overlapping block means; the original mean
    is studentized by the Bartlett-window long-run variance with the same l. Goetze and
    Kuensch show that this pairing (blockwise studentization in the bootstrap world, a
    matching Bartlett-type kernel estimate in the real one) is what makes the interval
    second-order correct. Interval:
    (mean - t*_{1-alpha/2} sigma/sqrt(n), mean - t*_{alpha/2} sigma/sqrt(n)).
    """
    t_low, t_high = distribution.studentized_quantiles(blocks)
    n = blocks.centred.shape[-1]
    scale = np.sqrt(bartlett_variance(blocks.centred, blocks.length) / n)
    # 0 * inf (a constant window's degenerate t*) is taken as 0, never NaN
    with np.errstate(invalid="ignore"):
        low = -np.where(scale > 0.0, t_high * scale, 0.0)
        high = -np.where(scale > 0.0, t_low * scale, 0.0)
    return low, high


ENDPOINTS: dict[str, Callable[[Blocks, BootstrapDistribution], Pair]] = {
    "basic": _from_mean_quantiles("basic"),
    "percentile": _from_mean_quantiles("percentile"),
    "studentized": _studentized,
}
"""Offsets (low, high) of each method's endpoints from the window mean."""


# --------------------------------------------------------------------------- magnitudes

HUGE_MAGNITUDE = 2.0**1000
"""Windows holding a value of magnitude >= 2^1000 are divided by a power of two first: their
sums and their differences from the mean can overflow."""

FLOAT_MAX = float(np.finfo(np.float64).max)


def needs_rescale(peak: FloatArray) -> BoolArray:
    """Windows whose largest centred value |x - mean| is outside (2^-100, 2^100), not 0.

    A non-finite peak (an overflowed mean or difference) counts as extreme.
    """
    ordinary = (peak <= SAFE_MAGNITUDE) & ((peak >= 1.0 / SAFE_MAGNITUDE) | (peak == 0.0))
    extreme: BoolArray = ~ordinary
    return extreme


def power_of_two_scale(peak: FloatArray) -> FloatArray:
    """2^e with peak / 2^e in [0.5, 1) (e at most 1023, so that 2^e is finite).

    Dividing by it is exact, keeps squares and sums finite, and multiplying back is exact.
    """
    scale: FloatArray = np.ldexp(1.0, np.minimum(np.frexp(peak)[1], 1023))
    return scale


def times_scale(values: FloatArray, scale: FloatArray) -> FloatArray:
    """values * scale with finite products that overflow clamped to +-FLOAT_MAX.

    An endpoint beyond the float range is reported as the largest finite float of its
    sign: finite data never get an infinite bound from rounding alone.
    """
    with np.errstate(over="ignore"):
        product = values * scale
    clamped: FloatArray = np.where(
        np.isfinite(values), np.clip(product, -FLOAT_MAX, FLOAT_MAX), product
    )
    return clamped


def plus_offset(mean: FloatArray, offset: FloatArray | float) -> FloatArray:
    """mean + offset, finite sums that overflow clamped to +-FLOAT_MAX (see times_scale)."""
    with np.errstate(over="ignore"):
        total = mean + offset
    clamped: FloatArray = np.where(
        np.isfinite(offset), np.clip(total, -FLOAT_MAX, FLOAT_MAX), total
    )
    return clamped


def window_mean(rows: FloatArray) -> FloatArray:
    """The mean of each window (..., n) without overflow (huge windows scaled first)."""
    with np.errstate(over="ignore", invalid="ignore"):
        mean: FloatArray = rows.mean(axis=-1)
    bad = ~np.isfinite(mean)
    if bad.any():
        huge = rows[bad]
        scale = power_of_two_scale(np.abs(huge).max(axis=-1))
        mean[bad] = (huge / scale[:, None]).mean(axis=-1) * scale
    return mean


def set_constant(
    constant: BoolArray, value: FloatArray, mean: FloatArray, low: FloatArray, high: FloatArray
) -> None:
    """Constant windows get the exact zero-width interval at their ``value`` (in place)."""
    if constant.any():
        mean[constant] = value
        low[constant] = value
        high[constant] = value


def collapse_constant(
    rows: FloatArray, mean: FloatArray, low: FloatArray, high: FloatArray
) -> None:
    """:func:`set_constant` for the constant rows of windows (K, n)."""
    constant = (rows == rows[:, :1]).all(axis=-1)
    set_constant(constant, rows[constant, 0], mean, low, high)


def bootstrap_offsets(
    centred: FloatArray,
    block_length: int,
    n_blocks: int,
    distribution: BootstrapDistribution,
    method: str,
) -> tuple[FloatArray, FloatArray, bool]:
    """Endpoint offsets from the mean of centred windows (K, n), and whether they were
    rescaled (then they may be as large as the float range)."""
    peak = np.abs(centred).max(axis=-1, initial=0.0)
    if not needs_rescale(peak).any():
        low, high = ENDPOINTS[method](Blocks(centred, block_length, n_blocks), distribution)
        return low, high, False
    # A power-of-two scale (exact) keeps squares and sums of huge or tiny values finite.
    scale = power_of_two_scale(peak)
    blocks = Blocks(centred / scale[:, None], block_length, n_blocks)
    low, high = ENDPOINTS[method](blocks, distribution)
    return times_scale(low, scale), times_scale(high, scale), True


def interval_rows(
    rows: FloatArray,
    block_length: int,
    n_blocks: int,
    distribution: BootstrapDistribution,
    method: str,
    chunk_rows: int | None = ROWS_PER_CHUNK,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """low, high, center of validated windows (K, n), ``chunk_rows`` windows at a time.

    The distribution's resampler must accept any contiguous slice of rows when chunking
    (a plan's resampler does); ``chunk_rows=None`` processes all rows in one pass. Windows
    with huge values are divided by a power of two first and their results multiplied back
    (every step commutes exactly with such a scale), so no sum or difference overflows.
    """
    peak = np.abs(rows).max(axis=-1, initial=0.0)
    huge = peak >= HUGE_MAGNITUDE
    if not huge.any():
        return _interval_rows(rows, block_length, n_blocks, distribution, method, chunk_rows)
    scale = np.where(huge, power_of_two_scale(peak), 1.0)
    low, high, mean = _interval_rows(
        rows / scale[:, None], block_length, n_blocks, distribution, method, chunk_rows
    )
    return times_scale(low, scale), times_scale(high, scale), mean * scale


def _interval_rows(
    rows: FloatArray,
    block_length: int,
    n_blocks: int,
    distribution: BootstrapDistribution,
    method: str,
    chunk_rows: int | None,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`interval_rows` of windows without huge values."""
    mean = rows.mean(axis=-1)
    low = np.empty_like(mean)
    high = np.empty_like(mean)
    step = max(rows.shape[0] if chunk_rows is None else chunk_rows, 1)
    for start in range(0, rows.shape[0], step):
        part = slice(start, start + step)
        centred = rows[part] - mean[part, None]
        low_offset, high_offset, rescaled = bootstrap_offsets(
            centred, block_length, n_blocks, distribution, method
        )
        if rescaled:
            low[part] = plus_offset(mean[part], low_offset)
            high[part] = plus_offset(mean[part], high_offset)
        else:
            low[part] = mean[part] + low_offset
            high[part] = mean[part] + high_offset
    collapse_constant(rows, mean, low, high)
    return low, high, mean


# --------------------------------------------------------------------------- normal


def normal_endpoints(rows: FloatArray, alpha: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """low, high, center of the iid normal interval for validated windows (..., n).

    Computed on the windows divided by a power of two near their largest magnitude (exact),
    so neither the mean, nor the squares, nor the endpoints overflow or underflow.
    """
    n = rows.shape[-1]
    scale = power_of_two_scale(np.abs(rows).max(axis=-1, initial=0.0))
    scaled = rows / scale[..., None]
    mean = scaled.mean(axis=-1)
    half = normal_critical_value(alpha) * scaled.std(axis=-1, ddof=1) / math.sqrt(n)
    constant = (rows == rows[..., :1]).all(axis=-1)
    half = np.where(constant, 0.0, half)
    center = np.where(constant, rows[..., 0], mean * scale)
    low = np.where(constant, rows[..., 0], times_scale(mean - half, scale))
    high = np.where(constant, rows[..., 0], times_scale(mean + half, scale))
    return low, high, center
