"""What :func:`rlci.agents.train` needs of an agent: :class:`TrainableAgent`.

:class:`rlci.agents.SarsaLambda` is one; any batched agent with these members trains
in the Python loop of :func:`rlci.agents.train`. The compiled loop asks more (the agent's
arrays, :class:`rlci.agents._compiled_train.CompilableAgent`) and is chosen only when an
agent has them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from rlci._typing import BoolArray, FloatArray, IntArray

__all__ = ["TrainableAgent", "missing_members"]


@runtime_checkable
class TrainableAgent(Protocol):
    """R runs of a batched agent, one row per run, as :func:`rlci.agents.train` drives them.

    Observations are arrays (R, D); :meth:`encode` may turn them into anything the other
    methods accept (``train`` encodes each observation once). A run that diverged is
    flagged in :attr:`diverged` and never learns again.
    """

    @property
    def n_runs(self) -> int:
        """R, the number of runs (the env's ``num_envs``)."""
        ...

    @property
    def n_actions(self) -> int:
        """A, the number of discrete actions."""
        ...

    @property
    def run_ids(self) -> Sequence[int]:
        """The global id of each run, for the records."""
        ...

    @property
    def diverged(self) -> BoolArray:
        """The runs (R,) that diverged (frozen since)."""
        ...

    @property
    def restarts(self) -> npt.NDArray[np.int64]:
        """How many times each run (R,) forgot its histories (zeros if it never does)."""
        ...

    def env_seeds(self) -> list[int]:
        """One environment seed per run, for the env's first reset."""
        ...

    def encode(self, obs: Any) -> Any:
        """Observations (R, D) in the form the other methods take."""
        ...

    def begin_episode(self, runs: Any = None) -> None:
        """Start new episodes in ``runs`` (a mask (R,) or indices; default all)."""
        ...

    def act(self, obs: Any) -> IntArray:
        """Actions (R,) in observations (R, D), without learning."""
        ...

    def step(
        self,
        obs_t: Any,
        a_t: Any,
        r_tp1: Any,
        obs_tp1: Any,
        terminated: Any,
        *,
        learning: Any = None,
        acting: Any = None,
    ) -> tuple[IntArray, BoolArray]:
        """Choose a_{t+1} in s_{t+1} for ``acting``, learn from the transitions of
        ``learning``; returns a_{t+1} (R,) and the runs that diverged in it (R,)."""
        ...

    def q_values(self, obs: Any) -> FloatArray:
        """Q(s, a) (R, A), for ``train(..., track_q=...)``."""
        ...


_MEMBERS: tuple[str, ...] = (
    "n_runs", "n_actions", "run_ids", "diverged", "restarts", "env_seeds", "encode",
    "begin_episode", "act", "step", "q_values",
)  # fmt: skip
"""The members of :class:`TrainableAgent`."""


def missing_members(agent: object) -> list[str]:
    """The members of :class:`TrainableAgent` that ``agent`` lacks."""
    return [name for name in _MEMBERS if not hasattr(agent, name)]
