"""The sparse-weight estimator of section 4.2: per-weight intervals from each weight's history.

Holds :class:`SparseWeightEstimator`: its settings, state, recording and change detection;
its queries are in its base class :class:`~rlci.stats._sparse_queries.QueriedBounds`, the
computation of its cached bounds in theirs, :mod:`rlci.stats._sparse_bounds`.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from rlci._typing import BoolArray, FloatArray, IntArray
from rlci._validation import DEFAULT_ALPHA, check_choice, check_indices, check_int, check_real
from rlci.stats._change import MIN_REFERENCE, level_shift_test
from rlci.stats._histories import Histories
from rlci.stats._methods import PAPER_METHOD, OnlineMethod
from rlci.stats._online import PlanCache, RunRNGs, estimator_settings, history_grid, run_generators
from rlci.stats._settings import IntervalSettings, Unvisited
from rlci.stats._sparse_bounds import QueryKernel
from rlci.stats._sparse_fused import FusedBootstrap, products_dtype
from rlci.stats._sparse_level_shift_kernels import level_shift_alarms
from rlci.stats._sparse_queries import QueriedBounds


class SparseWeightEstimator(QueriedBounds):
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
    alpha, confidence_level, block_length, n_resamples
        As in :func:`rlci.stats.bootstrap_interval` (``confidence_level``: instead of
        ``alpha``, see :class:`IntervalSettings`). ``block_length`` None applies the
        paper's rule round(n^(1/3)) to each history's own length n; an int must be in
        [1, min_history // 2]; "auto" selects it per weight and history.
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
        interval's width, but bounds, and so a UCB agent's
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
    (the same numbers as the per-length path, bit for bit).

    Compiled path: for "normal", and for "basic" and "percentile" on the grid with a
    fixed block-length rule and float64 products (the paper's setting), recording, the
    query path and ``level_shift`` run as numba kernels
    (:mod:`rlci.stats._sparse_common`): the same windows, means, block sums, plans and
    order statistics, and so the same plan draws and generator states; each resample sum
    is summed over its picks in ascending block order instead of by BLAS, so bootstrap
    bounds may differ from the numpy path in the last bits (about 1e-15 of the width).
    The ideal bootstrap (below) is compiled too where the build has
    :mod:`rlci.stats._ideal_kernels` (each window by its ``ideal_window_interval``; to
    round-off of the numpy path). Windows of extreme magnitude, plans used once for a few
    rows (``plan_refresh=1``), and the other settings ("studentized", "auto",
    ``partial="exact"`` with resampling plans, "float32") take the numpy path.

    Ideal bootstrap (``n_resamples=None``): no plans, count matrices or plan cache; the
    dirty histories a query call needs, of every length and run, are bootstrapped in one
    vectorised pass over their block means (:func:`rlci.stats.bootstrap_interval` Notes),
    and ``upper`` computes only the quantile its bounds need.

    Plan schedule: each run counts the query calls that included it, and its plans are
    redrawn after ``plan_refresh`` of *its* calls. ``upper(..., runs=...)`` queries a subset
    of runs (an agent skips runs that have finished their episodes); a skipped run is left
    exactly as if those calls had not happened.

    Memory: histories are stored only for weights that have changed at least once, in a
    pool of float64 rows of length w that grows by doubling (8 w bytes per changed
    weight: 30 runs * 4 actions * ~1000 touched tiles at w = 100 is ~100 MB at worst,
    against 390 MB for a dense (R, n_weights, w) buffer with n_weights = 16384; the first
    2**22 / w rows, 32 MB, are reserved lazily, so pages cost only once written), plus 45
    bytes per (run, weight) for the current value, the cached bounds, a change counter,
    the slot index and a fresh flag (22 MB for R = 30, n_weights = 16384), plus the cached
    count matrices: R B (g - l + 1) float64 per grid length g in use (23 MB for the full
    window at R = 30, B = 1000, w = 100; about 70 MB with every grid length in use), and
    on the compiled path each plan's picks, R B floor(g / l) int32 per grid length (10 MB
    for all of them at R = 30, B = 1000, w = 100, reserved lazily).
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
        initial: npt.ArrayLike = 0.0,
        partial: Literal["grid", "exact"] = "grid",
        plan_refresh: int = 100,
        width_refresh: int = 1,
        precision: Literal["float64", "float32"] = "float64",
        rng: RunRNGs = None,
    ) -> None:
        interval = IntervalSettings(
            method=method, window=window, n_resamples=n_resamples, block_length=block_length,
            min_history=min_history, unvisited=unvisited, alpha=alpha,
            confidence_level=confidence_level, precision=precision,
        )  # fmt: skip
        self._start(n_runs, n_weights, interval, initial, partial, plan_refresh, width_refresh, rng)

    @classmethod
    def from_settings(
        cls,
        n_runs: int,
        n_weights: int,
        settings: IntervalSettings,
        *,
        initial: npt.ArrayLike = 0.0,
        partial: Literal["grid", "exact"] = "grid",
        plan_refresh: int = 100,
        width_refresh: int = 1,
        rng: RunRNGs = None,
    ) -> SparseWeightEstimator:
        """The estimator of the interval ``settings`` (an :class:`IntervalSettings`, e.g. a
        UCB policy's ``interval``); the other arguments as for the constructor."""
        estimator = cls.__new__(cls)
        estimator._start(
            n_runs, n_weights, settings, initial, partial, plan_refresh, width_refresh, rng
        )
        return estimator

    def _start(
        self,
        n_runs: int,
        n_weights: int,
        interval: IntervalSettings,
        initial: npt.ArrayLike,
        partial: str,
        plan_refresh: int,
        width_refresh: int,
        rng: RunRNGs,
    ) -> None:
        """Validate the estimator's own arguments and set up its (empty) state."""
        settings = estimator_settings(n_runs, n_weights, interval, plan_refresh)
        partial = check_choice(partial, "partial", ("grid", "exact"))
        grid = history_grid(settings.min_history, settings.window) if partial == "grid" else None
        self.settings = dataclasses.replace(settings, history_grid=grid)
        self._width_refresh = check_int(width_refresh, "width_refresh", minimum=1)
        dtype = products_dtype(self.settings)
        s = self.settings
        shape = (s.n_runs, s.n_weights)
        try:
            current = np.broadcast_to(np.asarray(initial, dtype=np.float64), shape).copy()
        except ValueError as err:
            raise ValueError(f"initial must broadcast to {shape}; got {initial!r}") from err
        if not np.isfinite(current).all():
            raise ValueError(f"initial must be finite; got {initial!r}")
        self._pool = Histories(current, s.window)
        self._low = np.empty(shape)
        self._high = np.empty(shape)
        self._center = np.empty(shape)
        self._fresh = np.zeros(shape, dtype=np.bool_)
        # Query calls per run: a run's plans are refreshed after plan_refresh calls that
        # queried *that run*, so skipping a finished run (``runs=``) leaves its schedule alone.
        self._calls = np.zeros(s.n_runs, dtype=np.int64)
        self._all_runs = np.arange(s.n_runs, dtype=np.intp)
        self._plans = PlanCache(run_generators(rng, s.n_runs), s, dtype)
        self._fused = FusedBootstrap.for_settings(s, dtype)
        self._query = QueryKernel.for_settings(s, self._fused, self._plans, dtype)
        self._critical: dict[tuple[int, float], FloatArray] = {}

    # ----------------------------------------------------------------- state

    def state(self) -> dict[str, Any]:
        """The estimator's state: histories, cached bounds, call counts, plans and streams.

        Arrays and plain values (generator states are dicts of ints), so an agent can store
        it (npz and JSON) and :meth:`set_state` it into an estimator built with the same
        settings; queries then continue bit for bit.
        """
        return {
            "histories": self._pool.state(),
            "fresh": self._fresh.copy(),
            "low": self._low.copy(),
            "high": self._high.copy(),
            "center": self._center.copy(),
            "calls": self._calls.copy(),
            "plans": self._plans.state(),
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`state` of an estimator with the same settings."""
        fresh = np.asarray(state["fresh"], dtype=np.bool_)
        if fresh.shape != self._fresh.shape:
            raise ValueError(
                f"state is for {fresh.shape} (runs, weights); this estimator has "
                f"{self._fresh.shape}"
            )
        self._pool.set_state(state["histories"])
        self._fresh[...] = fresh
        self._low[...] = np.asarray(state["low"], dtype=np.float64)
        self._high[...] = np.asarray(state["high"], dtype=np.float64)
        self._center[...] = np.asarray(state["center"], dtype=np.float64)
        self._calls[...] = np.asarray(state["calls"], dtype=np.int64)
        self._plans.set_state(state["plans"])

    # ----------------------------------------------------------------- recording

    def history_length(self, run_idx: npt.ArrayLike, weight_idx: npt.ArrayLike) -> IntArray:
        """n, the number of values held for each (run, weight): min(changes, window)."""
        runs = check_indices(run_idx, "run_idx", size=self.settings.n_runs)
        weights = check_indices(weight_idx, "weight_idx", size=self.settings.n_weights)
        _, filled = self._pool.filled_of(runs, weights)
        return np.minimum(filled, self.settings.window)

    def _record_iv(
        self, run_idx: npt.ArrayLike, weight_idx: npt.ArrayLike, values: npt.ArrayLike
    ) -> tuple[IntArray, IntArray, FloatArray]:
        """1-D run and weight indices in range and finite values, all of one length."""
        s = self.settings
        shapes = (np.shape(run_idx), np.shape(weight_idx), np.shape(values))
        if len(shapes[0]) != 1 or len(set(shapes)) != 1:
            raise ValueError(
                "run_idx, weight_idx and values must be 1-D of equal length; got shapes "
                f"{shapes[0]}, {shapes[1]}, {shapes[2]}"
            )
        runs = check_indices(run_idx, "run_idx", size=s.n_runs)
        weights = check_indices(weight_idx, "weight_idx", size=s.n_weights)
        vals = np.asarray(values, dtype=np.float64)
        if not np.isfinite(vals).all():
            raise ValueError(
                "values must be finite; got non-finite weight values (stop recording a "
                "diverged run)"
            )
        return runs, weights, vals

    def record(
        self, run_idx: npt.ArrayLike, weight_idx: npt.ArrayLike, values: npt.ArrayLike
    ) -> None:
        """Record new values of the weights that changed: flat (m,) run, weight, value arrays.

        An entry equal to the weight's current value is no change and is skipped. A (run,
        weight) listed more than once is recorded in the given order.
        """
        self._record_unchecked(*self._record_iv(run_idx, weight_idx, values))

    def _record_unchecked(self, runs: IntArray, weights: IntArray, vals: FloatArray) -> None:
        """:meth:`record` for valid intp indices and finite values."""
        self._pool.record(runs * self.settings.n_weights + weights, vals, self._fresh.reshape(-1))

    def forget(self, runs: npt.ArrayLike) -> None:
        """Empty every history of the given runs; the weights' current values are kept.

        Each of their weights then gets the ``unvisited`` interval around its current value
        until it has ``min_history`` new values: a restart of the statistics after a
        detected change (:class:`rlci.agents.RestartOnChange`).
        """
        rows = check_indices(np.atleast_1d(np.asarray(runs)), "runs", size=self.settings.n_runs)
        self._pool.forget(rows, self._fresh)

    def level_shift(
        self,
        run_idx: npt.ArrayLike,
        weight_idx: npt.ArrayLike,
        *,
        recent: int = 5,
        alpha: float = 1e-4,
        min_length: int = 30,
    ) -> BoolArray:
        """Whether each (run, weight)'s history fell at its end, flat (m,) indices.

        :func:`rlci.stats.level_shift_test` (alternative "less") on the last ``min(n, w)``
        values of every history holding ``n >= min_length`` values; shorter ones are
        never flagged. Returns a bool array (m,).
        """
        runs = check_indices(run_idx, "run_idx", size=self.settings.n_runs)
        weights = check_indices(weight_idx, "weight_idx", size=self.settings.n_weights)
        min_length = check_int(min_length, "min_length", minimum=1)
        recent = check_int(recent, "recent", minimum=1)
        alpha = check_real(alpha, "alpha", low=0.0, high=0.5, low_open=True, high_open=True)
        if min_length >= recent + MIN_REFERENCE:
            pool = self._pool
            keys = runs * self.settings.n_weights + weights
            alarm: BoolArray = level_shift_alarms(
                pool.history, pool.slot, pool.filled, keys.ravel(), recent, min_length,
                self._critical_values(recent, alpha),
            )[0]  # fmt: skip
            return alarm.reshape(keys.shape)
        # too short a reference allowed: the numpy test (it raises for such windows)
        slots, filled = self._pool.filled_of(runs.ravel(), weights.ravel())
        n = np.minimum(filled, self.settings.window)
        alarm = np.zeros(n.shape, dtype=np.bool_)
        tested = n >= min_length
        for length in np.unique(n[tested]):
            group = tested & (n == length)
            windows = self._pool.windows(slots[group], filled[group], int(length))
            test = level_shift_test(windows, recent=recent, alpha=alpha, alternative="less")
            alarm[group] = test.alarm
        return alarm.reshape(runs.shape)

    def _critical_values(self, recent: int, alpha: float) -> FloatArray:
        """Student's t critical values of the "less" test by window length n (w + 1,)."""
        key = (recent, alpha)
        if key not in self._critical:
            from scipy.special import stdtrit  # the inverse Student t CDF, as _change

            df = np.arange(self.settings.window + 1) - recent - 3
            with np.errstate(invalid="ignore"):
                self._critical[key] = np.where(df >= 2, stdtrit(np.maximum(df, 1), alpha), np.nan)
        return self._critical[key]
