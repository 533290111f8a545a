"""Block-length rules: the paper's n^(1/3) and Politis-White's automatic selection.

Agreement with arch. :func:`optimal_block_length` and arch's
``arch.bootstrap.optimal_block_length`` (9.0) share every constant (K_n, m_max, the band
2 sqrt(log10(n) / n), b_max, the flat-top window, D_CB = (4/3) sigma^4 and D_SB = 2 sigma^4)
and the autocovariances that enter G and D; they differ only in the autocorrelations
that pick M. [PW04] (section 3.2, after Politis 2003) uses rho_k = R(k) / R(0) with
R(k) = n^-1 sum_{t=1}^{n-k} (x_t - mean)(x_{t+k} - mean), and so does rlci. arch divides
|sum_t e_t e_{t+k}| (n - k terms) by the root of two sums of squares over n - k - 1 terms,
which inflates |rho_k| by roughly n / (n - k - 1): lags that are inside the band for [PW04]
can be outside it for arch, which then picks a later m-hat and another M. Patton's MATLAB
code, the authors' reference, uses a third variant (Pearson correlations on a sample
shortened by m_max). On 20,000 Gaussian AR(1) and ARMA(1,1) series (500 per setting;
n = 30, 100, 400, 1000; phi from -0.5 to 0.95) the two b_opt agree to 1e-9 on 90.8% of the
series (n = 30: 48-94% per setting; n = 100: 83-99%; n = 400: 94-99.8%; n = 1000:
95-100%), the rounded lengths on 93.5%. In a plain transcription of the rule, arch's
rho_k reproduces arch and [PW04]'s reproduces rlci on every one of 3,600 further series
(n = 30, 100, 400): the difference is arch's normalisation, and rlci keeps the paper's.
Both take m-hat as the first lag of a quiet run of K_n lags and let the runs end at lag
m_max - 1 (Patton's code lets them end at m_max), so that is no source of difference.

References
----------
.. [PW04] D. N. Politis and H. White (2004), "Automatic block-length selection for the
   dependent bootstrap", Econometric Reviews 23(1), 53-70.
.. [PPW09] A. Patton, D. N. Politis and H. White (2009), "Correction to 'Automatic
   block-length selection for the dependent bootstrap'", Econometric Reviews 28(4), 372-375.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Literal, TypeAlias, TypeVar

import numpy as np
import numpy.typing as npt

from rlci._typing import FloatArray, IntArray
from rlci._validation import check_choice, check_samples, time_axis_last
from rlci.stats._core import power_of_two_scale, window_mean

_ArrayT = TypeVar("_ArrayT", FloatArray, IntArray)

BlockLengthBootstrap: TypeAlias = Literal["circular", "stationary"]

BLOCK_LENGTH_BOOTSTRAPS: tuple[str, ...] = ("circular", "stationary")
"""Bootstraps :func:`optimal_block_length` has a length for (arch's column names)."""

_D_FACTOR: dict[str, float] = {"circular": 4.0 / 3.0, "stationary": 2.0}
"""D = factor * sigma^4 of [PPW09]: D_CB for the circular (and moving) block bootstrap,
D_SB for the stationary bootstrap."""


def paper_block_length(n: int) -> int:
    """The paper's rule (section 3.2.1, after Hall et al. 1995): round(n^(1/3)), at least 1.

    ``n`` is a window length: a positive integer (ValueError or TypeError naming it).
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise TypeError(f"n must be an integer window length; got {type(n).__name__} {n!r}")
    if n < 1:
        raise ValueError(f"n must be a positive window length; got {n!r}")
    cube_root: float = float(n) ** (1.0 / 3.0)
    return max(1, round(cube_root))


def _autocovariances(centred: FloatArray, max_lag: int) -> FloatArray:
    """gamma_k = n^-1 sum_t e_t e_{t+k} for k = 0..max_lag, per row of (K, n) centred data."""
    n = centred.shape[-1]
    gammas = np.empty((centred.shape[0], max_lag + 1))
    for lag in range(max_lag + 1):
        gammas[:, lag] = np.einsum("ij,ij->i", centred[:, lag:], centred[:, : n - lag]) / n
    return gammas


def _first_quiet_lag(abs_rho: FloatArray, critical: float, kn: int) -> IntArray:
    """PW04's m-hat: the first lag L >= 1 with rho_L..rho_{L+kn-1} all below ``critical``.

    0 where there is none. As in arch (and Patton's code), the last lag m_max is computed
    but never starts or ends a window: windows end at lag m_max - 1.
    """
    quiet = (abs_rho < critical).astype(np.intp)
    run_sums = np.cumsum(quiet, axis=-1)  # run_sums[:, k] = quiet lags among 0..k
    padded = np.concatenate([np.zeros((quiet.shape[0], 1), np.intp), run_sums], axis=-1)
    max_lag = abs_rho.shape[-1] - 1
    firsts = np.arange(1, max_lag - kn + 1)  # windows [L, L + kn - 1], L + kn - 1 <= m_max - 1
    if firsts.size == 0:
        return np.zeros(quiet.shape[0], np.intp)
    window = padded[:, firsts + kn] - padded[:, firsts]
    full = window == kn
    found = full.any(axis=-1)
    return np.where(found, firsts[np.argmax(full, axis=-1)], 0)


def _flat_top(t: FloatArray) -> FloatArray:
    """PW04's trapezoidal flat-top lag window: 1 on |t| <= 1/2, 2(1 - |t|) up to 1, else 0."""
    return np.clip(2.0 * (1.0 - np.abs(t)), 0.0, 1.0)


def _unit_scale(samples: FloatArray) -> FloatArray:
    """Centred rows (K, n) divided by a power of two near their largest magnitude.

    b_opt is invariant to the scale of the data, and its autocovariances are squares: at
    scales beyond ~1e154 they overflow and below ~1e-162 they vanish. The power-of-two
    scale is exact, so rows of ordinary scale give the same b_opt.
    """
    scale = power_of_two_scale(np.abs(samples).max(axis=-1, initial=0.0))
    scaled = samples / scale[:, None]
    centred: FloatArray = scaled - window_mean(scaled)[:, None]
    return centred


def _optimal_block_length_rows(samples: FloatArray, d_factor: float = 4.0 / 3.0) -> FloatArray:
    """Politis-White (2004) optimal block length of the circular/moving block bootstrap.

    With the Patton-Politis-White (2009) correction, per row of ``samples`` (K, n):

    .. math::

        b_{opt} = \\left(\\frac{2 G^2}{D}\\right)^{1/3} n^{1/3}, \\quad
        G = \\sum_{|k| \\le M} \\lambda(k/M) |k| \\hat\\gamma_k, \\quad
        D = \\tfrac{4}{3} \\Big(\\sum_{|k| \\le M} \\lambda(k/M) \\hat\\gamma_k\\Big)^2,

    with lambda the flat-top window, M = min(2 max(m-hat, 1), m_max) where m-hat is the first
    lag after which K_n = max(5, floor(log10 n)) consecutive autocorrelations lie inside
    +-2 sqrt(log10(n)/n), m_max = ceil(sqrt(n)) + K_n (m_max itself when there is no such
    lag), and b_opt capped at ceil(min(3 sqrt(n), n/3)). D = (4/3) sigma^4 (``d_factor``
    4/3) is the corrected constant of [PPW09] for the circular bootstrap, which the moving
    block bootstrap shares; D = 2 sigma^4 gives the stationary bootstrap's mean block
    length. The tuning constants follow Patton's code as arch does; autocorrelations are
    gamma_k / gamma_0 as in [PW04] (arch normalises them otherwise and can pick another M:
    see the module docstring). Returns the real-valued b_opt (K,); a constant series
    gives 0.
    """
    n = samples.shape[-1]
    centred = _unit_scale(samples)
    kn = max(5, int(math.log10(n)))
    max_lag = min(math.ceil(math.sqrt(n)) + kn, n - 1)
    gammas = _autocovariances(centred, max_lag)
    gamma0 = gammas[:, :1]
    safe0 = np.where(gamma0 > 0.0, gamma0, 1.0)
    abs_rho = np.abs(gammas) / safe0
    quiet_lag = _first_quiet_lag(abs_rho, 2.0 * math.sqrt(math.log10(n) / n), kn)
    bandwidth = np.where(quiet_lag > 0, 2 * np.maximum(quiet_lag, 1), max_lag)
    bandwidth = np.minimum(bandwidth, max_lag)
    lags = np.arange(1, max_lag + 1)
    weights = _flat_top(lags[None, :] / bandwidth[:, None])
    g = 2.0 * np.sum(weights * lags * gammas[:, 1:], axis=-1)
    long_run = gammas[:, 0] + 2.0 * np.sum(weights * gammas[:, 1:], axis=-1)
    d = d_factor * long_run**2
    safe_d = np.where(d > 0.0, d, 1.0)
    b_opt = np.where(d > 0.0, (2.0 * g**2 / safe_d) ** (1.0 / 3.0) * n ** (1.0 / 3.0), 0.0)
    capped: FloatArray = np.minimum(b_opt, math.ceil(min(3.0 * math.sqrt(n), n / 3.0)))
    return capped


def _per_series(
    samples: npt.ArrayLike, axis: object, rule: Callable[[FloatArray], _ArrayT]
) -> _ArrayT:
    """Validate ``samples`` (time along ``axis``) and apply the (K, n) -> (K,) ``rule``."""
    array = check_samples(time_axis_last(samples, axis))
    per_row = rule(array.reshape(-1, array.shape[-1]))
    return per_row.reshape(array.shape[:-1])


def auto_block_lengths_rows(rows: FloatArray) -> IntArray:
    """:func:`auto_block_lengths` of validated windows (K, n), without the checks."""
    n = rows.shape[-1]
    # b_opt <= ceil(n / 3) <= n // 2 for n >= 2: the clip only makes two blocks explicit
    return np.clip(np.rint(_optimal_block_length_rows(rows)), 1, n // 2).astype(np.intp)


def auto_block_lengths(samples: npt.ArrayLike, *, axis: int = -1) -> IntArray:
    """The integer block lengths ``bootstrap_interval(..., block_length="auto")`` uses.

    ``clip(round(b_opt), 1, n // 2)`` per series (so that every resample has at least
    two blocks), with ``b_opt`` the Politis-White (2004)
    length with the Patton-Politis-White (2009) correction of
    :func:`optimal_block_length`; a constant series (``b_opt = 0``) gets 1.

    Parameters
    ----------
    samples : array_like
        Series with time along ``axis``; finite, n >= 2.
    axis : int
        The time axis (-1 by default, scipy's convention); the other axes are the batch.

    Returns
    -------
    ndarray of intp, the shape of samples without its time axis
        Block lengths in [1, n // 2].

    Examples
    --------
    >>> import numpy as np
    >>> from rlci.stats import auto_block_lengths
    >>> auto_block_lengths(np.ones((2, 50))).tolist()
    [1, 1]
    """
    return _per_series(samples, axis, auto_block_lengths_rows)


def optimal_block_length(
    samples: npt.ArrayLike, *, bootstrap: BlockLengthBootstrap = "circular", axis: int = -1
) -> FloatArray:
    """Politis-White (2004) block length, Patton-Politis-White (2009) corrected, per series.

    Parameters
    ----------
    samples : array_like
        Series with time along ``axis``; finite, n >= 2.
    bootstrap : {"circular", "stationary"}
        The bootstrap the length is for (arch's two columns): "circular", the block
        length of the circular and of the moving block bootstrap (D_CB = (4/3) sigma^4),
        the one ``block_length="auto"`` uses; "stationary", the mean block length of
        Politis & Romano's stationary bootstrap (D_SB = 2 sigma^4), (2/3)^(1/3) = 0.874
        times the circular one below the cap.
    axis : int
        The time axis (-1 by default, scipy's convention); the other axes are the batch.

    Returns
    -------
    ndarray of float64, the shape of samples without its time axis
        The real-valued b_opt (see :func:`_optimal_block_length_rows` for the formula and
        the tuning constants, and the module docstring for how it compares with arch's);
        ``bootstrap_interval(..., block_length="auto")`` uses the circular one rounded,
        clipped to [1, n // 2] (:func:`auto_block_lengths`).
    """
    factor = _D_FACTOR[check_choice(bootstrap, "bootstrap", BLOCK_LENGTH_BOOTSTRAPS)]
    return _per_series(samples, axis, lambda rows: _optimal_block_length_rows(rows, factor))
