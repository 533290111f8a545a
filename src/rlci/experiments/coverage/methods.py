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

Every entry of :data:`rlci.stats.INTERVAL_METHODS` is compared: a bootstrap method as
``mbb_<name>`` and ``mbb_<name>_auto``, a closed form under its own name.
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
    BOOTSTRAP_METHODS,
    INTERVAL_METHODS,
    PAPER_METHOD,
    auto_block_lengths,
    bootstrap_interval,
    paper_block_length,
)
from rlci.stats._interval import bootstrap_interval_unbounded

Endpoints = tuple[FloatArray, FloatArray]
Method = Callable[[FloatArray, Sequence[np.random.SeedSequence], float, int], Endpoints]
"""``method(samples (R, n), seeds (R,), alpha, n_resamples) -> (low, high)``."""


def _closed_form(name: str, **options: object) -> Method:
    """The closed-form interval ``name`` of :data:`rlci.stats.INTERVAL_METHODS` with the
    study's ``options`` (no randomness)."""
    compute = INTERVAL_METHODS[name].compute

    def endpoints(
        samples: FloatArray, seeds: Sequence[np.random.SeedSequence], alpha: float, n_resamples: int
    ) -> Endpoints:
        interval = compute(samples, alpha=alpha, **options)
        return interval.low, interval.high

    return endpoints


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


_CLOSED_FORM_OPTIONS: dict[str, dict[str, object]] = {
    "hac": {"bandwidth": "andrews"},
    "fixed_b": {"b": 1.0, "calibration": "none"},
    "fixed_b_ar1": {"b": 1.0, "calibration": "ar1"},
    "fixed_b_sieve": {"b": 1.0, "calibration": "sieve"},
}
"""The study's options of its closed-form intervals (by study name; ``fixed_b_*`` are
:func:`rlci.stats.fixed_b_interval` with other calibrations)."""


_BASELINES = ("normal", "hac")
"""The closed forms reported before the bootstrap (the paper's baseline and HAC)."""


def _methods() -> dict[str, Method]:
    """The study's intervals from :data:`rlci.stats.INTERVAL_METHODS`, in report order:
    the baselines, every bootstrap method with the paper's and with the automatic block
    length, the paper's interval by the ideal bootstrap, then every other closed form
    followed by its study variants (``<name>_<variant>`` in :data:`_CLOSED_FORM_OPTIONS`)."""
    closed = [m.name for m in INTERVAL_METHODS.values() if not m.bootstrap]
    baselines = [name for name in closed if name in _BASELINES]
    methods = {name: _closed_form(name, **_CLOSED_FORM_OPTIONS.get(name, {})) for name in baselines}
    methods |= {f"mbb_{m}": _mbb(m, _paper_lengths, 0) for m in BOOTSTRAP_METHODS}
    methods |= {f"mbb_{m}_auto": _mbb(m, auto_block_lengths, 1) for m in BOOTSTRAP_METHODS}
    methods[f"mbb_{PAPER_METHOD}_ideal"] = _mbb_basic_ideal
    for name in (name for name in closed if name not in _BASELINES):
        methods[name] = _closed_form(name, **_CLOSED_FORM_OPTIONS.get(name, {}))
        variants = (v for v in _CLOSED_FORM_OPTIONS if v.startswith(f"{name}_"))
        methods |= {v: _closed_form(name, **_CLOSED_FORM_OPTIONS[v]) for v in variants}
    return methods


METHODS: dict[str, Method] = _methods()
"""Every compared interval by name, in report order."""

RECOMMENDED = "fixed_b_ar1"
"""The method rlci recommends (see the package docstring for the evidence)."""
