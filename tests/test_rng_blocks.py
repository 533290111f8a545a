"""UniformBlocks: block draws that leave every Generator where sequential draws would."""

from __future__ import annotations

import numpy as np
import pytest

from rlci._rng import UniformBlocks

BIT_GENERATORS = [np.random.PCG64, np.random.PCG64DXSM, np.random.MT19937, np.random.Philox]


def pairs(
    bit_generator: type, n: int
) -> tuple[list[np.random.Generator], list[np.random.Generator]]:
    """Two identical lists of ``n`` Generators (seeds 0 to n-1)."""
    make = lambda: [np.random.Generator(bit_generator(s)) for s in range(n)]  # noqa: E731
    return make(), make()


@pytest.mark.parametrize("bit_generator", BIT_GENERATORS)
def test_used_uniforms_and_next_draws_are_the_sequential_ones(bit_generator: type) -> None:
    blocked, sequential = pairs(bit_generator, 3)
    blocks = UniformBlocks(blocked, 7)
    rng = np.random.default_rng(0)
    for _ in range(40):
        # A caller uses some uniforms of some rows, refilling the rows that run short.
        need = rng.integers(0, 5, 3)
        short = blocks.remaining < need
        blocks.refill(short)
        for i in range(3):
            got = blocks.buffer[i, blocks.position[i] : blocks.position[i] + need[i]]
            np.testing.assert_array_equal(got, sequential[i].random(need[i]))
            blocks.position[i] += need[i]
        if rng.random() < 0.2:
            blocks.settle()
    blocks.settle()
    for g, h in zip(blocked, sequential, strict=True):
        assert g.random(5).tolist() == h.random(5).tolist()
        assert g.integers(0, 2**31, 3).tolist() == h.integers(0, 2**31, 3).tolist()


def test_settle_without_use_restores_the_generators() -> None:
    blocked, sequential = pairs(np.random.PCG64, 2)
    blocks = UniformBlocks(blocked, 50)
    blocks.refill()
    blocks.settle()
    blocks.settle()  # settling twice changes nothing
    assert [g.random() for g in blocked] == [h.random() for h in sequential]
    assert blocks.remaining.tolist() == [0, 0]


def test_a_buffered_32_bit_half_survives() -> None:
    """PCG64 keeps half of a 64-bit output after a 32-bit draw; random() skips it, so must we."""
    (g,), (h,) = pairs(np.random.PCG64, 1)
    g.integers(0, 10, dtype=np.int32)
    h.integers(0, 10, dtype=np.int32)
    assert g.bit_generator.state["has_uint32"] == 1
    blocks = UniformBlocks([g], 6)
    blocks.refill([0])
    blocks.position[0] = 4
    blocks.settle()
    h.random(4)
    assert (
        g.integers(0, 2**31, 4, dtype=np.int32).tolist()
        == h.integers(0, 2**31, 4, dtype=np.int32).tolist()
    )


def test_refill_takes_a_mask_indices_or_all() -> None:
    blocks = UniformBlocks([np.random.default_rng(s) for s in range(3)], 4)
    blocks.refill(np.array([False, True, False]))
    assert blocks.position.tolist() == [4, 0, 4]
    blocks.refill([2])
    assert blocks.position.tolist() == [4, 0, 0]
    blocks.refill()
    assert blocks.position.tolist() == [0, 0, 0]


def test_validation() -> None:
    g = np.random.default_rng(0)
    with pytest.raises(TypeError, match="generators must be a sequence"):
        UniformBlocks(g, 3)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="generators must hold numpy Generators"):
        UniformBlocks([np.random.RandomState(0)], 3)  # type: ignore[list-item]
    with pytest.raises(TypeError, match=r"length must be an int; got 2\.0"):
        UniformBlocks([g], 2.0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="length must be >= 1; got 0"):
        UniformBlocks([g], 0)
    with pytest.raises(ValueError, match="generators must be distinct objects"):
        UniformBlocks([g, g], 3)
    blocks = UniformBlocks([g, np.random.default_rng(1)], 3)
    with pytest.raises(ValueError, match=r"rows must be a bool mask of shape \(2,\)"):
        blocks.refill(np.array([True]))
    with pytest.raises(ValueError, match=r"rows must be indices in \[0, 2\); got \[2\]"):
        blocks.refill([2])
    with pytest.raises(TypeError, match="rows must be a bool mask or a 1-d array of indices"):
        blocks.refill([0.5])
    blocks.refill([0])
    blocks.position[0] = 4
    with pytest.raises(ValueError, match=r"position\[0\] must be in \[0, 3\]; got 4"):
        blocks.settle()
