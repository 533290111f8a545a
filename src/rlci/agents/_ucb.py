"""The upper-confidence policies of section 6.1 and their restart rule.

:class:`BootstrapUCB` (the paper's policy) and :class:`NormalUCB` (its comparison) act
greedily on upper confidence bounds; each carries its validated
:class:`rlci.stats.IntervalSettings` as ``interval``, from which the agent builds the
estimator of section 4.1 or 4.2. Their fields are those of the saved-agent files
(:mod:`rlci.agents.persistence`); :class:`RestartOnChange` adds a change detector.
"""

from __future__ import annotations

from dataclasses import InitVar, dataclass, field
from typing import ClassVar, Literal, TypeAlias

from rlci._typing import FloatArray
from rlci._validation import DEFAULT_ALPHA, check_choice, check_int, check_real, show
from rlci.agents._policy_rules import BOOTSTRAP_UCB, NORMAL_UCB, rule_params
from rlci.stats import (
    BOOTSTRAP_METHODS,
    PAPER_METHOD,
    BootstrapMethod,
    IntervalSettings,
    OnlineMethod,
)

__all__ = ["BootstrapUCB", "NormalUCB", "RestartOnChange", "UCBPolicy", "ucb_policy"]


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
    alpha: float = DEFAULT_ALPHA
    """Two-sided level: the bound is ``high`` of a 1 - alpha interval (Algorithm 1), in
    (0, 0.5]; or give ``confidence_level`` (keyword only) instead, alpha = 1 - it."""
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
    confidence_level: InitVar[float | None] = field(default=None, kw_only=True)
    """Instead of ``alpha``: 1 - alpha, in [0.5, 1) (not a field: ``alpha`` is stored)."""

    needs_bounds: ClassVar[bool] = True
    step_cost: ClassVar[float] = 4.0

    @property
    def interval(self) -> IntervalSettings:
        """The policy's interval settings, validated (what its estimator is built from)."""
        interval: IntervalSettings = self.__dict__["_interval"]
        return interval

    def uniforms_per_step(self, n_actions: int) -> int:
        """Greedy on the bounds: one uniform per action, for tie-breaking."""
        return n_actions

    def kernel_params(self) -> FloatArray:
        """No parameters: the rule is greedy on the bounds it is given."""
        return rule_params()

    def _carry(self, interval: IntervalSettings) -> None:
        """Keep the validated ``interval`` (its alpha as the policy's) and check the restart
        rule against its window."""
        object.__setattr__(self, "alpha", interval.alpha)
        object.__setattr__(self, "_interval", interval)
        if self.restart is not None:
            if not isinstance(self.restart, RestartOnChange):
                raise TypeError(
                    f"restart must be None or a RestartOnChange; got {show(self.restart)}"
                )
            if self.restart.min_history > interval.window:
                raise ValueError(
                    f"restart.min_history must be <= window ({interval.window}); "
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
        1 - confidence level, two-sided, in (0, 0.5].
    confidence_level : float, optional (keyword only)
        Instead of ``alpha``: alpha = 1 - confidence_level (see
        :class:`rlci.stats.IntervalSettings`).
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

    Attributes
    ----------
    interval : IntervalSettings
        The validated interval settings (every check of the fields above is there).
    """

    block_length: int | Literal["auto"] | None = None
    n_resamples: int | None = 1000
    method: BootstrapMethod = PAPER_METHOD
    precision: Literal["float64", "float32"] = "float64"
    name: ClassVar[str] = "bootstrap_ucb"
    code: ClassVar[int] = BOOTSTRAP_UCB
    step_cost: ClassVar[float] = 20.0

    def __post_init__(self, confidence_level: float | None) -> None:
        check_choice(self.method, "method", BOOTSTRAP_METHODS)  # not "normal": NormalUCB's
        self._carry(
            IntervalSettings(
                method=self.method, window=self.window, n_resamples=self.n_resamples,
                block_length=self.block_length, min_history=self.min_history,
                unvisited=self.unvisited, history=self.history, alpha=self.alpha,
                confidence_level=confidence_level, precision=self.precision,
            )
        )  # fmt: skip

    @classmethod
    def from_settings(
        cls, interval: IntervalSettings, restart: RestartOnChange | None = None
    ) -> BootstrapUCB:
        """The policy of the bootstrap ``interval`` settings (and ``restart`` rule)."""
        if not interval.record.bootstrap:
            raise ValueError(f"BootstrapUCB needs a bootstrap method; got {interval.method!r}")
        return cls(
            window=interval.window, alpha=interval.alpha, min_history=interval.min_history,
            unvisited=interval.unvisited, history=interval.history, restart=restart,
            block_length=interval.block_length, n_resamples=interval.n_resamples,
            method=interval.method,  # type: ignore[arg-type]
            precision=interval.precision,
        )  # fmt: skip


@dataclass(frozen=True)
class NormalUCB(_UCBBase):
    """Greedy with respect to the normal-interval upper bound (the paper's comparison):
    ucb_i = mean + z_{1-alpha/2} s / sqrt(n) over the same per-weight windows as
    :class:`BootstrapUCB`, summed over the active features.

    Parameters
    ----------
    window : int, default 100
    alpha : float, default 0.05
    min_history, unvisited, history, restart, confidence_level :
        As :class:`BootstrapUCB`.

    Attributes
    ----------
    interval : IntervalSettings
        The validated interval settings (method "normal").
    """

    name: ClassVar[str] = "normal_ucb"
    code: ClassVar[int] = NORMAL_UCB
    method: ClassVar[OnlineMethod] = "normal"

    def __post_init__(self, confidence_level: float | None) -> None:
        self._carry(
            IntervalSettings(
                method=self.method, window=self.window, min_history=self.min_history,
                unvisited=self.unvisited, history=self.history, alpha=self.alpha,
                confidence_level=confidence_level,
            )
        )  # fmt: skip

    @classmethod
    def from_settings(
        cls, interval: IntervalSettings, restart: RestartOnChange | None = None
    ) -> NormalUCB:
        """The policy of the normal ``interval`` settings (and ``restart`` rule)."""
        if interval.method != cls.method:
            raise ValueError(f"NormalUCB needs method {cls.method!r}; got {interval.method!r}")
        return cls(
            window=interval.window, alpha=interval.alpha, min_history=interval.min_history,
            unvisited=interval.unvisited, history=interval.history, restart=restart,
        )  # fmt: skip


UCBPolicy: TypeAlias = BootstrapUCB | NormalUCB
"""A policy greedy on upper confidence bounds."""

UCB_CLASSES: tuple[type[BootstrapUCB] | type[NormalUCB], ...] = (BootstrapUCB, NormalUCB)
"""The UCB policy classes."""


def ucb_policy(interval: IntervalSettings, restart: RestartOnChange | None = None) -> UCBPolicy:
    """The UCB policy of ``interval`` settings: :class:`BootstrapUCB` for a bootstrap method,
    :class:`NormalUCB` for "normal"."""
    if not isinstance(interval, IntervalSettings):
        raise TypeError(f"interval must be an IntervalSettings; got {show(interval)}")
    if interval.record.bootstrap:
        return BootstrapUCB.from_settings(interval, restart)
    return NormalUCB.from_settings(interval, restart)
