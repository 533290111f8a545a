"""How :class:`~rlci.stats._sparse_weights.SparseWeightEstimator` computes its cached bounds.

Holds :class:`CachedBounds`, the estimator's base class with the methods that fill its
cache of per-(run, weight) bounds from the weights' histories: short histories get the
fixed ``+- half_width`` interval, ``normal`` its closed form over histories of mixed
lengths, the bootstrap methods the general, fused or ideal bootstrap grouped by history
length, and weights bootstrapped less than ``width_refresh`` changes ago are re-centred
on their history's mean keeping their width. The estimator's public API, its state and
its recording and query logic stay in :mod:`rlci.stats._sparse_weights`.

Two implementations: :meth:`CachedBounds._compute_keys` runs the compiled kernels of
:mod:`rlci.stats._sparse_bounds_kernels` (the paper's setting and "normal"; the ideal bootstrap
with :mod:`rlci.stats._sparse_ideal_kernel` where the build has it; see
:class:`QueryKernel`), :meth:`CachedBounds._compute` the numpy path (every setting).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np
import numpy.typing as npt

from rlci._typing import BoolArray, FloatArray, IntArray
from rlci.stats import _sparse_ideal_kernel as ideal_kernel
from rlci.stats._block_length import paper_block_length
from rlci.stats._core import plus_offset, power_of_two_scale, times_scale, window_mean
from rlci.stats._histories import Histories
from rlci.stats._online import (
    PlanCache,
    Settings,
    stacked_windows_intervals,
    windows_intervals,
)
from rlci.stats._quantile import quantile_rule
from rlci.stats._resample import GATHER_MAX_ROWS
from rlci.stats._sparse_bounds_kernels import compute_bounds
from rlci.stats._sparse_common import BASIC, NORMAL_METHOD, PERCENTILE
from rlci.stats._sparse_dirty_kernels import classify_dirty
from rlci.stats._sparse_fused import FusedBootstrap, fused_intervals
from rlci.stats._sparse_ideal import ideal_history_intervals

SPARE = 3.0
"""Expected candidates of the selection per order statistic needed (normal-looking sums)."""

WindowsPath = Callable[
    [FloatArray, IntArray, Settings, PlanCache, IntArray],
    tuple[FloatArray, FloatArray, FloatArray],
]
"""A numpy path from windows (K, n) of sorted runs to low, high, center."""


@dataclass(frozen=True, eq=False)
class QueryKernel:
    """Constants of the compiled query path (:func:`compute_bounds`).

    It serves "normal" and, for "basic" and "percentile", the fused setting (the history
    grid, a fixed block-length rule, B resamples, float64 products): the paper's.
    """

    grid: IntArray
    block_lengths: IntArray
    scales: FloatArray
    picks: npt.NDArray[np.int32]
    pick_offsets: IntArray
    n_resamples: int
    lower_index: int
    lower_weight: float
    upper_index: int
    upper_weight: float
    method: int
    z: float
    z_low: float = 0.0
    z_high: float = 0.0
    ideal: bool = False

    @classmethod
    def _ideal(cls, s: Settings, z: float) -> QueryKernel | None:
        """The ideal bootstrap's constants (no plans), where this build compiles it.

        Without :mod:`rlci.stats._ideal_kernels` (and for "auto" block lengths) the numpy
        path serves. Under ``partial="exact"`` every length is its own grid length.
        """
        if not ideal_kernel.AVAILABLE or s.block_length == "auto":
            return None
        lengths = s.history_grid or tuple(range(s.min_history, s.window + 1))
        grid = np.asarray(lengths, dtype=np.int64)
        blocks = np.asarray(
            [paper_block_length(n) if s.block_length is None else s.block_length for n in lengths],
            dtype=np.int64,
        )
        method = BASIC if s.method == "basic" else PERCENTILE
        none = np.zeros(1, dtype=np.int64)
        return cls(
            grid, blocks, np.ones(grid.size), np.zeros(1, np.int32), none, 2, 0, 0.0, 0, 0.0,
            method, z, ideal=True,
        )  # fmt: skip

    @classmethod
    def for_settings(
        cls,
        s: Settings,
        fused: FusedBootstrap | None,
        plans: PlanCache,
        dtype: type[np.floating],
    ) -> QueryKernel | None:
        """The kernel's constants, or None where the numpy path serves (see the Notes of
        :class:`~rlci.stats.SparseWeightEstimator`)."""
        z = NormalDist().inv_cdf(1.0 - s.alpha / 2.0)
        if s.method == "normal":
            none = np.zeros(1, dtype=np.int64)
            grid = np.array([s.min_history], dtype=np.int64)
            return cls(
                grid, none, np.ones(1), np.zeros(1, np.int32), none, 2, 0, 0.0, 0, 0.0,
                NORMAL_METHOD, z,
            )  # fmt: skip
        if s.n_resamples is None:
            return cls._ideal(s, z)
        if fused is None or dtype is not np.float64:
            return None
        grid = fused.grid.astype(np.int64)
        blocks = fused.block_lengths.astype(np.int64)
        picks, offsets = plans.keep_picks(
            [(int(n), int(b)) for n, b in zip(grid, blocks, strict=True)]
        )
        rule = quantile_rule(s.n_resamples, s.alpha)
        method = BASIC if s.method == "basic" else PERCENTILE
        # selection thresholds: normal quantiles with about three times the needed values
        # beyond (fewer, and the selection does not start over on all B: see
        # rlci.stats._sparse_resample_kernels.order_statistics)
        b = s.n_resamples
        z_low = -NormalDist().inv_cdf(min(0.5, SPARE * (rule.lower_index + 2) / b))
        z_high = -NormalDist().inv_cdf(min(0.5, SPARE * (b - rule.upper_index) / b))
        return cls(
            grid, blocks, fused.scales, picks, offsets, b, rule.lower_index,
            rule.lower_weight, rule.upper_index, rule.upper_weight, method, z, z_low, z_high,
        )  # fmt: skip


class CachedBounds:
    """The bound computations of the sparse-weight estimator, over the cache it owns.

    A base class only: :class:`~rlci.stats._sparse_weights.SparseWeightEstimator` sets
    every attribute declared here in its ``__init__``.
    """

    settings: Settings
    _width_refresh: int
    _pool: Histories
    _low: FloatArray
    _high: FloatArray
    _center: FloatArray
    _fresh: BoolArray
    _calls: npt.NDArray[np.int64]
    _plans: PlanCache
    _fused: FusedBootstrap | None
    _query: QueryKernel | None

    def _compute_keys(self, keys: IntArray, need_low: bool = True) -> None:
        """Bounds of distinct sorted flat keys into the cache, by the compiled kernels.

        One kernel pass classifies the keys and lists the (run, grid length) plans they
        need; Python then draws the due plans in ascending grid length (each run's draws
        in the order of the numpy path), or bootstraps a grid length of few rows with
        single-use plans by the numpy path at its turn; the bounds kernel computes the
        rest, and the rare windows it leaves (extreme magnitudes) take the numpy path
        (:func:`~rlci.stats._online.stacked_windows_intervals`, whose plans are then drawn).
        """
        s, q, pool = self.settings, self._query, self._pool
        assert q is not None
        classes, need, sizes = classify_dirty(
            keys, s.n_weights, pool.slot, pool.filled, pool.since, self._low, s.window,
            s.min_history, q.grid, self._width_refresh, q.method == NORMAL_METHOD,
            need_low and s.n_resamples is None, s.n_runs,
        )  # fmt: skip
        # the ideal bootstrap's windows are left to its own kernel (below): skip them all
        skip = np.full(q.grid.size, q.ideal, dtype=np.bool_)
        if q.method != NORMAL_METHOD and not q.ideal:
            for g in np.flatnonzero(sizes).tolist():  # ascending grid length
                length = int(q.grid[g])
                if s.plan_refresh == 1 and sizes[g] <= GATHER_MAX_ROWS * s.n_runs:
                    skip[g] = True  # single-use plans for a few rows: gathered, in numpy
                    self._general(keys[classes == g], length, windows_intervals)
                else:
                    runs = np.flatnonzero(need[g])
                    self._plans.stacked(runs, length, int(q.block_lengths[g]), self._calls)
        left = compute_bounds(
            keys, classes, skip, s.n_weights, pool.history, pool.filled, pool.slot,
            pool.current, pool.since, self._fresh, self._low, self._high, self._center,
            q.grid, q.block_lengths, q.scales, q.picks, q.pick_offsets, q.n_resamples,
            q.lower_index, q.lower_weight, q.upper_index, q.upper_weight, q.method,
            s.half_width, q.z, q.z_low, q.z_high,
        )  # fmt: skip
        if q.ideal:
            ideal_kernel.ideal_bounds(
                keys, classes, pool.history, pool.filled, pool.slot, pool.since, self._fresh,
                self._low, self._high, self._center, q.grid, q.block_lengths, s.alpha,
                q.method, need_low,
            )  # fmt: skip
        if left.size:  # windows that need a power-of-two rescaling; their plans are drawn
            grid_index = classes[left]
            for g in np.unique(grid_index).tolist():
                self._general(
                    keys[left[grid_index == g]], int(q.grid[g]), stacked_windows_intervals
                )

    def _general(self, keys: IntArray, length: int, path: WindowsPath) -> None:
        """Bootstrap the last ``length`` values of the histories of ``keys`` by ``path``."""
        s = self.settings
        runs, weights = keys // s.n_weights, keys % s.n_weights
        slots, filled = self._pool.filled_of(runs, weights)
        windows = self._pool.windows(slots, filled, length)
        low, high, center = path(windows, runs, s, self._plans, self._calls)
        self._low[runs, weights] = low
        self._high[runs, weights] = high
        self._center[runs, weights] = center
        self._pool.since[runs, weights] = 0
        self._fresh[runs, weights] = True

    def _compute(self, runs: IntArray, weights: IntArray, need_low: bool = True) -> None:
        """Bounds of the given distinct (run, weight) pairs into the cache."""
        s = self.settings
        slots, filled = self._pool.filled_of(runs, weights)
        short = np.minimum(filled, s.window) < s.min_history
        if short.any():
            value = self._pool.current[runs[short], weights[short]]
            self._low[runs[short], weights[short]] = plus_offset(value, -s.half_width)
            self._high[runs[short], weights[short]] = plus_offset(value, s.half_width)
            self._center[runs[short], weights[short]] = value
        if s.method == "normal":  # closed form: all history lengths at once, no grid
            enough = ~short
            if enough.any():
                self._normal(runs[enough], weights[enough], slots[enough], filled[enough])
            self._fresh[runs, weights] = True
            return
        # only weights bootstrapped before (since < width_refresh) can be re-centred, and
        # only if their whole interval is known when it is needed
        recentre = ~short & (self._pool.since[runs, weights] < self._width_refresh)
        if need_low and s.n_resamples is None:
            recentre &= ~np.isnan(self._low[runs, weights])
        full = ~short & ~recentre
        bootstrap = self._bootstrap if self._fused is None else self._bootstrap_fused
        if s.n_resamples is None:
            bootstrap = functools.partial(self._bootstrap_ideal, need_low=need_low)
        for mask, update in ((recentre, self._recentre), (full, bootstrap)):
            if mask.any():
                update(runs[mask], weights[mask], slots[mask], filled[mask])
        self._fresh[runs, weights] = True

    def _normal(self, runs: IntArray, weights: IntArray, slots: IntArray, filled: IntArray) -> None:
        """iid normal intervals of whole histories of mixed lengths, in one masked pass.

        Each history is divided by a power of two near its largest magnitude first (exact),
        so that its sum and squares neither overflow nor underflow.
        """
        s = self.settings
        n = np.minimum(filled, s.window)
        history = self._pool.history[slots]  # (K, w) ring rows; the unused tail of a row is 0
        scale = power_of_two_scale(np.abs(history).max(axis=-1))
        history /= scale[:, None]
        used = np.arange(s.window)[None, :] < n[:, None]  # ring slots written so far
        mean = history.sum(axis=-1) / n  # unused slots hold 0 until the ring wraps
        deviations = np.where(used, history - mean[:, None], 0.0)
        sd = np.sqrt(np.einsum("ij,ij->i", deviations, deviations) / (n - 1))
        half = NormalDist().inv_cdf(1.0 - s.alpha / 2.0) * sd / np.sqrt(n)
        self._low[runs, weights] = times_scale(mean - half, scale)
        self._high[runs, weights] = times_scale(mean + half, scale)
        self._center[runs, weights] = mean * scale

    def _used_lengths(self, filled: IntArray) -> IntArray:
        """The history length bootstrapped: min(changes, w), floored to the grid if any."""
        s = self.settings
        n = np.minimum(filled, s.window)
        if s.history_grid is not None:  # the longest grid length that fits each history
            grid = np.asarray(s.history_grid)
            n = grid[np.searchsorted(grid, n, side="right") - 1]
        return n

    def _bootstrap(
        self, runs: IntArray, weights: IntArray, slots: IntArray, filled: IntArray
    ) -> None:
        """Bounds from histories, grouped by history length (ascending, reproducible)."""
        s = self.settings
        n = self._used_lengths(filled)
        for length in np.unique(n):
            group = n == length
            windows = self._pool.windows(slots[group], filled[group], int(length))
            g_runs, g_weights = runs[group], weights[group]
            low, high, center = windows_intervals(windows, g_runs, s, self._plans, self._calls)
            self._low[g_runs, g_weights] = low
            self._high[g_runs, g_weights] = high
            self._center[g_runs, g_weights] = center
        self._pool.since[runs, weights] = 0

    def _bootstrap_fused(
        self, runs: IntArray, weights: IntArray, slots: IntArray, filled: IntArray
    ) -> None:
        """:meth:`_bootstrap` for basic/percentile on the grid, with one selection for all."""
        assert self._fused is not None

        def windows(entries: IntArray, length: int) -> FloatArray:
            return self._pool.windows(slots[entries], filled[entries], length)

        n = np.minimum(filled, self.settings.window)
        low, high, center = fused_intervals(
            self._fused, self.settings, self._plans, self._calls, runs, n, windows
        )
        self._low[runs, weights] = low
        self._high[runs, weights] = high
        self._center[runs, weights] = center
        self._pool.since[runs, weights] = 0

    def _bootstrap_ideal(
        self,
        runs: IntArray,
        weights: IntArray,
        slots: IntArray,
        filled: IntArray,
        need_low: bool = True,
    ) -> None:
        """The ideal bootstrap of histories of every length, all runs, in one pass
        (without ``need_low``, only the upper bounds: ``low`` is left NaN)."""
        low, high, center = ideal_history_intervals(
            self._pool, slots, filled, self._used_lengths(filled), self.settings, need_low
        )
        self._low[runs, weights] = low
        self._high[runs, weights] = high
        self._center[runs, weights] = center
        self._pool.since[runs, weights] = 0

    def _recentre(
        self, runs: IntArray, weights: IntArray, slots: IntArray, filled: IntArray
    ) -> None:
        """Move the last bootstrapped interval with the history's mean, keeping its width."""
        n = self._used_lengths(filled)
        for length in np.unique(n):
            group = n == length
            g_runs, g_weights = runs[group], weights[group]
            center = window_mean(self._pool.windows(slots[group], filled[group], int(length)))
            old = (self._low[g_runs, g_weights], self._high[g_runs, g_weights])
            self._low[g_runs, g_weights], self._high[g_runs, g_weights] = _moved(
                old, self._center[g_runs, g_weights], center
            )
            self._center[g_runs, g_weights] = center


def _moved(
    bounds: tuple[FloatArray, FloatArray], old_center: FloatArray, center: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Bounds shifted by center - old_center; where that overflows, by quarters (clamped)."""
    with np.errstate(over="ignore", invalid="ignore"):
        shift = center - old_center
        moved = (bounds[0] + shift, bounds[1] + shift)
    result = []
    for before, after in zip(bounds, moved, strict=True):
        bad = ~np.isfinite(after) & np.isfinite(before)
        if bad.any():
            quarter = center[bad] / 4.0 + (before[bad] / 4.0 - old_center[bad] / 4.0)
            after[bad] = times_scale(quarter, np.full(quarter.shape, 4.0))
        result.append(after)
    return result[0], result[1]
