"""What :class:`rlci.agents.SarsaLambda` hands out: encoded observations, a step's result,
and the one definition of a diverged run."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from rlci._typing import BoolArray, FloatArray, IntArray
from rlci.features import Representation

__all__ = ["AgentStep", "Encoded", "diverged_rows"]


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
