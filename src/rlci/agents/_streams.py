"""Each run's random streams: spawned from its SeedSequence, served in per-run blocks.

Run ``r`` of an agent (run id ``run_ids[r]``) draws everything from
``rlci._rng.run_seed_sequence(seed, run_ids[r])``, spawned into three streams: the
environment's seed, the policy's uniforms and the bootstrap's resampling. The policy's
uniforms are drawn in blocks, the same number per run on every step, so run ``r``'s
trajectory is the same whatever runs share the batch.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from rlci._rng import run_seed_sequence
from rlci._typing import FloatArray

__all__ = ["RunStreams", "RunUniforms", "run_streams"]


@dataclass(frozen=True)
class RunStreams:
    """The three random streams of one run, spawned from its SeedSequence."""

    env_seed: int
    """Seed for the run's environment (``env.reset(seed=...)``), a 32-bit int."""
    policy: np.random.Generator
    """The policy's uniforms (exploration and tie-breaking)."""
    bootstrap: np.random.Generator
    """The interval estimators' resampling plans."""


def run_streams(seed: int, run_id: int) -> RunStreams:
    """Streams of run ``run_id`` of an experiment seeded with ``seed`` (spawn keys 0, 1, 2)."""
    env_ss, policy_ss, bootstrap_ss = run_seed_sequence(seed, run_id).spawn(3)
    env_seed = int(env_ss.generate_state(1, dtype=np.uint32)[0])
    policy, bootstrap = np.random.default_rng(policy_ss), np.random.default_rng(bootstrap_ss)
    return RunStreams(env_seed, policy, bootstrap)


class RunUniforms:
    """Per-run uniforms served in lockstep from per-run blocks (one ``random`` call per block)."""

    def __init__(self, generators: list[np.random.Generator], block: int) -> None:
        self._generators = generators
        self._block = block
        self._buffer: FloatArray = np.empty((len(generators), 0))
        self._position = 0

    def state(self) -> dict[str, Any]:
        """The generators' states and the unused part of the current block."""
        return {
            "generators": [g.bit_generator.state for g in self._generators],
            "buffer": self._buffer.copy(),
            "position": self._position,
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`state` of as many runs."""
        if len(state["generators"]) != len(self._generators):
            raise ValueError(
                f"state holds {len(state['generators'])} policy streams; this agent has "
                f"{len(self._generators)} runs"
            )
        for g, g_state in zip(self._generators, state["generators"], strict=True):
            g.bit_generator.state = g_state
        self._buffer = np.asarray(state["buffer"], dtype=np.float64).copy()
        self._position = int(state["position"])

    def take(self, k: int) -> FloatArray:
        """The next ``k`` uniforms of every run, (R, k)."""
        self.ensure(k)
        out = self._buffer[:, self._position : self._position + k]
        self._position += k
        return out

    def ensure(self, k: int) -> None:
        """Make the current block hold ``k`` more uniforms: if it does not, every run draws
        a new block (its rest is dropped, the same for every run)."""
        if self._position + k > self._buffer.shape[1]:
            size = max(self._block, k)
            buffer = np.empty((len(self._generators), size))
            for g, row in zip(self._generators, buffer, strict=True):
                g.random(out=row)
            self._buffer = buffer
            self._position = 0

    @property
    def buffer(self) -> FloatArray:
        """The current block (R, L); the compiled loop reads it from :attr:`position` on."""
        return self._buffer

    @property
    def position(self) -> int:
        """Uniforms of the current block already used."""
        return self._position

    @position.setter
    def position(self, value: int) -> None:
        self._position = int(value)
