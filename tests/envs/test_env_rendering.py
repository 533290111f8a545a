"""Rendering of the navigation tasks and the trajectory drawing helpers."""

from __future__ import annotations

import gymnasium as gym
import matplotlib
import numpy as np
import pytest

import rlci  # noqa: F401 - registers the environments
from rlci.envs import FlashingGoalEnv, MovingGoalEnv, plot_trajectory, trajectory_rgb

matplotlib.use("Agg")


def pixel(image: np.ndarray, layout_low: float, layout_high: float, x: float, y: float) -> tuple:
    """The colour of the pixel at room position (x, y) in a square image."""
    size = image.shape[0]
    scale = (size - 1) / (layout_high - layout_low)
    col = round((x - layout_low) * scale)
    row = size - 1 - round((y - layout_low) * scale)
    return tuple(image[row, col].tolist())


@pytest.mark.parametrize("env_id", ["rlci/FlashingGoal-v0", "rlci/MovingGoal-v0"])
def test_render_rgb_array_shape_and_dtype(env_id: str) -> None:
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.action_space.sample())
    frame = env.render()
    assert isinstance(frame, np.ndarray)
    assert frame.shape == (256, 256, 3) and frame.dtype == np.uint8


def test_render_shows_goals_path_and_agent() -> None:
    env = FlashingGoalEnv(render_mode="rgb_array", noise_prob=0.0)
    env.reset(seed=0)
    empty = env.render()
    for action in [0, 0, 0]:
        env.step(action)
    frame = env.render()
    assert frame is not None and empty is not None
    layout = env.layout
    small, flashing = layout.regions
    assert pixel(frame, 0.0, 1.0, *small.center) == small.color
    assert pixel(frame, 0.0, 1.0, *flashing.center) == flashing.color
    assert pixel(frame, 0.0, 1.0, 0.15, 0.45) == (20, 20, 20)  # the agent, 3 steps north
    changed = np.any(frame != empty, axis=2)
    assert changed[:, : frame.shape[1] // 4].any()  # the path along x = 0.15


def test_moving_goal_layout_before_and_after_the_move() -> None:
    env = MovingGoalEnv(render_mode="rgb_array", move_after_episodes=1)
    env.reset(seed=0)
    assert [r.name for r in env.layout.regions] == ["goal"]
    before = env.render()
    env.reset()
    assert [r.name for r in env.layout.regions] == ["old goal", "new goal"]
    after = env.render()
    assert before is not None and after is not None
    new = env.layout.regions[1]
    assert pixel(after, 0.0, 1.0, *new.center) == new.color
    assert pixel(before, 0.0, 1.0, *new.center) != new.color
    assert env.layout_for(False) == MovingGoalEnv().layout


def test_vector_render_gives_one_frame_per_sub_env() -> None:
    envs = gym.make_vec(
        "rlci/FlashingGoal-v0", num_envs=3, vectorization_mode="vector_entry_point",
        render_mode="rgb_array",
    )  # fmt: skip
    envs.reset(seed=0)
    frames = envs.render()
    assert isinstance(frames, tuple) and len(frames) == 3
    assert all(f.shape == (256, 256, 3) and f.dtype == np.uint8 for f in frames)


def test_trajectory_rgb_draws_each_path() -> None:
    layout = FlashingGoalEnv().layout
    paths = [np.array([[0.15, 0.15], [0.15, 0.95]]), np.array([[0.15, 0.15], [0.95, 0.15]])]
    image = trajectory_rgb(layout, paths, size=101)
    assert image.shape == (101, 101, 3)
    first, second = pixel(image, 0, 1, 0.15, 0.9), pixel(image, 0, 1, 0.35, 0.15)
    assert first != second and len({first, second, (245, 245, 245)}) == 3
    np.testing.assert_array_equal(
        trajectory_rgb(layout, paths[0], size=101)[:, :, 0].shape, (101, 101)
    )


def test_plot_trajectory_draws_on_axes() -> None:
    layout = MovingGoalEnv().layout_for(True)
    path = np.array([[0.5, 0.1], [0.6, 0.1], [0.6, 0.2]])
    ax = plot_trajectory(layout, [path, path + 0.1], labels=["a", "b"], title="t")
    assert len(ax.patches) == 1 + len(layout.regions)  # walls + goals
    xs = [line.get_xdata() for line in ax.get_lines() if len(line.get_xdata()) == 3]
    np.testing.assert_allclose(xs[0], path[:, 0])
    assert ax.get_title() == "t"
    ax.figure.canvas.draw()


def test_drawing_validation() -> None:
    layout = FlashingGoalEnv().layout
    with pytest.raises(TypeError, match="layout must be a RoomLayout"):
        trajectory_rgb("room", [])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"trajectories\[0\] must .* shape \(T, 2\).*\(3, 3\)"):
        trajectory_rgb(layout, [np.zeros((3, 3))])
    with pytest.raises(ValueError, match=r"size must be in .*; got 8"):
        trajectory_rgb(layout, [], size=8)
    with pytest.raises(TypeError, match=r"size must be an int; got 2\.5"):
        trajectory_rgb(layout, [], size=2.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="labels must have one entry per trajectory"):
        plot_trajectory(layout, [np.zeros((2, 2))], labels=["a", "b"])


def test_render_without_mode_warns_and_returns_none() -> None:
    env = FlashingGoalEnv()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None
