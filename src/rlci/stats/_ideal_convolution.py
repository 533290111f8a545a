"""The grid-convolution route of the ideal block bootstrap, compiled (numba).

:func:`convolution_quantiles` is the route of :func:`rlci.stats._ideal_kernels.quantiles_into`
for lumpy distributions (|rho_3| > SKEW_LIMIT, or no saddlepoint root): the block means'
distribution put on a grid of spacing h, its M-fold convolution as the M-th power of a
radix-2 real transform of its own (:func:`_convolution_power`), and the quantile
interpolated linearly within a grid cell.

A name in parentheses in a kernel's docstring is the function of the numpy oracle
(tests/stats/ideal_reference.py) that the kernel transcribes.
"""

from __future__ import annotations

import math

import numpy as np

from rlci._jit import compiled
from rlci._typing import FloatArray

_GRID_STEP = 0.02
"""Grid spacing of the convolution fallback, in standard deviations of the block means."""


_jit = compiled(error_model="numpy")  # IEEE division (inf, NaN), as numpy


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
def convolution_quantiles(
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
