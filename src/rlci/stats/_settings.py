"""The settings of an online interval, validated once: :class:`IntervalSettings`.

One frozen value holds what the online estimators (sections 4.1 and 4.2), the UCB policies
and confidence-tuned lambda (section 6) need to know about an interval: its method, window,
resamples, block-length rule, short-history rule and level. Every check of those settings
is made once, when one is built (:meth:`IntervalSettings._validate`); the estimators and the
agent pass the value on unchanged.

The level is stored as ``alpha`` (two-sided: alpha/2 in each tail, Algorithm 1), the number
the engine computes with; ``confidence_level`` (scipy's convention) is accepted instead and
shown as a property.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, TypeAlias

from rlci._validation import (
    check_choice,
    check_int,
    check_level,
    check_real,
    is_real,
    one_minus,
    show,
)
from rlci.stats._args import block_rule_iv, resamples_or_ideal_iv
from rlci.stats._methods import (
    IDEAL_METHODS,
    INTERVAL_METHODS,
    ONLINE_METHODS,
    PAPER_METHOD,
    IntervalMethod,
    OnlineMethod,
    interval_method,
)

__all__ = ["IntervalSettings"]

BlockRule: TypeAlias = "int | Literal['auto'] | None"
Unvisited: TypeAlias = "float | Literal['inf', 'value']"


def _unvisited_iv(unvisited: object) -> float | Literal["inf", "value"]:
    """ "inf", "value" or a float c >= 0 (+inf allowed: it is "inf")."""
    message = f"unvisited must be 'inf', 'value' or a float >= 0; got {show(unvisited)}"
    if isinstance(unvisited, str):
        if unvisited not in ("inf", "value"):
            raise ValueError(message)
        return "inf" if unvisited == "inf" else "value"
    if not is_real(unvisited):
        raise TypeError(message)
    try:
        return check_real(unvisited, "unvisited", low=0.0, finite=False)
    except ValueError:
        raise ValueError(message) from None


def _block_length_iv(block_length: object, min_history: int) -> BlockRule:
    """None (the paper's rule), "auto", or an integer in [1, min_history // 2]: every
    bootstrapped history has at least min_history values, and a resample needs two blocks."""
    rule = block_rule_iv(block_length)
    if isinstance(rule, int) and not 1 <= rule <= min_history // 2:
        raise ValueError(
            f"block_length must be None, 'auto' or an integer in [1, min_history // 2 = "
            f"{min_history // 2}] (every bootstrapped history has at least min_history="
            f"{min_history} values, and a resample needs at least two blocks); got "
            f"{show(block_length)}"
        )
    return rule


def _precision_iv(precision: object, record: IntervalMethod, settings: IntervalSettings) -> str:
    """ "float64", or "float32" where resampling products exist and the fused path runs."""
    chosen = check_choice(precision, "precision", ("float64", "float32"))
    if chosen == "float32" and settings.n_resamples is None:
        raise ValueError(
            "precision='float32' applies to the resampling products; the ideal bootstrap "
            "(n_resamples=None) has none"
        )
    if chosen == "float32" and (not record.ideal or settings.block_length == "auto"):
        raise ValueError(
            f"precision='float32' needs method {' or '.join(map(repr, IDEAL_METHODS))} (whose "
            f"endpoints are two resample-mean quantiles) and a fixed block-length rule; got "
            f"method={settings.method!r}, block_length={settings.block_length!r}"
        )
    return chosen


@dataclass(frozen=True, init=False)
class IntervalSettings:
    """The settings of an online interval (sections 4 and 6.1), validated once.

    Taken by :class:`rlci.stats.SparseWeightEstimator`,
    :class:`rlci.stats.GlobalWindowEstimator` and :class:`rlci.stats.ValueTrace`, carried
    by the UCB policies (``policy.interval``) and, through them, by confidence-tuned
    lambda. All arguments are keywords.

    Parameters
    ----------
    method : {"basic", "percentile", "studentized", "normal"}, default "basic"
        One of :data:`rlci.stats.ONLINE_METHODS`; "basic" is the paper's interval
        (Algorithm 1), "normal" the iid normal interval of its comparison.
    window : int, default 100
        w >= 2: the last w values an interval is computed from (section 4).
    n_resamples : int or None, default 1000
        B of Algorithm 1, at least :func:`rlci.stats.min_resamples` (alpha) for a
        bootstrap method. None: the ideal bootstrap (B -> infinity, methods with an ideal
        form, see :func:`rlci.stats.bootstrap_interval`). Not used by "normal".
    block_length : int, "auto" or None, default None
        None: the paper's rule round(n^(1/3)) for each history's length n; an int in
        [1, min_history // 2]; "auto": Politis-White per window.
    min_history : int, default 10
        Fewest values for a computed interval, in [2, window] (two blocks of the paper's
        l = 5 at w = 100).
    unvisited : "inf", "value" or float >= 0, default "inf"
        Half-width of the interval around the current value while a history is shorter:
        "inf" (maximally uncertain, so greedy-on-bound tries it), "value" (zero) or c.
    history : {"visits", "changes"}, default "visits"
        Which updates of a tile-coding weight enter its history (see
        :class:`rlci.agents.BootstrapUCB`); the estimators themselves record what they
        are given.
    alpha : float, default 0.05
        1 - confidence level, two-sided (alpha/2 in each tail), in (0, 0.5].
    confidence_level : float, optional
        Instead of ``alpha`` (give one of them): c in [0.5, 1) is alpha = 1 - c, in decimal
        arithmetic on c as written, so ``confidence_level=0.95`` is exactly ``alpha=0.05``.
    precision : {"float64", "float32"}, default "float64"
        Arithmetic of the tile-coding estimator's resampling products (see
        :class:`rlci.stats.SparseWeightEstimator`); "float32" needs resamples, a method
        with an ideal form and a fixed block-length rule.

    Raises
    ------
    ValueError, TypeError
        Any setting out of range or of the wrong type, naming it and showing its value.

    Examples
    --------
    >>> from rlci.stats import IntervalSettings
    >>> s = IntervalSettings(window=50, confidence_level=0.9)
    >>> s.alpha, s.confidence_level
    (0.1, 0.9)
    >>> s == IntervalSettings(window=50, alpha=0.1)
    True
    """

    method: OnlineMethod
    window: int
    n_resamples: int | None
    block_length: int | Literal["auto"] | None
    min_history: int
    unvisited: float | Literal["inf", "value"]
    history: Literal["changes", "visits"]
    alpha: float
    precision: Literal["float64", "float32"]

    def __init__(
        self,
        *,
        method: OnlineMethod = PAPER_METHOD,
        window: int = 100,
        n_resamples: int | None = 1000,
        block_length: int | Literal["auto"] | None = None,
        min_history: int = 10,
        unvisited: float | Literal["inf", "value"] = "inf",
        history: Literal["changes", "visits"] = "visits",
        alpha: float | None = None,
        confidence_level: float | None = None,
        precision: Literal["float64", "float32"] = "float64",
    ) -> None:
        given = {
            "method": method, "window": window, "n_resamples": n_resamples,
            "block_length": block_length, "min_history": min_history, "unvisited": unvisited,
            "history": history, "alpha": alpha, "precision": precision,
        }  # fmt: skip
        for name, value in given.items():
            object.__setattr__(self, name, value)
        self._validate(confidence_level)

    def _validate(self, confidence_level: float | None) -> None:
        """Validate and normalise every setting, once (``alpha`` None: 0.05 or from
        ``confidence_level``)."""
        record = interval_method(self.method, choices=ONLINE_METHODS)
        window = check_int(self.window, "window", minimum=2)
        alpha = check_level(self.alpha, confidence_level)
        min_history = check_int(self.min_history, "min_history", minimum=2)
        if min_history > window:
            raise ValueError(
                f"min_history must be in [2, window={window}]; got {show(self.min_history)}"
            )
        if record.bootstrap:
            resamples = resamples_or_ideal_iv(self.n_resamples, alpha, record.name)
        else:  # not used; a count or None all the same
            resamples = None if self.n_resamples is None else check_int(
                self.n_resamples, "n_resamples", minimum=1
            )  # fmt: skip
        checked = {
            "method": record.name,
            "window": window,
            "alpha": alpha,
            "min_history": min_history,
            "n_resamples": resamples,
            "block_length": _block_length_iv(self.block_length, min_history),
            "unvisited": _unvisited_iv(self.unvisited),
            "history": check_choice(self.history, "history", ("changes", "visits")),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)
        object.__setattr__(self, "precision", _precision_iv(self.precision, record, self))

    @property
    def confidence_level(self) -> float:
        """1 - alpha (in decimal arithmetic: 0.95 for alpha = 0.05)."""
        return one_minus(self.alpha)

    @property
    def half_width(self) -> float:
        """The ``unvisited`` half-width as a number: inf, 0 or c."""
        if self.unvisited == "inf":
            return math.inf
        return 0.0 if self.unvisited == "value" else float(self.unvisited)

    @property
    def record(self) -> IntervalMethod:
        """The method's entry of :data:`rlci.stats.INTERVAL_METHODS`."""
        return INTERVAL_METHODS[self.method]
