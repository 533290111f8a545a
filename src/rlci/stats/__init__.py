"""Confidence intervals for the mean of windows of dependent samples (pure numpy/scipy).

- :func:`bootstrap_interval`: the moving block bootstrap of White & White's Algorithm 1
  (method "basic"), and the percentile and block-studentized percentile-t intervals;
- :func:`normal_interval`: the iid normal baseline;
- :class:`ResamplingPlan` and :func:`draw_plan`: explicit resampling plans;
- block lengths: :func:`paper_block_length`, the paper's round(n^(1/3)) (the default);
  :func:`optimal_block_length`, Politis-White (2004/2009) selection; and
  :func:`auto_block_lengths`, its integer lengths, the ones ``block_length="auto"`` uses;
- the online estimators of section 4: :class:`GlobalWindowEstimator` (4.1) and
  :class:`SparseWeightEstimator` (4.2);
- :func:`level_shift_test` (:class:`LevelShift`): has a window's level changed at its end?
  A one-step AR(1) forecast test with a stated false-alarm rate, for change detection;
- :class:`ValueTrace`: section 4.1's interval on any stream of value estimates (an agent
  rlci did not build pushes its Q_t at K query points);
- aggregate metrics across runs and tasks after Agarwal et al. (2021): :func:`aggregate_mean`,
  :func:`aggregate_median`, :func:`aggregate_iqm`, :func:`aggregate_optimality_gap`,
  :func:`probability_of_improvement` and :func:`performance_profile`, with stratified
  bootstrap intervals, and their dict-of-algorithms forms :func:`aggregate`,
  :func:`pairwise_improvement` and :func:`performance_profiles` (rliable's
  ``get_interval_estimates``; :mod:`rlci.plotting` draws what they return);
- HAC intervals (:func:`hac_interval`, :func:`fixed_b_interval`, :func:`long_run_variance`,
  :func:`fixed_b_critical_value`, from :mod:`rlci.stats._hac` and :mod:`rlci.stats._fixed_b`,
  the coverage study's modules),
  imported on first use because they need scipy.

The modules of :mod:`rlci.stats` import numpy only, scipy on first use of the HAC names
(the package's own ``rlci/__init__`` registers the environments with Gymnasium).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from rlci.stats._aggregate import (
    AggregateInterval,
    aggregate_iqm,
    aggregate_mean,
    aggregate_median,
    aggregate_optimality_gap,
    probability_of_improvement,
)
from rlci.stats._block_length import (
    auto_block_lengths,
    optimal_block_length,
    paper_block_length,
)
from rlci.stats._by_algorithm import (
    AGGREGATE_METRICS,
    aggregate,
    pairwise_improvement,
    performance_profiles,
)
from rlci.stats._change import LevelShift, level_shift_test
from rlci.stats._global_window import GlobalWindowEstimator
from rlci.stats._interval import (
    BOOTSTRAP_METHODS,
    Interval,
    bootstrap_interval,
    normal_interval,
)
from rlci.stats._online import ESTIMATOR_METHODS
from rlci.stats._plan import ResamplingPlan, draw_plan
from rlci.stats._profile import PerformanceProfile, performance_profile
from rlci.stats._quantile import min_resamples
from rlci.stats._sparse_weights import SparseWeightEstimator
from rlci.stats._stratified import AGGREGATE_METHODS, PROFILE_KINDS
from rlci.stats._value_trace import TRACE_METHODS, ValueTrace

if TYPE_CHECKING:
    from rlci.stats._fixed_b import fixed_b_critical_value, fixed_b_interval
    from rlci.stats._hac import hac_interval, long_run_variance

_LAZY = {
    "fixed_b_critical_value": "rlci.stats._fixed_b",
    "fixed_b_interval": "rlci.stats._fixed_b",
    "hac_interval": "rlci.stats._hac",
    "long_run_variance": "rlci.stats._hac",
}
"""Public names imported on first access (their module imports scipy)."""


def __getattr__(name: str) -> Any:
    """The lazily imported HAC names (PEP 562)."""
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'rlci.stats' has no attribute {name!r}")


__all__ = [
    "AGGREGATE_METHODS",
    "AGGREGATE_METRICS",
    "BOOTSTRAP_METHODS",
    "ESTIMATOR_METHODS",
    "PROFILE_KINDS",
    "TRACE_METHODS",
    "AggregateInterval",
    "GlobalWindowEstimator",
    "Interval",
    "LevelShift",
    "PerformanceProfile",
    "ResamplingPlan",
    "SparseWeightEstimator",
    "ValueTrace",
    "aggregate",
    "aggregate_iqm",
    "aggregate_mean",
    "aggregate_median",
    "aggregate_optimality_gap",
    "auto_block_lengths",
    "bootstrap_interval",
    "draw_plan",
    "fixed_b_critical_value",
    "fixed_b_interval",
    "hac_interval",
    "level_shift_test",
    "long_run_variance",
    "min_resamples",
    "normal_interval",
    "optimal_block_length",
    "pairwise_improvement",
    "paper_block_length",
    "performance_profile",
    "performance_profiles",
    "probability_of_improvement",
]
