"""Tests of HAC and fixed-b intervals for the mean of dependent windows.

Covers rlci.stats._hac, _fixed_b, _fixed_b_calibration and _quadratic_form.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import signal
from scipy import stats as sps

from rlci.stats._fixed_b import fixed_b_critical_value, fixed_b_interval
from rlci.stats._fixed_b_calibration import (
    _ar1_critical_grid,
    _ar1_critical_value,
    _ar1_table_lookup,
    ar1_table,
)
from rlci.stats._hac import hac_interval, long_run_variance
from rlci.stats._hac_table import AR1_TABLE, AR1_TABLE_KAPPAS, AR1_TABLE_NS
from rlci.stats._quadratic_form import imhof_exceedance


def _ar1(rng: np.random.Generator, shape: tuple[int, int], phi: float) -> np.ndarray:
    """Stationary Gaussian AR(1) windows (burn-in of 300 steps)."""
    e = rng.standard_normal((shape[0], shape[1] + 300))
    return signal.lfilter([1.0], [1.0, -phi], e, axis=-1)[:, 300:]


def _exact_gaussian_ar1_coverage(
    n: int, phi: float, b: float, alpha: float, c: float | None = None
) -> float:
    """Coverage of fixed_b_interval for Gaussian AR(1) data, by Imhof (an independent route).

    P(|t| <= c) with t^2 = n xbar^2 / omega_hat = x'Ax / x'Bx and x ~ N(0, Sigma): the
    quadratic form x'(A - c^2 B)x, rotated by the Cholesky factor of Sigma.
    """
    c = fixed_b_critical_value(n, b=b, alpha=alpha) if c is None else c
    lags = np.abs(np.subtract.outer(np.arange(n), np.arange(n)))
    sigma = phi**lags / (1.0 - phi**2)
    kernel = np.clip(1.0 - lags / (b * n), 0.0, None)
    centring = np.eye(n) - 1.0 / n
    form = np.ones((n, n)) / n - (c * c / n) * centring @ kernel @ centring
    factor = np.linalg.cholesky(sigma)
    weights = np.linalg.eigvalsh(factor.T @ form @ factor)
    weights = weights[np.abs(weights) > 1e-12 * np.abs(weights).max()]
    return 1.0 - imhof_exceedance(weights)


# --------------------------------------------------------------------------- validation


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda: fixed_b_interval(np.array([1.0, np.nan, 2.0])), ValueError, "finite"),
        (lambda: fixed_b_interval(np.array([1.0])), ValueError, "at least 2"),
        (lambda: fixed_b_interval(np.array(["a", "b"])), TypeError, "real numbers"),
        (
            lambda: fixed_b_interval(np.ones(5), alpha=1.5),
            ValueError,
            r"alpha must be in \(0, 0.5\] .*; got 1.5",
        ),
        (
            lambda: fixed_b_interval(np.ones(5), alpha=math.nan),
            ValueError,
            "alpha must be a finite",
        ),
        (lambda: fixed_b_interval(np.ones(5), alpha="0.05"), TypeError, "alpha"),  # type: ignore[arg-type]
        (
            lambda: fixed_b_interval(np.ones(5), b=0.0),
            ValueError,
            r"b must be in \(0, 1\]; got 0.0",
        ),
        (lambda: fixed_b_interval(np.ones(5), b=1.5), ValueError, "got 1.5"),
        (lambda: fixed_b_interval(np.ones(5), b=True), TypeError, "b must be a real number"),  # type: ignore[arg-type]
        (
            lambda: fixed_b_interval(np.ones(5), calibration="ar2"),
            ValueError,  # type: ignore[arg-type]
            "calibration must be one of",
        ),
        (lambda: hac_interval(np.ones(5), bandwidth="silverman"), ValueError, "'silverman'"),  # type: ignore[arg-type]
        (lambda: hac_interval(np.ones(5), bandwidth=0.5), ValueError, "got 0.5"),
        (lambda: hac_interval(np.ones(5), bandwidth=math.inf), ValueError, "finite number"),
        (lambda: hac_interval(np.ones(5), bandwidth=[3]), TypeError, "bandwidth"),  # type: ignore[arg-type]
        (lambda: long_run_variance(np.ones((2, 1))), ValueError, r"shape \(2, 1\)"),
        (lambda: fixed_b_critical_value(1), ValueError, "n must be >= 2; got 1"),
        (lambda: fixed_b_critical_value(10.0), TypeError, "n must be an integer"),  # type: ignore[arg-type]
        (lambda: fixed_b_critical_value(10, alpha=0.0), ValueError, "alpha"),
    ],
)
def test_validation_names_parameter_and_value(call, error, match) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(error, match=match):
        call()


# --------------------------------------------------------------------------- estimators


@pytest.mark.parametrize("lags", [0, 1, 7, 30])
def test_long_run_variance_matches_statsmodels_newey_west(lags: int) -> None:
    sandwich = pytest.importorskip("statsmodels.stats.sandwich_covariance")
    x = _ar1(np.random.default_rng(lags), (1, 200), 0.6)[0] + 3.0
    expected = sandwich.S_hac_simple((x - x.mean())[:, None], nlags=lags)[0, 0] / x.size
    # Newey-West with L lags (weights 1 - j/(L+1)) is Bartlett with bandwidth M = L + 1.
    assert long_run_variance(x, bandwidth=lags + 1) == pytest.approx(expected, rel=1e-10)


def test_long_run_variance_is_direct_sum_for_every_row() -> None:
    x = np.random.default_rng(3).standard_normal((4, 3, 40))
    got = long_run_variance(x, bandwidth=6.5)
    e = x - x.mean(axis=-1, keepdims=True)
    want = np.zeros(x.shape[:-1])
    for j in range(40):
        gamma = np.sum(e[..., j:] * e[..., : 40 - j], axis=-1) / 40
        want += (1.0 if j == 0 else 2.0) * max(0.0, 1.0 - j / 6.5) * gamma
    np.testing.assert_allclose(got, want, rtol=1e-10)


def test_bartlett_b1_is_kvb_partial_sum_form() -> None:
    # Kiefer & Vogelsang (2002): Bartlett with M = n equals 2 n^-2 sum_t S_t^2.
    x = np.random.default_rng(4).standard_normal((5, 57))
    s = np.cumsum(x - x.mean(axis=-1, keepdims=True), axis=-1)
    np.testing.assert_allclose(
        long_run_variance(x, bandwidth=57), 2.0 * np.sum(s**2, axis=-1) / 57**2, rtol=1e-10
    )


def test_andrews_bandwidth_grows_with_persistence() -> None:
    rng = np.random.default_rng(5)
    weak, strong = _ar1(rng, (200, 400), 0.2), _ar1(rng, (200, 400), 0.9)
    # A larger bandwidth captures more of the long-run variance: the ratio to gamma_0 grows.
    ratio_weak = long_run_variance(weak) / weak.var(axis=-1)
    ratio_strong = long_run_variance(strong) / strong.var(axis=-1)
    assert np.median(ratio_weak) == pytest.approx((1 + 0.2) / (1 - 0.2), rel=0.15)
    assert np.median(ratio_strong) > 8.0  # truth 19; Andrews' rule under-estimates


# --------------------------------------------------------------------------- critical values


@pytest.mark.parametrize("nu", [1, 3, 10, 40])
def test_imhof_reproduces_student_t_tail(nu: int) -> None:
    # t_nu^2 > c^2  <=>  Z_0^2 - (c^2 / nu) sum_{j<=nu} Z_j^2 > 0
    c = sps.t.ppf(0.975, nu)
    weights = np.concatenate(([1.0], np.full(nu, -(c * c) / nu)))
    assert imhof_exceedance(weights) == pytest.approx(0.05, abs=1e-7)


def test_fixed_b_limit_matches_kiefer_vogelsang_bunzel() -> None:
    # KVB (2000) tabulate the 97.5% point of t* as 6.747; t_Bartlett(b=1) = t* / sqrt(2).
    assert fixed_b_critical_value(5000, b=1.0) == pytest.approx(6.747 / math.sqrt(2), abs=2e-3)
    assert fixed_b_critical_value(5000) == fixed_b_critical_value(500)  # the 500-point limit
    # Kiefer & Vogelsang (2005) polynomial fit for Bartlett, 97.5%: agree to about 1%.
    for b in (0.1, 0.5, 1.0):
        poly = 1.96 + 2.9694 * b + 0.4160 * b**2 - 0.5324 * b**3
        assert fixed_b_critical_value(300, b=b) == pytest.approx(poly, rel=0.015)


def test_small_b_on_a_long_window_does_not_overflow() -> None:
    # 499 eigenvalues with M = 5: Imhof's rho(u) passes 1e308 in the tail of the integral.
    c = fixed_b_critical_value(600, b=0.01)
    poly = 1.96 + 2.9694 * 0.01 + 0.4160 * 0.01**2 - 0.5324 * 0.01**3  # Kiefer & Vogelsang
    assert c == pytest.approx(poly, rel=0.015)
    assert sps.norm.ppf(0.975) < c < fixed_b_critical_value(600, b=0.02)


def test_critical_value_grows_with_b_and_confidence() -> None:
    cvs = [fixed_b_critical_value(200, b=b) for b in (0.05, 0.2, 0.5, 1.0)]
    assert all(a < b for a, b in itertools.pairwise(cvs))
    assert fixed_b_critical_value(200, alpha=0.01) > fixed_b_critical_value(200, alpha=0.1)
    assert fixed_b_critical_value(200, b=0.05) > sps.norm.ppf(0.975)


def test_critical_value_is_exact_for_gaussian_white_noise() -> None:
    rng = np.random.default_rng(6)
    n, reps = 12, 40_000
    interval = fixed_b_interval(rng.standard_normal((reps, n)), calibration="none")
    misses = int(np.sum((interval.low > 0) | (interval.high < 0)))
    assert sps.binomtest(misses, reps, 0.05).pvalue > 0.001


# --------------------------------------------------------------------------- properties


def test_constant_window_has_zero_width_and_exact_centre() -> None:
    with pytest.warns(RuntimeWarning, match=r"2 of 2 window\(s\) are constant"):
        interval = fixed_b_interval(np.full((2, 30), 0.1))
    np.testing.assert_array_equal(interval.low, 0.1)
    np.testing.assert_array_equal(interval.high, 0.1)
    with pytest.warns(RuntimeWarning, match=r"1 of 1 window\(s\) are constant"):
        assert float(hac_interval(np.full(30, -2.0)).high) == -2.0


def test_one_window_gives_0d_arrays() -> None:
    interval = fixed_b_interval(np.arange(10.0))
    assert interval.low.shape == () and isinstance(interval.low, np.ndarray)
    assert float(interval.center) == 4.5


def test_equivariant_under_shift_and_scale() -> None:
    x = np.random.default_rng(7).standard_normal((3, 100))
    base, moved = fixed_b_interval(x), fixed_b_interval(5.0 + 3.0 * x)
    np.testing.assert_allclose(moved.low, 5.0 + 3.0 * base.low, rtol=1e-12)
    np.testing.assert_allclose(moved.high, 5.0 + 3.0 * base.high, rtol=1e-12)
    flipped = hac_interval(-x)
    np.testing.assert_allclose(flipped.low, -hac_interval(x).high, rtol=1e-12)


def test_batch_equals_row_by_row() -> None:
    x = np.random.default_rng(8).standard_normal((2, 3, 50))
    batch = hac_interval(x, bandwidth="newey-west")
    for i in range(2):
        for j in range(3):
            row = hac_interval(x[i, j], bandwidth="newey-west")
            assert float(row.low) == pytest.approx(batch.low[i, j], rel=1e-12)


# --------------------------------------------------------------------------- coverage


@pytest.mark.parametrize(("n", "phi"), [(40, 0.5), (100, 0.8)])
def test_fixed_b_coverage_matches_exact_gaussian_ar1_value(n: int, phi: float) -> None:
    exact = _exact_gaussian_ar1_coverage(n, phi, 1.0, 0.05)
    assert 0.85 < exact < 0.95  # finite-sample dependence costs a little coverage
    reps = 6000
    interval = fixed_b_interval(_ar1(np.random.default_rng(n), (reps, n), phi), calibration="none")
    hits = int(np.sum((interval.low <= 0) & (interval.high >= 0)))
    assert sps.binomtest(hits, reps, exact).pvalue > 0.001


def test_ar1_critical_value_is_white_noise_value_at_zero() -> None:
    assert _ar1_critical_value(80, 0.0, 1.0, 0.05) == pytest.approx(
        fixed_b_critical_value(80), rel=1e-6
    )


@pytest.mark.parametrize(("n", "phi", "b"), [(60, 0.8, 1.0), (40, 0.5, 0.5)])
def test_ar1_critical_value_is_exact_for_gaussian_ar1(n: int, phi: float, b: float) -> None:
    # The characteristic-function route of the module against the Imhof route of the test.
    c = _ar1_critical_value(n, phi, b, 0.05)
    assert c > fixed_b_critical_value(n, b=b)
    assert _exact_gaussian_ar1_coverage(n, phi, b, 0.05, c) == pytest.approx(0.95, abs=1e-5)


def test_ar1_calibration_grid_is_monotone_and_bounded() -> None:
    phis, values = _ar1_critical_grid(100, 1.0, 0.05)
    assert phis[0] == 0.0 and phis[-1] == pytest.approx(1.0 - 5.0 / 100)
    assert np.all(np.diff(phis) > 0) and np.all(np.diff(values) >= 0)
    assert values[0] == pytest.approx(fixed_b_critical_value(100), rel=1e-6)


@pytest.mark.parametrize("row", [0, 3])
def test_stored_ar1_table_matches_recomputation(row: int) -> None:
    fresh = ar1_table((AR1_TABLE_NS[row],), AR1_TABLE_KAPPAS)[0]
    np.testing.assert_allclose(AR1_TABLE[row], fresh, atol=2e-5)


@pytest.mark.parametrize(("n", "phi"), [(50, 0.7), (70, 0.5), (120, 0.93)])
def test_table_lookup_interpolates_exact_values(n: int, phi: float) -> None:
    looked_up = _ar1_table_lookup(n, np.array([n * (1.0 - phi)]))[0]
    assert looked_up == pytest.approx(_ar1_critical_value(n, phi, 1.0, 0.05), rel=5e-3)


def test_ar1_calibration_keeps_white_noise_near_nominal() -> None:
    rng = np.random.default_rng(9)
    reps, n = 20_000, 30
    interval = fixed_b_interval(rng.standard_normal((reps, n)))
    coverage = np.mean((interval.low <= 0) & (interval.high >= 0))
    assert 0.945 < coverage < 0.965  # conservative by at most ~1.5 points


def test_ar1_calibration_widens_persistent_windows_only() -> None:
    x = _ar1(np.random.default_rng(10), (2, 100), 0.9)
    plain, calibrated = fixed_b_interval(x, calibration="none"), fixed_b_interval(x)
    assert np.all(calibrated.width > 1.05 * plain.width)
    np.testing.assert_array_equal(plain.center, calibrated.center)
    flipped = _ar1(np.random.default_rng(11), (2, 100), -0.5)
    np.testing.assert_allclose(
        fixed_b_interval(flipped).width, fixed_b_interval(flipped, calibration="none").width
    )


@pytest.mark.slow
@pytest.mark.parametrize("phi", [0.7, 0.9])
def test_fixed_b_covers_skewed_ar1_near_nominal(phi: float) -> None:
    # AR(1), centred Exp(1) innovations, n = 400: cells of the coverage study.
    rng = np.random.default_rng(2026)
    reps, n = 3000, 400
    e = rng.exponential(size=(reps, n + 300)) - 1.0
    x = signal.lfilter([1.0], [1.0, -phi], e, axis=-1)[:, 300:]
    interval = fixed_b_interval(x)
    hits = int(np.sum((interval.low <= 0) & (interval.high >= 0)))
    # Within 1.5 points of 95% (the study measures about 94.5-95%) ...
    assert abs(hits / reps - 0.95) < 0.015
    # ... while the textbook HAC interval on the same data covers clearly less.
    hac = hac_interval(x)
    assert np.mean((hac.low <= 0) & (hac.high >= 0)) < hits / reps - 0.02


def test_bandwidth_rules_match_their_formulas_by_hand() -> None:
    from rlci.stats._hac import _andrews_bandwidth, _newey_west_bandwidth, autocovariances

    x = _ar1(np.random.default_rng(12), (1, 250), 0.6)[0]
    e = x - x.mean()
    n = e.size
    gammas = autocovariances(e[None, :])
    # Andrews (1991) eq. 6.4, AR(1) plug-in for the Bartlett kernel.
    rho = np.sum(e[1:] * e[:-1]) / np.sum(e[:-1] ** 2)
    alpha1 = 4 * rho**2 / ((1 - rho) ** 2 * (1 + rho) ** 2)
    want = 1.1447 * (alpha1 * n) ** (1 / 3)
    assert _andrews_bandwidth(e[None, :], gammas)[0] == pytest.approx(want)
    # Newey-West (1994): pilot L = floor(4 (n/100)^(2/9)), m = floor(1.1447 (s^2 n)^(1/3)).
    pilot = math.floor(4 * (n / 100) ** (2 / 9))
    g = [np.sum(e[j:] * e[: n - j]) / n for j in range(pilot + 1)]
    s0 = g[0] + 2 * sum(g[1:])
    s1 = 2 * sum(j * g[j] for j in range(1, pilot + 1))
    lags = math.floor(1.1447 * ((s1 / s0) ** 2 * n) ** (1 / 3))
    assert _newey_west_bandwidth(e[None, :], gammas)[0] == lags + 1


# --------------------------------------------------------------------------- extreme inputs


@pytest.mark.parametrize("scale", [1e-170, 1e160, 2.0**-600, 2.0**560])
def test_intervals_are_scale_free_at_extreme_scales(scale: float) -> None:
    # Squaring raw values overflows above ~1e154 and underflows below ~1e-162.
    y = _ar1(np.random.default_rng(21), (3, 100), 0.6) + 0.5
    for interval in (
        hac_interval,
        lambda x: hac_interval(x, bandwidth="newey-west"),
        fixed_b_interval,
        lambda x: fixed_b_interval(x, calibration="none"),
        lambda x: fixed_b_interval(x, calibration="sieve"),
    ):
        base, scaled = interval(y), interval(scale * y)
        np.testing.assert_allclose(scaled.width, scale * base.width, rtol=1e-12)
        np.testing.assert_allclose(scaled.center, scale * base.center, rtol=1e-12)
        assert np.all(scaled.width > 0)


def test_long_run_variance_is_scale_free_where_representable() -> None:
    y = _ar1(np.random.default_rng(22), (3, 100), 0.6)
    for scale in (1e153, 1e-150):
        np.testing.assert_allclose(
            long_run_variance(scale * y), scale**2 * long_run_variance(y), rtol=1e-12
        )


def test_interval_of_values_near_the_float_limit_has_finite_centre() -> None:
    # The mean is exact; an endpoint beyond the float range is inf, never NaN.
    interval = fixed_b_interval(np.array([1e308, 1e308, 1e308, 1.7e308]))
    assert float(interval.center) == pytest.approx(1.175e308)
    assert float(interval.high) == math.inf
    assert 0.0 < float(interval.low) < float(interval.center)


@pytest.mark.parametrize("alpha", [1e-12, 1e-9, 0.999999, 1.0 - 1e-12])
def test_imhof_tail_is_accurate_at_extreme_levels(alpha: float) -> None:
    # t_19^2 > c^2 is a quadratic form of the fixed-b kind: its tail is known exactly.
    c = sps.t.isf(alpha / 2.0, 19)
    weights = np.concatenate(([1.0], np.full(19, -(c * c) / 19)))
    error = abs(imhof_exceedance(weights) - alpha)
    assert error < 1e-3 * min(alpha, 1.0 - alpha)


def _white_noise_denominators(n: int, draws: int, sd: float) -> tuple[np.ndarray, np.ndarray]:
    """Draws of ``W / n = n^-1 sum_j lambda_j Z_j^2`` (the b = 1 fixed-b denominator).

    The ``Z_j`` are drawn N(0, sd^2) and returned with their importance weights (the
    N(0, 1) density over the N(0, sd^2) one), so ``sd < 1`` samples the small ``W`` a
    tiny level depends on.
    """
    lags = np.abs(np.subtract.outer(np.arange(n), np.arange(n)))
    centring = np.eye(n) - 1.0 / n
    lambdas = np.linalg.eigvalsh(centring @ np.clip(1.0 - lags / n, 0.0, None) @ centring)
    lambdas = lambdas[lambdas > 1e-9]
    z = sd * np.random.default_rng(23).standard_normal((draws, lambdas.size))
    log_weights = lambdas.size * math.log(sd) - 0.5 * np.sum(z**2, axis=1) * (1 - sd**-2)
    return (z**2 @ lambdas) / n, np.exp(log_weights)


def test_critical_value_for_a_level_near_one_attains_it() -> None:
    # P(|t| <= c) = E[2 Phi(c sqrt(W / n)) - 1]: an independent route by Monte Carlo.
    c = fixed_b_critical_value(20, alpha=0.999999)
    denominators, weights = _white_noise_denominators(20, 400_000, 1.0)
    coverage = float(np.mean(weights * (2.0 * sps.norm.cdf(c * np.sqrt(denominators)) - 1.0)))
    assert coverage == pytest.approx(1e-6, rel=0.01)


def test_critical_value_for_a_tiny_level_attains_it() -> None:
    # P(|t| > c) = E[2 Phi(-c sqrt(W / n))], by importance sampling (about 2.5% error).
    c = fixed_b_critical_value(20, alpha=1e-9)
    denominators, weights = _white_noise_denominators(20, 400_000, 0.5)
    level = float(np.mean(weights * 2.0 * sps.norm.sf(c * np.sqrt(denominators))))
    assert level == pytest.approx(1e-9, rel=0.1)
    interval = fixed_b_interval(_ar1(np.random.default_rng(24), (2, 50), 0.5), alpha=1e-12)
    assert np.all(np.isfinite(interval.low)) and np.all(interval.width > 0)


@pytest.mark.parametrize("alpha", [1e-13, 1.0 - 1e-13])
def test_levels_beyond_the_accurate_range_are_refused(alpha: float) -> None:
    with pytest.raises(ValueError, match=r"alpha must be in \[1e-12, 1 - 1e-12\].*got"):
        fixed_b_critical_value(20, alpha=alpha)
    refusal = r"alpha must be in \[1e-12" if alpha < 0.5 else r"got 0.99.*confidence_level"
    with pytest.raises(ValueError, match=refusal):
        fixed_b_interval(np.arange(5.0), alpha=alpha)


def test_newey_west_bandwidth_uses_the_squared_ratio_when_the_pilot_is_not_positive() -> None:
    # Newey & West (1994) need only (s1 / s0)^2: a negative pilot s0 is no reason for M = 1.
    x = _ar1(np.random.default_rng(25), (400, 100), -0.5)
    e = x - x.mean(axis=-1, keepdims=True)
    n, pilot = 100, math.floor(4 * (100 / 100) ** (2 / 9))
    g = np.stack([np.sum(e[:, j:] * e[:, : n - j], axis=-1) / n for j in range(pilot + 1)])
    s0 = g[0] + 2 * g[1:].sum(axis=0)
    s1 = 2 * sum(j * g[j] for j in range(1, pilot + 1))
    rows = np.flatnonzero(s0 <= 0)
    assert rows.size > 5
    for row in rows:
        lags = math.floor(1.1447 * ((s1[row] / s0[row]) ** 2 * n) ** (1 / 3))
        want = long_run_variance(x[row], bandwidth=min(float(n), lags + 1.0))
        got = long_run_variance(x[row], bandwidth="newey-west")
        assert got == pytest.approx(want, rel=1e-12)


# --------------------------------------------------------------------------- sieve calibration


def test_yule_walker_aic_matches_toeplitz_solves_and_a_direct_aic() -> None:
    from scipy.linalg import solve_toeplitz

    from rlci.stats._fixed_b_calibration import _yule_walker_aic
    from rlci.stats._hac import autocovariances

    x = _ar1(np.random.default_rng(31), (6, 120), 0.6)
    x[:3] = signal.lfilter(
        [1.0], [1.0, -1.2, 0.3], np.random.default_rng(32).standard_normal((3, 120))
    )
    e = x - x.mean(axis=-1, keepdims=True)
    gammas = autocovariances(e)
    phi, order = _yule_walker_aic(gammas[:, :9], 120, 8)
    for row in range(6):
        g = gammas[row]
        aics = [120 * math.log(g[0])]
        for p in range(1, 9):
            coef = solve_toeplitz(g[:p], g[1 : p + 1])
            aics.append(120 * math.log(g[0] - coef @ g[1 : p + 1]) + 2 * p)
        want = int(np.argmin(aics))
        assert order[row] == want
        if want:
            np.testing.assert_allclose(phi[row, :want], solve_toeplitz(g[:want], g[1 : want + 1]))
        assert np.all(phi[row, want:] == 0.0)


@pytest.mark.parametrize("coef", [(0.9,), (1.2, -0.3), (0.5, 0.2, 0.1), (-0.5,)])
def test_sieve_bias_ratio_is_the_fitted_models_own(coef: tuple[float, ...]) -> None:
    from rlci.stats._fixed_b_calibration import _sieve_bias_ratio

    # Model autocovariances from a long impulse response; then B = sum |j| g_j / sum g_j.
    psi = signal.lfilter([1.0], [1.0, *(-c for c in coef)], np.eye(1, 4000)[0])
    g = np.array([psi[: 4000 - j] @ psi[j:] for j in range(400)])
    want = 2.0 * np.sum(np.arange(1, 400) * g[1:]) / (2.0 * g.sum() - g[0])
    phi = np.zeros((1, 5))
    phi[0, : len(coef)] = coef
    got = _sieve_bias_ratio(g[None, :], phi, np.array([len(coef)]))
    assert got[0] == pytest.approx(want, rel=1e-9)


def test_equivalent_ar1_inverts_the_bias_ratio() -> None:
    from rlci.stats._fixed_b_calibration import _equivalent_ar1

    rho = np.array([-0.9, -0.2, 0.0, 0.3, 0.9, 0.999])
    np.testing.assert_allclose(_equivalent_ar1(2 * rho / (1 - rho**2)), rho, atol=1e-12)
    np.testing.assert_array_equal(_equivalent_ar1(np.array([np.inf, -np.inf])), [1.0, -1.0])


def test_sieve_calibration_follows_hidden_and_overstated_persistence() -> None:
    rng = np.random.default_rng(33)
    n = 200
    ar1 = _ar1(rng, (400, n), 0.7)
    # ARMA(1,1), phi = 0.9, theta = -0.5: lag-1 correlation 0.63 over a 0.9 decay.
    hidden = signal.lfilter([1.0, -0.5], [1.0, -0.9], rng.standard_normal((400, n + 300)))[:, 300:]
    # AR(2) with roots 0.86 and 0.35: lag-1 correlation 0.92, memory of a 0.86 decay.
    smooth = signal.lfilter([1.0], [1.0, -1.2, 0.3], rng.standard_normal((400, n + 300)))[:, 300:]

    def ratio(x: np.ndarray) -> float:
        return float(
            np.median(fixed_b_interval(x, calibration="sieve").width / fixed_b_interval(x).width)
        )

    assert ratio(ar1) == pytest.approx(1.0, abs=0.03)
    assert ratio(hidden) > 1.05
    assert ratio(smooth) < 0.9


def test_sieve_calibration_of_one_window_or_a_grid_equals_the_batch() -> None:
    x = _ar1(np.random.default_rng(36), (6, 80), 0.8)
    batch = fixed_b_interval(x, calibration="sieve")
    one = fixed_b_interval(x[2], calibration="sieve")
    assert one.high.shape == () and float(one.high) == pytest.approx(float(batch.high[2]))
    grid = fixed_b_interval(x.reshape(2, 3, 80), calibration="sieve")
    np.testing.assert_allclose(grid.low.ravel(), batch.low, rtol=1e-13)


def test_sieve_calibration_is_white_noise_value_on_white_noise_and_constant_windows() -> None:
    x = np.random.default_rng(34).standard_normal((500, 100))
    c = fixed_b_critical_value(100)
    widths = fixed_b_interval(x, calibration="sieve").width
    crit = widths / (2.0 * np.sqrt(long_run_variance(x, bandwidth=100) / 100))
    assert np.median(crit) == pytest.approx(c, rel=0.01)
    with pytest.warns(RuntimeWarning, match="constant"):
        flat = fixed_b_interval(np.full((2, 40), 3.0), calibration="sieve")
    np.testing.assert_array_equal(flat.low, 3.0)


@pytest.mark.slow
def test_sieve_calibration_covers_arma_with_negative_moving_average() -> None:
    rng = np.random.default_rng(35)
    reps, n = 3000, 400
    e = rng.exponential(size=(reps, n + 300)) - 1.0
    x = signal.lfilter([1.0, -0.5], [1.0, -0.9], e, axis=-1)[:, 300:]
    sieve = fixed_b_interval(x, calibration="sieve")
    hits = np.mean((sieve.low <= 0) & (sieve.high >= 0))
    # The goal's band (2 points; the Monte Carlo standard error is 0.4 points) ...
    assert abs(hits - 0.95) < 0.02
    assert np.mean(sieve.low > 0) < 0.04 and np.mean(sieve.high < 0) < 0.04
    # ... and no less than the AR(1) calibration, which misreads this process.
    ar1 = fixed_b_interval(x)
    assert hits >= np.mean((ar1.low <= 0) & (ar1.high >= 0))
