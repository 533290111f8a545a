"""Tile coders for Gymnasium environments: the box to tile and the coder over it.

:func:`tiling_bounds` reads the box from an env (rlci's tasks publish it as
``metadata["tiling_bounds"]``); :func:`tile_coder_for` builds the
:class:`rlci.features.TileCoder` that :meth:`rlci.agents.SarsaLambda.for_env` uses.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from rlci._typing import FloatArray
from rlci.features.tile_coding import TileCoder

__all__ = ["tile_coder_for", "tiling_bounds"]


def tiling_bounds(env: Any) -> tuple[FloatArray, FloatArray]:
    """The box a tile coder should cover for ``env`` (an Env, a VectorEnv or a Box space).

    ``env.metadata["tiling_bounds"]`` when present (rlci's tasks set it), otherwise the
    (single-)observation space's ``low`` and ``high``, which must then be finite: a Box
    unbounded in some dimension (CartPole's velocities) raises a ValueError that names
    those dimensions; give the box yourself (``bounds=(low, high)``).
    """
    metadata = getattr(env, "metadata", None) or {}
    if "tiling_bounds" in metadata:
        low, high = metadata["tiling_bounds"]
        return np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
    space = getattr(env, "single_observation_space", None) or getattr(env, "observation_space", env)
    if not (hasattr(space, "low") and hasattr(space, "high")):
        raise TypeError(
            f"env must be a Gymnasium env or Box space with an observation Box; got {env!r}"
        )
    low_a = np.asarray(space.low, dtype=np.float64).ravel()
    high_a = np.asarray(space.high, dtype=np.float64).ravel()
    unbounded = np.flatnonzero(~(np.isfinite(low_a) & np.isfinite(high_a)))
    if unbounded.size:
        raise ValueError(
            f"env's observation space is unbounded in dimension(s) {unbounded.tolist()} "
            f"(low={low_a.tolist()}, high={high_a.tolist()}) and it has no "
            f"metadata['tiling_bounds']; pass bounds=(low, high), the box to tile "
            f"(observations outside it are clipped onto it)"
        )
    return low_a, high_a


def tile_coder_for(
    env: Any,
    *,
    num_tilings: int = 8,
    tiles_per_dim: int | Sequence[int] = 8,
    table_size: int = 4096,
    wrap: Sequence[bool] | None = None,
    bounds: tuple[Any, Any] | None = None,
) -> TileCoder:
    """A :class:`TileCoder` over ``bounds`` (low, high), or :func:`tiling_bounds` of ``env``
    when None; other arguments as TileCoder."""
    if bounds is None:
        low, high = tiling_bounds(env)
    else:
        try:
            low, high = bounds
        except (TypeError, ValueError):
            raise TypeError(f"bounds must be a pair (low, high); got {bounds!r}") from None
    coder = TileCoder(
        low,
        high,
        num_tilings=num_tilings,
        tiles_per_dim=tiles_per_dim,
        table_size=table_size,
        wrap=wrap,
    )
    space = getattr(env, "single_observation_space", None) or getattr(
        env, "observation_space", None
    )
    shape = getattr(space, "shape", None)
    if bounds is not None and shape is not None and int(np.prod(shape)) != coder.low.size:
        raise ValueError(
            f"bounds must have one value per observation dimension ({int(np.prod(shape))}); "
            f"got {coder.low.size}"
        )
    return coder
