"""Compiled kernels of the sparse-weight estimator's history pool: appends, windows, forgetting.

The loops behind :class:`rlci.stats._histories.Histories`: each weight that ever changed
owns a row of a ring buffer of its last w values (``history``), with the count of values
it received (``filled``); :func:`window_into` reads a row's last values for the query
path and the level-shift detector.
"""

from __future__ import annotations

import numpy as np

from rlci._jit import compiled

NEVER = np.int32(np.iinfo(np.int32).max)
"""``since`` of a weight never bootstrapped (as in :mod:`rlci.stats._histories`)."""


@compiled
def record_values(
    current: np.ndarray,
    slot: np.ndarray,
    since: np.ndarray,
    fresh: np.ndarray,
    history: np.ndarray,
    filled: np.ndarray,
    n_slots: int,
    keys: np.ndarray,
    vals: np.ndarray,
) -> tuple[int, int]:
    """Append the values that differ from the current ones, in order; (changed, rows used).

    ``current``, ``slot``, ``since`` and ``fresh`` are flat (R * n_weights). An entry is a
    change if it differs from the weight's value *before* the call (a key listed twice is
    compared twice with that value, as the numpy rounds did). If the pool has too few
    free rows nothing is changed and (-1, rows needed) is returned: grow and call again.
    """
    m = keys.size
    window = history.shape[1]
    changed = np.empty(m, dtype=np.bool_)
    needed = 0
    for i in range(m):
        key = keys[i]
        changed[i] = vals[i] != current[key]
        if changed[i] and slot[key] == -1:
            slot[key] = -2  # counted once; restored below
            needed += 1
    for i in range(m):
        if slot[keys[i]] == -2:
            slot[keys[i]] = -1
    if n_slots + needed > history.shape[0]:
        return -1, n_slots + needed
    count = 0
    for i in range(m):
        if not changed[i]:
            continue
        key = keys[i]
        row = slot[key]
        if row < 0:
            row = n_slots
            n_slots += 1
            slot[key] = row
        f = filled[row]
        history[row, f % window] = vals[i]
        filled[row] = f + 1
        current[key] = vals[i]
        if since[key] < NEVER:
            since[key] += 1
        fresh[key] = False
        count += 1
    return count, n_slots


@compiled
def filled_of(
    slot: np.ndarray, filled: np.ndarray, keys: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Pool rows (-1: none) and values received of flat keys."""
    rows = np.empty(keys.size, dtype=np.int64)
    counts = np.zeros(keys.size, dtype=np.int64)
    for i in range(keys.size):
        rows[i] = slot[keys[i]]
        if rows[i] >= 0:
            counts[i] = filled[rows[i]]
    return rows, counts


@compiled
def windows_of(
    history: np.ndarray, slots: np.ndarray, filled: np.ndarray, length: int
) -> np.ndarray:
    """The last ``length`` values of each history row (K, length), oldest first."""
    window = history.shape[1]
    out = np.empty((slots.size, length))
    for k in range(slots.size):
        start = filled[k] - length
        for t in range(length):
            out[k, t] = history[slots[k], (start + t) % window]
    return out


@compiled
def forget_runs(
    slot: np.ndarray,
    history: np.ndarray,
    filled: np.ndarray,
    since: np.ndarray,
    fresh: np.ndarray,
    runs: np.ndarray,
) -> None:
    """Zero the rows and counts of every history of ``runs``; mark their weights stale."""
    for r in runs:
        for j in range(slot.shape[1]):
            row = slot[r, j]
            if row >= 0:
                history[row, :] = 0.0
                filled[row] = 0
            since[r, j] = NEVER
            fresh[r, j] = False


@compiled
def window_into(out: np.ndarray, history: np.ndarray, row: int, filled: int, length: int) -> None:
    """The last ``length`` values of ring ``row`` into out[:length], oldest first."""
    window = history.shape[1]
    start = (filled - length) % window
    head = min(length, window - start)  # up to the end of the ring, then from its start
    ring = history[row]
    for t in range(head):
        out[t] = ring[start + t]
    for t in range(head, length):
        out[t] = ring[t - head]
