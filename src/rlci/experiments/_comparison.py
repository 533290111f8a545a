"""What :func:`rlci.experiments.compare.compare_settings` returns: the two sides and
P(A beats B), as data (:class:`Comparison`, :class:`Side`).

Kept apart from the computation so that the table (``_compare_format``) and the figure
(``compare_figure``) read a comparison without importing how it was computed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from rlci._typing import FloatArray
from rlci.experiments.types import Estimate
from rlci.stats import AggregateInterval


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
    config_a: str = ""
    config_b: str = ""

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
                "config": self.config_a if s is self.a else self.config_b,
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
