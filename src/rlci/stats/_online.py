"""Online interval estimators for learning agents (paper section 4), batched over runs.

Both estimators hold R independent runs on a leading axis. Run r's bounds depend only on run
r's own data, run r's own Generator and the sequence of calls: plans are drawn per run,
lazily, in an order fixed by that run's data alone, so a run's trajectory does not depend on
how many runs share the object (tested: run 0 of an R = 5 object equals an R = 1 object).

Beyond the agreed contract (notes/contracts.md), both take extra keyword-only settings with
defaults: ``min_history``, ``unvisited`` and ``plan_refresh``; the sparse estimator also
``initial``, ``partial`` and ``width_refresh``. No result is ever NaN: too little history
gives the documented ``unvisited`` interval (possibly infinite), never inf - inf.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass
from statistics import NormalDist
from typing import Literal, TypeAlias, cast

import numpy as np
import numpy.typing as npt

from rlci._rng import as_seed_sequence
from rlci._typing import BoolArray, FloatArray, IntArray, RNGLike
from rlci.stats._block_length import _auto_block_lengths_rows, paper_block_length
from rlci.stats._interval import (
    _GATHER_MAX_ROWS,
    _SAFE_MAGNITUDE,
    BOOTSTRAP_METHODS,
    Interval,
    Resampler,
    _alpha_iv,
    _as_int,
    _block_sums,
    _is_int,
    _n_resamples_iv,
    interval_with_plan,
    interval_with_resampler,
    normal_endpoints,
)
from rlci.stats._plan import ResamplingPlan, draw_plan
from rlci.stats._quantile import quantile_rule, select_quantiles

EstimatorMethod: TypeAlias = Literal["basic", "percentile", "studentized", "normal"]
Unvisited: TypeAlias = "float | Literal['inf', 'value']"
RunRNGs: TypeAlias = "RNGLike | Sequence[np.random.Generator]"

ESTIMATOR_METHODS: tuple[str, ...] = (*BOOTSTRAP_METHODS, "normal")
"""Methods of the online estimators: the bootstrap methods and the iid normal interval."""


# --------------------------------------------------------------------------- shared parts


def _run_generators(rng: RunRNGs, n_runs: int) -> list[np.random.Generator]:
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


def _positive_int_iv(value: object, name: str, minimum: int = 1) -> int:
    """``value`` as an int >= ``minimum``; TypeError for a non-integer, named ``name``."""
    if not _is_int(value):
        raise TypeError(f"{name} must be an integer; got {value!r}")
    if int(value) < minimum:  # type: ignore[call-overload]
        raise ValueError(f"{name} must be at least {minimum}; got {value!r}")
    return _as_int(value)


def _unvisited_iv(unvisited: object) -> float:
    """The half-width given to a weight with too little history: "inf", "value" or c >= 0."""
    if unvisited == "inf":
        return math.inf
    if unvisited == "value":
        return 0.0
    is_real = isinstance(unvisited, numbers.Real) and not isinstance(unvisited, bool)
    if is_real and float(unvisited) >= 0.0:  # type: ignore[arg-type]  # rejects NaN
        return float(unvisited)  # type: ignore[arg-type]
    raise ValueError(f"unvisited must be 'inf', 'value' or a float >= 0; got {unvisited!r}")


@dataclass(frozen=True)
class _Settings:
    """Validated settings shared by both estimators."""

    n_runs: int
    n_weights: int
    window: int
    alpha: float
    block_length: int | Literal["auto"] | None
    n_resamples: int
    method: str
    min_history: int
    half_width: float
    plan_refresh: int
    history_grid: tuple[int, ...] | None = None


def _settings_iv(
    n_runs: object,
    n_weights: object,
    window: object,
    alpha: float,
    block_length: object,
    n_resamples: object,
    method: object,
    min_history: object,
    unvisited: object,
    plan_refresh: object,
) -> _Settings:
    """Validate the settings both estimators share (see their Parameters sections)."""
    n_runs = _positive_int_iv(n_runs, "n_runs")
    n_weights = _positive_int_iv(n_weights, "n_weights")
    window = _positive_int_iv(window, "window", 2)
    alpha = _alpha_iv(alpha)
    if method not in ESTIMATOR_METHODS:
        raise ValueError(f"method must be one of {ESTIMATOR_METHODS}; got {method!r}")
    n_resamples = _n_resamples_iv(n_resamples, alpha)
    min_history = _positive_int_iv(min_history, "min_history", 2)
    if min_history > window:
        raise ValueError(f"min_history must be in [2, window={window}]; got {min_history!r}")
    if block_length is not None and block_length != "auto":
        if not _is_int(block_length) or not 1 <= int(block_length) <= min_history:  # type: ignore[call-overload]
            raise ValueError(
                f"block_length must be None, 'auto' or an integer in [1, min_history="
                f"{min_history}] (every bootstrapped history has at least min_history values); "
                f"got {block_length!r}"
            )
        block_length = _as_int(block_length)
    return _Settings(
        n_runs,
        n_weights,
        window,
        alpha,
        block_length,
        n_resamples,
        str(method),
        min_history,
        _unvisited_iv(unvisited),
        _positive_int_iv(plan_refresh, "plan_refresh"),
    )


class _PlanCache:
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
        settings: _Settings,
        dtype: type[np.floating] = np.float64,
    ) -> None:
        self._generators = generators
        self._settings = settings
        self._dtype = dtype  # of the stacked count matrices (small integers: exact in float32)
        self._plans: dict[tuple[int, int], tuple[ResamplingPlan, int]] = {}
        self._stacked: dict[tuple[int, int], tuple[FloatArray, IntArray]] = {}

    def get(self, run: int, n: int, block_length: int, call: int) -> ResamplingPlan:
        """The plan of ``run`` for windows of n with block length l on query call ``call``."""
        key = (run, block_length)
        if n == self._settings.window and key in self._plans:
            plan, drawn = self._plans[key]
            if call - drawn < self._settings.plan_refresh:
                return plan
        plan = draw_plan(n, block_length, self._settings.n_resamples, rng=self._generators[run])
        if n == self._settings.window:
            self._plans[key] = (plan, call)
        return plan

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
            counts = np.zeros((s.n_runs, n - block_length + 1, s.n_resamples), self._dtype)
            self._stacked[key] = (counts, np.full(s.n_runs, -(2**62), dtype=np.int64))
        counts, drawn = self._stacked[key]
        now = call[runs] if isinstance(call, np.ndarray) else np.full(runs.size, call)
        due = now - drawn[runs] >= s.plan_refresh
        for run, at in zip(runs[due].tolist(), now[due].tolist(), strict=True):
            # ascending run order; each draw uses only that run's own stream
            plan = draw_plan(n, block_length, s.n_resamples, rng=self._generators[run])
            _transposed_counts(plan, out=counts[run])
            drawn[run] = at
        return counts


def _transposed_counts(plan: ResamplingPlan, *, out: FloatArray) -> None:
    """The plan's count matrix transposed, (n - l + 1, B), written into contiguous ``out``.

    Counted directly in that layout (index start * B + b): the same integers as
    ``count_matrix(...).T`` without a strided copy.
    """
    b = plan.n_resamples
    flat = plan.starts.T.astype(np.intp) * b + np.arange(b)  # (M, B)
    counts = np.bincount(flat.ravel(), minlength=plan.n_starts * b)
    np.copyto(out, counts.reshape(plan.n_starts, b), casting="unsafe")


def _stacked_resampler(counts_t: FloatArray, runs: IntArray) -> Resampler:
    """Resample row k with run ``runs[k]``'s plan, ``counts_t`` (R, n - l + 1, B).

    Many rows per run: rows padded per run, one batched matmul. Few rows per run (padding
    would more than double the work): one small matmul per run with rows.
    """
    starts = np.flatnonzero(np.diff(runs, prepend=-1))  # runs sorted ascending
    sizes = np.diff(starts, append=runs.size)
    k_max = int(sizes.max())
    if counts_t.shape[0] * k_max <= 2 * runs.size:
        positions = np.arange(runs.size) - np.repeat(starts, sizes)

        def batched(block_values: FloatArray) -> FloatArray:
            padded = np.zeros((counts_t.shape[0], k_max, block_values.shape[-1]))
            padded[runs, positions] = block_values
            sums: FloatArray = np.matmul(padded, counts_t)[runs, positions]
            return sums

        return batched
    spans = [
        (run, slice(a, a + k))
        for run, a, k in zip(runs[starts].tolist(), starts.tolist(), sizes.tolist(), strict=True)
    ]

    def run_by_run(block_values: FloatArray) -> FloatArray:
        sums = np.empty((runs.size, counts_t.shape[-1]))
        for run, rows in spans:
            np.matmul(block_values[rows], counts_t[run], out=sums[rows])
        return sums

    return run_by_run


def _precision_iv(precision: object, s: _Settings) -> type[np.floating]:
    """The dtype of the resampling products: float64, or float32 where the fused path runs."""
    if precision == "float64":
        return np.float64
    if precision != "float32":
        raise ValueError(f"precision must be 'float64' or 'float32'; got {precision!r}")
    fused = s.method in ("basic", "percentile") and s.block_length != "auto"
    if not fused or s.history_grid is None:
        raise ValueError(
            "precision='float32' needs method 'basic' or 'percentile', a fixed block-length "
            f"rule and partial='grid'; got precision={precision!r} with method={s.method!r}, "
            f"block_length={s.block_length!r}, partial="
            f"{'exact' if s.history_grid is None else 'grid'!r}"
        )
    return np.float32


def history_grid(min_history: int, window: int, ratio: float = 1.5) -> tuple[int, ...]:
    """Geometric grid of bootstrapped history lengths: min_history, x1.5, ..., window."""
    grid = [min_history]
    while grid[-1] < window:
        grid.append(min(window, max(grid[-1] + 1, math.ceil(grid[-1] * ratio))))
    return tuple(grid)


def _block_lengths_for(rows: FloatArray, block_length: int | str | None) -> IntArray:
    """The block length of each window (K, n) under the estimator's rule."""
    n = rows.shape[-1]
    if block_length == "auto":
        return _auto_block_lengths_rows(rows)
    length = paper_block_length(n) if block_length is None else int(block_length)
    return np.full(rows.shape[0], length, dtype=np.intp)


def _run_intervals(
    rows: FloatArray, run: int, settings: _Settings, plans: _PlanCache, call: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """low, high, center of one run's windows (K, n), grouped by block length."""
    lengths = _block_lengths_for(rows, settings.block_length)
    low, high, center = (np.empty(rows.shape[0]) for _ in range(3))
    for length in np.unique(lengths):  # ascending: a reproducible order of draws
        members = lengths == length
        plan = plans.get(run, rows.shape[-1], int(length), call)
        low[members], high[members], center[members] = interval_with_plan(
            rows[members], plan, settings.alpha, settings.method
        )
    return low, high, center


def _windows_intervals(
    rows: FloatArray,
    runs: IntArray,
    settings: _Settings,
    plans: _PlanCache,
    call: int | IntArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """low, high, center of windows (K, n) of one length, row k belonging to run ``runs[k]``.

    ``runs`` must be sorted. Full windows under a fixed block-length rule take the fast path
    (all runs in one batched matmul); partial windows and "auto" go run by run.
    """
    if settings.method == "normal":
        return normal_endpoints(rows, settings.alpha)
    n = rows.shape[-1]
    cached = n == settings.window or settings.history_grid is not None
    # A plan used once is cheaper gathered than turned into a count matrix for few rows.
    few_rows = settings.plan_refresh == 1 and rows.shape[0] <= _GATHER_MAX_ROWS * settings.n_runs
    if cached and settings.block_length != "auto" and not few_rows:
        length = paper_block_length(n) if settings.block_length is None else settings.block_length
        counts = plans.stacked(np.unique(runs), n, int(length), call)
        rule = quantile_rule(settings.n_resamples, settings.alpha)
        resample = _stacked_resampler(counts, runs)
        return interval_with_resampler(
            rows, int(length), n // int(length), resample, rule, settings.method, chunk_rows=None
        )
    low, high, center = (np.empty(rows.shape[0]) for _ in range(3))
    edges = np.flatnonzero(np.diff(runs)) + 1
    for part in np.split(np.arange(runs.size), edges):
        run = int(runs[part[0]])
        run_call = int(call[run]) if isinstance(call, np.ndarray) else call
        low[part], high[part], center[part] = _run_intervals(
            rows[part], run, settings, plans, run_call
        )
    return low, high, center


# --------------------------------------------------------------------------- section 4.1


class GlobalWindowEstimator:
    """Intervals on Q(s, a) = theta . phi(s, a) from the last ``window`` weight vectors (4.1).

    A ring buffer holds the last w weight vectors of each run; ``push`` writes one (O(d), no
    copying of the window). For feature vectors phi (R, K, d), the windows of Q values are
    ``phi @ buffer`` in time order (R, K, n) and each run's K windows get one bootstrap call
    with that run's plan: ``interval(phi)`` is Algorithm 1 for every (run, query) at once.

    Parameters
    ----------
    n_runs, n_weights : int
        R independent runs and d weights per run.
    window : int
        w, the number of most recent weight vectors kept (the paper's window, 100).
    alpha, block_length, n_resamples, method
        As in :func:`rlci.stats.bootstrap_interval`; ``method`` may also be "normal" (the
        iid normal interval). ``block_length`` None applies the paper's rule to the current
        window length n = min(pushes, w); an int must be in [1, min_history].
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
        alpha: float = 0.05,
        block_length: int | Literal["auto"] | None = None,
        n_resamples: int = 1000,
        method: EstimatorMethod = "basic",
        min_history: int = 10,
        unvisited: Unvisited = "inf",
        plan_refresh: int = 1,
        rng: RunRNGs = None,
    ) -> None:
        self.settings = _settings_iv(
            n_runs, n_weights, window, alpha, block_length, n_resamples, method,
            min_history, unvisited, plan_refresh,
        )  # fmt: skip
        s = self.settings
        self._buffer = np.zeros((s.n_runs, s.window, s.n_weights))
        self._pushes = 0
        self._calls = 0
        self._plans = _PlanCache(_run_generators(rng, s.n_runs), s)

    @property
    def n_samples(self) -> int:
        """n = min(pushes, window), the current window length."""
        return min(self._pushes, self.settings.window)

    def push(self, theta: npt.ArrayLike) -> None:
        """Append the weight vectors theta (R, d) of this step, overwriting the oldest."""
        s = self.settings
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

    def _windows(self, phi: FloatArray) -> FloatArray:
        """Q windows (R, K, n) in time order: phi @ buffer, oldest sample first."""
        s = self.settings
        n = self.n_samples
        values = np.matmul(phi, self._buffer.transpose(0, 2, 1))  # (R, K, w), ring order
        if self._pushes <= s.window:
            ordered: FloatArray = values[..., :n]
            return ordered
        order = (self._pushes + np.arange(s.window)) % s.window
        ordered = values[..., order]
        return ordered

    def _phi_iv(self, phi: npt.ArrayLike) -> FloatArray:
        """phi as a finite float64 array (n_runs, K, n_weights)."""
        s = self.settings
        array = np.asarray(phi, dtype=np.float64)
        if array.ndim != 3 or array.shape[0] != s.n_runs or array.shape[2] != s.n_weights:
            raise ValueError(
                f"phi must have shape (n_runs={s.n_runs}, K, n_weights={s.n_weights}); "
                f"got {array.shape}"
            )
        if not np.isfinite(array).all():
            raise ValueError("phi must be finite")
        return array

    def interval(self, phi: npt.ArrayLike) -> Interval:
        """Interval on the window mean of Q = theta . phi for each run and query, (R, K)."""
        s = self.settings
        phi_ = self._phi_iv(phi)
        self._calls += 1
        if self._pushes == 0:
            center = np.zeros(phi_.shape[:2])
            return Interval(center - s.half_width, center + s.half_width, center)
        windows = self._windows(phi_)
        if self.n_samples < s.min_history:
            center = windows.mean(axis=-1)
            return Interval(center - s.half_width, center + s.half_width, center)
        n_runs, k = windows.shape[:2]
        runs = np.repeat(np.arange(n_runs), k)
        low, high, center = _windows_intervals(
            windows.reshape(n_runs * k, -1), runs, s, self._plans, self._calls
        )
        return Interval(low.reshape(n_runs, k), high.reshape(n_runs, k), center.reshape(n_runs, k))

    def upper(self, phi: npt.ArrayLike) -> FloatArray:
        """Upper bounds (R, K): ``interval(phi).high``, Algorithm 1's GetUpperConfidence."""
        return self.interval(phi).high


# --------------------------------------------------------------------------- section 4.2


class SparseWeightEstimator:
    """Per-weight intervals from the last ``window`` values each weight took when it changed.

    For sparse features (tile coding), section 4.2 treats the weights independently: weight
    i's interval comes from its own history, and the agent combines upper bounds as
    ``ucb(s, a) = sum_i ucb_i phi_i(s, a)`` (summing ``upper`` over the active tiles).

    Parameters
    ----------
    n_runs, n_weights : int
        R independent runs, each with ``n_weights`` weights (e.g. actions * table size).
    window : int
        w: the most recent values kept per weight.
    alpha, block_length, n_resamples
        As in :func:`rlci.stats.bootstrap_interval`. ``block_length`` None applies the
        paper's rule round(n^(1/3)) to each history's own length n; an int must be in
        [1, min_history]; "auto" selects it per weight and history.
    method : {"basic", "percentile", "studentized", "normal"}
        "normal" is the iid normal interval of each history (for the normal-UCB policy).
    min_history : int
        A weight is bootstrapped once its history holds at least this many values (default
        10: two blocks of the paper's l = 5 at w = 100).
    unvisited : "inf", "value" or float >= 0
        What a weight with fewer than ``min_history`` recorded changes gets: the interval
        ``current value +- c``. "inf" (default): (-inf, +inf), maximally uncertain, so a
        greedy-UCB agent tries actions whose tiles it has barely updated, as optimism
        would (ties among infinite bounds are the agent's to break at random). "value":
        zero width at the current value (no bonus); a float c: a fixed bonus of c.
        The paper is silent here; "inf" is the choice that makes its exploration rule
        explore: a weight that barely changed has no evidence of being small.
    initial : float or array_like broadcastable to (R, n_weights)
        The weights' initial values (their "current value" until their first change), e.g.
        the optimistic initial value of the agent. Default 0.
    partial : {"grid", "exact"}
        How a history of min_history <= n < w values is bootstrapped. Always as a window of
        its most recent values with the block length of the rule for that length. "exact":
        all n values, one group (and one freshly drawn plan per run) per distinct n; exact
        but slow when many lengths occur. "grid" (default): the most recent g values, g
        the largest length <= n of the geometric grid min_history * 1.5^k capped by w
        (10, 15, 23, 35, 53, 80, 100 for the defaults), so that each grid length has a
        cached per-run plan and all runs are resampled in one batched matmul; a history
        drops at most a third of its values until it holds w of them.
    plan_refresh : int
        Each run's plan of each length is reused for this many query calls and then redrawn
        (default 100). Reuse correlates the resampling noise of bounds computed within
        those calls; each bound is still a moving-block-bootstrap bound of its own history.
    width_refresh : int
        A changed weight is re-bootstrapped once it has changed this many times since its
        last bootstrap (default 1: on every change, exact). In between, its last interval is
        moved with its history's mean (``low``, ``high`` and ``center`` shift by the change
        of the mean; the width is kept). Under Sarsa(lambda) every weight with a trace
        changes every step, so a value like 5-10 cuts the query cost several-fold.
    precision : {"float64", "float32"}
        Arithmetic of the resampling products (block sums times count matrices) and of the
        selection. "float64" (default): exact as above. "float32" (basic/percentile on the
        grid with a fixed block-length rule only): about 1.3-2x faster products and half
        the count-matrix memory; the windows, their means and the interpolation stay
        float64, so ``center`` is unchanged and each endpoint moves by at most 1e-5 of the
        interval's width (tested; about 1e-7 measured), but bounds, and so a UCB agent's
        trajectories, are no longer bit-identical to "float64".
    rng : None, int, SeedSequence, Generator or sequence of R Generators
        Per-run streams (child r of a seed is the same whatever R is).

    Notes
    -----
    Query path: a weight's bounds are cached and recomputed only when the weight has
    changed since (``record`` marks it dirty). A query call computes all dirty queried
    weights in one vectorised pass per history length, all runs together (padded per run,
    one batched matmul with each run's own count matrix); clean ones are looked up. A
    recomputed bound uses the plan current at that call and is kept, not recomputed,
    when the plan is refreshed. Cost: about B (w - l + 1) multiply-adds plus a partition
    of B values per dirty query; clean queries cost a lookup. For "basic" and
    "percentile" on the grid with a fixed block-length rule (the paper's setting), the
    history lengths share one pass after the products: the resample sums of every length
    go into one reused (K, B) buffer, then one selection and one scatter serve them all
    (the same numbers as the per-length path, bit for bit; tested).

    Plan schedule: each run counts the query calls that included it, and its plans are
    redrawn after ``plan_refresh`` of *its* calls. ``upper(..., runs=...)`` queries a subset
    of runs (an agent skips runs that have finished their episodes); a skipped run is left
    exactly as if those calls had not happened.

    Memory: histories are stored only for weights that have changed at least once, in a
    pool of float64 rows of length w that grows by doubling (8 w bytes per changed
    weight: 30 runs * 4 actions * ~1000 touched tiles at w = 100 is ~100 MB at worst,
    against 390 MB for a dense (R, n_weights, w) buffer with n_weights = 16384; the first
    2**22 / w rows, 32 MB, are reserved lazily, so pages cost only once written), plus 49
    bytes per (run, weight) for the current value, the cached bounds, a change counter,
    the slot index and a scratch index of ``record`` (24 MB for R = 30, n_weights =
    16384), plus the cached count matrices: R B (g - l + 1) float64 per grid length g in
    use (23 MB for the full window at R = 30, B = 1000, w = 100; about 70 MB with every
    grid length in use).
    """

    def __init__(
        self,
        n_runs: int,
        n_weights: int,
        *,
        window: int = 100,
        alpha: float = 0.05,
        block_length: int | Literal["auto"] | None = None,
        n_resamples: int = 1000,
        method: EstimatorMethod = "basic",
        min_history: int = 10,
        unvisited: Unvisited = "inf",
        initial: npt.ArrayLike = 0.0,
        partial: Literal["grid", "exact"] = "grid",
        plan_refresh: int = 100,
        width_refresh: int = 1,
        precision: Literal["float64", "float32"] = "float64",
        rng: RunRNGs = None,
    ) -> None:
        settings = _settings_iv(
            n_runs, n_weights, window, alpha, block_length, n_resamples, method,
            min_history, unvisited, plan_refresh,
        )  # fmt: skip
        if partial not in ("grid", "exact"):
            raise ValueError(f"partial must be 'grid' or 'exact'; got {partial!r}")
        grid = history_grid(settings.min_history, settings.window) if partial == "grid" else None
        self.settings = dataclasses.replace(settings, history_grid=grid)
        self._width_refresh = _positive_int_iv(width_refresh, "width_refresh")
        dtype = _precision_iv(precision, self.settings)
        s = self.settings
        shape = (s.n_runs, s.n_weights)
        try:
            current = np.broadcast_to(np.asarray(initial, dtype=np.float64), shape).copy()
        except ValueError as err:
            raise ValueError(f"initial must broadcast to {shape}; got {initial!r}") from err
        if not np.isfinite(current).all():
            raise ValueError(f"initial must be finite; got {initial!r}")
        self._current = current
        self._slot = np.full(shape, -1, dtype=np.int64)
        # np.zeros maps pages lazily: a generous first capacity costs no memory until used
        # and saves the early regrowth copies (the pool doubles beyond it).
        capacity = min(s.n_runs * s.n_weights, max(64, 2**22 // s.window))
        self._history = np.zeros((capacity, s.window))
        self._filled = np.zeros(capacity, dtype=np.int64)
        self._mark = np.zeros(s.n_runs * s.n_weights, dtype=np.intp)  # record's scratch
        self._n_slots = 0
        self._low = np.empty(shape)
        self._high = np.empty(shape)
        self._center = np.empty(shape)
        self._fresh = np.zeros(shape, dtype=np.bool_)
        self._since = np.full(shape, np.iinfo(np.int32).max, dtype=np.int32)  # never bootstrapped
        # Query calls per run: a run's plans are refreshed after plan_refresh calls that
        # queried *that run*, so skipping a finished run (``runs=``) leaves its schedule alone.
        self._calls = np.zeros(s.n_runs, dtype=np.int64)
        self._all_runs: IntArray = np.arange(s.n_runs, dtype=np.intp)
        self._plans = _PlanCache(_run_generators(rng, s.n_runs), s, dtype)
        self._fused = _FusedBootstrap.for_settings(s, dtype)

    # ----------------------------------------------------------------- recording

    def history_length(self, run_idx: npt.ArrayLike, weight_idx: npt.ArrayLike) -> IntArray:
        """n, the number of values held for each (run, weight): min(changes, window)."""
        slots = self._slot[np.asarray(run_idx), np.asarray(weight_idx)]
        filled = np.where(slots >= 0, self._filled[np.maximum(slots, 0)], 0)
        return np.minimum(filled, self.settings.window)

    def _record_iv(
        self, run_idx: npt.ArrayLike, weight_idx: npt.ArrayLike, values: npt.ArrayLike
    ) -> tuple[IntArray, IntArray, FloatArray]:
        """1-D run and weight indices in range and finite values, all of one length."""
        s = self.settings
        runs = np.asarray(run_idx)
        weights = np.asarray(weight_idx)
        vals = np.asarray(values, dtype=np.float64)
        if not (runs.ndim == weights.ndim == vals.ndim == 1) or not (
            runs.shape == weights.shape == vals.shape
        ):
            raise ValueError(
                "run_idx, weight_idx and values must be 1-D of equal length; got shapes "
                f"{runs.shape}, {weights.shape}, {vals.shape}"
            )
        for name, idx, size in (("run_idx", runs, s.n_runs), ("weight_idx", weights, s.n_weights)):
            if idx.size and idx.dtype.kind not in "iu":
                raise TypeError(f"{name} must be an integer array; got dtype {idx.dtype}")
            if idx.size and (idx.min() < 0 or idx.max() >= size):
                raise ValueError(
                    f"{name} must be in [0, {size}); got values {idx.min()}..{idx.max()}"
                )
        if not np.isfinite(vals).all():
            raise ValueError(
                "values must be finite; got non-finite weight values (stop recording a "
                "diverged run)"
            )
        return runs.astype(np.intp), weights.astype(np.intp), vals

    def record(
        self, run_idx: npt.ArrayLike, weight_idx: npt.ArrayLike, values: npt.ArrayLike
    ) -> None:
        """Record new values of the weights that changed: flat (m,) run, weight, value arrays.

        An entry equal to the weight's current value is no change and is skipped. A (run,
        weight) listed more than once is recorded in the given order.
        """
        self._record_unchecked(*self._record_iv(run_idx, weight_idx, values))

    def _record_unchecked(self, runs: IntArray, weights: IntArray, vals: FloatArray) -> None:
        """:meth:`record` for an agent's own valid intp indices and finite values."""
        keys = runs * self.settings.n_weights + weights
        changed = vals != self._current.ravel()[keys]
        if not changed.all():
            keys, vals = keys[changed], vals[changed]
        if keys.size == 0:
            return
        # Duplicate keys (rare: hashed tiles) are appended in rounds, in the given order.
        # Detected without sorting: after mark[keys] = position, an entry whose mark is
        # not its own position shares its key with a later entry.
        positions = np.arange(keys.size)
        self._mark[keys] = positions
        if (self._mark[keys] == positions).all():
            self._append(keys, vals)
            return
        rank = _occurrence_rank(keys)
        for k in range(int(rank.max()) + 1):
            at = rank == k
            self._append(keys[at], vals[at])

    def _append(self, keys: IntArray, vals: FloatArray) -> None:
        """Append one value to each (distinct) flat (run, weight) key's history."""
        slot_f = self._slot.ravel()
        slots = slot_f[keys]
        new = slots < 0
        if new.any():
            slots[new] = self._allocate(int(new.sum()))
            slot_f[keys[new]] = slots[new]
        filled = self._filled[slots]
        self._history[slots, filled % self.settings.window] = vals
        self._filled[slots] = filled + 1
        self._current.ravel()[keys] = vals
        self._fresh.ravel()[keys] = False
        since_f = self._since.ravel()
        since = since_f[keys]
        since_f[keys] = np.where(since < np.iinfo(np.int32).max, since + 1, since)

    def _allocate(self, count: int) -> IntArray:
        """``count`` new history rows, growing the pool by doubling."""
        needed = self._n_slots + count
        if needed > self._history.shape[0]:
            capacity = max(needed, 2 * self._history.shape[0])
            grown = np.zeros((capacity, self.settings.window))
            grown[: self._n_slots] = self._history[: self._n_slots]
            filled = np.zeros(capacity, dtype=np.int64)
            filled[: self._n_slots] = self._filled[: self._n_slots]
            self._history, self._filled = grown, filled
        slots = np.arange(self._n_slots, needed, dtype=np.int64)
        self._n_slots = needed
        return slots

    # ----------------------------------------------------------------- queries

    def _query_iv(
        self, weight_idx: npt.ArrayLike, runs: npt.ArrayLike | None
    ) -> tuple[IntArray, IntArray]:
        """Weight indices in range and the queried runs (strictly increasing; all if None)."""
        s = self.settings
        idx = np.asarray(weight_idx)
        if runs is None:
            rows = self._all_runs
        else:
            rows = np.asarray(runs)
            if rows.ndim != 1 or (rows.size and rows.dtype.kind not in "iu"):
                raise TypeError(f"runs must be a 1-D integer array; got {runs!r}")
            if rows.size and (
                rows.min() < 0 or rows.max() >= s.n_runs or np.any(np.diff(rows) <= 0)
            ):
                raise ValueError(
                    f"runs must be strictly increasing run indices in [0, {s.n_runs}); got {runs!r}"
                )
            rows = rows.astype(np.intp, copy=False)
        if idx.dtype.kind not in "iu":
            raise TypeError(f"weight_idx must be an integer array; got dtype {idx.dtype}")
        if idx.ndim == 0 or idx.shape[0] != rows.size:
            name = "n_runs" if runs is None else "len(runs)"
            raise ValueError(
                f"weight_idx must have shape ({name}={rows.size}, ...); got {idx.shape}"
            )
        if idx.size and (idx.min() < 0 or idx.max() >= s.n_weights):
            raise ValueError(
                f"weight_idx must be in [0, {s.n_weights}); got values {idx.min()}..{idx.max()}"
            )
        return idx.astype(np.intp, copy=False), rows

    def _refresh(self, idx: IntArray, rows: IntArray) -> IntArray:
        """Recompute the cached bounds of the dirty queried weights; return the run index
        of every entry of ``idx`` (row k of ``idx`` belongs to run ``rows[k]``)."""
        s = self.settings
        self._calls[rows] += 1
        per_row = idx[0].size if idx.ndim > 1 else 1
        runs: IntArray = np.repeat(rows, per_row).reshape(idx.shape)
        stale = ~self._fresh[runs, idx]
        if stale.any():
            keys = np.unique(runs[stale] * s.n_weights + idx[stale])  # sorted: run-major
            self._compute(keys // s.n_weights, keys % s.n_weights)
        return runs

    def _compute(self, runs: IntArray, weights: IntArray) -> None:
        """Bounds of the given distinct (run, weight) pairs into the cache."""
        s = self.settings
        slots = self._slot[runs, weights]
        filled = np.where(slots >= 0, self._filled[np.maximum(slots, 0)], 0)
        short = np.minimum(filled, s.window) < s.min_history
        if short.any():
            value = self._current[runs[short], weights[short]]
            self._low[runs[short], weights[short]] = value - s.half_width
            self._high[runs[short], weights[short]] = value + s.half_width
            self._center[runs[short], weights[short]] = value
        if s.method == "normal":  # closed form: all history lengths at once, no grid
            enough = ~short
            if enough.any():
                self._normal(runs[enough], weights[enough], slots[enough], filled[enough])
            self._fresh[runs, weights] = True
            return
        # only weights bootstrapped before (since < width_refresh) can be re-centred
        recentre = ~short & (self._since[runs, weights] < self._width_refresh)
        full = ~short & ~recentre
        bootstrap = self._bootstrap if self._fused is None else self._bootstrap_fused
        for mask, update in ((recentre, self._recentre), (full, bootstrap)):
            if mask.any():
                update(runs[mask], weights[mask], slots[mask], filled[mask])
        self._fresh[runs, weights] = True

    def _normal(self, runs: IntArray, weights: IntArray, slots: IntArray, filled: IntArray) -> None:
        """iid normal intervals of whole histories of mixed lengths, in one masked pass."""
        s = self.settings
        n = np.minimum(filled, s.window)
        history = self._history[slots]  # (K, w) ring rows; the unused tail of a row is 0
        used = np.arange(s.window)[None, :] < n[:, None]  # ring slots written so far
        mean = history.sum(axis=-1) / n  # unused slots hold 0 until the ring wraps
        deviations = np.where(used, history - mean[:, None], 0.0)
        sd = np.sqrt(np.einsum("ij,ij->i", deviations, deviations) / (n - 1))
        half = NormalDist().inv_cdf(1.0 - s.alpha / 2.0) * sd / np.sqrt(n)
        self._low[runs, weights] = mean - half
        self._high[runs, weights] = mean + half
        self._center[runs, weights] = mean

    def _used_lengths(self, filled: IntArray) -> IntArray:
        """The history length bootstrapped: min(changes, w), floored to the grid if any."""
        s = self.settings
        n = np.minimum(filled, s.window)
        if s.history_grid is not None:  # the longest grid length that fits each history
            grid = np.asarray(s.history_grid)
            n = grid[np.searchsorted(grid, n, side="right") - 1]
        return n

    def _windows(self, slots: IntArray, filled: IntArray, length: int) -> FloatArray:
        """The last ``length`` values of each history (K, length), oldest first."""
        time = np.arange(length)
        # chronological: the oldest kept value sits at (filled - length) mod w
        columns = (filled[:, None] - length + time[None, :]) % self.settings.window
        windows: FloatArray = self._history[slots[:, None], columns]
        return windows

    def _bootstrap(
        self, runs: IntArray, weights: IntArray, slots: IntArray, filled: IntArray
    ) -> None:
        """Bounds from histories, grouped by history length (ascending, reproducible)."""
        s = self.settings
        n = self._used_lengths(filled)
        for length in np.unique(n):
            group = n == length
            windows = self._windows(slots[group], filled[group], int(length))
            g_runs, g_weights = runs[group], weights[group]
            low, high, center = _windows_intervals(windows, g_runs, s, self._plans, self._calls)
            self._low[g_runs, g_weights] = low
            self._high[g_runs, g_weights] = high
            self._center[g_runs, g_weights] = center
        self._since[runs, weights] = 0

    def _bootstrap_fused(
        self, runs: IntArray, weights: IntArray, slots: IntArray, filled: IntArray
    ) -> None:
        """:meth:`_bootstrap` for basic/percentile on the grid, with one selection for all.

        The same numbers as :meth:`_bootstrap` (the same windows, plans, products and
        order statistics; tested bit for bit), with the per-call overhead cut: the groups'
        resample sums go into one preallocated (K, B) buffer, then one partition, one
        interpolation and one scatter serve every history length.
        """
        fused = self._fused
        assert fused is not None and self.settings.history_grid is not None
        s = self.settings
        grid_index = np.searchsorted(fused.grid, np.minimum(filled, s.window), side="right") - 1
        order = np.argsort(grid_index, kind="stable")  # groups contiguous, runs ascending
        sizes = np.bincount(grid_index, minlength=fused.grid.size).tolist()
        sums = fused.buffer(runs.size)  # row p holds entry order[p]
        mean = np.empty(runs.size)
        scale = np.empty(runs.size)
        constant = np.zeros(runs.size, dtype=np.bool_)
        first = np.empty(runs.size)
        done = np.zeros(runs.size, dtype=np.bool_)
        stop = 0
        for g, size in enumerate(sizes):
            if size == 0:
                continue
            at = slice(stop, stop + size)
            stop += size
            rows = order[at]
            length = int(fused.grid[g])
            windows = self._windows(slots[rows], filled[rows], length)
            g_runs = runs[rows]
            few_rows = s.plan_refresh == 1 and size <= _GATHER_MAX_ROWS * s.n_runs
            g_mean = windows.mean(axis=-1)
            centred = windows - g_mean[:, None]
            peak = np.abs(centred).max(axis=-1)
            extreme = (peak > _SAFE_MAGNITUDE) | ((peak < 1.0 / _SAFE_MAGNITUDE) & (peak > 0.0))
            if few_rows or extreme.any():
                # the general path (gathered plans, or power-of-two rescaling) for this group
                low, high, center = _windows_intervals(windows, g_runs, s, self._plans, self._calls)
                g_weights = weights[rows]
                self._low[g_runs, g_weights] = low
                self._high[g_runs, g_weights] = high
                self._center[g_runs, g_weights] = center
                done[at] = True
                continue
            block = int(fused.block_lengths[g])
            present = g_runs[:1] if g_runs[0] == g_runs[-1] else np.unique(g_runs)
            counts = self._plans.stacked(present, length, block, self._calls)
            block_sums = _block_sums(centred, block).astype(sums.dtype, copy=False)
            _resample_into(block_sums, counts, g_runs, sums[at])
            mean[at] = g_mean
            scale[at] = fused.scales[g]
            constant[at] = (windows == windows[:, :1]).all(axis=-1)
            first[at] = windows[:, 0]
        if done.any():
            fast = np.flatnonzero(~done)
            order = order[fast]
            sums, mean, scale = sums[fast], mean[fast], scale[fast]
            constant, first = constant[fast], first[fast]
        if order.size:
            self._fused_endpoints(runs[order], weights[order], sums, mean, scale, constant, first)
        self._since[runs, weights] = 0

    def _fused_endpoints(
        self,
        runs: IntArray,
        weights: IntArray,
        sums: npt.NDArray[np.floating],
        mean: FloatArray,
        scale: FloatArray,
        constant: BoolArray,
        first: FloatArray,
    ) -> None:
        """Endpoints from the (K, B) centred resample sums: one selection for every row."""
        t_low, t_high = select_quantiles(
            sums, quantile_rule(self.settings.n_resamples, self.settings.alpha)
        )
        t_low, t_high = t_low * scale, t_high * scale
        if self.settings.method == "basic":  # mean - (T* - mean) quantiles, reflected
            low, high = mean - t_high, mean - t_low
        else:
            low, high = mean + t_low, mean + t_high
        if constant.any():  # a constant history: the exact zero-width interval at its value
            low[constant] = high[constant] = mean[constant] = first[constant]
        self._low[runs, weights] = low
        self._high[runs, weights] = high
        self._center[runs, weights] = mean

    def _recentre(
        self, runs: IntArray, weights: IntArray, slots: IntArray, filled: IntArray
    ) -> None:
        """Move the last bootstrapped interval with the history's mean, keeping its width."""
        n = self._used_lengths(filled)
        for length in np.unique(n):
            group = n == length
            g_runs, g_weights = runs[group], weights[group]
            center = self._windows(slots[group], filled[group], int(length)).mean(axis=-1)
            shift = center - self._center[g_runs, g_weights]
            self._low[g_runs, g_weights] += shift
            self._high[g_runs, g_weights] += shift
            self._center[g_runs, g_weights] = center

    def upper(self, weight_idx: npt.ArrayLike, *, runs: npt.ArrayLike | None = None) -> FloatArray:
        """Upper bounds ucb_i of the weights ``weight_idx`` (R, ...), of the same shape.

        ``runs`` (optional, strictly increasing run indices): query only these runs, with
        ``weight_idx`` of shape (len(runs), ...); the other runs are left untouched (their
        plan schedules count only the calls that queried them). An agent passes the runs
        still learning so that finished runs cost nothing.
        """
        idx, rows = self._query_iv(weight_idx, runs)
        return self._high[self._refresh(idx, rows), idx]

    def interval(self, weight_idx: npt.ArrayLike, *, runs: npt.ArrayLike | None = None) -> Interval:
        """Intervals of the weights ``weight_idx`` (R, ...), each field of the same shape.

        ``runs`` as in :meth:`upper`.
        """
        idx, rows = self._query_iv(weight_idx, runs)
        run_idx = self._refresh(idx, rows)
        return Interval(
            self._low[run_idx, idx], self._high[run_idx, idx], self._center[run_idx, idx]
        )

    def _upper_unchecked(self, weight_idx: IntArray, runs: IntArray) -> FloatArray:
        """:meth:`upper` for an agent's own intp indices (validated once, at construction)."""
        return self._high[self._refresh(weight_idx, runs), weight_idx]

    def _interval_unchecked(self, weight_idx: IntArray, runs: IntArray) -> Interval:
        """:meth:`interval` for an agent's own intp indices."""
        run_idx = self._refresh(weight_idx, runs)
        return Interval(
            self._low[run_idx, weight_idx],
            self._high[run_idx, weight_idx],
            self._center[run_idx, weight_idx],
        )


@dataclass(frozen=True, eq=False)
class _FusedBootstrap:
    """Constants and scratch of the sparse estimator's fused basic/percentile path."""

    grid: IntArray
    block_lengths: IntArray
    scales: FloatArray
    n_resamples: int
    scratch: list[npt.NDArray[np.floating]]

    @classmethod
    def for_settings(
        cls, s: _Settings, dtype: type[np.floating] = np.float64
    ) -> _FusedBootstrap | None:
        """The fused path's constants, or None where the general path is needed."""
        if s.method not in ("basic", "percentile") or s.block_length == "auto":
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
        scales = np.asarray(
            [
                1.0 / ((int(n) // int(block)) * int(block))
                for n, block in zip(grid, lengths, strict=True)
            ]
        )
        return cls(grid, lengths, scales, s.n_resamples, [np.empty((0, s.n_resamples), dtype)])

    def buffer(self, rows: int) -> npt.NDArray[np.floating]:
        """A (rows, B) scratch buffer, reused across calls (grown by doubling)."""
        if self.scratch[0].shape[0] < rows:
            shape = (max(rows, 2 * self.scratch[0].shape[0]), self.n_resamples)
            self.scratch[0] = np.empty(shape, self.scratch[0].dtype)
        return self.scratch[0][:rows]


def _resample_into(
    block_values: npt.NDArray[np.floating],
    counts_t: npt.NDArray[np.floating],
    runs: IntArray,
    out: npt.NDArray[np.floating],
) -> None:
    """``out`` = resample sums of row k under run ``runs[k]``'s plan (runs sorted).

    The products of :func:`_stacked_resampler` (the same choice between one padded batched
    matmul and one matmul per run, so the same numbers), written into ``out``.
    """
    if runs.size == 1 or runs[0] == runs[-1]:
        np.matmul(block_values, counts_t[int(runs[0])], out=out)
        return
    edges = np.flatnonzero(runs[1:] != runs[:-1]) + 1
    bounds = [0, *edges.tolist(), runs.size]
    k_max = max(b - a for a, b in itertools.pairwise(bounds))
    if counts_t.shape[0] * k_max <= 2 * runs.size:
        # float32 rows (precision="float32") are resampled in float64 here: same counts
        resample = _stacked_resampler(cast(FloatArray, counts_t), runs)
        out[:] = resample(cast(FloatArray, block_values))
        return
    run_ids = runs[bounds[:-1]].tolist()
    for run, (a, b) in zip(run_ids, itertools.pairwise(bounds), strict=True):
        np.matmul(block_values[a:b], counts_t[run], out=out[a:b])


def _occurrence_rank(keys: IntArray) -> IntArray:
    """For each entry, how many earlier entries have the same key (0 for the first)."""
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    starts = np.diff(sorted_keys, prepend=sorted_keys[:1] - 1) != 0
    group_start = np.maximum.accumulate(np.where(starts, np.arange(keys.size), 0))
    rank = np.empty_like(order)
    rank[order] = np.arange(keys.size) - group_start
    return rank


__all__ = [
    "ESTIMATOR_METHODS",
    "GlobalWindowEstimator",
    "SparseWeightEstimator",
]
