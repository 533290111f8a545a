"""What :class:`rlci.agents.SarsaLambda` hands out: encoded observations, a step's result,
and the one definition of a diverged run; and what its helper modules see of it.

The agent's step (:mod:`rlci.agents._sarsa_step`) and its saving (:mod:`rlci.agents._saving`)
are functions of the agent's members, not of its class: :class:`SarsaSettings` and
:class:`SarsaInternals` name the members they read and write.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol

import numpy as np
import numpy.typing as npt

from rlci._typing import BoolArray, FloatArray, IntArray
from rlci.agents._bounds import GlobalWindowBounds, PerWeightBounds
from rlci.agents._linear import DenseValues, SparseValues
from rlci.agents._sarsa_args import TraceKind
from rlci.agents._streams import RunUniforms
from rlci.agents.lambda_tuning import ConfidenceLambda
from rlci.agents.policies import Policy
from rlci.features import Representation

__all__ = [
    "AgentBounds",
    "AgentStep",
    "Encoded",
    "SarsaInternals",
    "SarsaSettings",
    "diverged_rows",
]

AgentBounds = PerWeightBounds | GlobalWindowBounds
"""The interval bounds of a UCB policy or of confidence-tuned lambda."""


@dataclass(frozen=True, eq=False)
class Encoded:
    """Observations of all R runs as an agent's representation encodes them.

    From :meth:`SarsaLambda.encode`; every method that takes observations also takes an
    ``Encoded`` of the same agent, so a loop encodes each observation once.
    """

    features: npt.NDArray[Any]
    """Active tile indices (R, T) (sparse representations) or phi(s) (R, d) (dense)."""
    representation: Representation
    """The representation that encoded them (the agent's ``features``)."""


class AgentStep(NamedTuple):
    """What :meth:`SarsaLambda.step` returns."""

    actions: IntArray
    """a_{t+1} (R,), chosen in s_{t+1}."""
    diverged: BoolArray
    """The runs (R,) that diverged in this step's update."""


def diverged_rows(finite: Sequence[FloatArray] = (), upper: Sequence[FloatArray] = ()) -> BoolArray:
    """The rows that diverged, given the values a run learns or acts on (each (n, ...)).

    The one definition of divergence for the agent: a TD error, a Q value, a moved weight or
    an interval centre that is not finite (``finite``), or an upper confidence bound that is
    NaN or -inf (``upper``). An upper bound of +inf is no divergence: it is the bound of a
    weight with too little history (``unvisited="inf"``), which the policy explores.
    A diverged run is frozen: it never learns or records into an estimator again.
    """
    if not finite and not upper:
        raise ValueError("diverged_rows needs at least one array")
    n = (finite or upper)[0].shape[0]
    bad: BoolArray = np.zeros(n, dtype=bool)
    for values in finite:
        bad |= ~np.isfinite(values).all(axis=tuple(range(1, values.ndim)))
    for values in upper:
        broken = np.isnan(values) | (values == -np.inf)
        bad |= broken.any(axis=tuple(range(1, values.ndim)))
    return bad


class SarsaSettings(Protocol):
    """The constructor arguments of :class:`rlci.agents.SarsaLambda`, as it holds them."""

    @property
    def features(self) -> Representation: ...
    @property
    def n_actions(self) -> int: ...
    @property
    def n_runs(self) -> int: ...
    @property
    def policy(self) -> Policy: ...
    @property
    def alpha(self) -> float: ...
    @property
    def lam(self) -> float | ConfidenceLambda: ...
    @property
    def gamma(self) -> float: ...
    @property
    def traces(self) -> TraceKind: ...
    @property
    def clear_other_traces(self) -> bool: ...
    @property
    def trace_cutoff(self) -> float: ...
    @property
    def initial_value(self) -> float: ...
    @property
    def seed(self) -> int: ...
    @property
    def run_ids(self) -> tuple[int, ...]: ...


class SarsaInternals(SarsaSettings, Protocol):
    """The state of :class:`rlci.agents.SarsaLambda` that its step and saving act on in place."""

    diverged: BoolArray
    """Runs (R,) whose weights became non-finite (frozen since)."""

    @property
    def num_features(self) -> int: ...
    @property
    def weights(self) -> FloatArray: ...
    @property
    def restarts(self) -> npt.NDArray[np.int64]: ...
    @property
    def lam_t(self) -> FloatArray: ...
    @property
    def _values(self) -> SparseValues | DenseValues: ...
    @property
    def _uniforms(self) -> RunUniforms: ...
    @property
    def _k(self) -> int: ...
    @property
    def _policy_params(self) -> FloatArray: ...
    @property
    def _policy_bounds(self) -> AgentBounds | None: ...
    @property
    def _lambda_bounds(self) -> AgentBounds | None: ...
    @property
    def _record_mode(self) -> int: ...
    @property
    def _ucb_bar(self) -> FloatArray: ...
    @property
    def _center_bar(self) -> FloatArray: ...
