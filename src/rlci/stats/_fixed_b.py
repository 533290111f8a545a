"""Fixed-b HAC interval and fixed-b critical values for dependent windows (numpy/scipy).

Holds :func:`fixed_b_interval`, ``mean +- c * sqrt(omega_hat / n)`` with the Bartlett
long-run variance of :mod:`rlci.stats._hac` at a bandwidth that is a fixed fraction ``b``
of the window (``b = 1`` by default: every lag is used), and :func:`fixed_b_critical_value`,
the critical value of the fixed-b distribution of the studentized mean (Kiefer & Vogelsang
2005) computed exactly for the window length at hand; the AR(1) and sieve calibrations of
that critical value are in :mod:`rlci.stats._fixed_b_calibration`. This is the interval
rlci recommends for short, strongly dependent windows (see :mod:`rlci.experiments.coverage`).

Why fixed-b. With a bandwidth ``M`` the Bartlett estimator is biased by about
``-2 sum_j j gamma_j / M`` (the lags it truncates or down-weights) and, because the
series is centred at its own mean, by a further ``O(M / n)`` term. Data-dependent rules
keep ``M / n`` small, so the first bias dominates for persistent series (an AR(1) with
phi = 0.9 has ``sum_j j gamma_j / omega ~ 4.7``): the normal interval then covers far
less than promised. Fixed-b theory (Kiefer, Vogelsang & Bunzel 2000; Kiefer & Vogelsang
2002, 2005) keeps ``b = M / n`` fixed as n grows: the truncation bias falls to
``O(1 / n)`` and the centring bias and the randomness of ``omega_hat`` are accounted for
by the critical value, the quantile of a ratio of a normal to a random quadratic form in
a Brownian bridge. That ratio's distribution does not depend on the data's correlation.

Critical values. Under iid Gaussian samples of length ``n`` the statistic
``t = sqrt(n) (mean - mu) / sqrt(omega_hat)`` satisfies
``P(|t| > c) = P(Z_0^2 - (c^2 / n) sum_j lambda_j Z_j^2 > 0)`` where ``lambda_j`` are the
eigenvalues of ``C K C`` (``C`` the centring matrix, ``K`` the Bartlett weight matrix
``K_st = max(0, 1 - |s - t| / M)``) and the ``Z`` iid standard normal. The probability is
an Imhof (1961) integral; :func:`fixed_b_critical_value` solves it for ``c``. This is the
exact finite-sample critical value for Gaussian white noise and converges to the
Kiefer-Vogelsang fixed-b critical value as n grows; for ``n > 500`` the eigenvalues of a
500-point grid with the same ``b`` are used (the limit, to about three digits).

References
----------
Kiefer, N. M., Vogelsang, T. J. & Bunzel, H. (2000). Simple robust testing of
    regression hypotheses. Econometrica 68(3), 695-714.
Kiefer, N. M. & Vogelsang, T. J. (2005). A new asymptotic theory for
    heteroskedasticity-autocorrelation robust tests. Econometric Theory 21, 1130-1164.
Imhof, J. P. (1961). Computing the distribution of quadratic forms in normal variables.
    Biometrika 48(3/4), 419-426.
Gil-Pelaez, J. (1951). Note on the inversion theorem. Biometrika 38(3/4), 481-482.
Sun, Y., Phillips, P. C. B. & Jin, S. (2008). Optimal bandwidth selection in
    heteroskedasticity-autocorrelation robust testing. Econometrica 76(1), 175-194.
Buhlmann, P. (1997). Sieve bootstrap for time series. Bernoulli 3(2), 123-148.
Kendall, M. G. (1954). Note on bias in the estimation of autocorrelation. Biometrika
    41(3/4), 403-404. Marriott, F. H. C. & Pope, J. A. (1954). Bias in the estimation of
    autocorrelations. Biometrika 41(3/4), 390-402.
"""

from __future__ import annotations

import functools
from typing import Literal, TypeAlias

import numpy as np
import numpy.typing as npt

from rlci._typing import FloatArray
from rlci._validation import check_level, check_samples, time_axis_last
from rlci.stats._args import alpha_iv, warn_constant_windows
from rlci.stats._fixed_b_calibration import ar1_critical, sieve_critical
from rlci.stats._hac import autocovariances, bartlett_omega, centre, rescaled_half
from rlci.stats._interval import Interval
from rlci.stats._quadratic_form import imhof_exceedance, solve_critical

Calibration: TypeAlias = Literal["ar1", "sieve", "none"]

CALIBRATIONS: tuple[str, ...] = ("ar1", "sieve", "none")
"""Critical-value calibrations of :func:`fixed_b_interval`."""

_MAX_EXACT_N = 500
"""Largest window whose fixed-b critical value uses its own n x n eigenproblem."""


ALPHA_RANGE: tuple[float, float] = (1e-12, 1.0 - 1e-12)
"""Levels for which fixed-b critical values are computed (closed interval).

The Gil-Pelaez integral gives a tail probability as a difference from 1/2 with an
absolute error near 1e-16, so ``min(alpha, 1 - alpha)`` is accurate to better than 1e-3
of itself down to 1e-12 (checked against Student-t quantiles, whose quadratic form is
of the same kind); outside this range the value would not be what it claims.
"""


def _critical_alpha_iv(alpha: object) -> float:
    """``alpha`` in (0, 1) and within :data:`ALPHA_RANGE`."""
    level = alpha_iv(alpha)
    if not ALPHA_RANGE[0] <= level <= ALPHA_RANGE[1]:
        raise ValueError(
            f"alpha must be in [1e-12, 1 - 1e-12] for a fixed-b critical value "
            f"(beyond, its integral is not accurate); got {alpha!r}"
        )
    return level


def _b_iv(b: object) -> float:
    """``b`` as a float in (0, 1]."""
    if isinstance(b, bool) or not isinstance(b, (int, float, np.floating, np.integer)):
        raise TypeError(f"b must be a real number; got {type(b).__name__} {b!r}")
    if not 0.0 < float(b) <= 1.0:
        raise ValueError(f"b must be in (0, 1]; got {b!r}")
    return float(b)


def _calibration_iv(calibration: object) -> Calibration:
    """``calibration`` as one of :data:`CALIBRATIONS`."""
    if calibration not in CALIBRATIONS:
        raise ValueError(f"calibration must be one of {CALIBRATIONS!r}; got {calibration!r}")
    return calibration  # type: ignore[return-value]


def _fixed_b_interval_iv(
    samples: npt.ArrayLike,
    alpha: object,
    confidence_level: object,
    axis: object,
    b: object,
    calibration: object,
) -> tuple[FloatArray, float, float, Calibration]:
    """Validate the arguments of :func:`fixed_b_interval` (time moved to the last axis)."""
    return (
        check_samples(time_axis_last(samples, axis)),
        _critical_alpha_iv(check_level(alpha, confidence_level)),
        _b_iv(b),
        _calibration_iv(calibration),
    )


def fixed_b_interval(
    samples: npt.ArrayLike,
    *,
    alpha: float | None = None,
    confidence_level: float | None = None,
    axis: int = -1,
    b: float = 1.0,
    calibration: Calibration = "ar1",
) -> Interval:
    """Fixed-b HAC interval for each series' mean (Kiefer & Vogelsang 2005).

    ``mean +- c_{n,b}(alpha) sqrt(omega_hat / n)`` where ``omega_hat`` is the Bartlett
    long-run variance with bandwidth ``M = b n`` and ``c_{n,b}(alpha)`` is
    :func:`fixed_b_critical_value`, exact for Gaussian white noise of length n and equal
    to the fixed-b asymptotic critical value for large n. With the default ``b = 1``
    this is the Kiefer-Vogelsang-Bunzel (2000) statistic (Kiefer & Vogelsang 2002 show
    Bartlett with M = n is KVB's).

    Decision (not from the paper): ``b = 1`` is the default because, for the short and
    persistent windows of Q values, the truncation bias of smaller bandwidths (about
    ``-2 sum_j j gamma_j / (b n)``) is what breaks coverage; ``b = 1`` keeps it smallest.
    The price is width: the critical value is about 4.8 instead of 1.96 at alpha = 0.05
    (the interval is on average about 1.25-1.3 times as wide as a normal interval that
    knew the true variance).

    Calibration (``"ar1"``, the default). Fixed-b critical values are exact for white
    noise; for a persistent series of length n the partial sums are not yet Brownian
    and the interval under-covers (exactly 93.0% for Gaussian AR(1), phi = 0.9,
    n = 400; 87% at n = 100). The ``"ar1"`` calibration takes, for each series, the
    critical value that is exact for a Gaussian AR(1) with the series' own coefficient:
    ``rho`` is the least-squares lag-1 coefficient of the centred series, corrected for
    its O(1/n) bias as ``rho + (1 + 3 rho) / n`` (Kendall 1954; Marriott & Pope 1954),
    clipped to ``[0, 1 - 5/n]`` (negative correlation gets the white-noise value, which
    is conservative; near-unit-root series are capped at ``n (1 - rho) = 5``). The exact
    AR(1) critical values come from a characteristic-function inversion (Gil-Pelaez
    1951) on a grid of ``kappa = n (1 - rho)`` and are interpolated linearly in rho;
    windows longer than 400 use the 400-point grid at the same ``kappa`` (the
    local-to-unity scaling). This is a parametric second-order correction (decision of
    rlci, not from the literature above): it removes most of the finite-sample
    under-coverage of persistent windows and leaves white-noise windows unchanged.
    ``"none"`` gives the plain Kiefer-Vogelsang interval.

    Calibration ``"sieve"``: the same exact AR(1) critical values, at the AR(1) that
    distorts the statistic as much as the window's own dependence does, as an AR(p)
    sieve sees it. To second order the fixed-b size distortion of the Bartlett
    statistic depends on the dependence only through ``B / (b n)`` with
    ``B = sum_j |j| gamma_j / sum_j gamma_j`` (Sun, Phillips & Jin 2008; the quantity
    Andrews' (1991) bandwidth plugs in as ``alpha(1) = B^2``). For each series an AR(p)
    is fitted by Yule-Walker (Levinson-Durbin) with p in ``0..floor(10 log10 n)`` chosen
    by AIC, the sieve of Buhlmann (1997); its B is computed in closed form from the
    autocovariance generating function, and the AR(1) with ``2 rho / (1 - rho^2) = B``
    gives the critical value (Kendall's correction and the cap as for ``"ar1"``). An
    AR(1) window gets about the ``"ar1"`` value; a window whose lag-1 correlation hides
    a slower component (a mean switching between levels under noise, an ARMA(1,1) with
    a negative moving-average part) gets a larger one, and a smooth window whose lag-1
    correlation overstates its memory (an AR(2) with real roots) a smaller one. It
    costs about twice as much as ``"ar1"``. A decision of rlci, not from the literature.

    Parameters
    ----------
    samples : array_like
        Time along ``axis``, n >= 2; every index of the other axes is its own series, all
        are computed in one vectorised pass (one FFT per series, O(n log n)).
    alpha, confidence_level : float, optional
        As in :func:`rlci.stats.bootstrap_interval`: alpha in [1e-12, 0.5] (0.05 by
        default) or confidence_level = 1 - alpha in [0.5, 1 - 1e-12], not both.
    axis : int
        The time axis (-1 by default, scipy's convention); the other axes are the batch.
    b : float
        Bandwidth as a fraction of the window, in (0, 1].
    calibration : {"ar1", "sieve", "none"}
        Critical value per series from its AR(1) coefficient (default), from the AR(1)
        equivalent to its AR(p) sieve fit, or the plain fixed-b one of
        :func:`fixed_b_critical_value` for every series.

    Returns
    -------
    Interval
        ``low``, ``high`` and ``center`` (the window mean), float64 of the shape of
        ``samples`` without its time axis; a constant window has zero width.

    Warns
    -----
    RuntimeWarning
        Once per call if some windows are constant (zero-width intervals), naming how many.

    Notes
    -----
    Cost: one FFT per series (O(n log n)), vectorised over all leading axes; about
    4 microseconds per window of 100 in a batch. At the defaults (alpha = 0.05, b = 1,
    ``"ar1"`` or ``"sieve"``, n >= 10) the critical values come from a stored table and
    the first call takes milliseconds (scipy is not even imported). Otherwise they are
    computed once per (n, b, alpha) and cached (milliseconds for white noise; for ``"ar1"`` one to
    five CPU seconds for a new (n, alpha), n up to 400, once per process; longer
    windows share the n = 400 grid). The calibration is dense linear algebra: on a
    loaded machine a multi-threaded BLAS can make that first call ten times slower in
    wall time, so set ``OPENBLAS_NUM_THREADS=1`` (rlci's pool workers do) there.

    Examples
    --------
    >>> import numpy as np
    >>> from rlci.stats import fixed_b_interval
    >>> q = np.random.default_rng(0).standard_normal((3, 100))  # three windows
    >>> fixed_b_interval(q).high.shape
    (3,)
    """
    x, level, fraction, rule = _fixed_b_interval_iv(
        samples, alpha, confidence_level, axis, b, calibration
    )
    n = x.shape[-1]
    center, centred, exponent = centre(x)
    gammas = autocovariances(centred)
    omega = bartlett_omega(gammas, np.full(center.shape, max(1.0, fraction * n)))
    if rule == "ar1":
        critical = ar1_critical(centred, gammas, fraction, level)
    elif rule == "sieve":
        critical = sieve_critical(gammas, fraction, level)
    else:
        critical = np.full(center.shape, _fixed_b_critical(n, fraction, level))
    warn_constant_windows(x)
    return rescaled_half(critical * np.sqrt(omega / n), exponent, center)


# --------------------------------------------------------------------------- critical values


def _fixed_b_critical_value_iv(n: object, b: object, alpha: float) -> tuple[int, float, float]:
    """Validate the arguments of :func:`fixed_b_critical_value`."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise TypeError(f"n must be an integer; got {type(n).__name__} {n!r}")
    if n < 2:
        raise ValueError(f"n must be >= 2; got {n!r}")
    return int(n), _b_iv(b), _critical_alpha_iv(alpha)


def fixed_b_critical_value(n: int, *, b: float = 1.0, alpha: float = 0.05) -> float:
    """Two-sided fixed-b critical value of the Bartlett-studentized mean.

    The ``c`` with ``P(|t| > c) = alpha`` for ``t = sqrt(n) mean / sqrt(omega_hat)``,
    ``omega_hat`` Bartlett with bandwidth ``max(1, b n)``, under iid N(0, 1) samples of
    length n: the Imhof (1961) integral of the quadratic form
    ``Z_0^2 - (c^2 / n) sum_j lambda_j Z_j^2`` (module docstring). For ``n > 500`` the
    500-point version with the same b is used (the fixed-b limit of Kiefer & Vogelsang
    2005). Results are cached per (n, b, alpha).

    Parameters
    ----------
    n : int
        Window length, >= 2.
    b : float
        Bandwidth fraction in (0, 1].
    alpha : float
        Two-sided level in [1e-12, 1 - 1e-12] (:data:`ALPHA_RANGE`; a ValueError outside).

    Returns
    -------
    float
    """
    return _fixed_b_critical(*_fixed_b_critical_value_iv(n, b, alpha))


@functools.lru_cache(maxsize=256)
def _fixed_b_critical(n: int, b: float, alpha: float) -> float:
    """Cached solve of ``P(|t| > c) = alpha`` (see :func:`fixed_b_critical_value`)."""
    # The eigenproblem's own size, not a count of eigenvalues above a threshold: a tiny
    # dropped eigenvalue must not change the c^2 / n scaling.
    size = min(n, _MAX_EXACT_N)
    lambdas = _centred_bartlett_eigenvalues(size, b)

    def excess(c: float) -> float:
        weights = np.concatenate(([1.0], -(c * c / size) * lambdas))
        return imhof_exceedance(weights) - alpha

    return solve_critical(excess, alpha, xtol=1e-10, rtol=1e-12)


@functools.lru_cache(maxsize=32)
def _centred_bartlett_eigenvalues(n: int, b: float) -> FloatArray:
    """Non-zero eigenvalues of ``C K C`` (centring ``C``, Bartlett ``K`` with M = max(1, b n))."""
    lags = np.abs(np.subtract.outer(np.arange(n), np.arange(n))).astype(np.float64)
    kernel = np.clip(1.0 - lags / max(1.0, b * n), 0.0, None)
    centring = np.eye(n) - 1.0 / n
    eigenvalues = np.linalg.eigvalsh(centring @ kernel @ centring)
    return np.asarray(eigenvalues[np.abs(eigenvalues) > 1e-12 * n], dtype=np.float64)
