"""Moving-block-bootstrap and normal confidence intervals for the mean of a window.

The paper's interval is ``bootstrap_interval(samples, method="basic")``: Algorithm 1 of
White & White, vectorised over every leading index of ``samples``. The arithmetic lives in
:mod:`rlci.stats._core`; this module validates the arguments and picks the plans.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, TypeAlias

import numpy as np
import numpy.typing as npt

from rlci._rng import as_generator
from rlci._typing import FloatArray, IntArray, RNGLike
from rlci._validation import check_choice, check_level, check_samples, time_axis_last
from rlci.stats._args import (
    alpha_iv,
    block_length_iv,
    resamples_or_ideal_iv,
    warn_constant_windows,
)
from rlci.stats._block_length import auto_block_lengths_rows
from rlci.stats._core import interval_rows, normal_endpoints
from rlci.stats._methods import BOOTSTRAP_METHODS, BootstrapMethod
from rlci.stats._plan import ResamplingPlan, draw_plan_unchecked, plan_iv
from rlci.stats._resample import interval_with_plan
from rlci.stats._saddlepoint import IdealBootstrap

BlockLength: TypeAlias = "int | Literal['auto'] | None"


@dataclass(frozen=True, eq=False)
class Interval:
    """A confidence interval for the mean of each window.

    Attributes
    ----------
    low, high : ndarray of float64, the shape of samples without its time axis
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


@dataclass(frozen=True, eq=False)
class _BootstrapArgs:
    """The validated arguments of :func:`bootstrap_interval`."""

    samples: FloatArray
    alpha: float
    block_length: int | Literal["auto"]
    n_resamples: int | None  # None: the ideal bootstrap
    method: str
    rng: np.random.Generator | None
    plan: ResamplingPlan | None


def _bootstrap_interval_iv(
    samples: npt.ArrayLike,
    alpha: object,
    block_length: object,
    n_resamples: object,
    method: object,
    rng: RNGLike,
    plan: object,
) -> _BootstrapArgs:
    """Validate the arguments of :func:`bootstrap_interval` (a plan fixes l and B)."""
    array = check_samples(samples)
    level = alpha_iv(alpha)
    chosen = check_choice(method, "method", BOOTSTRAP_METHODS)
    if plan is not None:
        if n_resamples is None:
            raise ValueError(
                "n_resamples=None (the ideal bootstrap) uses no resampling plan; got a plan "
                "as well: pass one or the other"
            )
        checked = plan_iv(plan, array.shape, block_length, level)
        return _BootstrapArgs(
            array, level, checked.block_length, checked.n_resamples, chosen, None, checked
        )
    return _BootstrapArgs(
        array,
        level,
        block_length_iv(block_length, array.shape[-1]),
        resamples_or_ideal_iv(n_resamples, level, chosen),
        chosen,
        as_generator(rng),
        None,
    )


# --------------------------------------------------------------------------- bootstrap


def _grouped_by_block_length(
    rows: FloatArray, lengths: IntArray, args: _BootstrapArgs
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """'auto': windows grouped by their block length, one plan per group, groups by l."""
    low = np.empty(rows.shape[0])
    high = np.empty(rows.shape[0])
    center = np.empty(rows.shape[0])
    for length in np.unique(lengths):  # ascending, so the draws are reproducible
        members = lengths == length
        low[members], high[members], center[members] = _rows_interval(
            rows[members], int(length), args
        )
    return low, high, center


def _rows_interval(
    rows: FloatArray, block_length: int, args: _BootstrapArgs, plan: ResamplingPlan | None = None
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """low, high, center of windows (K, n) with one block length: ideal, or one plan."""
    if args.n_resamples is None:
        n_blocks = rows.shape[-1] // block_length
        return interval_rows(rows, block_length, n_blocks, IdealBootstrap(args.alpha), args.method)
    if plan is None:
        assert args.rng is not None
        plan = draw_plan_unchecked(rows.shape[-1], block_length, args.n_resamples, args.rng)
    return interval_with_plan(rows, plan, args.alpha, args.method)


def bootstrap_interval(
    samples: npt.ArrayLike,
    *,
    alpha: float | None = None,
    confidence_level: float | None = None,
    axis: int = -1,
    block_length: BlockLength = None,
    n_resamples: int | None = 1000,
    method: BootstrapMethod = "basic",
    rng: RNGLike = None,
    plan: ResamplingPlan | None = None,
) -> Interval:
    """Moving-block-bootstrap confidence interval for the mean of each window (Algorithm 1).

    Parameters
    ----------
    samples : array_like
        Windows of dependent samples, time along ``axis`` (a window of Q_t(s, a) values, or
        of one weight). Every index of the other axes is an independent query; all are
        computed in one vectorised pass. Values must be finite and n >= 2.
    alpha : float, optional
        1 - confidence level, in (0, 0.5]; 0.05 if neither it nor ``confidence_level`` is
        given. The interval is two-sided, alpha/2 in each tail. A value above 0.5 (say 0.9,
        meaning a 90% interval) is refused: pass ``confidence_level=0.9``.
    confidence_level : float, optional
        scipy's name for 1 - alpha, in [0.5, 1); give it or ``alpha``, not both.
        ``confidence_level=0.95`` is ``alpha=0.05`` exactly.
    axis : int
        The time axis of ``samples`` (scipy's convention): -1, the last, by default; the
        other axes are the batch, in their order. ``bootstrap_interval(x, axis=0)`` of a
        (n, K) array of K series with time first, as pandas lays a data frame out, equals
        ``bootstrap_interval(x.T)`` bit for bit.
    block_length : int, "auto" or None
        None: the paper's rule round(n^(1/3)), at least 1 (section 3.2.1). An int in
        [1, n // 2]: as given (a longer block would leave fewer than two blocks per
        resample). "auto": per window by Politis & White (2004) with the Patton, Politis &
        White (2009) correction (:func:`optimal_block_length`), rounded; windows are grouped
        by their block length and each group gets its own plan.
    n_resamples : int or None
        B, the number of resamples; at least the smallest B for which the alpha/2 quantile
        exists (27 for alpha = 0.05; see :func:`rlci.stats.min_resamples`). None: the ideal
        bootstrap, B -> infinity, without resampling (methods "basic" and "percentile"; see
        Notes): no plan is drawn and ``rng`` is not used.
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
        not used). A plan with starts (R, B, M) resamples ``samples[r]`` with ``starts[r]``
        (``r`` indexing the first batch axis).

    Returns
    -------
    Interval
        ``low``, ``high`` and ``center`` (the window mean), float64 of the shape of
        ``samples`` without its time axis.

    Raises
    ------
    ValueError
        A studentized bound that is infinite (a degenerate window: more than alpha/2 of
        its resamples have zero spread), non-finite samples, n < 2, alpha outside (0, 0.5]
        or NaN, both alpha and confidence_level, an axis that ``samples`` lacks, a block
        length that is not an integer in [1, n // 2], too few resamples, an unknown
        method, a plan that does not fit; ``n_resamples=None`` with method "studentized"
        or with a plan.
    TypeError
        Arguments of the wrong type.

    Warns
    -----
    RuntimeWarning
        Once per call if some windows are constant (all values equal), naming how many:
        their intervals have zero width, which shows no spread, not a known mean.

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

    Magnitudes: windows are centred and, where their values are huge or tiny, divided by a
    power of two (exact) before any sum or square, so every finite input gives a result
    without overflow; an endpoint beyond the float range (the mean of values near
    1.8e308 plus a margin) is reported as the largest finite float of its sign.

    The ideal bootstrap (``n_resamples=None``) replaces the B resamples by the
    distribution they sample: the resample mean T* is the mean of M independent uniform
    picks from the N = n - l + 1 block means b_j, and its quantiles T*_{alpha/2},
    T*_{1-alpha/2} (the B -> infinity limit of lines 8-10) are computed from the block
    means. Generally by the saddlepoint approximation of Daniels (1954) and Lugannani &
    Rice (1980), as applied to bootstrap distributions by Davison & Hinkley (1988,
    Biometrika 75, 417-431): with the cumulant generating function
    K(t) = M log((1/N) sum_j exp(t b_j / M)) of T*, P(T* <= K'(t)) ~ Phi(r*) with
    r* = w + log(u/w)/w, w = sign(t) sqrt(2 (t K'(t) - K(t))), u = t sqrt(K''(t)), solved
    for each quantile by a Newton iteration, window by window in compiled code. Short
    windows whose C(N + M - 1, M) multisets of picks are few (n <= 11 under the paper's
    rule) get the exact distribution; windows with a few extreme block means (strong
    skewness, or no saddlepoint root) get the M-fold convolution on a fine grid. The
    endpoints are then as for B resamples (basic: 2 mean - T*; percentile: T*). Accuracy:
    a median error of about 0.1% of the interval width at n = 15..100 against 200,000
    resamples, where B = 1000 misses the ideal quantiles by a median 1.2-1.5%; it is
    weakest for short windows with lumpy distributions at M = 7 or so (n = 15 to 23 under
    the paper's rule: up to a few per cent of the width in rare windows) and for
    lattice-like data with few distinct block means (within about one lattice step of the
    ideal atom). Constant windows keep zero width. See :mod:`rlci.stats._saddlepoint`.

    Examples
    --------
    >>> import numpy as np
    >>> from rlci.stats import bootstrap_interval
    >>> q = np.random.default_rng(0).standard_normal((3, 100))  # three windows
    >>> ci = bootstrap_interval(q, rng=1)
    >>> ci.high.shape
    (3,)
    >>> ideal = bootstrap_interval(q, n_resamples=None)  # no resampling, no rng
    >>> bool((ideal.low < ideal.center).all())
    True
    """
    args = _bootstrap_interval_iv(
        time_axis_last(samples, axis),
        check_level(alpha, confidence_level),
        block_length,
        n_resamples,
        method,
        rng,
        plan,
    )
    interval = _bootstrap(args)
    if args.method == "studentized":
        _studentized_finite(interval.low, interval.high)
    warn_constant_windows(args.samples)
    return interval


def bootstrap_interval_unbounded(
    samples: npt.ArrayLike,
    *,
    alpha: float = 0.05,
    block_length: BlockLength = None,
    n_resamples: int | None = 1000,
    method: BootstrapMethod = "basic",
    rng: RNGLike = None,
    plan: ResamplingPlan | None = None,
) -> Interval:
    """:func:`bootstrap_interval`, but a degenerate studentized window keeps its infinite
    bound instead of being refused: for studies that count such an interval as covering
    (the coverage experiment), where one window must not stop the others. Time is last,
    ``alpha`` in (0, 1) and constant windows pass without a warning (an online estimator
    meets them at every step)."""
    args = _bootstrap_interval_iv(samples, alpha, block_length, n_resamples, method, rng, plan)
    return _bootstrap(args)


def _bootstrap(args: _BootstrapArgs) -> Interval:
    """The interval of validated arguments (see :func:`bootstrap_interval`)."""
    shape = args.samples.shape
    if args.plan is not None and args.plan.starts.ndim == 3:
        per_run = args.samples.reshape(shape[0], -1, shape[-1])
        low, high, center = interval_with_plan(per_run, args.plan, args.alpha, args.method)
    else:
        rows = args.samples.reshape(-1, shape[-1])
        if args.block_length == "auto":
            low, high, center = _grouped_by_block_length(rows, auto_block_lengths_rows(rows), args)
        else:
            length = args.block_length if args.plan is None else args.plan.block_length
            low, high, center = _rows_interval(rows, int(length), args, args.plan)
    out = shape[:-1]
    return Interval(low.reshape(out), high.reshape(out), center.reshape(out))


def _studentized_finite(low: FloatArray, high: FloatArray) -> None:
    """ValueError naming the windows whose studentized bound is infinite (finite input)."""
    bad = ~(np.isfinite(low) & np.isfinite(high))
    if bad.any():
        where = np.flatnonzero(bad.ravel())
        raise ValueError(
            f"samples: the studentized bootstrap has no finite bound for window(s) "
            f"{where[:5].tolist()} of {bad.size}: at least alpha/2 of the resamples repeat "
            "one block value, so their spread is 0 and t* is infinite; use method='basic' "
            "or 'percentile', or a shorter block_length"
        )


# --------------------------------------------------------------------------- normal


def normal_interval(
    samples: npt.ArrayLike,
    *,
    alpha: float | None = None,
    confidence_level: float | None = None,
    axis: int = -1,
) -> Interval:
    """The iid normal interval, the paper's baseline: mean +- z_{1-alpha/2} s / sqrt(n).

    Parameters
    ----------
    samples : array_like
        Windows, time along ``axis``; finite, n >= 2.
    alpha, confidence_level : float, optional
        As in :func:`bootstrap_interval`: alpha in (0, 0.5] (0.05 by default) or
        confidence_level = 1 - alpha in [0.5, 1), not both.
    axis : int
        The time axis (-1 by default); the other axes are the batch.

    Returns
    -------
    Interval
        Of the shape of ``samples`` without its time axis; s is the sample standard
        deviation (ddof = 1). It ignores dependence (section 6.1's "normal interval"
        exploration baseline).

    Warns
    -----
    RuntimeWarning
        Once per call if some windows are constant (zero-width intervals), naming how many.
    """
    rows = check_samples(time_axis_last(samples, axis))
    low, high, center = normal_endpoints(rows, alpha_iv(check_level(alpha, confidence_level)))
    warn_constant_windows(rows)
    return Interval(np.asarray(low), np.asarray(high), np.asarray(center))
