"""The tile coder's numba kernels: tiles3's coordinates and indices, one row at a time.

:class:`rlci.features.TileCoder` validates observations and calls :func:`encode_rows`
with its constants (:meth:`rlci.features.TileCoder.kernel_args`); compiled agents call
:func:`encode_rows` or :func:`encode_row` directly. The algorithm, and how exact and hashed
indices are assigned, is in :mod:`rlci.features.tile_coding`.
"""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from rlci._jit import compiled
from rlci._typing import BoolArray, FloatArray

__all__ = ["Int64Array", "TileKernelArgs", "encode_row", "encode_rows"]

Int64Array: TypeAlias = npt.NDArray[np.int64]

TileKernelArgs: TypeAlias = tuple[
    FloatArray,
    FloatArray,
    Int64Array,
    BoolArray,
    Int64Array,
    Int64Array,
    Int64Array,
    bool,
    np.uint64,
]
"""What :meth:`TileCoder.kernel_args` returns, the leading arguments of :func:`encode_rows`:
``(low, scale, tiles, wrap, offset_rem, strides, tiling_base, hashed, modulus)``."""

_MIX_1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX_2 = np.uint64(0x94D049BB133111EB)
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_NAN_AS_INT64 = np.iinfo(np.int64).min


@compiled
def _splitmix64(z: np.uint64) -> np.uint64:
    """SplitMix64's finaliser (Steele, Lea and Flood 2014) on one uint64."""
    z = (z ^ (z >> np.uint64(30))) * _MIX_1
    z = (z ^ (z >> np.uint64(27))) * _MIX_2
    return z ^ (z >> np.uint64(31))


@compiled
def _tile_units(
    value: float, low: float, scale: float, tiles: int, wrap: bool, num_tilings: int
) -> int:
    """q = floor(x T), x = (value - low) scale clipped onto [0, tiles] or taken mod tiles."""
    x = (value - low) * scale
    if wrap:
        x = x % np.float64(tiles)  # Python's (and numpy's) mod: the sign of the divisor
        if np.isnan(x):
            # A finite value whose tile units overflow has no place in the period; numpy's
            # cast of NaN on x86-64 (0.2.0's coder) gave INT64_MIN, kept as a defined value.
            return _NAN_AS_INT64
    else:
        x = min(max(x, 0.0), np.float64(tiles))
    return int(np.floor(x * num_tilings))


@compiled
def _split_units(q: int, num_tilings: int, tiles: int, wrap: bool) -> tuple[int, int]:
    """(q // T, q % T), the first taken mod ``tiles`` when wrapped: :func:`_coordinate`'s parts."""
    whole = q // num_tilings
    part = q - whole * num_tilings
    return (whole % tiles if wrap else whole), part


@compiled
def _coordinate(
    whole: int, part: int, offset_rem: int, num_tilings: int, tiles: int, wrap: bool
) -> int:
    """tileswrap's (q + t(2k+1) % T) // T (mod ``tiles`` when wrapped), from q's two parts.

    With q = whole T + part, 0 <= part < T and 0 <= offset_rem < T, the quotient is whole + 1
    exactly when part + offset_rem >= T: one division per dimension, not one per tiling.
    """
    c = whole + 1 if part + offset_rem >= num_tilings else whole
    return 0 if wrap and c == tiles else c


@compiled
def encode_rows(
    low: FloatArray,
    scale: FloatArray,
    tiles: Int64Array,
    wrap: BoolArray,
    offset_rem: Int64Array,
    strides: Int64Array,
    tiling_base: Int64Array,
    hashed: bool,
    modulus: np.uint64,
    obs: FloatArray,
    out: Int64Array,
) -> None:
    """Write the T tile indices of each row of ``obs`` (R, D) into ``out`` (R, T) (njit).

    The leading nine arguments are :meth:`TileCoder.kernel_args` (``encode_rows(*args, obs,
    out)``); ``obs`` float64 must be validated (no NaN; finite where wrapped), ``out`` is int64.
    With ``c_rtk`` tiling t's coordinate of row r in dimension k
    (:meth:`TileCoder.coordinates`), exact mode gives
    ``out[r, t] = tiling_base[t] + sum_k c_rtk strides[k]`` and hashed mode
    ``h = mix(t + G)``, then ``h = mix(h ^ (c_rtk + G))`` for k = 0, ..., D - 1, and
    ``out[r, t] = h % modulus`` (uint64 arithmetic; ``mix`` is SplitMix64's finaliser, ``G``
    the golden-ratio constant 0x9E3779B97F4A7C15).
    """
    num_tilings = offset_rem.shape[0]
    n_dims = low.shape[0]
    mask = modulus - np.uint64(1)
    power_of_two = (modulus & mask) == 0  # h % 2^b is h & (2^b - 1): no division
    whole = np.empty(n_dims, dtype=np.int64)
    part = np.empty(n_dims, dtype=np.int64)
    state = np.empty(num_tilings, dtype=np.uint64)
    for r in range(obs.shape[0]):
        for k in range(n_dims):
            q = _tile_units(obs[r, k], low[k], scale[k], tiles[k], wrap[k], num_tilings)
            whole[k], part[k] = _split_units(q, num_tilings, tiles[k], wrap[k])
        if hashed:
            # dimension by dimension over all tilings: T independent hash chains at once
            for t in range(num_tilings):
                state[t] = _splitmix64(np.uint64(tiling_base[t]) + _GOLDEN)
            for k in range(n_dims):
                for t in range(num_tilings):
                    c = _coordinate(
                        whole[k], part[k], offset_rem[t, k], num_tilings, tiles[k], wrap[k]
                    )
                    state[t] = _splitmix64(state[t] ^ (np.uint64(c) + _GOLDEN))
            for t in range(num_tilings):
                h = state[t]
                out[r, t] = np.int64(h & mask if power_of_two else h % modulus)
        else:
            for t in range(num_tilings):
                index = tiling_base[t]
                for k in range(n_dims):
                    c = _coordinate(
                        whole[k], part[k], offset_rem[t, k], num_tilings, tiles[k], wrap[k]
                    )
                    index += c * strides[k]
                out[r, t] = index


@compiled
def encode_row(
    low: FloatArray,
    scale: FloatArray,
    tiles: Int64Array,
    wrap: BoolArray,
    offset_rem: Int64Array,
    strides: Int64Array,
    tiling_base: Int64Array,
    hashed: bool,
    modulus: np.uint64,
    obs_row: FloatArray,
    out: Int64Array,
) -> None:
    """:func:`encode_rows` for one observation: ``obs_row`` (D,) -> ``out`` (T,), both
    C-contiguous (``encode_row(*coder.kernel_args(), obs_row, out)``, njit).

    Each call costs about as much as encoding one row again (its arrays are passed one by
    one), so compiled code with a batch of observations calls :func:`encode_rows` once.
    """
    encode_rows(
        low, scale, tiles, wrap, offset_rem, strides, tiling_base, hashed, modulus,
        obs_row.reshape((1, obs_row.shape[0])), out.reshape((1, out.shape[0])),
    )  # fmt: skip


@compiled
def _coordinate_rows(
    low: FloatArray,
    scale: FloatArray,
    tiles: Int64Array,
    wrap: BoolArray,
    offset_rem: Int64Array,
    obs: FloatArray,
) -> Int64Array:
    """Tile coordinates of validated observations (R, D) -> (R, T, D)."""
    num_tilings = offset_rem.shape[0]
    out = np.empty((obs.shape[0], num_tilings, low.shape[0]), dtype=np.int64)
    for r in range(obs.shape[0]):
        for k in range(low.shape[0]):
            q = _tile_units(obs[r, k], low[k], scale[k], tiles[k], wrap[k], num_tilings)
            whole, part = _split_units(q, num_tilings, tiles[k], wrap[k])
            for t in range(num_tilings):
                out[r, t, k] = _coordinate(
                    whole, part, offset_rem[t, k], num_tilings, tiles[k], wrap[k]
                )
    return out
