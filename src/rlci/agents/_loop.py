"""The compiled training loop: rlci's own tasks, the tile coder and the agent's step in one call.

:func:`run_steps` is :func:`rlci.agents.train`'s loop body (see its module docstring for the
semantics) with the env's dynamics (:func:`rlci.envs._kernels.vector_step`), the tile coder
(:func:`rlci.features.tile_coding.encode_rows`) and the agent's compiled step
(:mod:`rlci.agents._kernels`) inlined, for a policy that acts on Q with a fixed lambda. It
runs batch steps until every run has finished its episodes or it needs Python: more random
numbers (the env's and the policy's are drawn in Python, in blocks, from the runs' own
Generators), longer trace lists or trajectory buffers, or an episode end that Python must
report (``on_episode``, a finished recorded trajectory). It returns before a batch step it
cannot finish, so calling it again continues exactly where it stopped.
"""

from __future__ import annotations

import numpy as np

from rlci._jit import compiled
from rlci._typing import FloatArray, IntArray
from rlci.agents._kernels import OK, choose, learn_rows, q_rows
from rlci.agents._traces import clear_rows, make_room
from rlci.envs._kernels import vector_step
from rlci.features.tile_coding import encode_rows

DONE = 0
"""Every run has finished its episodes."""
NEED_ENV_UNIFORMS = 1
NEED_POLICY_UNIFORMS = 2
GROW_TRACES = 3
GROW_TRAJECTORIES = 4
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
def run_steps(
    env: tuple,  # type: ignore[type-arg]
    coder: tuple,  # type: ignore[type-arg]
    agent: tuple,  # type: ignore[type-arg]
    book: tuple,  # type: ignore[type-arg]
    record: tuple,  # type: ignore[type-arg]
    step: tuple,  # type: ignore[type-arg]
    max_steps: int,
) -> int:
    """Batch steps of :func:`rlci.agents.train` until a status of this module.

    ``env``: (task code, params, state, elapsed, autoreset, max episode steps, uniforms
    (R, L), their positions (R,)). ``coder``: the tile coder's constants
    (:meth:`rlci.features.TileCoder.kernel_args`). ``agent``: (policy code, policy params,
    policy uniforms (R, L), their position (1,), uniforms per step, lambda, learn settings,
    weights, traces, listed, slots, used, diverged). ``book``: (episode, episode steps,
    episode return, steps, returns, outcome codes (R, E), diverged episode, E, the code of
    "terminated"; "timeout" and "diverged" follow it). ``record``: (recorded episodes (E,),
    open (R,), opened episode (R,), lengths (R,), observations (R, C + 1, D), actions (R, C),
    rewards (R, C), whether every closed episode is reported). ``step``: (observations
    (R, D), tiles (R, T), actions (R,), resetting (R,), closed (R,)): s_t, a_t, the runs
    reset by the next env step, and how each run's episode closed on the last batch step.
    """
    code, params, state, elapsed, autoreset, limit, env_u, env_pos = env
    (policy, policy_params, policy_u, policy_pos, k, lam, settings, w, z, listed, slots,
     used, diverged) = agent  # fmt: skip
    episode, ep_steps, ep_return, steps, returns, outcomes, diverged_episode, n_episodes, base = (
        book
    )
    recorded, is_open, opened, length, traj_obs, traj_actions, traj_rewards, report = record
    obs, tiles_t, a_t, resetting, closed = step
    n_runs, n_tiles = tiles_t.shape
    n_actions, d = int(settings[3]), int(settings[4])
    sink = z.shape[0] - 1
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
    no_record = np.empty((0, 3), dtype=np.intp)
    no_values = np.empty(0)
    lam_rows = np.empty(n_runs)
    empty = np.empty(0)
    for _ in range(max_steps):
        running = episode < n_episodes
        if not running.any():
            return DONE
        if policy_pos[0] + k > policy_u.shape[1]:
            return NEED_POLICY_UNIFORMS
        may_learn = np.flatnonzero(running & ~resetting & ~diverged)
        if not make_room(may_learn, n_tiles, slots, used, sink):
            return GROW_TRACES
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
        q_rows(w, n_actions * d, d, tiles_tp1, q)
        u = policy_u[:, policy_pos[0] : policy_pos[0] + k]
        policy_pos[0] += k
        checked = running & ~diverged
        choose(policy, policy_params, q, checked, False, u, diverged, a_tp1, newly)
        acted = newly.copy()
        # learn from (s_t, a_t, r_{t+1}, s_{t+1}, a_{t+1}) where the transition is real
        learn = running & ~resetting
        rows = np.flatnonzero(learn & ~diverged)
        lam_rows[: rows.size] = lam
        learned[:] = False
        status, _ = learn_rows(
            rows, tiles_t, a_t, reward, tiles_tp1, a_tp1, terminated, lam_rows[: rows.size],
            empty, empty, settings, w, z, listed, slots, used, diverged, learned, no_record,
            no_values,
        )  # fmt: skip
        newly_diverged = acted | learned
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
            if newly_diverged[r]:
                diverged_episode[r] = episode[r]
                _close(r, base + 2, *accounts)
                for e in range(episode[r], n_episodes):
                    outcomes[r, e] = base + 2
                episode[r] = n_episodes
                closed[r] = CLOSED_DIVERGED
                events = events or report or is_open[r]
        ended = np.zeros(n_runs, dtype=np.bool_)
        for r in range(n_runs):
            if learn[r] and not newly_diverged[r] and (terminated[r] or truncated[r]):
                label = outcome[r]  # the env's outcome; else "terminated" or "timeout"
                if label < 0:
                    label = base if terminated[r] else base + 1
                _close(r, label, *accounts)
                closed[r] = CLOSED_ENDED
                ended[r] = True
                events = events or report or is_open[r]
        clear_rows(np.flatnonzero(ended), z, listed, slots, used, sink)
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
