"""Sutton's hashing tile coder (tiles3), vectorised over a batch of observations.

The algorithm is the one of Sutton's ``tiles3.py`` (http://incompleteideas.net/tiles/tiles3.html),
used by Sutton and Barto (2018, section 9.5.4) and by the paper's experiments (section 6):

- an observation is first scaled so that one unit is one tile width: dimension ``k`` maps
  ``[low_k, high_k]`` onto ``[0, tiles_per_dim_k]``;
- tiling ``t`` of ``num_tilings`` is displaced by ``t * (1, 3, 5, ...)`` in units of
  ``1 / num_tilings`` of a tile (the asymmetric offsets of tiles3: dimension ``k`` moves by
  ``t * (2k + 1) / num_tilings`` tiles), so the integer coordinate of dimension ``k`` in tiling
  ``t`` is ``(floor(x_k * num_tilings) + t * (2k + 1)) // num_tilings``;
- a wrapped (angular) dimension uses tiles3's ``tileswrap``: the offset is taken modulo
  ``num_tilings`` and the coordinate modulo ``tiles_per_dim_k``, so the tiling is periodic with
  period ``high_k - low_k``;
- the tuple ``(t, coordinates...)`` is mapped to one of ``table_size`` indices.

The last step is where this coder departs from tiles3 on purpose. tiles3's index hash table
(``IHT``) numbers tuples in the order they are first seen and, once full, falls back to
``hash(tuple) % size``. That numbering depends on the order observations arrive, so a table
shared by a batch of runs would make run ``r``'s features depend on every other run (and a
table per run would make them depend on the run's history). Here the mapping is a pure
function of the tuple, never of the order of visits:

- **exact mode** (the whole grid fits, ``num_tilings * prod(grid_k) <= table_size``, where
  ``grid_k`` is ``tiles_per_dim_k + 1`` for a clipped dimension, since offsets push a tiling
  up to one tile beyond ``high``, and ``tiles_per_dim_k`` for a wrapped one): the index is the
  mixed-radix number of ``(t, coordinates...)``; no two distinct tiles ever share an index. This
  is what an IHT that never fills gives, up to a renumbering, and :attr:`TileCoder.num_features`
  is the grid size (which may be smaller than ``table_size``);
- **hashed mode** (the grid does not fit): the index is a fixed 64-bit mix (SplitMix64's
  finaliser over the coordinates) modulo ``table_size``, like tiles3 called with an integer
  size instead of an IHT; distinct tiles collide with probability about ``1 / table_size`` per
  pair, and :attr:`TileCoder.num_features` is ``table_size``. Colliding tiles of one state
  simply share a weight (the feature then counts twice in ``theta . phi``).

Observations outside ``[low, high]`` are clipped onto the boundary (a clipped dimension, where
``-inf``/``+inf`` clip to ``low``/``high``) and wrapped into the period (a wrapped dimension,
which must be finite); NaN observations raise.

The encoder is one compiled kernel, :func:`encode_rows` (numba), which :meth:`TileCoder.encode`
calls after validating the observations in Python, and which compiled agents call directly
with the coder's constants, :meth:`TileCoder.kernel_args` (:func:`encode_row` for one row).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal, TypeAlias

import numpy as np
import numpy.typing as npt

from rlci._jit import compiled
from rlci._typing import BoolArray, FloatArray, IntArray

__all__ = [
    "TileCoder",
    "TileKernelArgs",
    "encode_row",
    "encode_rows",
    "tile_coder_for",
    "tiling_bounds",
]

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
    for r in range(obs.shape[0]):
        for k in range(n_dims):
            q = _tile_units(obs[r, k], low[k], scale[k], tiles[k], wrap[k], num_tilings)
            whole[k], part[k] = _split_units(q, num_tilings, tiles[k], wrap[k])
        # each tiling's index is built in a register, dimension by dimension
        for t in range(num_tilings):
            if hashed:
                h = _splitmix64(np.uint64(tiling_base[t]) + _GOLDEN)
                for k in range(n_dims):
                    c = _coordinate(
                        whole[k], part[k], offset_rem[t, k], num_tilings, tiles[k], wrap[k]
                    )
                    h = _splitmix64(h ^ (np.uint64(c) + _GOLDEN))
                out[r, t] = np.int64(h & mask if power_of_two else h % modulus)
            else:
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


def _per_dim_iv(value: int | Sequence[int], n_dims: int, name: str) -> tuple[int, ...]:
    """An int or one int per dimension, each >= 1."""
    values = [value] * n_dims if isinstance(value, (int, np.integer)) else list(value)
    if len(values) != n_dims:
        raise ValueError(
            f"{name} must be an int or have one entry per dimension ({n_dims}); got {value!r}"
        )
    for v in values:
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
            raise TypeError(f"{name} must hold integers; got {value!r}")
        if v < 1:
            raise ValueError(f"{name} must be >= 1; got {value!r}")
    return tuple(int(v) for v in values)


def _tile_coder_iv(
    low: Any, high: Any, num_tilings: Any, tiles_per_dim: Any, table_size: Any, wrap: Any
) -> tuple[FloatArray, FloatArray, int, tuple[int, ...], int, tuple[bool, ...]]:
    """Validate and normalise the arguments of :class:`TileCoder`."""
    low_a = np.atleast_1d(np.asarray(low, dtype=np.float64))
    high_a = np.atleast_1d(np.asarray(high, dtype=np.float64))
    if low_a.ndim != 1 or low_a.shape != high_a.shape:
        raise ValueError(
            f"low and high must be 1-D of equal length; got low={low!r}, high={high!r}"
        )
    if not (np.all(np.isfinite(low_a)) and np.all(np.isfinite(high_a))):
        raise ValueError(f"low and high must be finite; got low={low!r}, high={high!r}")
    if not np.all(high_a > low_a):
        raise ValueError(f"high must exceed low in every dimension; got low={low!r}, high={high!r}")
    n_dims = low_a.size
    for name, v in (("num_tilings", num_tilings), ("table_size", table_size)):
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
            raise TypeError(f"{name} must be an int; got {v!r}")
        if v < 1:
            raise ValueError(f"{name} must be >= 1; got {v!r}")
    tiles = _per_dim_iv(tiles_per_dim, n_dims, "tiles_per_dim")
    if wrap is None:
        wrap_t = (False,) * n_dims
    else:
        wrap_t = tuple(bool(w) for w in wrap)
        if len(wrap_t) != n_dims:
            raise ValueError(f"wrap must have one entry per dimension ({n_dims}); got {wrap!r}")
    return low_a, high_a, int(num_tilings), tiles, int(table_size), wrap_t


class TileCoder:
    """Sutton's tiles3 tile coder over a box, vectorised: observations (R, D) -> indices (R, T).

    Parameters
    ----------
    low, high : array_like, shape (D,)
        The box the tilings cover (finite). Dimension ``k`` is cut into ``tiles_per_dim[k]``
        tiles of width ``(high[k] - low[k]) / tiles_per_dim[k]``.
    num_tilings : int, default 8
        Number of tilings ``T``; each observation activates exactly ``T`` tiles. tiles3
        recommends a power of two at least ``4 * D``.
    tiles_per_dim : int or sequence of int, default 8
        Tiles per dimension (one value for all dimensions, or one per dimension).
    table_size : int, default 4096
        Size of the index table. If the full grid fits, indices are exact (collision-free)
        and :attr:`num_features` is the grid size; otherwise they are hashed into
        ``table_size`` (see the module docstring for the exact rule).
    wrap : sequence of bool, optional
        Which dimensions are periodic (angles), with period ``high - low`` (tiles3's
        ``tileswrap`` with wrap width ``tiles_per_dim``). Default: none.

    Notes
    -----
    The offsets are tiles3's: tiling ``t`` is displaced by ``t * (2k + 1) / T`` tiles in dimension
    ``k``. Two points closer than ``1/T`` of a tile in every dimension share most of their
    tiles, and along one axis the number of tilings in which two points fall in the same tile
    decreases by one for every ``1/T`` of a tile between them (for ``D = 1``).
    Clipped dimensions clip observations into ``[low, high]`` first.
    """

    def __init__(
        self,
        low: Any,
        high: Any,
        *,
        num_tilings: int = 8,
        tiles_per_dim: int | Sequence[int] = 8,
        table_size: int = 4096,
        wrap: Sequence[bool] | None = None,
    ) -> None:
        low_a, high_a, t, tiles, size, wrap_t = _tile_coder_iv(
            low, high, num_tilings, tiles_per_dim, table_size, wrap
        )
        self.low: FloatArray = low_a
        self.high: FloatArray = high_a
        self.num_tilings: int = t
        self.tiles_per_dim: tuple[int, ...] = tiles
        self.table_size: int = size
        self.wrap: tuple[bool, ...] = wrap_t
        wrap_mask: BoolArray = np.asarray(wrap_t, dtype=bool)
        self._any_wrap = bool(wrap_mask.any())
        self._wrap_mask = wrap_mask
        tiles_arr = np.asarray(tiles, dtype=np.int64)
        dims = np.arange(low_a.size, dtype=np.int64)
        tilings = np.arange(t, dtype=np.int64)[:, None]
        offsets = tilings * (2 * dims + 1)  # (T, D), in units of 1/T tile
        grid = np.where(wrap_mask, tiles_arr, tiles_arr + 1)
        self.grid_shape: tuple[int, ...] = tuple(int(g) for g in grid)
        grid_cells = int(np.prod(grid.astype(object)))  # exact, no int64 overflow
        self.hashed: bool = t * grid_cells > size
        """Whether indices are hashed (the grid does not fit in ``table_size``)."""
        self.num_features: int = size if self.hashed else t * grid_cells
        """Number of distinct indices, the length of a weight vector for one action."""
        if not self.hashed:  # mixed-radix strides of (t, c_0, ..., c_{D-1})
            strides = np.asarray([int(np.prod(grid[k + 1 :])) for k in range(grid.size)])
            tiling_base = np.arange(t, dtype=np.int64) * grid_cells
        else:  # the hash starts from t alone
            strides = np.zeros(grid.size, dtype=np.int64)
            tiling_base = np.arange(t, dtype=np.int64)
        self._kernel_args: TileKernelArgs = (
            np.ascontiguousarray(low_a),  # the kernels take C-contiguous arrays
            np.asarray(tiles, dtype=np.float64) / (high_a - low_a),
            tiles_arr,
            wrap_mask,
            # Non-wrapped: tiles3 adds b = t(2k+1) whole; its integer part q // T only shifts
            # the coordinate by a constant per (t, k), removed here so coordinates start at 0
            # (a renumbering, invisible to which points share a tile). Wrapped: tileswrap
            # adds b % T.
            offsets % t,
            strides.astype(np.int64),
            tiling_base,
            self.hashed,
            np.uint64(self.num_features),
        )

    def kernel_args(self) -> TileKernelArgs:
        """The coder's constants, the leading arguments of :func:`encode_rows` and
        :func:`encode_row` (compiled code).

        Returns
        -------
        low : ndarray, float64 (D,)
            The box's lower corner.
        scale : ndarray, float64 (D,)
            Tiles per unit, ``tiles_per_dim / (high - low)``.
        tiles : ndarray, int64 (D,)
            ``tiles_per_dim``.
        wrap : ndarray, bool (D,)
            Which dimensions are periodic.
        offset_rem : ndarray, int64 (T, D)
            ``t(2k + 1) % T``, tiling ``t``'s offset in dimension ``k`` in 1/T of a tile.
        strides : ndarray, int64 (D,)
            Mixed-radix strides of the coordinates over :attr:`grid_shape` (zeros if hashed).
        tiling_base : ndarray, int64 (T,)
            ``t * prod(grid_shape)`` (exact mode), or ``t`` (hashed: the hash's seed).
        hashed : bool
            :attr:`hashed`.
        modulus : numpy.uint64
            :attr:`num_features` (the hashed indices' modulus, ``table_size``).

        The arrays are the coder's own (read-only by convention); pass the tuple as it is,
        ``encode_rows(*coder.kernel_args(), obs, out)``.
        """
        return self._kernel_args

    def __repr__(self) -> str:
        return (
            f"TileCoder(low={self.low.tolist()}, high={self.high.tolist()}, "
            f"num_tilings={self.num_tilings}, tiles_per_dim={list(self.tiles_per_dim)}, "
            f"table_size={self.table_size}, wrap={list(self.wrap)})"
        )

    def _obs_iv(self, obs: Any) -> FloatArray:
        """Observations as C-contiguous float64 (R, D)."""
        obs_a = np.ascontiguousarray(obs, dtype=np.float64)
        if obs_a.ndim == 1:
            obs_a = obs_a[None, :]
        if obs_a.ndim != 2 or obs_a.shape[1] != self.low.size:
            raise ValueError(f"obs must have shape (R, {self.low.size}); got shape {obs_a.shape}")
        if np.isfinite(obs_a).all():  # the common case, one pass
            return obs_a
        if np.isnan(obs_a).any():
            raise ValueError(f"obs must not contain NaN; got {obs_a!r}")
        if self._any_wrap and not np.isfinite(obs_a[:, self._wrap_mask]).all():
            raise ValueError(f"obs must be finite in wrapped dimensions; got {obs_a!r}")
        return obs_a

    def coordinates(self, obs: Any) -> IntArray:
        """Integer tile coordinates of every tiling, shape (R, T, D) (tiles3 without hashing).

        Entry ``[r, t, k]`` is tileswrap's coordinate ``(floor(x_k T) + t(2k+1) % T) // T``
        (taken modulo ``tiles_per_dim[k]`` for a wrapped dimension); for a clipped dimension
        that is tiles3's ``(floor(x_k T) + t(2k+1)) // T`` minus the constant
        ``t(2k+1) // T``, a renumbering. It lies in ``[0, grid_shape[k])``.
        """
        coords = _coordinate_rows(*self._kernel_args[:5], self._obs_iv(obs))
        return coords.astype(np.intp, copy=False)

    kind: Literal["sparse"] = "sparse"
    """:class:`rlci.features.Representation` kind: indices of active binary features."""

    @property
    def active_per_state(self) -> int:
        """T: every observation activates one tile per tiling."""
        return self.num_tilings

    @property
    def distinct(self) -> bool:
        """Whether one observation's T indices are always distinct (exact, unhashed mode)."""
        return not self.hashed

    def encode(self, obs: Any) -> IntArray:
        """:meth:`indices` (the :class:`rlci.features.Representation` method)."""
        return self.indices(obs)

    def indices(self, obs: Any) -> IntArray:
        """Active tile indices, shape (R, T), each in ``[0, num_features)``.

        ``obs`` has shape (R, D) (or (D,), treated as R = 1). Column ``t`` is tiling ``t``'s tile.
        """
        return self._indices(self._obs_iv(obs))

    def _indices(self, obs: FloatArray) -> IntArray:
        """Indices of validated observations, without re-validating (the agents' hot path)."""
        indices = np.empty((obs.shape[0], self.num_tilings), dtype=np.int64)
        encode_rows(*self._kernel_args, obs, indices)
        return indices.astype(np.intp, copy=False)  # the same dtype on 64-bit platforms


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
