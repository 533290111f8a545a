"""The query path of :class:`~rlci.stats._sparse_weights.SparseWeightEstimator`.

Holds :class:`QueriedBounds`, the estimator's base class with its public queries
(``upper`` and ``interval``, optionally of a subset of runs) and their validation: a query
marks the dirty weights it reads, has their bounds recomputed by
:class:`~rlci.stats._sparse_bounds.CachedBounds` and gathers them from the cache.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from rlci._typing import FloatArray, IntArray
from rlci._validation import check_indices
from rlci.stats import _sparse_dirty_kernels as kernels
from rlci.stats._interval import Interval
from rlci.stats._sparse_bounds import CachedBounds


class QueriedBounds(CachedBounds):
    """The queries of the sparse-weight estimator over its cached bounds.

    A base class only: :class:`~rlci.stats._sparse_weights.SparseWeightEstimator` sets
    every attribute declared here and in :class:`CachedBounds` in its ``__init__``.
    """

    _all_runs: IntArray

    def _query_iv(
        self, weight_idx: npt.ArrayLike, runs: npt.ArrayLike | None
    ) -> tuple[IntArray, IntArray]:
        """Weight indices in range and the queried runs (strictly increasing; all if None).

        Intp arrays pass through uncopied: an agent's own index arrays cost a few reductions.
        """
        s = self.settings
        if runs is None:
            rows = self._all_runs
        else:
            rows = np.asarray(runs)
            if rows.ndim != 1 or (rows.size and rows.dtype.kind not in "iu"):
                raise TypeError(f"runs must be a 1-D integer array; got {runs!r}")
            if rows.size and (
                rows[0] < 0
                or rows[-1] >= s.n_runs
                or (rows.size > 1 and (rows[1:] <= rows[:-1]).any())
            ):
                raise ValueError(
                    f"runs must be strictly increasing run indices in [0, {s.n_runs}); got {runs!r}"
                )
            rows = rows.astype(np.intp, copy=False)
        idx = np.asarray(weight_idx)
        if idx.dtype.kind not in "iu":
            raise TypeError(f"weight_idx must be an integer array; got dtype {idx.dtype}")
        if idx.ndim == 0 or idx.shape[0] != rows.size:
            name = "n_runs" if runs is None else "len(runs)"
            raise ValueError(
                f"weight_idx must have shape ({name}={rows.size}, ...); got {idx.shape}"
            )
        return check_indices(idx, "weight_idx", size=s.n_weights), rows

    def _refresh(self, idx: IntArray, rows: IntArray, need_low: bool = True) -> IntArray:
        """Recompute the cached bounds of the dirty queried weights; return the run index
        of every entry of ``idx`` (row k of ``idx`` belongs to run ``rows[k]``).

        ``need_low=False`` (``upper``): the ideal bootstrap computes only the upper
        bound's quantile and leaves ``low`` NaN in the cache, so a later ``interval`` call
        bootstraps such weights again, in full (a NaN ``low`` is never returned; with
        ``width_refresh`` > 1 that bootstrap restarts the weight's re-centring count).
        """
        s = self.settings
        self._calls[rows] += 1
        per_row = idx[0].size if idx.ndim > 1 else 1
        runs: IntArray = np.repeat(rows, per_row).reshape(idx.shape)
        stale = ~self._fresh[runs, idx]
        if need_low and s.n_resamples is None:
            stale |= np.isnan(self._low[runs, idx])
        if stale.any():
            keys = np.unique(runs[stale] * s.n_weights + idx[stale])  # sorted: run-major
            self._compute(keys // s.n_weights, keys % s.n_weights, need_low)
        return runs

    def _refresh_compiled(self, flat_idx: IntArray, rows: IntArray, need_low: bool = True) -> None:
        """:meth:`_refresh` by the compiled query path, ``flat_idx`` (len(rows), P) int64."""
        # an upper-only (NaN low) cached bound is stale for ``interval``: the ideal
        # bootstrap's, once the seam of :meth:`_compute_keys` serves it
        nan_low = need_low and self.settings.n_resamples is None
        keys = kernels.dirty_keys(
            flat_idx, rows, self.settings.n_weights, self._fresh, self._low, nan_low, self._calls
        )
        if keys.size:
            self._compute_keys(keys, need_low)

    def upper(self, weight_idx: npt.ArrayLike, *, runs: npt.ArrayLike | None = None) -> FloatArray:
        """Upper bounds ucb_i of the weights ``weight_idx`` (R, ...), of the same shape.

        ``runs`` (optional, strictly increasing run indices): query only these runs, with
        ``weight_idx`` of shape (len(runs), ...); the other runs are left untouched (their
        plan schedules count only the calls that queried them). An agent passes the runs
        still learning so that finished runs cost nothing.
        """
        idx, rows = self._query_iv(weight_idx, runs)
        return self._upper_unchecked(idx, rows)

    def _upper_unchecked(self, idx: IntArray, rows: IntArray) -> FloatArray:
        """:meth:`upper` for valid intp ``idx`` (len(rows), ...) and strictly increasing runs."""
        if self._query is None:
            return self._high[self._refresh(idx, rows, need_low=False), idx]
        flat_idx = _as_rows(idx, rows.size)
        self._refresh_compiled(flat_idx, rows, need_low=False)
        high: FloatArray = kernels.gather(self._high, flat_idx, rows)
        return high.reshape(idx.shape)

    def interval(self, weight_idx: npt.ArrayLike, *, runs: npt.ArrayLike | None = None) -> Interval:
        """Intervals of the weights ``weight_idx`` (R, ...), each field of the same shape.

        ``runs`` as in :meth:`upper`.
        """
        return self._interval_unchecked(*self._query_iv(weight_idx, runs))

    def _interval_unchecked(self, idx: IntArray, rows: IntArray) -> Interval:
        """:meth:`interval` for valid intp ``idx`` (len(rows), ...) and strictly increasing
        runs."""
        if self._query is None:
            run_idx = self._refresh(idx, rows)
            return Interval(
                self._low[run_idx, idx], self._high[run_idx, idx], self._center[run_idx, idx]
            )
        flat_idx = _as_rows(idx, rows.size)
        self._refresh_compiled(flat_idx, rows)
        low, high, center = (
            kernels.gather(values, flat_idx, rows).reshape(idx.shape)
            for values in (self._low, self._high, self._center)
        )
        return Interval(low, high, center)


def _as_rows(idx: IntArray, n_rows: int) -> IntArray:
    """Query indices (n_rows, ...) as a C-contiguous int64 (n_rows, P) array."""
    per_row = int(np.prod(idx.shape[1:], dtype=np.int64))
    rows: IntArray = np.ascontiguousarray(idx.reshape(n_rows, per_row), dtype=np.int64)
    return rows
