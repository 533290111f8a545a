"""Moving-block-bootstrap and normal confidence intervals for the mean of a window.

The paper's interval is ``bootstrap_interval(samples, method="basic")``: Algorithm 1 of
White & White, vectorised over every leading index of ``samples``.
"""

from __future__ import annotations

import math
import numbers
import operator
from collections.abc import Callable
from dataclasses import dataclass
from statistics import NormalDist
from typing import Literal, TypeAlias

import numpy as np
import numpy.typing as npt

from rlci._rng import as_generator
from rlci._typing import FloatArray, IntArray, RNGLike
from rlci.stats._block_length import _auto_block_lengths_rows, paper_block_length
from rlci.stats._plan import ResamplingPlan, draw_plan
from rlci.stats._quantile import (
    QuantileRule,
    _lerp_float,
    min_resamples,
    quantile_rule,
    select_quantiles,
)

BootstrapMethod: TypeAlias = Literal["basic", "percentile", "studentized"]
BlockLength: TypeAlias = "int | Literal['auto'] | None"

BOOTSTRAP_METHODS: tuple[str, ...] = ("basic", "percentile", "studentized")
"""Interval methods of :func:`bootstrap_interval` (the CLI adds "normal")."""

_ROWS_PER_CHUNK = 1024
"""Windows per matmul + selection chunk: few BLAS calls (multi-threaded BLAS pays per call
under load), and a (chunk, B) block of resample means that stays small (8 MB at B = 1000)."""

_SAFE_MAGNITUDE = 2.0**100
"""Centred windows with values in (2^-100, 2^100) are resampled unscaled (no overflow)."""

_GATHER_MAX_ROWS = 4
"""Up to this many windows, resample sums are gathered from the plan instead of a matmul."""


@dataclass(frozen=True, eq=False)
class Interval:
    """A confidence interval for the mean of each window.

    Attributes
    ----------
    low, high : ndarray of float64, shape samples.shape[:-1]
        Lower and upper endpoints (0-d arrays for one window, so ``float(high)`` works).
        Algorithm 1's GetUpperConfidence is ``high`` of the basic interval.
    center : ndarray of float64, same shape
        The window mean, mean(Q_N) of Algorithm 1.

    Notes
    -----
    ``==`` is identity (``eq=False``): a field-wise ``==`` of arrays has no truth value,
    so compare the endpoints themselves (``np.array_equal(a.high, b.high)``).
    """

    low: FloatArray
    high: FloatArray
    center: FloatArray

    @property
    def width(self) -> FloatArray:
        """high - low."""
        return self.high - self.low


# --------------------------------------------------------------------------- validation


def _samples_iv(samples: npt.ArrayLike, *, name: str = "samples") -> FloatArray:
    """samples as a float64 array (..., n) of finite values with n >= 2."""
    try:
        array = np.asarray(samples, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise TypeError(f"{name} must be an array of real numbers; got {samples!r}") from err
    if array.ndim == 0 or array.shape[-1] < 2:
        raise ValueError(
            f"{name} needs at least 2 samples along its last (time) axis; got shape {array.shape}"
        )
    if not np.isfinite(array).all():
        where = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
        raise ValueError(
            f"{name} must be finite; got {float(array[where])!r} at index {where} "
            f"of shape {array.shape}"
        )
    return array


def _alpha_iv(alpha: float) -> float:
    """alpha as a float in (0, 1)."""
    if not isinstance(alpha, numbers.Real) or isinstance(alpha, bool):
        raise TypeError(f"alpha must be a real number in (0, 1); got {alpha!r}")
    if not 0.0 < float(alpha) < 1.0:  # also rejects NaN
        raise ValueError(f"alpha must be in (0, 1); got {alpha!r}")
    return float(alpha)


def _is_int(value: object) -> bool:
    """True for Python and numpy integers, not for bools."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool | np.bool_)


def _as_int(value: object) -> int:
    """An integer checked by :func:`_is_int` as a Python int."""
    return operator.index(value)  # type: ignore[arg-type]


def _block_length_iv(block_length: object, n: int) -> int | Literal["auto"]:
    """None -> the paper's rule; "auto" kept; an int checked to lie in [1, n]."""
    if block_length is None:
        return paper_block_length(n)
    if isinstance(block_length, str):
        if block_length != "auto":
            raise ValueError(f"block_length must be an int, 'auto' or None; got {block_length!r}")
        return "auto"
    if not _is_int(block_length):
        raise ValueError(
            f"block_length must be an integer in [1, n={n}], 'auto' or None; got {block_length!r}"
        )
    if not 1 <= int(block_length) <= n:  # type: ignore[call-overload]
        raise ValueError(f"block_length must be in [1, n={n}]; got {block_length!r}")
    return _as_int(block_length)


def _n_resamples_iv(n_resamples: object, alpha: float) -> int:
    """B as an int large enough for the alpha/2 and 1 - alpha/2 quantiles to exist."""
    if not _is_int(n_resamples):
        raise TypeError(f"n_resamples must be an integer; got {n_resamples!r}")
    needed = min_resamples(alpha)
    if int(n_resamples) < needed:  # type: ignore[call-overload]
        raise ValueError(
            f"n_resamples must be at least {needed} for alpha={alpha!r} (so that the "
            f"alpha/2 quantile's order statistic j = floor(B*alpha/2 + (alpha+2)/6) is >= 1); "
            f"got {n_resamples!r}"
        )
    return _as_int(n_resamples)


def _method_iv(method: object) -> str:
    """method as one of :data:`BOOTSTRAP_METHODS`."""
    if method not in _ENDPOINTS:
        raise ValueError(f"method must be one of {BOOTSTRAP_METHODS}; got {method!r}")
    return str(method)


def _plan_iv(
    plan: object, shape: tuple[int, ...], block_length: object, alpha: float
) -> ResamplingPlan:
    """A plan matching the samples' window length, block length and leading axis."""
    if not isinstance(plan, ResamplingPlan):
        raise TypeError(f"plan must be a ResamplingPlan; got {type(plan).__name__}")
    n = shape[-1]
    if plan.n != n:
        raise ValueError(f"plan is for windows of n={plan.n}; samples have n={n}")
    if block_length is not None and block_length != plan.block_length:
        raise ValueError(
            f"block_length must be None or the plan's {plan.block_length} when a plan is "
            f"given; got {block_length!r}"
        )
    if plan.starts.ndim == 3 and (len(shape) < 2 or shape[0] != plan.starts.shape[0]):
        raise ValueError(
            f"a plan with a leading axis of {plan.starts.shape[0]} needs samples of shape "
            f"({plan.starts.shape[0]}, ..., n); got {shape}"
        )
    _n_resamples_iv(plan.n_resamples, alpha)
    return plan


@dataclass(frozen=True, eq=False)
class _BootstrapArgs:
    """The validated arguments of :func:`bootstrap_interval`."""

    samples: FloatArray
    alpha: float
    block_length: int | Literal["auto"]
    n_resamples: int
    method: str
    rng: np.random.Generator | None
    plan: ResamplingPlan | None


def _bootstrap_interval_iv(
    samples: npt.ArrayLike,
    alpha: float,
    block_length: object,
    n_resamples: object,
    method: object,
    rng: RNGLike,
    plan: object,
) -> _BootstrapArgs:
    """Validate the arguments of :func:`bootstrap_interval` (a plan fixes l and B)."""
    array = _samples_iv(samples)
    alpha = _alpha_iv(alpha)
    method = _method_iv(method)
    if plan is not None:
        checked = _plan_iv(plan, array.shape, block_length, alpha)
        return _BootstrapArgs(
            array, alpha, checked.block_length, checked.n_resamples, method, None, checked
        )
    return _BootstrapArgs(
        array,
        alpha,
        _block_length_iv(block_length, array.shape[-1]),
        _n_resamples_iv(n_resamples, alpha),
        method,
        as_generator(rng),
        None,
    )


# --------------------------------------------------------------------------- the core


def _block_sums(centred: FloatArray, block_length: int) -> FloatArray:
    """Sums of every overlapping block of length l, (..., n - l + 1), from cumulative sums."""
    cums = np.cumsum(centred, axis=-1)
    sums = cums[..., block_length - 1 :].copy()
    sums[..., 1:] -= cums[..., : cums.shape[-1] - block_length]
    return sums


Resampler: TypeAlias = Callable[[FloatArray], FloatArray]
"""Maps block values (rows, n - l + 1) to the (rows, B) sums of each resample's M picks."""


def plan_resampler(plan: ResamplingPlan) -> Resampler:
    """The resampler of a 2-D plan: a gather for a few windows, else one matmul.

    Matmul results go to two scratch buffers reused in turn from chunk to chunk (the
    studentized interval holds two results at once): a fresh multi-megabyte array per chunk
    costs as much in page faults as the selection itself. A result is valid until the
    resampler has been called twice more.
    """
    buffers: list[FloatArray] = []

    def resample(block_values: FloatArray) -> FloatArray:
        rows = block_values.shape[0]
        if rows <= _GATHER_MAX_ROWS:
            # A few windows: gathering B*M values beats building the count matrix.
            sums: FloatArray = np.take(block_values, plan.starts.T, axis=-1).sum(axis=-2)
            return sums
        if len(buffers) < 2 or buffers[0].shape[0] < rows:
            buffers.append(np.empty((rows, plan.n_resamples)))
            del buffers[:-2]
        buffers.reverse()
        out = buffers[0][:rows]
        np.matmul(block_values, plan.counts.T, out=out)
        return out

    return resample


@dataclass(frozen=True, eq=False)
class _Chunk:
    """Windows (rows, n), centred (and scaled), their means, how to resample their blocks."""

    centred: FloatArray
    mean: FloatArray
    block_length: int
    n_blocks: int
    resample: Resampler


def _resample_mean_quantiles(chunk: _Chunk, rule: QuantileRule) -> tuple[FloatArray, FloatArray]:
    """The alpha/2 and 1 - alpha/2 quantiles of the (centred) resample means T* - mean."""
    sums = chunk.resample(_block_sums(chunk.centred, chunk.block_length))
    # Order statistics commute with the positive scaling sum -> mean: scale four values only.
    t_low, t_high = select_quantiles(sums, rule)
    scale = 1.0 / (chunk.n_blocks * chunk.block_length)
    return t_low * scale, t_high * scale


def _basic(chunk: _Chunk, rule: QuantileRule) -> tuple[FloatArray, FloatArray]:
    """Algorithm 1: high = 2 mean - T*_{alpha/2}, low = 2 mean - T*_{1-alpha/2}."""
    t_low, t_high = _resample_mean_quantiles(chunk, rule)
    # 2 mean - T* = mean - (T* - mean), and the resample means are already centred.
    return chunk.mean - t_high, chunk.mean - t_low


def _percentile(chunk: _Chunk, rule: QuantileRule) -> tuple[FloatArray, FloatArray]:
    """Efron's percentile interval: (T*_{alpha/2}, T*_{1-alpha/2})."""
    t_low, t_high = _resample_mean_quantiles(chunk, rule)
    return chunk.mean + t_low, chunk.mean + t_high


def _bartlett_variance(centred: FloatArray, block_length: int) -> FloatArray:
    """sigma-hat^2 = sum_{|k|<l} (1 - |k|/l) gamma_k: the long-run variance matching the MBB."""
    n = centred.shape[-1]
    variance = np.einsum("ij,ij->i", centred, centred) / n
    for lag in range(1, block_length):
        gamma = np.einsum("ij,ij->i", centred[:, lag:], centred[:, : n - lag]) / n
        variance += 2.0 * (1.0 - lag / block_length) * gamma
    clipped: FloatArray = np.maximum(variance, 0.0)
    return clipped


def _studentized(chunk: _Chunk, rule: QuantileRule) -> tuple[FloatArray, FloatArray]:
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
    length, m = chunk.block_length, chunk.n_blocks
    block_means = _block_sums(chunk.centred, length) / length
    centre_star = block_means.mean(axis=-1, keepdims=True)
    sums = chunk.resample(block_means)  # M mean*_b
    squares = chunk.resample(block_means**2)  # sum_m U*_m^2
    # t*_b = sqrt(M l) (mean*_b - E*mean*) / sigma*_b
    #      = sqrt(M) (sums - M E*mean*) / sqrt(M squares - sums^2); sqrt(M) applied last.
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
    t_low, t_high = select_quantiles(t_star, rule)
    t_low, t_high = t_low * math.sqrt(m), t_high * math.sqrt(m)
    scale = np.sqrt(_bartlett_variance(chunk.centred, length) / chunk.centred.shape[-1])
    return _scaled_endpoints(chunk.mean, scale, t_low, t_high)


def _scaled_endpoints(
    mean: FloatArray, scale: FloatArray, t_low: FloatArray, t_high: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """(mean - t_high scale, mean - t_low scale), with 0 * inf taken as 0, never NaN."""
    with np.errstate(invalid="ignore"):
        low = mean - np.where(scale > 0.0, t_high * scale, 0.0)
        high = mean - np.where(scale > 0.0, t_low * scale, 0.0)
    return low, high


_ENDPOINTS: dict[str, Callable[[_Chunk, QuantileRule], tuple[FloatArray, FloatArray]]] = {
    "basic": _basic,
    "percentile": _percentile,
    "studentized": _studentized,
}


def interval_with_resampler(
    rows: FloatArray,
    block_length: int,
    n_blocks: int,
    resample: Resampler,
    rule: QuantileRule,
    method: str,
    chunk_rows: int | None = _ROWS_PER_CHUNK,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """low, high, center of validated windows (K, n), ``chunk_rows`` windows at a time.

    ``resample`` must accept any contiguous slice of rows when chunking (a plan's resampler
    does); ``chunk_rows=None`` processes all rows in one pass.
    """
    endpoints = _ENDPOINTS[method]
    mean = rows.mean(axis=-1)
    low = np.empty_like(mean)
    high = np.empty_like(mean)
    step = rows.shape[0] if chunk_rows is None else chunk_rows
    for start in range(0, rows.shape[0], max(step, 1)):
        part = slice(start, start + step)
        centred = rows[part] - mean[part, None]
        peak = np.abs(centred).max(axis=-1, initial=0.0)
        zeros = np.zeros_like(peak)  # endpoints are computed as offsets from the mean
        if peak.size and (peak.max() > _SAFE_MAGNITUDE or peak.min() < 1.0 / _SAFE_MAGNITUDE):
            # A power-of-two scale (exact) keeps squares and sums of huge or tiny values finite.
            scale = np.ldexp(1.0, np.frexp(peak)[1])
            chunk = _Chunk(centred / scale[:, None], zeros, block_length, n_blocks, resample)
            low_offset, high_offset = endpoints(chunk, rule)
            low[part] = mean[part] + scale * low_offset
            high[part] = mean[part] + scale * high_offset
        else:
            chunk = _Chunk(centred, zeros, block_length, n_blocks, resample)
            low_offset, high_offset = endpoints(chunk, rule)
            low[part] = mean[part] + low_offset
            high[part] = mean[part] + high_offset
    _collapse_constant(rows, mean, low, high)
    return low, high, mean


def _interval_rows(
    rows: FloatArray, plan: ResamplingPlan, rule: QuantileRule, method: str
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """low, high, center of windows (K, n) resampled with one 2-D plan, chunk by chunk."""
    if rows.shape[0] == 1 and method in _ONE_WINDOW:
        one = _one_window(rows[0], plan, rule, method)
        if one is not None:
            return one
    return interval_with_resampler(
        rows, plan.block_length, plan.n_blocks, plan_resampler(plan), rule, method
    )


_ONE_WINDOW = {"basic": -1.0, "percentile": 1.0}
"""Sign of the resample-mean offsets in the endpoints: basic reflects them, percentile not."""


def _one_window(
    x: FloatArray, plan: ResamplingPlan, rule: QuantileRule, method: str
) -> tuple[FloatArray, FloatArray, FloatArray] | None:
    """The lean path of one window for basic and percentile: the same arithmetic as the
    batch path with fewer, smaller steps (single-window latency). None: take the batch path.
    """
    mean = float(x.mean())
    centred = x - mean
    peak = float(np.abs(centred).max())
    if x.min() == x.max() or not 1.0 / _SAFE_MAGNITUDE < peak < _SAFE_MAGNITUDE:
        return None  # constant or extreme windows: the batch path handles them
    length = plan.block_length
    cums = np.cumsum(centred)
    sums = cums[length - 1 :].copy()
    sums[1:] -= cums[: cums.size - length]
    resample_sums = np.take(sums, plan.starts.T).sum(axis=0)
    lo, hi = rule.lower_index, rule.upper_index
    part = np.partition(resample_sums, sorted({lo, lo + 1, hi, hi + 1}))
    scale = 1.0 / (plan.n_blocks * length)
    t_low = _lerp_float(float(part[lo]), float(part[lo + 1]), rule.lower_weight, 0.0) * scale
    t_high = _lerp_float(float(part[hi]), float(part[hi + 1]), rule.upper_weight, 0.0) * scale
    if _ONE_WINDOW[method] < 0.0:  # basic: mean - (T* - mean) quantiles, reflected
        low, high = mean - t_high, mean - t_low
    else:
        low, high = mean + t_low, mean + t_high
    return np.array([low]), np.array([high]), np.array([mean])


def _collapse_constant(
    rows: FloatArray, mean: FloatArray, low: FloatArray, high: FloatArray
) -> None:
    """Constant windows get the exact zero-width interval at their value (in place)."""
    constant = (rows == rows[:, :1]).all(axis=-1)
    if constant.any():
        value = rows[constant, 0]
        mean[constant] = value
        low[constant] = value
        high[constant] = value


def interval_with_plan(
    rows: FloatArray, plan: ResamplingPlan, alpha: float, method: str
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """low, high, center for validated windows (K, n), or (R, K, n) with a plan per leading row.

    The unchecked core behind :func:`bootstrap_interval`, used by the online estimators.
    """
    rule = quantile_rule(plan.n_resamples, alpha)
    if plan.starts.ndim == 2:
        return _interval_rows(rows, plan, rule, method)
    parts = [
        _interval_rows(
            rows[r], ResamplingPlan(plan.n, plan.block_length, plan.starts[r]), rule, method
        )
        for r in range(rows.shape[0])
    ]
    low, high, center = (np.stack(arrays) for arrays in zip(*parts, strict=True))
    return low, high, center


def _grouped_by_block_length(
    rows: FloatArray, lengths: IntArray, args: _BootstrapArgs
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """'auto': windows grouped by their block length, one plan per group, groups by l."""
    assert args.rng is not None
    low = np.empty(rows.shape[0])
    high = np.empty(rows.shape[0])
    center = np.empty(rows.shape[0])
    for length in np.unique(lengths):  # ascending, so the draws are reproducible
        members = lengths == length
        plan = draw_plan(rows.shape[-1], int(length), args.n_resamples, rng=args.rng)
        low[members], high[members], center[members] = interval_with_plan(
            rows[members], plan, args.alpha, args.method
        )
    return low, high, center


def bootstrap_interval(
    samples: npt.ArrayLike,
    *,
    alpha: float = 0.05,
    block_length: BlockLength = None,
    n_resamples: int = 1000,
    method: BootstrapMethod = "basic",
    rng: RNGLike = None,
    plan: ResamplingPlan | None = None,
) -> Interval:
    """Moving-block-bootstrap confidence interval for the mean of each window (Algorithm 1).

    Parameters
    ----------
    samples : array_like, shape (..., n)
        Windows of dependent samples, time on the last axis (a window of Q_t(s, a) values, or
        of one weight). Every leading index is an independent query; all are computed in one
        vectorised pass. Values must be finite and n >= 2.
    alpha : float
        1 - confidence level, in (0, 1). The interval is two-sided, alpha/2 in each tail.
    block_length : int, "auto" or None
        None: the paper's rule round(n^(1/3)), at least 1 (section 3.2.1). An int in [1, n]:
        as given. "auto": per window by Politis & White (2004) with the Patton, Politis &
        White (2009) correction (:func:`optimal_block_length`), rounded; windows are grouped
        by their block length and each group gets its own plan.
    n_resamples : int
        B, the number of resamples; at least the smallest B for which the alpha/2 quantile
        exists (27 for alpha = 0.05; see :func:`rlci.stats.min_resamples`).
    method : {"basic", "percentile", "studentized"}
        "basic" is the paper's interval, Algorithm 1 exactly:
        ``high = 2 mean - T*_{alpha/2}``, ``low = 2 mean - T*_{1-alpha/2}``, with T*_beta the
        type-8 continuous sample quantile of the B resample means (lines 8-10; see
        :mod:`rlci.stats._quantile` for the index convention and its edges).
        "percentile": ``(T*_{alpha/2}, T*_{1-alpha/2})``. "studentized": block-studentized
        percentile-t after Goetze & Kuensch (1996), each resample studentized by its own
        blockwise standard error (see Notes).
    rng : None, int, SeedSequence or numpy.random.Generator
        Source of the resampling plan; the same seed gives the same interval.
    plan : ResamplingPlan, optional
        An explicit plan (from :func:`draw_plan`) instead of drawing one from ``rng``; it fixes
        l and B (``block_length`` must then be None or equal to the plan's, ``n_resamples`` is
        not used). A plan with starts (R, B, M) resamples ``samples[r]`` with ``starts[r]``.

    Returns
    -------
    Interval
        ``low``, ``high`` and ``center`` (the window mean), float64 of shape samples.shape[:-1].

    Raises
    ------
    ValueError
        Non-finite samples, n < 2, alpha outside (0, 1) or NaN, a block length that is not an
        integer in [1, n], too few resamples, an unknown method, a plan that does not fit.
    TypeError
        Arguments of the wrong type.

    Notes
    -----
    One plan of B x M block picks (M = floor(n/l)) is drawn per call and shared by every
    window of the call: each window's interval is a valid moving-block-bootstrap interval,
    but intervals of one call are not independent of each other. The block sums come from
    cumulative sums, the resample means of all windows from one matmul with the plan's count
    matrix, and only the four order statistics of the two quantiles are selected (partition,
    not sort). Samples are centred at their window mean first (exact zero width for a
    constant window, no cancellation for large offsets). For method "studentized",
    t*_b = sqrt(M l) (mean*_b - E*mean*) / sigma*_b with sigma*_b^2 = l/M sum_m (U*_m -
    mean*_b)^2 over the resample's block means U*_m, E*mean* the mean of all overlapping
    block means, and the original mean studentized by the Bartlett long-run variance with
    bandwidth l (Goetze & Kuensch 1996, Ann. Statist. 24, 1914-1933; Lahiri 2003,
    "Resampling Methods for Dependent Data", on second-order properties). A resample of
    identical blocks has sigma* = 0 and t* = +-inf: endpoints may then be infinite, never
    NaN.

    Examples
    --------
    >>> import numpy as np
    >>> from rlci.stats import bootstrap_interval
    >>> q = np.random.default_rng(0).standard_normal((3, 100))  # three windows
    >>> ci = bootstrap_interval(q, rng=1)
    >>> ci.high.shape
    (3,)
    """
    args = _bootstrap_interval_iv(samples, alpha, block_length, n_resamples, method, rng, plan)
    shape = args.samples.shape
    if args.plan is not None and args.plan.starts.ndim == 3:
        per_run = args.samples.reshape(shape[0], -1, shape[-1])
        low, high, center = interval_with_plan(per_run, args.plan, args.alpha, args.method)
    else:
        rows = args.samples.reshape(-1, shape[-1])
        if args.block_length == "auto":
            low, high, center = _grouped_by_block_length(rows, _auto_block_lengths_rows(rows), args)
        else:
            plan_ = args.plan
            if plan_ is None:
                assert args.rng is not None
                plan_ = draw_plan(shape[-1], args.block_length, args.n_resamples, rng=args.rng)
            low, high, center = interval_with_plan(rows, plan_, args.alpha, args.method)
    out = shape[:-1]
    return Interval(low.reshape(out), high.reshape(out), center.reshape(out))


# --------------------------------------------------------------------------- normal


def _normal_interval_iv(samples: npt.ArrayLike, alpha: float) -> tuple[FloatArray, float]:
    """Validate the arguments of :func:`normal_interval`."""
    return _samples_iv(samples), _alpha_iv(alpha)


def normal_endpoints(rows: FloatArray, alpha: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """low, high, center of the iid normal interval for validated windows (..., n)."""
    n = rows.shape[-1]
    mean = rows.mean(axis=-1)
    # s of the data divided by an exact power-of-two scale: no overflow for huge values
    _, exponent = np.frexp(np.abs(rows - mean[..., None]).max(axis=-1, initial=0.0))
    scale = np.ldexp(1.0, exponent)
    sd = (rows / scale[..., None]).std(axis=-1, ddof=1) * scale
    half = NormalDist().inv_cdf(1.0 - alpha / 2.0) * sd / math.sqrt(n)
    constant = (rows == rows[..., :1]).all(axis=-1)
    mean = np.where(constant, rows[..., 0], mean)
    half = np.where(constant, 0.0, half)
    return mean - half, mean + half, mean


def normal_interval(samples: npt.ArrayLike, *, alpha: float = 0.05) -> Interval:
    """The iid normal interval, the paper's baseline: mean +- z_{1-alpha/2} s / sqrt(n).

    Parameters
    ----------
    samples : array_like, shape (..., n)
        Windows, time on the last axis; finite, n >= 2.
    alpha : float
        1 - confidence level, in (0, 1).

    Returns
    -------
    Interval
        Of shape samples.shape[:-1]; s is the sample standard deviation (ddof = 1). It
        ignores dependence (section 6.1's "normal interval" exploration baseline).
    """
    rows, alpha = _normal_interval_iv(samples, alpha)
    low, high, center = normal_endpoints(rows, alpha)
    return Interval(np.asarray(low), np.asarray(high), np.asarray(center))
