"""Random streams: every draw in rlci comes from an explicit ``np.random.Generator``.

A run of rlci starts from one ``SeedSequence``; environments, agents and bootstraps get
their own streams spawned from it, so the same seed gives the same numbers whether runs
are stepped one at a time, batched, or spread over processes or a cluster. Nothing here
(or anywhere in rlci) touches numpy's global random state.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from rlci._typing import RNGLike


def as_generator(rng: RNGLike, *, name: str = "rng") -> np.random.Generator:
    """Normalise ``rng`` (None, an int seed, a SeedSequence or a Generator) to a Generator.

    A Generator is returned as it is (so its state is shared with the caller); None gives
    fresh entropy, an int or a SeedSequence a reproducible stream.
    """
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or isinstance(rng, np.random.SeedSequence):
        return np.random.default_rng(rng)
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, (bool, np.bool_)):
        if rng < 0:
            raise ValueError(f"{name} must be a non-negative integer seed; got {rng!r}")
        return np.random.default_rng(int(rng))
    raise TypeError(
        f"{name} must be None, an int seed, a SeedSequence or a numpy Generator; "
        f"got {type(rng).__name__} {rng!r}"
    )


def as_seed_sequence(seed: RNGLike, *, name: str = "seed") -> np.random.SeedSequence:
    """Normalise ``seed`` (None, an int or a SeedSequence) to a SeedSequence to spawn from."""
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if seed is None:
        return np.random.SeedSequence()
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
        if seed < 0:
            raise ValueError(f"{name} must be a non-negative integer; got {seed!r}")
        return np.random.SeedSequence(int(seed))
    raise TypeError(
        f"{name} must be None, an int or a numpy SeedSequence; got {type(seed).__name__} {seed!r}"
    )


def spawn_generators(seed: RNGLike, n: int, *, name: str = "seed") -> list[np.random.Generator]:
    """``n`` independent Generators spawned from one seed (child ``i`` is the same for any n)."""
    if n < 0:
        raise ValueError(f"n must be non-negative; got {n!r}")
    return [np.random.default_rng(child) for child in as_seed_sequence(seed, name=name).spawn(n)]


def run_seed_sequence(seed: int, run: int) -> np.random.SeedSequence:
    """The SeedSequence of run ``run`` of an experiment seeded with ``seed``.

    It equals ``SeedSequence(seed).spawn(run + 1)[run]``, but needs no parent: a job that
    holds runs 30 to 59 builds their streams without knowing about runs 0 to 29, which is
    what makes results independent of how runs are batched or where they execute.
    """
    if seed < 0 or run < 0:
        raise ValueError(f"seed and run must be non-negative; got seed={seed!r}, run={run!r}")
    return np.random.SeedSequence(seed, spawn_key=(run,))


def child_seed(seed: np.random.SeedSequence, index: int) -> np.random.SeedSequence:
    """Child ``index`` of ``seed``, as ``seed.spawn`` would give it, without mutating ``seed``.

    ``seed.spawn(k)`` advances the parent's spawn counter, so two calls give different
    children; a job that needs "the data stream" and "the bootstrap stream" of a run by a
    fixed number asks for them here instead, in any order and any number of times.
    """
    return np.random.SeedSequence(
        seed.entropy, spawn_key=(*seed.spawn_key, index), pool_size=seed.pool_size
    )


_ADVANCEABLE = (np.random.PCG64, np.random.PCG64DXSM)
"""Bit generators whose ``random()`` takes one 64-bit output per double, so ``advance(c)``
skips exactly c uniforms."""


class UniformBlocks:
    """Uniforms drawn ahead in blocks, one row per Generator, without losing sequential order.

    Row ``i`` of ``buffer`` (R, L) holds Generator ``i``'s next L uniforms on [0, 1), as
    ``g.random(L)`` gives them; the caller reads them in order, from ``position[i]`` on,
    and advances ``position[i]`` (in place, e.g. inside a compiled kernel) by what it used.
    :meth:`settle` then puts each Generator exactly where drawing only the used uniforms,
    one ``g.random(n)`` at a time, would have left it: the state saved before the block is
    restored and the used count skipped (``advance`` for PCG64, which spends one 64-bit
    output per double; a re-draw for other bit generators). So a caller may draw ahead
    freely and the streams stay those of sequential draws.

    While a block is out (between :meth:`refill` and :meth:`settle`) nothing else may draw
    from these Generators: :meth:`settle` rewinds them to the saved state.

    Parameters
    ----------
    generators : sequence of numpy Generator
        One per row (the objects themselves, whose state is shared with their owners).
    length : int
        L, the uniforms drawn per row at each refill.

    Examples
    --------
    >>> import numpy as np
    >>> g, h = np.random.default_rng(0), np.random.default_rng(0)
    >>> blocks = UniformBlocks([g], 8)
    >>> blocks.refill()
    >>> used = blocks.buffer[0, :3].copy()
    >>> blocks.position[0] = 3
    >>> blocks.settle()
    >>> bool(np.all(used == h.random(3))) and bool(g.random() == h.random())
    True
    """

    def __init__(self, generators: Sequence[np.random.Generator], length: int) -> None:
        self.generators, self.length = _uniform_blocks_iv(generators, length)
        n = len(self.generators)
        self.buffer = np.zeros((n, self.length), dtype=np.float64)
        """Row i: Generator i's uniforms of the current block (all used until a refill)."""
        self.position = np.full(n, self.length, dtype=np.int64)
        """How many uniforms of each row have been used."""
        self._saved: list[Mapping[str, Any] | None] = [None] * n

    @property
    def remaining(self) -> npt.NDArray[np.int64]:
        """Unused uniforms per row, ``length - position``."""
        remaining: npt.NDArray[np.int64] = self.length - self.position
        return remaining

    def refill(self, rows: npt.ArrayLike | None = None) -> None:
        """Settle ``rows`` (a bool mask or indices; None: all) and draw each a fresh block."""
        for i in self._rows_iv(rows):
            self._settle_row(i)
            g = self.generators[i]
            self._saved[i] = g.bit_generator.state
            g.random(out=self.buffer[i])
            self.position[i] = 0

    def settle(self) -> None:
        """Leave every Generator where sequential draws of the used uniforms would have.

        The blocks are then used up: read none of them again before a :meth:`refill`.
        """
        for i in range(len(self.generators)):
            self._settle_row(i)

    def _settle_row(self, i: int) -> None:
        """Rewind Generator ``i`` to before its block and skip the ``position[i]`` used."""
        saved = self._saved[i]
        if saved is None:
            return
        used = int(self.position[i])
        if not 0 <= used <= self.length:
            raise ValueError(f"position[{i}] must be in [0, {self.length}]; got {used}")
        g = self.generators[i]
        g.bit_generator.state = saved
        # A buffered 32-bit half (has_uint32) is untouched by random() but reset by advance.
        if isinstance(g.bit_generator, _ADVANCEABLE) and not saved.get("has_uint32", 0):
            g.bit_generator.advance(used)
        elif used > 0:
            g.random(used)
        self._saved[i] = None
        self.position[i] = self.length

    def _rows_iv(self, rows: npt.ArrayLike | None) -> list[int]:
        """The row indices of ``rows`` (a bool mask of length R, indices, or None: all)."""
        n = len(self.generators)
        if rows is None:
            return list(range(n))
        array = np.asarray(rows)
        if array.dtype == np.bool_:
            if array.shape != (n,):
                raise ValueError(f"rows must be a bool mask of shape ({n},); got {array.shape}")
            return [int(i) for i in np.flatnonzero(array)]
        if not np.issubdtype(array.dtype, np.integer) or array.ndim != 1:
            raise TypeError(f"rows must be a bool mask or a 1-d array of indices; got {rows!r}")
        if array.size and (array.min() < 0 or array.max() >= n):
            raise ValueError(f"rows must be indices in [0, {n}); got {rows!r}")
        return [int(i) for i in array]


def _uniform_blocks_iv(
    generators: Sequence[np.random.Generator], length: object
) -> tuple[tuple[np.random.Generator, ...], int]:
    """Validate the Generators and the block length of UniformBlocks."""
    if isinstance(generators, np.random.Generator) or not isinstance(generators, Sequence):
        raise TypeError(f"generators must be a sequence of numpy Generators; got {generators!r}")
    for g in generators:
        if not isinstance(g, np.random.Generator):
            raise TypeError(f"generators must hold numpy Generators; got {g!r}")
    if len({id(g) for g in generators}) != len(generators):
        # Each row rewinds its Generator to the state before its own block.
        raise ValueError(f"generators must be distinct objects; got {generators!r}")
    if isinstance(length, bool) or not isinstance(length, (int, np.integer)):
        raise TypeError(f"length must be an int; got {length!r}")
    if length < 1:
        raise ValueError(f"length must be >= 1; got {length!r}")
    return tuple(generators), int(length)
