"""Sparse eligibility traces for R runs: per-run lists of the traced weights, compiled.

The traces of all runs live in one flat array ``values`` indexed like the agent's flat
weights (run ``r``, action ``a``, feature ``i`` at ``r * A * d + a * d + i``), plus one extra
"sink" slot at the end that always holds 0. Which entries are non-zero is kept in a padded
per-run list ``slots`` (R, capacity) of flat indices; unused slots point at the sink.

A trace is dropped (its slot freed, its value reset to 0) when it decays below ``cutoff``
(Sutton's tile-coding Sarsa(lambda) code uses 0.01, the default of the agent); this is what
makes the cost of a step proportional to the number of traced weights,
about ``T * log(cutoff) / log(gamma * lambda)`` per run, and not to the table size. Freed
slots are left as holes (pointing at the sink) and the lists are compacted only when a list
might overflow, so compaction is rare and amortised; the order of a run's list never changes
a number (each weight is listed once).

:class:`SparseTraces` holds the arrays; the per-run rules are numba functions on them, called
from the agent's compiled step (:mod:`rlci.agents._kernels`).
"""

from __future__ import annotations

import numpy as np

from rlci._jit import compiled
from rlci._typing import BoolArray, FloatArray, IntArray


class SparseTraces:
    """Eligibility traces of ``n_runs`` runs over ``n_weights`` weights each (flat layout)."""

    def __init__(self, n_runs: int, n_weights: int, *, cutoff: float, capacity: int) -> None:
        self.n_runs = n_runs
        self.n_weights = n_weights
        self.cutoff = cutoff
        self.sink = n_runs * n_weights
        self.values: FloatArray = np.zeros(self.sink + 1)
        self.listed: BoolArray = np.zeros(self.sink + 1, dtype=bool)
        self.slots: IntArray = np.full((n_runs, capacity), self.sink, dtype=np.intp)
        self.used: IntArray = np.zeros(n_runs, dtype=np.intp)  # slots used, holes included

    def clear(self, rows: IntArray) -> None:
        """Zero every trace of the runs ``rows`` (a new episode)."""
        clear_rows(rows, self.values, self.listed, self.slots, self.used, self.sink)

    def grow(self) -> None:
        """Double the capacity of every run's list (when a compaction leaves too little room)."""
        pad = np.full((self.n_runs, self.slots.shape[1]), self.sink, dtype=np.intp)
        self.slots = np.concatenate([self.slots, pad], axis=1)


@compiled
def clear_rows(
    rows: IntArray,
    values: FloatArray,
    listed: BoolArray,
    slots: IntArray,
    used: IntArray,
    sink: int,
) -> None:
    """Zero and unlist every trace of the runs ``rows``."""
    for r in rows:
        for j in range(used[r]):
            slot = slots[r, j]
            values[slot] = 0.0
            listed[slot] = False
            slots[r, j] = sink
        used[r] = 0
    values[sink] = 0.0
    listed[sink] = False


@compiled
def make_room(rows: IntArray, room: int, slots: IntArray, used: IntArray, sink: int) -> bool:
    """Ensure each of ``rows`` can list ``room`` more weights; False if the lists must grow.

    When a list might overflow, every run's live slots move to the front, in order (a stable
    compaction); the lists must grow when the longest then holds more than half the capacity
    less ``room``.
    """
    capacity = slots.shape[1]
    overflow = False
    for r in rows:
        if used[r] + room > capacity:
            overflow = True
    if not overflow:
        return True
    longest = 0
    for r in range(slots.shape[0]):
        live = 0
        for j in range(used[r]):
            if slots[r, j] != sink:
                slots[r, live] = slots[r, j]
                live += 1
        for j in range(live, used[r]):
            slots[r, j] = sink
        used[r] = live
        longest = max(longest, live)
    return bool(2 * (longest + room) <= capacity)


@compiled
def visit(
    r: int,
    flat: IntArray,
    accumulating: bool,
    unique: bool,
    values: FloatArray,
    listed: BoolArray,
    slots: IntArray,
    used: IntArray,
) -> None:
    """The trace update of the weights ``flat`` (T,) of (s_t, a_t) of run ``r``.

    Replacing, z_i <- 1, or accumulating, z_i <- z_i + 1 once per occurrence (a hashed index
    listed twice is one feature of value 2); Sutton and Barto (2018), section 12.7. New
    weights are listed in the order of ``flat`` (sorted, if its entries may repeat). The
    caller has made room (:func:`make_room`).
    """
    order = flat if unique else np.sort(flat)
    for t in range(order.shape[0]):
        slot = order[t]
        if not listed[slot]:
            listed[slot] = True
            slots[r, used[r]] = slot
            used[r] += 1
    for t in range(flat.shape[0]):
        slot = flat[t]
        values[slot] = values[slot] + 1.0 if accumulating else 1.0


@compiled
def decay_slot(
    r: int,
    j: int,
    slot: int,
    decayed: float,
    cutoff: float,
    values: FloatArray,
    listed: BoolArray,
    slots: IntArray,
    sink: int,
) -> None:
    """Store the trace ``decayed`` = gamma lambda_t z of run ``r``'s list entry ``j``,
    dropped (0, unlisted, the entry freed) below ``cutoff``.

    As :func:`rlci.agents.rules.decay_traces`; traces of binary features are >= 0, so the
    dropped ones are exactly those that became 0 (none are dropped when ``cutoff`` is 0).
    """
    if cutoff > 0.0 and abs(decayed) < cutoff:
        decayed = 0.0
    values[slot] = decayed
    if cutoff > 0.0 and decayed == 0.0:
        listed[slot] = False
        slots[r, j] = sink
