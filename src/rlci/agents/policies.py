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

Adding a policy (everything is in this module, plus its export and its tests):

1. a frozen dataclass with its parameters (validated in ``__post_init__``), the class
   attributes ``code`` (the next unused integer) and ``needs_bounds`` (whether it acts on
   upper confidence bounds instead of Q), and the methods ``uniforms_per_step(n_actions)``
   and ``kernel_params()`` (its parameters as the float64 vector its rule reads);
2. its rule, ``@compiled def _name_rule(params, values, u) -> int`` (:mod:`rlci._jit`);
3. a module constant for its code, one branch ``if code == NAME`` in
   :func:`select_action`, and the class in :data:`POLICY_CLASSES` (which the agent, its file
   format and the experiments read);
4. the export in ``rlci.agents`` and a frequency test in ``tests/agents/test_policies.py``.

A policy with ``needs_bounds`` gets the bounds of the UCB settings it carries (the fields
of :class:`BootstrapUCB` or :class:`NormalUCB`); any other policy acts on Q.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal, TypeAlias

import numpy as np

from rlci._jit import compiled
from rlci._typing import FloatArray, IntArray
from rlci._validation import check_choice, check_int, check_probability, check_real, is_real, show

__all__ = [
    "POLICY_CLASSES",
    "BootstrapUCB",
    "EpsilonGreedy",
    "Greedy",
    "NormalUCB",
    "Policy",
    "RestartOnChange",
    "Softmax",
    "Uniform",
]

BootstrapMethod: TypeAlias = Literal["basic", "percentile", "studentized"]

# The policies' codes, as module constants: compiled rules can read these, not class attributes.
GREEDY, EPSILON_GREEDY, SOFTMAX, UNIFORM, BOOTSTRAP_UCB, NORMAL_UCB = range(6)


@dataclass(frozen=True)
class Greedy:
    """Greedy with respect to Q (ties at random); with ``initial_value`` > 0, the paper's
    optimistic-initialisation baseline (section 6.1)."""

    code: ClassVar[int] = GREEDY
    needs_bounds: ClassVar[bool] = False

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
    code: ClassVar[int] = EPSILON_GREEDY
    needs_bounds: ClassVar[bool] = False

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
    code: ClassVar[int] = SOFTMAX
    needs_bounds: ClassVar[bool] = False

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

    code: ClassVar[int] = UNIFORM
    needs_bounds: ClassVar[bool] = False

    def uniforms_per_step(self, n_actions: int) -> int:
        """One uniform for the action."""
        return 1

    def kernel_params(self) -> FloatArray:
        """No parameters."""
        return _params()


@dataclass(frozen=True)
class RestartOnChange:
    """Notice that the world changed and explore again: a change detector and a restart rule.

    Beyond the paper (section 5: a tracking agent must "notice" that its predictions are
    incorrect), after the bandit algorithms that detect abrupt change and restart their
    statistics (CUSUM-UCB, Liu, Lee & Shroff 2018; M-UCB, Cao, Wen, Kveton & Xie 2019).

    Detector. After each learning step, the history of every weight of the pair the agent
    just used, (s_t, a_t), that holds at least ``min_history`` values is tested with
    :func:`rlci.stats.level_shift_test` (``recent`` last values against the forecast of
    the older ones, one-sided: the values fell): the weights the agent relies on, tested
    when they get a new value. Each test's false-alarm rate on a stationary window is
    ``alpha``; the agent tests up to T windows a step, so a run's false alarms per step are
    at most ``T alpha``, in practice far fewer (the windows of one pair move together).

    Why a fall. A greedy-on-bound agent is misled when the values of the way it takes fall
    (their windows still hold the old, higher values, so its bound stays high); a rise
    needs no detector, the agent already goes there more.

    Restart rule. When one of a run's tests fires, every history of that run is emptied
    (the weights keep their values): every weight is again "unvisited" (see ``unvisited``
    of the policy) until it has ``min_history`` new values, so the agent explores again,
    as at its start, but from what it has learned. As in M-UCB the restart is global: an
    abandoned alternative's stale interval never changes unless it is forgotten too. An
    emptied history is tested again once it holds ``min_history`` values.

    Parameters
    ----------
    alpha : float in (0, 0.5), default 1e-4
        False-alarm rate of one test of a stationary window.
    recent : int, default 5
        Values at the end of a window that are tested against the rest.
    min_history : int, default 30
        Fewest values a window needs to be tested (its reference is ``min_history -
        recent`` values; at least ``recent + 5``).
    """

    alpha: float = 1e-4
    recent: int = 5
    min_history: int = 30

    def __post_init__(self) -> None:
        check_real(self.alpha, "alpha", low=0.0, high=0.5, low_open=True, high_open=True)
        check_int(self.recent, "recent", minimum=1)
        check_int(self.min_history, "min_history", minimum=self.recent + 5)


@dataclass(frozen=True)
class _UCBBase:
    """Shared fields of the upper-confidence policies (section 4.2 and 6.1)."""

    window: int = 100
    """w: the last w values each weight took when it changed (section 4.2)."""
    alpha: float = 0.05
    """Two-sided level: the bound is ``high`` of a 1 - alpha interval (Algorithm 1)."""
    min_history: int = 10
    """Fewest recorded changes (pushes, for dense features) for a computed bound (>= 2;
    with the paper's l = 5 at w = 100, two blocks)."""
    unvisited: float | Literal["inf", "value"] = "inf"
    """Half-width of the interval of a weight with less history, around its current value:
    "inf" (a +inf bound: an untried feature is maximally uncertain, so greedy-on-bound tries
    it; ties among infinite bounds are broken at random), "value" (no bonus) or c >= 0."""
    history: Literal["changes", "visits"] = "visits"
    """Which values of a weight enter its history (tile coding, section 4.2). "visits"
    (default): only the updates of steps on which the weight's feature is active in
    (s_t, a_t), one sample per visit, so a window of w spans the last w uses of the
    feature. "changes", the literal reading of "the last w samples of theta(i) where
    theta(i) changed": every update that moves the weight, including those its decaying
    trace causes on later steps (with lambda = 0.9 one visit moves a weight about 40 times,
    so a window of 100 spans one to three visits and the intervals are narrow).

    Why "visits" is the default, from the text: section 4.2 states its problem in terms of
    features that are active ("features active on time step t may have never been active
    before"), so a history counts the steps a feature is used; at lambda = 0 (no traces)
    the two readings coincide; and under "visits" a window of w means the last w uses of
    a feature whatever lambda, gamma and the episode length, while under "changes" the
    time a window spans shrinks as gamma * lambda grows, which makes tuning lambda by
    confidence (section 6.2) circular: lambda would set the width that sets lambda.
    Dense features (section 4.1) push whole weight vectors and ignore this field."""
    restart: RestartOnChange | None = None
    """A change detector and restart rule (:class:`RestartOnChange`; tile coding only):
    None (default, the paper's policy) never forgets a history."""

    needs_bounds: ClassVar[bool] = True

    def uniforms_per_step(self, n_actions: int) -> int:
        """Greedy on the bounds: one uniform per action, for tie-breaking."""
        return n_actions

    def kernel_params(self) -> FloatArray:
        """No parameters: the rule is greedy on the bounds it is given."""
        return _params()

    def _check(self) -> None:
        check_int(self.window, "window", minimum=2)
        check_probability(self.alpha, "alpha", open_ends=True)
        check_int(self.min_history, "min_history", minimum=2)
        if self.min_history > self.window:
            raise ValueError(
                f"min_history must be <= window ({self.window}); got {self.min_history!r}"
            )
        v = self.unvisited
        if isinstance(v, str):
            check_choice(v, "unvisited", ("inf", "value"))
        elif not is_real(v):
            raise TypeError(f"unvisited must be 'inf', 'value' or a float >= 0; got {show(v)}")
        else:
            check_real(v, "unvisited", low=0.0)
        check_choice(self.history, "history", ("changes", "visits"))
        if self.restart is not None:
            if not isinstance(self.restart, RestartOnChange):
                raise TypeError(
                    f"restart must be None or a RestartOnChange; got {show(self.restart)}"
                )
            if self.restart.min_history > self.window:
                raise ValueError(
                    f"restart.min_history must be <= window ({self.window}); "
                    f"got {self.restart.min_history!r}"
                )


@dataclass(frozen=True)
class BootstrapUCB(_UCBBase):
    """Greedy with respect to the bootstrap upper confidence bound (the paper's policy).

    ucb(s, a) = sum_i ucb_i phi_i(s, a) (section 4.2), ``ucb_i`` the ``high`` of the moving
    block bootstrap interval (Algorithm 1, :func:`rlci.stats.bootstrap_interval`) over the last
    ``window`` values weight ``i`` took when it changed; for dense features the window of
    Q values of the last ``window`` weight vectors (section 4.1).

    Parameters
    ----------
    window : int, default 100
    alpha : float, default 0.05
    block_length : int or "auto" or None, default None
        None: the paper's rule round(w^(1/3)) (5 for w = 100); "auto": Politis-White.
    n_resamples : int or None, default 1000
        B of Algorithm 1. None: the ideal bootstrap (B -> infinity) by a saddlepoint
        approximation, with no resampling (see :func:`rlci.stats.bootstrap_interval`);
        methods "basic" and "percentile".
    method : {"basic", "percentile", "studentized"}, default "basic"
        "basic" is the paper's interval.
    min_history : int, default 10
        Changes a weight needs before its bound is computed.
    unvisited : "inf", "value" or float >= 0, default "inf"
        The interval half-width of a weight with less history (see the attribute).
    history : {"visits", "changes"}, default "visits"
        Which updates of a weight enter its history (see the attribute).
    restart : RestartOnChange or None, default None
        Forget the run's histories when the values it relies on fall (see
        :class:`RestartOnChange`); None is the paper's policy.
    precision : {"float64", "float32"}, default "float64"
        Arithmetic of the bootstrap's resampling products (tile coding only; see
        :class:`rlci.stats.SparseWeightEstimator`): "float32" is faster, each per-weight
        bound within 1e-5 of its interval's width of the exact one, but trajectories are no longer
        identical to "float64" for the same seed. Needs method "basic" or "percentile"
        and a fixed block-length rule.
    """

    block_length: int | Literal["auto"] | None = None
    n_resamples: int | None = 1000
    method: BootstrapMethod = "basic"
    precision: Literal["float64", "float32"] = "float64"
    code: ClassVar[int] = BOOTSTRAP_UCB

    def __post_init__(self) -> None:
        self._check()
        if self.n_resamples is not None:
            check_int(self.n_resamples, "n_resamples", minimum=1)
        elif self.method == "studentized":
            raise ValueError(
                "method='studentized' has no ideal form (n_resamples=None); use a number of "
                "resamples or method 'basic' or 'percentile'"
            )
        check_choice(self.method, "method", ("basic", "percentile", "studentized"))
        bl = self.block_length
        if bl is not None and bl != "auto":
            check_int(bl, "block_length", minimum=1)
            if int(bl) > self.min_history:
                raise ValueError(
                    f"block_length must be <= min_history ({self.min_history}: "
                    f"every bootstrapped history has that many values); got {bl!r}"
                )
        check_choice(self.precision, "precision", ("float64", "float32"))
        if self.precision == "float32" and self.n_resamples is None:
            raise ValueError(
                "precision='float32' applies to the resampling products; the ideal bootstrap "
                "(n_resamples=None) has none"
            )
        if self.precision == "float32" and (self.method == "studentized" or bl == "auto"):
            raise ValueError(
                f"precision='float32' needs method 'basic' or 'percentile' and a "
                f"fixed block length; got method={self.method!r}, "
                f"block_length={bl!r}"
            )


@dataclass(frozen=True)
class NormalUCB(_UCBBase):
    """Greedy with respect to the normal-interval upper bound (the paper's comparison):
    ucb_i = mean + z_{1-alpha/2} s / sqrt(n) over the same per-weight windows as
    :class:`BootstrapUCB`, summed over the active features.

    Parameters
    ----------
    window : int, default 100
    alpha : float, default 0.05
    min_history, unvisited, history, restart :
        As :class:`BootstrapUCB`.
    """

    code: ClassVar[int] = NORMAL_UCB

    def __post_init__(self) -> None:
        self._check()


Policy: TypeAlias = Greedy | EpsilonGreedy | Softmax | Uniform | BootstrapUCB | NormalUCB
"""Any exploration policy the agent accepts."""

UCBPolicy: TypeAlias = BootstrapUCB | NormalUCB


POLICY_CLASSES: tuple[type, ...] = (
    Greedy,
    EpsilonGreedy,
    Softmax,
    Uniform,
    BootstrapUCB,
    NormalUCB,
)
"""Every policy class, in the order of their codes."""


def _params(*values: float) -> FloatArray:
    """A rule's parameters as a float64 vector (at least one entry: numba's typing)."""
    return np.array(values or (0.0,), dtype=np.float64)


def uniforms_per_step(policy: Policy, n_actions: int) -> int:
    """How many uniforms per run one action choice consumes (fixed for a policy)."""
    return policy.uniforms_per_step(n_actions)


@compiled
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


@compiled
def _greedy_rule(params: FloatArray, values: FloatArray, u: FloatArray) -> int:
    """Greedy (also the UCB policies, on their bounds)."""
    return argmax_random_ties_row(values, u)


@compiled
def _epsilon_greedy_rule(params: FloatArray, values: FloatArray, u: FloatArray) -> int:
    """u[0] < epsilon explores with the action of u[1]; else greedy with ties from u[2:]."""
    n_actions = values.shape[0]
    if u[0] < params[0]:
        return min(int(u[1] * n_actions), n_actions - 1)
    return argmax_random_ties_row(values, u[2:])


@compiled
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


@compiled
def _uniform_rule(params: FloatArray, values: FloatArray, u: FloatArray) -> int:
    """A uniformly random action from u[0]."""
    n_actions = values.shape[0]
    return min(int(u[0] * n_actions), n_actions - 1)


@compiled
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
def _select_rows(code: int, params: FloatArray, values: FloatArray, u: FloatArray) -> IntArray:
    """:func:`select_action` for every row of values (n, A) and uniforms (n, k)."""
    actions = np.empty(values.shape[0], dtype=np.intp)
    for r in range(values.shape[0]):
        actions[r] = select_action(code, params, values[r], u[r])
    return actions


def select_actions(policy: Policy, values: FloatArray, u: FloatArray) -> IntArray:
    """Actions (R,) of ``policy`` given per-run action values (R, A) and uniforms (R, k).

    ``values`` are Q for the value-based policies and the upper bounds for the UCB ones.
    """
    values = np.ascontiguousarray(values, dtype=np.float64)
    u = np.ascontiguousarray(u, dtype=np.float64)
    return _select_rows(policy.code, policy.kernel_params(), values, u)


def argmax_random_ties(values: FloatArray, u: FloatArray) -> IntArray:
    """argmax over the last axis of (n, A) values, ties broken by the largest of ``u``."""
    return _select_rows(
        GREEDY,
        _params(),
        np.ascontiguousarray(values, dtype=np.float64),
        np.ascontiguousarray(u, dtype=np.float64),
    )
