"""Online intervals on any stream of value estimates (White & White, section 4.1).

Section 4.1's interval is on the mean of the last w values Q_t(s, a) of a learning agent's
estimate, whatever produced them. :class:`ValueTrace` takes those values directly: an agent
rlci did not build (a neural network, a library's linear model) pushes its current
estimates Q_t(s_k, a_k) for K fixed query points each step, and gets Algorithm 1's interval
for all K at once, with R independent runs on a leading axis as in the other estimators.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import numpy.typing as npt

from rlci._typing import FloatArray, RNGLike
from rlci._validation import DEFAULT_ALPHA, check_int, check_samples, is_int, show
from rlci.stats._interval import Interval, bootstrap_interval_unbounded, normal_interval
from rlci.stats._methods import ONLINE_METHODS, PAPER_METHOD, OnlineMethod
from rlci.stats._online import run_generators
from rlci.stats._settings import IntervalSettings

TRACE_METHODS: tuple[str, ...] = ONLINE_METHODS
"""Methods of :class:`ValueTrace` (:data:`rlci.stats.INTERVAL_METHODS` with ``online``)."""

DEFAULT_MIN_HISTORY = 10
"""Two blocks of the paper's l = 5 at w = 100: enough values for a block bootstrap."""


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
    alpha, confidence_level, n_resamples, method
        As in :func:`rlci.stats.bootstrap_interval` (``confidence_level``: instead of
        ``alpha``, see :class:`IntervalSettings`); ``n_resamples=None`` is the ideal
        bootstrap (no plans; ``rng`` is then not used); ``method`` may also be "normal"
        (the iid normal interval, :func:`rlci.stats.normal_interval`).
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

    Attributes
    ----------
    settings : IntervalSettings
        The validated interval settings (:meth:`from_settings` takes them as they are).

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
        alpha: float = DEFAULT_ALPHA,
        confidence_level: float | None = None,
        block_length: int | Literal["auto"] | None = None,
        n_resamples: int | None = 1000,
        method: OnlineMethod = PAPER_METHOD,
        min_history: int | None = None,
        unvisited: float | Literal["inf", "value"] = "inf",
        rng: RNGLike = None,
    ) -> None:
        if min_history is None:  # a window shorter than the default is its own minimum
            min_history = min(DEFAULT_MIN_HISTORY, window) if is_int(window) else 2
        settings = IntervalSettings(
            method=method, window=window, n_resamples=n_resamples, block_length=block_length,
            min_history=min_history, unvisited=unvisited, alpha=alpha,
            confidence_level=confidence_level,
        )  # fmt: skip
        self._start(n_queries, settings, n_runs, rng)

    @classmethod
    def from_settings(
        cls,
        n_queries: int,
        settings: IntervalSettings,
        *,
        n_runs: int | None = None,
        rng: RNGLike = None,
    ) -> ValueTrace:
        """The trace of K = ``n_queries`` values with the interval ``settings`` (an
        :class:`IntervalSettings`; its ``window`` is w); the rest as for the constructor."""
        trace = cls.__new__(cls)
        trace._start(n_queries, settings, n_runs, rng)
        return trace

    def _start(
        self, n_queries: int, settings: IntervalSettings, n_runs: int | None, rng: RNGLike
    ) -> None:
        """Validate the trace's own arguments and set up its (empty) buffer."""
        if not isinstance(settings, IntervalSettings):
            raise TypeError(f"settings must be an IntervalSettings; got {show(settings)}")
        self.settings = settings
        self.n_queries = check_int(n_queries, "n_queries", minimum=1)
        self.n_runs = None if n_runs is None else check_int(n_runs, "n_runs", minimum=1)
        runs = 1 if self.n_runs is None else self.n_runs
        self._generators = run_generators(rng, runs)
        self._buffer = np.zeros((runs, self.n_queries, self.window))
        self._pushes = 0

    @property
    def window(self) -> int:
        """w, the number of most recent values kept per query."""
        return self.settings.window

    @property
    def min_history(self) -> int:
        """Pushes before a computed interval."""
        return self.settings.min_history

    @property
    def half_width(self) -> float:
        """Half-width of the interval before ``min_history`` pushes."""
        return self.settings.half_width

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
        s = self.settings
        if not s.record.bootstrap:
            ci = normal_interval(rows, alpha=s.alpha)
        else:
            # An online bound may be infinite (a degenerate studentized window): the
            # estimator reports it, as the other online estimators do, rather than stop.
            ci = bootstrap_interval_unbounded(
                rows,
                alpha=s.alpha,
                block_length=s.block_length,
                n_resamples=s.n_resamples,
                method=s.method,  # type: ignore[arg-type]
                rng=rng,
            )
        return ci.low, ci.high, ci.center

    def _shaped(self, low: FloatArray, high: FloatArray, center: FloatArray) -> Interval:
        """An Interval with the push shape, (K,) or (R, K)."""
        shape = self._shape
        return Interval(low.reshape(shape), high.reshape(shape), center.reshape(shape))
