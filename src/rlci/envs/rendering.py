"""Drawing the navigation tasks: the room, its goals and the agent's trajectories.

Two helpers for the report and for users, both taking a :class:`RoomLayout` (every
navigation env has a ``layout`` property; MovingGoal also ``layout_for(goal_moved)``):

- :func:`trajectory_rgb` rasterises with plain numpy into an RGB ``uint8`` array (this is
  what ``render_mode="rgb_array"`` returns); no display and no matplotlib needed.
- :func:`plot_trajectory` draws onto a matplotlib ``Axes`` (created with the Agg backend
  when none is given), for figures.

Examples
--------
>>> import gymnasium as gym, numpy as np
>>> import rlci
>>> from rlci.envs import plot_trajectory, trajectory_rgb
>>> env = gym.make("rlci/FlashingGoal-v0")
>>> obs, info = env.reset(seed=0)
>>> path = [obs]
>>> for action in [0, 0, 2, 2]:
...     obs, *_ = env.step(action)
...     path.append(obs)
>>> image = trajectory_rgb(env.unwrapped.layout, [np.array(path)])
>>> image.shape, image.dtype
((256, 256, 3), dtype('uint8'))
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from rlci._typing import FloatArray
from rlci.envs._navigation import RoomLayout

UInt8Array = npt.NDArray[np.uint8]

_BACKGROUND = (245, 245, 245)
_WALL = (60, 60, 60)
_START = (40, 90, 200)
_AGENT = (20, 20, 20)
_PATH_COLORS: tuple[tuple[int, int, int], ...] = (
    (31, 119, 180),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (23, 190, 207),
)


def _trajectories_iv(trajectories: Sequence[object] | FloatArray) -> list[FloatArray]:
    """Normalise one (T, 2) array or a sequence of them to a list of float64 (T, 2) arrays."""
    if isinstance(trajectories, np.ndarray) and trajectories.ndim == 2:
        trajectories = [trajectories]
    result = []
    for i, path in enumerate(trajectories):
        array = np.asarray(path, dtype=np.float64)
        if array.ndim != 2 or array.shape[1] != 2 or array.shape[0] == 0:
            raise ValueError(
                f"trajectories[{i}] must be an array of positions of shape (T, 2) with T >= 1; "
                f"got shape {array.shape}"
            )
        result.append(array)
    return result


def _trajectory_rgb_iv(
    layout: object, trajectories: Sequence[object] | FloatArray, size: object
) -> tuple[RoomLayout, list[FloatArray], int]:
    """Validate the arguments of :func:`trajectory_rgb`."""
    if not isinstance(layout, RoomLayout):
        raise TypeError(f"layout must be a RoomLayout (env.unwrapped.layout); got {layout!r}")
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)):
        raise TypeError(f"size must be an int; got {size!r}")
    if not 16 <= size <= 4096:
        raise ValueError(f"size must be in [16, 4096] pixels; got {size!r}")
    return layout, _trajectories_iv(trajectories), int(size)


class _Canvas:
    """A square RGB image of the room, with world-to-pixel conversion."""

    def __init__(self, layout: RoomLayout, size: int) -> None:
        self.size = size
        self.low = np.asarray(layout.low)
        self.high = np.asarray(layout.high)
        self.scale = (size - 1) / (self.high - self.low)
        self.image = np.empty((size, size, 3), dtype=np.uint8)
        self.image[...] = _BACKGROUND
        grid = np.arange(size, dtype=np.float64)
        # Pixel centres in room units; image row 0 is the top of the room (largest y).
        self.x = self.low[0] + grid / self.scale[0]
        self.y = self.high[1] - grid / self.scale[1]

    def disc(
        self, center: Sequence[float] | FloatArray, radius: float, color: tuple[int, int, int]
    ) -> None:
        """Fill a disc given in room units."""
        inside = (self.x[None, :] - center[0]) ** 2 + (self.y[:, None] - center[1]) ** 2
        self.image[inside <= radius * radius] = color

    def dot(self, point: FloatArray, radius_px: float, color: tuple[int, int, int]) -> None:
        """Fill a disc of ``radius_px`` pixels around a point in room units."""
        self.disc(point, radius_px / float(self.scale[0]), color)

    def polyline(self, path: FloatArray, color: tuple[int, int, int]) -> None:
        """Draw the segments joining consecutive positions, about 2 pixels wide."""
        pixels = (path - self.low) * self.scale
        points = [pixels[:1]]
        for a, b in itertools.pairwise(pixels):
            n = int(np.ceil(np.max(np.abs(b - a)))) + 1
            points.append(a + np.linspace(0.0, 1.0, n)[:, None] * (b - a))
        samples = np.concatenate(points)
        cols = np.clip(np.rint(samples[:, 0]).astype(np.intp), 0, self.size - 1)
        rows = np.clip(self.size - 1 - np.rint(samples[:, 1]).astype(np.intp), 0, self.size - 1)
        for dr in (0, 1):
            for dc in (0, 1):
                self.image[
                    np.minimum(rows + dr, self.size - 1), np.minimum(cols + dc, self.size - 1)
                ] = color

    def border(self) -> None:
        """Draw the walls (a 2-pixel frame)."""
        self.image[:2], self.image[-2:], self.image[:, :2], self.image[:, -2:] = (_WALL,) * 4


def trajectory_rgb(
    layout: RoomLayout,
    trajectories: Sequence[object] | FloatArray = (),
    *,
    agent: FloatArray | None = None,
    size: int = 256,
) -> UInt8Array:
    """Draw the room, its goals and trajectories as an RGB image, with numpy only.

    Parameters
    ----------
    layout : RoomLayout
        The room (``env.unwrapped.layout``, or ``layout_for(goal_moved)`` for MovingGoal).
    trajectories : array (T, 2) or sequence of arrays (T_k, 2)
        Positions visited, in room units, e.g. the observations of an episode. Each is
        drawn as a polyline in its own colour, from a blue square (the start) on.
    agent : array (2,), optional
        A position to mark with a black dot (the agent now).
    size : int
        Width and height of the image in pixels.

    Returns
    -------
    image : ndarray of uint8, shape (size, size, 3)
        y grows upwards (row 0 is the top wall), x to the right.
    """
    layout, paths, size = _trajectory_rgb_iv(layout, trajectories, size)
    canvas = _Canvas(layout, size)
    for region in layout.regions:
        canvas.disc(region.center, region.radius, region.color)
    canvas.dot(np.asarray(layout.start), 4.0, _START)
    for k, path in enumerate(paths):
        canvas.polyline(path, _PATH_COLORS[k % len(_PATH_COLORS)])
    if agent is not None:
        canvas.dot(np.asarray(agent, dtype=np.float64), 5.0, _AGENT)
    canvas.border()
    return canvas.image


def plot_trajectory(
    layout: RoomLayout,
    trajectories: Sequence[object] | FloatArray = (),
    *,
    ax: Any = None,
    labels: Sequence[str] | None = None,
    title: str | None = None,
) -> Any:
    """Draw the room, its goals and trajectories onto a matplotlib Axes.

    Parameters
    ----------
    layout : RoomLayout
        The room (``env.unwrapped.layout``, or ``layout_for(goal_moved)`` for MovingGoal).
    trajectories : array (T, 2) or sequence of arrays (T_k, 2)
        Positions visited, in room units; one line each, ending in a dot.
    ax : matplotlib.axes.Axes, optional
        Where to draw; by default a new figure (Agg canvas, no display) is created.
    labels : sequence of str, optional
        A legend label per trajectory.
    title : str, optional
        The Axes title.

    Returns
    -------
    ax : matplotlib.axes.Axes
        The Axes drawn on (``ax.figure.savefig(...)`` writes it).
    """
    layout, paths, _ = _trajectory_rgb_iv(layout, trajectories, 256)
    if labels is not None and len(labels) != len(paths):
        raise ValueError(
            f"labels must have one entry per trajectory ({len(paths)}); got {len(labels)}"
        )
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Rectangle

    if ax is None:
        ax = Figure(figsize=(4, 4)).subplots()
    (x0, y0), (x1, y1) = layout.low, layout.high
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, linewidth=2, color="0.25"))
    for region in layout.regions:
        color = np.asarray(region.color) / 255.0
        ax.add_patch(Circle(region.center, region.radius, color=color, alpha=0.6))
        ax.annotate(region.name, region.center, ha="center", va="center", fontsize=8)
    ax.plot(*layout.start, marker="s", color=np.asarray(_START) / 255.0, linestyle="none")
    for k, path in enumerate(paths):
        color = np.asarray(_PATH_COLORS[k % len(_PATH_COLORS)]) / 255.0
        label = None if labels is None else labels[k]
        ax.plot(path[:, 0], path[:, 1], color=color, linewidth=1.2, label=label)
        ax.plot(path[-1, 0], path[-1, 1], marker="o", color=color, markersize=4)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    if labels is not None:
        ax.legend(fontsize=7, loc="best")
    if title is not None:
        ax.set_title(title)
    return ax
