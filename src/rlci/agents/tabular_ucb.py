"""Bootstrap UCB for a tabular agent of one's own: section 4.2 with one weight per pair.

A tabular Q(s, a) is a linear value over one-hot features, so section 4.2's per-weight
interval is the interval of Q(s, a)'s own history, and the UCB action is
``argmax_a ucb(s, a)``. :class:`TabularUCB` keeps those histories in a one-run
:class:`~rlci.stats.SparseWeightEstimator` and hides its flat indices and run axis: the
agent records Q(s, a) after each update and asks for an action.

It lives in :mod:`rlci.agents` because it chooses actions (a policy, with the agent's
Generator breaking ties); the statistics stay in :mod:`rlci.stats`.
"""

from __future__ import annotations

import operator
from collections.abc import Hashable
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from rlci._typing import FloatArray
from rlci._validation import check_int, is_int
from rlci.stats import Interval, SparseWeightEstimator

__all__ = ["TabularUCB"]


class TabularUCB:
    """UCB action choice from per-pair bootstrap intervals, for a tabular agent.

    Record each new Q(s, a) with :meth:`record`; :meth:`act` returns ``argmax_a
    ucb(s, a)`` with ties broken at random by the agent's Generator; ``ucb(s, a)`` (the
    object called) or :meth:`upper` give the index itself. One run: no run axis.

    Parameters
    ----------
    n_states, n_actions : int
        The table's size. States are integers in ``[0, n_states)`` (Gymnasium's Discrete
        spaces) or any hashable values, given rows in the order first seen (at most
        ``n_states`` of them).
    window : int, default 20
        w: the most recent values of Q(s, a) its interval uses.
    min_history : int, default 3
        Values of Q(s, a) needed before it is bootstrapped; until then it gets the
        ``unvisited`` interval.
    unvisited : "inf", "value" or float, default "inf"
        As :class:`~rlci.stats.SparseWeightEstimator`: "inf" makes the agent try each pair
        until it has ``min_history`` values.
    initial : float, default 0
        The table's initial value (a pair's value until its first update).
    rng : seed or Generator, optional
        The resampling plans' stream (the agent's own Generator breaks ties in :meth:`act`).
    **estimator
        Any other keyword of :class:`~rlci.stats.SparseWeightEstimator` (``alpha``,
        ``n_resamples``, ``method``, ...).

    Notes
    -----
    The defaults differ from the estimator's (``window=100``, ``min_history=10``) because
    a tabular value changes once per visit of its pair, so its history counts visits.
    With 10 values required and ``unvisited="inf"`` every pair is forced 10 times (30,000
    steps on Taxi's 3,000 pairs), and a window of 100 visits spans most of a pair's
    learning, so its bound measures the value's drift from its initial value more than
    its current uncertainty and keeps pulling the agent back. Measured with Q-learning
    (alpha = 0.5, gamma = 0.99), mean return of the last 30 episodes, 3 seeds: Taxi-v4
    after 400 episodes, -382, -180 and -251 with the estimator's defaults against -55, 1
    and -3 with these (epsilon-greedy, epsilon = 0.1: -2.5, 0.2, -0.1); CliffWalking-v1
    (500-step limit) after 100 episodes, -32 against -13 (the shortest path) in every
    seed (epsilon-greedy: -33 to -65).
    """

    def __init__(
        self,
        n_states: int,
        n_actions: int,
        *,
        window: int = 20,
        min_history: int = 3,
        unvisited: float | Literal["inf", "value"] = "inf",
        initial: float = 0.0,
        rng: int | np.random.SeedSequence | np.random.Generator | None = None,
        **estimator: Any,
    ) -> None:
        self.n_states = check_int(n_states, "n_states", minimum=1)
        self.n_actions = check_int(n_actions, "n_actions", minimum=1)
        self.estimator = SparseWeightEstimator(
            1,
            self.n_states * self.n_actions,
            window=window,
            min_history=min_history,
            unvisited=unvisited,
            initial=initial,
            rng=rng,
            **estimator,
        )
        self._rows: dict[Hashable, int] = {}
        self._actions = np.arange(self.n_actions, dtype=np.intp)
        self._run = np.zeros(1, dtype=np.intp)

    def row(self, state: Hashable) -> int:
        """The table row of ``state`` (an integer state is its own row)."""
        if is_int(state):
            row = operator.index(state)  # type: ignore[arg-type]  # is_int: an Integral
            if not 0 <= row < self.n_states:
                raise ValueError(f"state must be in [0, {self.n_states}); got {state!r}")
            return row
        found = self._rows.get(state)
        if found is None:
            if len(self._rows) == self.n_states:
                raise ValueError(
                    f"more than n_states={self.n_states} distinct states; got a new one, {state!r}"
                )
            found = self._rows[state] = len(self._rows)
        return int(found)

    def _pairs(self, state: Hashable) -> npt.NDArray[np.intp]:
        """Flat indices of every action's weight in ``state``, as a (1, n_actions) query."""
        return (self.row(state) * self.n_actions + self._actions)[None, :]

    def _action(self, action: int) -> int:
        """``action`` checked against ``n_actions``."""
        if not is_int(action) or not 0 <= action < self.n_actions:
            raise ValueError(f"action must be an integer in [0, {self.n_actions}); got {action!r}")
        return int(action)

    def record(self, state: Hashable, action: int, value: float) -> None:
        """Record Q(state, action)'s new value (after the agent's update)."""
        flat = self.row(state) * self.n_actions + self._action(action)
        self.estimator.record(self._run, np.array([flat]), np.array([float(value)]))

    def upper(self, state: Hashable) -> FloatArray:
        """ucb(state, a) of every action a, shape (n_actions,)."""
        bounds: FloatArray = self.estimator.upper(self._pairs(state))[0]
        return bounds

    def interval(self, state: Hashable) -> Interval:
        """The interval of every action's Q(state, a), each field of shape (n_actions,)."""
        ci = self.estimator.interval(self._pairs(state))
        return Interval(ci.low[0], ci.high[0], ci.center[0])

    def __call__(self, state: Hashable, action: int) -> float:
        """ucb(state, action), the UCB index of one pair."""
        return float(self.upper(state)[self._action(action)])

    def act(self, state: Hashable, rng: np.random.Generator) -> int:
        """``argmax_a ucb(state, a)``, ties (such as unvisited pairs' +inf) broken by ``rng``."""
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy Generator; got {rng!r}")
        bounds = self.upper(state)
        best = np.flatnonzero(bounds == bounds.max())
        return int(best[rng.integers(best.size)])
