"""The compiled step of the tile-coding Sarsa(lambda) agent: acting and learning, per run.

Numba functions on the agent's own arrays (the flat weights with their sink slot, the sparse
traces of :mod:`rlci.agents._traces`): :func:`q_rows` (Q of every action), :func:`choose`
(the divergence check of the values acted on and the policy's rule,
:func:`rlci.agents.policies.select_action`) and :func:`learn_rows` (the TD error, the
traces, the weight step, the divergence check, the changed weights for the interval
estimators, and the decay). :class:`rlci.agents.SarsaLambda` calls them once per step from
Python; the training loop of :func:`rlci.agents.train` calls the same functions from its
compiled loop. Run ``r``'s numbers depend only on run ``r``'s arrays, so a run's trajectory
does not depend on the batch.

The arithmetic is that of the rules of :mod:`rlci.agents.rules`, in the same order, so the
results are those of the numpy transcription bit for bit; sums over the T tiles follow
numpy's pairwise order (:func:`rlci._jit.pairwise_sum`).
"""

from __future__ import annotations

import numpy as np

from rlci._jit import compiled, pairwise_sum
from rlci._typing import BoolArray, FloatArray, IntArray
from rlci.agents._traces import Int32Array, decayed_trace, make_room, visit, zero_trace
from rlci.agents.policies import select_action

__all__ = [
    "RECORD_CHANGES",
    "RECORD_NONE",
    "RECORD_VISITS",
    "choose",
    "learn_rows",
    "q_row",
    "q_rows",
]

OK = 0
"""Status of :func:`learn_rows`: the step was taken."""
GROW_TRACES = 1
"""Status of :func:`learn_rows`: nothing was learned; the trace lists must grow first."""

RECORD_NONE, RECORD_VISITS, RECORD_CHANGES = 0, 1, 2
"""Which changed weights :func:`learn_rows` lists for the interval estimators."""


@compiled(inline="always")
def _tile_sum(w: FloatArray, offset: int, tiles: IntArray, r: int) -> float:
    """sum(w[offset + tiles[r]]) in numpy's pairwise order (:func:`rlci._jit.pairwise_sum`),
    unrolled over the 8 partial sums so that a step gathers nothing into a temporary array.
    ``tiles`` (R, T) is indexed by run, not sliced: a row view would count a reference."""
    n = tiles.shape[1]
    if n < 8:
        total = 0.0
        for t in range(n):
            total += w[offset + tiles[r, t]]
        return float(total)
    if n > 128:
        gathered = np.empty(n)
        for t in range(n):
            gathered[t] = w[offset + tiles[r, t]]
        return pairwise_sum(gathered, 0, n)
    r0, r1, r2, r3 = (
        w[offset + tiles[r, 0]],
        w[offset + tiles[r, 1]],
        w[offset + tiles[r, 2]],
        w[offset + tiles[r, 3]],
    )
    r4, r5, r6, r7 = (
        w[offset + tiles[r, 4]],
        w[offset + tiles[r, 5]],
        w[offset + tiles[r, 6]],
        w[offset + tiles[r, 7]],
    )
    i = 8
    while i < n - n % 8:
        r0 += w[offset + tiles[r, i]]
        r1 += w[offset + tiles[r, i + 1]]
        r2 += w[offset + tiles[r, i + 2]]
        r3 += w[offset + tiles[r, i + 3]]
        r4 += w[offset + tiles[r, i + 4]]
        r5 += w[offset + tiles[r, i + 5]]
        r6 += w[offset + tiles[r, i + 6]]
        r7 += w[offset + tiles[r, i + 7]]
        i += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        total += w[offset + tiles[r, i]]
        i += 1
    return float(total)


@compiled(inline="always")
def q_row(w: FloatArray, base: int, d: int, tiles: IntArray, r: int, out: FloatArray) -> None:
    """Q(s, a) = sum of the weights of run ``r``'s T active tiles (``tiles`` (R, T)), for
    every action a, into ``out`` (A,)."""
    for a in range(out.shape[0]):
        out[a] = _tile_sum(w, base + a * d, tiles, r)


@compiled
def q_rows(w: FloatArray, n_weights: int, d: int, tiles: IntArray, out: FloatArray) -> None:
    """Q (R, A) of every run from its tiles (R, T); run r's weights start at r * n_weights."""
    for r in range(out.shape[0]):
        for a in range(out.shape[1]):
            out[r, a] = _tile_sum(w, r * n_weights + a * d, tiles, r)


@compiled
def choose(
    code: int,
    params: FloatArray,
    values: FloatArray,
    checked: BoolArray,
    on_bounds: bool,
    u: FloatArray,
    diverged: BoolArray,
    actions: IntArray,
    newly: BoolArray,
) -> None:
    """Each run's action from its values (R, A) and uniforms (R, k), into ``actions``.

    The ``checked`` runs (acting and not yet diverged) whose values are broken diverge here
    (``newly``, and ``diverged`` in place): a Q value that is not finite, or, for a policy
    acting on bounds (``on_bounds``), an upper bound that is NaN or -inf (+inf is the bound
    of a weight with too little history: no divergence). A diverged run acts on zeros.
    """
    zeros = np.zeros(values.shape[1])
    for r in range(values.shape[0]):
        newly[r] = False
        if checked[r]:
            for a in range(values.shape[1]):
                value = values[r, a]
                broken = np.isnan(value) or value == -np.inf
                if broken or (not on_bounds and not np.isfinite(value)):
                    newly[r] = True
            if newly[r]:
                diverged[r] = True
    for r in range(values.shape[0]):
        row = zeros if diverged[r] else values[r]
        actions[r] = select_action(code, params, row, u[r])


@compiled(inline="always")
def _td_error(
    q_t: FloatArray, a_t: int, r_tp1: float, discount_tp1: float, q_tp1: FloatArray, a_tp1: int
) -> float:
    """delta_t = r_{t+1} + gamma_{t+1} Q(s_{t+1}, a_{t+1}) - Q(s_t, a_t), as
    :func:`rlci.agents.rules.sarsa_td_error` (a zero discount cuts the bootstrap)."""
    bootstrap = discount_tp1 * (0.0 if discount_tp1 == 0.0 else q_tp1[a_tp1])
    return float(r_tp1 + bootstrap - q_t[a_t])


@compiled(inline="always")
def _all_finite(values: FloatArray) -> bool:
    """Whether every entry is finite (a loop: no temporary array)."""
    for value in values:  # noqa: SIM110
        if not np.isfinite(value):
            return False
    return True


@compiled(inline="always")
def _listed_before(flat: IntArray, t: int) -> bool:
    """Whether flat[t] occurs in flat[:t] (a hashed tile coder can repeat an index)."""
    for earlier in range(t):  # noqa: SIM110 - a loop: no temporary array per tile
        if flat[earlier] == flat[t]:
            return True
    return False


@compiled
def learn_rows(
    rows: IntArray,
    tiles_t: IntArray,
    a_t: IntArray,
    r_tp1: FloatArray,
    tiles_tp1: IntArray,
    a_tp1: IntArray,
    terminated: BoolArray,
    lam: FloatArray,
    ucb: FloatArray,
    center: FloatArray,
    q_known: FloatArray,
    settings: FloatArray,
    w: FloatArray,
    z: FloatArray,
    position: Int32Array,
    slots: IntArray,
    used: IntArray,
    diverged: BoolArray,
    newly: BoolArray,
    record: IntArray,
    record_values: FloatArray,
) -> tuple[int, int]:
    """One Sarsa(lambda) step of the runs ``rows`` (n,) (the module docstring of
    :mod:`rlci.agents.sarsa`): the TD error from Q before the step, the traces of (s_t, a_t),
    theta <- theta + (alpha / T) delta z, the divergence check, then z <- gamma lambda_t z.
    ``z``, ``position``, ``slots`` and ``used`` are the traces of :mod:`rlci.agents._traces`.

    Arrays of one entry per run (R, ...) are indexed by run; ``lam``, ``ucb`` and ``center``
    (n,) by position in ``rows`` (``ucb``/``center``: the interval confidence-tuned lambda
    used, checked like the values acted on; empty for a fixed lambda). ``q_known`` (R, A),
    if not empty, is Q(s_{t+1}, .) of every run under the current weights (the values the
    runs just acted on), which saves recomputing it; (0, A) recomputes it. ``settings`` holds
    (gamma, alpha / T, trace cutoff, n_actions, d, accumulating, clear other traces,
    distinct tiles, record mode). A run diverges (``newly`` and ``diverged``) when its TD error, a Q
    value, a moved weight or the interval's centre is not finite, or the bound is NaN or
    -inf; it is not recorded, but its traces decay.

    The weights that changed (a trace and a TD error that are not 0) of the runs that did
    not diverge go to ``record`` (m, 3): run, weight index within the run, and whether the
    weight is one of (s_t, a_t), with their new values in ``record_values``, run by run:
    with :data:`RECORD_VISITS` only those of (s_t, a_t) (the "visits" history of section
    4.2; ``record`` holds n T rows), with :data:`RECORD_CHANGES` every one, in list order
    (n times the lists' capacity), with :data:`RECORD_NONE` none. Returns (status, m):
    :data:`OK`, or :data:`GROW_TRACES` (nothing changed; grow the lists and call again).
    """
    gamma, step_size, cutoff = settings[0], settings[1], settings[2]
    n_actions, d = int(settings[3]), int(settings[4])
    accumulating, clear_other, unique = settings[5] != 0.0, settings[6] != 0.0, settings[7] != 0.0
    record_mode = int(settings[8])
    n_weights = n_actions * d
    sink = w.shape[0] - 1
    n_tiles = tiles_t.shape[1]
    if not make_room(rows, n_tiles, z, position, slots, used, sink):
        return GROW_TRACES, 0
    q_t = np.empty(n_actions)
    q_tp1 = np.empty(n_actions)
    visited = np.empty(n_tiles, dtype=np.intp)
    scratch = np.empty(n_tiles, dtype=np.intp)
    m = 0
    for i in range(rows.shape[0]):
        r = rows[i]
        base = r * n_weights
        q_row(w, base, d, tiles_t, r, q_t)
        if q_known.shape[0]:
            for a in range(n_actions):
                q_tp1[a] = q_known[r, a]
        else:
            q_row(w, base, d, tiles_tp1, r, q_tp1)
        discount = 0.0 if terminated[r] else gamma
        delta = _td_error(q_t, a_t[r], r_tp1[r], discount, q_tp1, a_tp1[r])
        for t in range(n_tiles):
            visited[t] = base + a_t[r] * d + tiles_t[r, t]
        if clear_other:
            for a in range(n_actions):
                for t in range(n_tiles):
                    zero_trace(r, base + a * d + tiles_t[r, t], z, position)
        visit(r, visited, accumulating, unique, z, position, slots, used, scratch)
        scaled = step_size * delta
        ok = np.isfinite(delta) and _all_finite(q_t) and _all_finite(q_tp1)
        first = m
        factor = gamma * lam[i]
        # one pass over the traced weights: the step, the changes for the estimators, then
        # the decay (each weight's three are independent of the others')
        for j in range(used[r]):
            slot = slots[r, j]
            if slot == sink:
                continue
            z_j = z[r, j]
            w[slot] += scaled * z_j
            ok = ok and np.isfinite(w[slot])
            if record_mode == RECORD_CHANGES and delta != 0.0 and z_j != 0.0:
                record[m, 0], record[m, 1], record[m, 2] = r, slot - base, 0
                for t in range(n_tiles):
                    if visited[t] == slot:
                        record[m, 2] = 1
                record_values[m] = w[slot]
                m += 1
            z_tp1 = decayed_trace(z_j, factor, cutoff)
            z[r, j] = z_tp1
            if cutoff > 0.0 and z_tp1 == 0.0:  # dropped: the entry becomes a hole
                position[slot] = 0
                slots[r, j] = sink
        if ucb.shape[0]:
            ok = ok and np.isfinite(center[i]) and not (np.isnan(ucb[i]) or ucb[i] == -np.inf)
        newly[r] = not ok
        if not ok:
            diverged[r] = True
            m = first  # a diverged run records nothing
        elif delta != 0.0 and record_mode == RECORD_VISITS:
            # the visited weights' traces were >= 1 before the decay: all of them changed
            for t in range(n_tiles):
                slot = visited[t]
                if _listed_before(visited, t):
                    continue
                record[m, 0], record[m, 1], record[m, 2] = r, slot - base, 1
                record_values[m] = w[slot]
                m += 1
    w[sink] = 0.0
    return OK, m
