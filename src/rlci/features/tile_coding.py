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

The encoder is one compiled kernel, :func:`encode_rows` (numba, in
:mod:`rlci.features._tile_kernels`), which :meth:`TileCoder.encode` calls after validating the
observations in Python, and which compiled agents call directly with the coder's constants,
:meth:`TileCoder.kernel_args` (:func:`encode_row` for one row). A coder is saved as its
constructor's arguments (:func:`tile_coder_to_json`, :func:`tile_coder_from_json`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal

import numpy as np

from rlci._typing import BoolArray, FloatArray, IntArray
from rlci._validation import check_int, is_int, show
from rlci.features._tile_kernels import TileKernelArgs, _coordinate_rows, encode_row, encode_rows

__all__ = [
    "TileCoder",
    "TileKernelArgs",
    "encode_row",
    "encode_rows",
    "tile_coder_from_json",
    "tile_coder_to_json",
]


def _per_dim_iv(value: int | Sequence[int], n_dims: int, name: str) -> tuple[int, ...]:
    """An int or one int per dimension, each >= 1."""
    if is_int(value):
        return (check_int(value, name, minimum=1),) * n_dims
    try:
        values = list(value)  # type: ignore[arg-type]
    except TypeError:
        raise TypeError(
            f"{name} must be an int or a sequence of ints; got {type(value).__name__} {show(value)}"
        ) from None
    if len(values) != n_dims:
        raise ValueError(
            f"{name} must be an int or have one entry per dimension ({n_dims}); got {show(value)}"
        )
    return tuple(check_int(v, f"{name}[{k}]", minimum=1) for k, v in enumerate(values))


def _tile_coder_iv(
    low: Any, high: Any, num_tilings: Any, tiles_per_dim: Any, table_size: Any, wrap: Any
) -> tuple[FloatArray, FloatArray, int, tuple[int, ...], int, tuple[bool, ...]]:
    """Validate and normalise the arguments of :class:`TileCoder`."""
    low_a = np.atleast_1d(np.asarray(low, dtype=np.float64))
    high_a = np.atleast_1d(np.asarray(high, dtype=np.float64))
    if low_a.ndim != 1 or low_a.shape != high_a.shape:
        raise ValueError(
            f"low and high must be 1-D of equal length; got low={show(low)}, high={show(high)}"
        )
    if not (np.all(np.isfinite(low_a)) and np.all(np.isfinite(high_a))):
        raise ValueError(f"low and high must be finite; got low={show(low)}, high={show(high)}")
    if not np.all(high_a > low_a):
        raise ValueError(
            f"high must exceed low in every dimension; got low={show(low)}, high={show(high)}"
        )
    n_dims = low_a.size
    tilings = check_int(num_tilings, "num_tilings", minimum=1)
    size = check_int(table_size, "table_size", minimum=1)
    tiles = _per_dim_iv(tiles_per_dim, n_dims, "tiles_per_dim")
    if wrap is None:
        wrap_t = (False,) * n_dims
    else:
        wrap_t = tuple(bool(w) for w in wrap)
        if len(wrap_t) != n_dims:
            raise ValueError(f"wrap must have one entry per dimension ({n_dims}); got {show(wrap)}")
    return low_a, high_a, tilings, tiles, size, wrap_t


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


def tile_coder_to_json(coder: TileCoder) -> dict[str, Any]:
    """A tile coder as JSON-able data: its type and its constructor's arguments.

    Parameters
    ----------
    coder : TileCoder
        The coder to describe.

    Returns
    -------
    dict
        ``{"type": "TileCoder", "low": [...], "high": [...], "num_tilings": T,
        "tiles_per_dim": [...], "table_size": n, "wrap": [...]}``, what
        :func:`tile_coder_from_json` rebuilds the same coder from (the features of a
        saved :class:`rlci.agents.SarsaLambda`).
    """
    return {
        "type": "TileCoder",
        "low": coder.low.tolist(),
        "high": coder.high.tolist(),
        "num_tilings": coder.num_tilings,
        "tiles_per_dim": list(coder.tiles_per_dim),
        "table_size": coder.table_size,
        "wrap": list(coder.wrap),
    }


def tile_coder_from_json(data: dict[str, Any]) -> TileCoder:
    """The :class:`TileCoder` that :func:`tile_coder_to_json` described as ``data``.

    Parameters
    ----------
    data : dict
        The description; its arguments are validated as the constructor's are.

    Returns
    -------
    TileCoder
        A coder equal in every constant (and so in every index) to the one described.
    """
    if data.get("type", "TileCoder") != "TileCoder":
        raise ValueError(f"data must describe a TileCoder; got type {show(data['type'])}")
    return TileCoder(
        data["low"], data["high"], num_tilings=data["num_tilings"],
        tiles_per_dim=data["tiles_per_dim"], table_size=data["table_size"], wrap=data["wrap"],
    )  # fmt: skip
