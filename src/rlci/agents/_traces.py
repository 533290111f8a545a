"""Sparse eligibility traces for R runs: per-run lists of the traced weights, compiled.

Run ``r``'s traces are a padded list: ``slots[r, j]`` is the flat index of a traced weight
(run ``r``, action ``a``, feature ``i`` at ``r * A * d + a * d + i``, as the agent's flat
weights) and ``values[r, j]`` its trace; unused entries point at the "sink", the extra
weight after the last one, and hold 0. ``position`` maps a flat index to its entry plus one
(0: not listed), so that a visit finds its trace without a search. The values live in the
list, not in a dense array, so the pass over a run's traces reads them in order and touches
only the weights themselves at scattered places.

A trace is dropped (its entry freed, its value reset to 0) when it decays below ``cutoff``
(Sutton's tile-coding Sarsa(lambda) code uses 0.01, the default of the agent); this is what
makes the cost of a step proportional to the number of traced weights,
about ``T * log(cutoff) / log(gamma * lambda)`` per run, and not to the table size. Freed
entries are left as holes (pointing at the sink) and the lists are compacted only when a
list might overflow, so compaction is rare and amortised; the order of a run's list never
changes a number (each weight is listed once).

:class:`SparseTraces` holds the arrays; the per-run rules are numba functions on them, called
from the agent's compiled step (:mod:`rlci.agents._kernels`).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from rlci._jit import compiled
from rlci._typing import FloatArray, IntArray

Int32Array = npt.NDArray[np.int32]


class SparseTraces:
    """Eligibility traces of ``n_runs`` runs over ``n_weights`` weights each (flat layout)."""

    def __init__(self, n_runs: int, n_weights: int, *, cutoff: float, capacity: int) -> None:
        self.n_runs = n_runs
        self.n_weights = n_weights
        self.cutoff = cutoff
        self.sink = n_runs * n_weights
        self.slots: IntArray = np.full((n_runs, capacity), self.sink, dtype=np.intp)
        self.values: FloatArray = np.zeros((n_runs, capacity))
        self.position: Int32Array = np.zeros(self.sink + 1, dtype=np.int32)
        self.used: IntArray = np.zeros(n_runs, dtype=np.intp)  # entries used, holes included

    def clear(self, rows: IntArray) -> None:
        """Zero every trace of the runs ``rows`` (a new episode)."""
        clear_rows(rows, self.values, self.position, self.slots, self.used, self.sink)

    def grow(self) -> None:
        """Double the capacity of every run's list (when a compaction leaves too little room)."""
        capacity = self.slots.shape[1]
        pad = np.full((self.n_runs, capacity), self.sink, dtype=np.intp)
        self.slots = np.concatenate([self.slots, pad], axis=1)
        self.values = np.concatenate([self.values, np.zeros((self.n_runs, capacity))], axis=1)

    def dense(self) -> FloatArray:
        """Every weight's trace, flat (R * n_weights,): 0 where none is listed."""
        dense = np.zeros(self.sink + 1)
        dense[self.slots] = self.values  # holes write 0 to the sink
        return dense[:-1]

    def load(self, dense: FloatArray, slots: IntArray, used: IntArray) -> None:
        """Restore lists ``slots`` (R, capacity) with ``used`` (R,) and their weights' traces
        from the flat ``dense`` (as :meth:`dense` returns)."""
        self.slots = np.asarray(slots, dtype=np.intp).copy()
        self.used = np.asarray(used, dtype=np.intp).copy()
        self.values = np.append(np.asarray(dense, dtype=np.float64), 0.0)[self.slots]
        self.position[:] = 0
        rows, entries = np.nonzero(self.slots != self.sink)
        self.position[self.slots[rows, entries]] = entries + 1

    def n_listed(self) -> IntArray:
        """Listed (non-dropped) traces per run."""
        listed: IntArray = (self.slots != self.sink).sum(axis=1)
        return listed


@compiled
def clear_rows(
    rows: IntArray,
    values: FloatArray,
    position: Int32Array,
    slots: IntArray,
    used: IntArray,
    sink: int,
) -> None:
    """Zero and unlist every trace of the runs ``rows``."""
    for r in rows:
        for j in range(used[r]):
            position[slots[r, j]] = 0
            values[r, j] = 0.0
            slots[r, j] = sink
        used[r] = 0
    position[sink] = 0


@compiled
def make_room(
    rows: IntArray,
    room: int,
    values: FloatArray,
    position: Int32Array,
    slots: IntArray,
    used: IntArray,
    sink: int,
) -> bool:
    """Ensure each of ``rows`` can list ``room`` more weights; False if the lists must grow.

    When a list might overflow, every run's live entries move to the front, in order (a
    stable compaction); the lists must grow when the longest then holds more than half the
    capacity less ``room``.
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
            slot = slots[r, j]
            if slot != sink:
                slots[r, live] = slot
                values[r, live] = values[r, j]
                position[slot] = live + 1
                live += 1
        for j in range(live, used[r]):
            slots[r, j] = sink
            values[r, j] = 0.0
        used[r] = live
        longest = max(longest, live)
    return bool(2 * (longest + room) <= capacity)


@compiled(inline="always")
def visit(
    r: int,
    flat: IntArray,
    accumulating: bool,
    unique: bool,
    values: FloatArray,
    position: Int32Array,
    slots: IntArray,
    used: IntArray,
    scratch: IntArray,
) -> None:
    """The trace update of the weights ``flat`` (T,) of (s_t, a_t) of run ``r``.

    Replacing, z_i <- 1, or accumulating, z_i <- z_i + 1 once per occurrence (a hashed index
    listed twice is one feature of value 2); Sutton and Barto (2018), section 12.7. New
    weights are listed in the order of ``flat`` (sorted into ``scratch`` (T,), if its
    entries may repeat). The caller has made room (:func:`make_room`).
    """
    order = flat if unique else _sorted_into(flat, scratch)
    for t in range(order.shape[0]):
        slot = order[t]
        if position[slot] == 0:
            j = used[r]
            slots[r, j] = slot
            values[r, j] = 0.0
            position[slot] = j + 1
            used[r] = j + 1
    for t in range(flat.shape[0]):
        j = position[flat[t]] - 1
        values[r, j] = values[r, j] + 1.0 if accumulating else 1.0


@compiled(inline="always")
def _sorted_into(values: IntArray, out: IntArray) -> IntArray:
    """``values`` in ascending order, written to ``out``: an insertion sort, for the T
    entries of one step (no allocation, unlike ``np.sort``)."""
    for i in range(values.shape[0]):
        value = values[i]
        j = i
        while j > 0 and out[j - 1] > value:
            out[j] = out[j - 1]
            j -= 1
        out[j] = value
    return out


@compiled(inline="always")
def zero_trace(r: int, slot: int, values: FloatArray, position: Int32Array) -> None:
    """z_i <- 0 for weight ``slot`` of run ``r`` if it is traced (it stays listed until the
    decay drops it)."""
    j = position[slot]
    if j:
        values[r, j - 1] = 0.0


@compiled
def decayed_trace(z: float, factor: float, cutoff: float) -> float:
    """gamma lambda_t z, or 0 below ``cutoff`` (the trace is then dropped: its entry freed).

    As :func:`rlci.agents.rules.decay_traces`; traces of binary features are >= 0, so the
    dropped ones are exactly those that become 0 (none are dropped when ``cutoff`` is 0).
    A scalar rule: the pass over a run's list writes the entry itself, because a helper
    taking the list's arrays would count references to them on every entry.
    """
    decayed = z * factor
    if cutoff > 0.0 and abs(decayed) < cutoff:
        return 0.0
    return decayed
