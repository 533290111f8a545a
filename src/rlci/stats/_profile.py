"""Performance profiles (tau-curves) with pointwise stratified bootstrap intervals.

The score distribution and the average-score distribution of Agarwal et al. (2021,
section 4.2), on the stratified bootstrap of :mod:`rlci.stats._stratified`; the settings
and conventions are those of :mod:`rlci.stats._aggregate`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, TypeAlias

import numpy.typing as npt

from rlci._typing import FloatArray, RNGLike
from rlci._validation import check_choice
from rlci.stats._aggregate import AggregateMethod
from rlci.stats._stratified import (
    PROFILE_KINDS,
    PROFILES,
    bootstrap_settings_iv,
    one_sample_interval,
    scores_iv,
    thresholds_iv,
)

ProfileKind: TypeAlias = Literal["score", "average_score"]


@dataclass(frozen=True, eq=False)
class PerformanceProfile:
    """A performance profile (a tau-curve) with pointwise stratified bootstrap intervals.

    Attributes
    ----------
    kind : str
        "score": the fraction of all runs (of all tasks) scoring above tau, the paper's
        score distribution; "average_score": the fraction of tasks whose mean score over
        runs is above tau.
    thresholds : ndarray of float64, shape (k,)
        The taus the profile is evaluated at.
    fraction : ndarray of float64, shape scores.shape[:-2] + (k,)
        The profile at each tau.
    low, high : ndarray of float64, same shape
        Pointwise 1 - alpha intervals (one interval per tau, not a simultaneous band).
    alpha : float
        1 - confidence level.
    method : str
        "percentile" or "basic".
    """

    kind: str
    thresholds: FloatArray
    fraction: FloatArray
    low: FloatArray
    high: FloatArray
    alpha: float
    method: str


def performance_profile(
    scores: npt.ArrayLike,
    thresholds: npt.ArrayLike,
    *,
    kind: ProfileKind = "score",
    alpha: float = 0.05,
    n_resamples: int = 2000,
    method: AggregateMethod = "percentile",
    task_bootstrap: bool = False,
    rng: RNGLike = None,
) -> PerformanceProfile:
    """A performance profile: the fraction of scores above each tau, with intervals.

    The score distribution F(tau) = (N M)^-1 sum_{n,m} 1[x[n, m] > tau] pools the runs of
    all tasks; the average-score distribution M^-1 sum_m 1[mean_n x[n, m] > tau] counts
    tasks by their mean (Agarwal et al. 2021, section 4.2; the paper recommends the score
    distribution, whose variance is smaller). The intervals are pointwise, one per tau.

    Parameters
    ----------
    scores : array_like, shape (n_runs,) or (..., n_runs, n_tasks)
        As for :func:`aggregate_mean`.
    thresholds : array_like, shape (k,)
        The taus (finite).
    kind : {"score", "average_score"}
        Which distribution.
    alpha, n_resamples, method, task_bootstrap, rng
        As for :func:`aggregate_mean`.

    Returns
    -------
    PerformanceProfile
        ``fraction``, ``low`` and ``high`` of shape scores.shape[:-2] + (k,).
    """
    taus = thresholds_iv(thresholds)
    kind_ = check_choice(kind, "kind", PROFILE_KINDS)
    settings = bootstrap_settings_iv(alpha, n_resamples, method, task_bootstrap, rng)
    array = scores_iv(scores, "scores")
    statistic = PROFILES[kind_](taus)
    fraction, low, high = one_sample_interval(array, statistic, settings, width=taus.size)
    return PerformanceProfile(kind_, taus, fraction, low, high, settings.alpha, settings.method)
