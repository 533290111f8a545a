"""The compiled action rules of the exploration policies (:mod:`rlci.agents.policies`).

Every rule is a small numba function of one run's action values ``values`` (A,) and that
run's own uniforms ``u`` (k,); :func:`select_action` dispatches on a policy's ``code``,
the module constants below (compiled code reads these, not class attributes).
"""

from __future__ import annotations

import numpy as np

from rlci._jit import compiled
from rlci._typing import FloatArray, IntArray

GREEDY, EPSILON_GREEDY, SOFTMAX, UNIFORM, BOOTSTRAP_UCB, NORMAL_UCB = range(6)
"""The policies' codes, in the order of :data:`rlci.agents.policies.POLICY_CLASSES`."""


def rule_params(*values: float) -> FloatArray:
    """A rule's parameters as a float64 vector (at least one entry: numba's typing)."""
    return np.array(values or (0.0,), dtype=np.float64)


@compiled(inline="always")
def argmax_random_ties_row(values: FloatArray, u: FloatArray) -> int:
    """argmax of one run's values (A,), ties broken by the largest of the uniforms ``u``.

    As numpy's ``argmax(where(values == max, u, -1))``: a NaN value makes the maximum NaN,
    no entry equals it, and the first action is taken.
    """
    best = -np.inf
    for value in values:
        if np.isnan(value):
            best = value
            break
        best = max(best, value)
    choice, top = 0, -1.0
    for a in range(values.shape[0]):
        key = u[a] if values[a] == best else -1.0
        if key > top:
            choice, top = a, key
    return choice


@compiled(inline="always")
def _greedy_rule(params: FloatArray, values: FloatArray, u: FloatArray) -> int:
    """Greedy (also the UCB policies, on their bounds)."""
    return argmax_random_ties_row(values, u)


@compiled(inline="always")
def _epsilon_greedy_rule(params: FloatArray, values: FloatArray, u: FloatArray) -> int:
    """u[0] < epsilon explores with the action of u[1]; else greedy with ties from u[2:]."""
    n_actions = values.shape[0]
    if u[0] < params[0]:
        return min(int(u[1] * n_actions), n_actions - 1)
    return argmax_random_ties_row(values, u[2:])


@compiled(inline="always")
def _softmax_rule(params: FloatArray, values: FloatArray, u: FloatArray) -> int:
    """Inverse-CDF sample of exp((q - max q) / tau), normalised (no overflow)."""
    n_actions = values.shape[0]
    top = values.max()
    cdf = np.empty(n_actions)
    total = 0.0
    for a in range(n_actions):
        total += np.exp((values[a] - top) / params[0])
        cdf[a] = total
    threshold = u[0] * total
    below = 0
    for a in range(n_actions):
        if cdf[a] <= threshold:
            below += 1
    return min(below, n_actions - 1)


@compiled(inline="always")
def _uniform_rule(params: FloatArray, values: FloatArray, u: FloatArray) -> int:
    """A uniformly random action from u[0]."""
    n_actions = values.shape[0]
    return min(int(u[0] * n_actions), n_actions - 1)


@compiled(inline="always")
def select_action(code: int, params: FloatArray, values: FloatArray, u: FloatArray) -> int:
    """The action of the policy of ``code`` given one run's values (A,) and uniforms (k,)."""
    if code == EPSILON_GREEDY:
        return _epsilon_greedy_rule(params, values, u)
    if code == SOFTMAX:
        return _softmax_rule(params, values, u)
    if code == UNIFORM:
        return _uniform_rule(params, values, u)
    return _greedy_rule(params, values, u)  # Greedy and the UCB policies


@compiled
def select_rows(code: int, params: FloatArray, values: FloatArray, u: FloatArray) -> IntArray:
    """:func:`select_action` for every row of values (n, A) and uniforms (n, k)."""
    actions = np.empty(values.shape[0], dtype=np.intp)
    for r in range(values.shape[0]):
        actions[r] = select_action(code, params, values[r], u[r])
    return actions
