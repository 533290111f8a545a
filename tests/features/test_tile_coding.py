"""TileCoder against a plain transcription of Sutton's tiles3, hand-computed points, properties."""

from __future__ import annotations

import json
from itertools import zip_longest
from math import floor
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rlci.features import (
    TileCoder,
    tile_coder_for,
    tile_coder_from_json,
    tile_coder_to_json,
    tiling_bounds,
)

# ---------------------------------------------------------------------------------------------
# Oracle: tiles3.py (R. Sutton, http://incompleteideas.net/tiles/tiles3-source.html), transcribed
# as published except for Python 2 idioms; only what the tests use.


class IHT:
    """Structure to handle collisions (tiles3)."""

    def __init__(self, sizeval: int) -> None:
        self.size = sizeval
        self.overfullCount = 0
        self.dictionary: dict[tuple[int, ...], int] = {}

    def count(self) -> int:
        return len(self.dictionary)

    def getindex(self, obj: tuple[int, ...], readonly: bool = False) -> int | None:
        d = self.dictionary
        if obj in d:
            return d[obj]
        elif readonly:
            return None
        size = self.size
        count = self.count()
        if count >= size:
            self.overfullCount += 1
            return hash(obj) % self.size
        else:
            d[obj] = count
            return count


def hashcoords(coordinates: list[int], m: Any, readonly: bool = False) -> Any:
    if isinstance(m, IHT):
        return m.getindex(tuple(coordinates), readonly)
    if isinstance(m, int):
        return hash(tuple(coordinates)) % m
    if m is None:
        return coordinates
    return None


def tiles(
    ihtORsize: Any,
    numtilings: int,
    floats: list[float],
    ints: tuple[int, ...] = (),
    readonly: bool = False,
) -> list[Any]:
    """Returns num-tilings tile indices corresponding to the floats and ints."""
    qfloats = [floor(f * numtilings) for f in floats]
    Tiles = []
    for tiling in range(numtilings):
        tilingX2 = tiling * 2
        coords = [tiling]
        b = tiling
        for q in qfloats:
            coords.append((q + b) // numtilings)
            b += tilingX2
        coords.extend(ints)
        Tiles.append(hashcoords(coords, ihtORsize, readonly))
    return Tiles


def tileswrap(
    ihtORsize: Any,
    numtilings: int,
    floats: list[float],
    wrapwidths: list[Any],
    ints: tuple[int, ...] = (),
    readonly: bool = False,
) -> list[Any]:
    """Returns num-tilings tile indices corresponding to the floats and ints, wrapping some."""
    qfloats = [floor(f * numtilings) for f in floats]
    Tiles = []
    for tiling in range(numtilings):
        tilingX2 = tiling * 2
        coords = [tiling]
        b = tiling
        for q, width in zip_longest(qfloats, wrapwidths):
            c = (q + b % numtilings) // numtilings
            coords.append(c % width if width else c)
            b += tilingX2
        coords.extend(ints)
        Tiles.append(hashcoords(coords, ihtORsize, readonly))
    return Tiles


# ---------------------------------------------------------------------------------------------


def _scaled(coder: TileCoder, obs: np.ndarray) -> np.ndarray:
    """Observations in tiles3's units (one unit = one tile), clipped like the coder."""
    x = (obs - coder.low) / (coder.high - coder.low) * np.asarray(coder.tiles_per_dim)
    return np.clip(x, 0.0, np.asarray(coder.tiles_per_dim))


def test_hand_computed_one_dimension() -> None:
    # T = 2, 2 tiles over [0, 1): x = 0.3 -> 0.6 tile units, q = floor(1.2) = 1;
    # tiling 0: (1 + 0) // 2 = 0, tiling 1: (1 + 1) // 2 = 1; grid 3 per tiling.
    coder = TileCoder([0.0], [1.0], num_tilings=2, tiles_per_dim=2)
    assert coder.num_features == 6
    np.testing.assert_array_equal(coder.indices([[0.3]]), [[0, 3 + 1]])
    # x = 0.2 -> q = floor(0.8) = 0: tiling 0 -> 0, tiling 1 -> (0 + 1) // 2 = 0.
    np.testing.assert_array_equal(coder.indices([[0.2]]), [[0, 3]])
    # x = 1.0 (the top edge) -> q = 4: tiling 0 -> 2, tiling 1 -> 2.
    np.testing.assert_array_equal(coder.indices([[1.0]]), [[2, 5]])


def test_hand_computed_two_dimensions() -> None:
    # T = 4, 4x4 tiles over the unit square; point (0.5, 0.5) -> (2, 2) tile units, q = (8, 8).
    # Dimension k moves by t(2k+1): tiling t has coordinates ((8+t)//4, (8+3t)//4) in tiles3,
    # i.e. t=0: (2, 2), t=1: (2, 2), t=2: (2, 3), t=3: (2, 4); our coder subtracts
    # t(2k+1)//4 = (0, 0), (0, 0), (0, 1), (0, 2), giving (2, 2) for every t; grid 5x5.
    coder = TileCoder([0.0, 0.0], [1.0, 1.0], num_tilings=4, tiles_per_dim=4)
    np.testing.assert_array_equal(coder.coordinates([[0.5, 0.5]])[0], [[2, 2]] * 4)
    np.testing.assert_array_equal(coder.indices([[0.5, 0.5]]), [[12, 37, 62, 87]])
    # (0.3, 0.1) -> (1.2, 0.4) units, q = (4, 1): tiles3 t=0: (1, 0), t=1: (1, 1), t=2: (1, 1),
    # t=3: (1, 2); minus (0,0),(0,0),(0,1),(0,2) -> (1,0),(1,1),(1,0),(1,0).
    np.testing.assert_array_equal(
        coder.coordinates([[0.3, 0.1]])[0], [[1, 0], [1, 1], [1, 0], [1, 0]]
    )


@settings(max_examples=50, deadline=None)
@given(
    n_dims=st.integers(1, 4),
    num_tilings=st.sampled_from([1, 2, 4, 8, 16]),
    n_tiles=st.integers(1, 9),
    seed=st.integers(0, 2**32 - 1),
)
def test_coordinates_match_tiles3(n_dims: int, num_tilings: int, n_tiles: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    low = rng.uniform(-5, 0, n_dims)
    high = low + rng.uniform(0.1, 5, n_dims)
    coder = TileCoder(low, high, num_tilings=num_tilings, tiles_per_dim=n_tiles, table_size=2**40)
    obs = rng.uniform(low - 0.2 * (high - low), high + 0.2 * (high - low), (20, n_dims))
    ours = coder.coordinates(obs)
    shift = (np.arange(num_tilings)[:, None] * (2 * np.arange(n_dims) + 1)) // num_tilings
    for r, x in enumerate(_scaled(coder, obs)):
        ref = np.asarray(tiles_coords(num_tilings, list(x)))
        np.testing.assert_array_equal(ours[r], ref[:, 1:] - shift)
        assert ours[r].min() >= 0
        assert np.all(ours[r] < np.asarray(coder.grid_shape))


def tiles_coords(num_tilings: int, floats: list[float]) -> list[list[int]]:
    """tiles3's un-hashed coordinates (m=None)."""
    return list(tiles(None, num_tilings, floats))


@settings(max_examples=30, deadline=None)
@given(
    n_dims=st.integers(1, 3),
    num_tilings=st.sampled_from([2, 4, 8]),
    n_tiles=st.integers(2, 6),
    seed=st.integers(0, 2**32 - 1),
)
def test_exact_indices_are_tiles3_iht_indices_renumbered(
    n_dims: int, num_tilings: int, n_tiles: int, seed: int
) -> None:
    """Same tiles <=> same index: a bijection between our indices and a (never full) IHT's."""
    rng = np.random.default_rng(seed)
    coder = TileCoder(
        np.zeros(n_dims),
        np.ones(n_dims),
        num_tilings=num_tilings,
        tiles_per_dim=n_tiles,
        table_size=10**9,
    )
    assert not coder.hashed
    obs = rng.uniform(-0.1, 1.1, (40, n_dims))
    iht = IHT(10**9)
    ref = np.array([tiles(iht, num_tilings, list(x)) for x in _scaled(coder, obs)])
    ours = coder.indices(obs)
    forward: dict[int, int] = {}
    backward: dict[int, int] = {}
    for a, b in zip(ours.ravel().tolist(), ref.ravel().tolist(), strict=True):
        assert forward.setdefault(a, b) == b
        assert backward.setdefault(b, a) == a
    assert ours.max() < coder.num_features


@settings(max_examples=30, deadline=None)
@given(
    num_tilings=st.sampled_from([2, 4, 8, 16]),
    m=st.integers(0, 50),
    j=st.integers(0, 16),
)
def test_neighbours_share_tilings_as_the_offsets_say(num_tilings: int, m: int, j: int) -> None:
    """1-D: points j/T of a tile apart (from an aligned point) share exactly T - min(j, T) tiles."""
    coder = TileCoder([0.0], [64.0], num_tilings=num_tilings, tiles_per_dim=64)
    x = np.array([[m / num_tilings + 1e-9], [(m + j) / num_tilings + 1e-9]])
    a, b = coder.indices(x)
    assert int(np.sum(a == b)) == num_tilings - min(j, num_tilings)


def test_wrap_matches_tileswrap_and_is_periodic() -> None:
    rng = np.random.default_rng(3)
    coder = TileCoder(
        [-np.pi, 0.0], [np.pi, 1.0], num_tilings=8, tiles_per_dim=[6, 5], wrap=[True, False]
    )
    obs = np.column_stack([rng.uniform(-np.pi, np.pi, 50), rng.uniform(0, 1, 50)])
    ours = coder.coordinates(obs)
    x = (obs - coder.low) / (coder.high - coder.low) * np.array([6, 5])
    for r in range(obs.shape[0]):  # tileswrap takes offsets mod T in every dimension
        ref = np.asarray(tileswrap(None, 8, list(x[r]), [6, None]))
        np.testing.assert_array_equal(ours[r], ref[:, 1:])
    shifted = obs + np.array([2 * np.pi, 0.0])
    np.testing.assert_array_equal(coder.indices(shifted), coder.indices(obs))
    # Across the seam: -pi + eps and pi - eps are neighbours and share most tiles.
    near = coder.indices([[-np.pi + 1e-3, 0.5], [np.pi - 1e-3, 0.5]])
    assert int(np.sum(near[0] == near[1])) >= 7


def test_out_of_range_is_clipped() -> None:
    coder = TileCoder([0.0, -1.0], [1.0, 1.0], num_tilings=4, tiles_per_dim=3)
    np.testing.assert_array_equal(coder.indices([[5.0, -7.0]]), coder.indices([[1.0, -1.0]]))
    np.testing.assert_array_equal(coder.indices([[-np.inf, np.inf]]), coder.indices([[0.0, 1.0]]))


def test_hashed_mode_is_deterministic_in_range_and_batch_independent() -> None:
    rng = np.random.default_rng(0)
    coder = TileCoder(np.zeros(4), np.ones(4), num_tilings=8, tiles_per_dim=10, table_size=1024)
    assert coder.hashed and coder.num_features == 1024
    obs = rng.uniform(0, 1, (64, 4))
    batch = coder.indices(obs)
    assert batch.min() >= 0 and batch.max() < 1024
    for r in (0, 17, 63):
        np.testing.assert_array_equal(coder.indices(obs[r]), batch[r : r + 1])
    again = TileCoder(
        np.zeros(4), np.ones(4), num_tilings=8, tiles_per_dim=10, table_size=1024
    ).indices(obs)
    np.testing.assert_array_equal(again, batch)
    # Same tile => same index; distinct tiles spread over the table (few collisions).
    coords = coder.coordinates(obs)
    keys = {(t, *coords[r, t].tolist()): batch[r, t] for r in range(64) for t in range(8)}
    assert len(set(keys.values())) >= 0.7 * len(keys)


def test_tiling_bounds_from_env() -> None:
    env = gym.make("MountainCar-v0")
    low, high = tiling_bounds(env)
    np.testing.assert_allclose(low, [-1.2, -0.07])
    np.testing.assert_allclose(high, [0.6, 0.07])
    coder = tile_coder_for(env, num_tilings=8, tiles_per_dim=8)
    assert coder.indices(env.reset(seed=0)[0]).shape == (1, 8)
    env.close()
    box = gym.spaces.Box(-np.inf, np.inf, (2,))
    with pytest.raises(ValueError, match="tiling_bounds"):
        tiling_bounds(box)

    class WithMeta:
        metadata: ClassVar[dict[str, Any]] = {"tiling_bounds": ([0.0, 0.0], [2.0, 3.0])}
        observation_space = box

    np.testing.assert_allclose(tiling_bounds(WithMeta())[1], [2.0, 3.0])
    with pytest.raises(TypeError, match="env must be"):
        tiling_bounds(object())


def test_validation() -> None:
    with pytest.raises(ValueError, match="low and high must be 1-D"):
        TileCoder([0.0, 0.0], [1.0])
    with pytest.raises(ValueError, match="finite"):
        TileCoder([0.0], [np.inf])
    with pytest.raises(ValueError, match="high must exceed low"):
        TileCoder([1.0], [1.0])
    with pytest.raises(ValueError, match=r"num_tilings must be an integer in \[1, inf\); got 0"):
        TileCoder([0.0], [1.0], num_tilings=0)
    with pytest.raises(TypeError, match=r"num_tilings must be an integer; got float 2\.5"):
        TileCoder([0.0], [1.0], num_tilings=2.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"table_size must be an integer in \[1, inf\); got 0"):
        TileCoder([0.0], [1.0], table_size=0)
    with pytest.raises(ValueError, match="tiles_per_dim must be an int or have one entry"):
        TileCoder([0.0, 0.0], [1.0, 1.0], tiles_per_dim=[2, 3, 4])
    with pytest.raises(ValueError, match=r"tiles_per_dim must be an integer in \[1, inf\); got 0"):
        TileCoder([0.0], [1.0], tiles_per_dim=0)
    with pytest.raises(TypeError, match=r"tiles_per_dim\[0\] must be an integer; got float 1\.5"):
        TileCoder([0.0], [1.0], tiles_per_dim=[1.5])  # type: ignore[list-item]
    with pytest.raises(ValueError, match="wrap must have one entry"):
        TileCoder([0.0], [1.0], wrap=[True, False])
    coder = TileCoder([0.0, 0.0], [1.0, 1.0])
    with pytest.raises(ValueError, match=r"obs must have shape \(R, 2\)"):
        coder.indices([[0.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="obs must not contain NaN"):
        coder.indices([[np.nan, 0.0]])
    wrapped = TileCoder([0.0, 0.0], [1.0, 1.0], wrap=[True, False])
    with pytest.raises(ValueError, match="obs must be finite in wrapped dimensions"):
        wrapped.indices([[np.inf, 0.0]])


def test_a_coder_rebuilt_from_its_json_gives_the_same_indices() -> None:
    coder = TileCoder(
        [0.0, -1.0], [1.0, 1.0], num_tilings=4, tiles_per_dim=[3, 5], wrap=[False, True]
    )
    data = json.loads(json.dumps(tile_coder_to_json(coder)))
    rebuilt = tile_coder_from_json(data)
    assert repr(rebuilt) == repr(coder)
    obs = np.random.default_rng(0).uniform(-1.5, 1.5, size=(50, 2))
    np.testing.assert_array_equal(rebuilt.indices(obs), coder.indices(obs))
    with pytest.raises(
        ValueError, match="data must describe a TileCoder; got type 'DenseFeatures'"
    ):
        tile_coder_from_json({**data, "type": "DenseFeatures"})
