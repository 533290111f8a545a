"""Argument checks shared by the public entry points of :mod:`rlci.stats`.

Thin compositions of :mod:`rlci._validation` for the arguments that several estimators
share (alpha, the number of resamples, the block-length rule), so that each states its
range and its message once.
"""

from __future__ import annotations

import warnings
from typing import Literal

import numpy as np

from rlci._typing import FloatArray
from rlci._validation import check_int, check_real, is_int, show
from rlci.stats._block_length import paper_block_length
from rlci.stats._quantile import min_resamples
from rlci.stats._saddlepoint import IDEAL_HAS_NO_STUDENTIZED


def alpha_iv(alpha: object) -> float:
    """alpha, 1 - confidence level, as a float in (0, 1)."""
    try:
        return check_real(alpha, "alpha", low=0, high=1, low_open=True, high_open=True)
    except ValueError:  # NaN, huge integers and out-of-range values get one message
        raise ValueError(f"alpha must be in (0, 1); got {show(alpha)}") from None


def warn_constant_windows(windows: FloatArray) -> None:
    """One RuntimeWarning if any window (time last) holds a single value throughout.

    Such a window gets a zero-width interval from every method: nothing in it measures
    its uncertainty, which is not the same as its mean being known. Points at the caller
    of the public interval function.
    """
    constant = (windows == windows[..., :1]).all(axis=-1)
    count = int(np.count_nonzero(constant))
    if count:
        where = f", the first at batch index {tuple(np.argwhere(constant)[0].tolist())}"
        warnings.warn(
            f"samples: {count} of {constant.size} window(s) are constant (all values "
            f"equal{where if constant.ndim else ''}); their intervals have zero width, "
            "which shows no spread in the window, not a known mean",
            RuntimeWarning,
            stacklevel=3,
        )


MAX_RESAMPLES = 2**63 - 1
"""More resamples than a signed 64-bit count are never feasible."""

RESAMPLING_ALPHA_MIN = 1e-18
"""An alpha whose min_resamples is below :data:`MAX_RESAMPLES` (1.3e18 at 1e-18)."""

IDEAL_ALPHA_MIN = 1e-12
"""The smallest alpha of the ideal bootstrap: its saddlepoint inverts 1 - alpha/2, which
rounds to 1 in floats below about 1e-16 (the range is fixed_b's, 1e-12)."""


def resampling_alpha_iv(alpha: float) -> float:
    """``alpha`` if some feasible B has its alpha/2 quantile; else a ValueError naming the
    smallest alpha that has one (min_resamples is about 4 / (3 alpha))."""
    needed = min_resamples(alpha)
    if needed > MAX_RESAMPLES:
        raise ValueError(
            f"alpha={alpha!r} is too small to resample: its alpha/2 quantile needs at least "
            f"about 10^{len(str(needed)) - 1} resamples; alpha must be at least "
            f"{RESAMPLING_ALPHA_MIN!r} for a bootstrap (normal and hac intervals take any alpha)"
        )
    return alpha


def n_resamples_iv(n_resamples: object, alpha: float) -> int:
    """B as an int large enough for the alpha/2 and 1 - alpha/2 quantiles to exist."""
    value = check_int(n_resamples, "n_resamples")
    needed = min_resamples(resampling_alpha_iv(alpha))
    if value < needed:
        raise ValueError(
            f"n_resamples must be at least {needed} for alpha={alpha!r} (so that the "
            f"alpha/2 quantile's order statistic j = floor(B*alpha/2 + (alpha+2)/6) is >= 1); "
            f"got {show(n_resamples)}"
        )
    return value


def resamples_or_ideal_iv(n_resamples: object, alpha: float, method: str) -> int | None:
    """B as for :func:`n_resamples_iv`, or None for the ideal bootstrap (not studentized)."""
    if n_resamples is None:
        if method == "studentized":
            raise ValueError(IDEAL_HAS_NO_STUDENTIZED)
        if not IDEAL_ALPHA_MIN <= alpha <= 1.0 - IDEAL_ALPHA_MIN:
            raise ValueError(
                f"alpha must be in [{IDEAL_ALPHA_MIN!r}, 1 - {IDEAL_ALPHA_MIN!r}] for the ideal "
                f"bootstrap (n_resamples=None; its saddlepoint inverts 1 - alpha/2); "
                f"got {show(alpha)}"
            )
        return None
    return n_resamples_iv(n_resamples, alpha)


def block_rule_iv(block_length: object) -> int | Literal["auto"] | None:
    """A block-length rule: None (the paper's), "auto", or an integer (range checked later)."""
    if block_length is None:
        return None
    if isinstance(block_length, str):
        if block_length != "auto":
            raise ValueError(
                f"block_length must be an int, 'auto' or None; got {show(block_length)}"
            )
        return "auto"
    if not is_int(block_length):
        raise TypeError(
            "block_length must be an integer, 'auto' or None; got "
            f"{type(block_length).__name__} {show(block_length)}"
        )
    return check_int(block_length, "block_length")


def two_blocks_iv(block_length: int, n: int) -> int:
    """``block_length`` if it leaves at least two blocks in a window of n: 1 <= l <= n // 2.

    With one block (l > n / 2) every resample is that block's start shifted: the basic and
    percentile intervals shrink towards zero width and the studentized one has no spread to
    studentize by, so such lengths are refused rather than answered.
    """
    if not 1 <= block_length <= n:
        raise ValueError(
            f"block_length must be in [1, n={n}]; got {block_length!r} (and at most "
            f"n // 2 = {n // 2}, so that every resample has at least two blocks)"
        )
    if block_length > n // 2:
        raise ValueError(
            f"block_length={block_length!r} leaves fewer than two blocks in a window of "
            f"n={n} samples; it must be at most n // 2 = {n // 2}"
        )
    return block_length


def block_length_iv(block_length: object, n: int) -> int | Literal["auto"]:
    """None -> the paper's rule for n; "auto" kept; an int checked to lie in [1, n // 2]."""
    rule = block_rule_iv(block_length)
    if rule is None:
        return paper_block_length(n)
    return rule if rule == "auto" else two_blocks_iv(rule, n)
