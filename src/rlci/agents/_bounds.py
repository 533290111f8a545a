"""The interval estimators of :class:`rlci.agents.SarsaLambda`'s linear value functions.

A bounds object owns the estimator that fits the representation (section 4.2 per weight
for sparse binary features, section 4.1 global window for dense ones), built from a UCB
policy's :class:`rlci.stats.IntervalSettings` as they are, and tells it what the agent
learned (:mod:`rlci.agents._linear` holds the value functions).

- :class:`PerWeightBounds`: tile coding (:class:`~rlci.agents._linear.SparseValues`).
- :class:`GlobalWindowBounds`: dense features (:class:`~rlci.agents._linear.DenseValues`).
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from rlci._typing import BoolArray, FloatArray, IntArray
from rlci.agents._linear import DenseValues, SparseLearned, SparseValues
from rlci.agents.policies import UCBPolicy
from rlci.stats import GlobalWindowEstimator, SparseWeightEstimator

__all__ = ["Bounds", "GlobalWindowBounds", "PerWeightBounds", "new_bounds"]


class Bounds(Protocol):
    """An interval estimator over a value function's weights, as the agent queries it."""

    estimator: Any
    history: str

    def upper_all(self, encoded: Any, rows: IntArray | None) -> FloatArray:
        """ucb(s, a) (R, A); with ``rows`` only those runs need be computed (0 elsewhere)."""
        ...

    def chosen(self, encoded: Any, actions: IntArray) -> tuple[FloatArray, FloatArray]:
        """Upper bound and centre (R,) of Q(s, a) of each run's pair."""
        ...

    def record(self, learned: SparseLearned) -> None:
        """Tell the estimator the weights a learning step changed (per-weight estimators)."""
        ...

    def restart_on_change(self, rows: IntArray, visited: IntArray) -> IntArray:
        """Test the histories of the weights ``visited`` (n, T) of (s_t, a_t) of ``rows``;
        forget the runs whose test fired; return them."""
        ...

    def short(self, encoded: Any, actions: IntArray, min_history: int) -> BoolArray:
        """(R,): whether each run's pair has too little history for a bound."""
        ...

    def push(self, theta: FloatArray) -> None:
        """Tell the estimator the weight vectors (R, A d) after a batch step (global window)."""
        ...


class PerWeightBounds:
    """Section 4.2: ucb(s, a) = sum over the active tiles of each weight's own bound."""

    def __init__(
        self, values: SparseValues, policy: UCBPolicy, generators: list[np.random.Generator]
    ) -> None:
        self.values = values
        self.history = policy.interval.history
        self.restart = policy.restart
        self.estimator = SparseWeightEstimator.from_settings(
            values.n_runs, values.n_weights, policy.interval, initial=values.initial_weight,
            rng=generators,
        )  # fmt: skip
        self._all_rows: IntArray = np.arange(values.n_runs, dtype=np.intp)

    def upper_all(self, encoded: IntArray, rows: IntArray | None) -> FloatArray:
        """All R x A x T per-weight bounds of a step in one estimator call (the agent's own
        index arrays are valid: the estimator's unchecked entry point)."""
        tiles = np.asarray(encoded, dtype=np.intp)
        if rows is None:
            idx = self.values.all_actions(tiles)
            ucb: FloatArray = self.estimator._upper_unchecked(idx, self._all_rows).sum(axis=-1)
            return ucb
        ucb = np.zeros((self.values.n_runs, self.values.n_actions))
        if rows.size:
            idx = self.values.all_actions(tiles[rows])
            ucb[rows] = self.estimator._upper_unchecked(idx, rows).sum(axis=-1)
        return ucb

    def chosen(self, encoded: IntArray, actions: IntArray) -> tuple[FloatArray, FloatArray]:
        """Sums over the tiles of the per-weight upper bounds and centres."""
        idx = actions[:, None] * self.values.num_features + np.asarray(encoded, dtype=np.intp)
        interval = self.estimator._interval_unchecked(idx, self._all_rows)
        ucb: FloatArray = interval.high.sum(axis=1)
        center: FloatArray = interval.center.sum(axis=1)
        return ucb, center

    def record(self, learned: SparseLearned) -> None:
        """Every changed weight's new value (``history="visits"``: those of (s_t, a_t) only)."""
        record, values = learned.record, learned.values
        if self.history == "visits":
            visited = record[:, 2] == 1
            record, values = record[visited], values[visited]
        if record.shape[0]:
            self.estimator._record_unchecked(record[:, 0], record[:, 1], values)

    def restart_on_change(self, rows: IntArray, visited: IntArray) -> IntArray:
        """:class:`rlci.agents.RestartOnChange`: the runs whose detector fired on a weight of
        the pair just used, ``visited`` (n, T); their histories are forgotten."""
        rule = self.restart
        if rule is None or not rows.size:
            return np.empty(0, dtype=np.intp)
        run_idx = np.broadcast_to(rows[:, None], visited.shape)
        alarm = self.estimator.level_shift(
            run_idx.ravel(), visited.ravel(), recent=rule.recent, alpha=rule.alpha,
            min_length=rule.min_history,
        ).reshape(visited.shape)  # fmt: skip
        fired: IntArray = rows[alarm.any(axis=1)]
        if fired.size:
            self.estimator.forget(fired)
        return fired

    def short(self, encoded: IntArray, actions: IntArray, min_history: int) -> BoolArray:
        """Any of the pair's T tiles holds fewer than ``min_history`` values."""
        weights = actions[:, None] * self.values.num_features + encoded
        runs = np.broadcast_to(np.arange(weights.shape[0])[:, None], weights.shape)
        n = self.estimator.history_length(runs.ravel(), weights.ravel()).reshape(weights.shape)
        short: BoolArray = np.any(n < min_history, axis=1)
        return short

    def push(self, theta: FloatArray) -> None:
        """Nothing: per-weight histories are recorded by :meth:`record`."""


class GlobalWindowBounds:
    """Section 4.1: the interval of Q(s, a) from the window of the last w weight vectors."""

    def __init__(
        self, values: DenseValues, policy: UCBPolicy, generators: list[np.random.Generator]
    ) -> None:
        # ``history`` says which updates enter a per-weight history; dense features push
        # whole weight vectors (section 4.1), so it does not apply and is not consulted.
        if policy.restart is not None:
            raise ValueError(
                "restart applies to per-weight (tile coding) estimators; dense features "
                f"push whole weight vectors; got restart={policy.restart!r}"
            )
        self.values = values
        self.history = policy.interval.history
        self.restart = None
        self._eye = np.eye(values.n_actions)
        self.estimator = GlobalWindowEstimator.from_settings(
            values.n_runs, values.n_weights, policy.interval, rng=generators
        )

    def _blocks(self, phi: FloatArray, actions: IntArray | None = None) -> FloatArray:
        """phi(s, a) in the (A d) weight layout: (R, A, A d), or (R, 1, A d) for ``actions``."""
        if actions is None:
            blocks = np.einsum("ab,rd->rabd", self._eye, phi)
        else:
            blocks = np.einsum("rkb,rd->rkbd", self._eye[actions][:, None, :], phi)
        out: FloatArray = blocks.reshape(phi.shape[0], -1, self.values.n_weights)
        return out

    def upper_all(self, encoded: FloatArray, rows: IntArray | None) -> FloatArray:
        """Every run's bounds: one matrix product serves all runs, so ``rows`` saves nothing."""
        ucb: FloatArray = self.estimator.upper(self._blocks(encoded))
        return ucb

    def chosen(self, encoded: FloatArray, actions: IntArray) -> tuple[FloatArray, FloatArray]:
        """Interval of theta . phi(s, a) over the window."""
        interval = self.estimator.interval(self._blocks(encoded, actions))
        return interval.high[:, 0], interval.center[:, 0]

    def record(self, learned: SparseLearned) -> None:
        """Nothing: whole weight vectors are pushed by :meth:`push`."""

    def restart_on_change(self, rows: IntArray, visited: IntArray) -> IntArray:
        """Nothing: a restart rule is refused for dense features at construction."""
        return np.empty(0, dtype=np.intp)

    def short(self, encoded: FloatArray, actions: IntArray, min_history: int) -> BoolArray:
        """The window holds fewer than ``min_history`` weight vectors (the same for all runs)."""
        return np.full(encoded.shape[0], self.estimator.n_samples < min_history)

    def push(self, theta: FloatArray) -> None:
        """One weight vector per run."""
        self.estimator.push(theta)


def new_bounds(
    values: SparseValues | DenseValues, policy: UCBPolicy, generators: list[np.random.Generator]
) -> PerWeightBounds | GlobalWindowBounds:
    """The interval estimator of the UCB ``policy``'s interval settings that fits the value
    function's representation."""
    if isinstance(values, SparseValues):
        return PerWeightBounds(values, policy, generators)
    return GlobalWindowBounds(values, policy, generators)
