"""The stratified bootstrap behind :mod:`rlci.stats._aggregate`: statistics and resampling.

Scores are (..., N, M): N runs of M tasks, leading axes a batch. A resample draws, for every
task separately, N run indices with replacement (Agarwal et al. 2021, section 4.1, the
"stratified bootstrap"); with the task bootstrap it also draws which task fills each of the
M columns. Every statistic maps (..., N, M) to (...) (or (..., k) for a profile), so the B
resamples are evaluated together as an extra axis, a chunk at a time.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from rlci._rng import as_generator
from rlci._typing import FloatArray, IntArray, RNGLike
from rlci._validation import (
    check_bool,
    check_choice,
    check_int,
    check_probability,
    check_samples,
    show,
)
from rlci.stats._args import resampling_alpha_iv
from rlci.stats._quantile import min_resamples

AGGREGATE_METHODS: tuple[str, ...] = ("percentile", "basic")
"""Bootstrap intervals of the aggregate metrics (percentile is rliable's default)."""

PROFILE_KINDS: tuple[str, ...] = ("score", "average_score")
"""Performance profiles: the run-score distribution and the average-score distribution."""

_CHUNK_ELEMENTS = 2**22
"""Resampled values held at once (32 MB of float64): resamples are evaluated in chunks."""

Statistic: TypeAlias = Callable[[FloatArray], FloatArray]
"""Maps scores (..., N, M) to one value per leading index (...), or a profile (..., k)."""


# --------------------------------------------------------------------------- statistics


def mean_of_task_means(x: FloatArray) -> FloatArray:
    """Mean over tasks of the mean over runs (every task has N runs: the mean of all)."""
    means: FloatArray = x.mean(axis=-2).mean(axis=-1)
    return means


def median_of_task_means(x: FloatArray) -> FloatArray:
    """Median over tasks of the per-task mean over runs (the paper's section 4.3)."""
    medians: FloatArray = np.median(x.mean(axis=-2), axis=-1)
    return medians


def interquartile_mean(x: FloatArray) -> FloatArray:
    """Mean of all N M scores after cutting floor(N M / 4) from each end.

    The 25% trimmed mean as ``scipy.stats.trim_mean(x, 0.25, axis=None)`` computes it, the
    definition rliable uses; it keeps exactly the middle half when N M is a multiple of 4.
    """
    flat = x.reshape(*x.shape[:-2], -1)
    n = flat.shape[-1]
    cut = n // 4
    middle = np.sort(flat, axis=-1)[..., cut : n - cut]
    iqm: FloatArray = middle.mean(axis=-1)
    return iqm


def optimality_gap_statistic(threshold: float) -> Statistic:
    """x -> gamma - mean(min(x, gamma)) over all runs and tasks (section 4.3)."""

    def gap(x: FloatArray) -> FloatArray:
        values: FloatArray = threshold - np.minimum(x, threshold).mean(axis=(-2, -1))
        return values

    return gap


def improvement_probability(x: FloatArray, y: FloatArray) -> FloatArray:
    """Mean over tasks of P(X_m > Y_m) + P(X_m = Y_m)/2 over all pairs of runs.

    Per task this is the Mann-Whitney U statistic of X over Y divided by N_x N_y.
    """
    pairs_x = x[..., :, None, :]
    pairs_y = y[..., None, :, :]
    wins = (pairs_x > pairs_y).mean(axis=(-3, -2))
    ties = (pairs_x == pairs_y).mean(axis=(-3, -2))
    probability: FloatArray = (wins + 0.5 * ties).mean(axis=-1)
    return probability


def score_profile(thresholds: FloatArray) -> Statistic:
    """x -> the fraction of all runs of all tasks scoring above each tau, (..., k)."""

    def profile(x: FloatArray) -> FloatArray:
        flat = x.reshape(*x.shape[:-2], -1)
        fraction: FloatArray = (flat[..., None] > thresholds).mean(axis=-2)
        return fraction

    return profile


def average_score_profile(thresholds: FloatArray) -> Statistic:
    """x -> the fraction of tasks whose mean score over runs is above each tau, (..., k)."""

    def profile(x: FloatArray) -> FloatArray:
        task_means = x.mean(axis=-2)
        fraction: FloatArray = (task_means[..., None] > thresholds).mean(axis=-2)
        return fraction

    return profile


PROFILES: dict[str, Callable[[FloatArray], Statistic]] = {
    "score": score_profile,
    "average_score": average_score_profile,
}
"""The statistic of each profile kind, given the taus."""


# --------------------------------------------------------------------------- validation


@dataclass(frozen=True)
class BootstrapSettings:
    """The validated bootstrap settings every aggregate function shares."""

    alpha: float
    n_resamples: int
    method: str
    task_bootstrap: bool
    rng: np.random.Generator


def scores_iv(scores: npt.ArrayLike, name: str) -> FloatArray:
    """scores as a finite float64 array (..., N, M) with N >= 2 runs and M >= 1 tasks.

    A 1-D array is N runs of one task. Two or more axes are (..., runs, tasks), rliable's
    layout, with any leading axes a batch.
    """
    try:
        ndim = len(np.shape(scores))
    except (TypeError, ValueError):
        ndim = -1  # ragged: check_samples says why
    if ndim == 0:
        raise ValueError(
            f"{name} must be an array of shape (n_runs,) or (..., n_runs, n_tasks); "
            f"got the scalar {show(scores)}"
        )
    array = check_samples(scores, name, min_length=0)
    if array.ndim == 1:
        array = array[:, None]
    if array.shape[-1] < 1:
        raise ValueError(f"{name} needs at least 1 task (last axis); got shape {array.shape}")
    if array.shape[-2] < 2:
        raise ValueError(
            f"{name} needs at least 2 runs (axis -2, or the only axis) for a bootstrap "
            f"interval; got shape {array.shape}"
        )
    if array.size == 0:  # an empty batch axis
        raise ValueError(f"{name} is empty (no batch to aggregate); got shape {array.shape}")
    return array


def bootstrap_settings_iv(
    alpha: object, n_resamples: object, method: object, task_bootstrap: object, rng: RNGLike
) -> BootstrapSettings:
    """Validate the bootstrap settings (see the Parameters of ``aggregate_mean``)."""
    alpha_ = check_probability(alpha, "alpha", open_ends=True)
    return BootstrapSettings(
        alpha_,
        check_int(n_resamples, "n_resamples", minimum=min_resamples(resampling_alpha_iv(alpha_))),
        check_choice(method, "method", AGGREGATE_METHODS),
        check_bool(task_bootstrap, "task_bootstrap"),
        as_generator(rng),
    )


def thresholds_iv(thresholds: npt.ArrayLike) -> FloatArray:
    """thresholds as a finite 1-D float64 array of at least one tau."""
    try:
        shape = np.shape(thresholds)
    except (TypeError, ValueError):
        shape = (-1,)  # ragged: check_samples says why
    array = check_samples(thresholds, "thresholds", min_length=0) if shape else None
    if array is None or array.ndim != 1 or array.size == 0:
        raise ValueError(
            f"thresholds must be a 1-D array of at least one tau; got {show(thresholds)}"
        )
    return array


# --------------------------------------------------------------------------- bootstrap


def _task_indices(settings: BootstrapSettings, n_tasks: int) -> IntArray:
    """Task index of each column of each resample, (B, 1, M): drawn, or the identity."""
    if settings.task_bootstrap:
        return settings.rng.integers(0, n_tasks, size=(settings.n_resamples, 1, n_tasks))
    return np.broadcast_to(np.arange(n_tasks), (settings.n_resamples, 1, n_tasks))


def _run_indices(settings: BootstrapSettings, shape: tuple[int, ...]) -> IntArray:
    """Run index of each cell of each resample, (B, N, M): N draws within every task."""
    n_runs, n_tasks = shape[-2:]
    return settings.rng.integers(0, n_runs, size=(settings.n_resamples, n_runs, n_tasks))


def _replicates(
    statistic: Callable[[slice], FloatArray], batch: tuple[int, ...], cells: int, n: int
) -> FloatArray:
    """The B bootstrap replicates, resample axis right after the batch axes.

    ``cells`` values per resample and batch index are held at once, so that a chunk of
    resamples holds about _CHUNK_ELEMENTS values.
    """
    per_resample = max(1, int(np.prod(batch, dtype=np.int64)) * cells)
    chunk = max(1, min(n, _CHUNK_ELEMENTS // per_resample))
    parts = [statistic(slice(start, start + chunk)) for start in range(0, n, chunk)]
    return np.concatenate(parts, axis=len(batch))


def _endpoints(
    estimate: FloatArray, replicates: FloatArray, axis: int, settings: BootstrapSettings
) -> tuple[FloatArray, FloatArray]:
    """Percentile (q_{a/2}, q_{1-a/2}) or basic (2 est - q_{1-a/2}, 2 est - q_{a/2})."""
    levels = (settings.alpha / 2.0, 1.0 - settings.alpha / 2.0)
    q_low, q_high = np.quantile(replicates, levels, axis=axis, method="median_unbiased")
    if settings.method == "basic":
        return 2.0 * estimate - q_high, 2.0 * estimate - q_low
    return q_low, q_high


def one_sample_interval(
    scores: FloatArray, statistic: Statistic, settings: BootstrapSettings, width: int = 1
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """estimate, low, high of ``statistic`` under the stratified bootstrap of ``scores``.

    ``width`` is the statistic's working values per score (k for a profile of k taus).
    """
    batch = scores.shape[:-2]
    runs = _run_indices(settings, scores.shape)
    tasks = _task_indices(settings, scores.shape[-1])

    def replicate(part: slice) -> FloatArray:
        return statistic(scores[..., runs[part], tasks[part]])

    cells = scores.shape[-2] * scores.shape[-1] * width
    replicates = _replicates(replicate, batch, cells, settings.n_resamples)
    estimate = np.asarray(statistic(scores))
    low, high = _endpoints(estimate, replicates, len(batch), settings)
    return estimate, np.asarray(low), np.asarray(high)


def two_sample_interval(
    x: FloatArray, y: FloatArray, settings: BootstrapSettings
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """estimate, low, high of P(X > Y), X and Y resampled independently within each task.

    With the task bootstrap, X and Y get the same resampled tasks: a task's comparison is a
    pair, and the question is which tasks, not which task for which algorithm.
    """
    batch = x.shape[:-2]
    runs_x = _run_indices(settings, x.shape)
    runs_y = _run_indices(settings, y.shape)
    tasks = _task_indices(settings, x.shape[-1])

    def replicate(part: slice) -> FloatArray:
        resampled_x = x[..., runs_x[part], tasks[part]]
        resampled_y = y[..., runs_y[part], tasks[part]]
        return improvement_probability(resampled_x, resampled_y)

    cells = x.shape[-2] * y.shape[-2] * x.shape[-1]
    replicates = _replicates(replicate, batch, cells, settings.n_resamples)
    estimate = np.asarray(improvement_probability(x, y))
    low, high = _endpoints(estimate, replicates, len(batch), settings)
    return estimate, np.asarray(low), np.asarray(high)
