"""Online intervals on any stream of value estimates (White & White, section 4.1).

Section 4.1's interval is on the mean of the last w values Q_t(s, a) of a learning agent's
estimate, whatever produced them. :class:`ValueTrace` takes those values directly: an agent
rlci did not build (a neural network, a library's linear model) pushes its current
estimates Q_t(s_k, a_k) for K fixed query points each step, and gets Algorithm 1's interval
for all K at once, with R independent runs on a leading axis as in the other estimators.
"""

from __future__ import annotations

import math
from typing import Literal, TypeAlias

import numpy as np
import numpy.typing as npt

from rlci._typing import FloatArray, RNGLike
from rlci._validation import (
    check_choice,
    check_int,
    check_probability,
    check_real,
    check_samples,
    is_int,
    show,
)
from rlci.stats._interval import (
    BOOTSTRAP_METHODS,
    Interval,
    bootstrap_interval_unbounded,
    normal_interval,
)
from rlci.stats._online import run_generators
from rlci.stats._quantile import min_resamples

TraceMethod: TypeAlias = Literal["basic", "percentile", "studentized", "normal"]

TRACE_METHODS: tuple[str, ...] = (*BOOTSTRAP_METHODS, "normal")
"""Methods of :class:`ValueTrace`: the bootstrap methods and the iid normal interval."""

_DEFAULT_MIN_HISTORY = 10
"""Two blocks of the paper's l = 5 at w = 100: enough values for a block bootstrap."""


def _unvisited_iv(unvisited: object) -> float:
    """The half-width before min_history values: "inf", "value" (0) or a float c >= 0."""
    if isinstance(unvisited, str):
        choice = check_choice(unvisited, "unvisited", ("inf", "value"))
        return math.inf if choice == "inf" else 0.0
    if not isinstance(unvisited, int | float | np.floating | np.integer) or isinstance(
        unvisited, bool
    ):
        raise TypeError(
            f"unvisited must be 'inf', 'value' or a real number >= 0; "
            f"got {type(unvisited).__name__} {show(unvisited)}"
        )
    return check_real(unvisited, "unvisited", low=0.0)


def _block_length_iv(block_length: object, min_history: int) -> int | Literal["auto"] | None:
    """None (the paper's rule), "auto", or an int in [1, min_history // 2]."""
    if block_length is None:
        return None
    if isinstance(block_length, str):
        return check_choice(block_length, "block_length", ("auto",))
    if not is_int(block_length):
        raise TypeError(
            f"block_length must be None, 'auto' or an integer; "
            f"got {type(block_length).__name__} {show(block_length)}"
        )
    # Every window bootstrapped has at least min_history values, and a resample needs at
    # least two blocks of length l from it.
    return check_int(block_length, "block_length", minimum=1, maximum=min_history // 2)


class ValueTrace:
    """Intervals on the mean of the last ``window`` values of K value estimates (4.1).

    Push the current estimates Q_t(s_k, a_k) of K query points once per step; ``interval``
    returns Algorithm 1's interval on the window mean of each query's last w values, for all
    K (and all runs) at once. It is :func:`rlci.stats.bootstrap_interval` on a ring buffer:
    nothing about the agent is assumed, only that its estimates come as a stream.

    Parameters
    ----------
    window : int
        w >= 2, the number of most recent values kept per query (the paper's window, 100).
    n_queries : int
        K >= 1, the number of query points (state-action pairs, or any values).
    n_runs : int or None
        None: one stream, ``push`` takes shape (K,) and intervals have shape (K,). An int
        R >= 1: R independent runs, ``push`` takes (R, K) and intervals are (R, K).
    alpha, n_resamples, method
        As in :func:`rlci.stats.bootstrap_interval`; ``method`` may also be "normal" (the
        iid normal interval, :func:`rlci.stats.normal_interval`).
    block_length : int, "auto" or None
        None: the paper's rule round(n^(1/3)) for the current window length n = min(pushes,
        w). An int must lie in [1, min_history // 2]; "auto" chooses per window.
    min_history : int or None
        Before this many pushes, ``interval`` returns the ``unvisited`` interval around the
        mean of the values so far (0 before any push). None: min(10, window).
    unvisited : "inf", "value" or float >= 0
        Half-width of that interval: "inf" (default, (-inf, +inf): nothing is known yet),
        "value" (zero width) or c (+-c).
    rng : None, int, SeedSequence or numpy.random.Generator
        Run r's resampling plans come from its own stream, spawned from ``rng`` (child r is
        the same whatever R is, and a trace with ``n_runs=None`` is run 0 of any R).

    Notes
    -----
    Each ``interval`` call draws one fresh plan per run (Algorithm 1 resamples at every
    query), shared by that run's K windows: each interval is a valid moving-block-bootstrap
    interval, but the K intervals of one run and call are not independent of each other.
    Memory is R K w float64.

    Examples
    --------
    >>> import numpy as np
    >>> from rlci.stats import ValueTrace
    >>> trace = ValueTrace(window=50, n_queries=2, rng=0)
    >>> noise = np.random.default_rng(1).standard_normal((60, 2))
    >>> for q_t in 1.0 + noise:  # estimates of two Q(s, a) values over 60 steps
    ...     trace.push(q_t)
    >>> ci = trace.interval()
    >>> ci.low.shape, bool((ci.low < ci.high).all())
    ((2,), True)
    """

    def __init__(
        self,
        window: int,
        n_queries: int,
        *,
        n_runs: int | None = None,
        alpha: float = 0.05,
        block_length: int | Literal["auto"] | None = None,
        n_resamples: int = 1000,
        method: TraceMethod = "basic",
        min_history: int | None = None,
        unvisited: float | Literal["inf", "value"] = "inf",
        rng: RNGLike = None,
    ) -> None:
        self.window = check_int(window, "window", minimum=2)
        self.n_queries = check_int(n_queries, "n_queries", minimum=1)
        self.n_runs = None if n_runs is None else check_int(n_runs, "n_runs", minimum=1)
        self.alpha = check_probability(alpha, "alpha", open_ends=True)
        self.method = check_choice(method, "method", TRACE_METHODS)
        self.n_resamples = check_int(n_resamples, "n_resamples", minimum=min_resamples(self.alpha))
        self.min_history = (
            min(_DEFAULT_MIN_HISTORY, self.window)
            if min_history is None
            else check_int(min_history, "min_history", minimum=2, maximum=self.window)
        )
        self.block_length = _block_length_iv(block_length, self.min_history)
        self.half_width = _unvisited_iv(unvisited)
        runs = 1 if self.n_runs is None else self.n_runs
        self._generators = run_generators(rng, runs)
        self._buffer = np.zeros((runs, self.n_queries, self.window))
        self._pushes = 0

    @property
    def n_pushes(self) -> int:
        """How many steps have been pushed."""
        return self._pushes

    @property
    def n_samples(self) -> int:
        """n = min(pushes, window), the current window length."""
        return min(self._pushes, self.window)

    @property
    def _shape(self) -> tuple[int, ...]:
        """The shape of one push and of an interval: (K,) or (R, K)."""
        if self.n_runs is None:
            return (self.n_queries,)
        return (self.n_runs, self.n_queries)

    def push(self, q: npt.ArrayLike) -> None:
        """Append this step's estimates q, shape (K,) or (R, K), overwriting the oldest."""
        values = check_samples(q, "q", min_length=0)
        if values.shape != self._shape:
            raise ValueError(
                f"q must have shape {self._shape} (n_runs, n_queries as constructed); "
                f"got {values.shape}"
            )
        self._buffer[:, :, self._pushes % self.window] = values.reshape(-1, self.n_queries)
        self._pushes += 1

    def values(self) -> FloatArray:
        """The window in time order, oldest first: shape (K, n) or (R, K, n), a copy."""
        n = self.n_samples
        if self._pushes <= self.window:
            ordered = self._buffer[..., :n]
        else:
            ordered = self._buffer[..., (self._pushes + np.arange(self.window)) % self.window]
        # C order whatever the indexing gave: reductions then sum in the same order as for
        # the same window built by the caller, so intervals are bitwise reproducible.
        return np.ascontiguousarray(ordered).reshape(*self._shape, n)

    def interval(self) -> Interval:
        """Algorithm 1's interval on each query's window mean: shape (K,) or (R, K)."""
        if self.n_samples < self.min_history:
            # No wrap-around yet (min_history <= window): the first n slots, 0 before a push.
            filled = self._buffer[..., : self.n_samples]
            center = filled.mean(axis=-1) if self._pushes else np.zeros(filled.shape[:2])
            return self._shaped(center - self.half_width, center + self.half_width, center)
        windows = self.values().reshape(-1, self.n_queries, self.n_samples)
        parts = [
            self._run_interval(rows, g) for rows, g in zip(windows, self._generators, strict=True)
        ]
        low, high, center = (np.stack(arrays) for arrays in zip(*parts, strict=True))
        return self._shaped(low, high, center)

    def upper(self) -> FloatArray:
        """Upper bounds: ``interval().high``, Algorithm 1's GetUpperConfidence."""
        return self.interval().high

    def _run_interval(
        self, rows: FloatArray, rng: np.random.Generator
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """low, high, center of one run's K windows, with one plan from that run's stream."""
        if self.method == "normal":
            ci = normal_interval(rows, alpha=self.alpha)
        else:
            # An online bound may be infinite (a degenerate studentized window): the
            # estimator reports it, as the other online estimators do, rather than stop.
            ci = bootstrap_interval_unbounded(
                rows,
                alpha=self.alpha,
                block_length=self.block_length,
                n_resamples=self.n_resamples,
                method=self.method,  # type: ignore[arg-type]
                rng=rng,
            )
        return ci.low, ci.high, ci.center

    def _shaped(self, low: FloatArray, high: FloatArray, center: FloatArray) -> Interval:
        """An Interval with the push shape, (K,) or (R, K)."""
        shape = self._shape
        return Interval(low.reshape(shape), high.reshape(shape), center.reshape(shape))
