"""Tail probabilities of Gaussian quadratic forms and the critical-value solve (numpy/scipy).

Holds the numerics shared by the fixed-b critical values of :mod:`rlci.stats._fixed_b`
and their AR(1) calibration in :mod:`rlci.stats._fixed_b_calibration`:
``P(sum_j w_j Z_j^2 > 0)`` for iid standard normal ``Z_j`` (Imhof 1961), the
Gil-Pelaez (1951) inversion of a characteristic function into ``P(Q > 0)`` by
Gauss-Legendre quadrature in ``log u``, and the bracketed Brent solve of
``P(|t| > c) = alpha`` for ``c``.

References
----------
Imhof, J. P. (1961). Computing the distribution of quadratic forms in normal variables.
    Biometrika 48(3/4), 419-426.
Gil-Pelaez, J. (1951). Note on the inversion theorem. Biometrika 38(3/4), 481-482.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from rlci._typing import FloatArray


def solve_critical(
    excess: Callable[[float], float], alpha: float, *, xtol: float, rtol: float
) -> float:
    """The root c of the decreasing ``excess(c) = P(|t| > c) - alpha``, bracketed from z/2.

    The bracket starts at ``[z_{1-alpha/2} / 2, z_{1-alpha/2}]`` and its upper end doubles
    until ``excess`` is no longer positive; Brent's method then solves to ``xtol``/``rtol``.
    scipy is imported here, on the first solve: the stored critical values of the default
    level need none, and importing scipy.stats and scipy.optimize takes about a second.
    """
    from scipy import optimize, stats

    low = float(stats.norm.ppf(1.0 - alpha / 2.0)) * 0.5
    high = 2.0 * low
    while excess(high) > 0.0:
        high *= 2.0
    return float(optimize.brentq(excess, low, high, xtol=xtol, rtol=rtol))


def imhof_exceedance(weights: FloatArray) -> float:
    """``P(sum_j w_j Z_j^2 > 0)`` for iid standard normal Z_j (Imhof 1961, eq. 3.2, x = 0).

    The characteristic function ``prod_j (1 - 2i w_j u)^(-1/2)`` inverted by
    :func:`gil_pelaez_exceedance`; its modulus is taken as a sum of logs so that
    hundreds of weights never overflow a product.
    """
    w = np.asarray(weights, dtype=np.float64)

    def im_cf(u: FloatArray) -> FloatArray:
        wu = 2.0 * np.multiply.outer(u, w)
        log_modulus = -0.25 * np.sum(np.log1p(wu * wu), axis=-1)
        return np.asarray(np.exp(log_modulus) * np.sin(0.5 * np.sum(np.arctan(wu), axis=-1)))

    return gil_pelaez_exceedance(im_cf, 2.0 * np.abs(w), float(np.sum(w)))


_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(24)
"""Gauss-Legendre rule on [-1, 1] used on every piece of the Gil-Pelaez integral."""


def gil_pelaez_exceedance(
    im_cf: Callable[[FloatArray], FloatArray], rates: FloatArray, mean: float
) -> float:
    """``P(Q > 0) = 1/2 + (1/pi) int_0^inf Im(phi_Q(u)) / u du`` (Gil-Pelaez 1951).

    ``im_cf`` maps an array of u to ``Im(phi_Q(u))``; ``rates`` are the scales at which
    ``phi_Q`` turns (``2 |w_j|`` for a term ``w_j Z_j^2``) and ``mean`` is ``E[Q]``. The
    integral is taken in ``s = log u``, where ``Im(phi_Q(e^s))`` is smooth and does not
    oscillate: a 24-point Gauss-Legendre rule on pieces of 1 from ``s_lo`` to ``s_1``,
    where the rates' root sum of squares times u is e^-2, of 1/4 from there to 2 above
    ``-log`` of the smallest rate (where ``phi_Q`` turns), then of 10 up to 100 further
    (there ``phi_Q`` is a power of u, and with two or more terms ``|phi_Q| < e^-50`` at
    the end); ``s_lo = s_1 - 28``. Below the start, ``Im(phi_Q(u)) = u E[Q] + O(u^3)``
    is integrated in closed form. A tail probability is the small difference of 1/2 and
    the integral over pi, so its absolute error (about 1e-16) bounds the relative error
    of a small level: below 1e-3 of ``min(alpha, 1 - alpha)`` down to 1e-12.
    """
    positive = rates[rates > 0.0]
    # Below ``first`` every term's (rate u)^2, and their sum, is under e^-4: phi_Q is smooth.
    first = -0.5 * math.log(float(np.sum(positive**2))) - 2.0
    last = -math.log(float(positive.min())) + 2.0
    low = first - 28.0
    edges = np.concatenate(
        (
            np.arange(low, first, 1.0),
            np.arange(first, last, 0.25),
            last + np.arange(0.0, 101.0, 10.0),
        )
    )
    centres, halves = 0.5 * (edges[1:] + edges[:-1]), 0.5 * (edges[1:] - edges[:-1])
    nodes = (centres[:, None] + halves[:, None] * _GAUSS_NODES).ravel()
    weights = (halves[:, None] * _GAUSS_WEIGHTS).ravel()
    total = mean * math.exp(low) + float(np.sum(weights * im_cf(np.exp(nodes))))
    return 0.5 + total / math.pi
