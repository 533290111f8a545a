"""The global-window estimator of section 4.1: intervals on Q(s, a) = f(theta, s, a).

The window holds the last w parameter vectors; Q is theta . phi(s, a) for features phi,
or any callable f(theta, s, a) (:mod:`rlci.stats._value_function`).
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from rlci._typing import FloatArray
from rlci._validation import DEFAULT_ALPHA, check_bool, check_samples, show
from rlci.stats._core import plus_offset, power_of_two_scale, times_scale, window_mean
from rlci.stats._interval import Interval
from rlci.stats._methods import PAPER_METHOD, OnlineMethod
from rlci.stats._online import (
    PlanCache,
    RunRNGs,
    estimator_settings,
    run_generators,
    windows_intervals,
)
from rlci.stats._settings import IntervalSettings, Unvisited
from rlci.stats._value_function import ValueFunction, queries_iv, value_windows


class GlobalWindowEstimator:
    """Intervals on Q(s, a) = f(theta, s, a) from the last ``window`` weight vectors (4.1).

    A ring buffer holds the last w weight vectors of each run; ``push`` writes one (O(d), no
    copying of the window). For feature vectors phi (R, K, d), the windows of Q values are
    ``phi @ buffer`` in time order (R, K, n) and each run's K windows get one bootstrap call
    with that run's plan: ``interval(phi)`` is Algorithm 1 for every (run, query) at once.
    For a non-linear value function, ``interval(f, states, actions)`` evaluates a callable
    f(theta, s, a) on every theta of the window instead (section 4.1's f(theta_t, s, a);
    theta is the flat parameter vector, d = ``n_weights`` values).

    Parameters
    ----------
    n_runs, n_weights : int
        R independent runs and d weights per run.
    window : int
        w, the number of most recent weight vectors kept (the paper's window, 100).
    alpha, confidence_level, block_length, n_resamples, method
        As in :func:`rlci.stats.bootstrap_interval` (``confidence_level``: instead of
        ``alpha``, see :class:`IntervalSettings`); ``method`` may also be "normal" (the
        iid normal interval); ``n_resamples=None`` is the ideal bootstrap (no plans).
        ``block_length`` None applies the paper's rule to the current window length
        n = min(pushes, w); an int must be in [1, min_history // 2].
    min_history : int
        Before this many pushes, a query returns the ``unvisited`` interval around the mean
        of the Q values so far (0 before any push). Default 10 (two blocks of the paper's
        l = 5 at w = 100, and enough values for a block bootstrap to mean something).
    unvisited : "inf", "value" or float >= 0
        Half-width of that interval: "inf" (default) gives (-inf, +inf), maximally
        uncertain, so a UCB policy tries it; "value" gives zero width; c gives +-c.
    plan_refresh : int
        A run's full-window plan is reused for this many query calls before it is redrawn
        (default 1: a fresh plan every call, as in Algorithm 1).
    rng : None, int, SeedSequence, Generator or sequence of R Generators
        Per-run streams are spawned from a seed (child r is the same whatever R is), or given.

    Notes
    -----
    Memory: the buffer is R * w * d float64 (8 R w d bytes: 30 runs, w = 100, d = 1000 is
    24 MB), plus one count matrix of B * (w - l + 1) float64 per run while a plan is cached.
    """

    def __init__(
        self,
        n_runs: int,
        n_weights: int,
        *,
        window: int = 100,
        alpha: float = DEFAULT_ALPHA,
        confidence_level: float | None = None,
        block_length: int | Literal["auto"] | None = None,
        n_resamples: int | None = 1000,
        method: OnlineMethod = PAPER_METHOD,
        min_history: int = 10,
        unvisited: Unvisited = "inf",
        plan_refresh: int = 1,
        rng: RunRNGs = None,
    ) -> None:
        interval = IntervalSettings(
            method=method, window=window, n_resamples=n_resamples, block_length=block_length,
            min_history=min_history, unvisited=unvisited, alpha=alpha,
            confidence_level=confidence_level,
        )  # fmt: skip
        self._start(n_runs, n_weights, interval, plan_refresh, rng)

    @classmethod
    def from_settings(
        cls,
        n_runs: int,
        n_weights: int,
        settings: IntervalSettings,
        *,
        plan_refresh: int = 1,
        rng: RunRNGs = None,
    ) -> GlobalWindowEstimator:
        """The estimator of the interval ``settings`` (an :class:`IntervalSettings`, e.g. a
        UCB policy's ``interval``); the other arguments as for the constructor."""
        estimator = cls.__new__(cls)
        estimator._start(n_runs, n_weights, settings, plan_refresh, rng)
        return estimator

    def _start(
        self,
        n_runs: int,
        n_weights: int,
        interval: IntervalSettings,
        plan_refresh: int,
        rng: RunRNGs,
    ) -> None:
        """Validate the estimator's own arguments and set up its (empty) window."""
        self.settings = estimator_settings(n_runs, n_weights, interval, plan_refresh)
        s = self.settings
        self._buffer = np.zeros((s.n_runs, s.window, s.n_weights))
        self._pushes = 0
        self._calls = 0
        self._plans = PlanCache(run_generators(rng, s.n_runs), s)

    def state(self) -> dict[str, Any]:
        """The estimator's state: the window of weight vectors, counters, plans, streams
        (arrays and plain values, for :meth:`set_state` into an estimator of the same
        settings; queries then continue bit for bit)."""
        return {
            "buffer": self._buffer.copy(),
            "pushes": self._pushes,
            "calls": self._calls,
            "plans": self._plans.state(),
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`state` of an estimator with the same settings."""
        buffer = np.asarray(state["buffer"], dtype=np.float64)
        if buffer.shape != self._buffer.shape:
            raise ValueError(
                f"state holds a window of shape {buffer.shape}; this estimator's is "
                f"{self._buffer.shape}"
            )
        self._buffer[...] = buffer
        self._pushes = int(state["pushes"])
        self._calls = int(state["calls"])
        self._plans.set_state(state["plans"])

    @property
    def n_samples(self) -> int:
        """n = min(pushes, window), the current window length."""
        return min(self._pushes, self.settings.window)

    def push(self, theta: npt.ArrayLike) -> None:
        """Append the weight vectors theta (R, d) of this step, overwriting the oldest."""
        s = self.settings
        if np.iscomplexobj(theta):  # float64 conversion would drop the imaginary parts
            raise TypeError(f"theta must be real weights; got {np.asarray(theta).dtype} values")
        array = np.asarray(theta, dtype=np.float64)
        if array.shape != (s.n_runs, s.n_weights):
            raise ValueError(
                f"theta must have shape (n_runs, n_weights)=({s.n_runs}, {s.n_weights}); "
                f"got {array.shape}"
            )
        if not np.isfinite(array).all():
            raise ValueError("theta must be finite; got non-finite weights (a diverged run?)")
        self._buffer[:, self._pushes % s.window, :] = array
        self._pushes += 1

    def _thetas(self) -> FloatArray:
        """The window of weight vectors (R, n, d) in time order, oldest first, read-only."""
        s = self.settings
        if self._pushes <= s.window:
            ordered: FloatArray = self._buffer[:, : self.n_samples].copy()
        else:
            ordered = self._buffer[:, (self._pushes + np.arange(s.window)) % s.window]
        ordered.flags.writeable = False  # f gets views of it: a stray write must not stick
        return ordered

    def _windows(self, phi: FloatArray) -> tuple[FloatArray, FloatArray | None]:
        """Q windows (R, K, n) in time order (phi @ buffer, oldest sample first), and None.

        Where a product theta . phi overflows, the windows of every run are computed from
        phi and theta divided by powers of two near their largest magnitudes, and the second
        value is the (2, R, 1) pair of those scales: Q = window * scale[0] * scale[1].
        """
        with np.errstate(over="ignore", invalid="ignore"):
            values = np.matmul(phi, self._buffer.transpose(0, 2, 1))  # (R, K, w), ring order
        scales = None
        if not np.isfinite(values).all():
            phi_scale = power_of_two_scale(np.abs(phi).max(axis=(1, 2)))[:, None, None]
            theta_scale = power_of_two_scale(np.abs(self._buffer).max(axis=(1, 2)))[:, None, None]
            values = np.matmul(phi / phi_scale, (self._buffer / theta_scale).transpose(0, 2, 1))
            scales = np.stack([phi_scale[:, :, 0], theta_scale[:, :, 0]])
        if self._pushes <= self.settings.window:
            return values[..., : self.n_samples], scales
        order = (self._pushes + np.arange(self.settings.window)) % self.settings.window
        return values[..., order], scales

    def _phi_iv(self, phi: npt.ArrayLike) -> FloatArray:
        """phi as a finite float64 array (n_runs, K, n_weights)."""
        s = self.settings
        try:
            array = check_samples(phi, "phi", min_length=0)
        except TypeError:
            raise TypeError(
                "phi must be features of shape (n_runs, K, n_weights) or a callable "
                f"f(theta, s, a) -> Q; got {type(phi).__name__} {show(phi)}"
            ) from None
        if array.ndim != 3 or array.shape[0] != s.n_runs or array.shape[2] != s.n_weights:
            raise ValueError(
                f"phi must have shape (n_runs={s.n_runs}, K, n_weights={s.n_weights}); "
                f"got {array.shape}"
            )
        return array

    def _query_windows(
        self, phi: npt.ArrayLike | ValueFunction, states: object, actions: object, vectorized: bool
    ) -> tuple[int, FloatArray | None, FloatArray | None]:
        """K, the Q windows (R, K, n) of one query (None before the first push) and their
        scales (None: the windows are Q values; see :meth:`_windows`)."""
        if callable(phi):
            state_runs, action_runs = queries_iv(states, actions, self.settings.n_runs)
            vectorized = check_bool(vectorized, "vectorized")
            if self._pushes == 0:
                return len(state_runs[0]), None, None
            windows = value_windows(
                phi, self._thetas(), state_runs, action_runs, vectorized=vectorized
            )
            return len(state_runs[0]), windows, None
        if states is not None or actions is not None:
            raise TypeError(
                "states and actions are only for a callable f(theta, s, a); with features "
                "phi (n_runs, K, n_weights) the queries are in phi"
            )
        phi_ = self._phi_iv(phi)
        if self._pushes == 0:
            return phi_.shape[1], None, None
        return phi_.shape[1], *self._windows(phi_)

    def interval(
        self,
        phi: npt.ArrayLike | ValueFunction,
        states: object = None,
        actions: object = None,
        *,
        vectorized: bool = False,
    ) -> Interval:
        """Interval on the window mean of Q for each run and query, shape (R, K).

        Parameters
        ----------
        phi : array_like (n_runs, K, n_weights) or callable
            Features phi(s, a) of K queries per run, for the linear Q = theta . phi; or a
            callable ``f(theta, s, a) -> Q`` for any value function of the flat parameter
            vector theta (section 4.1's f(theta_t, s, a)): the interval is then on the mean
            of f(theta_t, s_k, a_k) over the window's theta_t.
        states, actions : sequences of n_runs sequences of K queries
            With a callable only: run r's k-th query is (``states[r][k]``,
            ``actions[r][k]``), passed to f as they are (arrays of shape (R, K, ...) work).
        vectorized : bool
            With a callable only: True if ``f(thetas, s, a)`` takes the window's n
            parameter vectors stacked as (n, d) and returns their n values (one call per
            run and query instead of one per theta; a numpy network evaluates them as one
            batch). The thetas given to f are read-only views.

        Returns
        -------
        Interval
            Of shape (n_runs, K).

        Raises
        ------
        TypeError
            ``phi`` neither numeric nor callable; queries without a callable or a callable
            without queries; f returning anything but a real number (or n of them).
        ValueError
            Shapes that do not match; non-finite features or values of f.
        """
        s = self.settings
        k, windows, scales = self._query_windows(phi, states, actions, vectorized)
        self._calls += 1
        if windows is None or k == 0:
            return self._unvisited(np.zeros((s.n_runs, k)))
        if self.n_samples < s.min_history:
            return self._unvisited(_unscaled(window_mean(windows), scales))
        runs = np.repeat(np.arange(s.n_runs), k)
        low, high, center = (
            _unscaled(bound.reshape(s.n_runs, k), scales)
            for bound in windows_intervals(
                windows.reshape(s.n_runs * k, -1), runs, s, self._plans, self._calls
            )
        )
        return Interval(low, high, center)

    def _unvisited(self, center: FloatArray) -> Interval:
        """The ``unvisited`` interval around ``center`` (too little history, or no query)."""
        half = self.settings.half_width
        return Interval(plus_offset(center, -half), plus_offset(center, half), center)

    def upper(
        self,
        phi: npt.ArrayLike | ValueFunction,
        states: object = None,
        actions: object = None,
        *,
        vectorized: bool = False,
    ) -> FloatArray:
        """Upper bounds (R, K): ``interval(...).high``, Algorithm 1's GetUpperConfidence."""
        return self.interval(phi, states, actions, vectorized=vectorized).high


def _unscaled(values: FloatArray, scales: FloatArray | None) -> FloatArray:
    """Values (R, K) of scaled windows back in Q units (clamped to the float range)."""
    if scales is None:
        return values
    return times_scale(times_scale(values, scales[0]), scales[1])
