"""The compiled training loop against the Python loop: the same records, bit for bit.

``train`` compiles its loop on rlci's own tasks; wrapping the same env in a Gymnasium
``VectorWrapper`` hides the task, so ``train`` drives the same dynamics from Python. Both
must give identical results, weights and random-stream positions.
"""

from __future__ import annotations

import importlib
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import rlci.envs  # noqa: F401 - registers the tasks
from rlci._rng import UniformBlocks
from rlci.agents import (
    BootstrapUCB,
    EpsilonGreedy,
    Greedy,
    NormalUCB,
    SarsaLambda,
    Softmax,
    TrainableAgent,
    Uniform,
    _compiled_train,
    train,
)
from rlci.agents.train import TrainResult

train_module = importlib.import_module("rlci.agents.train")  # the module, not the function

CASES: dict[str, tuple[str, dict[str, Any]]] = {
    "epsilon": ("rlci/FlashingGoal-v0", {"policy": EpsilonGreedy(0.1)}),
    "optimistic": ("rlci/FlashingGoal-v0", {"policy": Greedy(), "initial_value": 5.0}),
    "softmax": ("rlci/FlashingGoal-v0", {"policy": Softmax(0.5)}),
    "uniform": ("rlci/MovingGoal-v0", {"policy": Uniform(), "lam": 0.0}),
    "accumulating": (
        "rlci/MovingGoal-v1",
        {"policy": EpsilonGreedy(0.2), "traces": "accumulating", "initial_value": 1.0},
    ),
    "clear_other": ("rlci/FlashingGoal-v0", {"policy": Greedy(), "clear_other_traces": True}),
    "hashed": ("rlci/FlashingGoal-v0", {"policy": EpsilonGreedy(0.1), "table_size": 256}),
    "pole": ("rlci/PoleBalancing-v0", {"policy": Greedy(), "initial_value": 10.0}),
    # a step size this large overflows the weights: runs diverge mid-episode
    "diverging": ("rlci/PoleBalancing-v0", {"policy": Greedy(), "alpha": 1e300}),
    # per-weight bounds without resampling plans: the ideal bootstrap, the normal interval
    "ideal": ("rlci/FlashingGoal-v0", {"policy": BootstrapUCB(window=20, n_resamples=None)}),
    "ideal_changes": (
        "rlci/MovingGoal-v1",
        {"policy": BootstrapUCB(window=20, n_resamples=None, history="changes")},
    ),
    "normal": ("rlci/FlashingGoal-v0", {"policy": NormalUCB(window=20, unvisited=1.0)}),
    "normal_pole": ("rlci/PoleBalancing-v0", {"policy": NormalUCB(), "initial_value": 5.0}),
}


def _train(
    env_id: str, settings: dict[str, Any], compiled: bool, **train_kwargs: Any
) -> tuple[TrainResult, SarsaLambda]:
    env = gym.make_vec(env_id, num_envs=4, vectorization_mode="vector_entry_point")
    keywords = {"alpha": 0.5, "lam": 0.9} | settings
    table_size = keywords.pop("table_size", 4096)
    agent = SarsaLambda.for_env(
        env, num_tilings=4, tiles_per_dim=5, table_size=table_size, seed=7, **keywords
    )
    driven: Any = env if compiled else gym.vector.VectorWrapper(env)
    return train(agent, driven, 6, **train_kwargs), agent


def _assert_same(a: TrainResult, b: TrainResult) -> None:
    np.testing.assert_array_equal(a.steps, b.steps)
    np.testing.assert_array_equal(a.returns, b.returns)
    np.testing.assert_array_equal(a.outcomes, b.outcomes)
    np.testing.assert_array_equal(a.diverged, b.diverged)
    np.testing.assert_array_equal(a.diverged_episode, b.diverged_episode)
    assert len(a.trajectories) == len(b.trajectories)
    for s, t in zip(a.trajectories, b.trajectories, strict=True):
        assert (s.run, s.episode, s.outcome) == (t.run, t.episode, t.outcome)
        np.testing.assert_array_equal(s.positions, t.positions)
        np.testing.assert_array_equal(s.actions, t.actions)
        np.testing.assert_array_equal(s.rewards, t.rewards)


@pytest.mark.parametrize("case", sorted(CASES))
def test_compiled_loop_equals_the_python_loop(case: str, monkeypatch: pytest.MonkeyPatch) -> None:
    env_id, settings = CASES[case]
    calls = []
    compiled_train = _compiled_train.train_compiled
    monkeypatch.setattr(
        train_module, "train_compiled", lambda *a, **k: calls.append(1) or compiled_train(*a, **k)
    )
    seen: dict[bool, list[tuple[int, int, int, float, str]]] = {True: [], False: []}
    results = {}
    for compiled in (True, False):
        results[compiled] = _train(
            env_id,
            settings,
            compiled,
            record_episodes=(0, 3, 5),
            on_episode=lambda e, c=compiled: seen[c].append(
                (e.run, e.episode, e.steps, e.episode_return, e.outcome)
            ),
        )
    assert calls == [1]  # the compiled loop ran for the task, the Python loop for the wrapper
    (fast, fast_agent), (slow, slow_agent) = results[True], results[False]
    _assert_same(fast, slow)
    assert seen[True] == seen[False] and seen[True]
    np.testing.assert_array_equal(fast_agent.weights, slow_agent.weights)
    np.testing.assert_array_equal(fast_agent.eligibility_traces(), slow_agent.eligibility_traces())
    # every random stream stopped at the same place: the next draws agree
    np.testing.assert_array_equal(
        fast_agent.act(np.zeros((4, fast_agent.features.low.size))),
        slow_agent.act(np.zeros((4, slow_agent.features.low.size))),
    )
    if case == "diverging":
        assert fast.diverged.any()


@pytest.mark.parametrize(
    ("env_id", "refilled"), [("rlci/FlashingGoal-v0", False), ("rlci/PoleBalancing-v0", True)]
)
def test_compiled_loop_leaves_the_env_where_the_python_loop_does(
    env_id: str, refilled: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    """After training, the env continues identically (its Generators were settled): a
    task drawing at every step, and one drawing only at resets, whose small block is
    refilled while the sub-envs of finished runs idle."""
    if refilled:  # blocks sized to the episodes alone: the idling sub-envs exhaust them
        monkeypatch.setattr(_compiled_train, "_IDLE_RESETS", 1)
    refills = []
    refill = UniformBlocks.refill
    monkeypatch.setattr(
        UniformBlocks, "refill", lambda self, *a: refills.append(1) or refill(self, *a)
    )
    envs = []
    for compiled in (True, False):
        env = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
        agent = SarsaLambda.for_env(env, policy=EpsilonGreedy(0.3), seed=1)
        result = train(agent, env if compiled else gym.vector.VectorWrapper(env), 12)
        envs.append(env)
    assert len(set(result.steps.sum(axis=1))) > 1  # some runs idled while others ran
    assert (len(refills) > 1) == refilled  # the first block, then any refill
    for g, h in zip(envs[0].sub_env_rngs, envs[1].sub_env_rngs, strict=True):
        assert g.bit_generator.state == h.bit_generator.state
    actions = np.array([0, 1, 1]) % envs[0].single_action_space.n
    for _ in range(300):
        a, b = envs[0].step(actions), envs[1].step(actions)
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])


class _ProtocolOnly:
    """A SarsaLambda seen only through the members of TrainableAgent (none of its arrays)."""

    def __init__(self, agent: SarsaLambda) -> None:
        self._agent = agent

    n_runs = property(lambda self: self._agent.n_runs)
    n_actions = property(lambda self: self._agent.n_actions)
    run_ids = property(lambda self: self._agent.run_ids)
    diverged = property(lambda self: self._agent.diverged)
    restarts = property(lambda self: self._agent.restarts)

    def env_seeds(self) -> list[int]:
        return self._agent.env_seeds()

    def encode(self, obs: Any) -> Any:
        return self._agent.encode(obs)

    def begin_episode(self, runs: Any = None) -> None:
        self._agent.begin_episode(runs)

    def act(self, obs: Any) -> Any:
        return self._agent.act(obs)

    def step(self, *args: Any, **kwargs: Any) -> Any:
        return self._agent.step(*args, **kwargs)

    def q_values(self, obs: Any) -> Any:
        return self._agent.q_values(obs)


def test_an_agent_with_the_protocol_only_trains_in_the_python_loop(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    calls: list[int] = []
    compiled_train = _compiled_train.train_compiled
    monkeypatch.setattr(
        train_module, "train_compiled", lambda *a, **k: calls.append(1) or compiled_train(*a, **k)
    )
    results = []
    for wrap in (False, True):
        env = gym.make_vec(
            "rlci/FlashingGoal-v0", num_envs=3, vectorization_mode="vector_entry_point"
        )
        agent = SarsaLambda.for_env(env, policy=EpsilonGreedy(0.2), seed=3)
        assert isinstance(_ProtocolOnly(agent), TrainableAgent)
        results.append(train(_ProtocolOnly(agent) if wrap else agent, env, 5))
    assert calls == [1]  # the SarsaLambda itself ran compiled, the protocol-only one did not
    _assert_same(results[0], results[1])


def test_train_names_the_members_an_agent_lacks() -> None:
    env = gym.make_vec("rlci/FlashingGoal-v0", num_envs=1, vectorization_mode="vector_entry_point")
    with pytest.raises(TypeError, match=r"it lacks n_runs, n_actions, .*, q_values\); got"):
        train(object(), env, 1)  # type: ignore[arg-type]
