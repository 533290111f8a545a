"""The step of :class:`rlci.agents.SarsaLambda`: acting, learning, and the bounds of both.

:func:`choose_actions` is :meth:`SarsaLambda.act` after encoding: the policy's values (Q,
or the upper bounds of a UCB policy) and its compiled choice, with each run's uniforms.
:func:`learn` is :meth:`SarsaLambda.update` after validation: lambda_t (fixed, or tuned
from confidence, section 6.2), the TD error, traces and weight step of the learning runs
(compiled for tile coding, numpy for dense features), divergence, then the records of
the interval estimators (per-weight changes, section 4.2; whole weight vectors, section
4.1). The functions act on the agent's own arrays in place.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from rlci._typing import BoolArray, FloatArray, IntArray
from rlci.agents._bounds import GlobalWindowBounds, PerWeightBounds, new_bounds
from rlci.agents._kernels import RECORD_CHANGES, RECORD_NONE, RECORD_VISITS, choose
from rlci.agents._linear import DenseValues, SparseLearned, SparseValues
from rlci.agents._sarsa_types import diverged_rows
from rlci.agents.lambda_tuning import ConfidenceLambda, tuned_lambda
from rlci.agents.policies import BootstrapUCB, NormalUCB, Policy
from rlci.agents.rules import sarsa_td_error

if TYPE_CHECKING:
    from rlci.agents.sarsa import SarsaLambda

__all__ = ["build_bounds", "choose_actions", "distinct_bounds", "learn", "record_mode"]

AgentBounds = PerWeightBounds | GlobalWindowBounds
"""The interval bounds of a UCB policy or of confidence-tuned lambda."""


def build_bounds(
    values: SparseValues | DenseValues,
    policy: Policy,
    lam: float | ConfidenceLambda,
    generators: list[np.random.Generator],
) -> tuple[AgentBounds | None, AgentBounds | None]:
    """Bounds for the UCB policy and for confidence-tuned lambda (shared if equal)."""
    policy_settings = policy if isinstance(policy, (BootstrapUCB, NormalUCB)) else None
    lam_settings = lam.interval if isinstance(lam, ConfidenceLambda) else None
    policy_bounds = lam_bounds = None
    if policy_settings is not None:
        policy_bounds = new_bounds(values, policy_settings, generators)
    if lam_settings is not None:
        if lam_settings == policy_settings:
            lam_bounds = policy_bounds
        else:
            # A second estimator needs its own per-run streams: spawn them from each
            # run's bootstrap generator (deterministic, per run).
            second = generators
            if policy_bounds is not None:
                second = [g.spawn(1)[0] for g in generators]
            lam_bounds = new_bounds(values, lam_settings, second)
    return policy_bounds, lam_bounds


def distinct_bounds(
    policy_bounds: AgentBounds | None, lambda_bounds: AgentBounds | None
) -> list[AgentBounds]:
    """The policy's and lambda's bounds, each once."""
    bounds = [policy_bounds]
    if lambda_bounds is not policy_bounds:
        bounds.append(lambda_bounds)
    return [b for b in bounds if b is not None]


def record_mode(bounds: list[AgentBounds]) -> int:
    """What the compiled step records for per-weight estimators: nothing, the weights of
    visited features, or every changed weight (their ``history``)."""
    histories = {b.history for b in bounds if isinstance(b, PerWeightBounds)}
    return (
        RECORD_NONE if not histories else RECORD_VISITS if histories == {"visits"}
        else RECORD_CHANGES
    )  # fmt: skip


def choose_actions(
    agent: SarsaLambda, encoded: npt.NDArray[Any], rows: IntArray | None
) -> tuple[IntArray, BoolArray]:
    """Actions (R,) and the runs that diverged on the values they act on (R,)."""
    checked = ~agent.diverged
    if rows is not None:
        acting = np.zeros(agent.n_runs, dtype=bool)
        acting[rows] = True
        checked &= acting
    if agent._policy_bounds is None:
        values = agent._values.q_all(encoded)
    else:
        queried = None if rows is None else np.flatnonzero(checked)
        values = agent._policy_bounds.upper_all(encoded, queried)
    actions = np.empty(agent.n_runs, dtype=np.intp)
    newly = np.empty(agent.n_runs, dtype=bool)
    choose(
        agent.policy.code, agent._policy_params, np.ascontiguousarray(values, dtype=np.float64),
        checked, agent._policy_bounds is not None, agent._uniforms.take(agent._k),
        agent.diverged, actions, newly,
    )  # fmt: skip
    return actions, newly


def learn(
    agent: SarsaLambda,
    encoded_t: npt.NDArray[Any],
    a_t: IntArray,
    r_tp1: FloatArray,
    encoded_tp1: npt.NDArray[Any],
    a_tp1: IntArray,
    terminated: BoolArray,
    rows: IntArray,
) -> BoolArray:
    """TD error, traces and weight step of ``rows``, then divergence, records and decay."""
    rows = rows[~agent.diverged[rows]]
    newly = np.zeros(agent.n_runs, dtype=bool)
    if rows.size:
        lam, interval = _lambda(agent, rows, encoded_tp1, a_tp1)
        if isinstance(agent._values, SparseValues):
            step = (encoded_t, a_t, r_tp1, encoded_tp1, a_tp1, terminated)
            learned = agent._values.learn(
                rows, step, lam, interval, agent.gamma, agent.diverged, agent._record_mode
            )
            newly = learned.newly
            if learned.record.shape[0]:
                visited = a_t[:, None] * agent.num_features + encoded_t
                _record(agent, rows[~newly[rows]], learned, visited)
        else:
            newly = _learn_dense(agent, rows, encoded_t, a_t, r_tp1, encoded_tp1, a_tp1,
                                 terminated, lam, interval)  # fmt: skip
    _push(agent)
    return newly


def _learn_dense(
    agent: SarsaLambda,
    rows: IntArray,
    encoded_t: npt.NDArray[Any],
    a_t: IntArray,
    r_tp1: FloatArray,
    encoded_tp1: npt.NDArray[Any],
    a_tp1: IntArray,
    terminated: BoolArray,
    lam: FloatArray,
    interval: tuple[FloatArray, ...],
) -> BoolArray:
    """The step of dense features (numpy: one product per step, no per-call overhead)."""
    assert isinstance(agent._values, DenseValues)
    newly = np.zeros(agent.n_runs, dtype=bool)
    with np.errstate(over="ignore", invalid="ignore"):
        q_t = agent._values.q_all(encoded_t, rows)
        q_tp1 = agent._values.q_all(encoded_tp1, rows)
        delta = sarsa_td_error(
            q_t, a_t[rows], r_tp1[rows], np.where(terminated[rows], 0.0, agent.gamma),
            q_tp1, a_tp1[rows],
        )  # fmt: skip
        learned = agent._values.learn(rows, encoded_t, a_t, agent._values.step_size * delta)
        ok = ~diverged_rows(
            finite=[delta, q_t, q_tp1, learned.weights, *interval[1:]],
            upper=interval[:1],
        )
    if not ok.all():
        newly[rows[~ok]] = True
        agent.diverged |= newly
    agent._values.decay(rows, agent.gamma * lam)
    return newly


def _record(agent: SarsaLambda, rows: IntArray, learned: SparseLearned, visited: IntArray) -> None:
    """Tell per-weight estimators every weight that changed; run the change detectors on
    the weights ``visited`` (R, T) of (s_t, a_t) of the ``rows`` that did not diverge."""
    for b in distinct_bounds(agent._policy_bounds, agent._lambda_bounds):
        b.record(learned)
        fired = b.restart_on_change(rows, visited[rows])
        agent.restarts[fired] += 1


def _push(agent: SarsaLambda) -> None:
    """Every run's weight vector into the global-window estimators (zeros if diverged)."""
    if not isinstance(agent._values, DenseValues):
        return
    bounds = distinct_bounds(agent._policy_bounds, agent._lambda_bounds)
    if not bounds:
        return
    theta = agent.weights.reshape(agent.n_runs, -1)
    if agent.diverged.any():
        theta = np.where(agent.diverged[:, None], 0.0, theta)
    for b in bounds:
        b.push(theta)


def _lambda(
    agent: SarsaLambda, rows: IntArray, encoded_tp1: npt.NDArray[Any], a_tp1: IntArray
) -> tuple[FloatArray, tuple[FloatArray, ...]]:
    """lambda_t for the learning rows: fixed, or from the confidence of (s_{t+1}, a_{t+1});
    with the upper bound and centre (n,) it used (none for a fixed lambda)."""
    if not isinstance(agent.lam, ConfidenceLambda):
        return np.full(rows.size, agent.lam), ()
    assert agent._lambda_bounds is not None
    if agent.lam.rule == "history":  # the no-interval control
        short = agent._lambda_bounds.short(encoded_tp1, a_tp1, agent.lam.interval.min_history)
        lam_rows: FloatArray = np.where(short[rows], 1.0, 0.0)
        agent.lam_t[rows] = lam_rows
        return lam_rows, ()
    ucb_all, center_all = agent._lambda_bounds.chosen(encoded_tp1, a_tp1)
    ucb, center = ucb_all[rows], center_all[rows]
    agent._ucb_bar[rows], agent._center_bar[rows], lam = tuned_lambda(
        agent._ucb_bar[rows], agent._center_bar[rows], ucb, center, agent.lam.smoothing
    )
    agent.lam_t[rows] = lam
    return lam, (ucb, center)
