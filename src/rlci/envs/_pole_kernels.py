"""The dynamics of PoleBalancing (the cart-pole) as numba kernels.

One row (copy) of ``state`` at a time, as :mod:`rlci.envs._kernels` dispatches them; the
parameter indices below are the layout that module's docstring describes.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from rlci._jit import compiled
from rlci._typing import FloatArray

# PoleBalancing params (its state columns are x, x_dot, theta, theta_dot).
GRAVITY, CART_MASS, POLE_MASS, HALF_LENGTH, FORCE, TAU = 0, 1, 2, 3, 4, 5
X_THRESHOLD, THETA_THRESHOLD, PB_START_NOISE = 6, 7, 8


@compiled(inline="always")
def cart_pole_euler(
    params: FloatArray, x: float, x_dot: float, theta: float, theta_dot: float, push: float
) -> tuple[float, float, float, float]:
    """One Euler step of the frictionless cart-pole under force ``push`` (N).

    With M the cart mass, m the pole mass, l the half-length and g gravity (Barto, Sutton
    and Anderson 1983, as corrected by Florian 2007)::

        temp      = (F + m l theta_dot^2 sin(theta)) / (M + m)
        theta_acc = (g sin(theta) - cos(theta) temp) / (l (4/3 - m cos(theta)^2 / (M + m)))
        x_acc     = temp - m l theta_acc cos(theta) / (M + m)

    then explicit Euler with step tau: positions move with the *old* velocities.
    """
    pole_mass = params[POLE_MASS]
    half_length = params[HALF_LENGTH]
    tau = params[TAU]
    total_mass = params[CART_MASS] + pole_mass
    pole_moment = pole_mass * half_length
    cos_theta = math.cos(theta)
    sin_theta = math.sin(theta)
    temp = (push + pole_moment * (theta_dot * theta_dot) * sin_theta) / total_mass
    theta_acc = (params[GRAVITY] * sin_theta - cos_theta * temp) / (
        half_length * (4.0 / 3.0 - pole_mass * (cos_theta * cos_theta) / total_mass)
    )
    x_acc = temp - pole_moment * theta_acc * cos_theta / total_mass
    return (
        x + tau * x_dot,
        x_dot + tau * x_acc,
        theta + tau * theta_dot,
        theta_dot + tau * theta_acc,
    )


@compiled(inline="always")
def _pole_failed(params: FloatArray, state: FloatArray, row: int) -> bool:
    """The cart left the track (|x| > x_threshold) or the pole fell (|theta| > limit)."""
    off_track: bool = abs(state[row, 0]) > params[X_THRESHOLD]
    fallen: bool = abs(state[row, 2]) > params[THETA_THRESHOLD]
    return off_track or fallen


@compiled(inline="always")
def _pole_balancing_step(
    params: FloatArray, state: FloatArray, row: int, action: int
) -> tuple[float, bool]:
    """Push left (action 0) or right (1) with ``force``; +1 every step, the failing one too."""
    push = params[FORCE] if action == 1 else -params[FORCE]
    x, x_dot, theta, theta_dot = cart_pole_euler(
        params, state[row, 0], state[row, 1], state[row, 2], state[row, 3], push
    )
    state[row, 0] = x
    state[row, 1] = x_dot
    state[row, 2] = theta
    state[row, 3] = theta_dot
    return 1.0, _pole_failed(params, state, row)


@compiled(inline="always")
def _pole_balancing_reset(params: FloatArray, state: FloatArray, row: int, u: Any) -> None:
    """At rest at the origin plus ``start_noise * (2 u - 1)`` per component.

    The validated ``start_noise`` is inside the failure limits, so a reset never fails.
    """
    for j in range(4):
        state[row, j] = params[PB_START_NOISE] * (2.0 * u[j] - 1.0)


@compiled
def cart_pole_euler_rows(params: FloatArray, state: FloatArray, push: FloatArray) -> FloatArray:
    """:func:`cart_pole_euler` of every row of ``state`` (B, 4) under ``push`` (B,)."""
    out = np.empty_like(state)
    for row in range(state.shape[0]):
        out[row, 0], out[row, 1], out[row, 2], out[row, 3] = cart_pole_euler(
            params, state[row, 0], state[row, 1], state[row, 2], state[row, 3], push[row]
        )
    return out
