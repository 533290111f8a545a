"""The ideal (B -> infinity) moving-block bootstrap of a window mean, without resampling.

A moving-block-bootstrap resample of a window of n samples concatenates M = floor(n/l)
blocks drawn independently and uniformly from the N = n - l + 1 overlapping blocks of
length l, so its mean is

    T* = (1/M) sum_{m=1}^M U_m,    U_m iid uniform on the block means b_1, ..., b_N,

and the distribution of T* is known exactly once the block means are. Algorithm 1 estimates
its alpha/2 and 1 - alpha/2 quantiles from B random resamples; this module computes the
quantiles of that distribution itself (the "ideal bootstrap", B -> infinity) without random
numbers, by one of three routes chosen per window.

Saddlepoint (the general case). The cumulant generating function of T* is

    K(t) = M log( (1/N) sum_j exp(t b_j / M) ),

and the Lugannani-Rice approximation (Daniels 1954; Lugannani & Rice 1980), in
Barndorff-Nielsen's r* form, gives its distribution function at x = K'(t):

    P(T* <= x) ~ Phi(r*),   r* = w + log(u / w) / w,
    w = sign(t) sqrt(2 (t x - K(t))),   u = t sqrt(K''(t)).

This agrees with Lugannani-Rice's Phi(w) + phi(w) (1/w - 1/u) to the same relative order
and, unlike it, is a probability for every t; Davison & Hinkley (1988) showed the
approximation to be accurate for bootstrap distributions far into their tails. The
p-quantile is x = K'(t) at the root of r*(t) = Phi^{-1}(p), found by a safeguarded Newton
iteration in t: each step is one pass of exponentials over the block means (O(N) per
window), brackets keep it on the branch where r* increases, and the last step is taken in
x directly (3-4 passes per quantile in all).

Exact enumeration (short windows). When the number of multisets of M picks from N block
means, C(N + M - 1, M), is at most :data:`EXACT_MAX_MULTISETS`, the distribution of T* is
enumerated: every multiset with its multinomial probability M! / (prod_j c_j! N^M). This
covers the windows where the saddlepoint is weakest: very short windows (n <= 11 with the
paper's l = round(n^(1/3))), M = 1 (T* is then the empirical distribution of the block
means), and any window with few blocks.

Grid convolution (lumpy distributions). A few extreme block means (an outlier in the
window, or strong skewness) make T* a mixture of lumps, the extreme blocks picked 0, 1,
2, ... times; the saddlepoint smooths over those by up to several per cent of the interval
width. Windows whose resample mean has a skewness above :data:`SKEW_LIMIT`, and any window
whose root the Newton iteration does not find, take instead the M-fold convolution of the
block means' distribution put on a fine grid (by FFT): exact up to the grid spacing, and
tens of times slower than the saddlepoint (50-250 us a window at n = 35-100, against 2-3).

Quantile convention. As B -> infinity, Algorithm 1's type-8 quantile of B resample means
converges to the quantile F^{-1}(p) = min{x : F(x) >= p} of the ideal distribution F,
except where F(x) = p exactly at an atom x, where it keeps jumping between x and the next
atom with probability 1/2 each; there the exact route returns their midpoint (Hyndman and
Fan's type 2, the inverse distribution function averaged at flats). The saddlepoint and the
grid convolution approximate F by a continuous distribution and return its plain quantile.
Where the exact route does not apply, the approximation is weakest for lattice-like data
(few distinct block means, e.g. rewards in {0, 1}): F is then a step function which both
smooth over, so their quantile can lie up to about one lattice step from the ideal atom; and
for small M (7 or so) with lumpy, not yet flagged, distributions.

Scale. Each window's block means are centred at their mean (E* T*) and divided by their
standard deviation before anything else, so any finite input works without overflow and the
iteration is the same for every window; windows whose block means are all equal (constant
windows) get T* quantiles equal to that value, zero width.

Implementation. The routes are compiled kernels run window by window
(:mod:`rlci.stats._ideal_kernels`, which chooses the route, and a module per route;
faster than batched numpy even for large batches). The exact route does not enumerate
all multisets: it walks them in increasing order of their sums from the nearer tail and
stops at the quantile's atom (about p C of the C multisets).

References
----------
.. [D54] H. E. Daniels (1954), "Saddlepoint approximations in statistics", Ann. Math.
   Statist. 25, 631-650.
.. [LR80] R. Lugannani and S. Rice (1980), "Saddle point approximation for the
   distribution of the sum of independent random variables", Adv. Appl. Prob. 12, 475-490.
.. [DH88] A. C. Davison and D. V. Hinkley (1988), "Saddlepoint approximations in
   resampling methods", Biometrika 75, 417-431.
.. [BN86] O. E. Barndorff-Nielsen (1986), "Inference on full or partial parameters based
   on the standardized signed log likelihood ratio", Biometrika 73, 307-322.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rlci._typing import FloatArray, IntArray
from rlci.stats._core import Blocks
from rlci.stats._ideal_kernels import EXACT_MAX_MULTISETS, SKEW_LIMIT, rows_quantiles

__all__ = [
    "EXACT_MAX_MULTISETS",
    "IDEAL_HAS_NO_STUDENTIZED",
    "SKEW_LIMIT",
    "IdealBootstrap",
    "ideal_quantiles",
    "ideal_resample_mean_quantiles",
]


def ideal_quantiles(
    block_means: FloatArray, n_blocks: int | IntArray, alpha: float
) -> tuple[FloatArray, FloatArray]:
    """The alpha/2 and 1 - alpha/2 quantiles of the ideal block-bootstrap resample mean.

    Parameters
    ----------
    block_means : ndarray of float64, shape (K, N)
        The N = n - l + 1 overlapping block means of each of K windows (finite).
    n_blocks : int or ndarray of int (K,)
        M = floor(n / l), the blocks per resample (>= 1), for all windows or per window.
    alpha : float
        In (0, 1); the two levels are alpha/2 and 1 - alpha/2.

    Returns
    -------
    (t_low, t_high) : ndarrays of float64, shape (K,)
        T*_{alpha/2} and T*_{1-alpha/2} of T* = (1/M) sum of M iid uniform picks from each
        row: the B -> infinity limit of Algorithm 1's lines 8-10 (see the module docstring
        for the method, the fallbacks and the convention at atoms).
    """
    probabilities = np.array([alpha / 2.0, 1.0 - alpha / 2.0])
    quantiles = ideal_resample_mean_quantiles(block_means, n_blocks, probabilities)
    return quantiles[:, 0], quantiles[:, 1]


def ideal_resample_mean_quantiles(
    block_means: FloatArray,
    n_blocks: int | IntArray,
    probabilities: FloatArray,
    n_values: IntArray | None = None,
) -> FloatArray:
    """Quantiles (K, P) of T* at each of P probabilities in (0, 1), for block means (K, N).

    ``n_values`` (K,), if given, holds each row's own number of block means: row k uses
    ``block_means[k, :n_values[k]]`` (windows of several lengths in one call, with
    ``n_blocks`` per row). The route per window: exact enumeration when C(N + M - 1, M) is
    at most :data:`EXACT_MAX_MULTISETS`; otherwise the saddlepoint, except for windows with
    a resample-mean skewness above :data:`SKEW_LIMIT` and for any root the saddlepoint does
    not find, which take the grid convolution.
    """
    rows, width = block_means.shape
    blocks = np.broadcast_to(np.asarray(n_blocks, dtype=np.intp), (rows,))
    counts = np.full(rows, width, np.intp) if n_values is None else n_values.astype(np.intp)
    if rows > 1 and _may_repeat(block_means, counts, blocks):
        # Windows often repeat within a call (tiles of several tilings updated together
        # share their histories): each distinct (block means, N, M) is solved once.
        keys = np.ascontiguousarray(
            np.concatenate([block_means, counts[:, None], blocks[:, None]], axis=-1)
        )
        row_bytes = keys.view(np.dtype((np.void, keys.dtype.itemsize * keys.shape[1])))
        _, first, where = np.unique(row_bytes.ravel(), return_index=True, return_inverse=True)
        if first.size < rows:
            distinct: FloatArray = _distinct_quantiles(
                block_means[first], blocks[first], probabilities, counts[first]
            )
            repeated: FloatArray = distinct[where.reshape(-1)]
            return repeated
    return _distinct_quantiles(block_means, blocks, probabilities, counts)


def _may_repeat(block_means: FloatArray, counts: IntArray, blocks: IntArray) -> bool:
    """False when no two rows can be equal: their fingerprints (a fixed linear form of each
    row, N and M) all differ. Equal rows have equal fingerprints, so a batch of distinct
    windows skips the row-by-row comparison."""
    form = np.cos(np.arange(block_means.shape[-1]) + 0.5)
    with np.errstate(over="ignore", invalid="ignore"):
        prints = np.einsum("ij,j->i", block_means, form) + np.pi * counts + np.e * blocks
    return bool(np.unique(prints).size < prints.size)


def _distinct_quantiles(
    block_means: FloatArray, blocks: IntArray, probabilities: FloatArray, counts: IntArray
) -> FloatArray:
    """:func:`ideal_resample_mean_quantiles` on rows with their own N (``counts``), M."""
    quantiles: FloatArray = rows_quantiles(
        np.ascontiguousarray(block_means, dtype=np.float64),
        np.ascontiguousarray(counts, dtype=np.int64),
        np.ascontiguousarray(blocks, dtype=np.int64),
        np.ascontiguousarray(probabilities, dtype=np.float64),
    )
    return quantiles


# --------------------------------------------------------------------------- the engine seam


IDEAL_HAS_NO_STUDENTIZED = (
    "method='studentized' has no ideal form (n_resamples=None): its t* divides each "
    "resample's mean by that resample's own spread, which is not a sum of independent "
    "picks; use a number of resamples (e.g. n_resamples=1000)"
)


@dataclass(frozen=True)
class IdealBootstrap:
    """The ideal bootstrap as a :class:`rlci.stats._core.BootstrapDistribution`.

    The T* quantiles come from the blocks' means by :func:`ideal_quantiles`, with no
    resampling plan and no random numbers.
    """

    alpha: float

    def mean_quantiles(self, blocks: Blocks) -> tuple[FloatArray, FloatArray]:
        """T*_{alpha/2} and T*_{1-alpha/2} of the centred resample mean, (K,) each."""
        return ideal_quantiles(blocks.means, blocks.n_blocks, self.alpha)

    def studentized_quantiles(self, blocks: Blocks) -> tuple[FloatArray, FloatArray]:
        """Not available: see :data:`IDEAL_HAS_NO_STUDENTIZED`."""
        raise ValueError(IDEAL_HAS_NO_STUDENTIZED)
