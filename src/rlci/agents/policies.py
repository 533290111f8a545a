"""Exploration policies of the paper's section 6.1: frozen settings plus a compiled rule each.

A policy object is plain data (its parameters, each with a documented default). The agent's
compiled step turns it into actions: every rule is a small numba function of one run's
action values ``values`` (A,) and that run's own uniforms ``u`` (k,), drawn from the run's
policy stream, so run ``r``'s choice depends only on run ``r``'s values and generator. The
number of uniforms ``k`` a policy consumes per step is fixed (``uniforms_per_step``), never
data dependent, which is what keeps each run's random stream independent of the other runs
in the batch.

Ties between equal action values (or equal bounds, e.g. several ``+inf`` bounds of
unvisited features) are broken uniformly at random: among the tied actions, the one with
the largest of ``A`` fresh uniforms is taken.

Optimistic initialisation is not a policy but an agent setting (``initial_value`` of
:class:`rlci.agents.SarsaLambda`), combined with :class:`Greedy` or :class:`EpsilonGreedy`.

Adding a policy:

1. a frozen dataclass with its parameters (validated in ``__post_init__``), the class
   attributes ``code`` (the next unused integer, a constant of
   :mod:`rlci.agents._policy_rules`), ``name`` (its name in experiment settings),
   ``needs_bounds`` (whether it acts on upper confidence bounds instead of Q) and
   ``step_cost`` (its relative cost per step, for ordering experiment jobs), and the
   methods ``uniforms_per_step(n_actions)`` and ``kernel_params()`` (its parameters as the
   float64 vector its rule reads); here, or in :mod:`rlci.agents._ucb` for a UCB policy;
2. its rule, ``@compiled(inline="always") def _name_rule(params, values, u) -> int``
   (:mod:`rlci._jit`), and one branch ``if code == NAME`` in :func:`select_action`
   (:mod:`rlci.agents._policy_rules`);
3. the class in :data:`POLICY_CLASSES`, which the agent, its file format and the
   experiments read (a setting's ``policy`` is the class's ``name``, its parameters the
   class's fields);
4. the export in ``rlci.agents`` and a frequency test in ``tests/agents/test_policies.py``.

A policy with ``needs_bounds`` carries :class:`rlci.stats.IntervalSettings` as its
``interval`` (the fields of :class:`BootstrapUCB` or :class:`NormalUCB`, validated there),
and the agent builds its estimator from them; any other policy acts on Q.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, TypeAlias

import numpy as np

from rlci._typing import FloatArray, IntArray
from rlci._validation import check_probability, check_real
from rlci.agents._policy_rules import (
    EPSILON_GREEDY,
    GREEDY,
    SOFTMAX,
    UNIFORM,
    argmax_random_ties_row,
    select_action,
    select_rows,
)
from rlci.agents._policy_rules import rule_params as _params
from rlci.agents._ucb import (
    UCB_CLASSES,
    BootstrapUCB,
    NormalUCB,
    RestartOnChange,
    UCBPolicy,
    ucb_policy,
)

__all__ = [
    "POLICY_CLASSES",
    "UCB_CLASSES",
    "BootstrapUCB",
    "EpsilonGreedy",
    "Greedy",
    "NormalUCB",
    "Policy",
    "RestartOnChange",
    "Softmax",
    "UCBPolicy",
    "Uniform",
    "argmax_random_ties_row",
    "select_action",
    "ucb_policy",
]


@dataclass(frozen=True)
class Greedy:
    """Greedy with respect to Q (ties at random); with ``initial_value`` > 0, the paper's
    optimistic-initialisation baseline (section 6.1)."""

    name: ClassVar[str] = "greedy"
    code: ClassVar[int] = GREEDY
    needs_bounds: ClassVar[bool] = False
    step_cost: ClassVar[float] = 1.0

    def uniforms_per_step(self, n_actions: int) -> int:
        """One uniform per action, for tie-breaking."""
        return n_actions

    def kernel_params(self) -> FloatArray:
        """No parameters."""
        return _params()


@dataclass(frozen=True)
class EpsilonGreedy:
    """epsilon-greedy (section 6.1): the greedy action with probability 1 - epsilon, a
    uniformly random action otherwise (which may be the greedy one).

    Parameters
    ----------
    epsilon : float, default 0.1
        Exploration probability, in [0, 1].
    """

    epsilon: float = 0.1
    name: ClassVar[str] = "epsilon_greedy"
    code: ClassVar[int] = EPSILON_GREEDY
    needs_bounds: ClassVar[bool] = False
    step_cost: ClassVar[float] = 1.0

    def __post_init__(self) -> None:
        check_probability(self.epsilon, "epsilon")

    def uniforms_per_step(self, n_actions: int) -> int:
        """u[0] decides exploration, u[1] picks the random action, A more break ties."""
        return 2 + n_actions

    def kernel_params(self) -> FloatArray:
        """(epsilon,)."""
        return _params(self.epsilon)


@dataclass(frozen=True)
class Softmax:
    """Boltzmann (softmax) exploration (section 6.1): P(a | s) proportional to
    exp(Q(s, a) / temperature) (Sutton and Barto 2018, eq. 13.2 with preferences Q / tau).

    Parameters
    ----------
    temperature : float, default 1.0
        tau > 0, in the units of Q (so it needs the reward range, as the paper remarks in
        section 5); small tau is nearly greedy, large tau nearly uniform.
    """

    temperature: float = 1.0
    name: ClassVar[str] = "softmax"
    code: ClassVar[int] = SOFTMAX
    needs_bounds: ClassVar[bool] = False
    step_cost: ClassVar[float] = 1.0

    def __post_init__(self) -> None:
        check_real(self.temperature, "temperature", low=0.0, low_open=True)

    def uniforms_per_step(self, n_actions: int) -> int:
        """One uniform for the inverse-CDF draw."""
        return 1

    def kernel_params(self) -> FloatArray:
        """(temperature,)."""
        return _params(self.temperature)


@dataclass(frozen=True)
class Uniform:
    """The uniformly random policy (a fixed policy: for evaluating Q^pi, e.g. the coverage
    study's real Sarsa traces)."""

    name: ClassVar[str] = "uniform"
    code: ClassVar[int] = UNIFORM
    needs_bounds: ClassVar[bool] = False
    step_cost: ClassVar[float] = 1.0

    def uniforms_per_step(self, n_actions: int) -> int:
        """One uniform for the action."""
        return 1

    def kernel_params(self) -> FloatArray:
        """No parameters."""
        return _params()


Policy: TypeAlias = Greedy | EpsilonGreedy | Softmax | Uniform | BootstrapUCB | NormalUCB
"""Any exploration policy the agent accepts."""

POLICY_CLASSES: tuple[type[Policy], ...] = (Greedy, EpsilonGreedy, Softmax, Uniform, *UCB_CLASSES)
"""Every policy class, in the order of their codes."""


def uniforms_per_step(policy: Policy, n_actions: int) -> int:
    """How many uniforms per run one action choice consumes (fixed for a policy)."""
    return policy.uniforms_per_step(n_actions)


def select_actions(policy: Policy, values: FloatArray, u: FloatArray) -> IntArray:
    """Actions (R,) of ``policy`` given per-run action values (R, A) and uniforms (R, k).

    ``values`` are Q for the value-based policies and the upper bounds for the UCB ones.
    """
    values = np.ascontiguousarray(values, dtype=np.float64)
    u = np.ascontiguousarray(u, dtype=np.float64)
    return select_rows(policy.code, policy.kernel_params(), values, u)


def argmax_random_ties(values: FloatArray, u: FloatArray) -> IntArray:
    """argmax over the last axis of (n, A) values, ties broken by the largest of ``u``."""
    return select_rows(
        GREEDY,
        _params(),
        np.ascontiguousarray(values, dtype=np.float64),
        np.ascontiguousarray(u, dtype=np.float64),
    )
