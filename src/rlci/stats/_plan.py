"""Resampling plans of the moving block bootstrap: which blocks each resample concatenates.

A plan fixes, for B resamples, the start indices of the M = floor(n/l) overlapping blocks
of length l that each resample concatenates (Algorithm 1 lines 2-5; Kuensch 1989). Because
the resample mean of a window is a linear function of its block sums, one plan serves any
number of windows of the same length at once: with S the (K, n - l + 1) block sums and
C the (B, n - l + 1) count matrix of the plan (how often each block is picked by each
resample), the B resample means of every window are ``S @ C.T / (M l)``, one BLAS matmul.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import numpy.typing as npt

from rlci._typing import FloatArray
from rlci._validation import check_int, show
from rlci.stats._args import n_resamples_iv, two_blocks_iv


@dataclass(frozen=True, eq=False)
class ResamplingPlan:
    """The block picks of B moving-block resamples of windows of length ``n``.

    Attributes
    ----------
    n : int
        Window length the plan is for.
    block_length : int
        Block length l, in [1, n // 2] for plans from :func:`draw_plan`.
    starts : ndarray of int, shape (..., B, M)
        0-based start index of each picked block, in [0, n - l]; M = floor(n / l). A leading
        axis (R, B, M) holds one plan per leading row of the samples (one per run in the
        online estimators), so row r of the samples is resampled by ``starts[r]`` only.

    Notes
    -----
    Plans are drawn by :func:`draw_plan`; the count matrix is derived once, lazily, and
    cached on the plan (so a plan reused for several calls pays for it once). ``==`` is
    identity (``eq=False``: the starts are an array); compare ``starts`` to compare plans.
    """

    n: int
    block_length: int
    starts: npt.NDArray[np.integer]

    @property
    def n_resamples(self) -> int:
        """B, the number of resamples."""
        return int(self.starts.shape[-2])

    @property
    def n_blocks(self) -> int:
        """M = floor(n / l), the blocks concatenated per resample."""
        return int(self.starts.shape[-1])

    @property
    def n_starts(self) -> int:
        """n - l + 1, the number of overlapping blocks to pick from."""
        return self.n - self.block_length + 1

    @cached_property
    def counts(self) -> FloatArray:
        """Count matrix (..., B, n - l + 1): how often resample b picks block k."""
        out = np.empty((*self.starts.shape[:-1], self.n_starts))
        count_matrix(self.starts, self.n_starts, out=out)
        return out


def count_matrix(starts: npt.NDArray[np.integer], n_starts: int, *, out: FloatArray) -> FloatArray:
    """Write the counts (..., B, n_starts) of the block starts (..., B, M) into ``out``."""
    n_rows = int(np.prod(starts.shape[:-1]))
    offsets = np.arange(n_rows, dtype=np.intp)[:, None] * n_starts
    flat = (starts.reshape(n_rows, -1) + offsets).ravel()
    counts = np.bincount(flat, minlength=n_rows * n_starts)
    np.copyto(out, counts.reshape(out.shape), casting="unsafe")
    return out


def _integer_dtype(high: int) -> type[np.unsignedinteger]:
    """The narrowest unsigned dtype numpy's bounded integer draw supports for [0, high)."""
    return np.uint16 if high <= np.iinfo(np.uint16).max else np.uint32


def draw_plan(
    n: int,
    block_length: int,
    n_resamples: int,
    *,
    rng: np.random.Generator,
    n_plans: int | None = None,
) -> ResamplingPlan:
    """Draw a moving-block resampling plan: B x M block starts, uniform on [0, n - l].

    Parameters
    ----------
    n, block_length, n_resamples : int
        Window length n >= 2, block length l (1 <= l <= n // 2, so that each resample
        concatenates at least two blocks) and number of resamples B >= 1.
    rng : numpy.random.Generator
        Source of the picks; nothing else is drawn from it.
    n_plans : int, optional
        If given (>= 1), draw ``n_plans`` independent plans stacked as starts (n_plans, B, M).

    Raises
    ------
    TypeError
        A non-integer size or an ``rng`` that is not a Generator.
    ValueError
        A size out of its range.

    Notes
    -----
    The starts are drawn as uint16 (uint32 for n > 65535) by numpy's unbiased bounded
    integer sampler (Lemire's method), about a third cheaper than int64 draws.
    """
    n = check_int(n, "n", minimum=2)
    block_length = two_blocks_iv(check_int(block_length, "block_length", minimum=1), n)
    n_resamples = check_int(n_resamples, "n_resamples", minimum=1)
    if not isinstance(rng, np.random.Generator):
        raise TypeError(
            f"rng must be a numpy.random.Generator; got {type(rng).__name__} {show(rng)}"
        )
    if n_plans is not None:
        n_plans = check_int(n_plans, "n_plans", minimum=1)
    return draw_plan_unchecked(n, block_length, n_resamples, rng, n_plans)


def draw_plan_unchecked(
    n: int,
    block_length: int,
    n_resamples: int,
    rng: np.random.Generator,
    n_plans: int | None = None,
) -> ResamplingPlan:
    """:func:`draw_plan` for arguments its callers have validated (the hot paths)."""
    # Drawn as (..., M, B) and returned as a (..., B, M) view: summing the M picks of every
    # resample is then M vector additions of length B (the single-window gather path).
    shape: tuple[int, ...] = (n // block_length, n_resamples)
    if n_plans is not None:
        shape = (n_plans, *shape)
    high = n - block_length + 1
    starts = rng.integers(0, high, size=shape, dtype=_integer_dtype(high))
    return ResamplingPlan(n=n, block_length=block_length, starts=starts.swapaxes(-1, -2))


def plan_iv(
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
    if plan.n_blocks < 2:
        raise ValueError(
            f"plan must concatenate at least two blocks per resample; got {plan.n_blocks} "
            f"(block_length={plan.block_length}, n={plan.n})"
        )
    n_resamples_iv(plan.n_resamples, alpha)
    return plan
