"""Batched linear Sarsa(lambda), the paper's exploration policies, confidence-tuned lambda.

One :class:`SarsaLambda` object holds R independent runs (weights (R, A, d)), so 30 seeds
step together against a vector env; :func:`train` runs it and returns a frozen
:class:`TrainResult` of per-run, per-episode arrays.

Example
-------
>>> import gymnasium as gym
>>> import rlci
>>> from rlci.agents import BootstrapUCB, SarsaLambda, train
>>> env = gym.make_vec("rlci/FlashingGoal-v0", num_envs=4,
...                    vectorization_mode="vector_entry_point")
>>> agent = SarsaLambda.for_env(env, num_tilings=8, tiles_per_dim=8,
...                             policy=BootstrapUCB(window=100), lam=0.9, alpha=0.5, seed=0)
>>> result = train(agent, env, n_episodes=5)
>>> result.steps.shape, result.outcomes.shape          # (R, n_episodes)
((4, 5), (4, 5))

Any Gymnasium env with Box observations and Discrete actions works, single (one run) or
vector (one run per sub-env): ``SarsaLambda.for_env(gym.make("MountainCar-v0"))``.

Modules
-------
:mod:`~rlci.agents.rules` (the pure update rules: TD error, trace updates, decay),
:mod:`~rlci.agents.sarsa` (the agent), :mod:`~rlci.agents.policies`,
:mod:`~rlci.agents.lambda_tuning` (section 6.2), :mod:`~rlci.agents.train` (the loop),
:mod:`~rlci.agents.dense` (defaults for dense features), :mod:`~rlci.agents.persistence`
(the file format of ``save``/``load``).

The API
-------
``SarsaLambda(features, n_actions, *, n_runs=1, policy=EpsilonGreedy(0.1), alpha=0.1,
lam=0.9, gamma=1.0, traces=None, clear_other_traces=False, trace_cutoff=0.01,
initial_value=0.0, seed=0, run_ids=None)``
    ``features`` any :class:`rlci.features.Representation`: a
    :class:`rlci.features.TileCoder` (step size ``alpha / num_tilings`` per weight,
    replacing traces by default, per-weight intervals of section 4.2) or
    :class:`rlci.features.DenseFeatures` (step size ``alpha``, accumulating traces,
    global-window intervals of section 4.1); ``initial_value`` is Q_0(s, a) (optimistic
    initialisation when high); ``lam`` a float or :class:`ConfidenceLambda`.
    ``SarsaLambda.for_env(env, *, num_tilings=8, tiles_per_dim=8, table_size=4096,
    wrap=None, gamma=None, bounds=None, **kwargs)`` builds the tile coder from ``bounds`` or
    the env's bounds (an unbounded Box needs ``bounds=(low, high)``) and takes
    ``gamma`` from ``env.metadata["gamma"]`` and ``n_runs`` from ``env.num_envs``.
Batched acting and learning, one row per run (observations or an :class:`Encoded` from
``agent.encode(obs)``, so a loop encodes each observation once):
    ``agent.act(obs, *, runs=None) -> actions (R,)``;
    ``agent.update(obs_t, a_t, r_tp1, obs_tp1, a_tp1, terminated, *, runs=None)`` returns
    the runs that diverged in that update (R,);
    ``agent.step(obs_t, a_t, r_tp1, obs_tp1, terminated, *, learning=None, acting=None)``
    is ``act`` in s_{t+1} then ``update``, returning ``AgentStep(actions, diverged)``;
    ``agent.q_values(obs) -> (R, A)``; ``agent.save(path)`` and
    ``SarsaLambda.load(path, *, features=None)`` (npz plus a JSON header: training continues
    bit for bit); ``agent.upper_bounds(obs) -> (R, A)`` (UCB
    policies); ``agent.begin_episode(runs=None)`` clears traces; ``agent.env_seeds()``
    per-run env seeds.
``train(agent, env, n_episodes, *, record_episodes=(), track_q=None, on_episode=None,
progress=False)``
    ``TrainResult``: ``run_ids`` (R,), ``steps``, ``returns``, ``outcomes`` (R, n_episodes),
    ``diverged``, ``diverged_episode`` (R,), ``trajectories``, ``q_track``, ``restarts``
    (R, n_episodes), ``records`` (a property: flat columns, one row per run and episode);
    ``on_episode`` gets an :class:`EpisodeSummary` (run, episode, steps, return, outcome);
    ``progress=True`` shows a tqdm bar of the R x n_episodes episodes on stderr.
    ``agent`` is a ``SarsaLambda`` or any object with the members of :class:`TrainableAgent`
    (``n_runs``, ``n_actions``, ``run_ids``, ``diverged``, ``restarts``, ``env_seeds()``,
    ``encode``, ``begin_episode``, ``act``, ``step``, ``q_values``).
Policies (frozen dataclasses, :mod:`rlci.agents.policies`):
    ``Greedy()``, ``EpsilonGreedy(epsilon=0.1)``, ``Softmax(temperature=1.0)``, ``Uniform()``,
    ``NormalUCB(window=100, alpha=0.05, min_history=10, unvisited="inf", history="visits",
    restart=None)``, ``BootstrapUCB(window=100, alpha=0.05, min_history=10,
    unvisited="inf", history="visits", restart=None, block_length=None, n_resamples=1000,
    method="basic", precision="float64")``. ``history`` says which updates of a weight
    enter its window (section 4.2): only those of steps on which its feature is active
    ("visits", the default) or every change ("changes", the paper's literal words); it
    matters a great deal for exploration. ``restart=RestartOnChange(alpha=1e-4, recent=5,
    min_history=30)`` adds a change detector that forgets a run's histories when the
    values it relies on fall (beyond the paper). The UCB policies take
    ``confidence_level=`` instead of ``alpha`` and carry their validated
    :class:`rlci.stats.IntervalSettings` as ``policy.interval``;
    ``ucb_policy(IntervalSettings(...), restart=None)`` is the UCB policy of given
    interval settings (``BootstrapUCB`` for a bootstrap method, ``NormalUCB`` for "normal").
``ConfidenceLambda(interval=BootstrapUCB(), smoothing=0.1, rule="normalized")``: lambda
    from confidence (6.2), see :mod:`rlci.agents.lambda_tuning` for the definition of
    "normalized"; ``rule="history"`` is the no-interval control (lambda = 1 while a tile
    of the next pair has fewer than ``min_history`` values, else 0);
    ``ConfidenceLambda.from_settings(IntervalSettings(...))`` from interval settings.
``DenseSarsaLambda(DenseFeatures(function, d), n_actions, *, ...)``: ``SarsaLambda`` on
    dense features with their defaults (``alpha=0.01``, accumulating traces).
``TabularUCB(n_states, n_actions, *, window=20, min_history=3, unvisited="inf", ...)``:
    bootstrap UCB for a tabular agent of one's own (:mod:`rlci.agents.tabular_ucb`):
    ``record(s, a, q)``, ``act(s, rng)``, ``ucb(s, a)``; integer or hashable states.

Compiled: the agent's step is numba code (:mod:`rlci.agents._kernels`); on rlci's own tasks
with a policy that acts on Q and a fixed lambda, :func:`train` runs its whole loop compiled
(the same numbers as the Python loop, bit for bit). The first process compiles the kernels
(seconds) and numba caches them on disk; ``warm_up()`` does it up front.

Seeds: run ``r`` draws from ``rlci._rng.run_seed_sequence(seed, run_ids[r])`` (env, policy
and bootstrap streams spawned from it), so a run's records do not depend on R or batching.
"""

from rlci.agents._warmup import warm_up
from rlci.agents.dense import DenseSarsaLambda
from rlci.agents.lambda_tuning import ConfidenceLambda, normalized_lambda
from rlci.agents.policies import (
    BootstrapUCB,
    EpsilonGreedy,
    Greedy,
    NormalUCB,
    Policy,
    RestartOnChange,
    Softmax,
    Uniform,
    ucb_policy,
)
from rlci.agents.sarsa import AgentStep, Encoded, RunStreams, SarsaLambda, run_streams
from rlci.agents.tabular_ucb import TabularUCB
from rlci.agents.train import (
    EpisodeSummary,
    EpisodeTrajectory,
    TrainableAgent,
    TrainResult,
    episode_outcomes,
    train,
)

__all__ = [
    "AgentStep",
    "BootstrapUCB",
    "ConfidenceLambda",
    "DenseSarsaLambda",
    "Encoded",
    "EpisodeSummary",
    "EpisodeTrajectory",
    "EpsilonGreedy",
    "Greedy",
    "NormalUCB",
    "Policy",
    "RestartOnChange",
    "RunStreams",
    "SarsaLambda",
    "Softmax",
    "TabularUCB",
    "TrainResult",
    "TrainableAgent",
    "Uniform",
    "episode_outcomes",
    "normalized_lambda",
    "run_streams",
    "train",
    "ucb_policy",
    "warm_up",
]
