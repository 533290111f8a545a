"""The validated arguments of :class:`rlci.agents.SarsaLambda` and of its methods.

One validator per entry point (``sarsa_lambda_iv`` for the constructor, ``rows_iv`` and
``actions_iv`` for the runs and actions the batched methods take), each returning the
values normalised, so the agent's methods never check again.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, TypeAlias

import numpy as np
import numpy.typing as npt

from rlci._typing import IntArray
from rlci._validation import (
    check_bool,
    check_choice,
    check_int,
    check_probability,
    check_real,
    show,
)
from rlci.agents.lambda_tuning import ConfidenceLambda
from rlci.agents.policies import POLICY_CLASSES
from rlci.features import Representation

__all__ = [
    "TRACE_KINDS",
    "SarsaArgs",
    "TraceKind",
    "actions_iv",
    "rows_iv",
    "run_ids_iv",
    "sarsa_lambda_iv",
]

TraceKind: TypeAlias = Literal["replacing", "accumulating"]
TRACE_KINDS: dict[str, tuple[TraceKind, ...]] = {
    "sparse": ("replacing", "accumulating"),
    "dense": ("accumulating",),
}
"""The trace kinds each representation kind defines (the first is the default)."""


@dataclass(frozen=True)
class SarsaArgs:
    """Validated constructor arguments of :class:`SarsaLambda`."""

    n_actions: int
    n_runs: int
    alpha: float
    gamma: float
    lam: float | ConfidenceLambda
    traces: TraceKind
    clear_other_traces: bool
    trace_cutoff: float
    initial_value: float
    seed: int
    run_ids: tuple[int, ...]


def run_ids_iv(run_ids: Any, n_runs: int) -> tuple[int, ...]:
    """``n_runs`` distinct non-negative ints (default ``0 .. n_runs - 1``)."""
    if run_ids is None:
        return tuple(range(n_runs))
    ids = tuple(check_int(i, "run_ids entries", minimum=0) for i in run_ids)
    if len(ids) != n_runs:
        raise ValueError(f"run_ids must hold n_runs={n_runs} non-negative ints; got {run_ids!r}")
    if len(set(ids)) != len(ids):
        raise ValueError(f"run_ids must be distinct; got {run_ids!r}")
    return ids


def sarsa_lambda_iv(
    features: Any,
    n_actions: Any,
    n_runs: Any,
    policy: Any,
    alpha: Any,
    lam: Any,
    gamma: Any,
    traces: Any,
    clear_other_traces: Any,
    trace_cutoff: Any,
    initial_value: Any,
    seed: Any,
    run_ids: Any,
) -> SarsaArgs:
    """Validate the arguments of :class:`SarsaLambda`."""
    if not isinstance(features, Representation) or features.kind not in TRACE_KINDS:
        raise TypeError(
            f"features must be a rlci.features.Representation (a TileCoder or "
            f"DenseFeatures); got {show(features)}"
        )
    n_actions_i = check_int(n_actions, "n_actions", minimum=1)
    n_runs_i = check_int(n_runs, "n_runs", minimum=1)
    seed_i = check_int(seed, "seed", minimum=0)
    if not isinstance(policy, POLICY_CLASSES):
        raise TypeError(
            f"policy must be one of {[t.__name__ for t in POLICY_CLASSES]}; got {show(policy)}"
        )
    kinds = TRACE_KINDS[features.kind]
    traces_v = kinds[0] if traces is None else check_choice(traces, "traces", kinds)
    clear = check_bool(clear_other_traces, "clear_other_traces")
    if clear and traces_v != "replacing":
        raise ValueError(f"clear_other_traces needs traces='replacing'; got traces={traces_v!r}")
    lam_v = lam if isinstance(lam, ConfidenceLambda) else check_probability(lam, "lam")
    return SarsaArgs(
        n_actions=n_actions_i,
        n_runs=n_runs_i,
        alpha=check_real(alpha, "alpha", low=0.0, low_open=True),
        gamma=check_probability(gamma, "gamma"),
        lam=lam_v,
        traces=traces_v,
        clear_other_traces=clear,
        trace_cutoff=check_real(trace_cutoff, "trace_cutoff", low=0.0, high=1.0, high_open=True),
        initial_value=check_real(initial_value, "initial_value"),
        seed=seed_i,
        run_ids=run_ids_iv(run_ids, n_runs_i),
    )


def rows_iv(runs: npt.ArrayLike | None, n_runs: int) -> IntArray:
    """Sorted run indices from None (all), a bool mask (R,) or indices."""
    if runs is None:
        return np.arange(n_runs, dtype=np.intp)
    array = np.asarray(runs)
    if array.dtype == bool:
        if array.shape != (n_runs,):
            raise ValueError(f"runs as a mask must have shape ({n_runs},); got {array.shape}")
        return np.flatnonzero(array)
    if array.size and (array.min() < 0 or array.max() >= n_runs):
        raise ValueError(f"runs must be in [0, {n_runs}); got {runs!r}")
    return np.unique(array.astype(np.intp).ravel())


def actions_iv(actions: npt.ArrayLike, name: str, n_runs: int, n_actions: int) -> IntArray:
    """One action index per run, each in [0, A)."""
    raw = np.asarray(actions)
    if raw.dtype.kind not in "iu":
        raise TypeError(f"{name} must hold integer action indices; got {show(actions)}")
    array = raw.astype(np.intp, copy=False).reshape(n_runs)
    if array.min() < 0 or array.max() >= n_actions:
        raise ValueError(f"{name} must be in [0, {n_actions}); got {show(actions)}")
    return array
