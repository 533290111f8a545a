"""The compiled form of the envs: vector_step with block-drawn uniforms is env.step, bitwise."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import error

import rlci
from rlci._rng import UniformBlocks
from rlci.envs import FlashingGoalEnv, MovingGoalEnv, MovingGoalVectorEnv, PoleBalancingEnv
from rlci.envs._compiled_form import compiled_form
from rlci.envs._kernels import (
    CompiledEnv,
    observe_row,
    observe_rows,
    outcome_row,
    outcome_rows,
    reset_row,
    reset_rows,
    step_row,
    step_rows,
    vector_step,
)
from rlci.envs.flashing_goal import FlashingGoalTask
from rlci.envs.moving_goal import MovingGoalTask
from rlci.envs.pole_balancing import PoleBalancingTask

CASES = [
    ("rlci/FlashingGoal-v0", {}),
    ("rlci/FlashingGoal-v0", {"start_noise": 0.05, "max_episode_steps": 40}),
    ("rlci/MovingGoal-v0", {"move_after_episodes": 5}),
    ("rlci/MovingGoal-v1", {"move_after_episodes": 5, "max_episode_steps": 50}),
    ("rlci/PoleBalancing-v0", {}),
    ("rlci/PoleBalancing-v0", {"start_noise": 0.04, "max_episode_steps": 15}),
]


def make_vec(env_id: str, **kwargs: Any) -> Any:
    """Five copies of ``env_id``, the vector entry point (which is not wrapped)."""
    return gym.make_vec(env_id, num_envs=5, vectorization_mode="vector_entry_point", **kwargs)


def info_outcomes(info: dict[str, Any], names: tuple[str, ...]) -> list[int]:
    """The outcome codes info states: the goal's index in ``names``, 0 if failed, else -1."""
    if "goal" in info:
        return [-1 if g == "none" else names.index(g) for g in info["goal"]]
    return [0 if f else -1 for f in info["failed"]]


class CompiledStepper:
    """Steps an env through its compiled form: vector_step on uniforms drawn in blocks."""

    def __init__(self, form: CompiledEnv, block_length: int) -> None:
        self.form = form
        self.blocks = UniformBlocks(form.generators, block_length)
        n = form.state.shape[0]
        self.obs = np.empty((n, form.obs_dim))
        self.reward = np.empty(n)
        self.terminated = np.empty(n, dtype=np.bool_)
        self.truncated = np.empty(n, dtype=np.bool_)
        self.outcome = np.empty(n, dtype=np.int64)
        self.refills = 0

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, ...]:
        """One vector_step, refilling the short rows until it goes through."""
        f, b = self.form, self.blocks
        while not vector_step(
            f.task_code, f.params, f.state, f.elapsed, f.autoreset, f.max_steps,
            actions.astype(np.int64), b.buffer, b.position,
            self.obs, self.reward, self.terminated, self.truncated, self.outcome,
        ):  # fmt: skip
            b.refill(b.remaining < max(f.n_step_uniforms, f.n_reset_uniforms))
            self.refills += 1
        return (
            self.obs.copy(), self.reward.copy(), self.terminated.copy(),
            self.truncated.copy(), self.outcome.copy(),
        )  # fmt: skip


@pytest.mark.parametrize(("env_id", "kwargs"), CASES)
def test_vector_step_with_uniform_blocks_is_env_step(env_id: str, kwargs: dict[str, Any]) -> None:
    reference, compiled = make_vec(env_id, **kwargs), make_vec(env_id, **kwargs)
    reference.reset(seed=17)
    compiled.reset(seed=17)
    form = compiled_form(compiled)
    assert form is not None
    stepper = CompiledStepper(form, block_length=7)
    rng = np.random.default_rng(5)
    n_actions = reference.single_action_space.n
    ends = 0
    for t in range(2000):
        actions = rng.integers(0, n_actions, 5)
        obs, reward, terminated, truncated, info = reference.step(actions)
        got = stepper.step(actions)
        for want, have in zip((obs, reward, terminated, truncated), got[:4], strict=True):
            assert want.dtype == have.dtype and want.tobytes() == have.tobytes(), f"step {t}"
        assert got[4].tolist() == info_outcomes(info, form.outcome_names), f"step {t}"
        ends += int(np.sum(terminated | truncated))
    assert ends > 40 and stepper.refills > 40  # many autoresets and refills
    stepper.blocks.settle()
    # The Python env is exactly as if env.step had been called: it goes on identically.
    for _ in range(300):
        actions = rng.integers(0, n_actions, 5)
        want, have = reference.step(actions), compiled.step(actions)
        for a, b in zip(want[:4], have[:4], strict=True):
            assert a.tobytes() == b.tobytes()
        for key in want[4]:
            np.testing.assert_array_equal(want[4][key], have[4][key])
    if isinstance(reference, MovingGoalVectorEnv):
        assert reference.episode.tolist() == compiled.episode.tolist()
        assert (reference.episode > 5).any()  # some copies saw the goal move


def test_vector_step_refuses_short_uniforms_and_changes_nothing() -> None:
    envs = make_vec("rlci/FlashingGoal-v0", start_noise=0.05)
    envs.reset(seed=0)
    form = compiled_form(envs)
    assert form is not None
    form.autoreset[2] = True  # row 2 resets (2 uniforms), the others step (4)
    u = np.full((5, 6), 0.5)
    u_pos = np.array([2, 2, 4, 2, 3])  # row 4 has 3 < 4 left
    arrays = (form.state, form.elapsed, form.autoreset, u_pos)
    before = [a.copy() for a in arrays]
    outs = (np.zeros((5, 2)), np.zeros(5), np.zeros(5, bool), np.zeros(5, bool), np.zeros(5, int))
    ok = vector_step(
        form.task_code, form.params, form.state, form.elapsed, form.autoreset, form.max_steps,
        np.zeros(5, dtype=np.int64), u, u_pos, *outs,
    )  # fmt: skip
    assert ok is False
    for a, b in zip(arrays, before, strict=True):
        np.testing.assert_array_equal(a, b)
    u_pos[4] = 2
    assert vector_step(
        form.task_code, form.params, form.state, form.elapsed, form.autoreset, form.max_steps,
        np.zeros(5, dtype=np.int64), u, u_pos, *outs,
    )  # fmt: skip
    assert u_pos.tolist() == [6, 6, 6, 6, 6]
    assert form.elapsed.tolist() == [1, 1, 0, 1, 1] and not form.autoreset.any()


def test_compiled_form_is_a_view_of_the_env() -> None:
    envs = make_vec("rlci/MovingGoal-v1", max_episode_steps=77)
    with pytest.raises(error.ResetNeeded):
        compiled_form(envs)
    envs.reset(seed=3)
    form = compiled_form(envs)
    assert form is not None
    assert (form.task_code, form.max_steps, form.obs_dim) == (1, 77, 2)
    assert (form.n_step_uniforms, form.n_reset_uniforms) == (3, 2)
    assert form.outcome_names == ("old", "new")
    assert form.generators == envs.sub_env_rngs
    assert all(a is b for a, b in zip(form.generators, envs.sub_env_rngs, strict=True))
    assert form.state.shape == (5, 4) and form.params.dtype == np.float64
    form.state[1, 0] = 0.3  # writes through to the env
    assert envs.reset(options={"reset_mask": np.eye(5, dtype=bool)[0]})[0][1, 0] == 0.3
    pole = make_vec("rlci/PoleBalancing-v0", max_episode_steps=None)
    pole.reset(seed=0)
    pole_form = compiled_form(pole)
    assert pole_form is not None
    assert (pole_form.task_code, pole_form.max_steps, pole_form.outcome_names) == (
        2,
        0,
        ("failed",),
    )
    assert pole_form.state is pole._task.state


@pytest.mark.parametrize(
    "env",
    [
        pytest.param(lambda: gym.make("rlci/FlashingGoal-v0"), id="gym.make (wrapped)"),
        pytest.param(
            lambda: gym.make_vec("rlci/FlashingGoal-v0", num_envs=2, vectorization_mode="sync"),
            id="SyncVectorEnv",
        ),
        pytest.param(lambda: gym.make("CartPole-v1").unwrapped, id="CartPole"),
        pytest.param(lambda: object(), id="object"),
    ],
)
def test_compiled_form_of_other_envs_is_none(env: Any) -> None:
    e = env()
    if hasattr(e, "reset"):
        e.reset(seed=0)
    assert compiled_form(e) is None


def test_single_env_rows_are_env_step() -> None:
    """step_row / reset_row / observe_row / outcome_row on a TaskEnv's form are its step."""
    reference, compiled = FlashingGoalEnv(start_noise=0.05), FlashingGoalEnv(start_noise=0.05)
    reference.reset(seed=8)
    compiled.reset(seed=8)
    form = compiled_form(compiled)
    assert form is not None and form.state.shape == (1, 3) and form.max_steps == 0
    rng, (g,) = np.random.default_rng(1), form.generators
    out = np.empty(2)
    for _ in range(500):
        action = int(rng.integers(0, 4))
        obs, reward, terminated, _, info = reference.step(action)
        u = g.random(form.n_step_uniforms)
        got_reward, got_terminated = step_row(form.task_code, form.params, form.state, 0, action, u)
        observe_row(form.task_code, form.params, form.state, 0, out)
        code = outcome_row(form.task_code, form.params, form.state, 0)
        assert out.tobytes() == obs.tobytes() and (got_reward, got_terminated) == (
            reward,
            terminated,
        )
        assert info["goal"] == ("none" if code < 0 else form.outcome_names[code])
        if terminated:
            obs, _ = reference.reset()
            reset_row(
                form.task_code, form.params, form.state, 0, g.random(form.n_reset_uniforms), False
            )
            observe_row(form.task_code, form.params, form.state, 0, out)
            assert out.tobytes() == obs.tobytes()
    assert compiled.step(0)[0].tobytes() == reference.step(0)[0].tobytes()


@pytest.mark.parametrize("make", [FlashingGoalEnv, PoleBalancingEnv])
def test_vector_step_on_a_single_env_is_a_sync_vector_env_over_it(make: Any) -> None:
    """A TaskEnv's form has one copy and no time limit; vector_step autoresets it."""
    reference = gym.vector.SyncVectorEnv([lambda: make()])
    compiled = make()
    reference.reset(seed=4)
    compiled.reset(seed=4)
    form = compiled_form(compiled)
    assert form is not None
    stepper = CompiledStepper(form, block_length=5)
    rng = np.random.default_rng(2)
    for _ in range(600):
        actions = rng.integers(0, compiled.action_space.n, 1)
        obs, reward, terminated, truncated, _ = reference.step(actions)
        got = stepper.step(actions)
        for want, have in zip((obs, reward, terminated, truncated), got[:4], strict=True):
            assert want.tobytes() == have.tobytes()
    stepper.blocks.settle()


# The numpy dynamics of rlci 0.2.0 (which the kernels replaced), kept as oracles.
DIRECTIONS = np.array([[0.0, 1.0], [0.0, -1.0], [1.0, 0.0], [-1.0, 0.0]])


def numpy_move(position, actions, u, p):  # type: ignore[no-untyped-def]
    """rlci 0.2.0's ``_navigation.move``."""
    displacement = p.step_size * DIRECTIONS[actions]
    perturbed = u[:, :1] < p.noise_prob
    displacement = displacement + perturbed * (p.noise_scale * (2.0 * u[:, 1:3] - 1.0))
    return np.clip(position + displacement, p.room_low, p.room_high)


def numpy_in_region(position, center, radius):  # type: ignore[no-untyped-def]
    """rlci 0.2.0's ``_navigation.in_region``."""
    offset = position - np.asarray(center)
    return np.einsum("bi,bi->b", offset, offset) <= radius * radius


def numpy_start(u, p):  # type: ignore[no-untyped-def]
    """rlci 0.2.0's ``_navigation.start_positions``."""
    jitter = p.start_noise * (2.0 * u - 1.0)
    return np.clip(np.asarray(p.start) + jitter, p.room_low, p.room_high)


def numpy_flashing_goal_step(position, actions, u, p):  # type: ignore[no-untyped-def]
    """rlci 0.2.0's ``flashing_goal_step``."""
    new = numpy_move(position, actions, u[:, :3], p)
    small = numpy_in_region(new, p.small_goal_center, p.small_goal_radius)
    flashing = numpy_in_region(new, p.flashing_goal_center, p.flashing_goal_radius)
    k = len(p.flashing_rewards)
    flash = np.asarray(p.flashing_rewards)[np.minimum((u[:, 3] * k).astype(np.intp), k - 1)]
    reward = np.where(small, p.small_goal_reward, np.where(flashing, flash, p.step_reward))
    return new, reward, np.where(small, 1, np.where(flashing, 2, 0))


def numpy_moving_goal_step(position, actions, u, goal_moved, p):  # type: ignore[no-untyped-def]
    """rlci 0.2.0's ``moving_goal_step``."""
    new = numpy_move(position, actions, u, p)
    in_old = numpy_in_region(new, p.goal_center, p.goal_radius)
    in_new = goal_moved & numpy_in_region(new, p.new_goal_center, p.goal_radius)
    old_reward = np.where(goal_moved, p.old_goal_reward, p.goal_reward)
    reward = np.where(in_new, p.goal_reward, np.where(in_old, old_reward, p.step_reward))
    return new, reward, np.where(in_new, 2, np.where(in_old, 1, 0))


def random_rows(n: int, n_u: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions in the unit room (half of them near a goal), actions and uniforms."""
    rng = np.random.default_rng(seed)
    position = rng.random((n, 2))
    near = rng.choice([[0.65, 0.15], [0.85, 0.85], [0.15, 0.85], [0.45, 0.45], [0.75, 0.75]], n)
    position[: n // 2] = np.clip(near[: n // 2] + rng.uniform(-0.25, 0.25, (n // 2, 2)), 0, 1)
    return position, rng.integers(0, 4, n), rng.random((n, n_u))


def kernel_step(task, position, actions, u):  # type: ignore[no-untyped-def]
    """step_rows on ``task`` from ``position``: positions, rewards, terminated, outcomes."""
    task.state[:, :2] = position
    reward, terminated = np.empty(len(u)), np.empty(len(u), dtype=np.bool_)
    step_rows(task.task_code, task.param_vector, task.state, actions, u, reward, terminated)
    obs, outcome = np.empty((len(u), 2)), np.empty(len(u), dtype=np.int64)
    observe_rows(task.task_code, task.param_vector, task.state, obs)
    outcome_rows(task.task_code, task.param_vector, task.state, outcome)
    return obs, reward, terminated, outcome


@pytest.mark.parametrize("noise_prob", [0.0, 0.1, 0.6, 1.0])
def test_flashing_goal_kernel_is_the_numpy_dynamics(noise_prob: float) -> None:
    p = FlashingGoalEnv(noise_prob=noise_prob, noise_scale=0.3, step_size=0.13).params
    position, actions, u = random_rows(4000, 4, seed=1)
    want_position, want_reward, want_code = numpy_flashing_goal_step(position, actions, u, p)
    task = FlashingGoalTask(p, len(u))
    obs, reward, terminated, outcome = kernel_step(task, position, actions, u)
    assert obs.tobytes() == want_position.tobytes() and reward.tobytes() == want_reward.tobytes()
    assert (outcome + 1).tolist() == want_code.tolist()
    assert terminated.tolist() == (want_code != 0).tolist() and 0 < terminated.mean() < 1


@pytest.mark.parametrize("env", [MovingGoalEnv, rlci.envs.MovingGoalV1Env])
def test_moving_goal_kernel_is_the_numpy_dynamics(env: Any) -> None:
    p = env(noise_prob=0.5, noise_scale=0.2, move_after_episodes=5, old_goal_reward=-3.0).params
    position, actions, u = random_rows(4000, 3, seed=2)
    task = MovingGoalTask(p, len(u))
    task.state[:, 3] = np.random.default_rng(3).integers(1, 11, len(u))  # episodes 1 to 10
    goal_moved = task.goal_moved
    want_position, want_reward, want_code = numpy_moving_goal_step(
        position, actions, u, goal_moved, p
    )
    obs, reward, terminated, outcome = kernel_step(task, position, actions, u)
    assert obs.tobytes() == want_position.tobytes() and reward.tobytes() == want_reward.tobytes()
    assert (outcome + 1).tolist() == want_code.tolist()
    assert terminated.tolist() == (want_code != 0).tolist()
    assert {(m, c) for m, c in zip(goal_moved, want_code, strict=True)} >= {(True, 2), (True, 1)}


def test_resets_are_the_numpy_ones() -> None:
    u = np.random.default_rng(4).random((500, 4))
    rows = np.arange(500) % 3 != 0
    restarted = np.arange(500) % 2 == 0
    for task in (
        FlashingGoalTask(FlashingGoalEnv(start_noise=0.1).params, 500),
        MovingGoalTask(MovingGoalEnv(start=(0.05, 0.5), start_noise=0.08).params, 500),
    ):
        task.state[:, 2:] = 2.0  # a goal code and (MovingGoal) episode 2
        before = task.state.copy()
        reset_rows(task.task_code, task.param_vector, task.state, rows, u, restarted)
        want = numpy_start(u[rows, :2], task.params)
        assert task.state[rows, :2].tobytes() == want.tobytes()
        assert (task.state[rows, 2] == 0).all()
        assert task.state[~rows].tobytes() == before[~rows].tobytes()
        if isinstance(task, MovingGoalTask):
            assert task.episode.tolist() == np.where(rows, np.where(restarted, 1, 3), 2).tolist()
    pole = PoleBalancingTask(PoleBalancingEnv(start_noise=0.05).params, 500)
    reset_rows(pole.task_code, pole.param_vector, pole.state, rows, u, restarted)
    assert pole.state[rows].tobytes() == (0.05 * (2.0 * u[rows] - 1.0)).tobytes()
    assert not pole.failed.any()
