"""Confidence intervals for the mean of windows of dependent samples (pure numpy/scipy).

- :func:`bootstrap_interval`: the moving block bootstrap of White & White's Algorithm 1
  (method "basic"), and the percentile and block-studentized percentile-t intervals;
- :func:`normal_interval`: the iid normal baseline;
- :class:`ResamplingPlan` and :func:`draw_plan`: explicit resampling plans;
- block lengths: :func:`paper_block_length`, the paper's round(n^(1/3)) (the default);
  :func:`optimal_block_length`, Politis-White (2004/2009) selection for the circular
  (and moving) block bootstrap or the stationary one (:data:`BLOCK_LENGTH_BOOTSTRAPS`); and
  :func:`auto_block_lengths`, its integer lengths, the ones ``block_length="auto"`` uses;
- the online estimators of section 4: :class:`GlobalWindowEstimator` (4.1) and
  :class:`SparseWeightEstimator` (4.2);
- :func:`level_shift_test` (:class:`LevelShift`): has a window's level changed at its end?
  A one-step AR(1) forecast test with a stated false-alarm rate, for change detection;
- :class:`ValueTrace`: section 4.1's interval on any stream of value estimates (an agent
  rlci did not build pushes its Q_t at K query points);
- :class:`IntervalSettings`: the validated settings of an online interval (method, window,
  resamples, block length, short-history rule, level as ``alpha`` or
  ``confidence_level``), taken by the estimators and carried by the UCB policies;
- :data:`INTERVAL_METHODS`: every interval method by name (:class:`IntervalMethod`: its
  function and what it supports), the one table the CLI, the coverage study and the
  policies read; :data:`BOOTSTRAP_METHODS` and :data:`ONLINE_METHODS` are views of it
  (:data:`BootstrapMethod` and :data:`OnlineMethod` their names for type checkers), and
  :data:`PAPER_METHOD` is the paper's method, "basic";
- aggregate metrics across runs and tasks after Agarwal et al. (2021): :func:`aggregate_mean`,
  :func:`aggregate_median`, :func:`aggregate_iqm`, :func:`aggregate_optimality_gap`,
  :func:`probability_of_improvement` and :func:`performance_profile`, with stratified
  bootstrap intervals, and their dict-of-algorithms forms :func:`aggregate`,
  :func:`pairwise_improvement` and :func:`performance_profiles` (rliable's
  ``get_interval_estimates``; :mod:`rlci.plotting` draws what they return);
- HAC intervals (:func:`hac_interval`, :func:`fixed_b_interval`, :func:`long_run_variance`,
  :func:`fixed_b_critical_value`, from :mod:`rlci.stats._hac` and :mod:`rlci.stats._fixed_b`,
  the coverage study's modules), which need scipy.

The interval functions follow scipy's conventions: ``confidence_level=0.95`` or
``alpha=0.05`` (two-sided, at most 0.5), and ``axis=`` for the time axis (the last by
default; the other axes are the batch). A constant window gets a zero-width interval and
a RuntimeWarning.

Every public name is imported from its module on first use, so ``import rlci.stats``
imports neither numba (the kernels' compiler) nor scipy; the modules of
:mod:`rlci.stats` import numpy and numba, scipy's functions where a critical value needs
them (the HAC names, the level-shift test, extreme levels), and never Gymnasium or the
other layers of rlci.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from rlci.stats._aggregate import (
        AggregateInterval,
        aggregate_iqm,
        aggregate_mean,
        aggregate_median,
        aggregate_optimality_gap,
        probability_of_improvement,
    )
    from rlci.stats._block_length import (
        BLOCK_LENGTH_BOOTSTRAPS,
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
    from rlci.stats._fixed_b import fixed_b_critical_value, fixed_b_interval
    from rlci.stats._global_window import GlobalWindowEstimator
    from rlci.stats._hac import hac_interval, long_run_variance
    from rlci.stats._interval import Interval, bootstrap_interval, normal_interval
    from rlci.stats._methods import (
        BOOTSTRAP_METHODS,
        INTERVAL_METHODS,
        ONLINE_METHODS,
        PAPER_METHOD,
        BootstrapMethod,
        IntervalMethod,
        OnlineMethod,
    )
    from rlci.stats._online import ESTIMATOR_METHODS
    from rlci.stats._plan import ResamplingPlan, draw_plan
    from rlci.stats._profile import PerformanceProfile, performance_profile
    from rlci.stats._quantile import min_resamples
    from rlci.stats._settings import IntervalSettings
    from rlci.stats._sparse_weights import SparseWeightEstimator
    from rlci.stats._stratified import AGGREGATE_METHODS, PROFILE_KINDS
    from rlci.stats._value_trace import TRACE_METHODS, ValueTrace

_MODULES: dict[str, tuple[str, ...]] = {
    "rlci.stats._aggregate": (
        "AggregateInterval",
        "aggregate_iqm",
        "aggregate_mean",
        "aggregate_median",
        "aggregate_optimality_gap",
        "probability_of_improvement",
    ),
    "rlci.stats._by_algorithm": (
        "AGGREGATE_METRICS",
        "aggregate",
        "pairwise_improvement",
        "performance_profiles",
    ),
    "rlci.stats._profile": ("PerformanceProfile", "performance_profile"),
    "rlci.stats._block_length": (
        "BLOCK_LENGTH_BOOTSTRAPS",
        "auto_block_lengths",
        "optimal_block_length",
        "paper_block_length",
    ),
    "rlci.stats._change": ("LevelShift", "level_shift_test"),
    "rlci.stats._global_window": ("GlobalWindowEstimator",),
    "rlci.stats._interval": ("Interval", "bootstrap_interval", "normal_interval"),
    "rlci.stats._methods": (
        "BOOTSTRAP_METHODS",
        "INTERVAL_METHODS",
        "ONLINE_METHODS",
        "PAPER_METHOD",
        "BootstrapMethod",
        "IntervalMethod",
        "OnlineMethod",
    ),
    "rlci.stats._settings": ("IntervalSettings",),
    "rlci.stats._online": ("ESTIMATOR_METHODS",),
    "rlci.stats._plan": ("ResamplingPlan", "draw_plan"),
    "rlci.stats._quantile": ("min_resamples",),
    "rlci.stats._sparse_weights": ("SparseWeightEstimator",),
    "rlci.stats._stratified": ("AGGREGATE_METHODS", "PROFILE_KINDS"),
    "rlci.stats._value_trace": ("TRACE_METHODS", "ValueTrace"),
    "rlci.stats._fixed_b": ("fixed_b_critical_value", "fixed_b_interval"),
    "rlci.stats._hac": ("hac_interval", "long_run_variance"),
}
"""Each public name's module, imported on the first access to one of its names (PEP 562):
``import rlci.stats`` itself imports neither numba nor scipy."""

_LAZY = {name: module for module, names in _MODULES.items() for name in names}


def __getattr__(name: str) -> Any:
    """A public name, imported from its module on first access (PEP 562)."""
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'rlci.stats' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


__all__ = [
    "AGGREGATE_METHODS",
    "AGGREGATE_METRICS",
    "BLOCK_LENGTH_BOOTSTRAPS",
    "BOOTSTRAP_METHODS",
    "ESTIMATOR_METHODS",
    "INTERVAL_METHODS",
    "ONLINE_METHODS",
    "PAPER_METHOD",
    "PROFILE_KINDS",
    "TRACE_METHODS",
    "AggregateInterval",
    "BootstrapMethod",
    "GlobalWindowEstimator",
    "Interval",
    "IntervalMethod",
    "IntervalSettings",
    "LevelShift",
    "OnlineMethod",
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
