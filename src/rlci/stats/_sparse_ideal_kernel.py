"""The sparse estimator's compiled ideal bootstrap: each dirty window by the ideal kernel.

With ``n_resamples=None`` a history's bounds are :func:`ideal_window_interval` of its last
g values (g its grid length, or its own length under ``partial="exact"``), the ideal (B ->
infinity) moving-block bootstrap compiled in :mod:`rlci.stats._ideal_kernels`. That
module is imported by name where the build has it (:data:`AVAILABLE`); without it the
estimator keeps its numpy path for the ideal bootstrap. The unvisited and re-centred
weights of such a call are served by :func:`rlci.stats._sparse_bounds_kernels.compute_bounds`.
"""

from __future__ import annotations

import importlib
from typing import Any

import numpy as np

from rlci._jit import compiled, pairwise_sum
from rlci.stats._sparse_bounds_kernels import extreme_or_constant
from rlci.stats._sparse_history_kernels import window_into

try:  # by name: a build without the compiled ideal bootstrap still imports this module
    _IDEAL: Any = importlib.import_module("rlci.stats._ideal_kernels")
except ImportError:
    _IDEAL = None

AVAILABLE = _IDEAL is not None
"""Whether this build has :mod:`rlci.stats._ideal_kernels` (else the numpy path serves)."""

ideal_window_interval: Any = None if _IDEAL is None else _IDEAL.ideal_window_interval
"""``(window, block_length, alpha, method, need_low) -> (low, high, center)``; None without it."""


@compiled
def ideal_bounds(
    keys: np.ndarray,
    classes: np.ndarray,
    history: np.ndarray,
    filled: np.ndarray,
    slot: np.ndarray,
    since: np.ndarray,
    fresh: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    center: np.ndarray,
    grid: np.ndarray,
    block_lengths: np.ndarray,
    alpha: float,
    method: int,
    need_low: bool,
) -> None:
    """The ideal-bootstrap bounds of the keys of class g >= 0 (their last grid[g] values).

    Without ``need_low`` only the upper bound's quantile is computed and ``low`` is NaN
    (a later ``interval`` bootstraps the weight again, in full, or re-centres it only once
    its ``low`` is known), unless a window of the call needs a power-of-two rescaling:
    the numpy path then computes every bound of the call in full, and so does this.
    """
    window = history.shape[1]
    slot_f, since_f, fresh_f = slot.ravel(), since.ravel(), fresh.ravel()
    low_f, high_f, center_f = low.ravel(), high.ravel(), center.ravel()
    x = np.empty(window)
    if not need_low:
        need_low = _any_extreme(keys, classes, history, filled, slot_f, grid, x)
    for k in range(keys.size):
        c = classes[k]
        if c < 0:
            continue
        key = keys[k]
        row = slot_f[key]
        length = grid[c]
        window_into(x, history, row, filled[row], length)
        bounds = ideal_window_interval(x[:length], block_lengths[c], alpha, method, need_low)
        low_f[key] = bounds[0]
        high_f[key] = bounds[1]
        center_f[key] = bounds[2]
        since_f[key] = 0
        fresh_f[key] = True


@compiled
def _any_extreme(
    keys: np.ndarray,
    classes: np.ndarray,
    history: np.ndarray,
    filled: np.ndarray,
    slot_f: np.ndarray,
    grid: np.ndarray,
    x: np.ndarray,
) -> bool:
    """Whether a window of class g >= 0 needs a power-of-two rescaling (x is scratch)."""
    for k in range(keys.size):
        c = classes[k]
        if c < 0:
            continue
        row = slot_f[keys[k]]
        length = grid[c]
        window_into(x, history, row, filled[row], length)
        if extreme_or_constant(x, length, pairwise_sum(x, 0, length) / length)[0]:
            return True
    return False
