"""Shared pieces of the two navigation tasks: the room, the moves, the goal regions.

Validation (on :mod:`rlci._validation`'s checks) and layout helpers shared by
:mod:`rlci.envs.flashing_goal` and :mod:`rlci.envs.moving_goal`; their dynamics are kernels
in :mod:`rlci.envs._navigation_kernels`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from rlci._typing import FloatArray, IntArray
from rlci._validation import check_real, show
from rlci.envs import _navigation_kernels
from rlci.envs._core import BatchTask

ACTION_NAMES: tuple[str, ...] = ("N", "S", "E", "W")
"""The four actions, in order: 0 = north (+y), 1 = south (-y), 2 = east (+x), 3 = west (-x)."""


@dataclass(frozen=True)
class Region:
    """A circular region of the room (a goal), for drawing and for membership tests.

    Attributes
    ----------
    name : str
        What the region is ("small goal", "flashing goal", "old goal", "new goal").
    center : tuple of float
        Its centre (x, y), in room units.
    radius : float
        Its radius, in room units; a position is inside when its distance is <= radius.
    color : tuple of int
        RGB colour used by the drawing helpers.
    """

    name: str
    center: tuple[float, float]
    radius: float
    color: tuple[int, int, int]


@dataclass(frozen=True)
class RoomLayout:
    """What the drawing helpers need to know about a navigation task's room.

    Attributes
    ----------
    low, high : tuple of float
        Lower-left and upper-right corners of the room, in room units.
    start : tuple of float
        The start position (x, y).
    regions : tuple of Region
        The goal regions, drawn in order.
    """

    low: tuple[float, float]
    high: tuple[float, float]
    start: tuple[float, float]
    regions: tuple[Region, ...]


def move(
    position: FloatArray,
    actions: IntArray,
    u: FloatArray,
    *,
    step_size: float,
    noise_prob: float,
    noise_scale: float,
    low: FloatArray,
    high: FloatArray,
) -> FloatArray:
    """One move of every agent: the action's step, perturbed with probability ``noise_prob``.

    ``position`` (B, 2), ``actions`` (B,), ``u`` (B, 3) uniforms on [0, 1): the move is
    perturbed when ``u[:, 0] < noise_prob``, by ``noise_scale * (2 u[:, 1:3] - 1)`` (uniform
    on [-noise_scale, noise_scale] in x and y). The walls stop the agent: positions are
    clipped to the room [low, high]. This is the envs' own kernel,
    :func:`rlci.envs._navigation_kernels.move`, on a batch.
    """
    result: FloatArray = _navigation_kernels.move_rows(
        np.ascontiguousarray(position, dtype=np.float64),
        np.asarray(actions, dtype=np.int64),
        np.ascontiguousarray(u, dtype=np.float64),
        float(step_size), float(noise_prob), float(noise_scale),
        np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64),
    )  # fmt: skip
    return result


def point_iv(value: object, name: str) -> tuple[float, float]:
    """Validate an (x, y) pair of finite floats."""
    try:
        point = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a pair of floats (x, y); got {show(value)}") from None
    if point.shape != (2,):
        raise ValueError(f"{name} must be a pair of floats (x, y); got {show(value)}")
    if not np.all(np.isfinite(point)):
        raise ValueError(f"{name} must be finite; got {show(value)}")
    return (float(point[0]), float(point[1]))


def positive(value: object, name: str) -> float:
    """``value`` as a finite float > 0 (:func:`rlci._validation.check_real`)."""
    return check_real(value, name, low=0.0, low_open=True)


def non_negative(value: object, name: str) -> float:
    """``value`` as a finite float >= 0 (:func:`rlci._validation.check_real`)."""
    return check_real(value, name, low=0.0)


def room_iv(
    room_low: object, room_high: object, step_size: object
) -> tuple[tuple[float, float], tuple[float, float], float]:
    """Validate the room's corners and the step size (smaller than the room)."""
    low = point_iv(room_low, "room_low")
    high = point_iv(room_high, "room_high")
    if not (low[0] < high[0] and low[1] < high[1]):
        raise ValueError(f"room_high must exceed room_low in x and y; got {low!r} and {high!r}")
    step = positive(step_size, "step_size")
    if step >= min(high[0] - low[0], high[1] - low[1]):
        raise ValueError(f"step_size must be smaller than the room; got {step_size!r}")
    return low, high, step


def inside_iv(
    point: tuple[float, float],
    name: str,
    low: tuple[float, float],
    high: tuple[float, float],
) -> None:
    """Check that ``point`` lies in the room."""
    if not (low[0] <= point[0] <= high[0] and low[1] <= point[1] <= high[1]):
        raise ValueError(f"{name} must lie in the room [{low}, {high}]; got {point!r}")


def disjoint_iv(regions: Sequence[tuple[str, tuple[float, float], float]]) -> None:
    """Check that no two goal discs overlap (which goal ended an episode must be clear)."""
    for i, (name_a, center_a, radius_a) in enumerate(regions):
        for name_b, center_b, radius_b in regions[i + 1 :]:
            if math.dist(center_a, center_b) <= radius_a + radius_b:
                raise ValueError(
                    f"the {name_a} and the {name_b} must not overlap; got centres "
                    f"{center_a!r} and {center_b!r} with radii {radius_a!r} and {radius_b!r}"
                )


def start_outside_iv(
    start: tuple[float, float],
    start_noise: float,
    regions: Sequence[tuple[str, tuple[float, float], float]],
) -> None:
    """Check that every start (``start`` +- ``start_noise``) is outside every goal region."""
    reach = start_noise * math.sqrt(2.0)
    for name, center, radius in regions:
        if math.dist(start, center) <= radius + reach:
            raise ValueError(
                f"start (+- start_noise={start_noise!r}) must lie outside the {name}; "
                f"got start={start!r}"
            )


def room_space(low: tuple[float, float], high: tuple[float, float]) -> spaces.Box:
    """The observation space: the (x, y) position in the room, float64."""
    return spaces.Box(
        low=np.array(low, dtype=np.float64), high=np.array(high, dtype=np.float64), dtype=np.float64
    )


class RoomTask(BatchTask):
    """B copies of a room task: ``state`` columns x, y and the goal code (index into the
    task's goal names; 0 at reset), plus any the task adds (:mod:`rlci.envs._kernels`)."""

    def __init__(self, param_vector: FloatArray, params: Any, batch_size: int) -> None:
        super().__init__(param_vector, batch_size)
        self.params = params
        self.position[:] = params.start

    @property
    def position(self) -> FloatArray:
        """The positions (B, 2), a view of ``state``."""
        return self.state[:, _navigation_kernels.X : _navigation_kernels.Y + 1]

    @property
    def goal(self) -> IntArray:
        """The goal code of each copy's last step (0 at reset), an index into its names."""
        return self.state[:, _navigation_kernels.GOAL].astype(np.intp)
