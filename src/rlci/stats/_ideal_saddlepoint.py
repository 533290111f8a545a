"""The saddlepoint route of the ideal block bootstrap, compiled (numba), and its normal quantile.

:func:`saddlepoint_quantile` is the route of :func:`rlci.stats._ideal_kernels.quantiles_into`
for windows whose resample mean is not too skewed: the Lugannani-Rice saddlepoint in
Barndorff-Nielsen's r* form (:mod:`rlci.stats._saddlepoint`), solved for r* = z by a
safeguarded Newton iteration; a root not found is NaN, and the caller then takes the grid
convolution. :func:`normal_quantile` gives z (CPython's AS241, bitwise).

A name in parentheses in a kernel's docstring is the function of the numpy oracle
(tests/stats/ideal_reference.py) that the kernel transcribes.
"""

from __future__ import annotations

import math

import numpy as np

from rlci._jit import compiled
from rlci._typing import FloatArray

_MAX_ITERATIONS = 8
"""Newton steps at most; the iteration typically converges in 2-3, and a root not found
by then goes to the grid convolution (it is then usually a lumpy distribution)."""

_TOLERANCE = 1e-2
"""|r*(t) - z| below which one last Newton step, taken in x, ends the search (z is a
standard-normal quantile; that step's error is of the order of this squared)."""

_SMALL_W = 1e-5
"""Below this |w|, r* uses its limit w + kappa_3 / (6 kappa_2^{3/2}) (0/0 otherwise)."""


_jit = compiled(error_model="numpy")  # IEEE division (inf, NaN), as numpy


# fmt: off
@_jit
def normal_quantile(p: float) -> float:
    """Phi^{-1}(p) by Wichura's AS241, in CPython's order (bitwise NormalDist().inv_cdf)."""
    q = p - 0.5
    if math.fabs(q) <= 0.425:
        r = 0.180625 - q * q
        num = (((((((2.5090809287301226727e+3 * r +
                     3.3430575583588128105e+4) * r +
                     6.7265770927008700853e+4) * r +
                     4.5921953931549871457e+4) * r +
                     1.3731693765509461125e+4) * r +
                     1.9715909503065514427e+3) * r +
                     1.3314166789178437745e+2) * r +
                     3.3871328727963666080e+0) * q
        den = (((((((5.2264952788528545610e+3 * r +
                     2.8729085735721942674e+4) * r +
                     3.9307895800092710610e+4) * r +
                     2.1213794301586595867e+4) * r +
                     5.3941960214247511077e+3) * r +
                     6.8718700749205790830e+2) * r +
                     4.2313330701600911252e+1) * r +
                     1.0)
        return 0.0 + (num / den) * 1.0
    r = p if q <= 0.0 else 1.0 - p
    r = math.sqrt(-math.log(r))
    if r <= 5.0:
        r = r - 1.6
        num = (((((((7.7454501427834140764e-4 * r +
                     2.2723844989269184583e-2) * r +
                     2.4178072517745061177e-1) * r +
                     1.2704582524523683826e+0) * r +
                     3.6478483247632045605e+0) * r +
                     5.7694972214606914055e+0) * r +
                     4.6303378461565452959e+0) * r +
                     1.4234371107496835773e+0)
        den = (((((((1.0507500716444168432e-9 * r +
                     5.4759380849953449460e-4) * r +
                     1.5198666563616457197e-2) * r +
                     1.4810397642748007459e-1) * r +
                     6.8976733498510000455e-1) * r +
                     1.6763848301838038494e+0) * r +
                     2.0531916266377588219e+0) * r +
                     1.0)
    else:
        r = r - 5.0
        num = (((((((2.0103343992922881327e-7 * r +
                     2.7115555687434875782e-5) * r +
                     1.2426609473880784386e-3) * r +
                     2.6532189526576123093e-2) * r +
                     2.9656057182850489123e-1) * r +
                     1.7848265399172913358e+0) * r +
                     5.4637849111641143699e+0) * r +
                     6.6579046435011037772e+0)
        den = (((((((2.0442631033899397856e-15 * r +
                     1.4215117583164458887e-7) * r +
                     1.8463183175100546818e-5) * r +
                     7.8686913114561329059e-4) * r +
                     1.4875361290850614853e-2) * r +
                     1.3692988092273580531e-1) * r +
                     5.9983220655588793769e-1) * r +
                     1.0)
    x = num / den
    if q < 0.0:
        x = -x
    return 0.0 + x * 1.0
# fmt: on


@_jit
def saddlepoint_quantile(c: FloatArray, n_blocks: int, skew: float, z: float) -> float:
    """The root x = kappa'(theta) of r*(theta) = z (_saddlepoint_quantile); NaN if unsolved.

    ``c`` are the standardised block means, ``skew`` rho_3 / 6. One pass over ``c`` per
    step gives kappa, kappa', kappa'' and kappa''' of kappa(theta) = log mean_j
    exp(theta c_j); then as _evaluate and _newton_step, in scalars.
    """
    m = float(n_blocks)
    n_values = float(c.size)
    root_m = math.sqrt(m)
    shifted = (z - skew) / root_m
    theta = shifted * (1.0 - 2.0 * skew * (z - skew))
    if z < skew:  # r*(0) = rho_3 / 6: the root lies on the side of 0 where z is
        low, high = -np.inf, 0.0
    else:
        low, high = 0.0, np.inf
    for _ in range(_MAX_ITERATIONS):
        total = 0.0
        first = 0.0
        second = 0.0
        third = 0.0
        for j in range(c.size):
            weight = math.exp(theta * c[j])
            total += weight
            weighted = weight * c[j]
            first += weighted
            weighted *= c[j]
            second += weighted
            third += weighted * c[j]
        mean = first / total
        second /= total
        third /= total
        variance = max(second - mean * mean, 0.0)
        cumulant3 = third - mean * (3.0 * second - 2.0 * mean * mean)
        kappa = math.log(total / n_values)
        w_squared = max(2.0 * m * (theta * mean - kappa), 0.0)
        w = math.copysign(math.sqrt(w_squared), theta)
        root_variance = math.sqrt(m * variance)
        u = theta * root_variance
        if abs(w) < _SMALL_W:
            r_star = w + skew
            slope = root_variance
        else:
            ratio = u / w
            log_ratio = math.log(ratio) if ratio > 0.0 else (-np.inf if ratio == 0.0 else np.nan)
            r_star = w + log_ratio / w
            dw = m * theta * variance / w
            du = root_variance + theta * m * cumulant3 / (2.0 * root_variance)
            slope = dw * (1.0 - (1.0 + log_ratio) / w_squared) + du / (u * w)
        residual = r_star - z
        if abs(residual) < _TOLERANCE and slope > 0.0:
            # the last Newton step, taken in x: kappa' + kappa'' d + kappa''' d^2 / 2
            last = -residual / slope
            return mean + last * (variance + 0.5 * last * cumulant3)
        # past the valid range (slope <= 0) a point counts as beyond the root, on its side
        invalid = not (slope > 0.0) or not math.isfinite(residual)
        below = (theta < 0.0) if invalid else (residual < 0.0)
        if below:
            low = max(low, theta)
        else:
            high = min(high, theta)
        newton = theta - residual / slope
        limit = max(abs(theta), 1.0 / root_m)  # at most doubling |theta| per step
        if newton < theta - limit:
            newton = theta - limit
        elif newton > theta + limit:
            newton = theta + limit
        if not invalid and newton > low and newton < high:
            theta = newton
        elif math.isfinite(low) and math.isfinite(high):
            theta = 0.5 * (low + high)
        elif math.isfinite(low):
            theta = low + limit
        else:
            theta = high - limit
        if high - low <= 1e-12 * max(1.0, abs(theta)):
            return np.nan  # the bracket shrank to nothing: r* jumps over z there
    return np.nan
