"""Two settings of one experiment side by side, across runs: ``rlci compare``.

Each run of a setting is reduced to one score (the mean, sum or last value of a metric
over the run's episodes); the two settings' scores are then compared with the aggregate
metrics of :mod:`rlci.stats` (Agarwal et al. 2021): the mean and the interquartile mean,
each with a stratified bootstrap interval, and the probability that a run of A beats a run
of B, beside the Student-t interval the report gives for a mean.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal, TypeAlias

import numpy as np

from rlci._typing import FloatArray
from rlci._validation import check_bool, check_choice, check_int, check_probability
from rlci.experiments._estimates import mean_estimate
from rlci.experiments.store import ResultsStore
from rlci.experiments.types import Estimate, ExperimentData, SettingData
from rlci.stats import (
    AggregateInterval,
    aggregate_iqm,
    aggregate_mean,
    min_resamples,
    probability_of_improvement,
)
from rlci.stats._args import resampling_alpha_iv

Reduction: TypeAlias = Literal["mean", "sum", "last"]

REDUCTIONS: tuple[str, ...] = ("mean", "sum", "last")
"""How a run's values of a metric become its score: over all its episodes, or the last."""

_ROW_KEYS = ("run", "episode")

_REDUCERS: dict[str, Callable[[FloatArray], float]] = {
    "mean": lambda values: float(values.mean()),
    "sum": lambda values: float(values.sum()),
    "last": lambda values: float(values[-1]),
}
"""A run's values of a metric (in episode order) to its score."""


@dataclass(frozen=True, eq=False)
class Side:
    """One side of a comparison: the setting, its per-run scores and their summaries.

    Attributes
    ----------
    query : str
        What was asked for (a setting id, a label or a group).
    setting_id : str
        The setting compared (a group's best setting when ``query`` named a group).
    scores : ndarray of float64, shape (n_runs,)
        One score per run, diverged runs left out.
    mean, iqm : AggregateInterval
        Mean and interquartile mean of the scores with stratified bootstrap intervals.
    t_mean : Estimate
        The mean with the report's Student-t interval.
    """

    query: str
    setting_id: str
    scores: FloatArray
    mean: AggregateInterval
    iqm: AggregateInterval
    t_mean: Estimate

    @property
    def n_runs(self) -> int:
        """How many runs the scores hold."""
        return int(self.scores.size)


@dataclass(frozen=True, eq=False)
class Comparison:
    """Setting A against setting B of one experiment (see :func:`compare_settings`)."""

    experiment: str
    metric: str
    reduce: str
    higher_is_better: bool
    alpha: float
    n_resamples: int
    seed: int
    a: Side
    b: Side
    a_beats_b: AggregateInterval

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict with stable keys (numbers as floats, intervals as pairs)."""

        def interval(value: AggregateInterval) -> dict[str, float]:
            return {
                "value": float(value.estimate),
                "low": float(value.low),
                "high": float(value.high),
            }

        def side(s: Side) -> dict[str, Any]:
            t = s.t_mean.to_json()
            return {
                "query": s.query,
                "setting_id": s.setting_id,
                "n_runs": s.n_runs,
                "mean": interval(s.mean),
                "iqm": interval(s.iqm),
                "t_mean": {key: t[key] for key in ("value", "low", "high")},
            }

        return {
            "experiment": self.experiment,
            "metric": self.metric,
            "reduce": self.reduce,
            "higher_is_better": self.higher_is_better,
            "confidence": 1.0 - self.alpha,
            "n_resamples": self.n_resamples,
            "seed": self.seed,
            "a": side(self.a),
            "b": side(self.b),
            "probability_a_beats_b": interval(self.a_beats_b),
        }


# --------------------------------------------------------------------------- scores


def metric_names(data: SettingData) -> list[str]:
    """The numeric records columns of a setting (its metrics), in stored order."""
    return [
        name
        for name, column in data.records.items()
        if name not in _ROW_KEYS and np.asarray(column).dtype.kind in "biuf"
    ]


def run_scores(data: SettingData, metric: str, reduce: str) -> FloatArray:
    """One score per run (run order): the reduction of ``metric`` over the run's rows.

    Rows are in the store's order (episode order within a run); diverged runs are left
    out, as in the report (their later episodes hold placeholders).
    """
    values = np.asarray(data.column(metric), dtype=np.float64)
    runs = np.asarray(data.records["run"]) if "run" in data.records else np.arange(values.size)
    kept = [int(r) for r in dict.fromkeys(runs.tolist()) if int(r) not in set(data.diverged)]
    return np.array([_REDUCERS[reduce](values[runs == r]) for r in kept])


# --------------------------------------------------------------------------- resolving


@dataclass(frozen=True)
class _Resolved:
    """A query resolved to candidate settings of one experiment (several for a group)."""

    experiment: str
    candidates: tuple[SettingData, ...]


def _resolve(query: str, datasets: Sequence[ExperimentData]) -> _Resolved:
    """A setting id, ``experiment/group``, a label or a group name, in that order."""
    matchers = (
        lambda d, s: s.setting.id == query,
        lambda d, s: f"{d.experiment}/{s.setting.group}" == query,
        lambda d, s: s.setting.label == query,
        lambda d, s: s.setting.group == query,
    )
    for matches in matchers:
        found = [(d.experiment, s) for d in datasets for s in d.settings if matches(d, s)]
        experiments = list(dict.fromkeys(name for name, _ in found))
        if len(experiments) > 1:
            raise ValueError(
                f"{query!r} names settings of several experiments ({', '.join(experiments)}); "
                f"prefix it with one, e.g. {experiments[0]}/{query}"
            )
        if found:
            return _Resolved(experiments[0], tuple(s for _, s in found))
    known = sorted({s.setting.group for d in datasets for s in d.settings})
    raise ValueError(
        f"no setting or group {query!r} in the store; groups: {', '.join(known)} "
        "(or give a setting id such as those `rlci export` lists)"
    )


def _best(candidates: Sequence[SettingData], metric: str, reduce: str, sign: float) -> SettingData:
    """The candidate with the best mean score (first in sweep order on ties)."""
    means = [sign * float(np.mean(run_scores(s, metric, reduce))) for s in candidates]
    return candidates[max(range(len(means)), key=lambda i: (means[i], -i))]


# --------------------------------------------------------------------------- public


def _side(query: str, data: SettingData, scores: FloatArray, settings: dict[str, Any]) -> Side:
    """Summaries of one side's scores."""
    if scores.size < 2:
        raise ValueError(
            f"{data.setting.id!r} has {scores.size} run(s) that did not diverge; "
            "comparing needs at least 2"
        )
    mean = aggregate_mean(scores, **settings)
    iqm = aggregate_iqm(scores, **settings)
    return Side(query, data.setting.id, scores, mean, iqm, mean_estimate(scores))


def compare_settings(
    out_dir: str | os.PathLike[str],
    a: str,
    b: str,
    *,
    metric: str | None = None,
    reduce: Reduction = "mean",
    lower_is_better: bool = False,
    alpha: float = 0.05,
    n_resamples: int = 2000,
    seed: int = 0,
) -> Comparison:
    """Setting A against setting B of one experiment, across runs.

    Parameters
    ----------
    out_dir : path
        The output folder holding ``results.sqlite``.
    a, b : str
        Each a setting id (``exploration/softmax/temperature=1.0``), its label without the
        experiment (``softmax/temperature=1.0``), ``experiment/group`` or a group name
        (``softmax``): a group stands for its best setting, the one with the best mean
        score (first in sweep order on ties), as the report picks a policy's best setting.
    metric : str, optional
        A numeric records column (``return``, ``steps``, ...); default ``return`` where
        there is one, else the first.
    reduce : {"mean", "sum", "last"}
        A run's score: the mean, the sum or the last of its values of ``metric`` (for the
        exploration report's cumulative reward: ``metric="return", reduce="sum"``).
    lower_is_better : bool
        Fewer steps are better, say: then A beats B when its score is lower, and a group's
        best setting has the lowest mean.
    alpha : float
        1 - confidence level of every interval.
    n_resamples : int
        Bootstrap resamples of each interval.
    seed : int
        Seed of the bootstrap: the same store and seed give the same numbers.

    Returns
    -------
    Comparison
        Both sides (mean and IQM with stratified bootstrap intervals, the Student-t
        interval of the mean) and P(A beats B) = P(X_A > X_B) + P(X_A = X_B)/2 over
        pairs of runs, with its interval (runs of A and B resampled independently).

    Raises
    ------
    FileNotFoundError
        No results database in ``out_dir``.
    ValueError
        Unknown settings, settings of two experiments, an unknown metric, fewer than two
        runs, and settings out of range.
    """
    reduce_ = check_choice(reduce, "reduce", REDUCTIONS)
    lower = check_bool(lower_is_better, "lower_is_better")
    alpha = check_probability(alpha, "alpha", open_ends=True)
    n_resamples = check_int(
        n_resamples, "n_resamples", minimum=min_resamples(resampling_alpha_iv(alpha))
    )
    seed = check_int(seed, "seed", minimum=0)
    with ResultsStore.open_existing(out_dir) as store:
        datasets = [d for d in (store.load(name) for name in store.experiments()) if d]
    first, second = _resolve(a, datasets), _resolve(b, datasets)
    if first.experiment != second.experiment:
        raise ValueError(
            f"A and B must be settings of one experiment; {a!r} is in {first.experiment}, "
            f"{b!r} in {second.experiment}"
        )
    names = metric_names(first.candidates[0])
    metric_ = metric or ("return" if "return" in names else names[0])
    for resolved in (first, second):
        for candidate in resolved.candidates:
            if metric_ not in metric_names(candidate):
                raise ValueError(
                    f"metric must be one of {metric_names(candidate)} for "
                    f"{candidate.setting.id!r}; got {metric_!r}"
                )
    sign = -1.0 if lower else 1.0
    data_a = _best(first.candidates, metric_, reduce_, sign)
    data_b = _best(second.candidates, metric_, reduce_, sign)
    scores_a = run_scores(data_a, metric_, reduce_)
    scores_b = run_scores(data_b, metric_, reduce_)
    # Each interval is seeded with ``seed`` on its own, as the report's are: the report's
    # bootstrap numbers for the same per-run scores are these.
    settings: dict[str, Any] = {"alpha": alpha, "n_resamples": n_resamples, "rng": seed}
    side_a = _side(a, data_a, scores_a, settings)
    side_b = _side(b, data_b, scores_b, settings)
    beats = probability_of_improvement(sign * scores_a, sign * scores_b, **settings)
    return Comparison(
        first.experiment, metric_, reduce_, not lower, alpha, n_resamples, seed,
        side_a, side_b, beats,
    )  # fmt: skip


def _cell(value: float, low: float, high: float) -> str:
    """``value [low, high]`` with four significant digits."""
    return f"{value:.4g} [{low:.4g}, {high:.4g}]"


def _rows(c: Comparison) -> list[tuple[str, str, str]]:
    """The table's rows: label, A's cell, B's cell."""

    def both(cell: Any) -> tuple[str, str]:
        return cell(c.a), cell(c.b)

    def aggregate(pick: Any) -> Any:
        return lambda s: _cell(float(pick(s).estimate), float(pick(s).low), float(pick(s).high))

    return [
        ("", "A", "B"),
        ("asked", *both(lambda s: s.query)),
        ("setting", *both(lambda s: s.setting_id)),
        ("runs", *both(lambda s: str(s.n_runs))),
        ("mean (bootstrap)", *both(aggregate(lambda s: s.mean))),
        ("IQM (bootstrap)", *both(aggregate(lambda s: s.iqm))),
        ("mean (Student-t)", *both(lambda s: _cell(s.t_mean.value, s.t_mean.low, s.t_mean.high))),
    ]


def format_comparison(comparison: Comparison) -> str:
    """The comparison as a plain-text table (what ``rlci compare`` prints)."""
    c = comparison
    better = "higher" if c.higher_is_better else "lower"
    rows = _rows(c)
    widths = [max(len(row[i]) for row in rows) for i in range(3)]
    table = [
        "  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip()
        for row in rows
    ]
    p = c.a_beats_b
    return "\n".join(
        [
            f"{c.experiment}: {c.metric}, {c.reduce} over each run's episodes ({better} is "
            f"better), {1.0 - c.alpha:.0%} intervals",
            "",
            *table,
            "",
            f"P(A beats B) = {_cell(float(p.estimate), float(p.low), float(p.high))}: the "
            f"chance that a run of A scores {better} than a run of B (ties count 1/2)",
            f"bootstrap: stratified over runs, {c.n_resamples} resamples, percentile "
            f"intervals, seed {c.seed}",
        ]
    )
