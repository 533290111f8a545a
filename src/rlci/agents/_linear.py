"""The two linear value functions behind :class:`rlci.agents.SarsaLambda`, one per
:class:`rlci.features.Representation` kind (their interval estimators are in
:mod:`rlci.agents._bounds`).

A value function owns the weights theta (R, A, d) and the eligibility traces of R runs and
does the representation-specific arithmetic: Q from an encoding, the trace update of the
visited pair, the weight step and the decay.

- :class:`SparseValues`: tile coding. Weights live in one flat array with a "sink" slot at
  the end (always 0), indexed like the sparse traces (:mod:`rlci.agents._traces`), so a
  step touches only the traced weights.
- :class:`DenseValues`: dense features, dense traces (R, A d).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, Protocol

import numpy as np

from rlci._typing import BoolArray, FloatArray, IntArray
from rlci.agents._kernels import (
    OK,
    RECORD_NONE,
    RECORD_VISITS,
    learn_rows,
    q_rows,
)
from rlci.agents._traces import SparseTraces
from rlci.agents.rules import accumulating_trace, decay_traces
from rlci.features import Representation

__all__ = [
    "DenseValues",
    "Learned",
    "LinearValues",
    "SparseLearned",
    "SparseValues",
    "new_values",
]


@dataclass(frozen=True)
class Learned:
    """What one learning step of dense features changed: the new weights (n, A d) of its
    rows, for the divergence check."""

    weights: FloatArray


class LinearValues(Protocol):
    """Weights and traces of R runs of a linear Q (module docstring)."""

    weights: FloatArray
    step_size: float
    initial_weight: float

    def q_all(self, encoded: Any, rows: IntArray | None = None) -> FloatArray:
        """Q (n, A) of every action from encodings (R, ...), for ``rows`` (default all)."""
        ...

    def clear(self, rows: IntArray) -> None:
        """Zero the traces of ``rows`` (a new episode)."""
        ...

    def dense_traces(self) -> FloatArray:
        """The traces as a dense copy (R, A, d)."""
        ...

    def n_traced(self) -> IntArray:
        """Weights carrying a trace, per run (R,)."""
        ...


class SparseValues:
    """Q(s, a) = sum of the T weights of the active tiles; sparse traces (module docstring).

    The arithmetic is compiled (:mod:`rlci.agents._kernels`); this class owns the arrays.
    """

    def __init__(
        self,
        features: Representation,
        n_runs: int,
        n_actions: int,
        *,
        alpha: float,
        initial_value: float,
        traces: Literal["replacing", "accumulating"],
        clear_other_traces: bool,
        trace_cutoff: float,
    ) -> None:
        n_active = int(features.active_per_state)
        d = int(features.num_features)
        self.n_runs, self.n_actions, self.num_features = n_runs, n_actions, d
        self.n_weights = n_actions * d
        self.step_size = alpha / n_active
        self.initial_weight = initial_value / n_active
        self.kind = traces
        self.clear_other_traces = clear_other_traces
        self.unique = bool(features.distinct)
        self.flat_weights: FloatArray = np.full(n_runs * self.n_weights + 1, self.initial_weight)
        self.flat_weights[-1] = 0.0  # the traces' sink slot
        self.weights: FloatArray = self.flat_weights[:-1].reshape(n_runs, n_actions, d)
        self.traces = SparseTraces(
            n_runs, self.n_weights, cutoff=trace_cutoff, capacity=8 * n_active
        )
        self.base: IntArray = np.arange(n_runs, dtype=np.intp) * self.n_weights
        self.action_offset: IntArray = np.arange(n_actions, dtype=np.intp) * d

    def kernel_settings(self, gamma: float, record_mode: int = RECORD_NONE) -> FloatArray:
        """The constants of :func:`rlci.agents._kernels.learn_rows`."""
        return np.array(
            [
                gamma, self.step_size, self.traces.cutoff, self.n_actions, self.num_features,
                self.kind == "accumulating", self.clear_other_traces, self.unique, record_mode,
            ],
            dtype=np.float64,
        )  # fmt: skip

    def all_actions(self, tiles: IntArray) -> IntArray:
        """Per-run weight indices (n, A, T) of the tiles (n, T) under every action."""
        return self.action_offset[None, :, None] + tiles[:, None, :]

    def q_all(self, encoded: IntArray, rows: IntArray | None = None) -> FloatArray:
        """Q (n, A) from tiles (R, T)."""
        tiles = np.ascontiguousarray(encoded, dtype=np.intp)
        q = np.empty((self.n_runs, self.n_actions))
        q_rows(self.flat_weights, self.n_weights, self.num_features, tiles, q)
        return q if rows is None else q[rows]

    def learn(
        self,
        rows: IntArray,
        step: tuple[IntArray, IntArray, FloatArray, IntArray, IntArray, BoolArray],
        lam: FloatArray,
        interval: tuple[FloatArray, ...],
        gamma: float,
        diverged: BoolArray,
        record_mode: int,
    ) -> SparseLearned:
        """One compiled Sarsa(lambda) step of ``rows`` (:func:`rlci.agents._kernels.learn_rows`).

        ``step`` is (tiles_t, a_t, r_{t+1}, tiles_{t+1}, a_{t+1}, terminated), one row per
        run; ``diverged`` is updated in place; ``record_mode`` says which changed weights
        are listed for the estimators.
        """
        tiles_t, a_t, r_tp1, tiles_tp1, a_tp1, terminated = step
        tiles_t = np.ascontiguousarray(tiles_t, dtype=np.intp)
        tiles_tp1 = np.ascontiguousarray(tiles_tp1, dtype=np.intp)
        ucb, center = (
            np.ascontiguousarray(v, dtype=np.float64) for v in interval or (_EMPTY, _EMPTY)
        )
        lam = np.ascontiguousarray(lam, dtype=np.float64)
        t = self.traces
        newly = np.zeros(self.n_runs, dtype=bool)
        while True:
            per_run = 0 if record_mode == RECORD_NONE else t.slots.shape[1]
            if record_mode == RECORD_VISITS:
                per_run = tiles_t.shape[1]
            record = np.empty((rows.size * per_run, 3), dtype=np.intp)
            record_values = np.empty(rows.size * per_run)
            status, m = learn_rows(
                rows, tiles_t, a_t, r_tp1, tiles_tp1, a_tp1, terminated, lam, ucb, center,
                np.empty((0, self.n_actions)), self.kernel_settings(gamma, record_mode),
                self.flat_weights, t.values, t.position,
                t.slots, t.used, diverged, newly, record, record_values,
            )  # fmt: skip
            if status == OK:
                return SparseLearned(newly, record[:m], record_values[:m])
            t.grow()

    def clear(self, rows: IntArray) -> None:
        """Zero the traces of ``rows``."""
        self.traces.clear(rows)

    def dense_traces(self) -> FloatArray:
        """The traces (R, A, d), a copy."""
        dense = self.traces.dense()
        return dense.reshape(self.n_runs, self.n_actions, self.num_features)

    def state(self) -> dict[str, Any]:
        """Weights and sparse traces as arrays (for :meth:`set_state`)."""
        t = self.traces
        return {
            "weights": self.flat_weights[:-1].copy(),
            "trace_values": t.dense(),
            "trace_slots": t.slots.copy(),
            "trace_used": t.used.copy(),
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`state` of a value function of the same shape."""
        t = self.traces
        weights = np.asarray(state["weights"], dtype=np.float64)
        if weights.shape != (self.flat_weights.size - 1,):
            raise ValueError(
                f"state holds {weights.size} weights; this agent has {self.flat_weights.size - 1}"
            )
        self.flat_weights[:-1] = weights
        t.load(state["trace_values"], state["trace_slots"], state["trace_used"])

    def n_traced(self) -> IntArray:
        """Listed (non-dropped) traces per run."""
        return self.traces.n_listed()


_EMPTY: FloatArray = np.empty(0)


@dataclass(frozen=True)
class SparseLearned:
    """What one compiled step of :class:`SparseValues` did: the runs that diverged (R,), and
    the changed weights (m, 3) (run, weight, visited) with their new values (m,)."""

    newly: BoolArray
    record: IntArray
    values: FloatArray


class DenseValues:
    """Q(s, a) = theta_a . phi(s); dense accumulating traces (module docstring)."""

    def __init__(
        self, features: Representation, n_runs: int, n_actions: int, *, alpha: float,
        initial_value: float,
    ) -> None:  # fmt: skip
        d = int(features.num_features)
        self.n_runs, self.n_actions, self.num_features = n_runs, n_actions, d
        self.n_weights = n_actions * d
        self.step_size = alpha
        self.initial_weight = initial_value
        self.weights: FloatArray = np.full((n_runs, n_actions, d), initial_value)
        self.z: FloatArray = np.zeros((n_runs, self.n_weights))

    def q_all(self, encoded: FloatArray, rows: IntArray | None = None) -> FloatArray:
        """Q (n, A) from phi (R, d)."""
        if rows is None:
            q: FloatArray = np.einsum("rad,rd->ra", self.weights, encoded)
        else:
            q = np.einsum("rad,rd->ra", self.weights[rows], encoded[rows])
        return q

    def learn(
        self, rows: IntArray, encoded_t: FloatArray, a_t: IntArray, scaled_delta: FloatArray
    ) -> Learned:
        """z_{a_t} <- z_{a_t} + phi(s_t), then theta <- theta + alpha delta z."""
        n = rows.size
        w = self.weights.reshape(self.n_runs, self.n_weights)
        z = self.z[rows].reshape(n, self.n_actions, self.num_features)
        pick = np.arange(n), a_t[rows]
        z[pick] = accumulating_trace(z[pick], encoded_t[rows])
        w[rows] += scaled_delta[:, None] * z.reshape(n, -1)
        self.z[rows] = z.reshape(n, -1)
        return Learned(w[rows])

    def decay(self, rows: IntArray, gamma_lambda: FloatArray) -> None:
        """z <- gamma lambda_t z."""
        self.z[rows] = decay_traces(self.z[rows], gamma_lambda[:, None])

    def clear(self, rows: IntArray) -> None:
        """Zero the traces of ``rows``."""
        self.z[rows] = 0.0

    def dense_traces(self) -> FloatArray:
        """The traces (R, A, d), a copy."""
        return self.z.reshape(self.n_runs, self.n_actions, self.num_features).copy()

    def state(self) -> dict[str, Any]:
        """Weights and traces as arrays (for :meth:`set_state`)."""
        return {"weights": self.weights.copy(), "traces": self.z.copy()}

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`state` of a value function of the same shape."""
        weights = np.asarray(state["weights"], dtype=np.float64)
        if weights.shape != self.weights.shape:
            raise ValueError(
                f"state holds weights of shape {weights.shape}; this agent's are "
                f"{self.weights.shape}"
            )
        self.weights[...] = weights
        self.z[...] = np.asarray(state["traces"], dtype=np.float64)

    def n_traced(self) -> IntArray:
        """Non-zero traces per run."""
        count: IntArray = np.count_nonzero(self.z, axis=1)
        return count


def new_values(
    features: Representation,
    n_runs: int,
    n_actions: int,
    *,
    alpha: float,
    initial_value: float,
    traces: Literal["replacing", "accumulating"],
    clear_other_traces: bool,
    trace_cutoff: float,
) -> SparseValues | DenseValues:
    """The value function that fits ``features.kind``."""
    if features.kind == "sparse":
        return SparseValues(
            features, n_runs, n_actions, alpha=alpha, initial_value=initial_value,
            traces=traces, clear_other_traces=clear_other_traces, trace_cutoff=trace_cutoff,
        )  # fmt: skip
    return DenseValues(features, n_runs, n_actions, alpha=alpha, initial_value=initial_value)
