"""Confidence-tuned lambda (the paper's section 6.2).

Every learning step the agent resets lambda from the confidence in its current estimate:

    ucb_t = (1 - beta) ucb_{t-1} + beta GetUpperConfidence(phi(s, a), theta, alpha)
    lambda_t = normalized(ucb_t)

with beta = 0.1 as in the paper. The paper does not define "normalized"; we use

    h_t = max(ucb_t - c_t, 0),        lambda_t = h_t / (h_t + |c_t|)

where ``c_t`` is the same exponential average of the interval's centre (the estimate the bound
is an upper bound of: for tile coding the sum over the active tiles of each weight's window
mean), so ``h_t`` is the smoothed upper half-width of the interval. Why this definition:

- it maps into [0, 1] for any real inputs, and it is scale free: multiplying every reward
  by k > 0 multiplies bounds and estimates by k and leaves lambda unchanged, so it needs no
  knowledge of the reward range (the point the paper makes in section 5);
- lambda is large when the agent is uncertain (wide interval compared with the value),
  -> 1 as ``h / |c|`` -> inf, 1/2 when the half-width equals ``|c|``, -> 0 as the interval
  shrinks around a non-zero estimate;
- limits are defined without NaN: an infinite bound (e.g. a feature with too little history,
  whose bound is ``+inf`` by default) gives lambda = 1; ``h = c = 0`` (no measured
  uncertainty around a zero estimate) gives 0; a non-finite centre (a diverging run) gives 1.

It is not shift invariant: with estimates near 0 any positive width gives lambda near 1.

Which pair: the bound is that of the *next* pair (s_{t+1}, a_{t+1}), the one Sarsa
bootstraps from in delta_t, so lambda_t (which decays the traces between t and t + 1, the
state-dependent lambda of Sutton and Barto 2018, section 12.8) is large exactly when the
value bootstrapped from is uncertain: rely less on it and more on the observed rewards.

The averages are per run, kept across episodes (the paper resets nothing) and start at the
first finite bound. An infinite bound (a tile with too little history, under the default
``unvisited="inf"``) sets lambda = 1 for that step and is left out of both averages: averaging
it in would make the average infinite for ever, and restarting the average at every such step
would throw its history away.

The rule is written once, for one run, as compiled (numba) scalar kernels that compiled
agents call: :func:`smooth_scalar`, :func:`normalized_lambda_scalar` and
:func:`tuned_lambda_scalar`; :func:`smooth`, :func:`normalized_lambda` and
:func:`tuned_lambda` are their batched forms over arrays (broadcast), bit for bit the same.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt

from rlci._jit import compiled
from rlci._typing import FloatArray
from rlci._validation import check_choice, check_real, show
from rlci.agents.policies import BootstrapUCB, NormalUCB, ucb_policy
from rlci.stats import IntervalSettings

__all__ = [
    "ConfidenceLambda",
    "normalized_lambda",
    "normalized_lambda_scalar",
    "smooth",
    "smooth_scalar",
    "tuned_lambda",
    "tuned_lambda_scalar",
]


@dataclass(frozen=True)
class ConfidenceLambda:
    """Set lambda every step from the confidence interval of Q(s_{t+1}, a_{t+1}) (section 6.2).

    Parameters
    ----------
    interval : BootstrapUCB or NormalUCB, default BootstrapUCB()
        The interval settings (window, alpha, block length, resamples, method, unvisited
        bound): ``BootstrapUCB`` for the paper's bootstrap-tuned lambda, ``NormalUCB`` for its
        normal-interval comparison. Only the interval is used (its
        :class:`rlci.stats.IntervalSettings`, :attr:`settings`); the policy is the agent's.
        :meth:`from_settings` takes the interval settings themselves.
    smoothing : float, default 0.1
        beta of ``ucb <- (1 - beta) ucb + beta GetUpperConfidence(...)`` (the paper's 0.1).
    rule : {"normalized", "history"}, default "normalized"
        "normalized": the paper's rule (module docstring). "history": a control with no
        interval at all: lambda = 1 while any active tile of (s_{t+1}, a_{t+1}) has fewer
        than ``interval.min_history`` recorded values (dense features: while the window
        holds fewer pushes), else 0. It is what the paper's rule reduces to when only its
        "+inf bound means lambda = 1" case matters, so a tuned rule that matches it owes
        its result to that case, not to interval widths. Only ``min_history`` and
        ``history`` of ``interval`` are used (a :class:`NormalUCB` costs least).
    """

    interval: BootstrapUCB | NormalUCB = field(default_factory=BootstrapUCB)
    smoothing: float = 0.1
    rule: Literal["normalized", "history"] = "normalized"

    def __post_init__(self) -> None:
        if not isinstance(self.interval, (BootstrapUCB, NormalUCB)):
            raise TypeError(
                f"interval must be BootstrapUCB or NormalUCB; got {show(self.interval)}"
            )
        check_real(self.smoothing, "smoothing", low=0.0, high=1.0, low_open=True)
        check_choice(self.rule, "rule", ("normalized", "history"))

    @classmethod
    def from_settings(
        cls,
        settings: IntervalSettings,
        smoothing: float = 0.1,
        rule: Literal["normalized", "history"] = "normalized",
    ) -> ConfidenceLambda:
        """Confidence-tuned lambda over the intervals of ``settings`` (an
        :class:`rlci.stats.IntervalSettings`): held as the UCB policy of their method."""
        return cls(ucb_policy(settings), smoothing, rule)

    @property
    def settings(self) -> IntervalSettings:
        """The validated interval settings lambda is tuned from (``interval.interval``)."""
        return self.interval.interval


@compiled
def smooth_scalar(previous: float, new: float, beta: float) -> float:
    """(1 - beta) previous + beta new for one run (njit); ``new`` if ``previous`` is unset (NaN),
    ``previous`` if ``new`` is not finite."""
    if not np.isfinite(new):
        return previous
    if np.isfinite(previous):
        return (1.0 - beta) * previous + beta * new
    return new


@compiled
def normalized_lambda_scalar(ucb: float, center: float) -> float:
    """lambda = h / (h + |c|), h = max(ucb - c, 0), for one run (njit; :func:`normalized_lambda`).

    ``ucb`` = +inf or NaN and a non-finite ``center`` give 1; ``ucb`` = -inf gives 0; an
    overflowing ``ucb - c`` gives 1 (h dominates); ``h = c = 0`` gives 0.
    """
    if not np.isfinite(center) or np.isnan(ucb) or ucb == np.inf:
        return 1.0
    if not np.isfinite(ucb):
        return 0.0
    diff = ucb - center
    half = diff if diff > 0.0 else 0.0  # numpy's maximum: +0.0 for a difference of -0.0
    if not np.isfinite(half):
        return 1.0
    denominator = half + abs(center)
    ratio = half / denominator if denominator > 0.0 else 0.0
    if np.isnan(ratio):
        return 1.0
    if ratio < 0.0:  # numpy's clip onto [0, 1], which keeps -0.0
        return 0.0
    if ratio > 1.0:
        return 1.0
    return ratio


@compiled
def tuned_lambda_scalar(
    ucb_bar: float, center_bar: float, ucb: float, center: float, beta: float
) -> tuple[float, float, float]:
    """One step of section 6.2 for one run (njit; :func:`tuned_lambda`): the new averages of the
    bound and the centre, and lambda; a non-finite bound or centre keeps both and gives 1."""
    if not (np.isfinite(ucb) and np.isfinite(center)):
        return ucb_bar, center_bar, 1.0
    ucb_next = smooth_scalar(ucb_bar, ucb, beta)
    center_next = smooth_scalar(center_bar, center, beta)
    return ucb_next, center_next, normalized_lambda_scalar(ucb_next, center_next)


@compiled
def _smooth_rows(previous: FloatArray, new: FloatArray, beta: float) -> FloatArray:
    """:func:`smooth_scalar` over equal-length 1-D arrays."""
    out = np.empty(previous.shape[0])
    for i in range(previous.shape[0]):
        out[i] = smooth_scalar(previous[i], new[i], beta)
    return out


@compiled
def _normalized_lambda_rows(ucb: FloatArray, center: FloatArray) -> FloatArray:
    """:func:`normalized_lambda_scalar` over equal-length 1-D arrays."""
    out = np.empty(ucb.shape[0])
    for i in range(ucb.shape[0]):
        out[i] = normalized_lambda_scalar(ucb[i], center[i])
    return out


@compiled
def _tuned_lambda_rows(
    ucb_bar: FloatArray, center_bar: FloatArray, ucb: FloatArray, center: FloatArray, beta: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`tuned_lambda_scalar` over equal-length 1-D arrays."""
    n = ucb_bar.shape[0]
    ucb_next, center_next, lam = np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        ucb_next[i], center_next[i], lam[i] = tuned_lambda_scalar(
            ucb_bar[i], center_bar[i], ucb[i], center[i], beta
        )
    return ucb_next, center_next, lam


def _flat_float64(*arrays: npt.ArrayLike) -> tuple[tuple[int, ...], list[FloatArray]]:
    """The arrays as float64, broadcast together and flattened (C order), and their shape."""
    as_float = [np.asarray(a, dtype=np.float64) for a in arrays]
    shape = as_float[0].shape
    for a in as_float:
        if a.shape != shape:
            as_float = list(np.broadcast_arrays(*as_float))
            shape = as_float[0].shape
            break
    return shape, [a.ravel() for a in as_float]


def smooth(previous: npt.ArrayLike, new: npt.ArrayLike, beta: float) -> FloatArray:
    """:func:`smooth_scalar` elementwise (broadcast): (1 - beta) previous + beta new; ``new``
    where ``previous`` is unset (NaN), ``previous`` where ``new`` is not finite."""
    shape, (previous_f, new_f) = _flat_float64(previous, new)
    smoothed: FloatArray = _smooth_rows(previous_f, new_f, float(beta)).reshape(shape)
    return smoothed


def tuned_lambda(
    ucb_bar: npt.ArrayLike,
    center_bar: npt.ArrayLike,
    ucb: npt.ArrayLike,
    center: npt.ArrayLike,
    beta: float,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """One step of section 6.2: the new averages and lambda (module docstring), each (n,);
    :func:`tuned_lambda_scalar` elementwise (broadcast)."""
    shape, (ucb_bar_f, center_bar_f, ucb_f, center_f) = _flat_float64(
        ucb_bar, center_bar, ucb, center
    )
    ucb_next, center_next, lam = _tuned_lambda_rows(
        ucb_bar_f, center_bar_f, ucb_f, center_f, float(beta)
    )
    return ucb_next.reshape(shape), center_next.reshape(shape), lam.reshape(shape)


def normalized_lambda(ucb: npt.ArrayLike, center: npt.ArrayLike) -> FloatArray:
    """lambda = h / (h + |c|) with h = max(ucb - c, 0), in [0, 1], never NaN (module docstring).

    ``ucb`` = +inf gives 1; ``h = c = 0`` gives 0; a non-finite ``center`` or a NaN ``ucb`` gives 1.
    :func:`normalized_lambda_scalar` elementwise (broadcast).
    """
    shape, (ucb_f, center_f) = _flat_float64(ucb, center)
    lam: FloatArray = _normalized_lambda_rows(ucb_f, center_f).reshape(shape)
    return lam
