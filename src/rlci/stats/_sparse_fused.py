"""The sparse estimator's fused path: one selection for the histories of every length.

For "basic" and "percentile" on the history grid with a fixed block-length rule (the
paper's setting), the resample sums of every grid length go into one reused (K, B) buffer
through the run's stacked resampler, then one selection, one endpoint map and one scatter
serve them all. The numbers are those of the per-length path (the same windows, plans,
products and order statistics): only the per-call overhead is cut. Groups that need the
general path (a few rows with single-use plans, or extreme magnitudes) take it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from rlci._typing import BoolArray, FloatArray, IntArray
from rlci.stats._block_length import paper_block_length
from rlci.stats._core import QUANTILE_ENDPOINTS, block_sums, needs_rescale, set_constant
from rlci.stats._online import PlanCache, Settings, windows_intervals
from rlci.stats._quantile import quantile_rule, select_quantiles
from rlci.stats._resample import GATHER_MAX_ROWS, stacked_resampler

Windows = Callable[[IntArray, int], FloatArray]
"""``windows(entries, length)``: the last ``length`` values of the histories of ``entries``."""


def products_dtype(s: Settings) -> type[np.floating]:
    """The dtype of the resampling products: float64, or float32 (validated by
    :class:`~rlci.stats.IntervalSettings`) on the history grid, where the fused path runs."""
    if s.interval.precision == "float64":
        return np.float64
    if s.history_grid is None:
        raise ValueError(
            "precision='float32' needs partial='grid' (the fused path of the grid lengths); "
            "got partial='exact'"
        )
    return np.float32


@dataclass(frozen=True, eq=False)
class FusedBootstrap:
    """Constants and scratch of the fused path."""

    grid: IntArray
    block_lengths: IntArray
    scales: FloatArray
    n_resamples: int
    scratch: list[npt.NDArray[np.floating]]

    @classmethod
    def for_settings(
        cls, s: Settings, dtype: type[np.floating] = np.float64
    ) -> FusedBootstrap | None:
        """The fused path's constants, or None where the general path is needed."""
        if s.method not in QUANTILE_ENDPOINTS or s.block_length == "auto":
            return None
        if s.n_resamples is None:  # the ideal bootstrap has no resample sums to fuse
            return None
        if s.history_grid is None:
            return None
        grid = np.asarray(s.history_grid, dtype=np.intp)
        lengths = np.asarray(
            [
                paper_block_length(int(n)) if s.block_length is None else int(s.block_length)
                for n in grid
            ],
            dtype=np.intp,
        )
        # 1 / (M l): resample sums to resample means, per grid length
        scales = np.asarray(
            [1.0 / ((int(n) // int(b)) * int(b)) for n, b in zip(grid, lengths, strict=True)]
        )
        b = s.n_resamples
        return cls(grid, lengths, scales, b, [np.empty((0, b), dtype)])

    def buffer(self, rows: int) -> npt.NDArray[np.floating]:
        """A (rows, B) scratch buffer, reused across calls (grown by doubling)."""
        if self.scratch[0].shape[0] < rows:
            shape = (max(rows, 2 * self.scratch[0].shape[0]), self.n_resamples)
            self.scratch[0] = np.empty(shape, self.scratch[0].dtype)
        return self.scratch[0][:rows]


@dataclass(frozen=True, eq=False)
class _Pending:
    """Per-entry state of the rows whose resample sums wait for the one selection."""

    sums: npt.NDArray[np.floating]
    mean: FloatArray
    scale: FloatArray
    constant: BoolArray
    first: FloatArray
    done: BoolArray

    @classmethod
    def empty(cls, sums: npt.NDArray[np.floating]) -> _Pending:
        k = sums.shape[0]
        zeros = np.zeros(k, dtype=np.bool_)
        return cls(sums, np.empty(k), np.empty(k), zeros, np.empty(k), zeros.copy())


def fused_intervals(
    fused: FusedBootstrap,
    s: Settings,
    plans: PlanCache,
    calls: IntArray,
    runs: IntArray,
    lengths: IntArray,
    windows: Windows,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """low, high, center (K,) of K histories of the given lengths (>= the first grid length).

    ``runs`` (K,) are sorted; each history is bootstrapped as its last g values, g the
    largest grid length <= its length.
    """
    grid_index = np.searchsorted(fused.grid, lengths, side="right") - 1
    order = np.argsort(grid_index, kind="stable")  # groups contiguous, runs ascending
    sizes = np.bincount(grid_index, minlength=fused.grid.size).tolist()
    low, high, center = np.empty(runs.size), np.empty(runs.size), np.empty(runs.size)
    pending = _Pending.empty(fused.buffer(runs.size))  # row p holds entry order[p]
    stop = 0
    for g, size in enumerate(sizes):
        if size == 0:
            continue
        at = slice(stop, stop + size)
        stop += size
        entries = order[at]
        length = int(fused.grid[g])
        group = windows(entries, length)
        g_runs = runs[entries]
        few_rows = s.plan_refresh == 1 and size <= GATHER_MAX_ROWS * s.n_runs
        with np.errstate(over="ignore", invalid="ignore"):  # overflows: extreme, below
            g_mean = group.mean(axis=-1)
            centred = group - g_mean[:, None]
            peak = np.abs(centred).max(axis=-1)
        if few_rows or needs_rescale(peak).any():
            # the general path (gathered plans, or power-of-two rescaling) for this group
            result = windows_intervals(group, g_runs, s, plans, calls)
            low[entries], high[entries], center[entries] = result
            pending.done[at] = True
            continue
        block = int(fused.block_lengths[g])
        present = g_runs[:1] if g_runs[0] == g_runs[-1] else np.unique(g_runs)
        counts = plans.stacked(present, length, block, calls)
        values = block_sums(centred, block).astype(pending.sums.dtype, copy=False)
        stacked_resampler(counts, g_runs)(values, out=pending.sums[at])
        pending.mean[at] = g_mean
        pending.scale[at] = fused.scales[g]
        pending.constant[at] = (group == group[:, :1]).all(axis=-1)
        pending.first[at] = group[:, 0]
    fast = ~pending.done
    rows = order[fast]
    if rows.size:
        low[rows], high[rows], center[rows] = _endpoints(pending, fast, s)
    return low, high, center


def _endpoints(
    pending: _Pending, fast: BoolArray, s: Settings
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Endpoints from the pending (K, B) centred resample sums: one selection for all rows."""
    everything = bool(fast.all())
    sums = pending.sums if everything else pending.sums[fast]
    mean = pending.mean if everything else pending.mean[fast]
    scale = pending.scale if everything else pending.scale[fast]
    t_low, t_high = select_quantiles(sums, quantile_rule(pending.sums.shape[-1], s.alpha))
    low_offset, high_offset = QUANTILE_ENDPOINTS[s.method](t_low * scale, t_high * scale)
    low, high = mean + low_offset, mean + high_offset
    constant = pending.constant[fast]
    set_constant(constant, pending.first[fast][constant], mean, low, high)
    return low, high, mean
