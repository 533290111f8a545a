"""Aggregate metrics across runs and tasks with stratified bootstrap intervals.

The metrics and their intervals follow Agarwal, Schwarzer, Castro, Courville & Bellemare,
"Deep Reinforcement Learning at the Edge of the Statistical Precipice" (NeurIPS 2021; the
reference implementation is the rliable library), written here in plain numpy:

- scores are a matrix x[n, m], run n of task m (N runs, M tasks), any leading axes a batch
  of independent matrices (checkpoints of a training curve, settings of a sweep);
- the point estimates are the paper's section 4.3 aggregates (mean, median of task means,
  interquartile mean, optimality gap), its probability of improvement and its
  performance profiles (section 4.2; in :mod:`rlci.stats._profile`);
- the intervals are the paper's stratified bootstrap (section 4.1): each resample draws N
  runs with replacement within every task separately, and, with ``task_bootstrap``, also M
  tasks with replacement ("runs and tasks"); rliable's default interval is the percentile one.

Decisions where the paper is silent or rlci has its own convention: the bootstrap quantiles
are the type-8 ("median-unbiased") sample quantiles, the rule the rest of :mod:`rlci.stats`
uses (Algorithm 1 of White & White), so the smallest B allowed is
:func:`rlci.stats.min_resamples`; the default B is 2000 (rliable uses 2000 for profiles and
50,000 for aggregates; at 2000 the Monte Carlo error of a 95% endpoint is already small
beside the interval's width for a few dozen runs). One set of resampled run indices is
shared by every leading (batch) index of a call, as one plan is shared by the windows of
:func:`rlci.stats.bootstrap_interval`: each interval is a valid stratified bootstrap
interval, but intervals of one call are not independent of each other.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, TypeAlias

import numpy as np
import numpy.typing as npt

from rlci._typing import FloatArray, RNGLike
from rlci._validation import check_real
from rlci.stats._core import power_of_two_scale, times_scale
from rlci.stats._stratified import (
    BootstrapSettings,
    Statistic,
    bootstrap_settings_iv,
    interquartile_mean,
    mean_of_task_means,
    median_of_task_means,
    one_sample_interval,
    optimality_gap_statistic,
    scores_iv,
    two_sample_interval,
)

AggregateMethod: TypeAlias = Literal["percentile", "basic"]


@dataclass(frozen=True, eq=False)
class AggregateInterval:
    """A point estimate of an aggregate metric with its stratified bootstrap interval.

    Attributes
    ----------
    metric : str
        "mean", "median", "iqm", "optimality_gap" or "probability_of_improvement".
    estimate : ndarray of float64, shape scores.shape[:-2]
        The metric of the scores given (0-d for one score matrix, so ``float()`` works).
    low, high : ndarray of float64, same shape
        The 1 - alpha interval's endpoints.
    alpha : float
        1 - confidence level.
    method : str
        "percentile" or "basic".

    Notes
    -----
    ``==`` is identity (``eq=False``): compare the arrays themselves.
    """

    metric: str
    estimate: FloatArray
    low: FloatArray
    high: FloatArray
    alpha: float
    method: str

    @property
    def width(self) -> FloatArray:
        """high - low."""
        return self.high - self.low


# --------------------------------------------------------------------------- public


def aggregate_mean(
    scores: npt.ArrayLike,
    *,
    alpha: float = 0.05,
    n_resamples: int = 2000,
    method: AggregateMethod = "percentile",
    task_bootstrap: bool = False,
    rng: RNGLike = None,
) -> AggregateInterval:
    """Mean of the per-task mean scores with a stratified bootstrap interval.

    mean = M^-1 sum_m N^-1 sum_n x[n, m] (Agarwal et al. 2021, section 4.3).

    Parameters
    ----------
    scores : array_like, shape (n_runs,) or (..., n_runs, n_tasks)
        Final (or any) scores, run on axis -2 and task on the last axis, as in rliable; a
        1-D array is one task. Leading axes are a batch of independent score matrices (one
        interval each). Finite, at least 2 runs.
    alpha : float
        1 - confidence level, in (0, 1).
    n_resamples : int
        B, the number of bootstrap resamples; at least :func:`rlci.stats.min_resamples`.
    method : {"percentile", "basic"}
        The bootstrap interval: percentile (rliable's default), or basic (reflected).
    task_bootstrap : bool
        False: resample runs within each task (uncertainty from the runs, tasks fixed).
        True: also resample tasks (the sensitivity to which tasks were chosen).
    rng : None, int, SeedSequence or numpy.random.Generator
        Source of the resamples; the same seed gives the same interval.

    Returns
    -------
    AggregateInterval
        metric "mean"; arrays of shape scores.shape[:-2].
    """
    settings = bootstrap_settings_iv(alpha, n_resamples, method, task_bootstrap, rng)
    return _aggregate("mean", scores, lambda _: mean_of_task_means, settings)


def aggregate_median(
    scores: npt.ArrayLike,
    *,
    alpha: float = 0.05,
    n_resamples: int = 2000,
    method: AggregateMethod = "percentile",
    task_bootstrap: bool = False,
    rng: RNGLike = None,
) -> AggregateInterval:
    """Median over tasks of the per-task mean scores, with a stratified bootstrap interval.

    median = median_m(N^-1 sum_n x[n, m]) (Agarwal et al. 2021, section 4.3); for one task
    it is that task's mean.

    Parameters
    ----------
    scores, alpha, n_resamples, method, task_bootstrap, rng
        As for :func:`aggregate_mean`.

    Returns
    -------
    AggregateInterval
        metric "median"; arrays of shape scores.shape[:-2].
    """
    settings = bootstrap_settings_iv(alpha, n_resamples, method, task_bootstrap, rng)
    return _aggregate("median", scores, lambda _: median_of_task_means, settings)


def aggregate_iqm(
    scores: npt.ArrayLike,
    *,
    alpha: float = 0.05,
    n_resamples: int = 2000,
    method: AggregateMethod = "percentile",
    task_bootstrap: bool = False,
    rng: RNGLike = None,
) -> AggregateInterval:
    """Interquartile mean of all runs of all tasks, with a stratified bootstrap interval.

    IQM = the mean of the N M scores pooled over runs and tasks after discarding the
    floor(N M / 4) lowest and highest (Agarwal et al. 2021, section 4.3: the mean of the middle
    half of the runs pooled across tasks); it equals
    ``scipy.stats.trim_mean(scores, 0.25, axis=None)``, rliable's definition, and is robust
    to outlier runs while using more of the data than the median.

    Parameters
    ----------
    scores, alpha, n_resamples, method, task_bootstrap, rng
        As for :func:`aggregate_mean`.

    Returns
    -------
    AggregateInterval
        metric "iqm"; arrays of shape scores.shape[:-2].

    Examples
    --------
    >>> import numpy as np
    >>> from rlci.stats import aggregate_iqm
    >>> scores = np.random.default_rng(0).normal(1.0, 0.5, (10, 3))  # 10 runs of 3 tasks
    >>> ci = aggregate_iqm(scores, rng=1)
    >>> bool(ci.low < ci.estimate < ci.high)
    True
    """
    settings = bootstrap_settings_iv(alpha, n_resamples, method, task_bootstrap, rng)
    return _aggregate("iqm", scores, lambda _: interquartile_mean, settings)


def aggregate_optimality_gap(
    scores: npt.ArrayLike,
    *,
    threshold: float = 1.0,
    alpha: float = 0.05,
    n_resamples: int = 2000,
    method: AggregateMethod = "percentile",
    task_bootstrap: bool = False,
    rng: RNGLike = None,
) -> AggregateInterval:
    """Optimality gap: how far the scores fall short of ``threshold``, on average.

    gap = gamma - (N M)^-1 sum_{n,m} min(x[n, m], gamma) (Agarwal et al. 2021, section 4.3):
    scores above gamma count as gamma, so a run cannot make up for another's shortfall by
    exceeding the target. Lower is better.

    Parameters
    ----------
    scores : array_like, shape (n_runs,) or (..., n_runs, n_tasks)
        As for :func:`aggregate_mean`.
    threshold : float
        gamma, the target score (finite). The default 1 is the paper's, for scores
        normalised so that 1 is the target (human-normalised Atari scores); for raw
        returns pass the return you consider solved.
    alpha, n_resamples, method, task_bootstrap, rng
        As for :func:`aggregate_mean`.

    Returns
    -------
    AggregateInterval
        metric "optimality_gap"; arrays of shape scores.shape[:-2].
    """
    gamma = check_real(threshold, "threshold")
    settings = bootstrap_settings_iv(alpha, n_resamples, method, task_bootstrap, rng)
    return _aggregate(
        "optimality_gap", scores, lambda scale: optimality_gap_statistic(gamma / scale), settings
    )


def probability_of_improvement(
    scores_x: npt.ArrayLike,
    scores_y: npt.ArrayLike,
    *,
    alpha: float = 0.05,
    n_resamples: int = 2000,
    method: AggregateMethod = "percentile",
    task_bootstrap: bool = False,
    rng: RNGLike = None,
) -> AggregateInterval:
    """P(X > Y): the probability that a run of X beats a run of Y on a random task.

    P(X > Y) = M^-1 sum_m P(X_m > Y_m), with P(X_m > Y_m) = (N_x N_y)^-1 sum_{i,j}
    S(x[i, m], y[j, m]), S(a, b) = 1 if a > b, 1/2 if a = b, 0 otherwise: the Mann-Whitney
    U statistic per task (Agarwal et al. 2021, section 4.3). 0.5 means
    neither is better; it says how likely an improvement is, not how large it is.

    Parameters
    ----------
    scores_x, scores_y : array_like, shape (n_runs,) or (..., n_runs, n_tasks)
        The two algorithms' scores: the same tasks (and batch axes) in the same order; the
        numbers of runs may differ.
    alpha, n_resamples, method, rng
        As for :func:`aggregate_mean`.
    task_bootstrap : bool
        False: runs of X and of Y are resampled independently within each task (rliable's
        independent stratified bootstrap). True: the tasks are also resampled, the same
        tasks for X and Y, since each task's comparison is a pair.

    Returns
    -------
    AggregateInterval
        metric "probability_of_improvement"; arrays of shape scores_x.shape[:-2].

    Examples
    --------
    >>> from rlci.stats import probability_of_improvement
    >>> x, y = [3.0, 5.0, 4.0, 6.0], [1.0, 4.0, 2.0]  # final returns of two algorithms' runs
    >>> float(probability_of_improvement(x, y, rng=0).estimate)  # 10.5 of the 12 pairs
    0.875
    """
    x = scores_iv(scores_x, "scores_x")
    y = scores_iv(scores_y, "scores_y")
    if x.shape[:-2] != y.shape[:-2] or x.shape[-1] != y.shape[-1]:
        raise ValueError(
            "scores_x and scores_y must have the same tasks and leading axes (only the "
            f"number of runs, axis -2, may differ); got shapes {x.shape} and {y.shape}"
        )
    settings = bootstrap_settings_iv(alpha, n_resamples, method, task_bootstrap, rng)
    estimate, low, high = two_sample_interval(x, y, settings)
    return AggregateInterval(
        "probability_of_improvement", estimate, low, high, settings.alpha, settings.method
    )


_SAFE_MAGNITUDE = 2.0**100
"""Scores up to this magnitude are aggregated unscaled (sums of them cannot overflow)."""


def _aggregate(
    metric: str,
    scores: npt.ArrayLike,
    statistic_for: Callable[[float], Statistic],
    settings: BootstrapSettings,
) -> AggregateInterval:
    """The AggregateInterval of a location metric; ``statistic_for(scale)`` acts on x / scale.

    Mean, median, IQM and optimality gap are scale-equivariant, so huge scores are divided
    by an exact power of two first: sums of them then stay finite (no overflow to inf).
    """
    array = scores_iv(scores, "scores")
    peak = float(np.abs(array).max())
    # The one magnitude helper of rlci.stats: 2^e with e <= 1023, so the scale is finite
    # even for finfo.max, and products back are clamped to the float range.
    scale = float(power_of_two_scale(np.asarray(peak))) if peak > _SAFE_MAGNITUDE else 1.0
    scaled = array / scale if scale != 1.0 else array
    estimate, low, high = one_sample_interval(scaled, statistic_for(scale), settings)
    if scale == 1.0:
        return AggregateInterval(metric, estimate, low, high, settings.alpha, settings.method)
    return AggregateInterval(
        metric,
        times_scale(np.asarray(estimate), np.asarray(scale)),
        times_scale(np.asarray(low), np.asarray(scale)),
        times_scale(np.asarray(high), np.asarray(scale)),
        settings.alpha,
        settings.method,
    )
