"""The exact route of the ideal block bootstrap, compiled (numba): the walk over multisets.

:func:`exact_quantile` is the route of :func:`rlci.stats._ideal_kernels.quantiles_into` when
C(N + M - 1, M) <= EXACT_MAX_MULTISETS: the quantile of the multinomial distribution of
T* over the multisets of M picks from the N block means, with the midpoint on flats of F.

It walks the multisets in increasing order of their sums instead of
enumerating them all: every non-decreasing index sequence i_1 <= ... <= i_M of the sorted
block means except (0, ..., 0) has one parent, itself with its first non-zero index
decreased by one, whose sum is no larger; so each sequence has at most two children (set
the last leading zero to 1, or increase the first non-zero index) and a heap of the
frontier pops the multisets in sorted order of their sums, each once, with its
multinomial weight M! / prod c_j! updated by one ratio per step. The walk stops at the
atom where the integer mass reaches p N^M (and peeks at the next atom for the flat
rule), so it visits about p C multisets from the nearer tail (about 5% of them at
p = 0.025) instead of all C. Ties need no care: the quantile and the flat rule depend on
the atoms only through F, not on the order of equal atoms.

A name in parentheses in a kernel's docstring is the function of the numpy oracle
(tests/stats/ideal_reference.py) that the kernel transcribes.
"""

from __future__ import annotations

import numpy as np

from rlci._jit import compiled
from rlci._typing import FloatArray

_jit = compiled(error_model="numpy")  # IEEE division (inf, NaN), as numpy
_inline = compiled(error_model="numpy", inline="always")  # no call, no refcounts


@_inline
def _heap_push(keys: FloatArray, ids: np.ndarray, size: int, key: float, node: int) -> None:
    """Push ``node`` with ``key`` on the binary min-heap (keys, ids) holding ``size``."""
    i = size
    while i > 0:
        parent = (i - 1) >> 1
        if keys[parent] <= key:
            break
        keys[i] = keys[parent]
        ids[i] = ids[parent]
        i = parent
    keys[i] = key
    ids[i] = node


@_inline
def _heap_drop_top(keys: FloatArray, ids: np.ndarray, size: int) -> None:
    """Remove the top of the binary min-heap (keys, ids) holding ``size`` >= 1."""
    size -= 1
    key = keys[size]
    node = ids[size]
    i = 0
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        if child + 1 < size and keys[child + 1] < keys[child]:
            child += 1
        if keys[child] >= key:
            break
        keys[i] = keys[child]
        ids[i] = ids[child]
        i = child
    keys[i] = key
    ids[i] = node


@_jit
def _grown(array: np.ndarray, capacity: int) -> np.ndarray:
    """A copy of the 1-d ``array`` extended to ``capacity`` (the new entries unset)."""
    out = np.empty(capacity, dtype=array.dtype)
    out[: array.size] = array
    return out


@_jit
def exact_quantile(values: FloatArray, n_blocks: int, p: float, upper: bool) -> float:
    """F^{-1}(p) of T* = mean of M picks from the block means, exactly (_exact_quantiles).

    ``values`` are sorted ascending. The multisets are visited in increasing order of their
    sums (see the module docstring) from the lower tail, or, for ``upper``, in decreasing
    order (increasing order of the negated values). F^{-1}(p) is the smallest atom x whose
    cumulative integer weight reaches p N^M - 1e-9 N^M; where it is p N^M (to 1e-9 N^M) and
    a larger atom follows, the midpoint of x and that atom.
    """
    n_values = values.size
    m = n_blocks
    walk = np.empty(n_values)
    for j in range(n_values):
        walk[j] = -values[n_values - 1 - j] if upper else values[j]
    total = 1.0
    for _ in range(m):
        total *= n_values  # N^M, exact while below 2^53 (C <= EXACT_MAX_MULTISETS)
    target = p * total
    tolerance = 1e-9 * total
    threshold = target - tolerance
    # node k: its index sequence sequence[k m : (k + 1) m] (sorted), its sum, its
    # multinomial weight and its first non-zero position (m: none). About 2 p C nodes are
    # made before the walk ends: start small, double when full.
    capacity = 256
    sequence = np.empty(capacity * m, dtype=np.int32)
    sums = np.empty(capacity)
    weight = np.empty(capacity, dtype=np.int64)
    lead = np.empty(capacity, dtype=np.int64)
    keys = np.empty(capacity)
    ids = np.empty(capacity, dtype=np.int64)
    for i in range(m):
        sequence[i] = 0
    sums[0] = walk[0] * m
    weight[0] = 1
    lead[0] = m
    keys[0] = sums[0]
    ids[0] = 0
    size = 1
    nodes = 1
    mass = 0.0  # the weight walked so far (below, or for ``upper`` above, the atom)
    previous = 0.0
    while size > 0:
        node = ids[0]
        _heap_drop_top(keys, ids, size)
        size -= 1
        if nodes + 2 > capacity:
            capacity *= 2
            sequence = _grown(sequence, capacity * m)
            sums = _grown(sums, capacity)
            weight = _grown(weight, capacity)
            lead = _grown(lead, capacity)
            keys = _grown(keys, capacity)
            ids = _grown(ids, capacity)
        f = lead[node]
        base = node * m
        # child 1: the last leading zero becomes 1 (c_0 = f zeros, c_1 ones follow)
        if f >= 1 and n_values >= 2:
            ones = 0
            while f + ones < m and sequence[base + f + ones] == 1:
                ones += 1
            into = nodes * m
            for i in range(m):
                sequence[into + i] = sequence[base + i]
            sequence[into + f - 1] = 1
            sums[nodes] = sums[node] + (walk[1] - walk[0])
            weight[nodes] = weight[node] * f // (ones + 1)
            lead[nodes] = f - 1
            _heap_push(keys, ids, size, sums[nodes], nodes)
            size += 1
            nodes += 1
        # child 2: the first non-zero index a goes up by one, if a occurs once (the
        # sequence stays sorted); then c_a = 1 and c_{a+1} is the run of a + 1 after it
        if f < m:
            a = sequence[base + f]
            if a + 1 < n_values and (f + 1 == m or sequence[base + f + 1] > a):
                nexts = 0
                while f + 1 + nexts < m and sequence[base + f + 1 + nexts] == a + 1:
                    nexts += 1
                into = nodes * m
                for i in range(m):
                    sequence[into + i] = sequence[base + i]
                sequence[into + f] = a + 1
                sums[nodes] = sums[node] + (walk[a + 1] - walk[a])
                weight[nodes] = weight[node] // (nexts + 1)
                lead[nodes] = f
                _heap_push(keys, ids, size, sums[nodes], nodes)
                size += 1
                nodes += 1
        w = float(weight[node])
        if upper:
            value = -sums[node] / m
            reached = total - mass  # cumulative weight up to and including this atom
            if reached - w < threshold or size == 0:
                if abs(reached - target) <= tolerance and mass > 0.0 and previous > value:
                    return float(0.5 * (value + previous))
                return float(value)
            previous = value
        else:
            value = sums[node] / m
            reached = mass + w
            if not (reached < threshold) or size == 0:
                if abs(reached - target) <= tolerance and size > 0:
                    following = keys[0] / m
                    if following > value:
                        return float(0.5 * (value + following))
                return float(value)
        mass += w
    return np.nan  # not reached: the last atom always ends the walk
