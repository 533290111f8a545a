"""AR(1) and sieve calibrations of the fixed-b critical value (numpy/scipy).

Holds the per-series critical values that :func:`rlci.stats._fixed_b.fixed_b_interval`
uses with ``calibration="ar1"`` (exact for a Gaussian AR(1) with the series' own
bias-corrected lag-1 coefficient, Kendall 1954) and ``calibration="sieve"`` (the AR(1)
with the same second-order size distortion ``B = sum_j |j| gamma_j / sum_j gamma_j``,
Sun, Phillips & Jin 2008, as an AR(p) Yule-Walker sieve chosen by AIC sees it, Buhlmann
1997), the exact Gaussian AR(1) critical values themselves (a rank-one quadratic form
inverted by Gil-Pelaez 1951) on a grid of ``kappa = n (1 - rho)``, and the lookup of the
stored table :data:`rlci.stats._hac_table.AR1_TABLE` with :func:`ar1_table`, which made it.
The method and its decisions are described in ``fixed_b_interval``'s docstring.

References
----------
Gil-Pelaez, J. (1951). Note on the inversion theorem. Biometrika 38(3/4), 481-482.
Sun, Y., Phillips, P. C. B. & Jin, S. (2008). Optimal bandwidth selection in
    heteroskedasticity-autocorrelation robust testing. Econometrica 76(1), 175-194.
Buhlmann, P. (1997). Sieve bootstrap for time series. Bernoulli 3(2), 123-148.
Akaike, H. (1974). A new look at the statistical model identification. IEEE
    Transactions on Automatic Control 19(6), 716-723.
Brockwell, P. J. & Davis, R. A. (1991). Time Series: Theory and Methods, 2nd ed.
    Springer. (Levinson-Durbin, section 8.2.)
Kendall, M. G. (1954). Note on bias in the estimation of autocorrelation. Biometrika
    41(3/4), 403-404. Marriott, F. H. C. & Pope, J. A. (1954). Bias in the estimation of
    autocorrelations. Biometrika 41(3/4), 390-402.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from rlci._typing import FloatArray, IntArray
from rlci.stats._hac_table import AR1_TABLE, AR1_TABLE_KAPPAS, AR1_TABLE_NS
from rlci.stats._quadratic_form import gil_pelaez_exceedance, solve_critical

_AR1_GRID_N = 400
"""Longest window whose AR(1) critical values are computed at its own length."""

_AR1_KAPPAS: tuple[float, ...] = AR1_TABLE_KAPPAS
"""Grid of ``kappa = n (1 - rho)`` of the AR(1) calibration (plus rho = 0): the stored
table's columns, so a computed row and a stored one share their grid."""

_MIN_KAPPA = 5.0
"""The calibration is capped at ``n (1 - rho) = 5`` (near-unit-root windows)."""

_EXACT_TERMS = 80
"""Eigenvalues kept exactly in the characteristic function; the rest to second order."""


def ar1_critical(centred: FloatArray, gammas: FloatArray, b: float, alpha: float) -> FloatArray:
    """Per-series critical values exact for a Gaussian AR(1) with the series' own rho."""
    n = centred.shape[-1]
    lagged = np.sum(centred[..., :-1] ** 2, axis=-1)
    rho = np.divide(gammas[..., 1] * n, lagged, out=np.zeros_like(lagged), where=lagged > 0)
    return _critical_at_rho(rho, n, b, alpha)


def _critical_at_rho(rho: FloatArray, n: int, b: float, alpha: float) -> FloatArray:
    """Exact Gaussian AR(1) critical values at ``rho`` after Kendall's bias correction."""
    rho = rho + (1.0 + 3.0 * rho) / n  # Kendall (1954) bias correction
    kappa = np.maximum(n * (1.0 - rho), _MIN_KAPPA)
    if alpha == 0.05 and b == 1.0 and n >= AR1_TABLE_NS[0]:
        return _ar1_table_lookup(n, kappa)
    grid_n = min(n, _AR1_GRID_N)
    phis, values = _ar1_critical_grid(grid_n, b, alpha)
    phi_grid = np.clip(1.0 - kappa / grid_n, 0.0, phis[-1])
    return np.asarray(np.interp(phi_grid, phis, values), dtype=np.float64)


def _sieve_max_order(n: int) -> int:
    """Largest AR order the sieve considers: ``floor(10 log10 n)`` (at most n / 4).

    The default of R's ``ar()`` and of Buhlmann's (1997) sieve bootstrap; fixed in
    advance, not chosen on the processes the calibration is judged on.
    """
    return max(1, min(math.floor(10.0 * math.log10(n)), n // 4))


def _yule_walker_aic(gammas: FloatArray, n: int, max_order: int) -> tuple[FloatArray, IntArray]:
    """Yule-Walker AR(p) coefficients with p in 0..max_order chosen by AIC, per series.

    Levinson-Durbin on the biased autocovariances (so every fit is causal, Brockwell &
    Davis 1991, section 8.2): ``phi_kk = (gamma_k - sum_j phi_{k-1,j} gamma_{k-j}) /
    v_{k-1}``, ``v_k = v_{k-1} (1 - phi_kk^2)``; AIC(p) = ``n log v_p + 2 p`` (Akaike
    1974). Returns coefficients padded with zeros to ``max_order`` and the orders.
    """
    shape = gammas.shape[:-1]
    # Orders first, series last: every update is a contiguous row operation.
    g = np.moveaxis(gammas[..., : max_order + 1], -1, 0)
    phi = np.zeros((max_order, *shape))
    best_phi, best_order = phi.copy(), np.zeros(shape, dtype=np.intp)
    variance = g[0].copy()
    tiny = np.finfo(np.float64).tiny
    best_aic = n * np.log(np.maximum(variance, tiny))
    for k in range(1, max_order + 1):
        residual = g[k] - np.einsum("k...,k...->...", phi[: k - 1], g[k - 1 : 0 : -1])
        reflection = np.divide(residual, variance, out=np.zeros_like(residual), where=variance > 0)
        np.clip(reflection, -1.0, 1.0, out=reflection)
        if k > 1:
            phi[: k - 1] -= reflection * phi[k - 2 :: -1]
        phi[k - 1] = reflection
        variance *= 1.0 - reflection**2
        aic = n * np.log(np.maximum(variance, tiny)) + 2.0 * k
        better = aic < best_aic
        np.copyto(best_aic, aic, where=better)
        np.copyto(best_order, k, where=better)
        np.copyto(best_phi, phi, where=better)
    return np.moveaxis(best_phi, 0, -1), best_order


def _sieve_bias_ratio(gammas: FloatArray, phi: FloatArray, order: IntArray) -> FloatArray:
    """``B = sum_j |j| gamma_j / sum_j gamma_j`` of each fitted AR(p), in closed form.

    The fit's autocovariances (equal to the sample ones up to lag p) have generating
    function ``G(z) = sum_{j>=0} gamma_j z^j = P(z) / A(z)`` with ``A(z) = 1 - sum_k
    phi_k z^k`` and ``P_j = gamma_j - sum_{k=1}^{j} phi_k gamma_{j-k}`` for j < p (the
    recursion ``gamma_j = sum_k phi_k gamma_{j-k}`` kills the rest). So ``omega = 2 G(1)
    - gamma_0`` and ``sum_{j>=1} j gamma_j = G'(1) = (P'(1) A(1) - P(1) A'(1)) / A(1)^2``,
    where, with ``C_m = sum_{i<=m} gamma_i`` and ``D_m = sum_{i<=m} i gamma_i``,
    ``P(1) = C_{p-1} - sum_k phi_k C_{p-1-k}`` and
    ``P'(1) = D_{p-1} - sum_k phi_k (D_{p-1-k} + k C_{p-1-k})`` (sums over k < p).
    """
    max_order = phi.shape[-1]
    g = gammas[..., :max_order]
    lags = np.arange(max_order, dtype=np.float64)
    # C and D with a leading zero, so index m + 1 holds C_m and index 0 is C_{-1} = 0.
    zero = np.zeros((*g.shape[:-1], 1))
    cum = np.concatenate((zero, np.cumsum(g, axis=-1)), axis=-1)
    cum_lag = np.concatenate((zero, np.cumsum(lags * g, axis=-1)), axis=-1)
    k = np.arange(1.0, max_order + 1.0)
    at = np.maximum(order[..., None] - k.astype(np.intp), 0)  # index of C_{p-1-k}; 0 if k >= p
    c_k = np.take_along_axis(cum, at, axis=-1)
    d_k = np.take_along_axis(cum_lag, at, axis=-1)
    top = order[..., None]
    p1 = np.take_along_axis(cum, top, axis=-1)[..., 0] - np.sum(phi * c_k, axis=-1)
    dp1 = np.take_along_axis(cum_lag, top, axis=-1)[..., 0] - np.sum(phi * (d_k + k * c_k), axis=-1)
    a1 = 1.0 - phi.sum(axis=-1)
    da1 = -(k * phi).sum(axis=-1)
    gamma0 = gammas[..., 0]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        g1 = np.where(order > 0, p1 / a1, gamma0)
        dg1 = np.where(order > 0, (dp1 * a1 - p1 * da1) / a1**2, 0.0)
        ratio = 2.0 * dg1 / (2.0 * g1 - gamma0)
    # A(1) -> 0 is a fit at the unit root: the most persistent case (rho_eff -> 1).
    ratio = np.where(np.isnan(ratio), np.inf, ratio)
    return np.asarray(np.where(gamma0 > 0.0, ratio, 0.0), dtype=np.float64)


def _equivalent_ar1(ratio: FloatArray) -> FloatArray:
    """The AR(1) coefficient with the same ``B``: ``2 rho / (1 - rho^2) = B``.

    ``rho = B / (1 + sqrt(1 + B^2))``, written as ``1 / (1/B + sqrt(1/B^2 + 1))`` so
    that B = +-inf gives +-1 and B = 0 gives 0.
    """
    with np.errstate(divide="ignore"):
        inverse = 1.0 / ratio
    out = np.sign(ratio) / (np.abs(inverse) + np.sqrt(inverse * inverse + 1.0))
    return np.asarray(np.where(ratio == 0.0, 0.0, out), dtype=np.float64)


def sieve_critical(gammas: FloatArray, b: float, alpha: float) -> FloatArray:
    """Critical values exact for the Gaussian AR(1) equivalent to each series' AR(p) sieve."""
    n = gammas.shape[-1]
    rows = gammas.reshape(-1, n)  # one row per series: the fit updates arrays in place
    max_order = _sieve_max_order(n)
    phi, order = _yule_walker_aic(rows[:, : max_order + 1], n, max_order)
    rho = _equivalent_ar1(_sieve_bias_ratio(rows, phi, order))
    return _critical_at_rho(rho, n, b, alpha).reshape(gammas.shape[:-1])


def _ar1_table_lookup(n: int, kappa: FloatArray) -> FloatArray:
    """Critical values for alpha = 0.05, b = 1 from the stored table (bilinear).

    Rows: window lengths :data:`AR1_TABLE_NS` (interpolated in log n; longer windows use
    the last row, the local-to-unity scaling); columns: ``u = 1 / kappa`` from 0 (white
    noise) to 1/5.
    """
    log_ns, u_grid, table = _TABLE_LOG_NS, _TABLE_U, _TABLE_BY_U
    position = float(np.interp(math.log(min(n, AR1_TABLE_NS[-1])), log_ns, np.arange(log_ns.size)))
    row = min(int(position), log_ns.size - 2)
    weight = position - row
    values = (1.0 - weight) * table[row] + weight * table[row + 1]
    return np.asarray(np.interp(1.0 / kappa, u_grid, values), dtype=np.float64)


_TABLE_LOG_NS: FloatArray = np.log(np.asarray(AR1_TABLE_NS, dtype=np.float64))
_TABLE_U: FloatArray = np.concatenate(([0.0], 1.0 / np.asarray(AR1_TABLE_KAPPAS[::-1])))
_TABLE_BY_U: FloatArray = np.concatenate(
    (np.asarray(AR1_TABLE)[:, :1], np.asarray(AR1_TABLE)[:, :0:-1]), axis=1
)
"""The stored table with columns by ascending ``u = 1 / kappa`` (white noise first)."""


def ar1_table(
    ns: tuple[int, ...], kappas: tuple[float, ...], b: float = 1.0, alpha: float = 0.05
) -> list[list[float]]:
    """Rows ``[c(n, phi=0), c(n, 1 - kappa_1 / n), ...]`` (phi clipped at 0) per n.

    How :data:`AR1_TABLE` was made: ``ar1_table(AR1_TABLE_NS, AR1_TABLE_KAPPAS)``.
    """
    rows = []
    for n in ns:
        white = _ar1_critical_value(n, 0.0, b, alpha)
        rows.append(
            [white]
            + [
                _ar1_critical_value(n, max(0.0, 1.0 - k / n), b, alpha) if k < n else white
                for k in kappas
            ]
        )
    return rows


@functools.lru_cache(maxsize=64)
def _ar1_critical_grid(n: int, b: float, alpha: float) -> tuple[FloatArray, FloatArray]:
    """Grid of AR(1) coefficients (ascending, from 0) and their exact critical values."""
    phis = np.unique(np.concatenate(([0.0], np.clip(1.0 - np.array(_AR1_KAPPAS) / n, 0.0, 1.0))))
    phis = phis[(phis == 0.0) | (phis <= 1.0 - _MIN_KAPPA / n + 1e-12)]
    values = np.array([_ar1_critical_value(n, float(phi), b, alpha) for phi in phis])
    return phis, np.maximum.accumulate(values)


def _ar1_critical_value(n: int, phi: float, b: float, alpha: float) -> float:
    """The c with ``P(|t| > c) = alpha`` for Gaussian AR(1) samples with coefficient phi.

    ``x = L z`` (``L L' = Sigma_phi``), ``t^2 = (v'z)^2 / z'Hz`` with ``v = L'1 / sqrt(n)``
    and ``H = L' C K C L / n``; in the eigenbasis of H, ``Q = (a'w)^2 - c^2 sum d_i w_i^2``
    and its characteristic function is
    ``prod_i (1 + 2iuc^2 d_i)^(-1/2) (1 - 2iu sum_i a_i^2 / (1 + 2iuc^2 d_i))^(-1/2)``
    (matrix determinant lemma), inverted by Gil-Pelaez.
    """
    spectrum = _ar1_spectrum(n, phi, b)

    def excess(c: float) -> float:
        return _rank_one_exceedance(c, *spectrum) - alpha

    return solve_critical(excess, alpha, xtol=1e-8, rtol=1e-10)


@functools.lru_cache(maxsize=128)
def _ar1_spectrum(
    n: int, phi: float, b: float
) -> tuple[FloatArray, FloatArray, float, float, float, float]:
    """Top eigenvalues d and weights a^2 of ``Q``, plus the moments of the small rest.

    Returns (d_top, a2_top, sum d_rest, sum d_rest^2, sum a2_rest, sum a2_rest d_rest).
    """
    lags = np.abs(np.subtract.outer(np.arange(n), np.arange(n))).astype(np.float64)
    kernel = np.clip(1.0 - lags / max(1.0, b * n), 0.0, None)
    centring = np.eye(n) - 1.0 / n
    gram = centring @ kernel @ centring / n
    factor = _ar1_factor(n, phi)
    d, vectors = np.linalg.eigh(factor.T @ gram @ factor)
    a2 = (vectors.T @ (factor.T @ np.ones(n) / math.sqrt(n))) ** 2
    order = np.argsort(d)[::-1]
    d, a2 = np.clip(d[order], 0.0, None), a2[order]
    top, rest = slice(0, _EXACT_TERMS), slice(_EXACT_TERMS, None)
    return (
        d[top],
        a2[top],
        float(d[rest].sum()),
        float((d[rest] ** 2).sum()),
        float(a2[rest].sum()),
        float((a2[rest] * d[rest]).sum()),
    )


def _ar1_factor(n: int, phi: float) -> FloatArray:
    """Lower-triangular L with ``L L' = Sigma_phi`` in closed form (no Cholesky).

    ``x_0 = z_0 / sqrt(1 - phi^2)``, ``x_t = phi x_{t-1} + z_t``: ``L[t, s] = phi^(t - s)``
    for ``1 <= s <= t`` and ``L[t, 0] = phi^t / sqrt(1 - phi^2)``.
    """
    t = np.arange(n)
    diff = np.subtract.outer(t, t).astype(np.float64)
    factor = np.where(diff >= 0, phi ** np.maximum(diff, 0.0), 0.0)
    factor[:, 0] /= math.sqrt(1.0 - phi * phi)
    return np.asarray(factor, dtype=np.float64)


def _rank_one_exceedance(
    c: float, d: FloatArray, a2: FloatArray, d1: float, d2: float, a0: float, a1: float
) -> float:
    """``P(Q > 0)`` for ``Q = (a'w)^2 - c^2 sum_i d_i w_i^2`` by Gil-Pelaez.

    Eigenvalues beyond the top ones enter to second order in u (their ``c^2 u d`` is
    tiny wherever the integrand is not): ``log(1 + x) ~ x - x^2 / 2``.
    """
    c2 = c * c

    def im_cf(u: FloatArray) -> FloatArray:
        cu = (2j * c2) * u[:, None]
        m = 1.0 + cu * d
        s = np.sum(a2 / m, axis=-1) + a0 - cu[:, 0] * a1
        log_det = np.sum(np.log(m), axis=-1) + cu[:, 0] * d1 + 2.0 * (u * c2) ** 2 * d2
        log_cf = -0.5 * log_det - 0.5 * np.log(1.0 - 2j * u * s)
        return np.asarray(np.exp(log_cf).imag)

    rates = np.concatenate(
        (2.0 * c2 * d[:1], [2.0 * (float(np.sum(a2)) + a0)], 2.0 * c2 * d[d > 1e-3 * d[0]][-1:])
    )
    mean = float(np.sum(a2) + a0 - c2 * (np.sum(d) + d1))
    return gil_pelaez_exceedance(im_cf, rates, mean)
