"""The intervals the coverage study compares, as one mapping of small functions.

Every method maps a batch of windows (R, n) and one bootstrap SeedSequence per window to
``(low, high)`` arrays of shape (R,). A window's interval depends only on that window
and its own SeedSequence, so results do not depend on how replications are batched.

Names (they appear in records, ``summary.json`` keys and the report):

- ``normal``: the iid normal interval, the paper's baseline (:func:`rlci.stats.normal_interval`);
- ``hac``: normal critical value with a Bartlett (Newey-West) long-run variance and the
  Andrews (1991) AR(1) plug-in bandwidth (:func:`rlci.stats.hac_interval`);
- ``mbb_basic``, ``mbb_percentile``, ``mbb_studentized``: the moving block bootstrap
  with the paper's block length round(n^(1/3)) (:func:`rlci.stats.bootstrap_interval`;
  ``mbb_basic`` is the paper's interval, Algorithm 1);
- the same three with suffix ``_auto``: block length by Politis-White (2004) with the
  Patton-Politis-White (2009) correction;
- ``mbb_basic_ideal``: the paper's basic interval with the ideal bootstrap's quantiles
  (B -> infinity, by a saddlepoint approximation; ``n_resamples=None``): no resampling,
  so it uses no SeedSequence;
- ``fixed_b``: the fixed-b HAC interval with b = 1 and the Kiefer-Vogelsang critical
  value (Kiefer-Vogelsang-Bunzel; ``fixed_b_interval(..., calibration="none")``);
- ``fixed_b_ar1``: the same with the critical value calibrated to each window's AR(1)
  coefficient (:func:`rlci.stats.fixed_b_interval`'s default; rlci's recommendation);
- ``fixed_b_sieve``: the same calibrated to the AR(1) equivalent to each window's
  AIC-chosen AR(p) fit (``fixed_b_interval(..., calibration="sieve")``).

The three MBB methods of one block-length rule share each window's resampling plan (the
same SeedSequence draws the same plan), which is valid for each and saves nothing but
time; B = ``n_resamples`` resamples (1000 by default, as in the paper).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from rlci._rng import child_seed
from rlci._typing import FloatArray, IntArray
from rlci.stats import (
    auto_block_lengths,
    bootstrap_interval,
    fixed_b_interval,
    hac_interval,
    normal_interval,
    paper_block_length,
)
from rlci.stats._interval import bootstrap_interval_unbounded

Endpoints = tuple[FloatArray, FloatArray]
Method = Callable[[FloatArray, Sequence[np.random.SeedSequence], float, int], Endpoints]
"""``method(samples (R, n), seeds (R,), alpha, n_resamples) -> (low, high)``."""


def _normal(
    samples: FloatArray, seeds: Sequence[np.random.SeedSequence], alpha: float, n_resamples: int
) -> Endpoints:
    """iid normal interval (no randomness)."""
    interval = normal_interval(samples, alpha=alpha)
    return interval.low, interval.high


def _hac(
    samples: FloatArray, seeds: Sequence[np.random.SeedSequence], alpha: float, n_resamples: int
) -> Endpoints:
    """Normal interval with the Andrews-bandwidth Bartlett variance."""
    interval = hac_interval(samples, alpha=alpha, bandwidth="andrews")
    return interval.low, interval.high


def _fixed_b(
    samples: FloatArray, seeds: Sequence[np.random.SeedSequence], alpha: float, n_resamples: int
) -> Endpoints:
    """Fixed-b interval, b = 1, Kiefer-Vogelsang critical value."""
    interval = fixed_b_interval(samples, alpha=alpha, b=1.0, calibration="none")
    return interval.low, interval.high


def _fixed_b_ar1(
    samples: FloatArray, seeds: Sequence[np.random.SeedSequence], alpha: float, n_resamples: int
) -> Endpoints:
    """Fixed-b interval, b = 1, AR(1)-calibrated critical value per window."""
    interval = fixed_b_interval(samples, alpha=alpha, b=1.0, calibration="ar1")
    return interval.low, interval.high


def _fixed_b_sieve(
    samples: FloatArray, seeds: Sequence[np.random.SeedSequence], alpha: float, n_resamples: int
) -> Endpoints:
    """Fixed-b interval, b = 1, critical value from each window's AR(p) sieve."""
    interval = fixed_b_interval(samples, alpha=alpha, b=1.0, calibration="sieve")
    return interval.low, interval.high


def _paper_lengths(samples: FloatArray) -> IntArray:
    """The paper's block length (:func:`rlci.stats.paper_block_length`) for every window."""
    return np.full(samples.shape[0], paper_block_length(samples.shape[-1]), dtype=np.intp)


def _mbb(method: str, rule: Callable[[FloatArray], IntArray], child: int) -> Method:
    """MBB ``method`` with block lengths from ``rule``, one call per window."""

    def endpoints(
        samples: FloatArray, seeds: Sequence[np.random.SeedSequence], alpha: float, n_resamples: int
    ) -> Endpoints:
        lengths = rule(samples)
        low = np.empty(samples.shape[0])
        high = np.empty(samples.shape[0])
        for row, (window, seed) in enumerate(zip(samples, seeds, strict=True)):
            rng = np.random.default_rng(child_seed(seed, child))
            # An infinite studentized bound (a degenerate window) covers: counted, not refused.
            interval = bootstrap_interval_unbounded(
                window,
                alpha=alpha,
                block_length=int(lengths[row]),
                n_resamples=n_resamples,
                method=method,  # type: ignore[arg-type]
                rng=rng,
            )
            low[row], high[row] = float(interval.low), float(interval.high)
        return low, high

    return endpoints


def _mbb_basic_ideal(
    samples: FloatArray, seeds: Sequence[np.random.SeedSequence], alpha: float, n_resamples: int
) -> Endpoints:
    """MBB basic with the paper's block length and the ideal bootstrap (no randomness)."""
    interval = bootstrap_interval(samples, alpha=alpha, n_resamples=None)
    return interval.low, interval.high


METHODS: dict[str, Method] = {
    "normal": _normal,
    "hac": _hac,
    "mbb_basic": _mbb("basic", _paper_lengths, 0),
    "mbb_percentile": _mbb("percentile", _paper_lengths, 0),
    "mbb_studentized": _mbb("studentized", _paper_lengths, 0),
    "mbb_basic_auto": _mbb("basic", auto_block_lengths, 1),
    "mbb_percentile_auto": _mbb("percentile", auto_block_lengths, 1),
    "mbb_studentized_auto": _mbb("studentized", auto_block_lengths, 1),
    "mbb_basic_ideal": _mbb_basic_ideal,
    "fixed_b": _fixed_b,
    "fixed_b_ar1": _fixed_b_ar1,
    "fixed_b_sieve": _fixed_b_sieve,
}
"""Every compared interval by name, in report order."""

RECOMMENDED = "fixed_b_ar1"
"""The method rlci recommends (see the package docstring for the evidence)."""
