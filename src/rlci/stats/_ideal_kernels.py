"""The ideal (B -> infinity) block bootstrap, compiled (numba): the one implementation.

:func:`ideal_window_interval` is :func:`rlci.stats.bootstrap_interval` with
``n_resamples=None`` for one window, for other kernels to call: the same centring and
power-of-two rescaling (:mod:`rlci.stats._core`), the same standardisation of the block
means and the same three routes, rules and constants (described in
:mod:`rlci.stats._saddlepoint`, whose batch functions loop :func:`rows_quantiles`):

- exact, when C(N + M - 1, M) <= EXACT_MAX_MULTISETS: the quantile of the multinomial
  distribution over multisets, with the midpoint on flats of F;
- the grid convolution, when |rho_3| > SKEW_LIMIT or a saddlepoint root is not found;
- the Lugannani-Rice saddlepoint (r* form) otherwise, by the same safeguarded Newton
  iteration (same start, brackets, step limits, tolerance and final step in x).

The exact route walks the multisets in increasing order of their sums instead of
enumerating them all: every non-decreasing index sequence i_1 <= ... <= i_M of the sorted
block means except (0, ..., 0) has one parent, itself with its first non-zero index
decreased by one, whose sum is no larger; so each sequence has at most two children (set
the last leading zero to 1, or increase the first non-zero index) and a heap of the
frontier pops the multisets in sorted order of their sums, each once, with its
multinomial weight M! / prod c_j! updated by one ratio per step. The walk stops at the
atom where the integer mass reaches p N^M (and peeks at the next atom for the flat
rule), so it visits about p C multisets from the nearer tail (about 5% of them at
p = 0.025) instead of all C. Ties need no care: the quantile and the flat rule depend on
the atoms only through F, not on the order of equal atoms.

Against the numpy code of 0.2.0 (tests/stats/ideal_reference.py, the tests' oracle): the
window mean (numpy's pairwise sum), centring, block means, the rescaling and the normal
quantile (CPython's AS241) are transcribed in the same order and are bitwise the same.
The rest agrees to round-off, not bitwise: sums of squares and moments here are plain
loops where numpy's einsum sums by SIMD lanes with fused multiply-adds; the exact route's
atoms are sums built along the walk where numpy multiplied by BLAS; exponentials come
from libm where numpy has its own SIMD routine; and the convolution uses a radix-2 FFT
of its own where numpy used pocketfft at a 2^a 3^b 5^c length. Measured over AR(1),
lognormal, t2 and few-extreme-block windows of n = 10..100 (some 40,000 intervals): at
most 3e-14 of the interval's width on the exact route, 1e-14 on the saddlepoint and
1.2e-13 on the grid.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rlci._typing import FloatArray
from rlci.stats._core import FLOAT_MAX, HUGE_MAGNITUDE, SAFE_MAGNITUDE

EXACT_MAX_MULTISETS = 4096
"""Largest C(N + M - 1, M) for which the distribution of T* is enumerated exactly."""

SKEW_LIMIT = 0.7
"""Windows whose resample mean has |skewness| = |mean(c^3)| / sqrt(M) above this (c the
standardised block means) take the grid convolution instead of the saddlepoint: there a few
extreme block means make the distribution lumpy (picked 0, 1, 2, ... times), which the
saddlepoint smooths over by up to several per cent of the interval width."""

_SAFE_SQUARES_LOW, _SAFE_SQUARES_HIGH = 2.0**-900, 2.0**900
"""Sums of squared deviations in this range are standardised without a prescale."""

_GRID_STEP = 0.02
"""Grid spacing of the convolution fallback, in standard deviations of the block means."""

_MAX_ITERATIONS = 8
"""Newton steps at most; the iteration typically converges in 2-3, and a root not found
by then goes to the grid convolution (it is then usually a lumpy distribution)."""

_TOLERANCE = 1e-2
"""|r*(t) - z| below which one last Newton step, taken in x, ends the search (z is a
standard-normal quantile; that step's error is of the order of this squared)."""

_SMALL_W = 1e-5
"""Below this |w|, r* uses its limit w + kappa_3 / (6 kappa_2^{3/2}) (0/0 otherwise)."""

ROUTE_DEGENERATE = 0
"""Constant window, or block means all equal: T* is a point, the interval has zero width."""
ROUTE_EXACT = 1
"""The quantiles come from the exact multinomial distribution of the multisets."""
ROUTE_SADDLEPOINT = 2
"""The quantiles come from the Lugannani-Rice saddlepoint."""
ROUTE_CONVOLUTION = 3
"""The quantiles come from the M-fold convolution on a grid."""

METHOD_BASIC = 0
"""``method`` code of the basic interval: (2 mean - T*_{1-alpha/2}, 2 mean - T*_{alpha/2})."""
METHOD_PERCENTILE = 1
"""``method`` code of the percentile interval: (T*_{alpha/2}, T*_{1-alpha/2})."""

_PW_BLOCKSIZE = 128  # numpy's pairwise-summation block

_jit = numba.njit(cache=True, error_model="numpy")  # IEEE division (inf, NaN), as numpy
_inline = numba.njit(cache=True, error_model="numpy", inline="always")  # no call, no refcounts


# --------------------------------------------------------------------------- arithmetic


@_jit
def _pairwise_leaf(values: FloatArray, start: int, count: int) -> float:
    """numpy's pairwise sum of at most 128 values: 8 running sums, then the rest in turn."""
    if count < 8:
        total = 0.0
        for i in range(start, start + count):
            total += values[i]
        return total
    at = start
    r0, r1, r2, r3 = values[at], values[at + 1], values[at + 2], values[at + 3]
    r4, r5, r6, r7 = values[at + 4], values[at + 5], values[at + 6], values[at + 7]
    i = 8
    stop = count - count % 8
    while i < stop:
        at = start + i
        r0 += values[at]
        r1 += values[at + 1]
        r2 += values[at + 2]
        r3 += values[at + 3]
        r4 += values[at + 4]
        r5 += values[at + 5]
        r6 += values[at + 6]
        r7 += values[at + 7]
        i += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < count:
        total += values[start + i]
        i += 1
    return float(total)


@_jit
def _pairwise_sum(values: FloatArray, start: int, count: int) -> float:
    """sum(values[start:start + count]) in numpy's pairwise order (bitwise np.sum).

    numpy halves a range of more than 128 values (the first half a multiple of 8) and adds
    the halves' sums; the halving is walked here with an explicit stack (a recursive
    function would not survive numba's cache).
    """
    if count <= _PW_BLOCKSIZE:
        return _pairwise_leaf(values, start, count)
    starts = np.empty(64, dtype=np.int64)
    counts = np.empty(64, dtype=np.int64)
    stages = np.zeros(64, dtype=np.int64)
    sums = np.empty(64)
    top = 0
    n_sums = 0
    starts[0], counts[0] = start, count
    while top >= 0:
        s, c = starts[top], counts[top]
        half = c // 2
        half -= half % 8
        if c <= _PW_BLOCKSIZE:
            sums[n_sums] = _pairwise_leaf(values, s, c)
            n_sums += 1
            top -= 1
        elif stages[top] == 0:
            stages[top] = 1
            top += 1
            starts[top], counts[top], stages[top] = s, half, 0
        elif stages[top] == 1:
            stages[top] = 2
            top += 1
            starts[top], counts[top], stages[top] = s + half, c - half, 0
        else:
            n_sums -= 1
            sums[n_sums - 1] = sums[n_sums - 1] + sums[n_sums]
            top -= 1
    return float(sums[0])


@_jit
def _power_of_two(peak: float) -> float:
    """2^e with peak / 2^e in [0.5, 1), e at most 1023 (:func:`power_of_two_scale`)."""
    return math.ldexp(1.0, min(math.frexp(peak)[1], 1023))


@_jit
def _needs_rescale(peak: float) -> bool:
    """|x - mean| peaks outside (2^-100, 2^100) and not 0, or not finite (:func:`needs_rescale`)."""
    ordinary = (peak <= SAFE_MAGNITUDE) and ((peak >= 1.0 / SAFE_MAGNITUDE) or (peak == 0.0))
    return not ordinary


@_jit
def _times_scale(value: float, scale: float) -> float:
    """value * scale, finite values clamped to +-FLOAT_MAX (:func:`times_scale`)."""
    product = value * scale
    if math.isfinite(value):
        return min(max(product, -FLOAT_MAX), FLOAT_MAX)
    return product


@_jit
def _plus_offset(mean: float, offset: float) -> float:
    """mean + offset, finite offsets clamped to +-FLOAT_MAX (:func:`plus_offset`)."""
    total = mean + offset
    if math.isfinite(offset):
        return min(max(total, -FLOAT_MAX), FLOAT_MAX)
    return total


# fmt: off
@_jit
def _normal_quantile(p: float) -> float:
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


# --------------------------------------------------------------------------- standardising


@_jit
def _block_means(centred: FloatArray, block_length: int) -> FloatArray:
    """Means of the N = n - l + 1 overlapping blocks, from sequential cumulative sums (as
    np.cumsum); ``centred`` is overwritten by its cumulative sums."""
    n = centred.size
    cums = centred
    for i in range(1, n):
        cums[i] += cums[i - 1]
    means = np.empty(n - block_length + 1)
    means[0] = cums[block_length - 1] / block_length
    for j in range(1, n - block_length + 1):
        means[j] = (cums[j + block_length - 1] - cums[j - 1]) / block_length
    return means


@_jit
def _standardise(means: FloatArray) -> tuple[float, float, FloatArray]:
    """centre, scale and (b - centre) / scale (zeros when scale is 0), as _standardise."""
    count = means.size
    centre = _pairwise_sum(means, 0, count) / count
    deviations = means - centre
    squares = 0.0
    for j in range(count):
        squares += deviations[j] * deviations[j]
    prescale = 1.0
    if not (squares > _SAFE_SQUARES_LOW and squares < _SAFE_SQUARES_HIGH):
        peak = np.max(np.abs(deviations))
        if peak > 0.0:
            prescale = math.ldexp(1.0, math.frexp(peak)[1])
        deviations /= prescale
        squares = 0.0
        for j in range(count):
            squares += deviations[j] * deviations[j]
    sd = math.sqrt(squares / count)
    if sd > 0.0:
        deviations /= sd
        return centre, sd * prescale, deviations
    return centre, 0.0, deviations


@_jit
def _multiset_count_at_most(n_values: int, n_blocks: int, limit: int) -> bool:
    """C(N + M - 1, M) <= limit, by C(N - 1 + k, k) for k = 1..M (it only grows)."""
    count = 1
    for k in range(1, n_blocks + 1):
        count = count * (n_values - 1 + k) // k
        if count > limit:
            return False
    return True


# --------------------------------------------------------------------------- exact


@_inline
def _heap_push(keys: FloatArray, ids: np.ndarray, size: int, key: float, node: int) -> None:
    """Push ``node`` with ``key`` on the binary min-heap (keys, ids) holding ``size``."""
    i = size
    while i > 0:
        parent = (i - 1) >> 1
        if keys[parent] <= key:
            break
        keys[i] = keys[parent]
        ids[i] = ids[parent]
        i = parent
    keys[i] = key
    ids[i] = node


@_inline
def _heap_drop_top(keys: FloatArray, ids: np.ndarray, size: int) -> None:
    """Remove the top of the binary min-heap (keys, ids) holding ``size`` >= 1."""
    size -= 1
    key = keys[size]
    node = ids[size]
    i = 0
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        if child + 1 < size and keys[child + 1] < keys[child]:
            child += 1
        if keys[child] >= key:
            break
        keys[i] = keys[child]
        ids[i] = ids[child]
        i = child
    keys[i] = key
    ids[i] = node


@_jit
def _grown(array: np.ndarray, capacity: int) -> np.ndarray:
    """A copy of the 1-d ``array`` extended to ``capacity`` (the new entries unset)."""
    out = np.empty(capacity, dtype=array.dtype)
    out[: array.size] = array
    return out


@_jit
def _exact_quantile(values: FloatArray, n_blocks: int, p: float, upper: bool) -> float:
    """F^{-1}(p) of T* = mean of M picks from the block means, exactly (_exact_quantiles).

    ``values`` are sorted ascending. The multisets are visited in increasing order of their
    sums (see the module docstring) from the lower tail, or, for ``upper``, in decreasing
    order (increasing order of the negated values). F^{-1}(p) is the smallest atom x whose
    cumulative integer weight reaches p N^M - 1e-9 N^M; where it is p N^M (to 1e-9 N^M) and
    a larger atom follows, the midpoint of x and that atom.
    """
    n_values = values.size
    m = n_blocks
    walk = np.empty(n_values)
    for j in range(n_values):
        walk[j] = -values[n_values - 1 - j] if upper else values[j]
    total = 1.0
    for _ in range(m):
        total *= n_values  # N^M, exact while below 2^53 (C <= EXACT_MAX_MULTISETS)
    target = p * total
    tolerance = 1e-9 * total
    threshold = target - tolerance
    # node k: its index sequence sequence[k m : (k + 1) m] (sorted), its sum, its
    # multinomial weight and its first non-zero position (m: none). About 2 p C nodes are
    # made before the walk ends: start small, double when full.
    capacity = 256
    sequence = np.empty(capacity * m, dtype=np.int32)
    sums = np.empty(capacity)
    weight = np.empty(capacity, dtype=np.int64)
    lead = np.empty(capacity, dtype=np.int64)
    keys = np.empty(capacity)
    ids = np.empty(capacity, dtype=np.int64)
    for i in range(m):
        sequence[i] = 0
    sums[0] = walk[0] * m
    weight[0] = 1
    lead[0] = m
    keys[0] = sums[0]
    ids[0] = 0
    size = 1
    nodes = 1
    mass = 0.0  # the weight walked so far (below, or for ``upper`` above, the atom)
    previous = 0.0
    while size > 0:
        node = ids[0]
        _heap_drop_top(keys, ids, size)
        size -= 1
        if nodes + 2 > capacity:
            capacity *= 2
            sequence = _grown(sequence, capacity * m)
            sums = _grown(sums, capacity)
            weight = _grown(weight, capacity)
            lead = _grown(lead, capacity)
            keys = _grown(keys, capacity)
            ids = _grown(ids, capacity)
        f = lead[node]
        base = node * m
        # child 1: the last leading zero becomes 1 (c_0 = f zeros, c_1 ones follow)
        if f >= 1 and n_values >= 2:
            ones = 0
            while f + ones < m and sequence[base + f + ones] == 1:
                ones += 1
            into = nodes * m
            for i in range(m):
                sequence[into + i] = sequence[base + i]
            sequence[into + f - 1] = 1
            sums[nodes] = sums[node] + (walk[1] - walk[0])
            weight[nodes] = weight[node] * f // (ones + 1)
            lead[nodes] = f - 1
            _heap_push(keys, ids, size, sums[nodes], nodes)
            size += 1
            nodes += 1
        # child 2: the first non-zero index a goes up by one, if a occurs once (the
        # sequence stays sorted); then c_a = 1 and c_{a+1} is the run of a + 1 after it
        if f < m:
            a = sequence[base + f]
            if a + 1 < n_values and (f + 1 == m or sequence[base + f + 1] > a):
                nexts = 0
                while f + 1 + nexts < m and sequence[base + f + 1 + nexts] == a + 1:
                    nexts += 1
                into = nodes * m
                for i in range(m):
                    sequence[into + i] = sequence[base + i]
                sequence[into + f] = a + 1
                sums[nodes] = sums[node] + (walk[a + 1] - walk[a])
                weight[nodes] = weight[node] // (nexts + 1)
                lead[nodes] = f
                _heap_push(keys, ids, size, sums[nodes], nodes)
                size += 1
                nodes += 1
        w = float(weight[node])
        if upper:
            value = -sums[node] / m
            reached = total - mass  # cumulative weight up to and including this atom
            if reached - w < threshold or size == 0:
                if abs(reached - target) <= tolerance and mass > 0.0 and previous > value:
                    return float(0.5 * (value + previous))
                return float(value)
            previous = value
        else:
            value = sums[node] / m
            reached = mass + w
            if not (reached < threshold) or size == 0:
                if abs(reached - target) <= tolerance and size > 0:
                    following = keys[0] / m
                    if following > value:
                        return float(0.5 * (value + following))
                return float(value)
        mass += w
    return np.nan  # not reached: the last atom always ends the walk


# --------------------------------------------------------------------------- saddlepoint


@_jit
def _saddlepoint_quantile(c: FloatArray, n_blocks: int, skew: float, z: float) -> float:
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


# --------------------------------------------------------------------------- convolution


@_jit
def _twiddles(size: int) -> tuple[FloatArray, FloatArray]:
    """cos and -sin of 2 pi k / size for k < size / 2 (e^{-2 pi i k / size}).

    Every 16th from cos and sin directly, the rest as that one times a direct one of
    k mod 16: two roundings from exact, at a sixteenth of the trigonometric calls.
    """
    half = size // 2
    re = np.empty(half)
    im = np.empty(half)
    small_re = np.empty(16)
    small_im = np.empty(16)
    for k in range(min(16, half)):
        angle = 2.0 * math.pi * k / size
        small_re[k] = math.cos(angle)
        small_im[k] = -math.sin(angle)
    for anchor in range(0, half, 16):
        angle = 2.0 * math.pi * anchor / size
        a_re = math.cos(angle)
        a_im = -math.sin(angle)
        for k in range(anchor, min(anchor + 16, half)):
            b_re, b_im = small_re[k - anchor], small_im[k - anchor]
            re[k] = a_re * b_re - a_im * b_im
            im[k] = a_re * b_im + a_im * b_re
    return re, im


@_jit
def _complex_fft(re: FloatArray, im: FloatArray, tw_re: FloatArray, tw_im: FloatArray) -> None:
    """In-place forward DFT of (re + i im), length H a power of two, by radix-2 steps.

    ``tw_re``, ``tw_im`` are e^{-2 pi i k / (2 H)}, k < H (the H-point twiddles are every
    other one). The first two steps (twiddles 1 and -i) have no multiplications; the later
    ones go two at a time, with their twiddles copied into contiguous runs first.
    """
    size = re.size
    j = 0
    for i in range(1, size):  # bit reversal
        bit = size >> 1
        while j & bit:
            j ^= bit
            bit >>= 1
        j |= bit
        if i < j:
            re[i], re[j] = re[j], re[i]
            im[i], im[j] = im[j], im[i]
    if size >= 2:
        for a in range(0, size, 2):
            r0, i0, r1, i1 = re[a], im[a], re[a + 1], im[a + 1]
            re[a], im[a], re[a + 1], im[a + 1] = r0 + r1, i0 + i1, r0 - r1, i0 - i1
    if size >= 4:
        for a in range(0, size, 4):
            r0, i0, r2, i2 = re[a], im[a], re[a + 2], im[a + 2]
            re[a], im[a], re[a + 2], im[a + 2] = r0 + r2, i0 + i2, r0 - r2, i0 - i2
            # times -i: (r + i x) (-i) = x - i r
            r1, i1, r3, i3 = re[a + 1], im[a + 1], im[a + 3], -re[a + 3]
            re[a + 1], im[a + 1], re[a + 3], im[a + 3] = r1 + r3, i1 + i3, r1 - r3, i1 - i3
    # then two steps at a time (spans m and 2m fused, twiddles W = w_{2m}^k, V = w_{4m}^k
    # and w_{4m}^{k+m} = -i V): one pass over memory instead of two
    w_re = np.empty(max(size // 2, 1))
    w_im = np.empty(max(size // 2, 1))
    v_re = np.empty(max(size // 2, 1))
    v_im = np.empty(max(size // 2, 1))
    length = 8
    while 2 * length <= size:
        m = length // 2
        stride_w = 2 * (size // length)
        stride_v = stride_w // 2
        for k in range(m):
            w_re[k], w_im[k] = tw_re[k * stride_w], tw_im[k * stride_w]
            v_re[k], v_im[k] = tw_re[k * stride_v], tw_im[k * stride_v]
        for start in range(0, size, 4 * m):
            for k in range(m):
                i0 = start + k
                i1 = i0 + m
                i2 = i1 + m
                i3 = i2 + m
                wr, wi = w_re[k], w_im[k]
                t1r = wr * re[i1] - wi * im[i1]
                t1i = wr * im[i1] + wi * re[i1]
                t3r = wr * re[i3] - wi * im[i3]
                t3i = wr * im[i3] + wi * re[i3]
                y0r, y0i = re[i0] + t1r, im[i0] + t1i
                y1r, y1i = re[i0] - t1r, im[i0] - t1i
                y2r, y2i = re[i2] + t3r, im[i2] + t3i
                y3r, y3i = re[i2] - t3r, im[i2] - t3i
                vr, vi = v_re[k], v_im[k]
                u2r = vr * y2r - vi * y2i
                u2i = vr * y2i + vi * y2r
                # -i V y3 = (u3i, -u3r) with u3 = V y3
                u3r = vr * y3r - vi * y3i
                u3i = vr * y3i + vi * y3r
                re[i0], im[i0] = y0r + u2r, y0i + u2i
                re[i2], im[i2] = y0r - u2r, y0i - u2i
                re[i1], im[i1] = y1r + u3i, y1i - u3r
                re[i3], im[i3] = y1r - u3i, y1i + u3r
        length *= 4
    if length <= size:  # one radix-2 step left
        half = length // 2
        stride = 2 * (size // length)
        for k in range(half):
            w_re[k] = tw_re[k * stride]
            w_im[k] = tw_im[k * stride]
        for start in range(0, size, length):
            for k in range(half):
                a = start + k
                b = a + half
                tr = w_re[k] * re[b] - w_im[k] * im[b]
                ti = w_re[k] * im[b] + w_im[k] * re[b]
                re[b] = re[a] - tr
                im[b] = im[a] - ti
                re[a] += tr
                im[a] += ti


@_jit
def _convolution_power(mass: FloatArray, n_blocks: int, size: int) -> FloatArray:
    """The M-fold self-convolution of ``mass`` (zero-padded to ``size``, a power of 2 >= 4).

    The real transform of length L = ``size`` is one complex transform of length H = L/2
    of z_n = x_{2n} + i x_{2n+1} (X_k = E_k + W^k O_k, with E, O the transforms of the
    even and odd samples, W = e^{-2 pi i / L}); X^M is taken for k = 0..H by repeated
    squaring, and the inverse runs the same steps backwards.
    """
    half = size // 2
    tw_re, tw_im = _twiddles(size)
    z_re = np.zeros(half)
    z_im = np.zeros(half)
    for k in range(mass.size):
        if k % 2 == 0:
            z_re[k // 2] = mass[k]
        else:
            z_im[k // 2] = mass[k]
    _complex_fft(z_re, z_im, tw_re, tw_im)
    y_re = np.empty(half + 1)
    y_im = np.empty(half + 1)
    for k in range(half + 1):
        p, q = k % half, (half - k) % half
        # E_k = (Z_k + conj Z_{H-k}) / 2, O_k = (Z_k - conj Z_{H-k}) / (2 i)
        e_re = 0.5 * (z_re[p] + z_re[q])
        e_im = 0.5 * (z_im[p] - z_im[q])
        o_re = 0.5 * (z_im[p] + z_im[q])
        o_im = -0.5 * (z_re[p] - z_re[q])
        w_re, w_im = (tw_re[k], tw_im[k]) if k < half else (-1.0, 0.0)
        b_re = e_re + w_re * o_re - w_im * o_im
        b_im = e_im + w_re * o_im + w_im * o_re
        p_re, p_im = 1.0, 0.0
        exponent = n_blocks
        while True:
            if exponent & 1:
                p_re, p_im = p_re * b_re - p_im * b_im, p_re * b_im + p_im * b_re
            exponent >>= 1
            if exponent == 0:
                break
            b_re, b_im = b_re * b_re - b_im * b_im, 2.0 * b_re * b_im
        y_re[k] = p_re
        y_im[k] = p_im
    # back: E_k = (Y_k + Y_{k+H}) / 2, O_k = (Y_k - Y_{k+H}) / (2 W^k), Y_{k+H} = conj
    # Y_{H-k}; Z = E + i O, and z = conj(DFT(conj Z)) / H
    for k in range(half):
        u_re, u_im = y_re[half - k], -y_im[half - k]
        e_re = 0.5 * (y_re[k] + u_re)
        e_im = 0.5 * (y_im[k] + u_im)
        d_re = 0.5 * (y_re[k] - u_re)
        d_im = 0.5 * (y_im[k] - u_im)
        # divided by W^k: times conj W^k
        o_re = d_re * tw_re[k] + d_im * tw_im[k]
        o_im = d_im * tw_re[k] - d_re * tw_im[k]
        z_re[k] = e_re - o_im
        z_im[k] = -(e_im + o_re)
    _complex_fft(z_re, z_im, tw_re, tw_im)
    out = np.empty(size)
    for k in range(half):
        out[2 * k] = z_re[k] / half
        out[2 * k + 1] = -z_im[k] / half
    return out


@_jit
def _grid_quantile(cumulative: FloatArray, p: float, lowest: float, n_blocks: int) -> float:
    """The p-quantile from the normalised cumulative grid masses (_convolution_quantiles)."""
    support = cumulative.size
    index = 0
    while index < support and cumulative[index] < p:
        index += 1
    index = min(index, support - 1)
    above = cumulative[index]
    below = cumulative[index - 1] if index > 0 else 0.0
    within = (p - below) / (above - below if above > below else 1.0)
    # grid point j carries the mass of the cell [j - 1/2, j + 1/2] (in units of h)
    return lowest + (index - 0.5 + within) * _GRID_STEP / n_blocks


@_jit
def _convolution_quantiles(
    c: FloatArray, n_blocks: int, probabilities: FloatArray, out: FloatArray
) -> None:
    """out[k] = the probabilities[k] quantile of the standardised T* on a grid of spacing h
    (NaN for a NaN probability).

    As _convolution_quantiles: each block mean's 1/N split between its two grid points in
    proportion to its distance from them, the M-fold convolution (here the M-th power of a
    radix-2 transform, zero-padded so that nothing wraps), negative round-off clipped, and
    the distribution function interpolated linearly within a cell.
    """
    step = _GRID_STEP
    lowest = min(np.min(c), 0.0)
    n_values = c.size
    cells = np.empty(n_values, dtype=np.int64)
    fractions = np.empty(n_values)
    top = 0
    for j in range(n_values):
        position = (c[j] - lowest) / step
        cells[j] = math.floor(position)
        fractions[j] = position - cells[j]
        top = max(top, cells[j])
    n_grid = top + 2
    share = 1.0 / n_values
    lower_mass = np.zeros(n_grid)
    upper_mass = np.zeros(n_grid)
    for j in range(n_values):
        lower_mass[cells[j]] += (1.0 - fractions[j]) * share
        upper_mass[cells[j] + 1] += fractions[j] * share
    support = n_blocks * (n_grid - 1) + 1
    size = 4
    while size < support:
        size *= 2
    sums = _convolution_power(lower_mass + upper_mass, n_blocks, size)
    cumulative = np.empty(support)
    running = 0.0
    for k in range(support):
        # round-off leaves tiny negative masses far in the tails; they carry nothing
        running += max(sums[k], 0.0)
        cumulative[k] = running
    cumulative /= cumulative[support - 1]
    for k in range(probabilities.size):
        p = probabilities[k]
        out[k] = _grid_quantile(cumulative, p, lowest, n_blocks) if p == p else np.nan


# --------------------------------------------------------------------------- the routes


@_jit
def quantiles_into(
    block_means: FloatArray, n_blocks: int, probabilities: FloatArray, out: FloatArray
) -> int:
    """out[k] = the probabilities[k] quantile of T*, the mean of M iid picks among the block
    means; returns the route (ROUTE_*).

    Parameters
    ----------
    block_means : float64[::1], shape (N,)
        The block means of one window (finite; the callers centre and rescale the window
        first, so their magnitude is moderate).
    n_blocks : int
        M >= 1, the picks per resample.
    probabilities : float64[::1], shape (P,)
        Levels in (0, 1); a NaN level is skipped (NaN out) and plays no part in the route.
    out : float64[::1], shape (P,)
        Written in place.

    Returns
    -------
    int
        The route, chosen as in :mod:`rlci.stats._saddlepoint`: exact when C(N + M - 1, M)
        <= :data:`EXACT_MAX_MULTISETS`; else the grid convolution when |rho_3| >
        :data:`SKEW_LIMIT` or when the saddlepoint finds no root for some level; else the
        saddlepoint.
    """
    n_values = block_means.size
    centre, scale, c = _standardise(block_means)
    n_levels = probabilities.size
    if not scale > 0.0:
        for k in range(n_levels):
            out[k] = centre if probabilities[k] == probabilities[k] else np.nan
        return ROUTE_DEGENERATE
    route = ROUTE_CONVOLUTION
    if _multiset_count_at_most(n_values, n_blocks, EXACT_MAX_MULTISETS):
        ordered = np.sort(c)
        for k in range(n_levels):
            p = probabilities[k]
            # from the nearer tail: the walk visits about min(p, 1 - p) of the multisets
            out[k] = _exact_quantile(ordered, n_blocks, p, p > 0.5) if p == p else np.nan
        route = ROUTE_EXACT
    else:
        third = 0.0
        for j in range(n_values):
            third += c[j] * c[j] * c[j]
        rho_3 = third / n_values / math.sqrt(n_blocks)
        if not abs(rho_3) > SKEW_LIMIT:
            route = ROUTE_SADDLEPOINT
            for k in range(n_levels):
                p = probabilities[k]
                if p == p:
                    out[k] = _saddlepoint_quantile(c, n_blocks, rho_3 / 6.0, _normal_quantile(p))
                    if out[k] != out[k]:
                        route = ROUTE_CONVOLUTION
                else:
                    out[k] = np.nan
        if route == ROUTE_CONVOLUTION:
            _convolution_quantiles(c, n_blocks, probabilities, out)
    for k in range(n_levels):
        out[k] = centre + scale * out[k]
    return route


@_jit
def resample_mean_quantiles(
    block_means: FloatArray, n_blocks: int, p_low: float, p_high: float
) -> tuple[float, float, int]:
    """The p_low and p_high quantiles of T* and the route (:func:`quantiles_into`; NaN
    skips a level)."""
    levels = np.empty(2)
    levels[0], levels[1] = p_low, p_high
    out = np.empty(2)
    route = quantiles_into(block_means, n_blocks, levels, out)
    return out[0], out[1], route


@_jit
def rows_quantiles(
    block_means: FloatArray, n_values: np.ndarray, n_blocks: np.ndarray, probabilities: FloatArray
) -> FloatArray:
    """Quantiles (K, P) of T* for each row k of ``block_means`` (K, W), which holds its
    ``n_values[k]`` block means first, with ``n_blocks[k]`` picks (:func:`quantiles_into`)."""
    rows = block_means.shape[0]
    out = np.empty((rows, probabilities.size))
    for k in range(rows):
        quantiles_into(block_means[k, : n_values[k]], n_blocks[k], probabilities, out[k])
    return out


@_jit
def ideal_window_interval_route(
    window: FloatArray, block_length: int, alpha: float, method: int, need_low: bool
) -> tuple[float, float, float, int]:
    """:func:`ideal_window_interval` and the route (ROUTE_*) that decided its quantiles."""
    n = window.size
    if block_length < 1 or block_length > n:
        raise ValueError("block_length must be in [1, n] (the window's length)")
    if method != METHOD_BASIC and method != METHOD_PERCENTILE:
        raise ValueError("method must be 0 (basic) or 1 (percentile)")
    first = window[0]
    constant = True
    peak = 0.0
    for i in range(n):
        constant = constant and window[i] == first
        peak = max(peak, abs(window[i]))
    if constant:
        return first, first, first, ROUTE_DEGENERATE
    # windows with huge values are divided by a power of two first (exact), so no sum or
    # difference overflows; the endpoints are multiplied back (clamped to the float range)
    outer = _power_of_two(peak) if peak >= HUGE_MAGNITUDE else 1.0
    values = window / outer if outer != 1.0 else window
    mean = _pairwise_sum(values, 0, n) / n
    centred = np.empty(n)
    inner_peak = 0.0
    for i in range(n):
        centred[i] = values[i] - mean
        inner_peak = max(inner_peak, abs(centred[i]))
    rescaled = _needs_rescale(inner_peak)
    inner = _power_of_two(inner_peak) if rescaled else 1.0
    if rescaled:
        centred /= inner
    means = _block_means(centred, block_length)
    # basic's high is mean - T*_{alpha/2}, its low mean - T*_{1-alpha/2}; percentile's
    # are T* itself
    p_low, p_high = alpha / 2.0, 1.0 - alpha / 2.0
    if not need_low:
        if method == METHOD_BASIC:
            p_high = np.nan
        else:
            p_low = np.nan
    t_low, t_high, route = resample_mean_quantiles(means, n // block_length, p_low, p_high)
    if method == METHOD_BASIC:
        low_offset, high_offset = -t_high, -t_low
    else:
        low_offset, high_offset = t_low, t_high
    if rescaled:
        low = _plus_offset(mean, _times_scale(low_offset, inner))
        high = _plus_offset(mean, _times_scale(high_offset, inner))
    else:
        low = mean + low_offset
        high = mean + high_offset
    if outer != 1.0:
        low = _times_scale(low, outer)
        high = _times_scale(high, outer)
        mean = mean * outer
    return low, high, mean, route


@_jit
def ideal_window_interval(
    window: FloatArray, block_length: int, alpha: float, method: int, need_low: bool
) -> tuple[float, float, float]:
    """low, high, center of the ideal (B -> infinity) block-bootstrap interval of one window.

    Parameters
    ----------
    window : float64[::1], shape (n,)
        The samples, oldest first (finite, n >= 2).
    block_length : int
        l in [1, n]; M = floor(n / l) blocks per resample, N = n - l + 1 block means.
    alpha : float
        In (0, 1): the quantiles T*_{alpha/2} and T*_{1-alpha/2}.
    method : int
        0 (:data:`METHOD_BASIC`): (2 mean - T*_{1-alpha/2}, 2 mean - T*_{alpha/2});
        1 (:data:`METHOD_PERCENTILE`): (T*_{alpha/2}, T*_{1-alpha/2}).
    need_low : bool
        False computes only the quantile of ``high`` and returns NaN for ``low`` (a
        constant window still gets its value).

    Returns
    -------
    (low, high, center) : floats
        Bitwise ``bootstrap_interval(window, n_resamples=None, block_length=l, ...)``'s
        endpoints and mean (the same kernels on the same numbers). Without ``need_low`` the
        route is chosen on the one quantile computed, as the sparse estimator's upper
        bounds do (where the other quantile's saddlepoint root is not found, the full
        interval takes the grid convolution and this bound the saddlepoint)."""
    low, high, center, _ = ideal_window_interval_route(
        window, block_length, alpha, method, need_low
    )
    return low, high, center
