"""The value histories of the sparse estimator: a pool of ring buffers, one per changed weight."""

from __future__ import annotations

from typing import Any

import numpy as np

from rlci._typing import BoolArray, FloatArray, IntArray
from rlci.stats import _sparse_history_kernels as kernels

_NEVER = kernels.NEVER
"""``since`` of a weight never bootstrapped."""


class Histories:
    """The last ``window`` values of each (run, weight) that changed, and its current value.

    Histories are stored only for weights that have changed at least once, as rows of a
    pool of float64 ring buffers of length w that grows by doubling. Keys are flat
    ``run * n_weights + weight`` indices. Appends, lengths, windows and forgetting are
    loops of :mod:`rlci.stats._sparse_history_kernels` (one call each, not a dozen numpy calls on
    a few hundred values).

    Attributes
    ----------
    current : ndarray (R, n_weights)
        Each weight's current value (its initial value until its first change).
    slot : ndarray of int64 (R, n_weights)
        Its row in the pool, -1 before its first change.
    history, filled : ndarrays (rows, w) and (rows,)
        The ring rows and how many values each row has received.
    since : ndarray of int32 (R, n_weights)
        Values appended since the weight's last bootstrap (a large value before the first).
    """

    def __init__(self, current: FloatArray, window: int) -> None:
        self.window = window
        self.current = current
        self.slot = np.full(current.shape, -1, dtype=np.int64)
        # np.zeros maps pages lazily: a generous first capacity costs no memory until used
        # and saves the early regrowth copies (the pool doubles beyond it).
        capacity = min(current.size, max(64, 2**22 // window))
        self.history = np.zeros((capacity, window))
        self.filled = np.zeros(capacity, dtype=np.int64)
        self.since = np.full(current.shape, _NEVER, dtype=np.int32)
        self._n_slots = 0

    def state(self) -> dict[str, Any]:
        """The histories as arrays (only the used pool rows), for :meth:`set_state`."""
        n = self._n_slots
        return {
            "current": self.current.copy(),
            "slot": self.slot.copy(),
            "history": self.history[:n].copy(),
            "filled": self.filled[:n].copy(),
            "since": self.since.copy(),
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`state` of a pool of the same shape and window."""
        current = np.asarray(state["current"], dtype=np.float64)
        history = np.asarray(state["history"], dtype=np.float64)
        if current.shape != self.current.shape or history.shape[1:] != (self.window,):
            raise ValueError(
                f"state is for {current.shape} weights and window {history.shape[1:]}; "
                f"this pool holds {self.current.shape} and window {self.window}"
            )
        n = history.shape[0]
        self.current[...] = current
        self.slot = np.asarray(state["slot"], dtype=np.int64).copy()
        self.since = np.asarray(state["since"], dtype=np.int32).copy()
        capacity = max(n, self.history.shape[0])
        self.history = np.zeros((capacity, self.window))
        self.history[:n] = history
        self.filled = np.zeros(capacity, dtype=np.int64)
        self.filled[:n] = np.asarray(state["filled"], dtype=np.int64)
        self._n_slots = n

    def filled_of(self, runs: IntArray, weights: IntArray) -> tuple[IntArray, IntArray]:
        """The pool rows (-1: none) and the values received of the given (run, weight)s."""
        keys = runs * self.current.shape[-1] + weights
        slots: IntArray
        filled: IntArray
        slots, filled = kernels.filled_of(self.slot.reshape(-1), self.filled, keys)
        return slots, filled

    def windows(self, slots: IntArray, filled: IntArray, length: int) -> FloatArray:
        """The last ``length`` values of each history (K, length), oldest first."""
        windows: FloatArray = kernels.windows_of(self.history, slots, filled, length)
        return windows

    def forget(self, runs: IntArray, fresh: BoolArray) -> None:
        """Empty every history of the ``runs`` (their rows stay theirs; values are kept).

        The rows are zeroed as well as their counts: a partly refilled ring must hold 0 in
        its unused tail, as a new one does. Their weights are marked stale in ``fresh``
        (R, n_weights).
        """
        kernels.forget_runs(self.slot, self.history, self.filled, self.since, fresh, runs)

    def record(self, keys: IntArray, vals: FloatArray, fresh: BoolArray) -> int:
        """Append the values that differ from the current ones; return how many did.

        A key listed more than once is appended in the given order, each entry compared
        with the value before the call. Each changed key is marked stale in ``fresh``
        (R * n_weights, flat).
        """
        while True:
            changed, rows = kernels.record_values(
                self.current.reshape(-1), self.slot.reshape(-1), self.since.reshape(-1),
                fresh, self.history, self.filled, self._n_slots, keys, vals,
            )  # fmt: skip
            if changed >= 0:
                self._n_slots = rows
                return int(changed)
            self._grow(rows)  # too few free rows: nothing was changed

    def _grow(self, needed: int) -> None:
        """Room for ``needed`` history rows, growing the pool by doubling."""
        capacity = max(needed, 2 * self.history.shape[0])
        grown = np.zeros((capacity, self.window))
        grown[: self._n_slots] = self.history[: self._n_slots]
        filled = np.zeros(capacity, dtype=np.int64)
        filled[: self._n_slots] = self.filled[: self._n_slots]
        self.history, self.filled = grown, filled
