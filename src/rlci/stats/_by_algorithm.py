"""The aggregate metrics of many algorithms at once: a dict of score arrays in, a dict out.

rliable's entry point is ``get_interval_estimates(score_dict, func)``: a mapping from each
algorithm's name to its scores (runs x tasks), and the metrics of every algorithm with
their stratified bootstrap intervals. :func:`aggregate`, :func:`pairwise_improvement` and
:func:`performance_profiles` are that call over the array functions of
:mod:`rlci.stats._aggregate` and :mod:`rlci.stats._profile`, and what
:mod:`rlci.plotting` draws.

Random streams: ``rng`` is spawned into one child stream per algorithm (per pair for
:func:`pairwise_improvement`), in the mapping's order, so the algorithms' intervals are
independent of each other. Every metric of one algorithm is computed from a fresh
Generator on that algorithm's child, so the metrics share their resampled runs, as
rliable's metrics of one ``func`` do, and each interval is exactly the array function's:
``aggregate(d, rng=7)[name][metric]`` is ``aggregate_<metric>(d[name],
rng=np.random.SeedSequence(7).spawn(len(d))[i])`` for the i-th name.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any, TypeAlias, cast

import numpy as np
import numpy.typing as npt

from rlci._typing import FloatArray, RNGLike
from rlci._validation import check_real, show
from rlci.stats._aggregate import (
    AggregateInterval,
    AggregateMethod,
    aggregate_iqm,
    aggregate_mean,
    aggregate_median,
    aggregate_optimality_gap,
    probability_of_improvement,
)
from rlci.stats._profile import PerformanceProfile, ProfileKind, performance_profile
from rlci.stats._stratified import BootstrapSettings, bootstrap_settings_iv, scores_iv

AGGREGATE_METRICS: tuple[str, ...] = ("median", "iqm", "mean", "optimality_gap")
"""The metrics :func:`aggregate` computes, in the order of rliable's figures."""

Estimates: TypeAlias = dict[str, dict[str, AggregateInterval]]
"""What :func:`aggregate` returns: ``estimates[algorithm][metric]``."""

_MetricFunction: TypeAlias = Callable[[FloatArray, float, dict[str, Any]], AggregateInterval]

_METRICS: dict[str, _MetricFunction] = {
    "median": lambda scores, _, settings: aggregate_median(scores, **settings),
    "iqm": lambda scores, _, settings: aggregate_iqm(scores, **settings),
    "mean": lambda scores, _, settings: aggregate_mean(scores, **settings),
    "optimality_gap": lambda scores, threshold, settings: aggregate_optimality_gap(
        scores, threshold=threshold, **settings
    ),
}
"""Each metric's array function, given the scores, the gap's threshold and the settings."""


# --------------------------------------------------------------------------- validation


def scores_by_algorithm_iv(scores_by_algorithm: object) -> dict[str, FloatArray]:
    """Each algorithm's scores as (..., N, M); every algorithm has the same M tasks."""
    if not isinstance(scores_by_algorithm, Mapping):
        raise TypeError(
            "scores_by_algorithm must be a mapping from algorithm names to score arrays; "
            f"got {type(scores_by_algorithm).__name__} {show(scores_by_algorithm)}"
        )
    if not scores_by_algorithm:
        raise ValueError("scores_by_algorithm is empty; give at least one algorithm's scores")
    arrays: dict[str, FloatArray] = {}
    for name, scores in scores_by_algorithm.items():
        if not isinstance(name, str):
            raise TypeError(
                f"scores_by_algorithm's keys must be algorithm names (str); got "
                f"{type(name).__name__} {show(name)}"
            )
        arrays[name] = scores_iv(_not_ragged(scores, name), f"scores_by_algorithm[{name!r}]")
    tasks = {name: array.shape[-1] for name, array in arrays.items()}
    if len(set(tasks.values())) > 1:
        raise ValueError(
            "every algorithm in scores_by_algorithm must have the same tasks (last axis; "
            f"the numbers of runs may differ); got tasks {tasks}"
        )
    return arrays


def _not_ragged(scores: npt.ArrayLike, name: str) -> npt.ArrayLike:
    """``scores``, or ValueError if its rows have different lengths (no array shape)."""
    try:
        np.shape(scores)
    except ValueError:
        raise ValueError(
            f"scores_by_algorithm[{name!r}] is ragged (rows of different lengths): every run "
            f"needs one score per task; got {show(scores)}"
        ) from None
    return scores


def metrics_iv(metrics: object) -> tuple[str, ...]:
    """``metrics`` as a tuple of distinct known metric names (one name alone is one)."""
    names = (metrics,) if isinstance(metrics, str) else metrics
    if not isinstance(names, Sequence) or not all(isinstance(m, str) for m in names):
        raise TypeError(f"metrics must be a metric name or a sequence of them; got {show(metrics)}")
    if not names:
        raise ValueError(f"metrics must name at least one of {list(AGGREGATE_METRICS)}")
    unknown = [m for m in names if m not in _METRICS]
    if unknown:
        raise ValueError(
            f"metrics must be among {list(AGGREGATE_METRICS)}; got unknown {unknown!r}"
        )
    if len(set(names)) < len(names):
        raise ValueError(f"metrics must not repeat a metric; got {list(names)!r}")
    return tuple(names)


def pairs_iv(pairs: object, names: Sequence[str]) -> tuple[tuple[str, str], ...]:
    """``pairs`` as (X, Y) tuples of two different algorithms; None is every X before Y."""
    if pairs is None:
        return tuple((x, y) for i, x in enumerate(names) for y in names[i + 1 :])
    if not isinstance(pairs, Sequence) or isinstance(pairs, str):
        raise TypeError(f"pairs must be a sequence of (X, Y) name pairs; got {show(pairs)}")
    checked = []
    for pair in pairs:
        if not isinstance(pair, Sequence) or isinstance(pair, str) or len(pair) != 2:
            raise TypeError(f"each of pairs must be an (X, Y) pair of names; got {show(pair)}")
        x, y = pair
        for name in (x, y):
            if name not in names:
                raise ValueError(
                    f"pairs names {name!r}, which is not in scores_by_algorithm "
                    f"({', '.join(map(repr, names))})"
                )
        if x == y:
            raise ValueError(f"pairs must compare two different algorithms; got {show(pair)}")
        checked.append((str(x), str(y)))
    if not checked:
        raise ValueError("pairs is empty; give at least one (X, Y) pair or None for all")
    return tuple(checked)


# --------------------------------------------------------------------------- streams


def _streams(settings: BootstrapSettings, n: int) -> list[np.random.SeedSequence]:
    """The child SeedSequence of each of ``n`` algorithms (or pairs), in order."""
    # spawn() gives Generator(type(bit_generator)(seed_seq.spawn(n)[i])): each child's
    # seed_seq is a SeedSequence.
    return [cast(np.random.SeedSequence, g.bit_generator.seed_seq) for g in settings.rng.spawn(n)]


def _keywords(settings: BootstrapSettings, seed: np.random.SeedSequence) -> dict[str, Any]:
    """The array functions' keyword arguments, with a fresh Generator on ``seed``."""
    return {
        "alpha": settings.alpha,
        "n_resamples": settings.n_resamples,
        "method": settings.method,
        "task_bootstrap": settings.task_bootstrap,
        "rng": np.random.default_rng(seed),
    }


# --------------------------------------------------------------------------- public


def aggregate(
    scores_by_algorithm: Mapping[str, npt.ArrayLike],
    metrics: str | Sequence[str] = AGGREGATE_METRICS,
    *,
    threshold: float = 1.0,
    alpha: float = 0.05,
    n_resamples: int = 2000,
    method: AggregateMethod = "percentile",
    task_bootstrap: bool = False,
    rng: RNGLike = None,
) -> Estimates:
    """Aggregate metrics of several algorithms with stratified bootstrap intervals.

    The dict-of-algorithms form of :func:`aggregate_median`, :func:`aggregate_iqm`,
    :func:`aggregate_mean` and :func:`aggregate_optimality_gap` (Agarwal et al. 2021,
    sections 4.1 and 4.3; rliable's ``get_interval_estimates``).

    Parameters
    ----------
    scores_by_algorithm : mapping of str to array_like
        Each algorithm's scores, shape (n_runs,) or (..., n_runs, n_tasks) as for
        :func:`aggregate_mean`: the same tasks for every algorithm, the numbers of runs
        (and leading batch axes, such as checkpoints of a learning curve) may differ.
    metrics : str or sequence of str
        Among "median", "iqm", "mean" and "optimality_gap" (default: all four).
    threshold : float
        gamma of the optimality gap (see :func:`aggregate_optimality_gap`).
    alpha, n_resamples, method, task_bootstrap
        As for :func:`aggregate_mean`.
    rng : None, int, SeedSequence or numpy.random.Generator
        Spawned into one stream per algorithm (in the mapping's order); the same seed
        gives the same numbers. Every metric of an algorithm uses the same resampled runs.

    Returns
    -------
    dict of str to dict of str to AggregateInterval
        ``estimates[algorithm][metric]``, in the order given: the point estimate
        (``.estimate``) and interval (``.low``, ``.high``) of each metric, arrays of shape
        ``scores.shape[:-2]`` (0-d for one score matrix).

    Examples
    --------
    >>> import numpy as np
    >>> from rlci.stats import aggregate
    >>> rng = np.random.default_rng(0)
    >>> scores = {"A": rng.normal(1.0, 0.3, (10, 4)), "B": rng.normal(0.8, 0.3, (10, 4))}
    >>> estimates = aggregate(scores, metrics=("iqm", "mean"), rng=1)
    >>> iqm = estimates["A"]["iqm"]
    >>> bool(iqm.low < iqm.estimate < iqm.high)
    True
    """
    arrays = scores_by_algorithm_iv(scores_by_algorithm)
    names = metrics_iv(metrics)
    gamma = check_real(threshold, "threshold")
    settings = bootstrap_settings_iv(alpha, n_resamples, method, task_bootstrap, rng)
    seeds = _streams(settings, len(arrays))
    return {
        name: {m: _METRICS[m](scores, gamma, _keywords(settings, seed)) for m in names}
        for (name, scores), seed in zip(arrays.items(), seeds, strict=True)
    }


def pairwise_improvement(
    scores_by_algorithm: Mapping[str, npt.ArrayLike],
    pairs: Sequence[tuple[str, str]] | None = None,
    *,
    alpha: float = 0.05,
    n_resamples: int = 2000,
    method: AggregateMethod = "percentile",
    task_bootstrap: bool = False,
    rng: RNGLike = None,
) -> dict[tuple[str, str], AggregateInterval]:
    """P(X > Y) with its interval for pairs of algorithms.

    The dict-of-algorithms form of :func:`probability_of_improvement` (Agarwal et al.
    2021, section 4.3), what rliable's probability-of-improvement figure shows.

    Parameters
    ----------
    scores_by_algorithm : mapping of str to array_like
        Each algorithm's scores as for :func:`aggregate`; the two of a pair must have the
        same tasks and leading axes.
    pairs : sequence of (str, str), optional
        The (X, Y) pairs, by name; default every pair with X before Y in the mapping.
    alpha, n_resamples, method, task_bootstrap
        As for :func:`probability_of_improvement`.
    rng : None, int, SeedSequence or numpy.random.Generator
        Spawned into one stream per pair (in the order of ``pairs``).

    Returns
    -------
    dict of (str, str) to AggregateInterval
        ``probabilities[(x, y)]``: P(a run of x beats a run of y), ties counting 1/2.

    Examples
    --------
    >>> import numpy as np
    >>> from rlci.stats import pairwise_improvement
    >>> rng = np.random.default_rng(0)
    >>> scores = {"A": rng.normal(1.0, 0.3, 20), "B": rng.normal(0.8, 0.3, 20)}
    >>> p = pairwise_improvement(scores, rng=1)[("A", "B")]
    >>> bool(0.5 < p.estimate <= 1.0)
    True
    """
    arrays = scores_by_algorithm_iv(scores_by_algorithm)
    chosen = pairs_iv(pairs, list(arrays))
    for x, y in chosen:
        if arrays[x].shape[:-2] != arrays[y].shape[:-2]:
            raise ValueError(
                f"scores_by_algorithm[{x!r}] and [{y!r}] must have the same leading axes to "
                f"be compared; got shapes {arrays[x].shape} and {arrays[y].shape}"
            )
    settings = bootstrap_settings_iv(alpha, n_resamples, method, task_bootstrap, rng)
    return {
        (x, y): probability_of_improvement(arrays[x], arrays[y], **_keywords(settings, seed))
        for (x, y), seed in zip(chosen, _streams(settings, len(chosen)), strict=True)
    }


def performance_profiles(
    scores_by_algorithm: Mapping[str, npt.ArrayLike],
    thresholds: npt.ArrayLike,
    *,
    kind: ProfileKind = "score",
    alpha: float = 0.05,
    n_resamples: int = 2000,
    method: AggregateMethod = "percentile",
    task_bootstrap: bool = False,
    rng: RNGLike = None,
) -> dict[str, PerformanceProfile]:
    """The performance profile of each algorithm, at the same taus.

    The dict-of-algorithms form of :func:`performance_profile` (Agarwal et al. 2021,
    section 4.2).

    Parameters
    ----------
    scores_by_algorithm : mapping of str to array_like
        Each algorithm's scores as for :func:`aggregate`.
    thresholds : array_like, shape (k,)
        The taus, shared by every algorithm.
    kind, alpha, n_resamples, method, task_bootstrap
        As for :func:`performance_profile`.
    rng : None, int, SeedSequence or numpy.random.Generator
        Spawned into one stream per algorithm (in the mapping's order).

    Returns
    -------
    dict of str to PerformanceProfile
        ``profiles[algorithm]``, in the mapping's order.

    Examples
    --------
    >>> import numpy as np
    >>> from rlci.stats import performance_profiles
    >>> rng = np.random.default_rng(0)
    >>> scores = {"A": rng.normal(1.0, 0.3, (10, 4)), "B": rng.normal(0.8, 0.3, (10, 4))}
    >>> profiles = performance_profiles(scores, np.linspace(0.0, 2.0, 21), rng=1)
    >>> profiles["A"].fraction.shape
    (21,)
    """
    arrays = scores_by_algorithm_iv(scores_by_algorithm)
    settings = bootstrap_settings_iv(alpha, n_resamples, method, task_bootstrap, rng)
    return {
        name: performance_profile(scores, thresholds, kind=kind, **_keywords(settings, seed))
        for (name, scores), seed in zip(
            arrays.items(), _streams(settings, len(arrays)), strict=True
        )
    }
