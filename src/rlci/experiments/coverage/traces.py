"""Real traces: Q_t(s, a) of a fixed pair from Sarsa(lambda) with tile coding on FlashingGoal.

The agent (:class:`rlci.agents.SarsaLambda`) learns under a *fixed* policy, uniformly
random actions (:class:`rlci.agents.Uniform`), so the process of Q values is the
learning process itself and not also a changing policy. The tracked pair is the start
state (0.15, 0.15) with action E (east, towards both goals). Decisions (the paper leaves
them open):

- Agent: 8 tilings of 8 x 8 tiles over the room, alpha = 0.5 (per state; 0.5 / 8 per
  weight), lambda = 0.9, gamma = 0.99 (the task's), replacing traces, Q_0 = 0.
- Window: the ``n`` learning steps after a burn-in of ``BURN_IN = 200`` learning steps
  (about two episodes). The first 200 steps are dominated by the jump away from Q_0 = 0;
  after them Q(s0, E) is still moving (its mean keeps rising over the next thousands of
  steps) and stays piecewise constant between visits near the start: a hard, realistic
  case, nonstationary, heavy-tailed (the flashing goal pays -100..100) and strongly
  dependent.
- Target: ``n^-1 sum_t E[Q_t(s0, E)]`` over the window is not known in closed form. The
  analysis estimates it, for replication r, by the mean of the window means of the other
  R - 1 replications of the same cell (leave-one-out, so the target is independent of
  the interval it judges); its standard error is ``sd(window means) / sqrt(R - 1)``.
"""

from __future__ import annotations

from collections.abc import Sequence

import gymnasium as gym
import numpy as np

from rlci._typing import FloatArray
from rlci.agents import SarsaLambda, Uniform

BURN_IN = 200
"""Learning steps before the window starts."""

TRACKED_OBS = (0.15, 0.15)
"""The tracked state: FlashingGoal's start position."""

TRACKED_ACTION = 2
"""The tracked action: E (east)."""

AGENT_SETTINGS = {"num_tilings": 8, "tiles_per_dim": 8, "alpha": 0.5, "lam": 0.9}
"""Sarsa(lambda) hyper-parameters of the trace agent (gamma comes from the task)."""


def sarsa_traces(
    seed: int, run_ids: Sequence[int], n: int, *, burn_in: int = BURN_IN
) -> FloatArray:
    """Windows (len(run_ids), n) of Q_t(s0, E) after ``burn_in`` learning steps.

    Run ``r`` draws everything from ``run_seed_sequence(seed, run_ids[r])`` (the agent's
    convention), so a run's trace does not depend on which runs share the batch. A step
    in which a sub-environment is reset (NEXT_STEP autoreset) is not a learning step and
    records nothing; a run that has its ``burn_in + n`` values stops learning while the
    others go on.
    """
    runs = len(run_ids)
    total = burn_in + n
    env = gym.make_vec(
        "rlci/FlashingGoal-v0", num_envs=runs, vectorization_mode="vector_entry_point"
    )
    agent = SarsaLambda.for_env(
        env,
        policy=Uniform(),
        seed=seed,
        run_ids=list(run_ids),
        **AGENT_SETTINGS,  # type: ignore[arg-type]
    )
    tracked = np.tile(np.asarray(TRACKED_OBS, dtype=np.float64), (runs, 1))
    trace = np.empty((runs, total))
    filled = np.zeros(runs, dtype=np.intp)
    obs, _ = env.reset(seed=agent.env_seeds())  # type: ignore[arg-type]
    actions = agent.act(obs)
    resetting = np.zeros(runs, dtype=bool)
    while filled.min() < total:
        obs_tp1, reward, terminated, truncated, _ = env.step(actions)
        actions_tp1 = agent.act(obs_tp1)
        learn = ~resetting & (filled < total)
        agent.update(obs, actions, reward, obs_tp1, actions_tp1, terminated, runs=learn)
        rows = np.flatnonzero(learn)
        trace[rows, filled[rows]] = agent.q_values(tracked)[rows, TRACKED_ACTION]
        filled[rows] += 1
        ended = np.asarray(terminated | truncated, dtype=bool)
        agent.begin_episode(learn & ended)
        resetting = ended
        obs, actions = obs_tp1, actions_tp1
    env.close()
    return np.ascontiguousarray(trace[:, burn_in:])
