"""MovingGoal: rewards, the move after 150 episodes, the old region after the move."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import rlci  # noqa: F401 - registers the environments
from rlci.envs import MovingGoalEnv

N, S, E, W = 0, 1, 2, 3
TO_OLD = [W] * 3 + [N] * 7  # start (0.5, 0.1) -> (0.2, 0.8), inside the old goal
TO_NEW = [E] * 3 + [N] * 7  # start (0.5, 0.1) -> (0.8, 0.8), inside the new goal


def walk(env: gym.Env, actions: list[int]) -> list[tuple]:
    """Step through ``actions``, stopping when an episode ends."""
    out = []
    for a in actions:
        out.append(env.step(a))
        if out[-1][2] or out[-1][3]:
            break
    return out


def test_before_the_move_old_goal_pays_ten_minus_one_per_step() -> None:
    env = MovingGoalEnv(noise_prob=0.0)
    _, info = env.reset(seed=0)
    assert info == {"goal": "none", "goal_moved": False}
    steps = walk(env, TO_OLD)
    assert len(steps) == 10
    assert [s[1] for s in steps] == [-1.0] * 9 + [10.0]
    assert steps[-1][2] is True and steps[-1][4] == {"goal": "old", "goal_moved": False}


def test_before_the_move_the_new_region_is_not_a_goal() -> None:
    env = MovingGoalEnv(noise_prob=0.0)
    env.reset(seed=0)
    steps = walk(env, [*TO_NEW, N])
    assert len(steps) == 11 and not any(s[2] for s in steps)
    assert all(s[1] == -1.0 and s[4]["goal"] == "none" for s in steps)


def test_goal_moves_after_150_episodes_counted_by_resets() -> None:
    env = gym.make("rlci/MovingGoal-v0", noise_prob=0.0)
    moved = [env.reset(seed=0)[1]["goal_moved"]]
    moved += [env.reset()[1]["goal_moved"] for _ in range(199)]
    assert moved == [False] * 150 + [True] * 50
    assert env.unwrapped.episode == 200
    # After the move: the new goal pays +10, the old one ends the episode with 0.
    steps = walk(env, TO_NEW)
    assert steps[-1][1:3] == (10.0, True) and steps[-1][4] == {"goal": "new", "goal_moved": True}
    env.reset()
    steps = walk(env, TO_OLD)
    assert [s[1] for s in steps] == [-1.0] * 9 + [0.0]
    assert steps[-1][2] is True and steps[-1][4] == {"goal": "old", "goal_moved": True}


def test_new_goal_is_within_fifty_steps_of_the_old_one() -> None:
    p = MovingGoalEnv().params
    assert p.move_after_episodes == 150 and p.max_move_steps == 50
    dx, dy = np.subtract(p.new_goal_center, p.goal_center)
    assert (abs(dx) + abs(dy)) / p.step_size <= 50
    assert p.new_goal_center != p.goal_center


def test_both_goals_are_equally_far_from_the_start() -> None:
    env = MovingGoalEnv(noise_prob=0.0, move_after_episodes=0)
    env.reset(seed=0)
    to_new = walk(env, TO_NEW)
    env.reset()
    to_old = walk(env, TO_OLD)
    assert len(to_new) == len(to_old) == 10


def test_a_seeded_reset_restarts_the_episode_count() -> None:
    env = MovingGoalEnv(move_after_episodes=2)
    flags = [env.reset(seed=1)[1]["goal_moved"]] + [env.reset()[1]["goal_moved"] for _ in range(3)]
    assert flags == [False, False, True, True]
    assert env.reset(seed=1)[1]["goal_moved"] is False and env.episode == 1


def test_each_sub_env_counts_its_own_episodes() -> None:
    envs = gym.make_vec(
        "rlci/MovingGoal-v0", num_envs=2, vectorization_mode="vector_entry_point",
        noise_prob=0.0, move_after_episodes=1,
    )  # fmt: skip
    _, info = envs.reset(seed=0)
    assert info["goal_moved"].tolist() == [False, False]
    # Sub-env 0 reaches the old goal (10 steps) and is reset on step 11; sub-env 1 bumps
    # into the south wall.
    for action in TO_OLD:
        envs.step(np.array([action, S]))
    _, reward, terminated, _, info = envs.step(np.array([N, S]))
    assert envs.episode.tolist() == [2, 1]
    assert info["goal_moved"].tolist() == [True, False] and info["_goal_moved"].all()
    assert reward.tolist() == [0.0, -1.0] and not terminated.any()


def test_time_limit_truncates() -> None:
    env = gym.make("rlci/MovingGoal-v0")
    env.reset(seed=0)
    for t in range(200):
        _, reward, terminated, truncated, _ = env.step(S)
        assert reward == -1.0 and not terminated
        assert truncated is (t == 199)
