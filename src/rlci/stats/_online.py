"""The machinery both online interval estimators of section 4 share, batched over runs.

Both estimators hold R independent runs on a leading axis. Run r's bounds depend only on run
r's own data, run r's own Generator and the sequence of calls: plans are drawn per run,
lazily, in an order fixed by that run's data alone, so a run's trajectory does not depend on
how many runs share the object (run 0 of an R = 5 object equals an R = 1 object).

Both estimators take keyword-only settings with defaults beyond the paper's: ``min_history``,
``unvisited`` and ``plan_refresh``. No result is ever NaN: too little history gives the
documented ``unvisited`` interval (possibly infinite), never inf - inf.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal, TypeAlias

import numpy as np
import numpy.typing as npt

from rlci._rng import as_seed_sequence
from rlci._typing import FloatArray, IntArray, RNGLike
from rlci._validation import check_int, show
from rlci.stats._block_length import auto_block_lengths_rows, paper_block_length
from rlci.stats._core import MonteCarlo, interval_rows, normal_endpoints
from rlci.stats._methods import ONLINE_METHODS
from rlci.stats._plan import ResamplingPlan, draw_plan_unchecked
from rlci.stats._quantile import quantile_rule
from rlci.stats._resample import (
    GATHER_MAX_ROWS,
    interval_with_plan,
    stacked_resampler,
    transposed_counts,
)
from rlci.stats._saddlepoint import IdealBootstrap
from rlci.stats._settings import IntervalSettings
from rlci.stats._sparse_resample_kernels import picks_from_counts

RunRNGs: TypeAlias = "RNGLike | Sequence[np.random.Generator]"

ESTIMATOR_METHODS: tuple[str, ...] = ONLINE_METHODS
"""Methods of the online estimators (:data:`rlci.stats.INTERVAL_METHODS` with ``online``)."""


# --------------------------------------------------------------------------- settings


def run_generators(rng: RunRNGs, n_runs: int) -> list[np.random.Generator]:
    """One Generator per run: spawned from a seed/SeedSequence/Generator, or given as R."""
    if isinstance(rng, np.random.Generator):
        return list(rng.spawn(n_runs))
    if isinstance(rng, Sequence) and not isinstance(rng, str):
        generators = list(rng)
        if len(generators) != n_runs or not all(
            isinstance(g, np.random.Generator) for g in generators
        ):
            raise ValueError(
                f"rng as a sequence must hold n_runs={n_runs} numpy Generators; got {rng!r}"
            )
        return generators
    seed = as_seed_sequence(rng, name="rng")
    return [np.random.default_rng(child) for child in seed.spawn(n_runs)]


@dataclass(frozen=True)
class Settings:
    """An estimator's settings: its :class:`IntervalSettings`, its size and its plan
    schedule; the interval's fields are read through it (``settings.window``, ...)."""

    n_runs: int
    n_weights: int
    interval: IntervalSettings
    plan_refresh: int
    history_grid: tuple[int, ...] | None = None

    @property
    def window(self) -> int:
        """w, the interval's window."""
        return self.interval.window

    @property
    def alpha(self) -> float:
        """The interval's two-sided level."""
        return self.interval.alpha

    @property
    def method(self) -> str:
        """The interval's method."""
        return self.interval.method

    @property
    def n_resamples(self) -> int | None:
        """B, or None for the ideal bootstrap (no plans)."""
        return self.interval.n_resamples

    @property
    def block_length(self) -> int | Literal["auto"] | None:
        """The block-length rule."""
        return self.interval.block_length

    @property
    def min_history(self) -> int:
        """Fewest values for a computed interval."""
        return self.interval.min_history

    @property
    def half_width(self) -> float:
        """Half-width of the interval of a short history (``unvisited`` as a number)."""
        return self.interval.half_width


def estimator_settings(
    n_runs: object, n_weights: object, interval: object, plan_refresh: object
) -> Settings:
    """The settings of an estimator of ``n_runs`` x ``n_weights`` over ``interval``."""
    if not isinstance(interval, IntervalSettings):
        raise TypeError(f"settings must be an IntervalSettings; got {show(interval)}")
    return Settings(
        n_runs=check_int(n_runs, "n_runs", minimum=1),
        n_weights=check_int(n_weights, "n_weights", minimum=1),
        interval=interval,
        plan_refresh=check_int(plan_refresh, "plan_refresh", minimum=1),
    )


class PlanCache:
    """Per-run resampling plans, each reused for ``plan_refresh`` query calls, then redrawn.

    ``stacked`` keeps, per cached window length n (the full window, and the grid lengths of
    the sparse estimator), one count matrix per run stacked as (R, B, n - l + 1) and updated
    in place per run, so the windows of all runs are resampled by one batched matmul. ``get``
    serves the run-by-run path ("auto" block lengths, exact partial lengths): full-window
    plans are cached, plans for other lengths drawn afresh (one per length would be too many).
    """

    def __init__(
        self,
        generators: list[np.random.Generator],
        settings: Settings,
        dtype: type[np.floating] = np.float64,
    ) -> None:
        self._generators = generators
        self._settings = settings
        self._dtype = dtype  # of the stacked count matrices (small integers: exact in float32)
        self._plans: dict[tuple[int, int], tuple[ResamplingPlan, int]] = {}
        self._stacked: dict[tuple[int, int], tuple[FloatArray, IntArray]] = {}
        # (n, l) -> (R, B, M) picks of the stacked plans, derived from their counts
        self._picks: dict[tuple[int, int], npt.NDArray[np.int32]] = {}

    @property
    def _resamples(self) -> int:
        """B; plans exist only for Monte Carlo settings (the ideal bootstrap has none)."""
        resamples = self._settings.n_resamples
        if resamples is None:
            raise RuntimeError("the ideal bootstrap (n_resamples=None) draws no plans")
        return resamples

    def get(self, run: int, n: int, block_length: int, call: int) -> ResamplingPlan:
        """The plan of ``run`` for windows of n with block length l on query call ``call``."""
        key = (run, block_length)
        if n == self._settings.window and key in self._plans:
            plan, drawn = self._plans[key]
            if call - drawn < self._settings.plan_refresh:
                return plan
        plan = draw_plan_unchecked(n, block_length, self._resamples, self._generators[run])
        if n == self._settings.window:
            self._plans[key] = (plan, call)
        return plan

    def state(self) -> dict[str, Any]:
        """Everything needed to continue bit for bit: the generators' states, the cached
        plans' starts and the stacked count matrices (small integers, stored as uint16)."""
        return {
            "generators": [g.bit_generator.state for g in self._generators],
            "plans": [
                {"run": run, "block_length": length, "n": plan.n, "drawn": drawn,
                 "starts_mb": np.ascontiguousarray(plan.starts.swapaxes(-1, -2))}
                for (run, length), (plan, drawn) in sorted(self._plans.items())
            ],
            "stacked": [
                {"n": n, "block_length": length, "counts": counts.astype(np.uint16),
                 "drawn": drawn.copy()}
                for (n, length), (counts, drawn) in sorted(self._stacked.items())
            ],
        }  # fmt: skip

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`state` of a cache with the same settings."""
        generators = state["generators"]
        if len(generators) != len(self._generators):
            raise ValueError(
                f"state holds {len(generators)} generators; this cache has {len(self._generators)}"
            )
        for g, g_state in zip(self._generators, generators, strict=True):
            g.bit_generator.state = g_state
        self._plans = {
            (int(p["run"]), int(p["block_length"])): (
                # the (M, B) layout it was drawn in: sums over picks run in the same order
                ResamplingPlan(n=int(p["n"]), block_length=int(p["block_length"]),
                               starts=np.asarray(p["starts_mb"]).swapaxes(-1, -2)),
                int(p["drawn"]),
            )
            for p in state["plans"]
        }  # fmt: skip
        self._stacked = {
            (int(c["n"]), int(c["block_length"])): (
                np.asarray(c["counts"]).astype(self._dtype),
                np.asarray(c["drawn"], dtype=np.int64).copy(),
            )
            for c in state["stacked"]
        }
        self._sync_picks()

    def keep_picks(self, keys: Sequence[tuple[int, int]]) -> tuple[npt.NDArray[np.int32], IntArray]:
        """Keep the picks of the stacked plans of these (n, l) in one flat int32 buffer.

        Returns the buffer and the offset of each key's (R, B, M) block in it. The picks
        of a plan are derived from its count matrix (ascending block per resample,
        :func:`rlci.stats._sparse_resample_kernels.picks_from_counts`) whenever it is drawn or
        restored, so they never enter :meth:`state`.
        """
        s = self._settings
        sizes = [s.n_runs * (n // length) * self._resamples for n, length in keys]
        offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        flat = np.zeros(sum(sizes), dtype=np.int32)
        self._picks = {
            (n, length): flat[at : at + size].reshape(s.n_runs, self._resamples, n // length)
            for (n, length), at, size in zip(keys, offsets.tolist(), sizes, strict=True)
        }
        self._sync_picks()
        return flat, offsets

    def _sync_picks(self) -> None:
        """The kept picks of every stacked plan from its counts (after a restore).

        A run whose plan was never drawn keeps whatever its picks hold: its plan is due,
        so it is drawn (and its picks written) before any use.
        """
        for key, picks in self._picks.items():
            if key in self._stacked:
                counts, drawn = self._stacked[key]
                for run in np.flatnonzero(drawn > -(2**62)).tolist():
                    picks_from_counts(counts[run], picks[run])

    def stacked(
        self, runs: IntArray, n: int, block_length: int, call: int | IntArray
    ) -> FloatArray:
        """Transposed count matrices (R, n - l + 1, B), rows ``runs`` fresh on call ``call``.

        ``call`` is one call count for all runs, or per-run counts (R,) (the sparse
        estimator counts the calls that queried each run). Stored transposed and
        contiguous: numpy's batched matmul is several times slower on a transposed view.
        """
        s = self._settings
        key = (n, block_length)
        if key not in self._stacked:
            counts = np.zeros((s.n_runs, n - block_length + 1, self._resamples), self._dtype)
            self._stacked[key] = (counts, np.full(s.n_runs, -(2**62), dtype=np.int64))
        counts, drawn = self._stacked[key]
        now = call[runs] if isinstance(call, np.ndarray) else np.full(runs.size, call)
        due = now - drawn[runs] >= s.plan_refresh
        for run, at in zip(runs[due].tolist(), now[due].tolist(), strict=True):
            # ascending run order; each draw uses only that run's own stream
            plan = draw_plan_unchecked(n, block_length, self._resamples, self._generators[run])
            transposed_counts(plan, out=counts[run])
            if key in self._picks:
                picks_from_counts(counts[run], self._picks[key][run])
            drawn[run] = at
        return counts


def history_grid(min_history: int, window: int, ratio: float = 1.5) -> tuple[int, ...]:
    """Geometric grid of bootstrapped history lengths: min_history, x1.5, ..., window."""
    grid = [min_history]
    while grid[-1] < window:
        grid.append(min(window, max(grid[-1] + 1, math.ceil(grid[-1] * ratio))))
    return tuple(grid)


def block_lengths_for(rows: FloatArray, block_length: int | str | None) -> IntArray:
    """The block length of each window (K, n) under the estimator's rule."""
    n = rows.shape[-1]
    if block_length == "auto":
        return auto_block_lengths_rows(rows)
    length = paper_block_length(n) if block_length is None else int(block_length)
    return np.full(rows.shape[0], length, dtype=np.intp)


def _run_intervals(
    rows: FloatArray, run: int, settings: Settings, plans: PlanCache, call: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """low, high, center of one run's windows (K, n), grouped by block length."""
    lengths = block_lengths_for(rows, settings.block_length)
    low, high, center = (np.empty(rows.shape[0]) for _ in range(3))
    for length in np.unique(lengths):  # ascending: a reproducible order of draws
        members = lengths == length
        plan = plans.get(run, rows.shape[-1], int(length), call)
        low[members], high[members], center[members] = interval_with_plan(
            rows[members], plan, settings.alpha, settings.method
        )
    return low, high, center


def windows_intervals(
    rows: FloatArray,
    runs: IntArray,
    settings: Settings,
    plans: PlanCache,
    call: int | IntArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """low, high, center of windows (K, n) of one length, row k belonging to run ``runs[k]``.

    ``runs`` must be sorted. Full windows under a fixed block-length rule take the fast path
    (all runs in one batched matmul); partial windows and "auto" go run by run.
    """
    if not settings.interval.record.bootstrap:  # the iid normal interval
        return normal_endpoints(rows, settings.alpha)
    if settings.n_resamples is None:
        return ideal_windows_intervals(rows, settings)
    n = rows.shape[-1]
    cached = n == settings.window or settings.history_grid is not None
    # A plan used once is cheaper gathered than turned into a count matrix for few rows.
    few_rows = settings.plan_refresh == 1 and rows.shape[0] <= GATHER_MAX_ROWS * settings.n_runs
    if cached and settings.block_length != "auto" and not few_rows:
        return stacked_windows_intervals(rows, runs, settings, plans, call)
    low, high, center = (np.empty(rows.shape[0]) for _ in range(3))
    edges = np.flatnonzero(np.diff(runs)) + 1
    for part in np.split(np.arange(runs.size), edges):
        run = int(runs[part[0]])
        run_call = int(call[run]) if isinstance(call, np.ndarray) else call
        low[part], high[part], center[part] = _run_intervals(
            rows[part], run, settings, plans, run_call
        )
    return low, high, center


def stacked_windows_intervals(
    rows: FloatArray,
    runs: IntArray,
    settings: Settings,
    plans: PlanCache,
    call: int | IntArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`windows_intervals` of windows of a cached length with the runs' stacked plans
    (a fixed block-length rule), in one batched matmul; ``runs`` sorted."""
    n = rows.shape[-1]
    length = paper_block_length(n) if settings.block_length is None else settings.block_length
    counts = plans.stacked(np.unique(runs), n, int(length), call)
    rule = quantile_rule(plans._resamples, settings.alpha)
    distribution = MonteCarlo(stacked_resampler(counts, runs), rule)
    return interval_rows(
        rows, int(length), n // int(length), distribution, settings.method, chunk_rows=None
    )


def ideal_windows_intervals(
    rows: FloatArray, settings: Settings
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """low, high, center of windows (K, n) by the ideal bootstrap: no plans, all runs at once."""
    lengths = block_lengths_for(rows, settings.block_length)
    distribution = IdealBootstrap(settings.alpha)
    n = rows.shape[-1]
    if lengths.size and lengths[0] == lengths[-1] and settings.block_length != "auto":
        length = int(lengths[0])
        return interval_rows(rows, length, n // length, distribution, settings.method)
    low, high, center = (np.empty(rows.shape[0]) for _ in range(3))
    for length in np.unique(lengths):
        members = lengths == length
        low[members], high[members], center[members] = interval_rows(
            rows[members], int(length), n // int(length), distribution, settings.method
        )
    return low, high, center
