"""Has a window of dependent samples changed level at its end? (pure numpy/scipy).

:func:`level_shift_test` asks of each window ``x_0, ..., x_{n-1}`` (time last, any
leading batch shape) whether its ``recent`` last values still follow the older part of
the window, the *reference* ``x_0, ..., x_{k-1}`` (``k = n - recent``). It is a one-step
forecast test (Chow 1960, the predictive test, on the sum of the forecast errors) under a
Gaussian AR(1) model of the reference:

1. fit ``x_t = a + b x_{t-1} + e_t`` by least squares on the ``k - 1`` reference pairs;
   ``s^2`` is the residual variance (``k - 3`` degrees of freedom);
2. correct the slope for its small-sample bias, ``b~ = b + (1 + 3 b) / (k - 1)``
   (Kendall 1954; Marriott & Pope 1954), clipped to [-1, 1], and ``a~ = ybar - b~ zbar``;
3. forecast each recent value one step ahead from the value before it,
   ``e_t = x_t - a~ - b~ x_{t-1}`` for ``t = k .. n-1``, and sum the errors, ``S``;
4. studentize with the forecast variance of a regression with fixed regressors,
   ``t = S / (s sqrt(m + m^2 / (k - 1) + (sum z_r - m zbar)^2 / S_zz))``
   (``m = recent``, ``z_r`` the lagged recent values, ``S_zz`` the reference's sum of
   squares of ``z`` about ``zbar``), and compare ``t`` with Student's t on ``k - 3``
   degrees of freedom: "less" alarms when ``t < t_{alpha}``, "greater" when
   ``t > t_{1 - alpha}``, "two-sided" when ``|t| > t_{1 - alpha/2}``.

Why this form. A window of a learning agent's weight values is strongly dependent (lag-1
autocorrelation 0.8 and more) and often trends while the agent learns. A test of the
recent mean against the reference mean then needs the long-run variance, whose estimate
from about 100 persistent values is biased low, so its false alarms run several times the
nominal rate in the tail. Forecasting each recent value from the one before it removes
the dependence instead of estimating it (the errors of a correct AR(1) are independent),
and a trend the reference already shows is forecast, not flagged. The fixed-regressor
variance accounts for the estimated intercept and slope; the bias correction removes what
is left. The stated false-alarm rate is ``alpha``: exact for independent Gaussian values,
and for a Gaussian AR(1) at ``n = 100`` and the default ``recent = 5``, 0.98 to 1.08 times
``alpha`` for ``phi`` from 0 to 0.8 and ``alpha`` from 0.05 down to 0.001 (1.05 to 1.16
times at ``phi = 0.9``). Longer recent parts are
conservative (0.7 to 0.95 times ``alpha`` at ``recent = 20``).

What a change looks like. A shift of the level by ``d`` at the start of the recent part
moves the first forecast error by ``d`` and the others by ``(1 - b) d``, so ``S`` grows by
``d (1 + (m - 1)(1 - b))``: large shifts against the reference's noise are flagged within
a few samples; a shift the size of the noise needs many.

A constant reference (``s = 0``) has no noise to compare with: any recent departure from
the reference's forecast is an alarm (``t = +-inf``), none is not (``t = 0``).

References
----------
Chow, G. C. (1960). Tests of equality between sets of coefficients in two linear
    regressions. Econometrica 28(3), 591-605.
Kendall, M. G. (1954). Note on bias in the estimation of autocorrelation. Biometrika
    41(3/4), 403-404. Marriott, F. H. C. & Pope, J. A. (1954). Bias in the estimation of
    autocorrelations. Biometrika 41(3/4), 390-402.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, TypeAlias

import numpy as np
import numpy.typing as npt

from rlci._typing import BoolArray, FloatArray
from rlci._validation import check_choice, check_int, check_real, check_samples
from rlci.stats._core import power_of_two_scale

Alternative: TypeAlias = Literal["less", "greater", "two-sided"]

ALTERNATIVES: tuple[Alternative, ...] = ("less", "greater", "two-sided")
"""The directions :func:`level_shift_test` can test (as in scipy.stats)."""

MIN_REFERENCE = 5
"""Fewest reference values: the AR(1) fit needs ``k - 3 >= 2`` degrees of freedom."""


@dataclass(frozen=True, eq=False)
class LevelShift:
    """The result of :func:`level_shift_test`, each array of the windows' batch shape.

    Attributes
    ----------
    statistic : ndarray
        t, the studentized sum of the recent one-step forecast errors (module docstring).
    critical : float
        The critical value of t (negative for "less"; for "two-sided" the positive one).
    alarm : ndarray of bool
        Windows whose recent values left the reference's forecast in the tested direction.
    df : int
        Degrees of freedom of the reference fit, ``k - 3``.
    """

    statistic: FloatArray
    critical: float
    alarm: BoolArray
    df: int


def _level_shift_iv(
    samples: npt.ArrayLike, recent: object, alpha: object, alternative: object
) -> tuple[FloatArray, int, float, Alternative]:
    """Validate the windows (..., n), the recent length, the level and the direction."""
    m = check_int(recent, "recent", minimum=1)
    x = check_samples(samples, min_length=m + MIN_REFERENCE)
    a = check_real(alpha, "alpha", low=0.0, high=0.5, low_open=True, high_open=True)
    direction = check_choice(alternative, "alternative", ALTERNATIVES)
    return x, m, a, direction


def _critical(df: int, alpha: float, alternative: Alternative) -> float:
    """Student's t critical value on ``df`` degrees of freedom for the direction."""
    from scipy.special import stdtrit  # the inverse Student t CDF; scipy on first use

    if alternative == "less":
        return float(stdtrit(df, alpha))
    if alternative == "greater":
        return float(stdtrit(df, 1.0 - alpha))
    return float(stdtrit(df, 1.0 - alpha / 2.0))


def forecast_statistic(x: FloatArray, recent: int) -> FloatArray:
    """t of the module docstring for windows ``x`` (..., n), the last ``recent`` tested.

    t does not depend on the windows' scale, so each is first divided by a power of two near
    its largest magnitude: exact, the same t bit for bit, and no sum or square of tiny or
    huge values underflows or overflows.
    """
    x = x / power_of_two_scale(np.abs(x).max(axis=-1))[..., None]
    k = x.shape[-1] - recent
    z, y = x[..., : k - 1], x[..., 1:k]  # the reference's (x_{t-1}, x_t) pairs
    z_bar, y_bar = z.mean(axis=-1), y.mean(axis=-1)
    zc, yc = z - z_bar[..., None], y - y_bar[..., None]
    s_zz = np.einsum("...i,...i->...", zc, zc)
    flat = s_zz == 0.0  # a constant reference: no slope to fit
    safe_zz = np.where(flat, 1.0, s_zz)
    b = np.where(flat, 0.0, np.einsum("...i,...i->...", zc, yc) / safe_zz)
    residuals = yc - b[..., None] * zc
    s2 = np.einsum("...i,...i->...", residuals, residuals) / (k - 3)
    b_tilde = np.clip(b + (1.0 + 3.0 * b) / (k - 1), -1.0, 1.0)
    a_tilde = y_bar - b_tilde * z_bar
    z_recent = x[..., k - 1 : -1]
    errors = x[..., k:] - (a_tilde[..., None] + b_tilde[..., None] * z_recent)
    total = errors.sum(axis=-1)
    lever = np.where(flat, 0.0, (z_recent.sum(axis=-1) - recent * z_bar) ** 2 / safe_zz)
    scale = np.sqrt(s2 * (recent + recent**2 / (k - 1) + lever))
    # s = 0: an exact fit; any departure is infinitely significant, none is not.
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(
            scale > 0.0, total / np.where(scale > 0.0, scale, 1.0), np.sign(total) * np.inf
        )
    statistic: FloatArray = np.where((scale == 0.0) & (total == 0.0), 0.0, t)
    return statistic


def level_shift_test(
    samples: npt.ArrayLike,
    *,
    recent: int = 5,
    alpha: float = 0.001,
    alternative: Alternative = "less",
) -> LevelShift:
    """Whether the last ``recent`` values of each window left the forecast of the rest.

    Parameters
    ----------
    samples : array_like (..., n)
        Windows of dependent samples, time last (oldest first), any batch shape;
        ``n >= recent + 5``.
    recent : int, default 5
        m, the values at the end of each window that are tested; the other ``n - m`` are
        the reference.
    alpha : float in (0, 0.5), default 0.001
        The false-alarm rate of one test of a stationary window (exact for independent
        Gaussian values; for a Gaussian AR(1) see the module docstring).
    alternative : {"less", "greater", "two-sided"}, default "less"
        The direction of change that raises the alarm: "less", the recent values fell.

    Returns
    -------
    LevelShift
        ``statistic``, ``critical``, ``alarm`` and ``df``.

    Examples
    --------
    >>> import numpy as np
    >>> from rlci.stats import level_shift_test
    >>> rng = np.random.default_rng(0)
    >>> x = rng.standard_normal((2, 100))
    >>> x[1, -5:] -= 4.0  # the second window's level falls by 4 standard deviations
    >>> level_shift_test(x).alarm.tolist()
    [False, True]
    """
    x, m, a, direction = _level_shift_iv(samples, recent, alpha, alternative)
    df = x.shape[-1] - m - 3
    critical = _critical(df, a, direction)
    t = forecast_statistic(x, m)
    alarm = {"less": t < critical, "greater": t > critical, "two-sided": np.abs(t) > critical}
    return LevelShift(statistic=t, critical=critical, alarm=alarm[direction], df=df)
