"""Compiled kernels of the sparse-weight estimator's query path: which weights are dirty, and why.

:func:`dirty_keys` lists the queried weights whose cached bounds are stale;
:func:`classify_dirty` gives each its class (the route of its bounds in
:func:`rlci.stats._sparse_bounds_kernels.compute_bounds`) and lists the (run, grid length)
plans the call needs, which Python then draws (``PlanCache``).
"""

from __future__ import annotations

import math

import numpy as np

from rlci._jit import compiled

SHORT = -1
"""Class of an entry whose history is shorter than ``min_history``: the unvisited interval."""
RECENTRE = -2
"""Class of an entry moved with its history's mean (``width_refresh`` > 1)."""
NORMAL = -3
"""Class of an entry given the closed-form normal interval."""


@compiled
def dirty_keys(
    idx: np.ndarray,
    rows: np.ndarray,
    n_weights: int,
    fresh: np.ndarray,
    low: np.ndarray,
    stale_nan_low: bool,
    calls: np.ndarray,
) -> np.ndarray:
    """Count a call for each run of ``rows``; the sorted distinct dirty keys of ``idx`` (Q, P).

    Row q of ``idx`` belongs to run ``rows[q]``. A key is dirty if it is not fresh (or,
    with ``stale_nan_low``, its cached ``low`` is NaN: the ideal bootstrap's upper-only).
    """
    fresh_f = fresh.ravel()
    low_f = low.ravel()
    keys = np.empty(idx.size, dtype=np.int64)
    n = 0
    for q in range(idx.shape[0]):
        r = rows[q]
        calls[r] += 1
        for p in range(idx.shape[1]):
            key = r * n_weights + idx[q, p]
            if not fresh_f[key] or (stale_nan_low and math.isnan(low_f[key])):
                keys[n] = key
                n += 1
    found = np.sort(keys[:n])
    distinct = 0
    for i in range(n):
        if i == 0 or found[i] != found[i - 1]:
            found[distinct] = found[i]
            distinct += 1
    return found[:distinct]


@compiled
def gather(values: np.ndarray, idx: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """values[rows[q], idx[q, p]] as (Q, P)."""
    out = np.empty(idx.shape)
    for q in range(idx.shape[0]):
        for p in range(idx.shape[1]):
            out[q, p] = values[rows[q], idx[q, p]]
    return out


@compiled
def grid_floor(grid: np.ndarray, n: int) -> int:
    """Index of the largest grid length <= n (n >= grid[0])."""
    g = 0
    while g + 1 < grid.size and grid[g + 1] <= n:
        g += 1
    return g


@compiled
def classify_dirty(
    keys: np.ndarray,
    n_weights: int,
    slot: np.ndarray,
    filled: np.ndarray,
    since: np.ndarray,
    low: np.ndarray,
    window: int,
    min_history: int,
    grid: np.ndarray,
    width_refresh: int,
    normal: bool,
    recentre_needs_low: bool,
    n_runs: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each dirty key's class and the plans the call needs: (class (K,), need (G, R), sizes (G,)).

    Class: SHORT, NORMAL, RECENTRE, or the grid index g >= 0 of a bootstrap of its last
    grid[g] values; ``need[g, r]``: run r has a bootstrap of grid length g in this call;
    ``sizes[g]``: how many.
    """
    slot_f = slot.ravel()
    since_f = since.ravel()
    low_f = low.ravel()
    classes = np.empty(keys.size, dtype=np.int64)
    need = np.zeros((grid.size, n_runs), dtype=np.bool_)
    sizes = np.zeros(grid.size, dtype=np.int64)
    for k in range(keys.size):
        key = keys[k]
        row = slot_f[key]
        n = min(filled[row], window) if row >= 0 else 0
        if n < min_history:
            classes[k] = SHORT
        elif normal:
            classes[k] = NORMAL
        elif since_f[key] < width_refresh and not (recentre_needs_low and math.isnan(low_f[key])):
            classes[k] = RECENTRE
        else:
            g = grid_floor(grid, n)
            classes[k] = g
            need[g, key // n_weights] = True
            sizes[g] += 1
    return classes, need, sizes
