"""Compiled kernels of the sparse-weight estimator's level-shift detector.

:func:`rlci.stats.level_shift_test`'s forecast statistic for one window
(:func:`forecast_statistic`, bit for bit that of :mod:`rlci.stats._change`), and its
alarms over the histories of many weights (:func:`level_shift_alarms`).
"""

from __future__ import annotations

import math

import numpy as np

from rlci._jit import compiled, pairwise_sum
from rlci.stats._sparse_common import einsum_dot, power_of_two_scale
from rlci.stats._sparse_history_kernels import window_into


@compiled
def forecast_statistic(x: np.ndarray, n: int, recent: int) -> float:
    """t of :func:`rlci.stats._change.forecast_statistic` for the window x[:n], bit for bit
    (on the window divided by a power of two near its largest magnitude, as there)."""
    peak = 0.0
    for i in range(n):
        peak = max(peak, abs(x[i]))
    x = x[:n] / power_of_two_scale(peak)
    k = n - recent
    z_bar = pairwise_sum(x, 0, k - 1) / (k - 1)
    y_bar = pairwise_sum(x, 1, k - 1) / (k - 1)
    zc = np.empty(k - 1)
    yc = np.empty(k - 1)
    for i in range(k - 1):
        zc[i] = x[i] - z_bar
        yc[i] = x[i + 1] - y_bar
    s_zz = einsum_dot(zc, 0, zc, 0, k - 1)
    flat = s_zz == 0.0
    safe_zz = 1.0 if flat else s_zz
    b = 0.0 if flat else einsum_dot(zc, 0, yc, 0, k - 1) / safe_zz
    for i in range(k - 1):
        yc[i] = yc[i] - b * zc[i]  # the residuals
    s2 = einsum_dot(yc, 0, yc, 0, k - 1) / (k - 3)
    b_tilde = b + (1.0 + 3.0 * b) / (k - 1)
    if b_tilde < -1.0:
        b_tilde = -1.0
    elif b_tilde > 1.0:
        b_tilde = 1.0
    a_tilde = y_bar - b_tilde * z_bar
    errors = np.empty(recent)
    for i in range(recent):
        errors[i] = x[k + i] - (a_tilde + b_tilde * x[k - 1 + i])
    total = pairwise_sum(errors, 0, recent)
    lever = 0.0
    if not flat:
        gap = pairwise_sum(x, k - 1, recent) - recent * z_bar
        lever = gap * gap / safe_zz
    scale = math.sqrt(s2 * (recent + recent**2 / (k - 1) + lever))
    if scale > 0.0:
        t = total / scale
    elif total > 0.0:
        t = np.inf
    elif total < 0.0:
        t = -np.inf
    else:
        t = np.nan  # sign(0) * inf, or NaN: replaced below where total == 0
    if scale == 0.0 and total == 0.0:
        t = 0.0
    return t


@compiled
def level_shift_alarms(
    history: np.ndarray,
    slot: np.ndarray,
    filled: np.ndarray,
    keys: np.ndarray,
    recent: int,
    min_length: int,
    critical: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """("less" alarm, t) of each key's last min(n, w) values; never for n < min_length.

    ``critical[n]`` is Student's t critical value for a window of n (df = n - recent - 3).
    Untested keys get t = NaN.
    """
    window = history.shape[1]
    slot_f = slot.ravel()
    x = np.empty(window)
    alarm = np.zeros(keys.size, dtype=np.bool_)
    stats = np.full(keys.size, np.nan)
    for k in range(keys.size):
        row = slot_f[keys[k]]
        if row < 0:
            continue
        n = min(filled[row], window)
        if n < min_length:
            continue
        window_into(x, history, row, filled[row], n)
        stats[k] = forecast_statistic(x, n, recent)
        alarm[k] = stats[k] < critical[n]
    return alarm, stats
