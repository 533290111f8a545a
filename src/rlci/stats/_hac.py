"""HAC long-run variances and the normal HAC interval for dependent windows (numpy/scipy).

For the mean of each series of ``samples`` (shape (..., n), time last): the Bartlett-kernel
(Newey-West) estimate ``omega_hat`` of the long-run variance ``omega = sum_j gamma_j``
(:func:`long_run_variance`), its data-dependent bandwidth rules (Andrews 1991,
Newey-West 1994) and :func:`hac_interval`, the textbook interval
``mean +- z_{1-alpha/2} sqrt(omega_hat / n)``, plus the FFT autocovariances and centring
that the fixed-b interval of :mod:`rlci.stats._fixed_b` shares. The normal interval covers
far less than promised for short, persistent windows: data-dependent rules keep ``M / n``
small and the Bartlett estimator is then biased by about ``-2 sum_j j gamma_j / M``
(an AR(1) with phi = 0.9 has ``sum_j j gamma_j / omega ~ 4.7``); see
:func:`rlci.stats._fixed_b.fixed_b_interval` for the interval rlci recommends there.

References
----------
Andrews, D. W. K. (1991). Heteroskedasticity and autocorrelation consistent covariance
    matrix estimation. Econometrica 59(3), 817-858. (Bandwidth: eq. 6.2 and 6.4.)
Newey, W. K. & West, K. D. (1994). Automatic lag selection in covariance matrix
    estimation. Review of Economic Studies 61(4), 631-653.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Literal, TypeAlias

import numpy as np
import numpy.typing as npt

from rlci._typing import FloatArray, IntArray
from rlci._validation import check_level, check_samples, time_axis_last
from rlci.stats._args import alpha_iv, warn_constant_windows
from rlci.stats._interval import Interval
from rlci.stats._quantile import normal_critical_value

BandwidthRule: TypeAlias = Literal["andrews", "newey-west"]

BANDWIDTH_RULES: tuple[str, ...] = ("andrews", "newey-west")
"""Names of the data-dependent bandwidth rules of :func:`hac_interval`."""

_RHO_LIMIT = 0.97
"""Andrews' AR(1) coefficient is clipped to [-0.97, 0.97] so the bandwidth stays finite."""


# --------------------------------------------------------------------------- estimators


def autocovariances(centred: FloatArray) -> FloatArray:
    """``gamma_j = n^-1 sum_t e_t e_{t+j}`` for j = 0..n-1 along the last axis (by FFT)."""
    n = centred.shape[-1]
    size = 1 << (2 * n - 1).bit_length()
    spectrum = np.fft.rfft(centred, n=size, axis=-1)
    power = spectrum.real**2 + spectrum.imag**2
    return np.asarray(np.fft.irfft(power, n=size, axis=-1)[..., :n] / n, dtype=np.float64)


def centre(x: FloatArray) -> tuple[FloatArray, FloatArray, IntArray]:
    """Window means, centred windows in units of ``2^e`` per series, and the exponents e.

    Squares of raw values overflow above about 1e154 and underflow below about 1e-162,
    so every variance is computed from deviations divided by an exact power of two
    (``|centred| < 1``, its peak in [1/2, 1)) and rescaled at the end: results are
    scale-free, ``f(2^k x) = 2^k f(x)`` exactly. The mean itself is taken of the values
    divided by the power of two above their peak, so it cannot overflow either. A
    constant window is centred exactly (zero width).
    """
    _, level = np.frexp(np.abs(x).max(axis=-1))
    mean_unit = np.ldexp(x, -level[..., None]).mean(axis=-1)
    constant = (x == x[..., :1]).all(axis=-1)
    deviations = np.where(
        constant[..., None], 0.0, np.ldexp(x, -level[..., None]) - mean_unit[..., None]
    )
    _, spread = np.frexp(np.abs(deviations).max(axis=-1))
    centred = np.ldexp(deviations, -spread[..., None])
    with np.errstate(over="ignore"):  # a mean beyond the float range cannot be, |mean| <= max
        center = np.where(constant, x[..., 0], np.ldexp(mean_unit, level))
    return center, centred, np.asarray(level + spread, dtype=np.intp)


def rescaled_half(half_unit: FloatArray, exponent: IntArray, center: FloatArray) -> Interval:
    """The interval ``center +- 2^e half_unit``; endpoints beyond the float range are +-inf."""
    with np.errstate(over="ignore"):
        half = np.ldexp(half_unit, exponent)
        low, high = center - half, center + half
    return Interval(np.asarray(low), np.asarray(high), np.asarray(center))


def _bartlett_weights(bandwidth: FloatArray, n: int) -> FloatArray:
    """Bartlett kernel ``k(j / M) = max(0, 1 - j / M)`` at lags 0..n-1, per bandwidth."""
    lags = np.arange(n, dtype=np.float64)
    return np.asarray(np.clip(1.0 - lags / bandwidth[..., None], 0.0, None), dtype=np.float64)


def bartlett_omega(gammas: FloatArray, bandwidth: FloatArray) -> FloatArray:
    """``omega_hat = gamma_0 + 2 sum_{j>=1} k(j / M) gamma_j`` (clipped at 0 for rounding)."""
    weights = _bartlett_weights(bandwidth, gammas.shape[-1])
    omega = 2.0 * np.sum(weights * gammas, axis=-1) - gammas[..., 0]
    return np.asarray(np.maximum(omega, 0.0), dtype=np.float64)


def _andrews_bandwidth(centred: FloatArray, gammas: FloatArray) -> FloatArray:
    """Andrews (1991) AR(1) plug-in for Bartlett: ``M = 1.1447 (alpha(1) n)^(1/3)``.

    ``alpha(1) = 4 rho^2 / ((1 - rho)^2 (1 + rho)^2)`` (eq. 6.4, one series), with rho the
    least-squares AR(1) coefficient of the centred series, clipped to +-0.97.
    """
    n = centred.shape[-1]
    lagged = np.sum(centred[..., :-1] ** 2, axis=-1)
    cross = gammas[..., 1] * n
    rho = np.divide(cross, lagged, out=np.zeros_like(cross), where=lagged > 0)
    rho = np.clip(rho, -_RHO_LIMIT, _RHO_LIMIT)
    alpha1 = 4.0 * rho**2 / ((1.0 - rho) ** 2 * (1.0 + rho) ** 2)
    return np.asarray(1.1447 * np.cbrt(alpha1 * n), dtype=np.float64)


def _newey_west_bandwidth(centred: FloatArray, gammas: FloatArray) -> FloatArray:
    """Newey-West (1994) nonparametric rule for Bartlett (their section 3, ``n = 4``).

    Pilot lag ``L = floor(4 (n / 100)^(2/9))``, ``s0 = gamma_0 + 2 sum_{j<=L} gamma_j``,
    ``s1 = 2 sum_{j<=L} j gamma_j``, ``m = floor(1.1447 ((s1 / s0)^2 n)^(1/3))`` lags with
    weights ``1 - j / (m + 1)``, i.e. bandwidth ``M = m + 1``.

    The pilot ``s0`` (a truncated, unweighted sum) can be negative or zero, as for
    negatively correlated series; Newey and West's rule only uses ``(s1 / s0)^2``, which
    is defined for ``s0 < 0`` and is used as it is. ``s0 = 0`` with ``s1 != 0`` is the
    limit ``(s1 / s0)^2 -> inf``: the widest bandwidth, n (after clipping). ``s0 = s1 = 0``
    (a constant window) gives ``M = 1``.
    """
    n = centred.shape[-1]
    pilot = max(1, min(n - 1, math.floor(4.0 * (n / 100.0) ** (2.0 / 9.0))))
    lags = np.arange(1, pilot + 1, dtype=np.float64)
    s0 = gammas[..., 0] + 2.0 * np.sum(gammas[..., 1 : pilot + 1], axis=-1)
    s1 = 2.0 * np.sum(lags * gammas[..., 1 : pilot + 1], axis=-1)
    ratio = np.divide(s1, s0, out=np.where(s1 == 0.0, 0.0, np.inf), where=s0 != 0.0)
    with np.errstate(over="ignore"):
        lags_used = np.floor(1.1447 * np.cbrt(np.minimum(ratio**2 * n, float(n) ** 3)))
    return np.asarray(lags_used + 1.0, dtype=np.float64)


_BANDWIDTH_RULES: dict[str, Callable[[FloatArray, FloatArray], FloatArray]] = {
    "andrews": _andrews_bandwidth,
    "newey-west": _newey_west_bandwidth,
}


def _bandwidths(
    centred: FloatArray, gammas: FloatArray, bandwidth: BandwidthRule | float
) -> FloatArray:
    """The Bartlett bandwidth of every series, clipped to [1, n]."""
    n = centred.shape[-1]
    if isinstance(bandwidth, str):
        values = _BANDWIDTH_RULES[bandwidth](centred, gammas)
    else:
        values = np.full(centred.shape[:-1], float(bandwidth))
    return np.clip(values, 1.0, float(n))


# --------------------------------------------------------------------------- validation


def _bandwidth_iv(bandwidth: object) -> BandwidthRule | float:
    """A bandwidth rule name or a number >= 1."""
    if isinstance(bandwidth, str):
        if bandwidth not in _BANDWIDTH_RULES:
            raise ValueError(
                f"bandwidth must be one of {BANDWIDTH_RULES!r} or a number >= 1; got {bandwidth!r}"
            )
        return bandwidth  # type: ignore[return-value]
    if isinstance(bandwidth, bool) or not isinstance(
        bandwidth, (int, float, np.floating, np.integer)
    ):
        raise TypeError(
            f"bandwidth must be a rule name or a number; got "
            f"{type(bandwidth).__name__} {bandwidth!r}"
        )
    if not float(bandwidth) >= 1.0 or not math.isfinite(float(bandwidth)):
        raise ValueError(f"bandwidth must be a finite number >= 1; got {bandwidth!r}")
    return float(bandwidth)


# --------------------------------------------------------------------------- public API


def _long_run_variance_iv(
    samples: npt.ArrayLike, bandwidth: object
) -> tuple[FloatArray, BandwidthRule | float]:
    """Validate the arguments of :func:`long_run_variance`."""
    return check_samples(samples), _bandwidth_iv(bandwidth)


def long_run_variance(
    samples: npt.ArrayLike, *, bandwidth: BandwidthRule | float = "andrews"
) -> FloatArray:
    """Bartlett-kernel (Newey-West) estimate of the long-run variance of each series.

    ``omega_hat = gamma_0 + 2 sum_{j=1}^{n-1} max(0, 1 - j / M) gamma_j`` with
    ``gamma_j = n^-1 sum_t (x_t - mean)(x_{t+j} - mean)``; ``n * Var(mean)`` tends to
    ``omega = sum_j gamma_j`` for a stationary series.

    Parameters
    ----------
    samples : array_like, shape (..., n)
        Time on the last axis, n >= 2; every leading index is its own series.
    bandwidth : {"andrews", "newey-west"} or float
        The Bartlett bandwidth ``M`` (weights ``1 - j / M``; ``M = L + 1`` for the
        Newey-West (1987) estimator with L lags). A rule name picks M per series:
        Andrews (1991) AR(1) plug-in, ``1.1447 (alpha(1) n)^(1/3)``, or the Newey-West
        (1994) nonparametric rule. Values are clipped to [1, n].

    Returns
    -------
    ndarray, shape samples.shape[:-1]
        The estimates (float64, >= 0).
    """
    x, rule = _long_run_variance_iv(samples, bandwidth)
    _, centred, exponent = centre(x)
    gammas = autocovariances(centred)
    omega_unit = bartlett_omega(gammas, _bandwidths(centred, gammas, rule))
    with np.errstate(over="ignore", under="ignore"):
        return np.asarray(np.ldexp(omega_unit, 2 * exponent), dtype=np.float64)


def _hac_interval_iv(
    samples: npt.ArrayLike, alpha: object, confidence_level: object, axis: object, bandwidth: object
) -> tuple[FloatArray, float, BandwidthRule | float]:
    """Validate the arguments of :func:`hac_interval` (time moved to the last axis)."""
    return (
        check_samples(time_axis_last(samples, axis)),
        alpha_iv(check_level(alpha, confidence_level)),
        _bandwidth_iv(bandwidth),
    )


def hac_interval(
    samples: npt.ArrayLike,
    *,
    alpha: float | None = None,
    confidence_level: float | None = None,
    axis: int = -1,
    bandwidth: BandwidthRule | float = "andrews",
) -> Interval:
    """Normal interval with a HAC (Bartlett / Newey-West) variance for each series' mean.

    ``mean +- z_{1-alpha/2} sqrt(omega_hat / n)`` with ``omega_hat`` from
    :func:`long_run_variance`. First-order valid for stationary, weakly dependent series;
    it under-covers for short or persistent windows (see the module docstring).

    Parameters
    ----------
    samples : array_like
        Series with time along ``axis``, n >= 2.
    alpha, confidence_level : float, optional
        As in :func:`rlci.stats.bootstrap_interval`: alpha in (0, 0.5] (0.05 by default)
        or confidence_level = 1 - alpha in [0.5, 1), not both.
    axis : int
        The time axis (-1 by default, scipy's convention); the other axes are the batch.
    bandwidth : {"andrews", "newey-west"} or float
        See :func:`long_run_variance`; "andrews" by default.

    Returns
    -------
    Interval
        ``low``, ``high`` and ``center`` (the window mean), float64 of the shape of
        ``samples`` without its time axis.

    Warns
    -----
    RuntimeWarning
        Once per call if some windows are constant (zero-width intervals), naming how many.
    """
    x, level, rule = _hac_interval_iv(samples, alpha, confidence_level, axis, bandwidth)
    n = x.shape[-1]
    center, centred, exponent = centre(x)
    gammas = autocovariances(centred)
    omega = bartlett_omega(gammas, _bandwidths(centred, gammas, rule))
    half = normal_critical_value(level, route="scipy") * np.sqrt(omega / n)
    warn_constant_windows(x)
    return rescaled_half(half, exponent, center)
