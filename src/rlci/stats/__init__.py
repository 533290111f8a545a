"""Confidence intervals for the mean of windows of dependent samples (pure numpy/scipy).

- :func:`bootstrap_interval`: the moving block bootstrap of White & White's Algorithm 1
  (method "basic"), and the percentile and block-studentized percentile-t intervals;
- :func:`normal_interval`: the iid normal baseline;
- :class:`ResamplingPlan` and :func:`draw_plan`: explicit resampling plans;
- :func:`optimal_block_length`: Politis-White (2004/2009) block-length selection;
- the online estimators of section 4: :class:`GlobalWindowEstimator` (4.1) and
  :class:`SparseWeightEstimator` (4.2).
"""

from rlci.stats._block_length import optimal_block_length, paper_block_length
from rlci.stats._interval import (
    BOOTSTRAP_METHODS,
    Interval,
    bootstrap_interval,
    normal_interval,
)
from rlci.stats._online import (
    ESTIMATOR_METHODS,
    GlobalWindowEstimator,
    SparseWeightEstimator,
)
from rlci.stats._plan import ResamplingPlan, draw_plan
from rlci.stats._quantile import min_resamples

__all__ = [
    "BOOTSTRAP_METHODS",
    "ESTIMATOR_METHODS",
    "GlobalWindowEstimator",
    "Interval",
    "ResamplingPlan",
    "SparseWeightEstimator",
    "bootstrap_interval",
    "draw_plan",
    "min_resamples",
    "normal_interval",
    "optimal_block_length",
    "paper_block_length",
]
