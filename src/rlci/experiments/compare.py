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
from typing import Any, Literal, TypeAlias

import numpy as np

from rlci._typing import FloatArray
from rlci._validation import check_bool, check_choice, check_int, check_probability
from rlci.experiments._compare_format import format_comparison
from rlci.experiments._compare_resolve import (
    Resolved,
    experiment_of,
    one_config,
    resolve,
    stored_datasets,
)
from rlci.experiments._comparison import Comparison, Side
from rlci.experiments._config_diff import short_id
from rlci.experiments._estimates import mean_estimate
from rlci.experiments.types import SettingData
from rlci.stats import (
    aggregate_iqm,
    aggregate_mean,
    min_resamples,
    probability_of_improvement,
)
from rlci.stats._args import resampling_alpha_iv

__all__ = [
    "REDUCTIONS",
    "Comparison",
    "Side",
    "compare_all",
    "compare_settings",
    "format_comparison",
    "metric_names",
    "run_scores",
    "text_names",
]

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


# --------------------------------------------------------------------------- scores


def metric_names(data: SettingData) -> list[str]:
    """The numeric records columns of a setting (its metrics), in stored order."""
    return [
        name
        for name, column in data.records.items()
        if name not in _ROW_KEYS and np.asarray(column).dtype.kind in "biuf"
    ]


def text_names(data: SettingData) -> list[str]:
    """The text records columns of a setting (an episode's ``outcome``)."""
    return [n for n, c in data.records.items() if np.asarray(c).dtype.kind in "USO"]


def _check_metric(data: SettingData, metric: str) -> None:
    """ValueError unless ``metric`` is a numeric column or ``text column=value``."""
    name, equals, _ = metric.partition("=")
    if (equals and name in text_names(data)) or (not equals and metric in metric_names(data)):
        return
    choices = metric_names(data) + [f"{n}=VALUE" for n in text_names(data)]
    raise ValueError(f"metric must be one of {choices} for {data.setting.id!r}; got {metric!r}")


def run_scores(data: SettingData, metric: str, reduce: str) -> FloatArray:
    """One score per run (run order): the reduction of ``metric`` over the run's rows.

    ``metric`` is a numeric column, or ``column=value`` for a text column: the run's
    rows then count 1 where the column holds ``value`` and 0 elsewhere, so ``mean`` is
    the fraction of its episodes that ended so (``outcome=flashing``, as the tracking
    and exploration reports count goals). Rows are in the store's order (episode order
    within a run); diverged runs are left out, as in the report (their later episodes
    hold placeholders).
    """
    name, equals, wanted = metric.partition("=")
    if equals:
        values = (np.asarray(data.records[name]).astype(str) == wanted).astype(np.float64)
    else:
        values = np.asarray(data.column(metric), dtype=np.float64)
    runs = np.asarray(data.records["run"]) if "run" in data.records else np.arange(values.size)
    kept = [int(r) for r in dict.fromkeys(runs.tolist()) if int(r) not in set(data.diverged)]
    return np.array([_REDUCERS[reduce](values[runs == r]) for r in kept])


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


def _compare(
    first: Resolved, second: Resolved, query: tuple[str, str], how: dict[str, Any]
) -> Comparison:
    """A against B, the candidates already resolved (``how``: the checked options)."""
    names = metric_names(first.candidates[0])
    metric = how["metric"] or ("return" if "return" in names else names[0])
    for resolved in (first, second):
        for candidate in resolved.candidates:
            _check_metric(candidate, metric)
    sign = -1.0 if how["lower"] else 1.0
    data_a = _best(first.candidates, metric, how["reduce"], sign)
    data_b = _best(second.candidates, metric, how["reduce"], sign)
    scores_a = run_scores(data_a, metric, how["reduce"])
    scores_b = run_scores(data_b, metric, how["reduce"])
    # Each interval is seeded with ``seed`` on its own, as the report's are: the report's
    # bootstrap numbers for the same per-run scores are these.
    settings = {"alpha": how["alpha"], "n_resamples": how["n_resamples"], "rng": how["seed"]}
    side_a = _side(query[0], data_a, scores_a, settings)
    side_b = _side(query[1], data_b, scores_b, settings)
    beats = probability_of_improvement(sign * scores_a, sign * scores_b, **settings)
    return Comparison(
        first.data.experiment, metric, how["reduce"], not how["lower"], how["alpha"],
        how["n_resamples"], how["seed"], side_a, side_b, beats,
        short_id(first.data.config_id), short_id(second.data.config_id),
    )  # fmt: skip


def compare_all(
    out_dir: str | os.PathLike[str],
    a: str,
    b: str,
    *,
    out_b: str | os.PathLike[str] | None = None,
    experiment: str | None = None,
    config: str | None = None,
    config_b: str | None = None,
    metric: str | None = None,
    reduce: Reduction = "mean",
    lower_is_better: bool = False,
    alpha: float = 0.05,
    n_resamples: int = 2000,
    seed: int = 0,
) -> list[Comparison]:
    """A against B in each configuration that holds both, or across two stores or two
    configurations (see :func:`compare_settings` for the parameters).

    With one folder and no ``config_b``, A and B are compared within every configuration
    of their experiment that holds both (within ``config`` only, if given), first run
    first: one comparison each. With ``out_b`` (B's folder) or ``config_b`` (B's
    configuration), A is taken from ``out_dir``/``config`` and B from
    ``out_b``/``config_b``, each from the one configuration that holds it.
    """
    how: dict[str, Any] = {
        "reduce": check_choice(reduce, "reduce", REDUCTIONS),
        "lower": check_bool(lower_is_better, "lower_is_better"),
        "alpha": check_probability(alpha, "alpha", open_ends=True),
        "seed": check_int(seed, "seed", minimum=0),
        "metric": metric,
    }
    how["n_resamples"] = check_int(
        n_resamples, "n_resamples", minimum=min_resamples(resampling_alpha_iv(how["alpha"]))
    )
    across = out_b is not None or config_b is not None
    datasets_a = stored_datasets(out_dir, experiment, config)
    datasets_b = stored_datasets(out_b or out_dir, experiment, config_b) if across else datasets_a
    first, second = resolve(a, datasets_a), resolve(b, datasets_b)
    name = experiment_of(a, b, first, second)
    first = [r for r in first if r.data.experiment == name]
    second = [r for r in second if r.data.experiment == name]
    if across:
        pair = (one_config(a, first, "config"), one_config(b, second, "config-b"))
        return [_compare(*pair, (a, b), how)]
    pairs = [(x, y) for x in first for y in second if x.data.config_id == y.data.config_id]
    if not pairs:
        raise ValueError(
            f"no configuration of {name} holds both {a!r} and {b!r}; compare across "
            "configurations with --config and --config-b"
        )
    return [_compare(x, y, (a, b), how) for x, y in pairs]


def compare_settings(
    out_dir: str | os.PathLike[str],
    a: str,
    b: str,
    *,
    out_b: str | os.PathLike[str] | None = None,
    experiment: str | None = None,
    config: str | None = None,
    config_b: str | None = None,
    metric: str | None = None,
    reduce: Reduction = "mean",
    lower_is_better: bool = False,
    alpha: float = 0.05,
    n_resamples: int = 2000,
    seed: int = 0,
) -> Comparison:
    """Setting A against setting B, across runs.

    Parameters
    ----------
    out_dir : path
        The output folder holding ``results.sqlite`` (A's, and B's unless ``out_b``).
    a, b : str
        Each a setting id (``exploration/softmax/temperature=1.0``), its label without the
        experiment (``softmax/temperature=1.0``), ``experiment/group`` or a group name
        (``softmax``): a group stands for its best setting, the one with the best mean
        score (first in sweep order on ties), as the report picks a policy's best setting.
    out_b : path, optional
        B's output folder, to compare two stores (default: ``out_dir``).
    experiment : str, optional
        The experiment (default: the one experiment in which both A and B name settings).
    config, config_b : str, optional
        A's and B's configuration (an id or a prefix of it). Without ``config_b`` and
        ``out_b`` both are taken from one configuration: ``config``, or the one
        configuration that holds both (ValueError naming them if several do: see
        :func:`compare_all`).
    metric : str, optional
        A numeric records column (``return``, ``steps``, ...), default ``return`` where
        there is one, else the first; or ``column=value`` for a text column, such as
        ``outcome=flashing``: a run's rows then count 1 where it holds the value (with
        ``reduce="mean"``, the fraction of the run's episodes that ended so).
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
        No results database in ``out_dir`` (or ``out_b``).
    ValueError
        Unknown settings, experiments or configurations, settings of two experiments,
        names that fit several, an unknown metric, fewer than two runs, and settings out
        of range.
    """
    comparisons = compare_all(
        out_dir, a, b, out_b=out_b, experiment=experiment, config=config, config_b=config_b,
        metric=metric, reduce=reduce, lower_is_better=lower_is_better, alpha=alpha,
        n_resamples=n_resamples, seed=seed,
    )  # fmt: skip
    if len(comparisons) > 1:
        shown = ", ".join(c.config_a for c in comparisons)
        raise ValueError(
            f"{a!r} and {b!r} are both in several configurations ({shown}); choose one "
            "with config= (or compare each with compare_all)"
        )
    return comparisons[0]
