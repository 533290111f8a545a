"""The train loop: NEXT_STEP autoreset, outcomes, divergence, records, seeds across batch sizes."""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import rlci  # noqa: F401 - registers the rlci tasks
from rlci.agents import (
    BootstrapUCB,
    ConfidenceLambda,
    EpisodeSummary,
    EpsilonGreedy,
    Greedy,
    NormalUCB,
    SarsaLambda,
    TrainResult,
    episode_outcomes,
    train,
)
from rlci.agents._compiled_train import can_compile
from rlci.features import TileCoder

MakeVec = Callable[..., gym.vector.VectorEnv]
Make = Callable[..., gym.Env[np.ndarray, int]]


def chain_agent(n_runs: int = 1, **kwargs: Any) -> SarsaLambda:
    coder = TileCoder([0.0], [1.0], num_tilings=1, tiles_per_dim=4)
    kwargs.setdefault("gamma", 0.9)
    return SarsaLambda(coder, 2, n_runs=n_runs, alpha=0.5, lam=0.8, **kwargs)


def test_train_equals_a_hand_written_loop_without_learning_across_resets(
    make_chain: Make, make_chain_vec: MakeVec
) -> None:
    agent = chain_agent(policy=EpsilonGreedy(0.3), seed=5)
    result = train(agent, make_chain_vec(1, max_steps=6), 8)
    # The same agent, the same env, the plain single-env loop of Sutton and Barto.
    ref = chain_agent(policy=EpsilonGreedy(0.3), seed=5)
    env = make_chain(max_steps=6)
    steps, returns, outcomes = [], [], []
    o, _ = env.reset(seed=ref.env_seeds()[0])
    for _ in range(8):
        ref.begin_episode()
        a = ref.act(o[None])
        n, total = 0, 0.0
        while True:
            o2, r, term, trunc, info = env.step(int(a[0]))
            a2 = ref.act(o2[None])
            ref.update(o[None], a, [r], o2[None], a2, [term])
            n, total = n + 1, total + float(r)
            o, a = o2, a2
            if term or trunc:
                outcomes.append(info["goal"] if term else "timeout")
                break
        steps.append(n)
        returns.append(total)
        # The action chosen in the terminal observation is discarded; the next episode's
        # first action is chosen in the reset observation.
        o, _ = env.reset()
    np.testing.assert_array_equal(result.steps[0], steps)
    np.testing.assert_array_equal(result.returns[0], returns)
    np.testing.assert_array_equal(result.outcomes[0], outcomes)
    np.testing.assert_array_equal(agent.weights, ref.weights)
    assert set(outcomes) == {"end", "timeout"}


def test_outcomes_steps_and_returns_are_consistent(make_chain_vec: MakeVec) -> None:
    agent = chain_agent(n_runs=3, policy=EpsilonGreedy(0.3), seed=1)
    result = train(agent, make_chain_vec(3, max_steps=5), 20)
    assert isinstance(result, TrainResult)
    assert result.steps.shape == result.returns.shape == result.outcomes.shape == (3, 20)
    end = result.outcomes == "end"
    assert np.all(result.returns[end] == 1.0) and np.all(result.steps[end] >= 3)
    assert np.all(result.returns[~end] == 0.0) and np.all(result.steps[~end] == 5)
    assert set(np.unique(result.outcomes)) <= {"end", "timeout"}
    assert result.total_steps == result.steps.sum()
    records = result.records
    assert records["run"].size == 60 and records["outcome"][0] == result.outcomes[0, 0]
    assert not result.diverged.any() and np.all(result.diverged_episode == -1)


def test_a_diverging_run_is_reported_and_the_others_are_unaffected(make_chain: Make) -> None:
    env = gym.vector.SyncVectorEnv(
        [lambda: make_chain(goal_reward=np.inf), lambda: make_chain(goal_reward=1.0)]
    )
    agent = chain_agent(n_runs=2, policy=Greedy(), seed=0)
    result = train(agent, env, 6)
    np.testing.assert_array_equal(result.diverged, [True, False])
    assert result.diverged_episode[0] == 0
    assert np.all(result.outcomes[0] == "diverged")
    assert np.all(np.isnan(result.returns[0, 1:])) and np.all(result.steps[0, 1:] == 0)
    alone = train(
        chain_agent(policy=Greedy(), seed=0, run_ids=[1]),
        gym.vector.SyncVectorEnv([lambda: make_chain(goal_reward=1.0)]),
        6,
    )
    np.testing.assert_array_equal(result.steps[1], alone.steps[0])
    np.testing.assert_array_equal(result.outcomes[1], alone.outcomes[0])


def test_trajectories_and_q_track(make_chain_vec: MakeVec) -> None:
    agent = chain_agent(n_runs=2, policy=EpsilonGreedy(0.2), seed=3)
    state = np.array([0.125])
    result = train(
        agent, make_chain_vec(2, max_steps=8), 5, record_episodes=(0, 4), track_q=(state, 1)
    )
    assert [(t.run, t.episode) for t in result.trajectories] == [(0, 0), (0, 4), (1, 0), (1, 4)]
    for t in result.trajectories:
        assert t.positions.shape == (result.steps[t.run, t.episode] + 1, 1)
        assert t.positions[0, 0] == 0.125  # every episode starts in state 0
        assert t.outcome == result.outcomes[t.run, t.episode]
        assert t.rewards.sum() == result.returns[t.run, t.episode]
    assert result.q_track is not None
    for r in range(2):
        assert result.q_track[r].shape == (result.steps[r].sum(),)
        assert result.q_track[r][-1] == pytest.approx(
            float(agent.q_values(np.tile(state, (2, 1)))[r, 1])
        )


def test_single_env_is_one_run(make_chain: Make, make_chain_vec: MakeVec) -> None:
    single = train(chain_agent(policy=EpsilonGreedy(0.2), seed=4), make_chain(), 6)
    vector = train(chain_agent(policy=EpsilonGreedy(0.2), seed=4), make_chain_vec(1), 6)
    np.testing.assert_array_equal(single.steps, vector.steps)


@pytest.mark.parametrize(
    "policy", [EpsilonGreedy(0.1), BootstrapUCB(n_resamples=200)], ids=["eps", "bootstrap"]
)
def test_a_run_is_the_same_in_a_batch_of_1_and_of_4(policy: Any) -> None:
    def run(n_envs: int, run_ids: list[int]) -> TrainResult:
        env = gym.make_vec(
            "rlci/FlashingGoal-v0", num_envs=n_envs, vectorization_mode="vector_entry_point"
        )
        agent = SarsaLambda.for_env(
            env,
            num_tilings=4,
            tiles_per_dim=6,
            policy=policy,
            alpha=0.5,
            lam=0.9,
            seed=11,
            run_ids=run_ids,
        )
        return train(agent, env, 4, track_q=([0.5, 0.5], 0))

    batch = run(4, [0, 1, 2, 3])
    alone = run(1, [2])
    np.testing.assert_array_equal(batch.steps[2], alone.steps[0])
    np.testing.assert_array_equal(batch.returns[2], alone.returns[0])
    np.testing.assert_array_equal(batch.outcomes[2], alone.outcomes[0])
    assert batch.q_track is not None and alone.q_track is not None
    np.testing.assert_array_equal(batch.q_track[2], alone.q_track[0])
    assert not np.array_equal(batch.steps[0], batch.steps[1])


def test_mountain_car_smoke() -> None:
    """Sarsa(lambda) with tiles learns Mountain Car (Sutton and Barto 2018, Figure 10.2)."""
    env = gym.make_vec(
        "MountainCar-v0", num_envs=2, vectorization_mode="sync", max_episode_steps=1000
    )
    agent = SarsaLambda.for_env(
        env, num_tilings=8, tiles_per_dim=8, policy=Greedy(), alpha=0.5, lam=0.9, seed=0
    )
    result = train(agent, env, 25)
    assert np.all(result.outcomes[:, -5:] == "terminated")
    assert result.steps[:, -5:].mean() < 0.6 * result.steps[:, 0].mean()


def test_validation(make_chain: Make, make_chain_vec: MakeVec) -> None:
    agent = chain_agent(n_runs=2)
    with pytest.raises(TypeError, match="agent must be a SarsaLambda"):
        train(object(), make_chain_vec(2), 3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="n_episodes must be >= 1; got 0"):
        train(agent, make_chain_vec(2), 0)
    with pytest.raises(TypeError, match="n_episodes must be an int"):
        train(agent, make_chain_vec(2), 2.0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"env must have num_envs == agent.n_runs \(2\)"):
        train(agent, make_chain_vec(3), 3)
    with pytest.raises(ValueError, match=r"a single \(non-vector\) env serves one run"):
        train(agent, make_chain(), 3)
    with pytest.raises(TypeError, match="env must be a gymnasium Env or VectorEnv"):
        train(agent, "chain", 3)
    with pytest.raises(ValueError, match=r"record_episodes must be in \[0, 3\)"):
        train(agent, make_chain_vec(2), 3, record_episodes=(3,))
    with pytest.raises(ValueError, match=r"track_q action must be in \[0, 2\)"):
        train(agent, make_chain_vec(2), 3, track_q=([0.1], 2))
    same_step = gym.vector.SyncVectorEnv(
        [make_chain, make_chain], autoreset_mode=gym.vector.AutoresetMode.SAME_STEP
    )
    with pytest.raises(ValueError, match="env must use NEXT_STEP autoreset"):
        train(agent, same_step, 3)


def test_episode_outcomes_from_vector_info() -> None:
    info = {
        "goal": np.array(["none", "small", "old", "none"], dtype=object),
        "_goal": np.array([True, True, True, False]),
        "failed": np.array([True, False, False, False]),
        "_failed": np.ones(4, dtype=bool),
    }
    terminated = np.array([True, True, True, False])
    assert episode_outcomes(info, terminated, np.arange(4)) == ["failed", "small", "old", "timeout"]
    assert episode_outcomes({}, np.array([True, False]), np.arange(2)) == ["terminated", "timeout"]


def test_pole_balancing_with_confidence_tuned_lambda() -> None:
    env = gym.make_vec("rlci/PoleBalancing-v0", num_envs=2, vectorization_mode="vector_entry_point")
    agent = SarsaLambda.for_env(
        env,
        num_tilings=8,
        tiles_per_dim=6,
        table_size=2**15,
        policy=Greedy(),
        initial_value=50.0,
        alpha=0.5,
        lam=ConfidenceLambda(NormalUCB()),
        seed=0,
    )
    assert not agent.features.hashed  # 8 * 7**4 = 19,208 tiles fit: exact indices
    result = train(agent, env, 5)
    assert set(np.unique(result.outcomes)) <= {"failed", "timeout"}
    assert np.all((agent.lam_t >= 0) & (agent.lam_t <= 1))


def test_records_is_an_attribute_like_its_siblings(make_chain_vec: MakeVec) -> None:
    result = train(chain_agent(n_runs=2, seed=3), make_chain_vec(2, max_steps=5), 3)
    assert isinstance(TrainResult.records, property)
    np.testing.assert_array_equal(result.records["return"], result.returns.ravel())
    np.testing.assert_array_equal(result.records["run"], [0, 0, 0, 1, 1, 1])


def test_on_episode_receives_each_episodes_metrics(
    make_chain_vec: MakeVec, make_chain: Make
) -> None:
    seen: list[EpisodeSummary] = []
    agent = chain_agent(n_runs=2, policy=EpsilonGreedy(0.3), seed=1, run_ids=[4, 7])
    result = train(agent, make_chain_vec(2, max_steps=5), 4, on_episode=seen.append)
    assert len(seen) == 8
    for s in seen:
        assert s.run_id == (4, 7)[s.run]
        assert s.steps == result.steps[s.run, s.episode]
        assert s.episode_return == result.returns[s.run, s.episode]
        assert s.outcome == result.outcomes[s.run, s.episode]
    assert sorted((s.run, s.episode) for s in seen) == [(r, e) for r in range(2) for e in range(4)]
    diverging: list[EpisodeSummary] = []
    env = gym.vector.SyncVectorEnv(
        [lambda: make_chain(goal_reward=np.inf), lambda: make_chain(goal_reward=1.0)]
    )
    train(chain_agent(n_runs=2, policy=Greedy(), seed=0), env, 3, on_episode=diverging.append)
    assert [(s.run, s.episode, s.outcome) for s in diverging if s.run == 0] == [(0, 0, "diverged")]


def test_for_env_takes_bounds_for_an_unbounded_box() -> None:
    env = gym.make("CartPole-v1")
    with pytest.raises(ValueError, match=r"unbounded in dimension\(s\) \[1, 3\].*pass bounds="):
        SarsaLambda.for_env(env)
    low, high = [-2.4, -3.0, -0.21, -3.5], [2.4, 3.0, 0.21, 3.5]
    agent = SarsaLambda.for_env(env, bounds=(low, high), num_tilings=4, tiles_per_dim=4)
    np.testing.assert_array_equal(agent.features.low, low)
    result = train(agent, env, 2)
    assert (result.steps > 0).all()
    with pytest.raises(ValueError, match=r"one value per observation dimension \(4\); got 2"):
        SarsaLambda.for_env(env, bounds=([0.0, 0.0], [1.0, 1.0]))
    with pytest.raises(TypeError, match="bounds must be a pair"):
        SarsaLambda.for_env(env, bounds=3)  # type: ignore[arg-type]


def _final_count(stderr: str) -> str:
    """The last ``n/total`` a tqdm bar drew."""
    counts = re.findall(r"(\d+/\d+) \[", stderr)
    assert counts, stderr
    return counts[-1]


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "python"])
def test_progress_shows_a_bar_over_every_runs_episodes(
    compiled: bool, capsys: pytest.CaptureFixture[str]
) -> None:
    def run(progress: bool) -> TrainResult:
        env = gym.make_vec(
            "rlci/FlashingGoal-v0", num_envs=3, vectorization_mode="vector_entry_point"
        )
        agent = SarsaLambda.for_env(
            env, num_tilings=4, tiles_per_dim=6, policy=EpsilonGreedy(0.1), seed=3
        )
        assert can_compile(agent, env, False)
        track = None if compiled else ([0.5, 0.5], 0)  # tracking Q runs the Python loop
        return train(agent, env, 5, track_q=track, progress=progress)

    quiet = run(False)
    assert capsys.readouterr().err == ""
    shown = run(True)
    stderr = capsys.readouterr().err
    assert stderr.lstrip("\r").startswith("train:") and _final_count(stderr) == "15/15"
    np.testing.assert_array_equal(shown.steps, quiet.steps)
    np.testing.assert_array_equal(shown.returns, quiet.returns)


def test_progress_counts_a_diverged_runs_remaining_episodes_and_keeps_on_episode(
    make_chain: Make, capsys: pytest.CaptureFixture[str]
) -> None:
    env = gym.vector.SyncVectorEnv(
        [lambda: make_chain(goal_reward=np.inf), lambda: make_chain(goal_reward=1.0)]
    )
    seen: list[EpisodeSummary] = []
    agent = chain_agent(n_runs=2, policy=Greedy(), seed=0)
    train(agent, env, 4, on_episode=seen.append, progress=True)
    assert _final_count(capsys.readouterr().err) == "8/8"
    assert len(seen) == 5  # the diverged episode of run 0 and the 4 of run 1
    with pytest.raises(TypeError, match="progress must be"):
        train(chain_agent(policy=Greedy()), make_chain(), 1, progress=1)  # type: ignore[arg-type]
