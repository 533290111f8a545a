"""The compiled training loop: rlci's own tasks, the tile coder and the agent's step in one call.

:func:`run_steps` is :func:`rlci.agents.train`'s loop body (see its module docstring for the
semantics) with the env's dynamics (:func:`rlci.envs._kernels.vector_step`), the tile coder
(:func:`rlci.features.tile_coding.encode_rows`) and the agent's compiled step
(:mod:`rlci.agents._kernels`) inlined, for a policy that acts on Q, or on per-weight upper
bounds that need no random numbers (the ideal bootstrap, the normal interval:
:mod:`rlci.stats._sparse_bounds_kernels`), with a fixed lambda. It
runs batch steps until every run has finished its episodes or it needs Python: more random
numbers (the env's and the policy's are drawn in Python, in blocks, from the runs' own
Generators), longer trace lists or trajectory buffers, or an episode end that Python must
report (``on_episode``, a finished recorded trajectory). It returns before a batch step it
cannot finish, so calling it again continues exactly where it stopped.
"""

from __future__ import annotations

import numpy as np

from rlci._jit import compiled, pairwise_sum
from rlci._typing import BoolArray, FloatArray, IntArray
from rlci.agents._kernels import OK, RECORD_NONE, RECORD_VISITS, choose, learn_rows, q_rows
from rlci.agents._traces import clear_rows, make_room
from rlci.envs._kernels import vector_step
from rlci.features.tile_coding import TileKernelArgs, encode_rows
from rlci.stats._sparse_bounds_kernels import compute_bounds
from rlci.stats._sparse_common import NORMAL_METHOD
from rlci.stats._sparse_dirty_kernels import classify_dirty, dirty_keys
from rlci.stats._sparse_history_kernels import record_values
from rlci.stats._sparse_ideal_kernel import ideal_bounds

DONE = 0
"""Every run has finished its episodes."""
NEED_ENV_UNIFORMS = 1
NEED_POLICY_UNIFORMS = 2
GROW_TRACES = 3
GROW_TRAJECTORIES = 4
GROW_HISTORIES = 7
"""The per-weight estimator's pool of histories must grow before the next batch step."""
EVENTS = 5
"""A batch step closed episodes that Python reports (``closed``), then stopped."""
STEP_LIMIT = 6
"""``max_steps`` batch steps were taken."""

CLOSED_NONE, CLOSED_DIVERGED, CLOSED_ENDED = 0, 1, 2
"""Values of ``closed`` (R,): how a run's episode closed on the last batch step."""


@compiled
def _close(
    r: int,
    outcome: int,
    episode: IntArray,
    ep_steps: IntArray,
    ep_return: FloatArray,
    steps: IntArray,
    returns: FloatArray,
    outcomes: IntArray,
) -> None:
    """Store run ``r``'s episode with ``outcome`` and start its next one, as train's
    bookkeeping does."""
    e = episode[r]
    steps[r, e] = ep_steps[r]
    returns[r, e] = ep_return[r]
    outcomes[r, e] = outcome
    episode[r] = e + 1
    ep_steps[r] = 0
    ep_return[r] = 0.0


@compiled
def _upper_sums(
    bounds: tuple,  # type: ignore[type-arg]
    checked: BoolArray,
    tiles: IntArray,
    n_actions: int,
    d: int,
    out: FloatArray,
) -> None:
    """ucb(s, a) (R, A) of the ``checked`` runs (0 elsewhere): the sum over the T tiles of
    each weight's upper bound, recomputed where the weight changed, as the estimator's
    ``upper`` (:class:`rlci.stats.SparseWeightEstimator`) computes it."""
    (n_weights, fresh, low, high, center, calls, history, filled, slot, current, since,
     _, grid, block_lengths, scales, picks, pick_offsets, n_resamples, lower_index,
     lower_weight, upper_index, upper_weight, method, half_width, z, z_low, z_high, alpha,
     ideal, window, min_history, width_refresh) = bounds  # fmt: skip
    n_tiles = tiles.shape[1]
    out[:] = 0.0
    rows = np.flatnonzero(checked)
    if rows.size == 0:
        return
    idx = np.empty((rows.size, n_actions * n_tiles), dtype=np.int64)
    for q in range(rows.size):
        for a in range(n_actions):
            for t in range(n_tiles):
                idx[q, a * n_tiles + t] = a * d + tiles[rows[q], t]
    keys = dirty_keys(idx, rows, n_weights, fresh, low, False, calls)
    if keys.size:
        classes, _, _ = classify_dirty(
            keys, n_weights, slot, filled, since, low, window, min_history, grid,
            width_refresh, method == NORMAL_METHOD, False, out.shape[0],
        )  # fmt: skip
        skip = np.full(grid.size, ideal)
        compute_bounds(
            keys, classes, skip, n_weights, history, filled, slot, current, since, fresh,
            low, high, center, grid, block_lengths, scales, picks, pick_offsets, n_resamples,
            lower_index, lower_weight, upper_index, upper_weight, method, half_width, z, z_low,
            z_high,
        )  # fmt: skip
        if ideal:
            ideal_bounds(
                keys, classes, history, filled, slot, since, fresh, low, high, center, grid,
                block_lengths, alpha, method, False,
            )  # fmt: skip
    row_high = np.empty(n_actions * n_tiles)
    for q in range(rows.size):
        r = rows[q]
        for p in range(idx.shape[1]):
            row_high[p] = high[r, idx[q, p]]
        for a in range(n_actions):
            out[r, a] = pairwise_sum(row_high, a * n_tiles, n_tiles)


@compiled
def _record_bounds(
    bounds: tuple,  # type: ignore[type-arg]
    record: IntArray,
    record_values_: FloatArray,
    m: int,
) -> None:
    """Append the changed weights' new values to their histories (the estimator's
    ``record``); the caller made room in the pool."""
    (n_weights, fresh, _, _, _, _, history, filled, slot, current, since, n_slots) = bounds[:12]
    keys = np.empty(m, dtype=np.int64)
    for i in range(m):
        keys[i] = record[i, 0] * n_weights + record[i, 1]
    changed, rows_used = record_values(
        current.ravel(), slot.ravel(), since.ravel(), fresh.ravel(), history, filled,
        n_slots[0], keys, record_values_[:m],
    )  # fmt: skip
    if changed < 0:  # run_steps checks the pool's room before every batch step
        raise RuntimeError("the history pool is full inside a batch step")
    n_slots[0] = rows_used


@compiled
def run_steps(
    env: tuple,  # type: ignore[type-arg]
    coder: TileKernelArgs,
    agent: tuple,  # type: ignore[type-arg]
    book: tuple,  # type: ignore[type-arg]
    record: tuple,  # type: ignore[type-arg]
    step: tuple,  # type: ignore[type-arg]
    bounds: tuple,  # type: ignore[type-arg]
    record_mode: int,
    max_steps: int,
) -> int:
    """Batch steps of :func:`rlci.agents.train` until a status of this module.

    ``env``: (task code, params, state, elapsed, autoreset, max episode steps, uniforms
    (R, L), their positions (R,)). ``coder``: the tile coder's constants
    (:meth:`rlci.features.TileCoder.kernel_args`). ``agent``: (policy code, policy params,
    policy uniforms (R, L), their position (1,), uniforms per step, lambda, learn settings,
    weights, and the traces' values (R, C), positions, slots (R, C) and used counts
    (:mod:`rlci.agents._traces`), diverged). ``book``: (episode, episode steps,
    episode return, steps, returns, outcome codes (R, E), diverged episode, E, the code of
    "terminated"; "timeout" and "diverged" follow it). ``record``: (recorded episodes (E,),
    open (R,), opened episode (R,), lengths (R,), observations (R, C + 1, D), actions (R, C),
    rewards (R, C), whether every closed episode is reported). ``step``: (observations
    (R, D), tiles (R, T), actions (R,), resetting (R,), closed (R,)): s_t, a_t, the runs
    reset by the next env step, and how each run's episode closed on the last batch step.
    ``bounds``: the per-weight estimator's arrays and constants (``bounds_args`` of
    :mod:`rlci.agents._compiled_train`), used when ``record_mode`` is not
    :data:`rlci.agents._kernels.RECORD_NONE` (the policy acts on its upper bounds).
    """
    code, params, state, elapsed, autoreset, limit, env_u, env_pos = env
    (policy, policy_params, policy_u, policy_pos, k, lam, settings, w, z, position, slots,
     used, diverged) = agent  # fmt: skip
    episode, ep_steps, ep_return, steps, returns, outcomes, diverged_episode, n_episodes, base = (
        book
    )
    recorded, is_open, opened, length, traj_obs, traj_actions, traj_rewards, report = record
    obs, tiles_t, a_t, resetting, closed = step
    n_runs, n_tiles = tiles_t.shape
    n_actions, d = int(settings[3]), int(settings[4])
    sink = w.shape[0] - 1
    accounts = (episode, ep_steps, ep_return, steps, returns, outcomes)
    obs_tp1 = np.empty_like(obs)
    tiles_tp1 = np.empty_like(tiles_t)
    reward = np.empty(n_runs)
    terminated = np.zeros(n_runs, dtype=np.bool_)
    truncated = np.zeros(n_runs, dtype=np.bool_)
    outcome = np.empty(n_runs, dtype=np.int64)
    q = np.empty((n_runs, n_actions))
    a_tp1 = np.empty(n_runs, dtype=np.intp)
    newly = np.zeros(n_runs, dtype=np.bool_)
    learned = np.zeros(n_runs, dtype=np.bool_)
    on_bounds = record_mode != RECORD_NONE
    per_run = n_tiles if record_mode == RECORD_VISITS else slots.shape[1]
    record_rows = np.empty((n_runs * per_run if on_bounds else 0, 3), dtype=np.intp)
    record_vals = np.empty(record_rows.shape[0])
    history, n_slots = bounds[6], bounds[11]
    lam_rows = np.empty(n_runs)
    empty = np.empty(0)
    # the per-step masks and row lists live outside the loop: a batch step allocates nothing
    running = np.empty(n_runs, dtype=np.bool_)
    checked = np.empty(n_runs, dtype=np.bool_)
    learn = np.empty(n_runs, dtype=np.bool_)
    acted = np.empty(n_runs, dtype=np.bool_)
    row_buffer = np.empty(n_runs, dtype=np.intp)
    no_q = np.empty((0, n_actions))
    for _ in range(max_steps):
        n_running = 0
        for r in range(n_runs):
            running[r] = episode[r] < n_episodes
            n_running += running[r]
        if n_running == 0:
            return DONE
        if policy_pos[0] + k > policy_u.shape[1]:
            return NEED_POLICY_UNIFORMS
        n_rows = 0
        for r in range(n_runs):
            if running[r] and not resetting[r] and not diverged[r]:
                row_buffer[n_rows] = r
                n_rows += 1
        if not make_room(row_buffer[:n_rows], n_tiles, z, position, slots, used, sink):
            return GROW_TRACES
        if on_bounds and n_slots[0] + n_rows * per_run > history.shape[0]:
            return GROW_HISTORIES
        for r in range(n_runs):
            if is_open[r] and length[r] + 1 > traj_actions.shape[1]:
                return GROW_TRAJECTORIES
        if not vector_step(
            code, params, state, elapsed, autoreset, limit, a_t, env_u, env_pos, obs_tp1,
            reward, terminated, truncated, outcome,
        ):  # fmt: skip
            return NEED_ENV_UNIFORMS
        encode_rows(*coder, obs_tp1, tiles_tp1)
        # act in s_{t+1}: the finished runs act too (their uniforms keep lockstep)
        u = policy_u[:, policy_pos[0] : policy_pos[0] + k]
        policy_pos[0] += k
        for r in range(n_runs):
            checked[r] = running[r] and not diverged[r]
        if on_bounds:
            _upper_sums(bounds, checked, tiles_tp1, n_actions, d, q)
        else:
            q_rows(w, n_actions * d, d, tiles_tp1, q)
        choose(policy, policy_params, q, checked, on_bounds, u, diverged, a_tp1, newly)
        acted[:] = newly
        # learn from (s_t, a_t, r_{t+1}, s_{t+1}, a_{t+1}) where the transition is real
        n_rows = 0
        for r in range(n_runs):
            learn[r] = running[r] and not resetting[r]
            if learn[r] and not diverged[r]:
                row_buffer[n_rows] = r
                n_rows += 1
        lam_rows[:n_rows] = lam
        learned[:] = False
        status, m = learn_rows(
            row_buffer[:n_rows], tiles_t, a_t, reward, tiles_tp1, a_tp1, terminated,
            lam_rows[:n_rows], empty, empty, no_q if on_bounds else q, settings,
            w, z, position, slots, used, diverged, learned, record_rows, record_vals,
        )  # fmt: skip
        if m:
            _record_bounds(bounds, record_rows, record_vals, m)
        closed[:] = CLOSED_NONE
        events = False
        for r in range(n_runs):
            if learn[r]:
                ep_steps[r] += 1
                ep_return[r] += reward[r]
                if is_open[r]:
                    n = length[r]
                    traj_obs[r, n + 1] = obs_tp1[r]
                    traj_actions[r, n] = a_t[r]
                    traj_rewards[r, n] = reward[r]
                    length[r] = n + 1
        for r in range(n_runs):
            if acted[r] or learned[r]:
                diverged_episode[r] = episode[r]
                _close(r, base + 2, *accounts)
                for e in range(episode[r], n_episodes):
                    outcomes[r, e] = base + 2
                episode[r] = n_episodes
                closed[r] = CLOSED_DIVERGED
                events = events or report or is_open[r]
        n_ended = 0
        for r in range(n_runs):
            if learn[r] and not (acted[r] or learned[r]) and (terminated[r] or truncated[r]):
                label = outcome[r]  # the env's outcome; else "terminated" or "timeout"
                if label < 0:
                    label = base if terminated[r] else base + 1
                _close(r, label, *accounts)
                closed[r] = CLOSED_ENDED
                row_buffer[n_ended] = r
                n_ended += 1
                events = events or report or is_open[r]
        clear_rows(row_buffer[:n_ended], z, position, slots, used, sink)
        # a sub-env that ended on the last step was reset by this one: its new first
        # observation starts the next recorded episode
        for r in range(n_runs):
            if resetting[r] and episode[r] < n_episodes and recorded[episode[r]]:
                is_open[r] = True
                opened[r] = episode[r]
                length[r] = 0
                traj_obs[r, 0] = obs_tp1[r]
        for r in range(n_runs):
            resetting[r] = terminated[r] or truncated[r]
        obs[:] = obs_tp1
        tiles_t[:] = tiles_tp1
        a_t[:] = a_tp1
        if status != OK:  # unreachable: make_room above left room for every learning run
            return GROW_TRACES
        if events:
            return EVENTS
    return STEP_LIMIT
